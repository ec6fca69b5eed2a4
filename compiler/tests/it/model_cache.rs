#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic, missing_docs)]
//! `check_models_cached` gives `check_models`'s diagnostics, and rebuilds a
//! transition system only when what it is built from changed.

use missionc_compiler::{check_language, check_models, check_models_cached, ModelCache, Options};

const CASE_STUDY: &str = include_str!("../../../tests/fixtures/partition.mission");

fn models(text: &str, cache: &mut ModelCache) -> Vec<String> {
    let m = check_language(text).mission.expect("checks");
    let cached = check_models_cached(&m, Options::default(), cache);
    let fresh = check_models(&m, Options::default());
    assert_eq!(cached, fresh, "the cache changes nothing");
    cached
        .iter()
        .map(|d| format!("{} {:?}", d.code.as_str(), d.primary.span))
        .collect()
}

#[test]
fn systems_are_rebuilt_only_when_their_inputs_change() {
    let mut cache = ModelCache::default();
    models(CASE_STUDY, &mut cache);
    assert_eq!(cache.built(), 1, "both agents share one plant");
    // the same text, then a change in a formula (after every region): reused
    models(CASE_STUDY, &mut cache);
    let formula = CASE_STUDY.replacen("◇≤0.5 c", "◇≤0.6 c", 1);
    models(&formula, &mut cache);
    assert_eq!(cache.built(), 1);
    // a region's box, the dynamics, the overapproximation: rebuilt
    let boxed = formula.replacen(
        "[0.75, 0.00] .. [1.00, 0.25]",
        "[0.75, 0.00] .. [1.00, 0.24]",
        1,
    );
    models(&boxed, &mut cache);
    assert_eq!(cache.built(), 2);
    let gain = boxed.replacen("gain = 33.0", "gain = 30.0", 1);
    models(&gain, &mut cache);
    assert_eq!(cache.built(), 3);
    let over = gain.replacen("overapprox 1.2", "overapprox 1.3", 1);
    models(&over, &mut cache);
    assert_eq!(cache.built(), 4);
    // an edit above the regions moves their spans, which the system's
    // diagnostics carry: rebuilt
    let moved = format!("// a new first line\n{over}");
    models(&moved, &mut cache);
    assert_eq!(cache.built(), 5);
}

#[test]
fn cached_diagnostics_are_the_fresh_ones() {
    // M0314/M0315 come from the transition system, M0520 from the search
    let mut cache = ModelCache::default();
    for code in ["M0314", "M0315", "M0520"] {
        let path = format!(
            "{}/../examples/errors/{code}.mission",
            env!("CARGO_MANIFEST_DIR")
        );
        let text = std::fs::read_to_string(path).unwrap();
        let first = models(&text, &mut cache);
        assert!(
            first.iter().any(|d| d.starts_with(code)),
            "{code}: {first:?}"
        );
        let built = cache.built();
        assert_eq!(models(&text, &mut cache), first);
        assert_eq!(cache.built(), built, "{code}: reused");
    }
}

#[test]
fn a_cancelled_model_stage_stops_and_caches_nothing_incomplete() {
    use missionc_compiler::cancel::Cancel;
    let m = check_language(CASE_STUDY).mission.expect("checks");
    let mut cache = ModelCache::default();
    cache.cancel = Cancel::new();
    cache.cancel.cancel();
    let cancelled = check_models_cached(&m, Options::default(), &mut cache);
    assert!(cancelled.is_empty(), "{cancelled:?}");
    assert_eq!(cache.built(), 0, "nothing built to the end");
    // The next run, not cancelled, builds and answers as a fresh check.
    cache.cancel = Cancel::default();
    let again = check_models_cached(&m, Options::default(), &mut cache);
    assert_eq!(again, check_models(&m, Options::default()));
    assert_eq!(cache.built(), 1);
}

#[test]
fn a_cancelled_search_ends_early() {
    use missionc_compiler::cancel::Cancel;
    use missionc_compiler::plan::{NoPlan, Product, Search};
    use missionc_compiler::tahd::Tahd;
    use missionc_compiler::wts::Wts;
    // A point window far beyond the durations: many labels before it.
    let text = "adjacency explicit;\n\
        dynamics d { A = [[0]]; B = [[1]]; u_max = 1; }\n\
        region s = box [0] .. [1]; region g = box [1] .. [2] label goal;\n\
        transition s -> g : 1.25; transition g -> s : 1.5;\n\
        agent x { dynamics d; start s; soft: F[20000, 20000] goal; }\n";
    let m = check_language(text).mission.expect("checks");
    let (wts, _) = Wts::build(&m, &m.dynamics[0]);
    let tahd = Tahd::build(&m, &m.agents[0]);
    let mut product = Product::new(&m, &m.agents[0], &wts, &tahd);
    let start = product.initial().unwrap();
    let full = product.plan(&start, 0.5, Search::Exact).unwrap();
    product.cancel = Cancel::new();
    product.cancel.cancel();
    match product.plan(&start, 0.5, Search::Exact) {
        Err((NoPlan::Cancelled, stats)) => assert!(
            stats.labels_expanded < full.stats.labels_expanded,
            "{stats:?} vs {:?}",
            full.stats
        ),
        other => panic!("{other:?}"),
    }
}

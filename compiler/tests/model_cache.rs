#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic, missing_docs)]
//! `check_models_cached` gives `check_models`'s diagnostics, and rebuilds a
//! transition system only when what it is built from changed.

use missionc_compiler::{check_language, check_models, check_models_cached, ModelCache, Options};

const CASE_STUDY: &str = include_str!("../../tests/fixtures/partition.mission");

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

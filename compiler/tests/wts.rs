#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic, missing_docs)]
//! The weighted transition system (SEMANTICS.md §1, §9).

use missionc_compiler::timing::HUB;
use missionc_compiler::wts::{Source, Wts};
use missionc_compiler::{check_with, CheckedMission, Options};

fn mission(body: &str) -> CheckedMission {
    let c = check_with(body, Options { feasibility: false });
    c.mission
        .unwrap_or_else(|| panic!("{body}\n{:#?}", c.diagnostics))
}

fn pairs(m: &CheckedMission, w: &Wts) -> Vec<(String, String, Source)> {
    let name = |r: missionc_compiler::model::RegionId| m.regions[r.0 as usize].name.clone();
    w.transitions
        .iter()
        .map(|t| (name(t.from), name(t.to), t.source))
        .collect()
}

const PLANT: &str =
    "dynamics p { A = [[0, 0], [0, 0]]; B = [[1, 0], [0, 1]]; u_max = 100; gain = 2; }\n";

#[test]
fn facets_of_positive_measure_only() {
    // a|b share a facet; a and c touch at a corner only; d shares part of b's bottom facet.
    let m = mission(&format!(
        "region a = box [0, 0] .. [1, 1];\nregion b = box [1, 0] .. [2, 1];\nregion c = box [1, 1] .. [2, 2];\n\
         region d = box [1.5, -1] .. [3, 0];\n{PLANT}"
    ));
    let (w, _) = Wts::build(&m, &m.dynamics[0]);
    let mut got: Vec<(String, String)> =
        pairs(&m, &w).into_iter().map(|(a, b, _)| (a, b)).collect();
    got.sort();
    let want: Vec<(String, String)> = [
        ("a", "b"),
        ("b", "a"),
        ("b", "c"),
        ("b", "d"),
        ("c", "b"),
        ("d", "b"),
    ]
    .iter()
    .map(|(x, y)| (x.to_string(), y.to_string()))
    .collect();
    assert_eq!(got, want);
}

#[test]
fn unsaturated_durations_are_exact_and_scaled() {
    let m = mission(&format!("overapprox 1.5;\nregion a = box [0, 0] .. [1, 1];\nregion b = box [1, 0] .. [2, 1];\n{PLANT}"));
    let (w, d) = Wts::build(&m, &m.dynamics[0]);
    assert!(d.is_empty(), "{d:?}");
    // A = 0, gain 2, dt = 0.001: each sample scales the error by μ = 1 − 2 dt.
    // From a's boundary (scaled distance 1) to its hub (HUB) and from the
    // hub's far edge (1 + HUB/2 from c_b, 2 + HUB half-widths of b)
    // into b: the fewest samples with μⁿ below each goal.
    let mu: f64 = 1.0 - 2.0 * 0.001;
    let fewest = |from: f64, goal: f64| (0..).find(|&n| from * mu.powi(n) < goal).unwrap();
    let samples = fewest(1.0, HUB) + fewest(2.0 + HUB, 1.0);
    let expected = samples as f64 * 0.001 * 1.5;
    for t in &w.transitions {
        assert!(
            (t.duration - expected).abs() < 1e-9,
            "{} vs {expected}",
            t.duration
        );
        assert_eq!(t.source, Source::Auto);
    }
    // The worst entry point (a's far facet) takes exactly that long.
    let (mut x, mut hub, mut n) = (0.0f64, false, 0);
    while x <= 1.0 {
        hub |= (x - 0.5).abs() <= 0.5 * HUB;
        let target = if hub { 1.5 } else { 0.5 };
        x += 0.001 * 2.0 * (target - x);
        n += 1;
    }
    assert_eq!(n, samples);
}

#[test]
fn saturated_durations_are_estimated_and_said_so() {
    // u_max = 0.1 against a gain asking for 2: the agent moves at speed 0.1
    // from a's far facet to its hub (0.45) and on into b (1.0): 4.5 + 5.5.
    let m = mission(
        "region a = box [0, 0] .. [1, 1];\nregion b = box [1, 0] .. [2, 1];\n\
         dynamics p { A = [[0, 0], [0, 0]]; B = [[1, 0], [0, 1]]; u_max = 0.1; gain = 2; }\n",
    );
    let (w, d) = Wts::build(&m, &m.dynamics[0]);
    assert!(d.iter().any(|d| d.code.as_str() == "M0316"), "{d:?}");
    for t in &w.transitions {
        assert!((10.0..=10.6).contains(&t.duration), "{}", t.duration);
    }
}

#[test]
fn explicit_transitions_add_and_override() {
    let m = mission(&format!(
        "region a = box [0, 0] .. [1, 1];\nregion b = box [1, 0] .. [2, 1];\nregion far = box [5, 5] .. [6, 6];\n\
         transition a -> b : 0.25;\ntransition b <-> far : 3;\n{PLANT}"
    ));
    let (w, _) = Wts::build(&m, &m.dynamics[0]);
    let got = pairs(&m, &w);
    let ab = w
        .transitions
        .iter()
        .find(|t| m.regions[t.from.0 as usize].name == "a")
        .unwrap();
    assert_eq!((ab.duration, ab.source), (0.25, Source::Explicit));
    assert!(got.contains(&("b".into(), "a".into(), Source::Auto)));
    assert!(got.contains(&("far".into(), "b".into(), Source::Explicit)));
    assert_eq!(got.len(), 4);
    // `adjacency explicit` keeps only the explicit ones.
    let m = mission(&format!(
        "adjacency explicit;\nregion a = box [0, 0] .. [1, 1];\nregion b = box [1, 0] .. [2, 1];\ntransition a -> b : 0.25;\n{PLANT}"
    ));
    let (w, _) = Wts::build(&m, &m.dynamics[0]);
    assert_eq!(
        pairs(&m, &w),
        [("a".to_string(), "b".to_string(), Source::Explicit)]
    );
}

#[test]
fn a_large_grid_abstracts() {
    let m = mission(&format!(
        "grid g = box [0, 0] .. [1, 1] divide [100, 100];\n{PLANT}"
    ));
    let (w, _) = Wts::build(&m, &m.dynamics[0]);
    assert_eq!(w.transitions.len(), 4 * 100 * 99);
}

#[test]
fn a_path_that_cuts_a_third_region_between_samples_is_left_out() {
    // `side` shares only the top of `big`'s right facet; the way from `big`'s
    // hub to `side`'s centre crosses `red` below it. At k dt = 1 (the loop
    // lands on each target in one sample) and at k dt = 1.5 (it overshoots,
    // outside the proven analysis) alike, big -> side is not a transition.
    for (gain, dt) in [(10.0, 0.1), (15.0, 0.1), (2.0, 0.001)] {
        let m = mission(&format!(
            "region big = box [0, 0] .. [1, 1];\nregion side = box [1, 0.9] .. [2, 1];\n\
             region red = box [1, 0] .. [2, 0.9];\n\
             dynamics p {{ A = [[0, 0], [0, 0]]; B = [[1, 0], [0, 1]]; u_max = 100; gain = {gain}; }}\n\
             simulation {{ dt = {dt}; }}\n"
        ));
        let (w, d) = Wts::build(&m, &m.dynamics[0]);
        let names = pairs(&m, &w);
        assert!(
            !names.iter().any(|(a, b, _)| a == "big" && b == "side"),
            "gain {gain}, dt {dt}: {names:?}"
        );
        assert!(d.iter().any(|d| d.code.as_str() == "M0314"), "{d:?}");
        // big -> red is fine where the loop does not overshoot (at k dt = 1.5
        // it jumps past red's far side, and is left out too).
        if gain * dt <= 1.0 {
            assert!(names.iter().any(|(a, b, _)| a == "big" && b == "red"));
        }
    }
}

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
    let name = |r: missionc_compiler::model::RegionId| m.regions.get(r.0 as usize).name.to_string();
    w.transitions()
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
    for t in w.transitions() {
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
    for t in w.transitions() {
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
        .transitions()
        .find(|t| m.regions.get(t.from.0 as usize).name == "a")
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
    assert_eq!(w.len(), 4 * 100 * 99);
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

/// Brute force: the ordered pairs of regions whose boxes share a facet of
/// positive measure (equal on one axis's face, open overlap on the rest).
fn brute_pairs(m: &CheckedMission) -> Vec<(String, String)> {
    let mut out = Vec::new();
    for a in &m.regions {
        for b in &m.regions {
            let n = a.min.len();
            let shares = (0..n).any(|k| {
                (a.max[k] == b.min[k] || b.max[k] == a.min[k])
                    && (0..n)
                        .filter(|&q| q != k)
                        .all(|q| a.min[q] < b.max[q] && b.min[q] < a.max[q])
            });
            if shares {
                out.push((a.name.to_string(), b.name.to_string()));
            }
        }
    }
    out.sort();
    out
}

#[test]
fn grid_cells_are_neighbours_by_index_and_meet_other_regions_by_geometry() {
    // Grids of 1-5 cells a side in two and three dimensions, with boxes
    // around them (touching the boundary cells, across several, or apart),
    // a second grid beside the first, and cells of another resolution.
    let mut seed: u64 = 7;
    let mut next = |n: u64| {
        seed = seed.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1);
        (seed >> 33) % n
    };
    for case in 0..60 {
        let three = case % 3 == 2;
        let (nx, ny, nz) = (1 + next(5), 1 + next(5), 1 + next(3));
        let mut text = String::new();
        if three {
            text.push_str(&format!(
                "grid g = box [0, 0, 0] .. [{nx}, {ny}, {nz}] divide [{nx}, {ny}, {nz}];\n"
            ));
            text.push_str(&format!(
                "region e = box [{nx}, 0, 0] .. [{}, 1, 1];\n",
                nx + 1
            ));
            text.push_str("dynamics p { A = [[0, 0, 0], [0, 0, 0], [0, 0, 0]]; B = [[1, 0, 0], [0, 1, 0], [0, 0, 1]]; u_max = 100; gain = 2; }\n");
        } else {
            text.push_str(&format!(
                "grid g = box [0, 0] .. [{nx}, {ny}] divide [{nx}, {ny}];\n"
            ));
            // Below the grid, across a random run of its bottom cells.
            let x0 = next(nx);
            let x1 = x0 + 1 + next(nx - x0);
            text.push_str(&format!("region below = box [{x0}, -1] .. [{x1}, 0];\n"));
            // Left of it, half a cell off the grid's rows.
            text.push_str(&format!(
                "region left = box [-1, 0.5] .. [0, {}];\n",
                ny as f64 - 0.25
            ));
            // A finer grid to the right.
            text.push_str(&format!(
                "grid h = box [{nx}, 0] .. [{}, {ny}] divide [2, {}];\n",
                nx + 1,
                2 * ny
            ));
            // Apart from everything.
            text.push_str("region far = box [100, 100] .. [101, 101];\n");
            text.push_str(PLANT);
        }
        let m = mission(&text);
        assert!(!m.grids.is_empty(), "the grids are recorded as blocks");
        let (w, diags) = Wts::build(&m, &m.dynamics[0]);
        let mut got: Vec<(String, String)> =
            pairs(&m, &w).into_iter().map(|(a, b, _)| (a, b)).collect();
        got.sort();
        // Every facet pair is a transition, or was left out with a warning
        // naming it (the closed loop leaves both regions, as from the tall
        // `left` to a cell at its end); nothing else is a transition.
        let brute = brute_pairs(&m);
        for t in &got {
            assert!(
                brute.contains(t),
                "case {case}: {t:?} is no facet pair\n{text}"
            );
        }
        for (a, b) in brute.iter().filter(|t| !got.contains(t)) {
            let named = format!("from `{a}` to `{b}`");
            assert!(
                diags.iter().any(|d| d.message.contains(&named)),
                "case {case}: {a} -> {b} missing without a warning\n{text}"
            );
        }
    }
}

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic, missing_docs)]
//! With `A = 0` the WTS computes each transition's bound once per geometry
//! (half-widths and centre offset) and reuses it across a grid: every
//! duration must still be the one `transit_bound` gives for that very
//! pair, on a grid beside regions of other sizes, with a saturated
//! controller (the simulated bounds) and an unsaturated one (the closed
//! form).

use missionc_compiler::timing::{transit_bound, NominalLoop};
use missionc_compiler::wts::{Source, Wts};
use missionc_compiler::{check_with, Options};

fn check(u_max: f64) {
    let text = format!(
        "grid g = box [0, 0] .. [6, 4] divide [6, 4];
region wide = box [6, 0] .. [9, 2];
region tall = box [6, 2] .. [7, 5];
region low = box [0, -0.5] .. [2.5, 0];
dynamics p {{ A = [[0, 0], [0, 0]]; B = [[1, 0], [0, 1]]; u_max = {u_max}; gain = 3; }}
"
    );
    let c = check_with(&text, Options { feasibility: false });
    let m = c.mission.unwrap_or_else(|| panic!("{:?}", c.diagnostics));
    let plant = &m.dynamics[0];
    let (w, _) = Wts::build(&m, plant);
    let lp = NominalLoop::new(plant, m.simulation.dt).unwrap();
    let mut auto = 0;
    for t in w.transitions().filter(|t| t.source == Source::Auto) {
        let mut budget = usize::MAX;
        let b = transit_bound(&m, &lp, (t.from, t.to), &mut budget).unwrap();
        let want = b.samples.max(1) as f64 * m.simulation.dt * m.overapprox;
        assert_eq!(
            t.duration,
            want,
            "{} -> {}",
            m.regions.get(t.from.0 as usize).name,
            m.regions.get(t.to.0 as usize).name
        );
        auto += 1;
    }
    // 6×4 cells: 5·4 + 6·3 inner facets, plus wide, tall and low's.
    assert!(auto > 2 * (20 + 18), "{auto}");
}

#[test]
fn memoised_bounds_are_each_pairs_own_saturated() {
    check(0.5);
}

#[test]
fn memoised_bounds_are_each_pairs_own_unsaturated() {
    check(100.0);
}

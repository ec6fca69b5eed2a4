//! The §4 costs of a timed run of regions.

use super::Costs;
use missionc_compiler::model::{CheckedMission, RegionId};
use missionc_compiler::plan::{step_cost, Plan};
use missionc_compiler::tahd::{Step, Tahd};

pub(crate) fn of_plan(p: &Plan, h: f64) -> Costs {
    Costs {
        dc: p.dc,
        dd: p.dd,
        dh: h * p.dc + (1.0 - h) * p.dd,
    }
}

/// The §4 cost of a timed run of regions, by the agent's TAhd.
pub fn real_costs(
    m: &CheckedMission,
    tahd: &Tahd,
    visited: &[(RegionId, f64)],
    h: f64,
) -> Option<Costs> {
    real_costs_until(m, tahd, visited, h, None)
}

/// [`real_costs`] of a run that stops at `end` before it is accepted: the
/// last position lasts until `end`, so pending deadlines and an ongoing soft
/// `G` violation are charged up to it (§4).
pub fn real_costs_until(
    m: &CheckedMission,
    tahd: &Tahd,
    visited: &[(RegionId, f64)],
    h: f64,
    end: Option<f64>,
) -> Option<Costs> {
    let mut loc = tahd.initial();
    let (mut dc, mut dd) = (0.0, 0.0);
    for (j, &(r, t)) in visited.iter().enumerate() {
        loc = match tahd.step(loc, &|p| m.holds(p, r), t) {
            Step::To(l) => l,
            _ => return None,
        };
        let next = visited.get(j + 1).map(|v| v.1).or(end.filter(|&e| e > t));
        if let Some(t1) = next {
            let (c, d) = step_cost(tahd, loc, t, t1);
            dc += c;
            dd += d;
        }
    }
    Some(Costs {
        dc,
        dd,
        dh: h * dc + (1.0 - h) * dd,
    })
}

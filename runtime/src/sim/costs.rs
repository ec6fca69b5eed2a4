//! The §4 costs of a timed run of regions.

use super::Costs;
use missionc_compiler::model::RegionId;
use missionc_compiler::plan::{Plan, Product};

pub(crate) fn of_plan(p: &Plan, h: f64) -> Costs {
    Costs {
        dc: p.dc,
        dd: p.dd,
        dh: h * p.dc + (1.0 - h) * p.dd,
    }
}

/// The cost of a timed run of regions (§4, §12.4 for nested conjuncts),
/// read by the agent's product; `None` when the run breaks the hard part
/// or does not start in the agent's start region.
pub fn real_costs(product: &Product<'_>, visited: &[(RegionId, f64)], h: f64) -> Option<Costs> {
    real_costs_until(product, visited, h, None)
}

/// [`real_costs`] of a run that stops at `end` before it is accepted: the
/// last position lasts until `end`, so pending deadlines and an ongoing soft
/// `G` violation are charged up to it (§4).
pub fn real_costs_until(
    product: &Product<'_>,
    visited: &[(RegionId, f64)],
    h: f64,
    end: Option<f64>,
) -> Option<Costs> {
    let (&(first, t0), rest) = visited.split_first()?;
    if first != product.agent.start || t0 != 0.0 {
        return None;
    }
    let mut run = product.begin().ok()?;
    for &(r, t) in rest {
        run = product.advance(&run, r, t).ok()?;
    }
    if let Some(e) = end.filter(|&e| e > run.tau) {
        run = product.stay(&run, e);
    }
    let (dc, dd) = product.run_costs(&run, h);
    Some(Costs {
        dc,
        dd,
        dh: h * dc + (1.0 - h) * dd,
    })
}

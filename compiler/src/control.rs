//! The nominal controller of §9 (SEMANTICS.md) and the region centres it
//! steers to: below the timing model (`timing.rs`), the transition system
//! (`wts.rs`) and the runtime, which all drive with it.

use crate::model::{CheckedMission, Dynamics, RegionId};
use nalgebra::{DMatrix, DVector};

/// The nominal controller of §9 for one plant (the runtime drives agents
/// with it too).
pub struct Controller<'a> {
    plant: &'a Dynamics,
    b_pinv: DMatrix<f64>,
}

/// The centre of a region's box.
pub fn center(m: &CheckedMission, r: RegionId) -> DVector<f64> {
    let (min, max) = m.regions.bounds(r.0 as usize);
    DVector::from_iterator(min.len(), min.iter().zip(&max).map(|(a, b)| (a + b) / 2.0))
}

impl<'a> Controller<'a> {
    /// `None` unless `B` has full row rank.
    pub fn new(plant: &'a Dynamics) -> Option<Controller<'a>> {
        let b = &plant.b;
        let bbt = b * b.transpose();
        let inv = bbt.try_inverse()?;
        let b_pinv = b.transpose() * inv;
        // Full row rank: B B⁺ = I.
        let check = b * &b_pinv;
        let n = b.nrows();
        let ok = (0..n)
            .all(|i| (0..n).all(|j| (check[(i, j)] - if i == j { 1.0 } else { 0.0 }).abs() < 1e-9));
        ok.then_some(Controller { plant, b_pinv })
    }

    /// The plant it controls.
    pub fn plant(&self) -> &'a Dynamics {
        self.plant
    }

    /// `B⁺ = Bᵀ(BBᵀ)⁻¹`.
    pub fn b_pinv(&self) -> &DMatrix<f64> {
        &self.b_pinv
    }

    fn raw_input(&self, x: &DVector<f64>, goal: &DVector<f64>) -> DVector<f64> {
        let p = self.plant;
        &self.b_pinv * (-(&p.a * x) + (goal - x) * p.gain)
    }

    /// `u_r(x)` towards `goal`: `sat(B⁺(−A x + k (goal − x)))`.
    pub fn input(&self, x: &DVector<f64>, goal: &DVector<f64>) -> DVector<f64> {
        self.saturate(self.raw_input(x, goal))
    }

    fn saturate(&self, u: DVector<f64>) -> DVector<f64> {
        let m = self.plant.u_max;
        u.map(|v| v.clamp(-m, m))
    }
}

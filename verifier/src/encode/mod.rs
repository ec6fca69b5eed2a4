//! The encodings of SEMANTICS.md §11 as [`Problem`]s: one sampled step of
//! the mixed-initiative controller (κ-safety), the largest distance from
//! which a step can still be broken (the safe margin), the nominal closed
//! loop of a transition (the corridor), and bounded model checking from the
//! start along the plan (reachability).
//!
//! Every step is `x⁺ = A_d x + B_d (u_r + w)` with `w = κ u_h`: since
//! `|u_h|_∞ ≤ ū` and `κ ∈ [0, 1]`, the products `κ u_h` are exactly the `w`
//! with `|w|_∞ ≤ κ ū`, so the problem stays linear (`u_h = w / κ` is read back
//! from a model). `u_r = sat(K_x x + K_c c_g)` with `K_x = B⁺(−A − k I)`,
//! `K_c = k B⁺`, saturation per component as an `ite`. `d_t` is the ∞-norm
//! distance to the nearest forbidden box, so `d_t ≤ d_s` is "inside some box
//! grown by `d_s`" and `d_t ≥ d_s + ε` is "inside no box grown by `d_s + ε`
//! (open)": both linear.

use crate::smt::{Formula, Objective, Problem, Term, Var};
use missionc_compiler::timing::HUB;
use nalgebra::DMatrix;

mod bmc;
mod closed_loop;
mod corridor;
mod kappa;
mod sampled;
mod step;

pub use bmc::*;
use closed_loop::*;
pub use corridor::*;
pub use kappa::*;
pub use sampled::*;
pub use step::*;

/// An axis-aligned box with the name of its region.
#[derive(Clone, Debug, PartialEq)]
pub struct Bx {
    /// The region's name.
    pub name: String,
    /// Lower corner.
    pub lo: Vec<f64>,
    /// Upper corner.
    pub hi: Vec<f64>,
    /// Space outside every region: entering it breaks the hard part, but
    /// κ's `d_t` does not measure to it (eq. 6 measures to regions).
    pub outside: bool,
}

impl Bx {
    /// The centre.
    pub fn centre(&self) -> Vec<f64> {
        self.lo
            .iter()
            .zip(&self.hi)
            .map(|(a, b)| (a + b) / 2.0)
            .collect()
    }

    /// The region's hub: the box within [`HUB`] of its half-widths of its
    /// centre, where the runtime's controller turns from the centre of the
    /// region to the next region.
    pub fn hub(&self) -> Bx {
        let (lo, hi) = self
            .lo
            .iter()
            .zip(&self.hi)
            .map(|(a, b)| {
                let (c, w) = ((a + b) / 2.0, (b - a) / 2.0 * HUB);
                (c - w, c + w)
            })
            .unzip();
        Bx {
            name: format!("{} hub", self.name),
            lo,
            hi,
            outside: false,
        }
    }

    /// How deep `x` is inside the box in the ∞-norm (negative outside).
    pub fn depth(&self, x: &[f64]) -> f64 {
        (0..x.len())
            .map(|i| (x[i] - self.lo[i]).min(self.hi[i] - x[i]))
            .fold(f64::INFINITY, f64::min)
    }

    /// The box of `boxes` that `x` lies deepest in, if it lies within `g` of
    /// one: a corner shared by two boxes names the one `x` is strictly
    /// inside, whatever order the boxes come in.
    pub fn deepest<'a>(boxes: &'a [Bx], x: &[f64], g: f64) -> Option<&'a Bx> {
        boxes
            .iter()
            .map(|b| (b, b.depth(x)))
            .filter(|(_, d)| *d >= -g)
            .max_by(|a, b| a.1.total_cmp(&b.1))
            .map(|(b, _)| b)
    }

    /// Whether `x` lies in the closed box grown by `g`.
    pub fn contains(&self, x: &[f64], g: f64) -> bool {
        x.iter()
            .zip(self.lo.iter().zip(&self.hi))
            .all(|(v, (lo, hi))| *v >= lo - g && *v <= hi + g)
    }
}

/// `x ∈ b` grown by `g` (closed).
pub fn in_box(x: &[Var], b: &Bx, g: f64) -> Formula {
    in_box_terms(&terms(x), b, g)
}

/// [`in_box`] of terms.
pub(crate) fn in_box_terms(x: &[Term], b: &Bx, g: f64) -> Formula {
    Formula::and(x.iter().enumerate().flat_map(|(i, v)| {
        [
            v.clone().ge(Term::num(b.lo[i] - g)),
            v.clone().le(Term::num(b.hi[i] + g)),
        ]
    }))
}

pub(crate) fn terms(x: &[Var]) -> Vec<Term> {
    x.iter().map(|&v| Term::var(v)).collect()
}

/// `x` in the interior of `b` grown by `g`.
pub fn in_open_box(x: &[Var], b: &Bx, g: f64) -> Formula {
    Formula::and(x.iter().enumerate().flat_map(|(i, &v)| {
        [
            Term::var(v).gt(Term::num(b.lo[i] - g)),
            Term::var(v).lt(Term::num(b.hi[i] + g)),
        ]
    }))
}

/// `x` at least `d` (a term) from `b` in the ∞-norm, outside it.
pub(crate) fn clear_of(x: &[Var], b: &Bx, d: Var) -> Formula {
    Formula::or(x.iter().enumerate().flat_map(|(i, &v)| {
        [
            // x_i ≤ lo_i − d
            Term::lin([(1.0, v), (1.0, d)], 0.0).le(Term::num(b.lo[i])),
            // x_i ≥ hi_i + d
            Term::lin([(1.0, v), (-1.0, d)], 0.0).ge(Term::num(b.hi[i])),
        ]
    }))
}

//! One timing model for the planner, the verifier and the runtime
//! (docs/timing.md).
//!
//! Time in a run is region *entry*: the first sample of the runtime's
//! zero-order-hold loop (period `dt` of the mission's `simulation` block) that
//! lies in the next region's box. The nominal controller of an agent in
//! region `π_s` whose plan goes on to `π_g` is
//! `u = sat(B⁺(−A x + k (c − x)))` with the target `c = c_s` until the agent
//! has come within [`HUB`] of `π_s`'s half-widths of its centre (the *hub*),
//! then `c = c_g`. Passing the hub makes the time from entering `π_s` to
//! entering `π_g` nearly independent of where `π_s` was entered (a box's
//! boundary is the unit sphere of the norm `‖W⁻¹(x − c_s)‖∞`, `W` its
//! half-widths, so every entry point is as far from the hub), and so the one
//! weight per transition can be both an upper bound and tight.
//!
//! [`transit_bound`] proves that bound for the unsaturated loop. With
//! `B B⁺ = I` the error `e = x − c` of the sampled loop obeys `e⁺ = M e`,
//! `M = I − k Φ(dt)`, `Φ(s) = ∫_0^s e^{Aσ} dσ`, and also between samples
//! `e(s) = (I − k Φ(s)) e_n`. In the half-width-scaled coordinates
//! `z = W⁻¹ e`, `‖W⁻¹ M(s) W‖∞ ≤ |1 − k s| + k φ(ã, s)` with
//! `ã = ‖W⁻¹ A W‖∞` and `φ(a, s) = (e^{as} − 1 − as) / a`, a contraction for
//! every `s ∈ [0, dt]` when `k dt ≤ 1` and `e^{ã dt} ≤ 1 + 2 ã dt`. So the
//! continuous path stays in the scaled ball it starts in (phase 1 never
//! leaves `π_s`), the number of samples to the hub and to `π_g` is bounded by
//! powers of the contraction factor, and the path from the hub to `c_g`
//! stays within a computed distance `D` of the straight segment (`D = 0` for
//! `A = 0`), which is checked to cross the shared facet. The input is checked
//! unsaturated on the balls that contain the path (it is affine in `x`).
//! Where the analysis does not apply (saturation, coarse `dt`), the loop is
//! simulated from the corners and facet centres of `π_s` and the duration is
//! an estimate, reported as such.

use crate::control::{center, Controller};
use crate::model::{CheckedMission, Dynamics, Region, RegionId};
use crate::transition::{Source, Transition};
use nalgebra::{DMatrix, DVector};

/// Fraction of a region's half-widths around its centre that the nominal
/// controller reaches before it heads for the next region.
pub const HUB: f64 = 0.1;

/// The exact discretisation `x⁺ = A_d x + B_d u` of a plant at a sample
/// period, from one matrix exponential of the augmented matrix
/// `[[A, B], [0, 0]] Δt`, whose exponential is `[[A_d, B_d], [0, I]]`.
#[derive(Clone, Debug, PartialEq)]
pub struct Discretised {
    /// `e^{AΔt}`.
    pub ad: DMatrix<f64>,
    /// `∫_0^{Δt} e^{As} ds B`.
    pub bd: DMatrix<f64>,
    /// The sample period.
    pub dt: f64,
}

impl Discretised {
    /// Discretises `plant` at `dt` (positive, as `check` guarantees).
    pub fn new(plant: &Dynamics, dt: f64) -> Discretised {
        let (n, m) = (plant.a.nrows(), plant.b.ncols());
        let mut aug = DMatrix::zeros(n + m, n + m);
        aug.view_mut((0, 0), (n, n)).copy_from(&(&plant.a * dt));
        aug.view_mut((0, n), (n, m)).copy_from(&(&plant.b * dt));
        let e = aug.exp();
        Discretised {
            ad: e.view((0, 0), (n, n)).into_owned(),
            bd: e.view((0, n), (n, m)).into_owned(),
            dt,
        }
    }

    /// One sample: `A_d x + B_d u`.
    pub fn step(&self, x: &DVector<f64>, u: &DVector<f64>) -> DVector<f64> {
        &self.ad * x + &self.bd * u
    }
}

/// Whether `x` lies in the region's closed box.
pub fn inside(r: &Region, x: &DVector<f64>) -> bool {
    x.len() == r.min.len()
        && x.iter()
            .zip(r.min.iter().zip(&r.max))
            .all(|(v, (a, b))| v >= a && v <= b)
}

fn half_widths(r: &Region) -> Vec<f64> {
    r.min
        .iter()
        .zip(&r.max)
        .map(|(a, b)| ((b - a) / 2.0).max(f64::MIN_POSITIVE))
        .collect()
}

/// The parameters `[lo, hi]` of the segment `a + λ (b − a)`, `λ ∈ [0, 1]`,
/// inside a closed box, if any.
fn clip(r: &Region, a: &DVector<f64>, b: &DVector<f64>) -> Option<(f64, f64)> {
    let (mut lo, mut hi) = (0.0f64, 1.0f64);
    for k in 0..a.len() {
        let d = b[k] - a[k];
        if d == 0.0 {
            if a[k] < r.min[k] || a[k] > r.max[k] {
                return None;
            }
            continue;
        }
        let (t0, t1) = ((r.min[k] - a[k]) / d, (r.max[k] - a[k]) / d);
        lo = lo.max(t0.min(t1));
        hi = hi.min(t0.max(t1));
    }
    (lo <= hi).then_some((lo, hi))
}

/// Whether the segment from `a` to `b` lies in the union of two boxes: the
/// part in each convex box is an interval of the segment's parameter.
pub fn segment_in_union(r: &Region, q: &Region, a: &DVector<f64>, b: &DVector<f64>) -> bool {
    let covers = |(lo, hi): (f64, f64)| lo <= 0.0 && hi >= 1.0;
    match (clip(r, a, b), clip(q, a, b)) {
        (Some(i), Some(j)) => {
            covers(i)
                || covers(j)
                || (i.0 <= 0.0 && j.1 >= 1.0 && j.0 <= i.1)
                || (j.0 <= 0.0 && i.1 >= 1.0 && i.0 <= j.1)
        }
        (Some(i), None) | (None, Some(i)) => covers(i),
        (None, None) => false,
    }
}

/// `‖W⁻¹(x − c)‖∞` of a region: 1 on its boundary, 0 at its centre.
pub fn scaled_distance(r: &Region, x: &DVector<f64>) -> f64 {
    x.iter()
        .zip(r.min.iter().zip(&r.max))
        .map(|(v, (a, b))| {
            let w = ((b - a) / 2.0).max(f64::MIN_POSITIVE);
            (v - (a + b) / 2.0).abs() / w
        })
        .fold(0.0, f64::max)
}

/// The runtime's nominal loop of one plant: controller, discretisation and
/// the hub rule. The runtime drives agents with it and the transition system
/// bounds it, so the two cannot drift apart.
pub struct NominalLoop<'a> {
    /// The controller `sat(B⁺(−A x + k (c − x)))`.
    pub ctl: Controller<'a>,
    /// The zero-order hold at the mission's `dt`.
    pub disc: Discretised,
    /// `B⁺ A` and `B⁺ (A + k I)`: the input is `−B⁺A c − B⁺(A + kI) e` at
    /// `x = c + e` while unsaturated.
    drift: DMatrix<f64>,
    feedback: DMatrix<f64>,
}

/// What one nominal run from a point to the next region did.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Transit {
    /// Entered the next region after this many samples.
    Entered(usize),
    /// A sample left both regions after this many samples.
    Left(usize),
    /// Not entered within the step cap.
    Timeout,
}

impl<'a> NominalLoop<'a> {
    /// `None` unless `B` has full row rank.
    pub fn new(plant: &'a Dynamics, dt: f64) -> Option<NominalLoop<'a>> {
        let ctl = Controller::new(plant)?;
        let n = plant.a.nrows();
        let drift = ctl.b_pinv() * &plant.a;
        let feedback = ctl.b_pinv() * (&plant.a + DMatrix::identity(n, n) * plant.gain);
        Some(NominalLoop {
            ctl,
            disc: Discretised::new(plant, dt),
            drift,
            feedback,
        })
    }

    /// The target of the controller in `here` on the way to `next`: sets
    /// `hub` once `x` is within [`HUB`] of `here`'s centre (it stays set until
    /// the next region entry), and returns `c_here` before, `c_next` after.
    pub fn target(
        m: &CheckedMission,
        here: RegionId,
        next: RegionId,
        x: &DVector<f64>,
        hub: &mut bool,
    ) -> DVector<f64> {
        if !*hub && scaled_distance(&m.regions.get(here.0 as usize), x) <= HUB {
            *hub = true;
        }
        if *hub {
            center(m, next)
        } else {
            center(m, here)
        }
    }

    /// Runs the nominal loop (no human, no other agent) from `x` in `here`
    /// until its first sample in `next` and out of `here`, at most `cap`
    /// samples.
    pub fn transit(
        &self,
        m: &CheckedMission,
        (here, next): (RegionId, RegionId),
        x: &DVector<f64>,
        mut hub: bool,
        cap: usize,
    ) -> Transit {
        let (rh, rn) = (
            &m.regions.get(here.0 as usize),
            &m.regions.get(next.0 as usize),
        );
        let mut x = x.clone();
        for n in 1..=cap {
            let c = Self::target(m, here, next, &x, &mut hub);
            let u = self.ctl.input(&x, &c);
            let x1 = self.disc.step(&x, &u);
            let (in_h, in_n) = (inside(rh, &x1), inside(rn, &x1));
            // The chord between samples (the path itself when A = 0).
            let chord = segment_in_union(rh, rn, &x, &x1);
            x = x1;
            if !chord || !in_h && !in_n || !x.iter().all(|v| v.is_finite()) {
                return Transit::Left(n);
            }
            if in_n && !in_h {
                return Transit::Entered(n);
            }
        }
        Transit::Timeout
    }
}

/// Most samples [`first_steps`] simulates for one state; past it the
/// remaining transitions keep the transition system's bounds.
pub const FIRST_STEP_BUDGET: usize = 1_000_000;

/// The first-step durations from `x` in `here` (`hub`: whether it has
/// passed `here`'s hub since entering it): the nominal loop simulated to each
/// automatic neighbour, times `overapprox`, within [`FIRST_STEP_BUDGET`].
/// Explicit transitions keep their durations.
pub fn first_steps(
    m: &CheckedMission,
    outgoing: impl Iterator<Item = Transition>,
    lp: &NominalLoop<'_>,
    x: &DVector<f64>,
    here: RegionId,
    hub: bool,
) -> Vec<(RegionId, f64)> {
    let dt = lp.disc.dt;
    let mut budget = FIRST_STEP_BUDGET;
    outgoing
        .filter(|tr| tr.source == Source::Auto)
        .filter_map(|tr| {
            let cap = ((4.0 * tr.duration / dt) as usize + 100)
                .min(MAX_TRANSIT_SAMPLES)
                .min(budget);
            match lp.transit(m, (here, tr.to), x, hub, cap) {
                Transit::Entered(n) => {
                    budget -= n;
                    Some((tr.to, n as f64 * dt * m.overapprox))
                }
                Transit::Left(n) => {
                    budget -= n;
                    None
                }
                Transit::Timeout => {
                    budget -= cap;
                    None
                }
            }
        })
        .collect()
}

/// What [`transit_bound`] could show about the closed loop's path.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Path {
    /// Proven to stay in `π_s ∪ π_g`, samples and the path between them.
    Inside,
    /// Shown to leave `π_s ∪ π_g` (the transition is not in the WTS).
    Leaves,
    /// Not proven either way (the duration is an estimate).
    Unproven,
}

/// The number of samples from entering `π_s` to entering `π_g`, and what is
/// known of the path.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Bound {
    /// Samples: an upper bound when `proven`, else the largest simulated.
    pub samples: usize,
    /// The path.
    pub path: Path,
    /// Whether `samples` is a proven upper bound.
    pub proven: bool,
}

/// `(e^{as} − 1 − as) / a`, the norm of `Φ(s) − s I` for `‖A‖ ≤ a`.
fn phi(a: f64, s: f64) -> f64 {
    let x = a * s;
    if x < 1e-6 {
        a * s * s / 2.0 * (1.0 + x / 3.0 + x * x / 12.0)
    } else {
        (x.exp_m1() - x) / a
    }
}

/// The affine closed loop of one plant around one target box.
struct Scaled {
    /// Contraction factor of one sample in the box's scaled norm.
    rho: f64,
    /// `|1 − k dt|`.
    mu: f64,
    /// `k φ(ã, dt)`.
    nu: f64,
    /// The contraction also holds between samples.
    continuous: bool,
}

impl Scaled {
    fn new(plant: &Dynamics, w: &[f64], dt: f64) -> Scaled {
        let n = w.len();
        let a_tilde = (0..n)
            .map(|l| {
                (0..n)
                    .map(|k| plant.a[(l, k)].abs() * w[k] / w[l])
                    .sum::<f64>()
            })
            .fold(0.0, f64::max);
        let k = plant.gain;
        let mu = (1.0 - k * dt).abs();
        let nu = k * phi(a_tilde, dt);
        let continuous = k * dt <= 1.0 && (a_tilde * dt).exp() <= 1.0 + 2.0 * a_tilde * dt;
        Scaled {
            rho: mu + nu,
            mu,
            nu,
            continuous,
        }
    }

    /// Fewest samples `n` with `ρⁿ r < goal`, if `ρ < 1`.
    fn samples(&self, r: f64, goal: f64) -> Option<usize> {
        if self.rho.is_nan() || self.rho >= 1.0 || !r.is_finite() {
            return None;
        }
        if r < goal {
            return Some(0);
        }
        let mut n = ((goal / r).ln() / self.rho.ln()).ceil().max(0.0) as usize;
        // `powf`: `n` may pass `i32::MAX` at a tiny gain.
        while self.rho.powf(n as f64) * r >= goal {
            n += 1;
        }
        Some(n)
    }
}

/// `max over 1 ≤ n ≤ n_max of ρⁿ − μⁿ` for `0 ≤ μ ≤ ρ < 1`, in closed
/// form: the gap rises then falls (its derivative in `n` has one zero, at
/// `n* = ln(ln μ / ln ρ) / ln(ρ / μ)`), so the maximum is at the integer
/// next to `n*` or at an end.
pub(crate) fn max_power_gap(rho: f64, mu: f64, n_max: usize) -> f64 {
    let gap = |n: f64| rho.powf(n) - mu.powf(n);
    if n_max == 0 {
        return 0.0;
    }
    let top = n_max as f64;
    let mut candidates = vec![1.0, top];
    if mu > 0.0 && rho > mu && rho < 1.0 {
        let star = (mu.ln() / rho.ln()).ln() / (rho / mu).ln();
        if star.is_finite() {
            let s = star.clamp(1.0, top);
            candidates.extend([s.floor().max(1.0), s.ceil().min(top)]);
        }
    }
    candidates.into_iter().map(gap).fold(0.0, f64::max)
}

/// Whether `u` is within `u_max` on the scaled ball of radius `r` around `c`.
fn unsaturated(lp: &NominalLoop<'_>, c: &DVector<f64>, w: &[f64], r: f64) -> bool {
    let offset = &lp.drift * c;
    let u_max = lp.ctl.plant().u_max;
    (0..lp.feedback.nrows()).all(|l| {
        let spread: f64 = (0..w.len())
            .map(|k| lp.feedback[(l, k)].abs() * r * w[k])
            .sum();
        offset[l].abs() + spread <= u_max
    })
}

/// The axis along which `s` and `g` share a facet, and its coordinate.
fn shared_plane(s: &Region, g: &Region) -> Option<(usize, f64)> {
    (0..s.min.len()).find_map(|a| {
        if s.max[a] == g.min[a] {
            Some((a, s.max[a]))
        } else if s.min[a] == g.max[a] {
            Some((a, s.min[a]))
        } else {
            None
        }
    })
}

/// Whether every segment from the hub box `[lo, hi]` of `s` to `c_g`, widened by `d`
/// (per axis), crosses into `g` through the shared facet.
fn segments_cross_facet(
    s: &Region,
    g: &Region,
    (lo, hi): (&[f64], &[f64]),
    cg: &DVector<f64>,
    d: &[f64],
) -> bool {
    let n = s.min.len();
    if (0..n).any(|k| lo[k] - d[k] < s.min[k] || hi[k] + d[k] > s.max[k]) {
        return false;
    }
    let Some((a, p)) = shared_plane(s, g) else {
        return false;
    };
    (0..n).filter(|&l| l != a).all(|l| {
        let (flo, fhi) = (s.min[l].max(g.min[l]), s.max[l].min(g.max[l]));
        let (mut qmin, mut qmax) = (f64::INFINITY, f64::NEG_INFINITY);
        for xa in [lo[a], hi[a]] {
            let lambda = (p - xa) / (cg[a] - xa);
            for xl in [lo[l], hi[l]] {
                let q = xl + lambda * (cg[l] - xl);
                qmin = qmin.min(q);
                qmax = qmax.max(q);
            }
        }
        qmin - d[l] >= flo && qmax + d[l] <= fhi
    })
}

pub use missionc_diagnostics::limits::MAX_TRANSIT_SAMPLES;

/// Entry points the estimate simulates from: the corners (up to 2⁶ of them)
/// and the facet centres of the box, a little inside.
fn entry_points(r: &Region) -> Vec<DVector<f64>> {
    let n = r.min.len();
    let c: Vec<f64> = (0..n).map(|k| (r.min[k] + r.max[k]) / 2.0).collect();
    let w = half_widths(r);
    let shrink = 1.0 - 1e-9;
    let mut out = Vec::new();
    if n <= 6 {
        for bits in 0..(1u32 << n) {
            out.push(DVector::from_iterator(
                n,
                (0..n).map(|k| c[k] + if bits >> k & 1 == 1 { 1.0 } else { -1.0 } * w[k] * shrink),
            ));
        }
    }
    for k in 0..n {
        for sign in [-1.0, 1.0] {
            let mut x = c.clone();
            x[k] += sign * w[k] * shrink;
            out.push(DVector::from_vec(x));
        }
    }
    out
}

/// Why [`transit_bound`] has no duration.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum NoBound {
    /// The nominal loop does not reach `g` (the drift wins).
    Unreachable,
    /// The simulation budget ran out.
    Budget,
}

/// The samples from entering `s` (anywhere in its box) to entering `g`
/// under the nominal loop. `budget` counts simulated samples (the
/// estimate's cost).
pub fn transit_bound(
    m: &CheckedMission,
    lp: &NominalLoop<'_>,
    (s, g): (RegionId, RegionId),
    budget: &mut usize,
) -> Result<Bound, NoBound> {
    let plant = lp.ctl.plant();
    let (rs, rg) = (&m.regions.get(s.0 as usize), &m.regions.get(g.0 as usize));
    let (ws, wg) = (half_widths(rs), half_widths(rg));
    let (cs, cg) = (center(m, s), center(m, g));
    let dt = lp.disc.dt;
    let (ls, lg) = (Scaled::new(plant, &ws, dt), Scaled::new(plant, &wg, dt));
    // Scaled distance from the hub box of `s` to `c_g`, in `g`'s half-widths.
    let r = (0..ws.len())
        .map(|k| ((cs[k] - cg[k]).abs() + HUB * ws[k]) / wg[k])
        .fold(0.0, f64::max);
    let phase1 = ls.samples(1.0, HUB + 1e-12);
    let phase2 = lg.samples(r, 1.0);
    let linear = unsaturated(lp, &cs, &ws, 1.0) && unsaturated(lp, &cg, &wg, r.max(1.0));
    if let (Some(n1), Some(n2), true, true, true) =
        (phase1, phase2, linear, ls.continuous, lg.continuous)
    {
        // Deviation of the path from the straight segment to `c_g`.
        // max over n ≤ n₂ of ρⁿ − μⁿ (0 when A = 0, where ρ = μ).
        let dev = if lg.nu > 0.0 {
            max_power_gap(lg.rho, lg.mu, n2)
        } else {
            0.0
        };
        let d = r * (dev + lg.nu);
        let widen: Vec<f64> = wg.iter().map(|w| d * w).collect();
        let (lo, hi): (Vec<f64>, Vec<f64>) = (0..ws.len())
            .map(|k| (cs[k] - HUB * ws[k], cs[k] + HUB * ws[k]))
            .unzip();
        let hub = (lo.as_slice(), hi.as_slice());
        let path = if segments_cross_facet(rs, rg, hub, &cg, &widen) {
            Path::Inside
        } else if !segments_cross_facet(rs, rg, hub, &cg, &vec![0.0; widen.len()]) {
            Path::Leaves
        } else {
            Path::Unproven
        };
        return Ok(Bound {
            samples: n1 + n2,
            path,
            proven: true,
        });
    }
    // Outside the analysis: simulate from the corners and facet centres.
    let mut worst = 0usize;
    let mut leaves = false;
    for x in entry_points(rs) {
        if *budget == 0 {
            return Err(NoBound::Budget);
        }
        let cap = MAX_TRANSIT_SAMPLES.min(*budget);
        match lp.transit(m, (s, g), &x, false, cap) {
            Transit::Entered(n) => {
                *budget -= n;
                worst = worst.max(n);
            }
            Transit::Left(n) => {
                *budget -= n;
                leaves = true;
            }
            Transit::Timeout => {
                *budget -= cap;
                return Err(if *budget == 0 {
                    NoBound::Budget
                } else {
                    NoBound::Unreachable
                });
            }
        }
    }
    if worst == 0 {
        // No entry point reached `g`: the drift wins, not a corridor issue.
        return Err(NoBound::Unreachable);
    }
    Ok(Bound {
        samples: worst + worst.div_ceil(20) + 1,
        path: if leaves { Path::Leaves } else { Path::Unproven },
        proven: false,
    })
}

/// The samples from anywhere in `s`'s box to entering `g` when the
/// controller heads for `c_g` at once (the hub rule's second phase, which a
/// human's push switches to): fewest `n` with `ρ_gⁿ R < 1`, `R` the largest
/// scaled distance from a point of `s` to `c_g` in `g`'s half-widths.
/// `None` where the analysis of [`transit_bound`] does not apply.
pub fn direct_bound(
    m: &CheckedMission,
    lp: &NominalLoop<'_>,
    (s, g): (RegionId, RegionId),
) -> Option<usize> {
    let plant = lp.ctl.plant();
    let (rs, rg) = (&m.regions.get(s.0 as usize), &m.regions.get(g.0 as usize));
    let (ws, wg) = (half_widths(rs), half_widths(rg));
    let (cs, cg) = (center(m, s), center(m, g));
    let lg = Scaled::new(plant, &wg, lp.disc.dt);
    let r = (0..ws.len())
        .map(|k| ((cs[k] - cg[k]).abs() + ws[k]) / wg[k])
        .fold(0.0, f64::max);
    (lg.continuous && unsaturated(lp, &cg, &wg, r.max(1.0)))
        .then(|| lg.samples(r, 1.0))
        .flatten()
}

/// A proven bound on the time from anywhere in `π_s`'s box, in either phase
/// of the hub rule, to entering `π_g` under the nominal loop: the longer of
/// the transition's duration (from anywhere towards the hub, then on) and
/// [`direct_bound`], times `overapprox`. What the deadline-aware κ counts on
/// once the human has no say (SEMANTICS.md §10). `None` for an explicit
/// duration or where the duration is an estimate.
pub fn any_entry_bound(m: &CheckedMission, lp: &NominalLoop<'_>, tr: &Transition) -> Option<f64> {
    if tr.source != Source::Auto {
        return None;
    }
    // No budget: only the closed form, never a simulated estimate.
    let mut budget = 0;
    let b = transit_bound(m, lp, (tr.from, tr.to), &mut budget).ok()?;
    if !b.proven {
        return None;
    }
    let direct = direct_bound(m, lp, (tr.from, tr.to))?;
    Some(b.samples.max(direct) as f64 * lp.disc.dt * m.overapprox)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn region(min: [f64; 2], max: [f64; 2]) -> Region<'static> {
        Region {
            name: Default::default(),
            min: min.into_iter().collect(),
            max: max.into_iter().collect(),
            labels: &[],
            span: Default::default(),
        }
    }

    #[test]
    fn segments_in_two_boxes_against_dense_sampling() {
        let (r, q) = (
            region([0.0, 0.0], [1.0, 1.0]),
            region([1.0, 0.0], [2.0, 0.5]),
        );
        let mut seed = 7u64;
        let mut next = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64 * 2.4 - 0.2
        };
        for _ in 0..2000 {
            let a = DVector::from_vec(vec![next(), next() / 2.0]);
            let b = DVector::from_vec(vec![next(), next() / 2.0]);
            let dense = (0..=2000).all(|i| {
                let x = &a + (&b - &a) * (f64::from(i) / 2000.0);
                inside(&r, &x) || inside(&q, &x)
            });
            assert_eq!(segment_in_union(&r, &q, &a, &b), dense, "{a} {b}");
        }
    }

    #[test]
    fn phi_is_the_series_tail() {
        for (a, s) in [(2.0f64, 1e-3f64), (0.5, 0.1), (3.0, 0.4), (1e-9, 1.0)] {
            let series: f64 = (2..30)
                .map(|n| a.powi(n - 1) * s.powi(n) / (1..=n).map(f64::from).product::<f64>())
                .sum();
            assert!(
                (phi(a, s) - series).abs() <= 1e-12 * series.max(1e-300),
                "{a} {s}"
            );
        }
    }

    #[test]
    fn the_closed_form_power_gap_is_the_loops_maximum() {
        // Brute force over every n against the closed form, on a grid of
        // contraction factors and lengths.
        for &rho in &[0.1, 0.5, 0.9, 0.99, 0.999_9] {
            for &frac in &[0.0, 0.3, 0.9, 0.999] {
                let mu = rho * frac;
                for &n_max in &[0usize, 1, 2, 7, 100, 5_000] {
                    let (mut rn, mut mn, mut want) = (1.0f64, 1.0f64, 0.0f64);
                    for _ in 0..n_max {
                        rn *= rho;
                        mn *= mu;
                        want = want.max(rn - mn);
                    }
                    let got = max_power_gap(rho, mu, n_max);
                    assert!(
                        (got - want).abs() <= 1e-12 * want.max(1.0),
                        "{rho} {mu} {n_max}: {got} vs {want}"
                    );
                }
            }
        }
    }
}

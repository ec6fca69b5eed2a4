//! The weighted transition system of a mission for one plant (SEMANTICS.md
//! §1, §9): states are the regions, transitions are the explicit ones and,
//! with `adjacency auto`, every pair of boxes that share a facet, with a
//! duration from the nominal closed loop.
//!
//! Facet-sharing pairs are found by hashing each box's faces by (axis,
//! coordinate) and matching the boxes on the two sides of each hyperplane by
//! a sort on another axis, never by testing all pairs. Durations: the
//! nominal controller `u = sat(B⁺(−A x + k (c_g − x)))` makes the closed loop
//! `ẋ = k (c_g − x)` wherever it is unsaturated, and `u` is affine along the
//! segment from `c_s` to `c_g`, so when it is within bounds at both ends the
//! time to come within the tolerance of `c_g` is `ln(‖c_s − c_g‖∞ / tol) / k`
//! exactly. Otherwise the saturated closed loop is integrated with RK4
//! (nalgebra). The result is multiplied by the mission's `overapprox`.

use crate::model::{CheckedMission, Dynamics, RegionId};
use missionc_diagnostics::{Code, Diagnostic};
use nalgebra::{DMatrix, DVector};
use std::collections::HashMap;

/// Where a transition comes from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Source {
    /// A `transition` item.
    Explicit,
    /// Facet adjacency, duration from the dynamics.
    Auto,
}

impl Source {
    /// `"explicit"` or `"auto"`.
    pub fn as_str(self) -> &'static str {
        match self {
            Source::Explicit => "explicit",
            Source::Auto => "auto",
        }
    }
}

/// One transition `π → π'` with its duration.
#[derive(Clone, Debug, PartialEq)]
pub struct Transition {
    /// Source region.
    pub from: RegionId,
    /// Target region.
    pub to: RegionId,
    /// Duration (positive).
    pub duration: f64,
    /// Explicit or automatic.
    pub source: Source,
}

/// The WTS: regions and transitions, with outgoing lists per region.
#[derive(Clone, Debug)]
pub struct Wts {
    /// Transitions, sorted by (from, to).
    pub transitions: Vec<Transition>,
    /// `out[r]`: indices into `transitions` of the transitions leaving `r`.
    out: Vec<std::ops::Range<usize>>,
}

/// Fraction of the target's smallest half-width within which the agent
/// counts as arrived at its centre.
pub const ARRIVAL_TOLERANCE: f64 = 0.1;

/// Most RK4 steps spent on one saturated transition.
pub const MAX_INTEGRATION_STEPS: usize = 50_000;

/// Most RK4 steps spent on one transition system; past it the remaining
/// saturated transitions are a diagnostic, not a hang.
pub const MAX_INTEGRATION_BUDGET: usize = 2_000_000;

impl Wts {
    /// Transitions leaving a region.
    pub fn outgoing(&self, r: RegionId) -> &[Transition] {
        let range = self.out.get(r.0 as usize).cloned().unwrap_or(0..0);
        &self.transitions[range]
    }

    /// Builds the WTS of the mission for a plant. Warnings (a closed loop
    /// that leaves `π_s ∪ π_g`, a target it cannot reach) and errors (`B`
    /// not of full row rank with automatic transitions) are returned beside.
    pub fn build(m: &CheckedMission, plant: &Dynamics) -> (Wts, Vec<Diagnostic>) {
        let mut diags = Vec::new();
        let mut map: HashMap<(u32, u32), Transition> = HashMap::new();
        if m.adjacency_auto && m.regions.len() > 1 {
            let pairs = facet_pairs(m);
            if !pairs.is_empty() {
                match Controller::new(plant) {
                    None => diags.push(
                        Diagnostic::new(
                            Code::RankDeficientInput,
                            plant.span,
                            format!("`B` of dynamics `{}` does not have full row rank", plant.name),
                        )
                        .label("automatic transitions need B B^T invertible")
                        .help("give durations with `transition A -> B : d;` and `adjacency explicit;`"),
                    ),
                    Some(ctl) => {
                        let mut budget = MAX_INTEGRATION_BUDGET;
                        'pairs: for (a, b) in pairs {
                            for (s, g) in [(a, b), (b, a)] {
                                if budget == 0 {
                                    diags.push(
                                        Diagnostic::new(
                                            Code::IntegrationBudget,
                                            plant.span,
                                            format!(
                                                "computing the transition durations of dynamics `{}` needs more than {MAX_INTEGRATION_BUDGET} integration steps",
                                                plant.name
                                            ),
                                        )
                                        .help("raise `u_max` so the nominal controller is not saturated, or give the transitions explicitly"),
                                    );
                                    break 'pairs;
                                }
                                match ctl.duration(m, s, g, &mut budget) {
                                    Ok((d, leaves)) => {
                                        if leaves {
                                            diags.push(corridor_warning(m, s, g, plant));
                                        }
                                        map.insert(
                                            (s.0, g.0),
                                            Transition {
                                                from: s,
                                                to: g,
                                                duration: d * m.overapprox,
                                                source: Source::Auto,
                                            },
                                        );
                                    }
                                    Err(()) => diags.push(unreachable_warning(m, s, g, plant)),
                                }
                            }
                        }
                    }
                }
            }
        }
        for t in &m.transitions {
            map.insert(
                (t.from.0, t.to.0),
                Transition {
                    from: t.from,
                    to: t.to,
                    duration: t.duration,
                    source: Source::Explicit,
                },
            );
        }
        let mut transitions: Vec<Transition> = map.into_values().collect();
        transitions.sort_by_key(|t| (t.from, t.to));
        let mut out = vec![0..0; m.regions.len()];
        let mut i = 0;
        while i < transitions.len() {
            let from = transitions[i].from.0 as usize;
            let start = i;
            while i < transitions.len() && transitions[i].from.0 as usize == from {
                i += 1;
            }
            out[from] = start..i;
        }
        (Wts { transitions, out }, diags)
    }
}

fn corridor_warning(m: &CheckedMission, s: RegionId, g: RegionId, plant: &Dynamics) -> Diagnostic {
    let (rs, rg) = (&m.regions[s.0 as usize], &m.regions[g.0 as usize]);
    Diagnostic::new(
        Code::LeavesCorridor,
        rs.span,
        format!(
            "the nominal closed loop from `{}` to `{}` leaves both regions",
            rs.name, rg.name
        ),
    )
    .label("from here")
    .with(rg.span, "to here")
    .with(plant.span, "with these dynamics")
    .help("the transition is kept; split the regions or give the transition explicitly")
}

fn unreachable_warning(
    m: &CheckedMission,
    s: RegionId,
    g: RegionId,
    plant: &Dynamics,
) -> Diagnostic {
    let (rs, rg) = (&m.regions[s.0 as usize], &m.regions[g.0 as usize]);
    Diagnostic::new(
        Code::TransitionUnreachable,
        rs.span,
        format!(
            "the nominal controller cannot drive the agent from `{}` to `{}`",
            rs.name, rg.name
        ),
    )
    .label("from here")
    .with(rg.span, "to here")
    .with(
        plant.span,
        "the input bound `u_max` is too small for these dynamics here",
    )
    .help("the automatic transition is left out; raise `u_max` or give the transition explicitly")
}

fn key(x: f64) -> u64 {
    // -0.0 and 0.0 are the same hyperplane.
    (x + 0.0).to_bits()
}

fn overlap_open(a0: f64, a1: f64, b0: f64, b1: f64) -> bool {
    a0 < b1 && b0 < a1
}

/// Unordered pairs of regions sharing a facet of positive measure.
fn facet_pairs(m: &CheckedMission) -> Vec<(RegionId, RegionId)> {
    let n = m.dimension;
    let mut pairs = Vec::new();
    for k in 0..n {
        // Boxes by the hyperplane of their upper and lower face on axis k.
        let mut upper: HashMap<u64, Vec<usize>> = HashMap::new();
        let mut lower: HashMap<u64, Vec<usize>> = HashMap::new();
        for (i, r) in m.regions.iter().enumerate() {
            upper.entry(key(r.max[k])).or_default().push(i);
            lower.entry(key(r.min[k])).or_default().push(i);
        }
        let j = if n > 1 { (k + 1) % n } else { k };
        for (plane, below) in &upper {
            let Some(above) = lower.get(plane) else {
                continue;
            };
            if n == 1 {
                for &a in below {
                    for &b in above {
                        pairs.push((RegionId(a as u32), RegionId(b as u32)));
                    }
                }
                continue;
            }
            // Match by a sort on axis j, then check the remaining axes.
            let mut bs: Vec<usize> = above.clone();
            bs.sort_by(|&x, &y| m.regions[x].min[j].total_cmp(&m.regions[y].min[j]));
            let reach = bs
                .iter()
                .map(|&b| m.regions[b].max[j] - m.regions[b].min[j])
                .fold(0.0, f64::max);
            for &a in below {
                let ra = &m.regions[a];
                let from = bs.partition_point(|&b| m.regions[b].min[j] < ra.min[j] - reach);
                for &b in &bs[from..] {
                    let rb = &m.regions[b];
                    if rb.min[j] >= ra.max[j] {
                        break;
                    }
                    let shares = (0..n)
                        .filter(|&q| q != k)
                        .all(|q| overlap_open(ra.min[q], ra.max[q], rb.min[q], rb.max[q]));
                    if shares {
                        pairs.push((RegionId(a as u32), RegionId(b as u32)));
                    }
                }
            }
        }
    }
    pairs.sort_unstable();
    pairs.dedup();
    pairs
}

/// The nominal controller of §9 for one plant (the runtime drives agents
/// with it too).
pub struct Controller<'a> {
    plant: &'a Dynamics,
    b_pinv: DMatrix<f64>,
}

/// The centre of a region's box.
pub fn center(m: &CheckedMission, r: RegionId) -> DVector<f64> {
    let reg = &m.regions[r.0 as usize];
    DVector::from_iterator(
        reg.min.len(),
        reg.min.iter().zip(&reg.max).map(|(a, b)| (a + b) / 2.0),
    )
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

    /// Duration from `c_s` until within the tolerance of `c_g`, and whether
    /// the closed loop leaves `π_s ∪ π_g`; `Err` if it never arrives.
    fn duration(
        &self,
        m: &CheckedMission,
        s: RegionId,
        g: RegionId,
        budget: &mut usize,
    ) -> Result<(f64, bool), ()> {
        let (cs, cg) = (center(m, s), center(m, g));
        let rg = &m.regions[g.0 as usize];
        let half = rg
            .min
            .iter()
            .zip(&rg.max)
            .map(|(a, b)| (b - a) / 2.0)
            .fold(f64::INFINITY, f64::min);
        let tol = ARRIVAL_TOLERANCE * half;
        let dist = (&cs - &cg).amax();
        if dist <= tol {
            return Ok((f64::MIN_POSITIVE, false));
        }
        let umax = self.plant.u_max;
        let within = |u: &DVector<f64>| u.amax() <= umax;
        if within(&self.raw_input(&cs, &cg)) && within(&self.raw_input(&cg, &cg)) {
            let t = (dist / tol).ln() / self.plant.gain;
            return Ok((t, !segment_inside(m, s, g, &cs, &cg)));
        }
        self.integrate(m, (s, g), (&cs, &cg), tol, budget)
    }

    fn integrate(
        &self,
        m: &CheckedMission,
        (s, g): (RegionId, RegionId),
        (cs, cg): (&DVector<f64>, &DVector<f64>),
        tol: f64,
        budget: &mut usize,
    ) -> Result<(f64, bool), ()> {
        let p = self.plant;
        let f = |x: &DVector<f64>| -> DVector<f64> {
            let u = self.saturate(self.raw_input(x, cg));
            &p.a * x + &p.b * u
        };
        let dt = (0.01 / p.gain).min(1e-3);
        let mut x = cs.clone();
        let mut leaves = false;
        let start = (cs - cg).amax();
        for step in 0..MAX_INTEGRATION_STEPS {
            let d = (&x - cg).amax();
            if d <= tol {
                return Ok((step as f64 * dt, leaves));
            }
            // Diverging (the drift wins) or out of budget: no arrival.
            if !d.is_finite() || d > 10.0 * start || *budget == 0 {
                return Err(());
            }
            *budget -= 1;
            let k1 = f(&x);
            let k2 = f(&(&x + &k1 * (dt / 2.0)));
            let k3 = f(&(&x + &k2 * (dt / 2.0)));
            let k4 = f(&(&x + &k3 * dt));
            x += (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (dt / 6.0);
            leaves |= !inside(m, s, &x) && !inside(m, g, &x);
        }
        Err(())
    }
}

fn inside(m: &CheckedMission, r: RegionId, x: &DVector<f64>) -> bool {
    let reg = &m.regions[r.0 as usize];
    x.iter()
        .zip(reg.min.iter().zip(&reg.max))
        .all(|(v, (a, b))| *v >= a - 1e-12 && *v <= b + 1e-12)
}

/// Whether the segment `cs → cg` stays in `π_s ∪ π_g`: the part in each
/// convex box is an interval of the segment's parameter, so it is covered iff
/// the interval in `π_g` starts before the one in `π_s` ends.
fn segment_inside(
    m: &CheckedMission,
    s: RegionId,
    g: RegionId,
    cs: &DVector<f64>,
    cg: &DVector<f64>,
) -> bool {
    let clip = |r: RegionId| -> Option<(f64, f64)> {
        let reg = &m.regions[r.0 as usize];
        let (mut lo, mut hi) = (0.0f64, 1.0f64);
        for k in 0..cs.len() {
            let d = cg[k] - cs[k];
            if d.abs() < 1e-15 {
                if cs[k] < reg.min[k] - 1e-12 || cs[k] > reg.max[k] + 1e-12 {
                    return None;
                }
                continue;
            }
            let (t0, t1) = ((reg.min[k] - cs[k]) / d, (reg.max[k] - cs[k]) / d);
            lo = lo.max(t0.min(t1));
            hi = hi.min(t0.max(t1));
        }
        (lo <= hi + 1e-12).then_some((lo, hi))
    };
    match (clip(s), clip(g)) {
        (Some((_, s_hi)), Some((g_lo, _))) => g_lo <= s_hi + 1e-9,
        _ => false,
    }
}

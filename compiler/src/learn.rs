//! Learning the human preference `h` from the run a human steered
//! (Problem 2, Algorithm 2, SEMANTICS.md §6).
//!
//! `Cost*(h)`, the least cost of the plans that extend the run followed so
//! far, is the lower envelope of the lines `h·dc + (1 − h)·dd` of those
//! plans: concave and piecewise linear. Eq. 3 asks for the `h` minimising
//! `Σ_i p(Cost*(h) − Cost_i(h))` over the earlier suggested plans `i`, with
//! `p(x) = x` for `x ≤ 0` and `∞` otherwise. The grid learner evaluates it at
//! `h = 0, δ, 2δ, …, 1` (one search each); the exact learner finds the
//! envelope's breakpoints by parametric search and evaluates the objective at
//! the breakpoints and the ends of the feasible intervals, where its minimum
//! lies because every term is linear between breakpoints.

use crate::model::{Agent, CheckedMission, Prior, RegionId};
use crate::plan::{Plan, Product, Search, Start};
use missionc_diagnostics::{Code, Diagnostic};

/// Which learner.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Learner {
    /// Parametric search on the envelope (default).
    Exact,
    /// Algorithm 2 as written, on the grid `0, δ, …, 1`.
    Grid,
}

impl Learner {
    /// `"exact"` or `"grid"`.
    pub fn as_str(self) -> &'static str {
        match self {
            Learner::Exact => "exact",
            Learner::Grid => "grid",
        }
    }
}

/// A plan's cost line: `Cost(r, h) = h·dc + (1 − h)·dd`.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Line {
    /// `dc` of the plan.
    pub dc: f64,
    /// `dd` of the plan.
    pub dd: f64,
}

impl Line {
    /// The cost at `h`.
    pub fn at(self, h: f64) -> f64 {
        h * self.dc + (1.0 - h) * self.dd
    }
}

/// One segment of the envelope: on `[h_from, h_to]` the plan with these
/// costs is optimal.
#[derive(Clone, Debug, PartialEq)]
pub struct Segment {
    /// Left end.
    pub h_from: f64,
    /// Right end.
    pub h_to: f64,
    /// The optimal plan's line.
    pub line: Line,
    /// The plan.
    pub plan: Plan,
}

/// The result of one learning step.
#[derive(Clone, Debug)]
pub struct Learned {
    /// The estimate before.
    pub previous_h: f64,
    /// The new estimate (`previous_h` when no `h` is consistent).
    pub h: f64,
    /// Whether some `h` satisfies eq. 3 with finite cost.
    pub consistent: bool,
    /// Searches run.
    pub searches: usize,
    /// The envelope of `Cost*` over `[0, 1]`.
    pub envelope: Vec<Segment>,
    /// The plan for the new `h` from the current state (eq. 4).
    pub plan: Plan,
}

const EPS: f64 = 1e-9;

/// The product state after following `regions` from the agent's start, with
/// the accrued time and costs (the run `r^{t,0}`); also the timed run.
pub fn follow(
    product: &Product<'_>,
    regions: &[RegionId],
) -> Result<(Start, Vec<(RegionId, f64)>), String> {
    let mut cur = product
        .begin()
        .map_err(|_| "the start region violates the hard specification")?;
    let m = product.mission;
    let name = |r: RegionId| m.regions.get(r.0 as usize).name.clone();
    let Some((&first, rest)) = regions.split_first() else {
        return Err("the followed run is empty".into());
    };
    if first != product.agent.start {
        return Err(format!(
            "the followed run starts in `{}`, not the start region `{}`",
            name(first),
            name(product.agent.start)
        ));
    }
    let mut run = vec![(first, 0.0)];
    for (i, &r) in rest.iter().enumerate() {
        let Some(t) = product.wts.outgoing(cur.state.region).find(|t| t.to == r) else {
            return Err(format!(
                "there is no transition from `{}` to `{}`",
                name(cur.state.region),
                name(r)
            ));
        };
        let arrive = cur.tau + product.duration(&t, i == 0);
        cur = match product.advance(&cur, r, arrive) {
            Ok(next) => next,
            Err(crate::plan::Broken::Flat(i)) => {
                return Err(format!(
                    "entering `{}` at {arrive:.4} violates hard subformula `{}`",
                    name(r),
                    product.tahd.monitors[i].sub.text
                ))
            }
            Err(crate::plan::Broken::Nested) => {
                return Err(format!(
                    "entering `{}` at {arrive:.4} violates the nested hard part",
                    name(r)
                ))
            }
            Err(crate::plan::Broken::Overflow(_)) => {
                return Err("reading this run goes past a limit of the nested obligations".into())
            }
            Err(crate::plan::Broken::Unreachable) => {
                return Err("the automaton cannot follow this run".into())
            }
        };
        run.push((r, arrive));
    }
    Ok((cur, run))
}

/// Prior density at `h` (up to a constant).
fn density(prior: Prior, h: f64) -> f64 {
    match prior {
        Prior::Uniform => 1.0,
        Prior::Beta(a, b) => {
            let h = h.clamp(1e-12, 1.0 - 1e-12);
            ((a - 1.0) * h.ln() + (b - 1.0) * (1.0 - h).ln()).exp()
        }
    }
}

/// Eq. 3's objective at `h`: `None` when some term is `+∞`.
fn objective(star: f64, earlier: &[Line], h: f64) -> Option<f64> {
    let mut sum = 0.0;
    for l in earlier {
        let x = star - l.at(h);
        if x > EPS {
            return None;
        }
        sum += x.min(0.0);
    }
    Some(sum)
}

/// The points of `[lo, hi]` where the tie rule can pick: the prior's mode
/// (the density of a beta prior is unimodal or monotone there) and the
/// current estimate, clamped into the interval, and its ends.
fn tie_points(prior: Prior, current: f64, lo: f64, hi: f64) -> Vec<f64> {
    let mut v = vec![lo, hi, current.clamp(lo, hi)];
    if let Prior::Beta(a, b) = prior {
        if a > 1.0 && b > 1.0 {
            v.push(((a - 1.0) / (a + b - 2.0)).clamp(lo, hi));
        }
    }
    v
}

/// Picks among candidate `(h, objective)` pairs: the least objective, then
/// the highest prior density, then the closest to the current estimate.
fn choose(cands: &[(f64, f64)], prior: Prior, current: f64) -> Option<f64> {
    let best = cands.iter().map(|c| c.1).fold(f64::INFINITY, f64::min);
    let mut tied: Vec<f64> = cands
        .iter()
        .filter(|c| c.1 <= best + EPS)
        .map(|c| c.0)
        .collect();
    tied.sort_by(|a, b| {
        density(prior, *b)
            .total_cmp(&density(prior, *a))
            .then((a - current).abs().total_cmp(&(b - current).abs()))
            .then(a.total_cmp(b))
    });
    tied.first().copied()
}

/// One learning step: `earlier` are the lines of the plans suggested before
/// (the initial plan first), `from` the state after the followed run.
pub fn learn(
    product: &Product<'_>,
    from: &Start,
    earlier: &[Line],
    learner: Learner,
) -> Result<Learned, Diagnostic> {
    let agent: &Agent = product.agent;
    let pref = agent.preference;
    let mut searches = 0usize;
    let plan_at = |h: f64| -> Result<Plan, Diagnostic> {
        product.plan(from, h, Search::Exact).map_err(|_| {
            Diagnostic::new(
                Code::NoAcceptingState,
                agent.span,
                format!("no plan of agent `{}` extends the followed run", agent.name),
            )
            .help("the human steered the agent where the specification can no longer be met")
        })
    };
    let envelope = match learner {
        Learner::Exact => {
            let mut solve = |h: f64| -> Result<Plan, Diagnostic> {
                searches += 1;
                plan_at(h)
            };
            let p0 = solve(0.0)?;
            let p1 = solve(1.0)?;
            let mut segs = Vec::new();
            refine(&mut solve, (0.0, p0), (1.0, p1), &mut segs, 0)?;
            merge(segs)
        }
        Learner::Grid => {
            let n = (1.0 / pref.step).floor() as usize;
            let mut hs: Vec<f64> = (0..=n)
                .map(|i| i as f64 * pref.step)
                .filter(|h| *h < 1.0 - EPS)
                .collect();
            hs.push(1.0);
            // The grid's values of h are independent searches: on every
            // core (each with the search's own memory budget), taken in
            // order after.
            let plans: Vec<Result<Plan, Diagnostic>> = {
                use rayon::prelude::*;
                hs.par_iter().map(|&h| plan_at(h)).collect()
            };
            searches += hs.len();
            let mut segs: Vec<Segment> = Vec::new();
            for (&h, p) in hs.iter().zip(plans) {
                let p = p?;
                let line = Line { dc: p.dc, dd: p.dd };
                match segs.last_mut() {
                    Some(s)
                        if (s.line.dc - line.dc).abs() < EPS
                            && (s.line.dd - line.dd).abs() < EPS =>
                    {
                        s.h_to = h
                    }
                    _ => segs.push(Segment {
                        h_from: h,
                        h_to: h,
                        line,
                        plan: p,
                    }),
                }
            }
            // Grid segments meet halfway between their grid points.
            for i in 1..segs.len() {
                let mid = (segs[i - 1].h_to + segs[i].h_from) / 2.0;
                segs[i - 1].h_to = mid;
                segs[i].h_from = mid;
            }
            segs
        }
    };
    let star = |h: f64| {
        envelope
            .iter()
            .map(|s| s.line.at(h))
            .fold(f64::INFINITY, f64::min)
    };
    // Candidates: for the grid, its points; for the exact learner, the
    // breakpoints, the ends and every root of a term inside a segment.
    let mut points: Vec<f64> = Vec::new();
    match learner {
        Learner::Grid => {
            let n = (1.0 / pref.step).floor() as usize;
            points.extend((0..=n).map(|i| i as f64 * pref.step).filter(|h| *h <= 1.0));
            points.push(1.0);
        }
        Learner::Exact => {
            points.extend([0.0, 1.0]);
            for s in &envelope {
                points.push(s.h_from);
                points.push(s.h_to);
                for l in earlier {
                    // s.line(h) = l(h): (s.dc − s.dd − l.dc + l.dd) h = l.dd − s.dd
                    let slope = (s.line.dc - s.line.dd) - (l.dc - l.dd);
                    if slope.abs() > EPS {
                        let h = (l.dd - s.line.dd) / slope;
                        if h >= s.h_from - EPS && h <= s.h_to + EPS {
                            points.push(h.clamp(0.0, 1.0));
                        }
                    }
                }
            }
        }
    }
    let f = |h: f64| objective(star(h), earlier, h);
    let mut cands: Vec<(f64, f64)> = points
        .iter()
        .filter_map(|&h| f(h).map(|v| (h, v)))
        .collect();
    if learner == Learner::Exact {
        // Between consecutive candidate points the objective is linear. Where
        // it is flat at the minimum, every h there is optimal, and the tie
        // goes to the prior's highest density, then to the current estimate:
        // add that point of the interval.
        let best = cands.iter().map(|c| c.1).fold(f64::INFINITY, f64::min);
        let mut sorted = points.clone();
        sorted.sort_by(f64::total_cmp);
        sorted.dedup_by(|a, b| (*a - *b).abs() < EPS);
        for w in sorted.windows(2) {
            let (lo, hi) = (w[0], w[1]);
            let flat = [lo, (lo + hi) / 2.0, hi]
                .iter()
                .all(|&h| f(h).is_some_and(|v| (v - best).abs() <= EPS));
            if flat {
                for h in tie_points(pref.prior, pref.h, lo, hi) {
                    cands.push((h, best));
                }
            }
        }
    }
    let (h, consistent) = match choose(&cands, pref.prior, pref.h) {
        Some(h) => (h, true),
        None => (pref.h, false),
    };
    searches += 1;
    let plan = plan_at(h)?;
    Ok(Learned {
        previous_h: pref.h,
        h,
        consistent,
        searches,
        envelope,
        plan,
    })
}

/// Parametric search between two solved points: intersect their lines and
/// solve there; recurse while the new plan lies strictly below.
fn refine(
    solve: &mut dyn FnMut(f64) -> Result<Plan, Diagnostic>,
    (ha, pa): (f64, Plan),
    (hb, pb): (f64, Plan),
    out: &mut Vec<Segment>,
    depth: usize,
) -> Result<(), Diagnostic> {
    let (la, lb) = (
        Line {
            dc: pa.dc,
            dd: pa.dd,
        },
        Line {
            dc: pb.dc,
            dd: pb.dd,
        },
    );
    let same = (la.dc - lb.dc).abs() < EPS && (la.dd - lb.dd).abs() < EPS;
    // la(h) = lb(h)  ⇔  h ((la.dc − la.dd) − (lb.dc − lb.dd)) = lb.dd − la.dd
    let slope = (la.dc - la.dd) - (lb.dc - lb.dd);
    if same || slope.abs() < EPS || depth > 64 {
        // One line on the whole interval (parallel optimal lines are equal).
        out.push(Segment {
            h_from: ha,
            h_to: hb,
            line: la,
            plan: pa,
        });
        return Ok(());
    }
    let hm = ((lb.dd - la.dd) / slope).clamp(ha, hb);
    let pm = solve(hm)?;
    let lm = Line {
        dc: pm.dc,
        dd: pm.dd,
    };
    if lm.at(hm) < la.at(hm) - EPS {
        refine(solve, (ha, pa), (hm, pm.clone()), out, depth + 1)?;
        refine(solve, (hm, pm), (hb, pb), out, depth + 1)
    } else {
        out.push(Segment {
            h_from: ha,
            h_to: hm,
            line: la,
            plan: pa,
        });
        out.push(Segment {
            h_from: hm,
            h_to: hb,
            line: lb,
            plan: pb,
        });
        Ok(())
    }
}

/// Joins adjacent segments of the same line and drops empty ones.
fn merge(segs: Vec<Segment>) -> Vec<Segment> {
    let mut out: Vec<Segment> = Vec::new();
    for s in segs {
        if let Some(last) = out.last_mut() {
            if (last.line.dc - s.line.dc).abs() < EPS && (last.line.dd - s.line.dd).abs() < EPS {
                last.h_to = last.h_to.max(s.h_to);
                continue;
            }
            if s.h_to - s.h_from < EPS && s.h_to <= last.h_to + EPS {
                continue;
            }
        }
        out.push(s);
    }
    out
}

/// Why `learn_from_followed` could not learn.
#[derive(Clone, Debug)]
pub enum LearnError {
    /// The followed run is not a run of the agent (a usage error).
    Followed(String),
    /// No plan exists (before or after following).
    NoPlan(Diagnostic),
}

/// The whole `missionc learn` step for an agent of a mission: plans from the
/// start at the current estimate (the earlier suggestion), follows the given
/// regions, learns and re-plans.
pub fn learn_from_followed(
    m: &CheckedMission,
    agent: &Agent,
    followed: &[RegionId],
    learner: Learner,
) -> Result<(Learned, Vec<(RegionId, f64)>), LearnError> {
    let model = crate::plan::AgentModel::build(m, agent);
    let product = model.product(m, agent);
    let initial = crate::plan::plan_from_start(&product, agent.preference.h, Search::Exact)
        .map_err(LearnError::NoPlan)?;
    let (from, run) = follow(&product, followed).map_err(LearnError::Followed)?;
    let learned = learn(
        &product,
        &from,
        &[Line {
            dc: initial.dc,
            dd: initial.dd,
        }],
        learner,
    )
    .map_err(LearnError::NoPlan)?;
    Ok((learned, run))
}

//! The search for a human input that breaks the hard part in the runtime
//! itself (SEMANTICS.md §11, "Runs of the runtime"): bounded human
//! strategies (hold the agent back, push it towards a region the hard part
//! forbids or out of every region, in a fixed direction, each from a
//! chosen time on) drive the runtime's own loop; a run whose watch reports
//! the hard part broken is written as an operator script, replayed from
//! that script by the runtime, and reported only if the replay breaks it
//! the same way.
//!
//! Finding nothing proves nothing: the z3 checks make the proofs. This
//! search is what turns a timing weakness no step check sees (a stalled
//! deadline, an arrival pushed into a window) into a counterexample a user
//! can replay with `simulate --script`.

use missionc_compiler::mitl::{Form, Part};
use missionc_compiler::model::{CheckedMission, RegionId};
use missionc_compiler::plan::Plan;
use missionc_compiler::tahd::{Step, Tahd};
use missionc_compiler::wts::center;
use missionc_runtime::sim::{
    simulate_against, simulate_scripted, Adversary, Broken, BrokenKind, Models, Script, View,
};
use std::time::Instant;

pub use missionc_diagnostics::limits::MAX_SEARCH_RUNS;
use missionc_diagnostics::limits::MAX_SWITCH_TIMES;
use missionc_diagnostics::limits::MAX_TARGETS;

/// What the human does in one phase.
#[derive(Clone, Debug, PartialEq)]
enum Phase {
    /// Nothing.
    Nominal,
    /// Cancels the controller as far as its bound allows (`−u_r`).
    Hold,
    /// Pushes with full authority in a fixed direction.
    Push(Vec<f64>),
    /// Pushes with full authority towards a point.
    Toward(Vec<f64>, String),
}

impl Phase {
    fn name(&self) -> String {
        match self {
            Phase::Nominal => "no input".into(),
            Phase::Hold => "hold the agent back".into(),
            Phase::Push(d) => format!(
                "push along ({})",
                d.iter()
                    .map(|v| format!("{v}"))
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
            Phase::Toward(_, what) => format!("push towards {what}"),
        }
    }
}

/// A human strategy: `first` until `until`, then `then`.
#[derive(Clone, Debug, PartialEq)]
struct Strategy {
    first: Phase,
    until: f64,
    then: Phase,
}

impl Strategy {
    fn name(&self) -> String {
        if self.until <= 0.0 {
            self.then.name()
        } else {
            format!(
                "{} until t = {}, then {}",
                self.first.name(),
                self.until,
                self.then.name()
            )
        }
    }
}

/// A strategy playing against the runtime, recording what it did.
struct Player<'a> {
    s: &'a Strategy,
    bound: f64,
    log: Script,
}

impl Adversary for Player<'_> {
    fn input(&mut self, v: &View<'_>) -> Vec<f64> {
        let phase = if v.t < self.s.until {
            &self.s.first
        } else {
            &self.s.then
        };
        let n = v.u_r.len();
        let raw: Vec<f64> = match phase {
            Phase::Nominal => vec![0.0; n],
            Phase::Hold => v.u_r.iter().map(|u| -u).collect(),
            Phase::Push(d) => d.iter().map(|d| d * self.bound).collect(),
            Phase::Toward(p, _) => {
                // Towards the point in the state's coordinates (the input
                // drives the state through B = I in the plants this aims
                // at; otherwise it is one more bounded input).
                let d: Vec<f64> = (0..n)
                    .map(|i| p.get(i).copied().unwrap_or(0.0) - v.x.get(i).copied().unwrap_or(0.0))
                    .collect();
                let norm = d.iter().fold(0.0_f64, |a, x| a.max(x.abs())).max(1e-12);
                d.iter().map(|x| x / norm * self.bound).collect()
            }
        };
        let u: Vec<f64> = raw
            .iter()
            .map(|x| x.clamp(-self.bound, self.bound))
            .collect();
        if self.log.last().is_none_or(|(_, last)| *last != u) {
            self.log.push((v.t, u.clone()));
        }
        u
    }
}

/// A run of the runtime that broke the hard part, replayed from its script.
#[derive(Clone, Debug, PartialEq)]
pub struct Breach {
    /// How the replay broke it.
    pub broken: Broken,
    /// The strategy, in words.
    pub strategy: String,
    /// The operator script (`t, u…` records) that replays it.
    pub script: Script,
    /// The start state (the centre of the start region, where the runtime
    /// starts).
    pub start: Vec<f64>,
    /// Whether the runtime's shield was on.
    pub shield: bool,
}

/// What the search did.
#[derive(Clone, Debug, PartialEq)]
pub struct Search {
    /// A breach, if one was found.
    pub breach: Option<Breach>,
    /// Runs made.
    pub runs: usize,
    /// Strategies not tried for want of time.
    pub skipped: usize,
}

/// The regions whose entry breaks the hard part from some location the
/// plan passes through at some of `times`.
fn hard_targets(m: &CheckedMission, tahd: &Tahd, plan: &Plan, times: &[f64]) -> Vec<RegionId> {
    let mut locs: Vec<_> = plan.steps.iter().map(|s| s.state.location).collect();
    locs.sort_by_key(|l| l.0);
    locs.dedup();
    (0..m.regions.len() as u32)
        .map(RegionId)
        .filter(|&r| {
            locs.iter().any(|&l| {
                times
                    .iter()
                    .any(|&t| matches!(tahd.step(l, &|p| m.holds(p, r), t), Step::Hard(_)))
            })
        })
        .collect()
}

/// Points just outside the plan's regions that lie in no region.
fn hole_points(m: &CheckedMission, plan: &Plan) -> Vec<Vec<f64>> {
    let mut out = Vec::new();
    for s in &plan.steps {
        let (lo, hi) = m.regions.bounds(s.state.region.0 as usize);
        let c: Vec<f64> = lo.iter().zip(&hi).map(|(a, b)| (a + b) / 2.0).collect();
        for i in 0..lo.len() {
            let w = (hi[i] - lo[i]).max(1e-9);
            for side in [-1.0, 1.0] {
                let mut p = c.clone();
                p[i] = if side < 0.0 {
                    lo[i] - 0.25 * w
                } else {
                    hi[i] + 0.25 * w
                };
                if m.regions.locate(&p).is_none() && !out.contains(&p) {
                    out.push(p);
                }
            }
        }
    }
    out
}

/// The strategies to try, most telling first.
fn strategies(
    m: &CheckedMission,
    agent: usize,
    tahd: &Tahd,
    plan: &Plan,
    times: &[f64],
) -> Vec<Strategy> {
    let a = &m.agents[agent];
    let inputs = m.dynamics[a.dynamics].b.ncols();
    let plan_boxes: Vec<_> = plan
        .steps
        .iter()
        .map(|s| m.regions.bounds(s.state.region.0 as usize))
        .collect();
    let gap = |r: RegionId| {
        let (lo, hi) = m.regions.bounds(r.0 as usize);
        plan_boxes
            .iter()
            .map(|(a, b)| missionc_runtime::mixed::box_gap(&lo, &hi, a, b))
            .fold(f64::INFINITY, f64::min)
    };
    let mut hard: Vec<RegionId> = hard_targets(m, tahd, plan, times);
    hard.sort_by(|x, y| gap(*x).total_cmp(&gap(*y)));
    hard.truncate(MAX_TARGETS);
    let mut targets: Vec<Phase> = hard
        .iter()
        .map(|&r| {
            Phase::Toward(
                center(m, r).iter().copied().collect(),
                format!("`{}`", m.regions.get(r.0 as usize).name),
            )
        })
        .collect();
    let holes = if a.outside_allowed {
        Vec::new()
    } else {
        hole_points(m, plan)
    };
    for p in holes.into_iter().take(MAX_TARGETS) {
        let what = format!(
            "({}), outside every region",
            p.iter()
                .map(|v| format!("{v:.4}"))
                .collect::<Vec<_>>()
                .join(", ")
        );
        targets.push(Phase::Toward(p, what));
    }
    let mut dirs: Vec<Phase> = Vec::new();
    if inputs <= 3 {
        let total = 3usize.pow(inputs as u32);
        for code in 0..total {
            let d: Vec<f64> = (0..inputs)
                .map(|i| (code / 3usize.pow(i as u32) % 3) as f64 - 1.0)
                .collect();
            if d.iter().any(|v| *v != 0.0) {
                dirs.push(Phase::Push(d));
            }
        }
    } else {
        for i in 0..inputs {
            for s in [-1.0, 1.0] {
                let mut d = vec![0.0; inputs];
                d[i] = s;
                dirs.push(Phase::Push(d));
            }
        }
    }
    // Switch times: the plan's entries, the hard bounds, and each bound
    // less each planned entry (holding the agent back that long shifts
    // that entry onto the bound).
    let bounds: Vec<f64> = a
        .hard
        .subformulas
        .iter()
        .flat_map(|s| [s.a, s.b])
        .filter(|c| c.is_finite() && *c > 0.0)
        .collect();
    let entries: Vec<f64> = plan.steps.iter().map(|s| s.time).collect();
    let mut switch: Vec<f64> = entries.clone();
    for &c in &bounds {
        switch.push(c);
        for &e in &entries {
            if c - e > 0.0 {
                switch.push(c - e + 2.0 * m.simulation.dt);
            }
        }
    }
    switch.retain(|s| *s > 0.0 && *s < m.simulation.horizon);
    switch.sort_by(f64::total_cmp);
    switch.dedup_by(|x, y| (*x - *y).abs() < m.simulation.dt);
    if switch.len() > MAX_SWITCH_TIMES {
        let k = switch.len();
        switch = (0..MAX_SWITCH_TIMES)
            .map(|i| switch[i * k / MAX_SWITCH_TIMES])
            .collect();
    }
    let now = |then: Phase| Strategy {
        first: Phase::Nominal,
        until: 0.0,
        then,
    };
    let mut out = vec![now(Phase::Hold)];
    out.extend(targets.iter().cloned().map(now));
    out.extend(dirs.iter().cloned().map(now));
    for &s in &switch {
        out.push(Strategy {
            first: Phase::Hold,
            until: s,
            then: Phase::Nominal,
        });
        out.push(Strategy {
            first: Phase::Nominal,
            until: s,
            then: Phase::Hold,
        });
    }
    for &s in &switch {
        for t in &targets {
            for first in [Phase::Nominal, Phase::Hold] {
                out.push(Strategy {
                    first,
                    until: s,
                    then: t.clone(),
                });
            }
        }
    }
    for &s in &switch {
        for d in &dirs {
            out.push(Strategy {
                first: Phase::Nominal,
                until: s,
                then: d.clone(),
            });
        }
    }
    out.truncate(MAX_SEARCH_RUNS);
    out
}

/// Replays `script` for `agent` in the runtime (its operator replaced by
/// the script) and returns how it broke the hard part, if it did.
pub fn replay(
    m: &CheckedMission,
    models: &Models,
    agent: usize,
    script: &Script,
) -> Option<Broken> {
    let mut m = m.clone();
    m.operators.retain(|o| o.agent != agent);
    let mut scripts = vec![None; m.agents.len()];
    scripts[agent] = Some(script.clone());
    let trace = simulate_scripted(&m, models, &scripts).ok()?;
    trace.agents.into_iter().nth(agent)?.broken
}

/// Whether the agent's hard part has a deadline (an `F` or `U` with a
/// finite upper bound).
pub fn has_hard_deadline(m: &CheckedMission, agent: usize) -> bool {
    m.agents[agent].hard.subformulas.iter().any(|s| {
        s.part == Part::Hard
            && s.b.is_finite()
            && matches!(s.form, Form::Eventually(_) | Form::Until(..))
    })
}

/// Searches for a human input under which the runtime (with its shield
/// when `shield`) breaks agent `agent`'s hard part, until `deadline`.
pub fn search(
    m: &CheckedMission,
    agent: usize,
    tahd: &Tahd,
    plan: &Plan,
    times: &[f64],
    shield: bool,
    deadline: Option<Instant>,
) -> Search {
    let bound = m.agents[agent].human_u_max;
    let mut m = m.clone();
    m.simulation.shield = shield;
    let models = Models::new(&m);
    let all = strategies(&m, agent, tahd, plan, times);
    let start: Vec<f64> = center(&m, m.agents[agent].start).iter().copied().collect();
    let runs = std::sync::atomic::AtomicUsize::new(0);
    let skipped = std::sync::atomic::AtomicUsize::new(0);
    let try_one = |s: &Strategy| -> Option<Breach> {
        if deadline.is_some_and(|d| Instant::now() >= d) {
            skipped.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
            return None;
        }
        runs.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        let mut p = Player {
            s,
            bound,
            log: Vec::new(),
        };
        let trace = simulate_against(&m, &models, agent, &mut p).ok()?;
        let first = trace.agents.get(agent)?.broken.clone()?;
        // The script alone must break it the same way in the runtime.
        let again = replay(&m, &models, agent, &p.log)?;
        (again.kind == first.kind && (again.t - first.t).abs() <= m.simulation.dt).then(|| Breach {
            broken: again,
            strategy: s.name(),
            script: p.log,
            start: start.clone(),
            shield,
        })
    };
    use rayon::prelude::*;
    let breach = all.par_iter().find_map_first(try_one);
    Search {
        breach,
        runs: runs.into_inner(),
        skipped: skipped.into_inner(),
    }
}

/// Which kind of break, in words.
pub fn kind_text(k: BrokenKind) -> &'static str {
    match k {
        BrokenKind::Entered => "enters a region the hard part forbids then",
        BrokenKind::Left => "leaves every region",
        BrokenKind::Deadline => "misses a hard deadline",
    }
}

//! The z3 verifier (SEMANTICS.md §11): κ-safety of the mixed-initiative
//! controller along each agent's plan (or every WTS transition), bounded
//! model checking that tells a reachable counterexample from an
//! inconclusive induction step, the nominal controller's corridor, and a
//! certificate of the plan's timed run written without the TAhd.
//!
//! The checks are [`smt::Problem`]s built by [`encode`] and
//! [`certificate`]; any [`solver::Solver`] answers them ([`solver::Z3`] in
//! the binary). Nothing here does IO.

mod agent;
pub mod certificate;
mod closure;
mod corridor;
mod deadlines;
mod reach;
mod report;
use agent::{bx, check, extent, unknown, verify_agent_with, Agentctx, Leg, Shared};
pub use agent::{verify_agent, DEFAULT_SEARCH};
pub use report::*;
pub mod encode;
pub mod falsify;
mod nested;
mod runs;
mod shapes;
pub mod smt;
pub mod solver;
mod step;
mod windows;

pub use corridor::FLOAT_CLEARANCE;
use step::human_input;
pub use step::replay_step;

use encode::{BmcKappa, Bx, Loop, Mode, Step, Target};
use missionc_compiler::model::{Agent, CheckedMission, RegionId};
use missionc_compiler::plan::{dangerous, Plan, State};
use missionc_compiler::tahd::Tahd;
use missionc_compiler::wts::{center, Controller, Wts};
use missionc_runtime::dynamics::locate;
use nalgebra::{DMatrix, DVector};
use solver::{Answer, Solver};
use std::collections::HashMap;
use std::collections::HashSet;
use std::time::Instant;

pub use missionc_diagnostics::limits::MAX_ALL_TRANSITIONS;
pub use missionc_diagnostics::limits::MAX_BMC_STEPS;
pub use missionc_diagnostics::limits::MAX_BMC_STEPS_AFTER_BREACH;
pub use missionc_diagnostics::limits::MAX_CHECK_BOXES;
pub use missionc_diagnostics::limits::MAX_CORRIDOR_STEPS;

/// What to verify.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Options {
    /// Only this agent.
    pub agent: Option<String>,
    /// Every WTS transition, not only the plan's.
    pub all: bool,
    /// The sample period (default: the simulation's `dt`, the period at
    /// which the runtime recomputes `u = u_r + κ u_h`).
    pub dt: Option<f64>,
    /// Samples of bounded model checking (default: 1.5 × the plan's time to
    /// the end of the transition, over `dt`, at most [`MAX_BMC_STEPS`]).
    pub bmc_steps: Option<usize>,
    /// Prove the closed loop with the runtime's shield (a step whose `x⁺`
    /// would be inside the forbidden set is taken without the human), not
    /// κ alone (the paper's claim, the default).
    pub with_shield: bool,
    /// Skip the search for a human input that breaks the hard part in the
    /// runtime itself ([`falsify`]).
    pub no_search: bool,
    /// When that search stops starting runs (default: [`DEFAULT_SEARCH`]
    /// from the start of `verify`, shared out among the agents that have
    /// a human: each gets an equal share of what is left).
    pub search_until: Option<Instant>,
    /// Solve every step on its own, even one that is an exact translate of
    /// a step proved before (for checking the sharing; [`shapes`]).
    pub no_shared_proofs: bool,
}

/// The sampled closed loop of a plant, or why there is none.
pub fn closed_loop(m: &CheckedMission, agent: &Agent, dt: f64) -> Result<Loop, String> {
    let plant = &m.dynamics[agent.dynamics];
    let ctl = Controller::new(plant).ok_or_else(|| {
        format!(
            "the input matrix B of `{}` has no right inverse, so there is no nominal controller to verify",
            plant.name
        )
    })?;
    let n = plant.a.nrows();
    let kx = ctl.b_pinv() * (-(&plant.a) - DMatrix::identity(n, n) * plant.gain);
    let kc = ctl.b_pinv() * plant.gain;
    let mut lp = Loop::new(
        plant.a.clone(),
        plant.b.clone(),
        kx,
        kc,
        plant.u_max,
        dt,
        encode::PATH_PIECES,
    );
    let r = extent(m);
    while lp.path_tolerance(r, agent.human_u_max) > encode::PATH_TOLERANCE * r.max(1.0)
        && lp.pieces() * 4 <= encode::MAX_PATH_PIECES
    {
        lp = lp.refined(lp.pieces() * 4);
    }
    Ok(lp)
}

/// Verifies every selected agent of a checked mission.
pub fn verify(m: &CheckedMission, opts: &Options, solver: &dyn Solver) -> Vec<AgentReport> {
    verify_with(m, opts, solver, &|_, _| {})
}

/// [`verify`], telling `progress` of each check (with its agent's index) as
/// it finishes; checks of one agent may finish in any order.
pub fn verify_with(
    m: &CheckedMission,
    opts: &Options,
    solver: &dyn Solver,
    progress: &(dyn Fn(usize, &Check) + Sync),
) -> Vec<AgentReport> {
    let cache = Shared::default();
    let chosen: Vec<usize> = m
        .agents
        .iter()
        .enumerate()
        .filter(|(_, a)| opts.agent.as_ref().is_none_or(|n| *n == a.name))
        .map(|(i, _)| i)
        .collect();
    let end = opts
        .search_until
        .unwrap_or_else(|| Instant::now() + DEFAULT_SEARCH);
    let mut searching = chosen
        .iter()
        .filter(|&&i| m.agents[i].human_u_max > 0.0)
        .count();
    chosen
        .into_iter()
        .map(|i| {
            // An equal share of the search time left for each agent with a
            // human still to come.
            let left = end.saturating_duration_since(Instant::now());
            let share = left / u32::try_from(searching.max(1)).unwrap_or(u32::MAX);
            if m.agents[i].human_u_max > 0.0 {
                searching = searching.saturating_sub(1);
            }
            let opts = Options {
                search_until: Some(Instant::now() + share),
                ..opts.clone()
            };
            verify_agent_with(m, i, &opts, solver, &cache, progress)
        })
        .collect()
}

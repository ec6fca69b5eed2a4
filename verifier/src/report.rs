//! What `verify` reports: the kinds of checks, their statuses, the
//! counterexamples (a sampled step, its replay in the runtime) and each
//! agent's report. Plain data: built by the checks in `lib.rs` and
//! `agent.rs`, printed by the binary.

use crate::falsify;
use missionc_compiler::model::RegionId;
use missionc_compiler::plan::Plan;
/// The name of the boxes outside every region in counterexamples.
pub const OUTSIDE: &str = "(outside every region)";

/// Which check.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    /// One step of `u = u_r + κ u_h` cannot enter the forbidden set.
    KappaSafety,
    /// The nominal closed loop stays in `π_s ∪ π_g`.
    Corridor,
    /// The plan's run satisfies `φ_hard` and has the reported costs.
    PlanCertificate,
    /// Runs of the runtime itself under searched human inputs: a
    /// counterexample is a script that breaks the hard part there.
    HumanRun,
    /// The hard deadlines are met under every bounded human input.
    HardDeadlines,
    /// The nested conjuncts of the hard part (SEMANTICS.md §12): kept by
    /// the runtime's monitor and searched for by the human runs, never
    /// proved by the step checks.
    NestedHard,
}

impl Kind {
    /// The name in JSON.
    pub fn as_str(self) -> &'static str {
        match self {
            Kind::KappaSafety => "kappa_safety",
            Kind::Corridor => "corridor",
            Kind::PlanCertificate => "plan_certificate",
            Kind::HumanRun => "human_run",
            Kind::HardDeadlines => "hard_deadlines",
            Kind::NestedHard => "nested_hard",
        }
    }
}

/// One sample of a counterexample run.
#[derive(Clone, Debug, PartialEq)]
pub struct Sample {
    /// The state.
    pub x: Vec<f64>,
    /// The human input held over the sample.
    pub u_h: Vec<f64>,
    /// κ over the sample.
    pub kappa: f64,
    /// The plan step (transition) the controller is on.
    pub plan_step: usize,
    /// The controller heads for the next region's centre (past the hub of
    /// the region it is in, or pushed), not its own region's.
    pub past_hub: bool,
}

/// A concrete step into the forbidden set.
#[derive(Clone, Debug, PartialEq)]
pub struct StepWitness {
    /// `x`.
    pub x: Vec<f64>,
    /// `u_h`, `|u_h|_∞ ≤ ū`.
    pub u_h: Vec<f64>,
    /// `κ`.
    pub kappa: f64,
    /// `x⁺`.
    pub next: Vec<f64>,
    /// The forbidden region the path enters.
    pub enters: String,
    /// When in the sample the path is first inside it (`Δt`: at `x⁺`).
    pub at: f64,
    /// The state of the path then.
    pub point: Vec<f64>,
    /// The controller heads for the centre of the source region (the
    /// runtime does before the region's hub and while it waits there), not
    /// the target region's.
    pub before_hub: bool,
    /// `Some(true)`: bounded model checking reached it from the start (and
    /// `run` is how); `Some(false)`: not within `bmc_steps` samples;
    /// `None`: not decided.
    pub reachable: Option<bool>,
    /// Samples of bounded model checking, when it ran.
    pub bmc_steps: usize,
    /// States per sample bounded model checking followed (1: the samples).
    pub bmc_pieces: usize,
    /// The run from the start that ends with this step, when reachable.
    pub run: Vec<Sample>,
    /// The nominal controller alone enters the forbidden set from `x`
    /// (`κ = 0`, `u_h = 0`): no margin makes the step safe.
    pub nominal_only: bool,
    /// The largest `d_t(x)` from which the step can be broken, found by
    /// optimisation: margins at or above it are safe.
    pub critical_distance: Option<f64>,
    /// A margin that the step check proves safe (re-checked).
    pub safe_margin: Option<f64>,
    /// The run keeps out of the band `d_s < d_t < d_s + ε`, so each κ is
    /// exactly what the runtime computes (0 or 1).
    pub kappa_exact: bool,
    /// The step replayed with the runtime's own κ (eq. 6) and the sampled
    /// loop in floating point.
    pub replay: Replay,
    /// The whole run (`run`, as an operator script) replayed by the
    /// runtime's own loop from the start: how it broke the hard part
    /// there. A reachable witness is a counterexample only with this.
    pub runtime: Option<missionc_runtime::sim::Broken>,
}

impl StepWitness {
    /// The run's human inputs as an operator script: one record per
    /// sample of `dt` from `t = 0`, where the input changes.
    pub fn script(&self, dt: f64) -> missionc_runtime::sim::Script {
        let mut out: missionc_runtime::sim::Script = Vec::new();
        for (k, s) in self.run.iter().enumerate() {
            if out.last().is_none_or(|(_, u)| *u != s.u_h) {
                out.push((k as f64 * dt, s.u_h.clone()));
            }
        }
        out
    }
}

/// What replaying a step witness in the runtime's model gave.
#[derive(Clone, Debug, PartialEq)]
pub enum Replay {
    /// Not replayed yet.
    Pending,
    /// With the runtime's κ the step enters the forbidden region too.
    Confirmed,
    /// It does not, and why.
    Spurious(String),
}

/// How a check ended.
#[derive(Clone, Debug, PartialEq)]
pub enum Status {
    /// Unsat: no counterexample exists.
    Proved,
    /// A κ-safety counterexample (reachable, or not decided).
    Step(Box<StepWitness>),
    /// The nominal closed loop leaves `π_s ∪ π_g` at this sample.
    Leaves {
        /// Sample index.
        sample: usize,
        /// Its time from the start of the transition.
        t: f64,
        /// The state.
        x: Vec<f64>,
        /// The region it is in, if any.
        region: Option<String>,
    },
    /// The certificate fails: these hard subformulas, or these costs.
    Certificate {
        /// Hard subformulas the run violates.
        violated: Vec<String>,
        /// The encoding's `dc`, `dd`, `dh`.
        encoded: (f64, f64, f64),
        /// The planner's.
        reported: (f64, f64, f64),
    },
    /// A run of the runtime under a human's script breaks the hard part.
    Run(Box<falsify::Breach>),
    /// Not decided, and why (a counterexample to induction that bounded
    /// model checking did not reach keeps its witness).
    Unknown(String, Option<Box<StepWitness>>),
}

impl Status {
    /// `proved`, `counterexample` or `unknown`.
    pub fn as_str(&self) -> &'static str {
        match self {
            Status::Proved => "proved",
            Status::Unknown(..) => "unknown",
            _ => "counterexample",
        }
    }
}

/// One check's result.
#[derive(Clone, Debug, PartialEq)]
pub struct Check {
    /// Which check.
    pub kind: Kind,
    /// `(π_s, π_g)` for the per-transition checks.
    pub transition: Option<(RegionId, RegionId)>,
    /// The plan step it belongs to, if it is on the plan.
    pub plan_step: Option<usize>,
    /// The result.
    pub status: Status,
    /// Solver time.
    pub millis: u64,
}

/// What was verified for one agent.
#[derive(Clone, Debug, PartialEq)]
pub struct AgentReport {
    /// Index into the mission's agents.
    pub agent: usize,
    /// The sample period used.
    pub dt: f64,
    /// The checks, in order: κ-safety and corridor per transition, then the
    /// certificate.
    pub checks: Vec<Check>,
    /// The plan the checks are about, if there is one.
    pub plan: Option<Plan>,
    /// `--all`: transitions skipped because an end is itself forbidden.
    pub skipped: usize,
    /// How far the continuous path may stray from the chords between
    /// sub-samples that the κ-safety checks follow (0 when `A = 0`: exact).
    /// A "proved" says the path does not enter the forbidden set by more
    /// than this.
    pub path_tolerance: f64,
    /// Runs of the runtime the search for a breaking human input made.
    pub search_runs: usize,
    /// Checks proved by the proof of an exact translate (`A = 0`).
    pub shared_proofs: usize,
    /// What the checks do not cover for this agent, in words (nested
    /// conjuncts, SEMANTICS.md §12): a "proved" is about the rest.
    pub not_covered: Vec<String>,
}

//! `missionc verify`: runs the z3 checks of SEMANTICS.md §11 and prints
//! them as text or JSON (INTERFACES.md), counterexamples also as
//! diagnostics.

use crate::ctx::{Ctx, Exit};
use crate::shared::{load_mission, no_agent, print_diagnostics, usage_error, write_output};
use crate::{Report, EXIT_OK};
use missionc_compiler::model::{CheckedMission, RegionId};
use missionc_diagnostics::{Code, Diagnostic};
use missionc_verifier::solver::{Recorder, Z3};
use missionc_verifier::{verify_with, AgentReport, Check, Options, Replay, Status, StepWitness};
use std::path::PathBuf;

/// The flags of `missionc verify` (its `--help`; the subcommand's own line
/// is the doc comment of `Command::Verify`).
#[derive(clap::Args, Debug)]
pub struct VerifyArgs {
    /// Mission file.
    pub file: PathBuf,
    /// Only this agent.
    #[arg(long)]
    pub agent: Option<String>,
    /// Check every transition of the transition system, not only the plan's.
    #[arg(long)]
    pub all: bool,
    /// Sample period of the controller (default: the simulation's `dt`).
    #[arg(long)]
    pub dt: Option<f64>,
    /// Samples of bounded model checking (default: 1.5 × the plan's time
    /// to the transition's end, at most 2000).
    #[arg(long)]
    pub bmc_steps: Option<usize>,
    /// Prove the loop the runtime runs with its shield (a step that
    /// would end inside a forbidden region is taken without the human),
    /// not κ alone (the default, the paper's claim).
    #[arg(long)]
    pub with_shield: bool,
    /// Accepted for old scripts: an inconclusive check always exits 4.
    #[arg(long)]
    pub strict: bool,
    /// Skip the search for a human input that breaks the hard part in
    /// the runtime's own loop (the z3 checks alone).
    #[arg(long)]
    pub no_search: bool,
    /// Write every counterexample's human input to this directory as
    /// the operator script `simulate --script` replays.
    #[arg(long, value_name = "DIR")]
    pub witness_out: Option<PathBuf>,
    /// z3's time limit per problem, in milliseconds.
    #[arg(long, default_value_t = missionc_verifier::solver::DEFAULT_TIMEOUT_MS)]
    pub timeout_ms: u32,
    /// Time budget of the whole command, in milliseconds: problems
    /// that would start after it are not posed (their checks are
    /// unknown, with the reason), none runs past it.
    #[arg(long)]
    pub budget_ms: Option<u64>,
    /// Write every SMT-LIB problem posed to this directory.
    #[arg(long)]
    pub smt_dir: Option<PathBuf>,
    /// Output format.
    #[arg(long, value_enum, default_value_t = Report::Text)]
    pub format: Report,
}

/// Runs the subcommand.
pub(crate) fn command(cx: &Ctx, a: VerifyArgs) -> Exit {
    run(cx, &a)
}

/// Exit code: a counterexample.
pub const EXIT_COUNTEREXAMPLE: i32 = 3;
/// Exit code: no counterexample, but some check is inconclusive.
pub const EXIT_UNKNOWN: i32 = 4;

/// The closed loop the κ-safety checks are about, in JSON.
fn model_name(shield: bool) -> &'static str {
    if shield {
        "kappa_and_shield"
    } else {
        "kappa"
    }
}

/// The closed loop the κ-safety checks are about, in words.
fn model_text(shield: bool) -> &'static str {
    if shield {
        "u = u_r + kappa u_h with the runtime's shield, the continuous path between samples included"
    } else {
        "u = u_r + kappa u_h (kappa alone, without the runtime's shield), the continuous path between samples included"
    }
}

fn region(m: &CheckedMission, r: RegionId) -> missionc_compiler::model::CompactString {
    m.regions.name(r.0 as usize)
}

fn vector(v: &[f64]) -> String {
    let parts: Vec<String> = v.iter().map(|x| format!("{x:.4}")).collect();
    format!("[{}]", parts.join(", "))
}

fn transition_name(m: &CheckedMission, t: Option<(RegionId, RegionId)>) -> Option<String> {
    t.map(|(a, b)| format!("{}->{}", region(m, a), region(m, b)))
}

fn witness_json(m: &CheckedMission, w: &StepWitness) -> serde_json::Value {
    let mut v = serde_json::json!({
        "x": w.x, "u_h": w.u_h, "kappa": w.kappa, "next": w.next, "enters": w.enters,
        "at": w.at, "point": w.point, "before_hub": w.before_hub,
        "reachable": w.reachable, "nominal_only": w.nominal_only, "kappa_exact": w.kappa_exact,
        "replay": match &w.replay {
            Replay::Confirmed => serde_json::json!("confirmed"),
            Replay::Spurious(why) => serde_json::json!({"spurious": why}),
            Replay::Pending => serde_json::Value::Null,
        },
    });
    if w.bmc_steps > 0 {
        v["bmc_steps"] = serde_json::json!(w.bmc_steps);
    }
    if let Some(d) = w.critical_distance {
        v["critical_distance"] = serde_json::json!(d);
    }
    if let Some(d) = w.safe_margin {
        v["safe_margin"] = serde_json::json!(d);
    }
    if let Some(b) = &w.runtime {
        v["runtime"] = super::simulate::broken_json(m, b);
    }
    if !w.run.is_empty() {
        v["run"] = w
            .run
            .iter()
            .map(|s| serde_json::json!({"x": s.x, "u_h": s.u_h, "kappa": s.kappa, "plan_step": s.plan_step, "past_hub": s.past_hub}))
            .collect();
    }
    v
}

fn breach_json(m: &CheckedMission, b: &missionc_verifier::falsify::Breach) -> serde_json::Value {
    serde_json::json!({
        "strategy": b.strategy,
        "start": b.start,
        "shield": b.shield,
        "script": b.script.iter().map(|(t, u)| serde_json::json!({"t": t, "u_h": u})).collect::<Vec<_>>(),
        "runtime": super::simulate::broken_json(m, &b.broken),
    })
}

fn broken_text(m: &CheckedMission, b: &missionc_runtime::sim::Broken) -> String {
    format!(
        "{} at t = {:.4}{}, x = {} (on {}->{})",
        missionc_verifier::falsify::kind_text(b.kind),
        b.t,
        b.region
            .map_or(String::new(), |r| format!(" (`{}`)", region(m, r))),
        vector(&b.x),
        region(m, b.transition.0),
        region(m, b.transition.1)
    )
}

fn check_json(m: &CheckedMission, c: &Check) -> serde_json::Value {
    let mut v = serde_json::json!({"check": c.kind.as_str(), "status": c.status.as_str(), "millis": c.millis});
    if let Some(t) = transition_name(m, c.transition) {
        v["transition"] = serde_json::json!(t);
    }
    if let Some(k) = c.plan_step {
        v["plan_step"] = serde_json::json!(k);
    }
    match &c.status {
        Status::Proved => {}
        Status::Step(w) => v["counterexample"] = witness_json(m, w),
        Status::Run(b) => v["counterexample"] = breach_json(m, b),
        Status::Unknown(why, w) => {
            v["reason"] = serde_json::json!(why);
            if let Some(w) = w {
                v["counterexample"] = witness_json(m, w);
            }
        }
        Status::Leaves {
            sample,
            t,
            x,
            region,
        } => {
            v["counterexample"] =
                serde_json::json!({"sample": sample, "t": t, "x": x, "region": region});
        }
        Status::Certificate {
            violated,
            encoded,
            reported,
        } => {
            v["counterexample"] = serde_json::json!({
                "violated": violated,
                "encoded": {"dc": encoded.0, "dd": encoded.1, "dh": encoded.2},
                "reported": {"dc": reported.0, "dd": reported.1, "dh": reported.2},
            });
        }
    }
    v
}

fn check_text(m: &CheckedMission, c: &Check) -> String {
    let what = match &c.status {
        Status::Proved => "proved".to_string(),
        Status::Step(w) => format!(
            "COUNTEREXAMPLE x = {}, u_h = {}, kappa = {:.4}{} enters {} at {}{}{}{}",
            vector(&w.x),
            vector(&w.u_h),
            w.kappa,
            if w.before_hub {
                " heading for its own region's centre (before the hub, or waiting)"
            } else {
                ""
            },
            w.enters,
            vector(&w.point),
            if w.point != w.next {
                format!(
                    " between samples ({:.4} s into the sample, which ends at {})",
                    w.at,
                    vector(&w.next)
                )
            } else {
                String::new()
            },
            match w.reachable {
                Some(true) => format!(" (reachable from the start: {} samples)", w.run.len()),
                _ => String::new(),
            },
            match (&w.runtime, &w.replay) {
                (Some(b), _) => format!(
                    "; the runtime's own loop replays its script and {}",
                    broken_text(m, b)
                ),
                (None, Replay::Confirmed) => ", confirmed by replay with the runtime's kappa".to_string(),
                (None, Replay::Spurious(why)) => format!(", spurious: {why}"),
                (None, Replay::Pending) => String::new(),
            }
        ),
        Status::Run(b) => format!(
            "COUNTEREXAMPLE in the runtime's own loop: under the human input \"{}\" the agent {}; replayed from its script ({} records)",
            b.strategy,
            broken_text(m, &b.broken),
            b.script.len()
        ),
        Status::Unknown(why, _) => format!("unknown: {why}"),
        Status::Leaves { sample, t, x, region } => format!(
            "LEAVES at sample {sample} (t = {t:.4}): x = {}{}",
            vector(x),
            region.as_ref().map_or(" (outside every region)".to_string(), |r| format!(" in {r}"))
        ),
        Status::Certificate { violated, encoded, reported } => format!(
            "FAILS: violated {:?}; encoded dc/dd/dh = {:.6}/{:.6}/{:.6}, reported {:.6}/{:.6}/{:.6}",
            violated, encoded.0, encoded.1, encoded.2, reported.0, reported.1, reported.2
        ),
    };
    format!(
        "  {:<17} {:<12} {:>7} ms  {what}\n",
        c.kind.as_str(),
        transition_name(m, c.transition).unwrap_or_default(),
        c.millis
    )
}

fn diagnostics(m: &CheckedMission, r: &AgentReport) -> Vec<Diagnostic> {
    let agent = &m.agents[r.agent];
    let at = agent.kappa.span.unwrap_or(agent.span);
    let region_span = |name: &str| m.regions.iter().find(|x| x.name == name).map(|x| x.span);
    let mut out = Vec::new();
    // With a run of the runtime that breaks the hard part, the agent has its
    // answer: its undecided steps are one warning, not one each.
    let has_run = r.checks.iter().any(|c| matches!(c.status, Status::Run(_)));
    let mut undecided = 0usize;
    for c in &r.checks {
        let tr = transition_name(m, c.transition).unwrap_or_default();
        match &c.status {
            Status::Unknown(_, Some(_)) if has_run => undecided += 1,
            Status::Step(w) => {
                let mut d = Diagnostic::new(
                    Code::KappaCounterexample,
                    at,
                    format!(
                        "agent `{}`: during {tr} a human input of {} can take the state from {} into `{}` (dt = {})",
                        agent.name,
                        vector(&w.u_h),
                        vector(&w.x),
                        w.enters,
                        r.dt
                    ),
                )
                .label(format!("kappa {{ margin = {}; epsilon = {}; }}", agent.kappa.margin, agent.kappa.epsilon));
                if let Some(s) = region_span(&w.enters) {
                    d = d.with(s, "the hard specification forbids entering this region");
                }
                d = match (w.nominal_only, w.safe_margin, w.critical_distance) {
                    (true, _, _) => d.help(
                        "the nominal controller alone enters it from there: no margin helps; sample faster (--dt) or give the transition explicitly",
                    ),
                    (_, Some(s), Some(c)) => d.help(format!(
                        "with `kappa {{ margin = {s}; }}` z3 proves this step safe (one step can be broken from at most {c:.6} away)"
                    )),
                    (_, None, Some(c)) => d.help(format!(
                        "one step can be broken from up to {c:.6} away; a margin above that is needed"
                    )),
                    _ => d.help("raise `kappa { margin }` or lower `human { u_max }`"),
                };
                out.push(d);
            }
            Status::Unknown(why, Some(w)) => {
                let d = Diagnostic::new(
                    Code::KappaInconclusive,
                    at,
                    format!(
                        "agent `{}`: κ-safety of {tr} is not proved: {why}",
                        agent.name
                    ),
                )
                .label("from this kappa block")
                .help(format!(
                    "a state such as {} with u_h = {} would enter `{}`; {}",
                    vector(&w.x),
                    vector(&w.u_h),
                    w.enters,
                    w.safe_margin
                        .map_or("raise the margin".to_string(), |s| format!(
                            "`margin = {s}` proves it"
                        ))
                ));
                out.push(d);
            }
            Status::Leaves {
                x, region: inside, ..
            } => {
                let (from, to) = c.transition.unwrap_or((RegionId(0), RegionId(0)));
                let span = m.regions.get(to.0 as usize).span;
                let mut d =
                    Diagnostic::new(
                        Code::CorridorLeft,
                        span,
                        format!(
                        "the nominal closed loop {tr} of agent `{}` leaves `{}` and `{}` at {}{}",
                        agent.name,
                        region(m, from),
                        region(m, to),
                        vector(x),
                        inside.as_ref().map_or(String::new(), |r| format!(", in `{r}`"))
                    ),
                    )
                    .label("the transition's target");
                if let Some(s) = inside.as_ref().and_then(|r| region_span(r)) {
                    d = d.with(s, "passes through here");
                }
                out.push(d.help(
                    "give the transition explicitly, subdivide the regions, or lower the gain",
                ));
            }
            Status::Run(b) => {
                let what = match (b.broken.kind, b.broken.region) {
                    (missionc_runtime::sim::BrokenKind::Entered, Some(r)) => {
                        format!(
                            "enters `{}` at t = {:.4}, when the hard part forbids it",
                            region(m, r),
                            b.broken.t
                        )
                    }
                    (missionc_runtime::sim::BrokenKind::Left, _) => {
                        format!("leaves every region at t = {:.4}", b.broken.t)
                    }
                    _ => format!("misses a hard deadline (t = {:.4})", b.broken.t),
                };
                let at = match b.broken.kind {
                    missionc_runtime::sim::BrokenKind::Deadline => {
                        agent.hard.span.unwrap_or(agent.span)
                    }
                    _ => at,
                };
                out.push(
                    Diagnostic::new(
                        Code::HumanBreaksRun,
                        at,
                        format!(
                            "agent `{}`: under the human input \"{}\" the runtime's own run {what} (on {tr})",
                            agent.name, b.strategy
                        ),
                    )
                    .label("this bound on the human's authority does not keep the hard part")
                    .help(
                        if b.broken.kind == missionc_runtime::sim::BrokenKind::Deadline
                            && agent.kappa.deadline.is_none()
                        {
                            "`kappa { deadline = R; }` takes the human's say away as the deadline nears (the deadline-aware kappa, docs/SEMANTICS.md section 10); `--witness-out DIR` writes this input as an operator script that `simulate --script` replays"
                        } else {
                            "`--witness-out DIR` writes the input as an operator script that `simulate --script` replays"
                        },
                    ),
                );
            }
            Status::Certificate { .. } => out.push(
                Diagnostic::new(
                    Code::CertificateFailed,
                    agent.span,
                    format!("the plan of agent `{}` fails its certificate", agent.name),
                )
                .help("this is a bug in missionc; please report it with the mission"),
            ),
            _ => {}
        }
    }
    if undecided > 0 {
        out.push(
            Diagnostic::new(
                Code::KappaInconclusive,
                at,
                format!(
                    "agent `{}`: {undecided} κ-safety checks are not proved (counterexamples to induction not followed from the start: the agent's run above already breaks the hard part)",
                    agent.name
                ),
            )
            .label("from this kappa block")
            .help("the report lists each with a state that breaks it; fix the run above first"),
        );
    }
    out
}

/// Runs `verify`.
pub(crate) fn run(cx: &Ctx, a: &VerifyArgs) -> Exit {
    if let Some(dt) = a.dt {
        if !(dt.is_finite() && dt > 0.0) {
            return Err(usage_error(
                cx,
                &format!("--dt must be a positive number, got {dt}"),
            ));
        }
    }
    if let Some(dir) = &a.smt_dir {
        if let Err(e) = std::fs::create_dir_all(dir) {
            return Err(usage_error(
                cx,
                &format!("cannot create `{}`: {e}", dir.display()),
            ));
        }
    }
    let (src, m) = load_mission(cx, &a.file, missionc_compiler::Options::default())?;
    if let Some(name) = a.agent.as_deref() {
        if !m.agents.iter().any(|x| x.name == name) {
            return Err(no_agent(cx, &m, name));
        }
    }
    let opts = Options {
        agent: a.agent.clone(),
        all: a.all,
        dt: a.dt,
        bmc_steps: a.bmc_steps,
        with_shield: a.with_shield,
        no_search: a.no_search,
        search_until: a
            .budget_ms
            .map(|ms| std::time::Instant::now() + std::time::Duration::from_millis(ms)),
        no_shared_proofs: false,
    };
    // z3's own memory, capped so that a hard problem answers unknown rather
    // than exhaust the machine.
    missionc_verifier::solver::limit_memory(missionc_verifier::solver::MAX_Z3_MEMORY_MB);
    let z3 = Z3 {
        timeout_ms: a.timeout_ms,
        deadline: a
            .budget_ms
            .map(|ms| std::time::Instant::now() + std::time::Duration::from_millis(ms)),
    };
    // Recording the problems (for --smt-dir) keeps them in order, on one
    // thread; otherwise the checks run on every core.
    let solver = Recorder::new(Some(z3));
    let t0 = std::time::Instant::now();
    // On a terminal, each check shows on stderr as it finishes (the report
    // itself comes at the end, in order).
    let bar = cx.stderr_is_terminal().then(|| {
        let b = indicatif::ProgressBar::new_spinner();
        b.set_message("verifying");
        b
    });
    let progress = |agent: usize, c: &Check| {
        if let Some(b) = &bar {
            b.println(format!(
                "{}: {}",
                m.agents[agent].name,
                check_text(&m, c).trim_end()
            ));
        }
    };
    let reports = if a.smt_dir.is_some() {
        verify_with(&m, &opts, &solver, &progress)
    } else {
        verify_with(&m, &opts, &z3, &progress)
    };
    if let Some(b) = &bar {
        b.finish_and_clear();
    }
    let total = t0.elapsed();
    if let Some(dir) = &a.smt_dir {
        for (i, p) in solver.take().iter().enumerate() {
            let path = dir.join(format!("{i:04}.smt2"));
            if let Err(e) = std::fs::write(&path, p.to_smtlib()) {
                return Err(usage_error(
                    cx,
                    &format!("cannot write `{}`: {e}", path.display()),
                ));
            }
        }
    }
    let witnesses = crate::commands::witness::witnesses(&m, &reports);
    let mut witness_paths = Vec::new();
    if let Some(dir) = &a.witness_out {
        match crate::commands::witness::write(cx, &m, dir, &a.file, a.with_shield, &witnesses) {
            Ok(p) => witness_paths = p,
            Err(e) => return Err(usage_error(cx, &e)),
        }
    }
    let diags: Vec<Diagnostic> = reports.iter().flat_map(|r| diagnostics(&m, r)).collect();
    print_diagnostics(cx, &src, &diags);
    let checks = || reports.iter().flat_map(|r| &r.checks);
    // By the status names of the JSON: proved, counterexample, unknown.
    let count = |status: &str| checks().filter(|c| c.status.as_str() == status).count();
    let (failed, unknown) = (count("counterexample") > 0, count("unknown") > 0);
    let out = match a.format {
        Report::Json => {
            let agents: Vec<serde_json::Value> = reports
                .iter()
                .map(|r| {
                    serde_json::json!({
                        "agent": m.agents[r.agent].name, "dt": r.dt,
                        "path_tolerance": r.path_tolerance,
                        "skipped": r.skipped,
                        "search_runs": r.search_runs,
                        "shared_proofs": r.shared_proofs,
                        "not_covered": r.not_covered,
                        "checks": r.checks.iter().map(|c| check_json(&m, c)).collect::<Vec<_>>(),
                    })
                })
                .collect();
            format!(
                "{:#}\n",
                serde_json::json!({
                    "mission": m.name, "model": model_name(a.with_shield),
                    "agents": agents, "millis": total.as_millis() as u64,
                    "witnesses": witness_paths.iter().map(|p| p.display().to_string()).collect::<Vec<_>>(),
                    "exit": if failed { EXIT_COUNTEREXAMPLE } else if unknown { EXIT_UNKNOWN } else { EXIT_OK },
                })
            )
        }
        _ => {
            let mut s = String::new();
            for r in &reports {
                let agent = &m.agents[r.agent];
                let route = r.plan.as_ref().map_or("no plan".to_string(), |p| {
                    p.steps
                        .iter()
                        .map(|st| region(&m, st.state.region))
                        .collect::<Vec<_>>()
                        .join(" -> ")
                });
                s.push_str(&format!(
                    "agent {} (dt = {}, margin = {}, epsilon = {}, human u_max = {}): {route}\n",
                    agent.name, r.dt, agent.kappa.margin, agent.kappa.epsilon, agent.human_u_max
                ));
                if r.path_tolerance > 0.0 {
                    s.push_str(&format!(
                        "  (A != 0: the path between samples is followed along chords it strays from by at most {:.1e})\n",
                        r.path_tolerance
                    ));
                }
                let mut off_plan = false;
                for c in &r.checks {
                    if !off_plan && c.transition.is_some() && c.plan_step.is_none() {
                        off_plan = true;
                        s.push_str(if a.all {
                            "  off the plan (every transition a run can take):\n"
                        } else {
                            "  off the plan (transitions a human can push the agent onto; it re-plans there):\n"
                        });
                    }
                    s.push_str(&check_text(&m, c));
                }
                let broke = r.checks.iter().any(|c| matches!(c.status, Status::Run(_)));
                if r.search_runs > 0 && !broke {
                    s.push_str(&format!(
                        "  (searched: {} runs of the runtime under bounded human strategies, none breaks the hard part; a search, not part of the proof)\n",
                        r.search_runs
                    ));
                }
                if r.shared_proofs > 0 {
                    s.push_str(&format!(
                        "  ({} checks proved by the proof of a step they are an exact translate of: with A = 0 the closed loop commutes with translations)\n",
                        r.shared_proofs
                    ));
                }
                if r.skipped > 0 {
                    s.push_str(&format!(
                        "  ({} transitions no run can take skipped: into or out of regions forbidden whenever a run could enter them)\n",
                        r.skipped
                    ));
                }
                for what in &r.not_covered {
                    s.push_str(&format!("  not covered: {what}\n"));
                }
            }
            s.push_str(&format!("model: {}\n", model_text(a.with_shield)));
            for p in &witness_paths {
                s.push_str(&format!("witness: {}\n", p.display()));
            }
            s.push_str(&format!(
                "{} checks: {} proved, {} counterexamples, {} unknown ({:.2} s)\n",
                checks().count(),
                count("proved"),
                count("counterexample"),
                count("unknown"),
                total.as_secs_f64()
            ));
            s
        }
    };
    let written = write_output(cx, &None, &out)?;
    // `--strict` is the default now: an inconclusive check is never exit 0.
    let _ = a.strict;
    Ok(if failed {
        EXIT_COUNTEREXAMPLE
    } else if unknown {
        EXIT_UNKNOWN
    } else {
        written
    })
}

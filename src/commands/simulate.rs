//! `missionc simulate`: runs the multi-agent simulation, prints its
//! Table-II summary (or the trace as JSON), writes the trace and the plot,
//! and exits 1 when an agent did not complete its task.

use crate::ctx::{Ctx, Exit, Stop};
use crate::output::{same_file, write_atomic};
use crate::shared::{
    load_mission, no_agent, print_diagnostics, report_error, usage_error, write_output,
};
use crate::{plot, SimFormat, EXIT_INPUT};
use missionc_compiler::model::RegionId;
use missionc_compiler::CheckedMission;
use missionc_diagnostics::limits::MAX_FILE_BYTES;
use missionc_runtime::sim::{Costs, EventKind, Trace};
use std::path::Path;
use std::path::PathBuf;

/// The flags of `missionc simulate` (its `--help`; the subcommand's own line
/// is the doc comment of `Command::Simulate`).
#[derive(clap::Args, Debug)]
pub struct SimulateArgs {
    /// Mission file.
    pub file: PathBuf,
    /// Where the run goes.
    #[command(flatten)]
    pub run: crate::args::RunOutputs,
    /// Run κ alone, without the runtime's shield: the controller
    /// `verify` proves by default (replays its counterexamples).
    #[arg(long)]
    pub no_shield: bool,
    /// Replay this operator script for this agent instead of its
    /// operator (repeatable), such as a `verify --witness-out` script:
    /// `--script ag1=witness/ag1-1.csv`.
    #[arg(long = "script", value_name = "AGENT=FILE")]
    pub scripts: Vec<String>,
}

/// Runs the subcommand.
pub(crate) fn command(cx: &Ctx, a: SimulateArgs) -> Exit {
    run(
        cx,
        &a.file,
        Outputs::of(&a.run),
        a.run.format,
        Replay {
            no_shield: a.no_shield,
            scripts: &a.scripts,
        },
    )
}

/// The trace's samples as CSV for pandas or MATLAB: one row per agent and
/// sample, `t, agent, x0…, region, u_r0…, u_h0…, kappa` (as many state and
/// input columns as the widest plant; narrower agents leave theirs empty;
/// `region` is empty between boxes).
fn trace_csv(m: &CheckedMission, t: &Trace) -> Result<String, String> {
    let n = t
        .agents
        .iter()
        .flat_map(|a| a.samples.first())
        .map(|s| s.x.len())
        .max()
        .unwrap_or(0);
    let k = t
        .agents
        .iter()
        .flat_map(|a| a.samples.first())
        .map(|s| s.u_r.len().max(s.u_h.len()))
        .max()
        .unwrap_or(0);
    let mut header = vec!["t".to_string(), "agent".to_string()];
    header.extend((0..n).map(|i| format!("x{i}")));
    header.push("region".into());
    header.extend((0..k).map(|i| format!("u_r{i}")));
    header.extend((0..k).map(|i| format!("u_h{i}")));
    header.push("kappa".into());
    let cols = |v: &[f64], width: usize| -> Vec<String> {
        (0..width)
            .map(|i| v.get(i).map(|x| x.to_string()).unwrap_or_default())
            .collect()
    };
    let rows = t.agents.iter().flat_map(|a| {
        a.samples.iter().map(move |s| {
            let mut row = vec![s.t.to_string(), a.agent.clone()];
            row.extend(cols(&s.x, n));
            row.push(
                s.region
                    .map(|r| m.regions.get(r.0 as usize).name.to_string())
                    .unwrap_or_default(),
            );
            row.extend(cols(&s.u_r, k));
            row.extend(cols(&s.u_h, k));
            row.push(s.kappa.to_string());
            row
        })
    });
    crate::shared::csv_text(std::iter::once(header).chain(rows))
}

pub(crate) fn trace_json(m: &CheckedMission, t: &Trace) -> serde_json::Value {
    let name = |r: RegionId| m.regions.get(r.0 as usize).name.to_string();
    let names = |rs: &[RegionId]| rs.iter().map(|&r| name(r)).collect::<Vec<_>>();
    let agent = |j: usize| m.agents[j].name.clone();
    let agents_of = |js: &[usize]| js.iter().map(|&j| agent(j)).collect::<Vec<_>>();
    let costs = |c: &Costs| serde_json::json!({"dc": c.dc, "dd": c.dd, "dh": c.dh});
    let agents: Vec<serde_json::Value> = t
        .agents
        .iter()
        .map(|a| {
            let samples: Vec<serde_json::Value> = a
                .samples
                .iter()
                .map(|s| {
                    serde_json::json!({"t": s.t, "x": s.x, "region": s.region.map(name), "u_r": s.u_r,
                                       "u_h": s.u_h, "kappa": s.kappa})
                })
                .collect();
            let events: Vec<serde_json::Value> = a
                .events
                .iter()
                .map(|e| match &e.kind {
                    EventKind::HumanInput => serde_json::json!({"t": e.t, "kind": "human_input"}),
                    EventKind::Rejoined => serde_json::json!({"t": e.t, "kind": "rejoined"}),
                    EventKind::HUpdate(h) => serde_json::json!({"t": e.t, "kind": "h_update", "h": h}),
                    EventKind::Replan(why) => serde_json::json!({"t": e.t, "kind": "replan", "reason": why}),
                    EventKind::NoPlan(why) => serde_json::json!({"t": e.t, "kind": "no_plan", "reason": why}),
                    EventKind::Wait { on, until } => {
                        serde_json::json!({"t": e.t, "kind": "wait", "for": agent(*on), "until": until})
                    }
                    EventKind::TemporaryTask { route, yields_to } => serde_json::json!({
                        "t": e.t, "kind": "temporary_task", "route": names(route),
                        "target": route.last().map(|&r| name(r)), "yields_to": agents_of(yields_to)
                    }),
                    EventKind::Return(route) => {
                        serde_json::json!({"t": e.t, "kind": "return", "route": names(route)})
                    }
                    EventKind::GroupPlan { agents, moves } => serde_json::json!({
                        "t": e.t, "kind": "group_plan", "agents": agents_of(agents), "moves": moves
                    }),
                    EventKind::Shield => serde_json::json!({"t": e.t, "kind": "shield"}),
                    EventKind::Done => serde_json::json!({"t": e.t, "kind": "done"}),
                    EventKind::Period { k, kept } => serde_json::json!({"t": e.t, "kind": "period", "period": k, "kept": kept}),
                    EventKind::Broken(what) => serde_json::json!({"t": e.t, "kind": "broken", "what": what}),
                })
                .collect();
            let visited: Vec<serde_json::Value> =
                a.visited.iter().map(|(r, t)| serde_json::json!({"region": name(*r), "enter": t})).collect();
            serde_json::json!({
                "agent": a.agent, "samples": samples, "events": events,
                "initial_plan": costs(&a.initial_plan), "final_plan": costs(&a.final_plan), "real": costs(&a.real),
                "initial_real": costs(&a.initial_real),
                "visited": visited, "h": a.h, "done": a.done, "done_at": a.done_at, "why": a.why,
                "broken": a.broken.as_ref().map(|b| broken_json(m, b)),
            })
        })
        .collect();
    serde_json::json!({"mission": t.mission, "dt": t.dt, "end": t.end, "agents": agents})
}

/// How a run broke the hard part (the trace's `broken`, and `verify`'s
/// `runtime`, INTERFACES.md).
pub(crate) fn broken_json(
    m: &CheckedMission,
    b: &missionc_runtime::sim::Broken,
) -> serde_json::Value {
    let name = |r: RegionId| m.regions.get(r.0 as usize).name.to_string();
    serde_json::json!({
        "t": b.t, "kind": b.kind.as_str(), "region": b.region.map(name), "x": b.x,
        "transition": [name(b.transition.0), name(b.transition.1)],
    })
}

pub(crate) fn summary(m: &CheckedMission, t: &Trace) -> String {
    let name = |r: RegionId| m.regions.get(r.0 as usize).name.to_string();
    let mut s = String::new();
    // By name: a trace of some agents only (`missionc agent`) prints theirs.
    for a in &t.agents {
        let Some(agent) = m.agents.iter().find(|x| x.name == a.agent) else {
            continue;
        };
        s.push_str(&format!(
            "agent {} (h {} -> {}{})\n",
            a.agent,
            agent.preference.h,
            a.h,
            if a.done { "" } else { ", task not completed" }
        ));
        s.push_str("        initial plan/trajectory    final plan/trajectory\n");
        s.push_str("         estimate      real        estimate      real\n");
        for (label, f) in [("dc", 0), ("dd", 1), ("dh", 2)] {
            let v = |c: &Costs| [c.dc, c.dd, c.dh][f];
            s.push_str(&format!(
                "  {label:<4} {:>9.4} {:>9.4}       {:>9.4} {:>9.4}\n",
                v(&a.initial_plan),
                v(&a.initial_real),
                v(&a.final_plan),
                v(&a.real)
            ));
        }
        let route: Vec<String> = a.visited.iter().map(|(r, _)| name(*r)).collect();
        s.push_str(&format!("  visited: {}\n", route.join(" ")));
        for e in &a.events {
            let what = event_text(m, e);
            s.push_str(&format!("  {:>8.3}  {what}\n", e.t));
        }
    }
    s
}

/// How the summary (and `console`'s page) says what happened.
pub(crate) fn event_text(m: &CheckedMission, e: &missionc_runtime::sim::Event) -> String {
    let name = |r: RegionId| m.regions.get(r.0 as usize).name.to_string();
    let names = |rs: &[RegionId]| rs.iter().map(|&r| name(r)).collect::<Vec<_>>().join(" ");
    let agents_of = |js: &[usize]| {
        js.iter()
            .map(|&j| m.agents[j].name.clone())
            .collect::<Vec<_>>()
            .join(", ")
    };
    match &e.kind {
        EventKind::HumanInput => "human input".to_string(),
        EventKind::Rejoined => "rejoined (process restarted)".to_string(),
        EventKind::HUpdate(h) => format!("learned h = {h}"),
        EventKind::Replan(why) => format!("re-planned ({why})"),
        EventKind::NoPlan(why) => format!("{why}; trying again"),
        EventKind::Wait { on, until } => {
            format!("waiting for {} until {until:.3}", m.agents[*on].name)
        }
        EventKind::TemporaryTask { route, yields_to } => format!(
            "temporary task: out of the way of {} via {}",
            agents_of(yields_to),
            names(route)
        ),
        EventKind::Return(route) => {
            format!("back to where it finished via {}", names(route))
        }
        EventKind::GroupPlan { agents, moves } => {
            format!("joint schedule of {} ({moves} moves)", agents_of(agents))
        }
        EventKind::Shield => "human input dropped to keep the hard specification".to_string(),
        EventKind::Done => "task done".to_string(),
        EventKind::Period { k, kept: true } => format!("patrol period {k} kept"),
        EventKind::Period { k, kept: false } => {
            format!("patrol period {k} ended with an eventuality still waiting")
        }
        EventKind::Broken(what) => format!("HARD PART BROKEN ({what})"),
    }
}

/// The files `simulate` writes besides stdout.
pub(crate) struct Outputs<'a> {
    /// `--out`: the trace, JSON or CSV.
    pub(crate) trace: Option<&'a Path>,
    /// `--plot`: the SVG figure.
    pub(crate) plot: Option<&'a Path>,
    /// `--html`: the replay page.
    pub(crate) html: Option<&'a Path>,
    /// `--rosbag`: the rosbag2 directory.
    pub(crate) rosbag: Option<&'a Path>,
}

impl Outputs<'_> {
    /// The files a run writes besides stdout, as its command line names them.
    pub(crate) fn of(run: &crate::args::RunOutputs) -> Outputs<'_> {
        Outputs {
            trace: run.out.as_deref(),
            plot: run.plot.as_deref(),
            html: run.html.as_deref(),
            rosbag: run.rosbag.as_deref(),
        }
    }
}

/// `simulate`'s replay flags: the runtime without its shield, and scripts
/// that replace agents' operators.
pub(crate) struct Replay<'a> {
    /// `--no-shield`.
    pub(crate) no_shield: bool,
    /// `--script AGENT=FILE`, each as given.
    pub(crate) scripts: &'a [String],
}

pub(crate) fn run(
    cx: &Ctx,
    file: &Path,
    outputs: Outputs<'_>,
    format: SimFormat,
    replay: Replay<'_>,
) -> Exit {
    use missionc_runtime::sim::Models;
    check_outputs(cx, file, &outputs)?;
    let (mut m, mut scripts) = load(cx, file)?;
    m.simulation.shield = !replay.no_shield;
    for given in replay.scripts {
        let Some((name, path)) = given.split_once('=') else {
            return Err(usage_error(
                cx,
                &format!("`--script {given}`: expected AGENT=FILE"),
            ));
        };
        let Some(i) = m.agents.iter().position(|a| a.name == name) else {
            return Err(no_agent(cx, &m, name));
        };
        let inputs = m.dynamics[m.agents[i].dynamics].b.ncols();
        match read_script(cx, Path::new(path))
            .and_then(|t| missionc_runtime::sim::parse_script(&t, inputs))
        {
            Ok(sc) => {
                m.operators.retain(|o| o.agent != i);
                scripts[i] = Some(sc);
            }
            Err(e) => {
                report_error(cx, &format!("operator script `{path}`: {e}"));
                return Err(Stop(EXIT_INPUT));
            }
        }
    }
    let models = Models::new(&m);
    // A progress bar on a terminal, for runs of more than a second or so.
    let steps = (m.simulation.horizon / m.simulation.dt) as u64;
    let bar = (cx.stderr_is_terminal() && steps > 100_000).then(|| {
        let b = indicatif::ProgressBar::new(1000);
        // Drawn only after a second of work, so short runs do not flash.
        b.set_draw_target(indicatif::ProgressDrawTarget::hidden());
        if let Ok(style) =
            indicatif::ProgressStyle::with_template("{msg} [{bar:40}] {percent:>3}% (eta {eta})")
        {
            b.set_style(style.progress_chars("=> "));
        }
        b.set_message(format!(
            "simulating {} s of {} agents",
            m.simulation.horizon,
            m.agents.len()
        ));
        b
    });
    let started = std::time::Instant::now();
    let mut shown = false;
    let mut progress = |f: f64| {
        if let Some(b) = &bar {
            if !shown && started.elapsed() > std::time::Duration::from_secs(1) {
                b.set_draw_target(indicatif::ProgressDrawTarget::stderr());
                shown = true;
            }
            b.set_position((f * 1000.0) as u64);
        }
    };
    // The samples are kept only for what shows them: a summary alone
    // needs the events and region entries.
    let samples = outputs.trace.is_some()
        || outputs.plot.is_some()
        || outputs.html.is_some()
        || outputs.rosbag.is_some()
        || format != SimFormat::Text;
    // A signal stops the run where it is: the summary, the trace and each
    // unfinished agent's reason are written all the same.
    // (Only as the process itself: a host program's signals are its own.)
    let own = cx.owns_process();
    if own {
        crate::signals::catch_termination();
    }
    let stop = || own && crate::signals::caught().is_some();
    let control = missionc_runtime::sim::Control {
        samples,
        stop: &stop,
        live: None,
    };
    let result =
        missionc_runtime::sim::simulate_keeping(&m, &models, &scripts, &mut progress, control);
    if let Some(b) = &bar {
        b.finish_and_clear();
    }
    match result {
        Ok(trace) => finish(cx, &m, &trace, &outputs, format),
        Err(e) => Err(sim_error(cx, e)),
    }
}

/// Refuses outputs that name the mission file or one another.
pub(crate) fn check_outputs(cx: &Ctx, file: &Path, outputs: &Outputs<'_>) -> Result<(), Stop> {
    let named = [
        ("--out", outputs.trace),
        ("--plot", outputs.plot),
        ("--html", outputs.html),
        ("--rosbag", outputs.rosbag),
    ];
    let named: Vec<(&str, &Path)> = named
        .iter()
        .filter_map(|(f, p)| p.map(|p| (*f, p)))
        .collect();
    if let Some(dir) = outputs.rosbag {
        if cfg!(not(feature = "net")) {
            return Err(usage_error(
                cx,
                "`--rosbag`: this build has no ROS 2 support (the `net` feature)",
            ));
        }
        if dir.exists() {
            return Err(usage_error(
                cx,
                &format!(
                    "`--rosbag {}` exists; a rosbag is a new directory",
                    dir.display()
                ),
            ));
        }
    }
    // Never write over the mission, nor one output over another.
    for (i, (flag, p)) in named.iter().enumerate() {
        if same_file(p, file) {
            return Err(usage_error(
                cx,
                &format!(
                    "`{}` is the mission file; choose another output",
                    p.display()
                ),
            ));
        }
        for (other, q) in &named[..i] {
            if p == q || crate::output::same_target(p, q) {
                return Err(usage_error(
                    cx,
                    &format!("`{other}` and `{flag}` name the same file"),
                ));
            }
        }
    }
    Ok(())
}

/// The checked mission and its operators' scripts (files relative to the
/// mission file).
pub(crate) fn load(
    cx: &Ctx,
    file: &Path,
) -> Result<(CheckedMission, Vec<Option<missionc_runtime::sim::Script>>), Stop> {
    let (src, m) = load_mission(cx, file, missionc_compiler::Options::default())?;
    let mut scripts: Vec<Option<missionc_runtime::sim::Script>> = vec![None; m.agents.len()];
    let (base, root) = (crate::input::mission_dir(file), cx.root_for(file));
    for op in &m.operators {
        if let missionc_compiler::model::OperatorKind::Script(path, span) = &op.kind {
            let full = base.join(path);
            let inputs = m.dynamics[m.agents[op.agent].dynamics].b.ncols();
            let found = match crate::input::named(&root, &base, path) {
                Ok(p) => p,
                Err(missionc_compiler::FileError::Outside(e)) => {
                    let d = missionc_compiler::FileError::outside(*span, e);
                    print_diagnostics(cx, &src, &[d]);
                    return Err(Stop(EXIT_INPUT));
                }
                Err(missionc_compiler::FileError::Unreadable(e)) => {
                    report_error(cx, &format!("operator script `{}`: {e}", full.display()));
                    return Err(Stop(EXIT_INPUT));
                }
            };
            let parsed = read_script(cx, &found)
                .and_then(|t| missionc_runtime::sim::parse_script(&t, inputs));
            match parsed {
                Ok(sc) => scripts[op.agent] = Some(sc),
                Err(e) => {
                    report_error(cx, &format!("operator script `{}`: {e}", full.display()));
                    return Err(Stop(EXIT_INPUT));
                }
            }
        }
    }
    Ok((m, scripts))
}

/// Reports why a run could not start; the exit code.
pub(crate) fn sim_error(cx: &Ctx, e: missionc_runtime::sim::SimError) -> Stop {
    use missionc_runtime::sim::SimError;
    let text = match e {
        SimError::TooManySteps(n) => format!(
            "the simulation would take {n} agent-steps, more than {}; raise `dt` or lower `horizon`",
            missionc_runtime::sim::MAX_SIM_STEPS
        ),
        SimError::NoPlan(a) => format!("agent `{a}` has no plan"),
        SimError::Resume => "the state handed to the rejoining agent is not of this mission".to_string(),
        SimError::Fenced => "this agent's process was paused past its lease (`--timeout-ms`), asked to rejoin the run and was not taken back within the join time".to_string(),
        SimError::NoController(a) => format!(
            "the dynamics of agent `{a}` have no nominal controller (B is not of full row rank)"
        ),
    };
    report_error(cx, &text);
    Stop(EXIT_INPUT)
}

/// Writes a run's trace, plot and replay, prints what stdout gets, and
/// the exit code: 1 when an agent did not complete its task.
pub(crate) fn finish(
    cx: &Ctx,
    m: &CheckedMission,
    trace: &Trace,
    outputs: &Outputs<'_>,
    format: SimFormat,
) -> Exit {
    let (out, plot_to) = (outputs.trace, outputs.plot);
    // Built once, and only when something writes it.
    let json_cell = std::cell::OnceCell::new();
    let json = || json_cell.get_or_init(|| trace_json(m, trace));
    let csv = || trace_csv(m, trace);
    if let Some(p) = out {
        let bytes = if p.extension().is_some_and(|e| e.eq_ignore_ascii_case("csv")) {
            match csv() {
                Ok(t) => t,
                Err(e) => return Err(usage_error(cx, &format!("cannot write the CSV: {e}"))),
            }
        } else {
            format!("{:#}\n", json())
        };
        if let Err(e) = write_atomic(cx, p, bytes.as_bytes()) {
            return Err(usage_error(
                cx,
                &format!("cannot write `{}`: {e}", p.display()),
            ));
        }
    }
    #[cfg(feature = "net")]
    if let Some(dir) = outputs.rosbag {
        if let Err(e) = crate::rosbag::write(m, trace, dir) {
            return Err(usage_error(cx, &e));
        }
    }
    if let Some(p) = plot_to {
        match plot::svg(m, trace) {
            Ok(svg) => {
                if let Err(e) = write_atomic(cx, p, svg.as_bytes()) {
                    return Err(usage_error(
                        cx,
                        &format!("cannot write `{}`: {e}", p.display()),
                    ));
                }
            }
            Err(e) => return Err(usage_error(cx, &format!("cannot plot: {e}"))),
        }
    }
    if let Some(p) = outputs.html {
        match crate::replay::html(m, trace, json()) {
            Ok(page) => {
                if let Err(e) = write_atomic(cx, p, page.as_bytes()) {
                    return Err(usage_error(
                        cx,
                        &format!("cannot write `{}`: {e}", p.display()),
                    ));
                }
            }
            Err(e) => return Err(usage_error(cx, &format!("cannot write the replay: {e}"))),
        }
    }
    let text = match format {
        SimFormat::Json => format!("{:#}\n", json()),
        SimFormat::Csv => match csv() {
            Ok(t) => t,
            Err(e) => return Err(usage_error(cx, &format!("cannot write the CSV: {e}"))),
        },
        SimFormat::Text => summary(m, trace),
    };
    let code = write_output(cx, &None, &text)?;
    // A run that ends with an agent's task not done is not a success.
    let unfinished: Vec<_> = trace.agents.iter().filter(|a| !a.done).collect();
    if !unfinished.is_empty() {
        for a in &unfinished {
            report_error(
                cx,
                &format!(
                    "agent `{}` did not complete its task by the end of the run (horizon {}): {}",
                    a.agent,
                    m.simulation.horizon,
                    a.why.as_deref().unwrap_or("its automaton does not accept")
                ),
            );
        }
        // Stopped by a signal: its usual exit code, after what was asked.
        if let Some(sig) = crate::signals::caught().filter(|_| cx.owns_process()) {
            return Err(Stop(128 + sig));
        }
        return Err(Stop(EXIT_INPUT));
    }
    Ok(code)
}

/// An operator script's text: a regular file (or standard input) of at most
/// `MAX_FILE_BYTES` (a FIFO or `/dev/zero` would hang or exhaust memory).
fn read_script(cx: &Ctx, path: &Path) -> Result<String, String> {
    let bytes = crate::input::read_bounded(cx, path).map_err(|e| match e {
        crate::input::ReadError::Io(e) => e,
        crate::input::ReadError::NotAFile(what) => what.to_string(),
        crate::input::ReadError::TooLarge(_) => format!("larger than {MAX_FILE_BYTES} bytes"),
    })?;
    String::from_utf8(bytes).map_err(|_| "not UTF-8".to_string())
}

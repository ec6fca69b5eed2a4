//! `missionc agent`: runs one agent of the mission as its own process,
//! talking to the other agents' processes over zenoh (docs/DISTRIBUTED.md):
//! its plan, κ, human, learning and Algorithm 3 here, the others' states
//! from the network, one round per step as `simulate` runs them.

use super::simulate::{finish, load, sim_error, Outputs};
use crate::cli::{ClockArg, FaultArgs};
use crate::render::MessageFormat;
use crate::shared::usage_error;
use crate::{SimFormat, EXIT_INPUT};
use missionc_net::wire::{encode_report, Report, VERSION};
use missionc_net::{Options, ZenohPeers};
use missionc_runtime::sim::{simulate_as, simulate_live, Models, Trace};
use std::path::Path;
use std::time::{Duration, Instant};

/// What `missionc agent` is given besides the mission.
pub(crate) struct AgentArgs<'a> {
    pub(crate) agent: &'a str,
    pub(crate) listen: &'a [String],
    pub(crate) connect: &'a [String],
    pub(crate) timeout_ms: u64,
    pub(crate) faults: FaultArgs,
    pub(crate) crash_after: Option<u64>,
    pub(crate) rejoin: bool,
    pub(crate) clock: ClockArg,
    pub(crate) human_topic: bool,
    pub(crate) report: Option<&'a Path>,
    pub(crate) format: SimFormat,
}

/// The key of a mission's topics: its name, else the file's stem, kept to
/// the characters a zenoh key may hold.
pub(crate) fn mission_key(name: Option<&str>, file: &Path) -> String {
    let raw = name.map(str::to_string).unwrap_or_else(|| {
        file.file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default()
    });
    let key: String = raw
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '_' || c == '-' {
                c
            } else {
                '_'
            }
        })
        .collect();
    if key.is_empty() {
        "mission".to_string()
    } else {
        key
    }
}

pub(crate) fn run(fmt: MessageFormat, file: &Path, args: AgentArgs<'_>) -> i32 {
    if let Err(e) = args.faults.check() {
        return usage_error(&e);
    }
    if args
        .report
        .is_some_and(|p| crate::output::same_file(p, file))
    {
        return usage_error("`--report` is the mission file; choose another output");
    }
    let (m, mut scripts) = match load(fmt, file) {
        Ok(x) => x,
        Err(code) => return code,
    };
    let Some(me) = m.agents.iter().position(|a| a.name == args.agent) else {
        let names: Vec<&str> = m.agents.iter().map(|a| a.name.as_str()).collect();
        return usage_error(&format!(
            "no agent `{}` in the mission (its agents: {})",
            args.agent,
            names.join(", ")
        ));
    };
    let names: Vec<String> = m.agents.iter().map(|a| a.name.clone()).collect();
    let options = Options {
        listen: args.listen.to_vec(),
        connect: args.connect.to_vec(),
        timeout: Duration::from_millis(args.timeout_ms.max(1)),
        drop: args.faults.drop,
        late: args.faults.late,
        delay: Duration::from_millis(args.faults.delay_ms),
        crash: args.crash_after.map(|after| missionc_net::Crash {
            after,
            exit: killed,
        }),
        ..Options::default()
    };
    let key = mission_key(m.name.as_deref(), file);
    let mut peers = match ZenohPeers::open(&key, names.clone(), me, options) {
        Ok(p) => p,
        Err(e) => {
            crate::shared::report_error(&e);
            return EXIT_INPUT;
        }
    };
    if args.human_topic {
        let inputs = m.dynamics[m.agents[me].dynamics].b.ncols();
        if let Err(e) = peers.listen_human(&key, inputs) {
            crate::shared::report_error(&e);
            return EXIT_INPUT;
        }
        // A human can steer it: its script (perhaps empty) grows with what
        // the topic brings.
        if scripts.len() <= me {
            scripts.resize(m.agents.len(), None);
        }
        scripts[me].get_or_insert_with(Vec::new);
    }
    let models = Models::new(&m);
    let resume = if args.rejoin {
        match peers.rejoin() {
            Some(r) => Some(r),
            None => {
                crate::shared::report_error(&format!(
                    "agent `{}` was not taken back within the join time; is the run still going?",
                    args.agent
                ));
                return EXIT_INPUT;
            }
        }
    } else {
        None
    };
    let missing = if resume.is_some() {
        Vec::new()
    } else {
        peers.join()
    };
    if !missing.is_empty() {
        let who: Vec<&str> = missing.iter().map(|&j| names[j].as_str()).collect();
        crate::shared::report_error(&format!(
            "agent `{}` heard nothing from {} within the join time; are their processes running and connected?",
            args.agent,
            who.join(", ")
        ));
        return EXIT_INPUT;
    }
    let started = Instant::now();
    let result = match args.clock {
        ClockArg::Shared => simulate_as(&m, &models, &scripts, &mut peers, resume),
        ClockArg::Wall => {
            peers.wall_clock(Duration::from_secs_f64(m.simulation.dt));
            simulate_live(&m, &models, &scripts, &mut peers, resume)
        }
    };
    let (trace, lost) = match result {
        Ok(x) => x,
        Err(e) => return sim_error(e),
    };
    let last_step = ((trace.end / m.simulation.dt).round() as u64).saturating_sub(1);
    peers.finish(last_step);
    let seconds = started.elapsed().as_secs_f64();
    if let Some(why) = peers.human_refused() {
        crate::shared::report_error(&format!(
            "agent `{}` refused a human input from its topic: {why}",
            args.agent
        ));
    }
    for &(j, k) in peers.returned() {
        crate::shared::report_error(&format!(
            "agent `{}` took agent `{}` back at t = {:.3}: its process restarted and resumed from its last state",
            args.agent,
            names[j],
            k as f64 * m.simulation.dt
        ));
    }
    for &j in &lost {
        crate::shared::report_error(&format!(
            "agent `{}` lost agent `{}`: its messages stopped; it was a static obstacle where last seen",
            args.agent, names[j]
        ));
    }
    let own = trace.agents[me].clone();
    if let Some(path) = args.report {
        let c = peers.counts();
        let report = Report {
            version: VERSION,
            agent: me as u32,
            trace: own.clone(),
            end: trace.end,
            lost: lost.iter().map(|&j| j as u32).collect(),
            counts: [
                c.sent,
                c.dropped,
                c.received,
                c.duplicates,
                c.refused,
                c.wants,
            ],
            seconds,
        };
        if let Err(e) = crate::output::write_atomic(path, &encode_report(&report)) {
            return usage_error(&format!("cannot write `{}`: {e}", path.display()));
        }
        return 0;
    }
    let mine = Trace {
        agents: vec![own],
        ..trace
    };
    let outputs = Outputs {
        trace: None,
        plot: None,
        html: None,
    };
    finish(&m, &mine, &outputs, args.format)
}

/// How `--crash-after` ends the process: at once, as a kill does (137, no
/// bye, nothing flushed).
fn killed() -> ! {
    std::process::exit(137)
}

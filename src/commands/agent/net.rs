//! The run of `missionc agent` (docs/DISTRIBUTED.md): its plan, κ, human,
//! learning and Algorithm 3 here, the others' states from the network, one
//! round per step as `simulate` runs them.

use super::AgentArgs;
use crate::args::ClockArg;
use crate::commands::simulate::{finish, load, sim_error, Outputs};
use crate::ctx::{Ctx, Exit, Stop};
use crate::shared::{report_error, usage_error};
use crate::EXIT_INPUT;
use missionc_net::wire::{encode_report, Report, VERSION};
use missionc_net::{Options, ZenohPeers};
use missionc_runtime::sim::{simulate_as, simulate_live, Models, Trace};
use std::path::Path;
use std::time::{Duration, Instant};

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

pub(crate) fn run(cx: &Ctx, args: &AgentArgs) -> Exit {
    let file = &args.file;
    if let Err(e) = args.faults.check() {
        return Err(usage_error(cx, &e));
    }
    let endpoints = [&args.listen, &args.connect];
    if let Some(e) = endpoints
        .iter()
        .find_map(|l| missionc_net::check_endpoints(l).err())
    {
        return Err(usage_error(cx, &e));
    }
    if args
        .report
        .as_deref()
        .is_some_and(|p| crate::output::same_file(p, file))
    {
        return Err(usage_error(
            cx,
            "`--report` is the mission file; choose another output",
        ));
    }
    missionc_net::zenoh_log_from_env();
    let zenoh = match &args.session.zenoh_config {
        Some(path) => Some(zenoh_config(cx, path)?),
        None => None,
    };
    let (m, mut scripts) = load(cx, file)?;
    let Some(me) = m.agents.iter().position(|a| a.name == args.agent) else {
        let names: Vec<&str> = m.agents.iter().map(|a| a.name.as_str()).collect();
        return Err(usage_error(
            cx,
            &format!(
                "no agent `{}` in the mission (its agents: {})",
                args.agent,
                names.join(", ")
            ),
        ));
    };
    let names: Vec<String> = m.agents.iter().map(|a| a.name.clone()).collect();
    let tls = match &args.session.tls {
        Some(dir) => {
            super::check_secure_endpoints(cx, &[&args.listen, &args.connect])?;
            Some(super::read_tls(cx, dir, &args.agent, &names)?)
        }
        None => None,
    };
    let ros2 = if args.session.ros2 {
        match ros_domain(args.session.ros_domain) {
            Ok(domain) => Some(ros_options(&m, domain)),
            Err(e) => return Err(usage_error(cx, &e)),
        }
    } else {
        None
    };
    let join = args.session.join_ms.map_or_else(
        || missionc_net::default_join(m.agents.len()),
        Duration::from_millis,
    );
    let options = Options {
        listen: args.listen.to_vec(),
        connect: args.connect.to_vec(),
        timeout: Duration::from_millis(args.session.timeout_ms.max(1)),
        join,
        zenoh,
        tls,
        ros2,
        drop: args.faults.drop,
        late: args.faults.late,
        delay: Duration::from_millis(args.faults.delay_ms),
        crash: args.crash_after.map(|after| missionc_net::Crash {
            after,
            exit: killed,
        }),
        ..Options::default()
    };
    let key = match &args.session.run_id {
        Some(run) => run.clone(),
        None => mission_key(m.name.as_deref(), file),
    };
    if let Err(e) = missionc_net::check_run(&key) {
        return Err(usage_error(cx, &e));
    }
    let mut peers = match ZenohPeers::open(&key, names.clone(), me, options) {
        Ok(p) => p,
        Err(e) => {
            report_error(cx, &e);
            return Err(Stop(EXIT_INPUT));
        }
    };
    if args.human_topic {
        let inputs = m.dynamics[m.agents[me].dynamics].b.ncols();
        if let Err(e) = peers.listen_human(&key, inputs) {
            report_error(cx, &e);
            return Err(Stop(EXIT_INPUT));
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
                report_error(
                    cx,
                    &format!(
                    "agent `{}` was not taken back within the join time; is the run still going?",
                    args.agent
                ),
                );
                return Err(Stop(EXIT_INPUT));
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
    let others = peers.other_runs();
    let other_runs = (!others.is_empty()).then(|| {
        format!(
            "agents of another run of this mission are on this network and were ignored: {} (this process's run is `{key}`; `--run` sets it)",
            others
                .iter()
                .map(|r| format!("`{r}`"))
                .collect::<Vec<_>>()
                .join(", ")
        )
    });
    if !missing.is_empty() {
        let who: Vec<&str> = missing.iter().map(|&j| names[j].as_str()).collect();
        report_error(cx, &format!(
            "agent `{}` heard nothing from {} of run `{key}` within the join time ({:.1} s; `--join-ms` sets it); are their processes running and connected?{}",
            args.agent,
            who.join(", "),
            join.as_secs_f64(),
            other_runs.as_deref().map(|o| format!(" {o}")).unwrap_or_default()
        ));
        return Err(Stop(EXIT_INPUT));
    }
    if let Some(o) = &other_runs {
        report_error(cx, &format!("agent `{}`: {o}", args.agent));
    }
    if matches!(args.clock, ClockArg::Wall) {
        check_clocks(cx, args, &peers, &names)?;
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
        Err(e) => return Err(sim_error(cx, e)),
    };
    let last_step = ((trace.end / m.simulation.dt).round() as u64).saturating_sub(1);
    peers.finish(last_step);
    let seconds = started.elapsed().as_secs_f64();
    if let Some(why) = peers.human_refused() {
        report_error(
            cx,
            &format!(
                "agent `{}` refused a human input from its topic: {why}",
                args.agent
            ),
        );
    }
    if peers.fenced() > 0 {
        report_error(cx, &format!(
            "agent `{}` was paused past its lease ({} ms) {} time(s) and rejoined the run from the state the others had of it",
            args.agent,
            args.session.timeout_ms,
            peers.fenced()
        ));
    }
    for &(j, k) in peers.returned() {
        report_error(cx, &format!(
            "agent `{}` took agent `{}` back at t = {:.3}: its process restarted or was paused, and resumed from its last state",
            args.agent,
            names[j],
            k as f64 * m.simulation.dt
        ));
    }
    let refused = peers.counts().refused;
    if refused > 0 {
        report_error(cx, &format!(
            "agent `{}` refused {refused} message(s) on the run's keys: another version's, malformed, or not from the agent whose key they came on (another peer publishing on it: `--tls` keeps every peer to its own agent's keys)",
            args.agent
        ));
    }
    for &j in &lost {
        report_error(cx, &format!(
            "agent `{}` lost agent `{}`: its messages stopped; it was a static obstacle where last seen",
            args.agent, names[j]
        ));
    }
    let furthest = peers.clocks().furthest(true);
    if let Some((j, o)) =
        furthest.filter(|(_, o)| o.at_least_us() > args.session.max_skew_ms * 1000)
    {
        report_error(cx, &format!(
            "agent `{}`: during the run agent `{}`'s clock was {} from this one's, more than `--max-skew-ms` {}",
            args.agent, names[j], offset_text(o), args.session.max_skew_ms
        ));
    }
    let c = peers.counts();
    peers.leave();
    let own = trace.agents[me].clone();
    if let Some(path) = &args.report {
        let report = Report {
            version: VERSION,
            agent: me as u32,
            trace: own.clone(),
            end: trace.end,
            lost: lost.iter().map(|&j| j as u32).collect(),
            seen: lost
                .iter()
                .filter_map(|&j| trace.agents.get(j).cloned())
                .collect(),
            counts: [
                c.sent,
                c.dropped,
                c.received,
                c.duplicates,
                c.refused,
                c.wants,
                c.diverged,
            ],
            seconds,
            clock: furthest.map(|(j, o)| (j as u32, o.offset_us, o.within_us)),
        };
        if let Err(e) = crate::output::write_atomic(cx, path, &encode_report(&report)) {
            return Err(usage_error(
                cx,
                &format!("cannot write `{}`: {e}", path.display()),
            ));
        }
        return Ok(crate::EXIT_OK);
    }
    let mine = Trace {
        agents: vec![own],
        ..trace
    };
    let outputs = Outputs {
        trace: None,
        plot: None,
        html: None,
        rosbag: None,
    };
    finish(cx, &m, &mine, &outputs, args.format)
}

/// A wall-clock run is refused when a peer's clock was certainly further
/// off at join than `--max-skew-ms`: the agents' ticks would not be the
/// same instants (docs/DISTRIBUTED.md "Clocks").
fn check_clocks(
    cx: &Ctx,
    args: &AgentArgs,
    peers: &ZenohPeers,
    names: &[String],
) -> Result<(), Stop> {
    let bound = Duration::from_millis(args.session.max_skew_ms);
    let over = peers.clocks().over(bound);
    if over.is_empty() {
        return Ok(());
    }
    let who: Vec<String> = over
        .iter()
        .map(|&(j, o)| format!("`{}` {}", names[j], offset_text(o)))
        .collect();
    report_error(cx, &format!(
        "agent `{}` refuses the wall clock: clocks differ by more than `--max-skew-ms` {} ({}, measured by round trip); synchronise the machines' clocks (NTP, chrony) or run on the shared clock",
        args.agent,
        args.session.max_skew_ms,
        who.join(", ")
    ));
    // The session stays open a moment, so that the peers still measuring
    // this clock get their answer (and refuse too).
    std::thread::sleep(Duration::from_secs(1));
    Err(Stop(EXIT_INPUT))
}

/// A clock offset as text: `+2000.1 ms (± 0.2 ms)`.
pub(crate) fn offset_text(o: missionc_net::clocks::Offset) -> String {
    format!(
        "{:+.1} ms (± {:.1} ms)",
        o.offset_us as f64 / 1000.0,
        o.within_us as f64 / 1000.0
    )
}

/// The ROS 2 domain: `--ros-domain`, else `ROS_DOMAIN_ID`, else 0 (ROS 2
/// takes 0 to 232).
pub(crate) fn ros_domain(given: Option<u32>) -> Result<u32, String> {
    let domain = match given {
        Some(d) => d,
        None => match std::env::var("ROS_DOMAIN_ID") {
            Ok(text) if !text.trim().is_empty() => text
                .trim()
                .parse()
                .map_err(|_| format!("`ROS_DOMAIN_ID` is `{text}`, not a domain number"))?,
            _ => 0,
        },
    };
    if domain > 232 {
        return Err(format!("ROS 2 domain {domain}: ROS 2 takes 0 to 232"));
    }
    Ok(domain)
}

/// What the ROS 2 side needs of the mission: each region's name and centre.
fn ros_options(
    m: &missionc_compiler::CheckedMission,
    domain: u32,
) -> missionc_net::ros::RosOptions {
    missionc_net::ros::RosOptions {
        domain,
        regions: crate::rosbag::regions(m),
        dt: m.simulation.dt,
    }
}

/// The text of a `--zenoh-config` file: a regular file of at most
/// `MAX_ZENOH_CONFIG_BYTES`, that zenoh reads; else a usage error.
pub(crate) fn zenoh_config(cx: &Ctx, path: &Path) -> Result<String, Stop> {
    use missionc_diagnostics::limits::MAX_ZENOH_CONFIG_BYTES;
    let text = missionc_compiler::read_regular(path, MAX_ZENOH_CONFIG_BYTES)
        .map_err(|e| e.reason(MAX_ZENOH_CONFIG_BYTES))
        .and_then(|b| String::from_utf8(b).map_err(|_| "it is not UTF-8".to_string()))
        .map_err(|e| {
            usage_error(
                cx,
                &format!(
                    "cannot read the zenoh configuration `{}`: {e}",
                    path.display()
                ),
            )
        })?;
    missionc_net::check_zenoh_config(&text)
        .map_err(|e| usage_error(cx, &format!("`{}`: {e}", path.display())))?;
    Ok(text)
}

/// How `--crash-after` ends the process: at once, as a kill does (137, no
/// bye, nothing flushed).
fn killed() -> ! {
    std::process::exit(137)
}

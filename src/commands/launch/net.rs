//! The run of `missionc launch`: one `missionc agent` process per agent of
//! the mission on loopback, waited for, their traces gathered into
//! `simulate`'s trace and `simulate`'s summary printed; `--out`, `--plot`
//! and `--html` work as there.

use super::LaunchArgs;
use crate::commands::simulate::{check_outputs, finish, load, Outputs};
use crate::ctx::{Ctx, Exit, Stop};
use crate::shared::{report_error, usage_error};
use crate::EXIT_INPUT;
use missionc_net::wire::decode_report;
use missionc_runtime::sim::Trace;
use std::path::Path;
use std::process::{Command, Stdio};

/// Free ports on loopback, one per agent (bound, then released for the
/// agent to listen on): TCP's, or UDP's for QUIC (`--tls`).
fn free_ports(n: usize, udp: bool) -> std::io::Result<Vec<u16>> {
    if udp {
        let held: Vec<std::net::UdpSocket> = (0..n)
            .map(|_| std::net::UdpSocket::bind("127.0.0.1:0"))
            .collect::<Result<_, _>>()?;
        return held
            .iter()
            .map(|s| s.local_addr().map(|a| a.port()))
            .collect();
    }
    let held: Vec<std::net::TcpListener> = (0..n)
        .map(|_| std::net::TcpListener::bind("127.0.0.1:0"))
        .collect::<Result<_, _>>()?;
    held.iter()
        .map(|l| l.local_addr().map(|a| a.port()))
        .collect()
}

/// `--crash-after AGENT:K`: the agent's index and K.
fn crash_of(m: &missionc_compiler::CheckedMission, text: &str) -> Result<(usize, u64), String> {
    let (name, k) = text
        .rsplit_once(':')
        .ok_or_else(|| format!("`--crash-after` takes AGENT:K, not `{text}`"))?;
    let k = k
        .parse::<u64>()
        .map_err(|_| format!("`--crash-after`: `{k}` is not a step number"))?;
    let i = m
        .agents
        .iter()
        .position(|a| a.name == name)
        .ok_or_else(|| format!("`--crash-after`: no agent `{name}` in the mission"))?;
    Ok((i, k))
}

/// A run id of its own for mission key `mission`: the key (cut to 47
/// characters) and 16 hexadecimal digits that differ from launch to
/// launch (std's randomly keyed hasher over the time and the process id).
fn fresh_run(mission: &str) -> String {
    use std::hash::{BuildHasher, Hasher};
    let mut h = std::collections::hash_map::RandomState::new().build_hasher();
    h.write_u32(std::process::id());
    h.write_u128(
        std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map_or(0, |d| d.as_nanos()),
    );
    let head: String = mission.chars().take(47).collect();
    format!("{head}-{:016x}", h.finish())
}

/// A directory of its own under the system's temporary directory, named
/// after this process, removed when dropped (tempfile).
fn scratch() -> std::io::Result<tempfile::TempDir> {
    tempfile::Builder::new()
        .prefix(&format!("missionc-launch-{}-", std::process::id()))
        .tempdir()
}

pub(crate) fn run(cx: &Ctx, args: &LaunchArgs) -> Exit {
    let file = &args.file;
    let outputs = Outputs::of(&args.run);
    // A SIGINT or SIGTERM from here on stops the agents and removes the
    // scratch directory before launch exits (130 or 143), leaving no
    // orphans; caught before anything is made, so that none is left.
    crate::signals::catch_termination();
    check_outputs(cx, file, &outputs)?;
    if let Err(e) = args.faults.check() {
        return Err(usage_error(cx, &e));
    }
    // Checked here once, so a bad mission is one diagnostic, not one per agent.
    let (m, _) = load(cx, file)?;
    if m.agents.is_empty() {
        return Err(usage_error(cx, "the mission has no agents to launch"));
    }
    let n = m.agents.len();
    if let Some(tls) = &args.session.tls {
        // Every agent's files, before any process starts.
        let names: Vec<String> = m.agents.iter().map(|a| a.name.clone()).collect();
        for name in &names {
            crate::commands::agent::read_tls(cx, tls, name, &names)?;
        }
    }
    let (ports, dir) = match (free_ports(n, args.session.tls.is_some()), scratch()) {
        (Ok(p), Ok(d)) => (p, d),
        (Err(e), _) | (_, Err(e)) => {
            report_error(cx, &format!("cannot prepare the agents' processes: {e}"));
            return Err(Stop(EXIT_INPUT));
        }
    };
    let code = launch(cx, &m, args, &outputs, &ports, dir.path());
    // Removed now, not at the process's end (a signal's exit code follows).
    let _ = dir.close();
    code
}

fn launch(
    cx: &Ctx,
    m: &missionc_compiler::CheckedMission,
    args: &LaunchArgs,
    to: &Outputs<'_>,
    ports: &[u16],
    dir: &Path,
) -> Exit {
    let file = &args.file;
    let exe = match std::env::current_exe() {
        Ok(e) => e,
        Err(e) => {
            report_error(cx, &format!("cannot find the missionc binary: {e}"));
            return Err(Stop(EXIT_INPUT));
        }
    };
    let protocol = if args.session.tls.is_some() {
        "quic"
    } else {
        "tcp"
    };
    let endpoint = |p: u16| format!("{protocol}/127.0.0.1:{p}");
    let run = match &args.session.run_id {
        Some(r) => r.clone(),
        None => fresh_run(&crate::commands::agent::mission_key(
            m.name.as_deref(),
            file,
        )),
    };
    if let Err(e) = missionc_net::check_run(&run) {
        return Err(usage_error(cx, &e));
    }
    if let Some(path) = &args.session.zenoh_config {
        crate::commands::agent::zenoh_config(cx, path)?;
    }
    let crash = match args.crash_after.as_deref().map(|c| crash_of(m, c)) {
        Some(Err(e)) => return Err(usage_error(cx, &e)),
        Some(Ok(c)) => Some(c),
        None => None,
    };
    // A termination signal before the first agent starts: none is started.
    if let Some(sig) = crate::signals::caught() {
        return Err(stopped(cx, sig));
    }
    let mut children = Vec::new();
    let json = cx.json();
    // `launch -`: the mission was read from standard input once; every
    // agent (given `-` too) gets the same text on its own.
    let stdin_text = crate::input::is_stdin(file)
        .then(|| cx.stdin_text())
        .flatten();
    for (i, a) in m.agents.iter().enumerate() {
        let mut cmd = Command::new(&exe);
        if json {
            // The agents' diagnostics as records, passed on as they are.
            cmd.args(["--message-format", "json"]);
        }
        if let Some(root) = cx.given_root() {
            // The same file-access root as this command's.
            cmd.arg("--root").arg(root);
        }
        cmd.arg("agent")
            .arg(file)
            .args(["--agent", &a.name])
            .args(["--listen", &endpoint(ports[i])])
            .args(["--run", &run])
            .args(
                args.session
                    .zenoh_config
                    .iter()
                    .flat_map(|p| [std::ffi::OsStr::new("--zenoh-config"), p.as_os_str()]),
            )
            .args(
                args.session
                    .tls
                    .iter()
                    .flat_map(|d| [std::ffi::OsStr::new("--tls"), d.as_os_str()]),
            )
            .args(args.session.ros2.then_some("--ros2"))
            .args(
                args.session
                    .ros_domain
                    .iter()
                    .flat_map(|d| ["--ros-domain".to_string(), d.to_string()]),
            )
            .args(["--timeout-ms", &args.session.timeout_ms.to_string()])
            .args(["--max-skew-ms", &args.session.max_skew_ms.to_string()])
            .args(
                args.session
                    .join_ms
                    .iter()
                    .flat_map(|ms| ["--join-ms".to_string(), ms.to_string()]),
            )
            .args(["--drop", &args.faults.drop.to_string()])
            .args(["--late", &args.faults.late.to_string()])
            .args(["--delay-ms", &args.faults.delay_ms.to_string()])
            .args(["--clock", args.clock.name()])
            .args(
                crash
                    .filter(|c| c.0 == i)
                    .iter()
                    .flat_map(|c| ["--crash-after".to_string(), c.1.to_string()]),
            )
            .arg("--report")
            .arg(dir.join(format!("{i}.report")))
            .stdin(if stdin_text.is_some() {
                Stdio::piped()
            } else {
                Stdio::null()
            })
            .stdout(Stdio::null())
            .stderr(Stdio::piped());
        for (j, &p) in ports.iter().enumerate() {
            if j < i {
                cmd.args(["--connect", &endpoint(p)]);
            }
        }
        match cmd.spawn() {
            Ok(mut c) => {
                if let (Some(text), Some(mut pipe)) = (&stdin_text, c.stdin.take()) {
                    // Written from a thread and closed: an agent reads all of
                    // it before it starts, so the pipe never holds launch up.
                    let text = text.clone();
                    std::thread::spawn(move || {
                        use std::io::Write;
                        let _ = pipe.write_all(&text);
                    });
                }
                children.push(c);
            }
            Err(e) => {
                for mut c in children {
                    let _ = c.kill();
                    let _ = c.wait();
                }
                report_error(cx, &format!("cannot start agent `{}`: {e}", a.name));
                return Err(Stop(EXIT_INPUT));
            }
        }
    }
    let mut agents = Vec::with_capacity(m.agents.len());
    let mut end = 0.0f64;
    // Every agent's pipe drained at once: an agent that says much would
    // otherwise block on a full pipe while launch waits on another, which
    // waits on it (the agents run in lockstep).
    let pids: Vec<u32> = children.iter().map(std::process::Child::id).collect();
    let left = std::sync::atomic::AtomicUsize::new(children.len());
    let outputs: Vec<std::io::Result<std::process::Output>> = std::thread::scope(|s| {
        let waits: Vec<_> = children
            .into_iter()
            .map(|c| {
                let left = &left;
                s.spawn(move || {
                    let out = c.wait_with_output();
                    left.fetch_sub(1, std::sync::atomic::Ordering::SeqCst);
                    out
                })
            })
            .collect();
        // A termination signal to launch goes on to every agent.
        s.spawn(|| {
            while left.load(std::sync::atomic::Ordering::SeqCst) > 0 {
                if crate::signals::caught().is_some() {
                    pids.iter().for_each(|&p| crate::signals::terminate(p));
                    return;
                }
                std::thread::sleep(std::time::Duration::from_millis(20));
            }
        });
        waits
            .into_iter()
            .map(|w| {
                w.join()
                    .unwrap_or_else(|_| Err(std::io::Error::other("the wait for it failed")))
            })
            .collect()
    });
    if let Some(sig) = crate::signals::caught() {
        // What the agents said before they were stopped goes on.
        for (i, out) in outputs.iter().enumerate() {
            if let Ok(o) = out {
                for line in String::from_utf8_lossy(&o.stderr).lines() {
                    if line.trim().is_empty() {
                        continue;
                    }
                    let name = &m.agents[i].name;
                    if json {
                        report_error(cx, &format!("agent `{name}`: {line}"));
                    } else {
                        cx.err(&format!("agent `{name}`: {line}\n"));
                    }
                }
            }
        }
        return Err(stopped(cx, sig));
    }
    let mut stats = Vec::new();
    let (mut reports, mut missing) = (Vec::new(), Vec::new());
    for (i, out) in outputs.into_iter().enumerate() {
        let name = &m.agents[i].name;
        let stderr = out
            .as_ref()
            .map(|o| String::from_utf8_lossy(&o.stderr).into_owned())
            .unwrap_or_default();
        // Whatever the agent said (a lost peer, a failure) goes on; in JSON
        // mode as records (its own summary line dropped: launch closes with
        // one for the whole run), any other line wrapped into one.
        if json {
            for line in stderr.lines().filter(|l| !l.trim().is_empty()) {
                match serde_json::from_str::<serde_json::Value>(line) {
                    Ok(v) if v.get("summary").is_some() => {}
                    Ok(v) => {
                        match v.get("severity").and_then(|s| s.as_str()) {
                            Some("error") => cx.count(1, 0),
                            Some("warning") => cx.count(0, 1),
                            _ => {}
                        }
                        cx.err(&format!("{line}\n"));
                    }
                    Err(_) => report_error(cx, &format!("agent `{name}`: {line}")),
                }
            }
        } else {
            cx.err(&stderr);
        }
        let report = std::fs::read(dir.join(format!("{i}.report")))
            .map_err(|e| e.to_string())
            .and_then(|b| decode_report(&b).map_err(|e| e.to_string()));
        match report {
            Ok(r) if r.agent as usize == i => {
                end = end.max(r.end);
                stats.push((name.clone(), r.counts, r.seconds, r.clock));
                agents.push(Some(r.trace));
                reports.push(Some((r.lost, r.seen)));
            }
            Ok(_) | Err(_) => {
                let status = out.map(|o| o.status.to_string()).unwrap_or_default();
                missing.push((i, status));
                agents.push(None);
                reports.push(None);
            }
        }
    }
    // An agent whose process left no trace: its entry as the first
    // survivor that lost it last saw it, the loss named; the survivors'
    // traces, summary and outputs are written all the same, and the run
    // exits 1.
    let failed = !missing.is_empty();
    for (i, status) in missing {
        let name = &m.agents[i].name;
        let seen = reports.iter().enumerate().find_map(|(j, r)| {
            let (lost, seen) = r.as_ref()?;
            let at = lost.iter().position(|&l| l as usize == i)?;
            Some((j, seen.get(at)?.clone()))
        });
        let (entry, how) = match seen {
            Some((j, t)) => (
                t,
                format!("its entry is as agent `{}` last saw it", m.agents[j].name),
            ),
            None => (
                missionc_runtime::sim::AgentTrace::unknown(name, m.agents[i].preference.h),
                "no other agent saw it lost; its entry is empty".to_string(),
            ),
        };
        report_error(
            cx,
            &format!("agent `{name}`'s process ended without its trace ({status}); {how}"),
        );
        let mut entry = entry;
        entry.why = Some(format!("its process ended without its trace ({status})"));
        agents[i] = Some(entry);
    }
    let agents: Vec<_> = agents.into_iter().flatten().collect();
    if args.stats {
        for (name, c, secs, clock) in &stats {
            let clock = clock
                .map(|(j, offset_us, within_us)| {
                    format!(
                        ", clock of {} {}",
                        m.agents.get(j as usize).map_or("?", |a| a.name.as_str()),
                        crate::commands::agent::offset_text(missionc_net::clocks::Offset {
                            offset_us,
                            within_us
                        })
                    )
                })
                .unwrap_or_default();
            cx.err(&format!(
                "agent {name}: {secs:.2} s, sent {} ({} dropped, {} wants), received {} ({} duplicates, {} refused), {} diverged{clock}, {:.0} messages/s\n",
                c[0],
                c[1],
                c[5],
                c[2],
                c[3],
                c[4],
                c[6],
                (c[0] + c[2]) as f64 / secs.max(1e-9)
            ));
        }
    }
    let trace = Trace {
        mission: m.name.clone(),
        dt: m.simulation.dt,
        agents,
        end,
    };
    let code = finish(cx, m, &trace, to, args.run.format)?;
    Ok(if failed {
        code.max(crate::EXIT_INPUT)
    } else {
        code
    })
}

/// The exit of a run stopped by signal `sig` (its agents stopped; the
/// scratch directory is removed by the caller).
fn stopped(cx: &Ctx, sig: i32) -> Stop {
    report_error(
        cx,
        &format!(
            "stopped by signal {sig}: the agents were stopped and the scratch directory is removed"
        ),
    );
    Stop(128 + sig)
}

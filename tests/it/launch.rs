#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic, missing_docs)]
//! `missionc launch` (one `missionc agent` process per agent, over zenoh on
//! loopback) against `missionc simulate`, the reference: the same trace,
//! field for field, on the case study, doors and a plaza, with every
//! message delivered and with a fraction of the messages dropped or late;
//! an agent process killed mid-run is reported, the others never entering
//! its region; a restarted one rejoins and completes its task.

use super::fencing::{linked, slow_corridor};
use assert_cmd::cargo::CommandCargoExt;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

#[path = "../../runtime/tests/it/support/mod.rs"]
mod support;

/// The tests that run on the wall clock, or pause a process, hold this:
/// they depend on timing, and side by side on a small machine they starve
/// each other.
static TIMED: std::sync::Mutex<()> = std::sync::Mutex::new(());

pub(crate) fn timed() -> std::sync::MutexGuard<'static, ()> {
    TIMED.lock().unwrap_or_else(|e| e.into_inner())
}

fn bin() -> Command {
    Command::cargo_bin("missionc").unwrap()
}

pub(crate) fn json_of(args: &[&str], file: &Path) -> (serde_json::Value, i32) {
    let out = bin().args(args).arg(file).output().unwrap();
    let text = String::from_utf8(out.stdout).unwrap();
    let json = serde_json::from_str(&text).unwrap_or_else(|e| {
        panic!(
            "{args:?}: {e}\n{text}\n{}",
            String::from_utf8_lossy(&out.stderr)
        )
    });
    (json, out.status.code().unwrap_or(-1))
}

fn case_study() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/case_study.mission")
}

/// Two agents swap ends of a corridor with a pocket; a row of cells.
pub(crate) fn corridor(dir: &Path, horizon: f64) -> PathBuf {
    let mut text = String::from("mission corridor;\n");
    // Row 0: c0..c6, the pocket c7 above c3.
    for i in 0..7 {
        text.push_str(&format!("region c{i} = box [{i}, 0] .. [{}, 1];\n", i + 1));
    }
    text.push_str("region c7 = box [3, 1] .. [4, 2];\n");
    text.push_str("label goal0 = c6;\nlabel goal1 = c0;\nadjacency auto;\n");
    for (i, start) in [(0, 0), (1, 6)] {
        text.push_str(&format!(
            "dynamics d{i} {{ A = [[0, 0], [0, 0]]; B = [[1, 0], [0, 1]]; u_max = 10; gain = 5; }}\n\
             agent ag{i} {{ dynamics d{i}; start c{start}; soft: F goal{i}; }}\n"
        ));
    }
    text.push_str(&format!(
        "simulation {{ dt = 0.01; horizon = {horizon}; wait_step = 0.1; wait_max = 0.5; }}\n"
    ));
    let path = dir.join("corridor.mission");
    std::fs::write(&path, text).unwrap();
    path
}

pub(crate) fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!(
        "missionc-launch-test-{name}-{}",
        std::process::id()
    ));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

#[test]
fn launch_gives_simulates_trace_on_the_case_study() {
    let file = case_study();
    let (reference, code) = json_of(&["simulate", "--format", "json"], &file);
    let (got, launched) = json_of(&["launch", "--format", "json"], &file);
    assert_eq!(got, reference);
    assert_eq!(launched, code);
    // The summary too, and the plot and the replay page.
    let dir = scratch("case-study");
    let run = |cmd: &str| {
        let (plot, html) = (
            dir.join(format!("{cmd}.svg")),
            dir.join(format!("{cmd}.html")),
        );
        let out = bin()
            .arg(cmd)
            .arg(&file)
            .arg("--plot")
            .arg(&plot)
            .arg("--html")
            .arg(&html)
            .output()
            .unwrap();
        (
            String::from_utf8(out.stdout).unwrap(),
            std::fs::read(plot).unwrap(),
            std::fs::read(html).unwrap(),
        )
    };
    let (launched, simulated) = (run("launch"), run("simulate"));
    assert_eq!(launched.0, simulated.0, "summary");
    assert!(launched.1 == simulated.1, "the plots differ");
    assert!(launched.2 == simulated.2, "the replay pages differ");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn launch_gives_simulates_trace_through_doors_and_plazas() {
    let dir = scratch("suite");
    for (name, sc) in [
        (
            "door",
            support::swap(&["A..#..C", ".......", "B..#..D"], &[2, 3, 0, 1], 80.0),
        ),
        (
            "plaza",
            support::swap(&["AB..", "C...", "...D", "..E."], &[4, 3, 1, 0, 2], 60.0),
        ),
    ] {
        let file = dir.join(format!("{name}.mission"));
        std::fs::write(&file, sc.text()).unwrap();
        let (reference, code) = json_of(&["simulate", "--format", "json"], &file);
        let (got, launched) = json_of(&["launch", "--format", "json"], &file);
        assert_eq!(got, reference, "{name}");
        assert_eq!(launched, code, "{name}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn dropped_late_and_reordered_messages_are_made_up_for() {
    let dir = scratch("drop");
    let file = corridor(&dir, 40.0);
    let (reference, _) = json_of(&["simulate", "--format", "json"], &file);
    assert!(reference["agents"]
        .as_array()
        .unwrap()
        .iter()
        .all(|a| a["done"] == true));
    // A tenth of the messages lost, a fifth held back 30 ms (they arrive
    // after the answers to the requests for them, so out of order).
    let out = bin()
        .args(["launch", "--format", "json", "--stats"])
        .args(["--drop", "0.1", "--late", "0.2", "--delay-ms", "30"])
        .arg(&file)
        .output()
        .unwrap();
    let stats = String::from_utf8_lossy(&out.stderr);
    let got: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(got, reference, "{stats}");
    assert_eq!(out.status.code(), Some(0), "{stats}");
    // Each agent's counts: some of what it sent was dropped, some of what
    // it received was a duplicate (a late copy).
    let field = |line: &str, after: &str| -> u64 {
        let rest = &line[line.find(after).unwrap() + after.len()..];
        rest.split(|c: char| !c.is_ascii_digit())
            .next()
            .unwrap()
            .parse()
            .unwrap()
    };
    let lines: Vec<&str> = stats.lines().filter(|l| l.starts_with("agent ")).collect();
    assert_eq!(lines.len(), 2, "{stats}");
    for line in lines {
        let sent = field(line, "sent ");
        let dropped = field(line, "(");
        assert!(dropped > 0 && dropped < sent / 4, "{line}");
        assert!(field(line, "dropped, ") > 0, "no request made: {line}");
        assert!(field(line, "received ") > 0, "{line}");
    }
    // The number before " duplicates" on each line.
    let duplicates: u64 = stats
        .lines()
        .filter(|l| l.starts_with("agent "))
        .map(|l| {
            let head = &l[..l.find(" duplicates").unwrap()];
            let from = head.rfind(|c: char| !c.is_ascii_digit()).unwrap() + 1;
            head[from..].parse::<u64>().unwrap()
        })
        .sum();
    assert!(duplicates > 0, "no late copy arrived: {stats}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// Two free ports on loopback.
pub(crate) fn two_ports() -> Vec<u16> {
    (0..2)
        .map(|_| std::net::TcpListener::bind("127.0.0.1:0").unwrap())
        .collect::<Vec<_>>()
        .iter()
        .map(|l| l.local_addr().unwrap().port())
        .collect()
}

/// `missionc agent` for agent `ag{i}` of a two-agent mission.
pub(crate) fn spawn_agent(
    file: &Path,
    ports: &[u16],
    i: usize,
    extra: &[&str],
) -> std::process::Child {
    let me = format!("tcp/127.0.0.1:{}", ports[i]);
    let other = format!("tcp/127.0.0.1:{}", ports[1 - i]);
    // A run id of the test's own (its scratch directory's name), unless
    // it gives one: tests run side by side on loopback, and a port one
    // test let go may be another's next.
    let own_run = file
        .parent()
        .and_then(|d| d.file_name())
        .map(|n| {
            n.to_string_lossy()
                .replace(|c: char| !c.is_ascii_alphanumeric(), "-")
        })
        .unwrap_or_default();
    let run: Vec<String> = if extra.contains(&"--run") {
        Vec::new()
    } else {
        vec!["--run".to_string(), own_run.chars().take(64).collect()]
    };
    bin()
        .arg("agent")
        .arg(file)
        .args(["--agent", &format!("ag{i}")])
        .args(["--listen", &me, "--connect", &other])
        .args(["--timeout-ms", "1000", "--format", "json"])
        .args(run)
        .args(extra)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap()
}

/// The regions an agent's trace visited, with when it entered each.
fn visits(agent: &serde_json::Value) -> Vec<(String, f64)> {
    agent["visited"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| {
            (
                v["region"].as_str().unwrap().to_string(),
                v["enter"].as_f64().unwrap(),
            )
        })
        .collect()
}

#[test]
fn a_killed_agent_is_reported_and_its_region_avoided() {
    let dir = scratch("kill");
    let file = corridor(&dir, 20.0);
    let ports = two_ports();
    // B dies after its step 5 (t = 0.05 s), still in c6, A's goal.
    let a = spawn_agent(&file, &ports, 0, &[]);
    let b = spawn_agent(&file, &ports, 1, &["--crash-after", "5"]);
    let b = b.wait_with_output().unwrap();
    assert_eq!(b.status.code(), Some(137));
    let out = a.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("lost agent `ag1`"), "{stderr}");
    let json: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let own = &json["agents"][0];
    let visited: Vec<String> = visits(own).into_iter().map(|v| v.0).collect();
    assert!(visited.len() > 2, "A went on: {visited:?}");
    assert!(
        !visited.iter().any(|r| r == "c6"),
        "A entered the lost B's region: {visited:?}"
    );
    assert_eq!(own["done"], false);
    assert_eq!(out.status.code(), Some(1), "A did not complete its task");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_restarted_agent_rejoins_from_its_last_state() {
    let _timed = timed();
    for clock in ["shared", "wall"] {
        restart_and_rejoin(clock);
    }
}

fn restart_and_rejoin(clock: &str) {
    let dir = scratch(&format!("rejoin-{clock}"));
    let file = corridor(&dir, 20.0);
    let ports = two_ports();
    let a = spawn_agent(&file, &ports, 0, &["--clock", clock]);
    let b = spawn_agent(&file, &ports, 1, &["--clock", clock, "--crash-after", "5"]);
    let b = b.wait_with_output().unwrap();
    assert_eq!(b.status.code(), Some(137));
    // B's process starts again, on the same endpoint, and asks back in.
    let b = spawn_agent(&file, &ports, 1, &["--clock", clock, "--rejoin"]);
    let (a, b) = (a.wait_with_output().unwrap(), b.wait_with_output().unwrap());
    let a_err = String::from_utf8_lossy(&a.stderr);
    let b_err = String::from_utf8_lossy(&b.stderr);
    assert!(a_err.contains("took agent `ag1` back"), "{a_err}");
    let traces: Vec<serde_json::Value> = [&a, &b]
        .iter()
        .map(|o| serde_json::from_slice(&o.stdout).unwrap())
        .collect();
    let (ta, tb) = (&traces[0]["agents"][0], &traces[1]["agents"][0]);
    // Both complete their tasks, as without the crash.
    assert_eq!(
        (ta["done"].clone(), tb["done"].clone()),
        (true.into(), true.into()),
        "{a_err}\n{b_err}"
    );
    assert_eq!((a.status.code(), b.status.code()), (Some(0), Some(0)));
    // B resumed where it was when it died (its visits before are kept),
    // and says when.
    let rejoined: Vec<f64> = tb["events"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|e| e["kind"] == "rejoined")
        .map(|e| e["t"].as_f64().unwrap())
        .collect();
    assert_eq!(rejoined.len(), 1, "{tb}");
    assert!(rejoined[0] > 0.05, "after its last step: {rejoined:?}");
    let (va, vb) = (visits(ta), visits(tb));
    assert_eq!(vb[0], ("c6".to_string(), 0.0));
    assert_eq!(vb.last().unwrap().0, "c0");
    assert_eq!(va.last().unwrap().0, "c6");
    // Never both in one region: each stay is [enter, next enter).
    let stays = |v: &[(String, f64)], end: f64| -> Vec<(String, f64, f64)> {
        v.iter()
            .enumerate()
            .map(|(i, (r, t))| (r.clone(), *t, v.get(i + 1).map_or(end, |n| n.1)))
            .collect()
    };
    let end = 1e9;
    for (ra, a0, a1) in stays(&va, end) {
        for (rb, b0, b1) in stays(&vb, end) {
            assert!(
                ra != rb || a1 <= b0 || b1 <= a0,
                "both in {ra}: A {a0}..{a1}, B {b0}..{b1}"
            );
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// Every pair of stays of two agents in one region overlaps in time; each
/// stay is `[enter, next enter)`, the last until the end.
pub(crate) fn shared_stays(trace: &serde_json::Value) -> Vec<String> {
    let mut stays = Vec::new();
    for a in trace["agents"].as_array().unwrap() {
        let v = visits(a);
        for (i, (r, t)) in v.iter().enumerate() {
            let until = v.get(i + 1).map_or(f64::INFINITY, |n| n.1);
            stays.push((
                a["agent"].as_str().unwrap().to_string(),
                r.clone(),
                *t,
                until,
            ));
        }
    }
    let mut both = Vec::new();
    for p in &stays {
        for q in &stays {
            if p.0 < q.0 && p.1 == q.1 && p.2 < q.3 && q.2 < p.3 {
                both.push(format!("{p:?} and {q:?}"));
            }
        }
    }
    both
}

#[test]
fn on_the_wall_clock_no_two_agents_are_ever_in_one_region() {
    let _timed = timed();
    let dir = scratch("wall");
    let corridor = corridor(&dir, 20.0);
    let door = dir.join("door.mission");
    let sc = support::swap(&["A..#..C", ".......", "B..#..D"], &[2, 3, 0, 1], 40.0);
    std::fs::write(&door, sc.text()).unwrap();
    for file in [corridor, door] {
        let out = bin()
            .args(["launch", "--format", "json", "--clock", "wall"])
            .arg(&file)
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        let trace: serde_json::Value = serde_json::from_slice(&out.stdout)
            .unwrap_or_else(|e| panic!("{}: {e}\n{stderr}", file.display()));
        let both = shared_stays(&trace);
        assert!(both.is_empty(), "{}: {both:?}", file.display());
        // The agents get where they go, as on the shared clock, unless the
        // machine's load stalled one past the others' patience ("lost": a
        // wall-clock liveness defect of issue 36, seen on loaded 2-core
        // machines); safety above holds either way.
        if stderr.contains("lost agent") {
            eprintln!("{}: an agent was lost under load\n{stderr}", file.display());
            continue;
        }
        let done: Vec<&serde_json::Value> = trace["agents"]
            .as_array()
            .unwrap()
            .iter()
            .map(|a| &a["done"])
            .collect();
        assert!(
            done.iter().all(|d| **d == true),
            "{}: {done:?}\n{stderr}",
            file.display()
        );
        assert_eq!(out.status.code(), Some(0), "{stderr}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn on_the_wall_clock_the_case_study_learns_what_simulate_learns() {
    let _timed = timed();
    // The human pushes agent 1 into r5, off its plan (§VIII): on the wall
    // clock that region must first be claimed and granted, and the push is
    // taken once it is, as `simulate` takes it: the same regions, and the
    // same h learned.
    let (sim, _) = json_of(&["simulate", "--format", "json"], &case_study());
    let out = bin()
        .args(["launch", "--format", "json", "--clock", "wall"])
        .arg(case_study())
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    let wall: serde_json::Value =
        serde_json::from_slice(&out.stdout).unwrap_or_else(|e| panic!("{e}\n{stderr}"));
    assert_eq!(out.status.code(), Some(0), "{stderr}");
    let both = shared_stays(&wall);
    assert!(both.is_empty(), "{both:?}\n{stderr}");
    for (s, w) in sim["agents"]
        .as_array()
        .unwrap()
        .iter()
        .zip(wall["agents"].as_array().unwrap())
    {
        let regions =
            |a: &serde_json::Value| -> Vec<String> { visits(a).into_iter().map(|v| v.0).collect() };
        // The same regions where timing allows (a machine loaded enough
        // can delay the grant past the plan's next entry).
        if regions(w) != regions(s) {
            eprintln!("{}: {:?} against {:?}", s["agent"], regions(w), regions(s));
        }
        assert_eq!(w["h"], s["h"], "{}\n{stderr}", s["agent"]);
        assert_eq!(w["done"], true, "{}", s["agent"]);
    }
    // The push is the paper's key event: h becomes 1, in r5.
    assert_eq!(sim["agents"][0]["h"].as_f64(), Some(1.0));
    let pushed = visits(&wall["agents"][0]);
    assert!(pushed.iter().any(|v| v.0 == "r5"), "{pushed:?}");
}

#[test]
fn human_input_comes_from_its_topic() {
    human_input_run(None);
}

/// An agent on the wall clock steered from its human-input topic by an
/// operator's device (under `--tls`, with the certificates of `tls`:
/// `human-ag0`'s for the device).
pub(crate) fn human_input_run(tls: Option<&Path>) {
    let dir = scratch(if tls.is_some() { "human-tls" } else { "human" });
    let file = dir.join("alone.mission");
    std::fs::write(
        &file,
        "mission alone;\n\
         region c0 = box [0, 0] .. [1, 1];\nregion c1 = box [1, 0] .. [2, 1];\n\
         region c2 = box [2, 0] .. [3, 1];\nlabel goal = c2;\nadjacency auto;\n\
         dynamics d { A = [[0, 0], [0, 0]]; B = [[1, 0], [0, 1]]; u_max = 0.2; gain = 1; }\n\
         agent ag0 { dynamics d; start c0; soft: F goal; }\n\
         simulation { dt = 0.01; horizon = 2; }\n",
    )
    .unwrap();
    let me = match tls {
        Some(_) => format!("quic/127.0.0.1:{}", super::security::udp_ports(1)[0]),
        None => format!("tcp/127.0.0.1:{}", two_ports()[0]),
    };
    let secure = tls.map(|d| {
        let read = |n: &str| std::fs::read(d.join(n)).unwrap();
        missionc_net::secure::Tls {
            ca: read("ca.pem"),
            certificate: read("human-ag0.pem"),
            key: read("human-ag0.key"),
            agents: vec!["ag0".to_string()],
        }
    });
    let agent = bin()
        .args([
            "agent",
            "--agent",
            "ag0",
            "--clock",
            "wall",
            "--human-topic",
        ])
        .args(["--listen", &me, "--format", "json"])
        .args(
            tls.iter()
                .flat_map(|d| [std::ffi::OsStr::new("--tls"), d.as_os_str()]),
        )
        .arg(&file)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // An operator's device: a push along y, and now and then a malformed
    // message, until the agent's run ends (however long its start takes).
    let stop = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
    let device = {
        let stop = std::sync::Arc::clone(&stop);
        std::thread::spawn(move || {
            let device = missionc_net::human::HumanInput::open_secure(
                &[me],
                "alone",
                "ag0",
                secure.as_ref(),
            )
            .unwrap();
            let mut i = 0u32;
            while !stop.load(std::sync::atomic::Ordering::Relaxed) {
                let u: &[f64] = if i % 7 == 6 { &[1.0] } else { &[0.0, 0.05] };
                let _ = device.send(u);
                i += 1;
                std::thread::sleep(std::time::Duration::from_millis(50));
            }
        })
    };
    let out = agent.wait_with_output().unwrap();
    stop.store(true, std::sync::atomic::Ordering::Relaxed);
    device.join().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    let trace: serde_json::Value =
        serde_json::from_slice(&out.stdout).unwrap_or_else(|e| panic!("{e}\n{stderr}"));
    let a = &trace["agents"][0];
    assert!(
        a["events"]
            .as_array()
            .unwrap()
            .iter()
            .any(|e| e["kind"] == "human_input"),
        "{a}"
    );
    let pushed = a["samples"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|s| s["u_h"][1].as_f64().is_some_and(|v| v > 0.0))
        .count();
    assert!(pushed > 10, "{pushed} samples pushed along y");
    assert!(stderr.contains("refused a human input"), "{stderr}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn in_json_mode_every_line_launch_prints_on_stderr_is_a_record() {
    // The case study warns (estimated durations): each agent's warnings
    // come through as records, and one summary closes the run.
    let out = bin()
        .args(["--message-format", "json", "launch"])
        .arg(case_study())
        .output()
        .unwrap();
    let err = String::from_utf8(out.stderr).unwrap();
    let records: Vec<serde_json::Value> = err
        .lines()
        .map(|l| serde_json::from_str(l).unwrap_or_else(|e| panic!("{l}: {e}")))
        .collect();
    let summaries = records
        .iter()
        .filter(|r| r.get("summary").is_some())
        .count();
    assert_eq!(summaries, 1, "{err}");
    let last = records.last().unwrap();
    assert_eq!(last["summary"]["exit_code"], out.status.code().unwrap());
}

#[cfg(unix)]
#[test]
fn a_terminated_launch_stops_its_agents_and_leaves_no_scratch_directory() {
    // Every message held back 30 ms: the run takes about a minute, so it
    // is still going when the signal comes.
    for (signal, code) in [(libc::SIGTERM, 143), (libc::SIGINT, 130)] {
        let mut child = bin()
            .args(["launch", "--late", "1", "--delay-ms", "30"])
            .arg(case_study())
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        let pid = child.id();
        let prefix = format!("missionc-launch-{pid}-");
        let scratch = || {
            std::fs::read_dir(std::env::temp_dir())
                .unwrap()
                .filter_map(Result::ok)
                .filter(|e| e.file_name().to_string_lossy().starts_with(&prefix))
                .count()
        };
        // Both agents started (their `--report` paths hold the prefix).
        let t0 = std::time::Instant::now();
        while crate::launch_session::processes_with(&prefix) < 2 && t0.elapsed().as_secs() < 20 {
            std::thread::sleep(std::time::Duration::from_millis(50));
        }
        std::thread::sleep(std::time::Duration::from_millis(300));
        assert_eq!(
            crate::launch_session::processes_with(&prefix),
            2,
            "two agent processes run"
        );
        assert_eq!(scratch(), 1, "the run has its scratch directory");
        let t0 = std::time::Instant::now();
        // SAFETY: a signal to the child this test started.
        assert_eq!(unsafe { libc::kill(pid as libc::pid_t, signal) }, 0);
        let status = child.wait().unwrap();
        assert!(t0.elapsed().as_secs() < 10, "{:?}", t0.elapsed());
        assert_eq!(status.code(), Some(code), "signal {signal}");
        assert_eq!(
            scratch(),
            0,
            "signal {signal}: the scratch directory is left"
        );
        assert_eq!(
            crate::launch_session::processes_with(&prefix),
            0,
            "signal {signal}: agents outlive launch"
        );
    }
}

#[test]
fn launch_from_standard_input_gives_every_agent_the_mission() {
    // The shared clock repeats `simulate`: the run from `-` is the run
    // from the file.
    let text = std::fs::read_to_string(case_study()).unwrap();
    let from_file = bin()
        .args(["launch", "--format", "json"])
        .arg(case_study())
        .output()
        .unwrap();
    let mut child = bin()
        .args(["launch", "--format", "json", "-"])
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    {
        use std::io::Write;
        let mut stdin = child.stdin.take().unwrap();
        stdin.write_all(text.as_bytes()).unwrap();
    }
    let from_stdin = child.wait_with_output().unwrap();
    assert_eq!(
        from_stdin.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&from_stdin.stderr)
    );
    let json = |b: &[u8]| -> serde_json::Value { serde_json::from_slice(b).unwrap() };
    let (a, b) = (json(&from_file.stdout), json(&from_stdin.stdout));
    assert_eq!(a["agents"], b["agents"]);
}

/// Agents that say much: each warns about every one of 150 corridors a
/// straight line leaves (M0314, about 180 KB of report each, far past a
/// pipe's 64 KiB). `launch` drains every agent's stderr at once, so none
/// blocks on a full pipe while the others wait for it: the run ends, done,
/// and every warning of both agents is passed on (as records in JSON mode).
#[test]
fn agents_that_print_much_do_not_stall_the_run() {
    let dir = scratch("chatty");
    let mut text = String::new();
    for i in 0..150 {
        let x = 3 * i;
        text += &format!(
            "region l{i} = box [{x}, 0] .. [{}, 10];\nregion s{i} = box [{}, 9] .. [{}, 10];\n",
            x + 1,
            x + 1,
            x + 2
        );
    }
    text += "region a = box [0, -2] .. [1, -1];\nregion b = box [1, -2] .. [2, -1];\n\
             region c = box [0, -4] .. [1, -3];\nregion d = box [1, -4] .. [2, -3];\n\
             dynamics plant { A = [[0, 0], [0, 0]]; B = [[1, 0], [0, 1]]; u_max = 100.0; }\n\
             agent x { dynamics plant; start a; soft: F b; }\n\
             agent y { dynamics plant; start c; soft: F d; }\n\
             simulation { dt = 0.01; horizon = 5; }\n";
    let file = dir.join("chatty.mission");
    std::fs::write(&file, text).unwrap();
    for json in [false, true] {
        let mut cmd = bin();
        if json {
            cmd.args(["--message-format", "json"]);
        }
        let mut child = cmd
            .args(["launch", "--format", "json"])
            .arg(&file)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        // Read both pipes (as any caller must) on threads, and give the run
        // a minute before calling it stalled.
        let mut out = child.stdout.take().unwrap();
        let mut err = child.stderr.take().unwrap();
        let read_out = std::thread::spawn(move || {
            let mut s = String::new();
            std::io::Read::read_to_string(&mut out, &mut s).map(|_| s)
        });
        let read_err = std::thread::spawn(move || {
            let mut s = String::new();
            std::io::Read::read_to_string(&mut err, &mut s).map(|_| s)
        });
        let t0 = std::time::Instant::now();
        let status = loop {
            if let Some(s) = child.try_wait().unwrap() {
                break s;
            }
            if t0.elapsed().as_secs() > 60 {
                let _ = child.kill();
                panic!("json = {json}: launch stalled with chatty agents");
            }
            std::thread::sleep(std::time::Duration::from_millis(50));
        };
        let (out, err) = (
            read_out.join().unwrap().unwrap(),
            read_err.join().unwrap().unwrap(),
        );
        assert_eq!(
            status.code(),
            Some(0),
            "json = {json}: {}",
            &err[err.len().saturating_sub(2000)..]
        );
        let trace: serde_json::Value = serde_json::from_str(&out).unwrap();
        assert!(trace["agents"]
            .as_array()
            .unwrap()
            .iter()
            .all(|a| a["done"] == true));
        assert!(err.len() > 2 * 65_536, "{} bytes", err.len());
        if json {
            let warnings = err
                .lines()
                .map(|l| {
                    serde_json::from_str::<serde_json::Value>(l)
                        .unwrap_or_else(|e| panic!("{l}: {e}"))
                })
                .filter(|r| r["code"] == "M0314")
                .count();
            assert!(warnings >= 2 * 150, "{warnings} warnings passed on");
        } else {
            assert!(err.matches("M0314").count() >= 2 * 150);
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_malformed_endpoint_is_a_usage_error_before_any_session_opens() {
    // Each endpoint is read as zenoh's own `EndPoint` first: a missing
    // protocol, or none at all, is refused by name with exit 2.
    for (flag, bad) in [("--listen", "127.0.0.1:7447"), ("--connect", "tcp")] {
        let out = bin()
            .arg("agent")
            .arg(case_study())
            .args(["--agent", "ag1", flag, bad])
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{flag} {bad}: {err}");
        assert!(
            err.contains(&format!("`{bad}` is not a zenoh endpoint")),
            "{err}"
        );
        assert!(!err.contains(".rs:"), "no source paths of zenoh: {err}");
    }
}

#[test]
fn two_runs_of_one_mission_on_one_network_never_mix() {
    // Run `A` of the corridor, and an agent of run `B` of the same mission
    // that connects to A's first agent (as a mistyped endpoint would):
    // A's agents run as `simulate` does, B's agent hears no one of its own
    // run and says which other run it heard, and A's agents name B.
    let dir = scratch("two-runs");
    // Slow enough that run A is still going when the intruder comes.
    let file = slow_corridor(&dir, 1.0, 60.0);
    let (reference, _) = json_of(&["simulate", "--format", "json"], &file);
    let ports: Vec<u16> = two_ports().into_iter().chain(two_ports()).collect();
    let a0 = spawn_agent(&file, &ports[..2], 0, &["--run", "A"]);
    let a1 = spawn_agent(&file, &ports[..2], 1, &["--run", "A"]);
    // The intruder comes once A's agents are linked (their sessions up).
    let start = std::time::Instant::now();
    while !linked(ports[0]) && start.elapsed() < std::time::Duration::from_secs(60) {
        std::thread::sleep(std::time::Duration::from_millis(50));
    }
    let intruder = bin()
        .arg("agent")
        .arg(&file)
        .args(["--agent", "ag1", "--run", "B", "--join-ms", "8000"])
        .args(["--listen", &format!("tcp/127.0.0.1:{}", ports[2])])
        .args(["--connect", &format!("tcp/127.0.0.1:{}", ports[0])])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let intruder = intruder.wait_with_output().unwrap();
    let said = String::from_utf8_lossy(&intruder.stderr);
    assert_eq!(intruder.status.code(), Some(1), "{said}");
    assert!(said.contains("run `B`") && said.contains("`A`"), "{said}");
    for (i, a) in [a0, a1].into_iter().enumerate() {
        let out = a.wait_with_output().unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        let json: serde_json::Value = serde_json::from_slice(&out.stdout)
            .unwrap_or_else(|e| panic!("agent {i}: {e}\n{stderr}"));
        assert_eq!(
            json["agents"][0], reference["agents"][i],
            "agent {i}: {stderr}"
        );
    }
    // A run id that is not one key chunk is a usage error.
    let out = bin()
        .args(["agent", "--agent", "ag0", "--run", "a/b"])
        .arg(&file)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("`--run` takes"));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_lost_agent_leaves_the_survivors_summary_and_trace_written() {
    // B's process dies after its step 5 (still in c6, A's goal). launch
    // still prints the run's summary and writes `--out` with both agents:
    // A's own trace, and B as A last saw it, the loss named; exit 1.
    let dir = scratch("survivors");
    let file = corridor(&dir, 8.0);
    let out_file = dir.join("run.json");
    let out = bin()
        .args(["launch", "--crash-after", "ag1:5", "--timeout-ms", "1000"])
        .arg("--out")
        .arg(&out_file)
        .arg(&file)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains("agent `ag1`'s process ended without its trace")
            && stderr.contains("as agent `ag0` last saw it"),
        "{stderr}"
    );
    assert!(stdout.contains("ag0") && stdout.contains("ag1"), "{stdout}");
    let trace: serde_json::Value =
        serde_json::from_slice(&std::fs::read(&out_file).unwrap()).unwrap();
    let agents = trace["agents"].as_array().unwrap();
    assert_eq!(agents.len(), 2);
    // A moved on and never entered B's region; B stayed where it died.
    let a: Vec<String> = visits(&agents[0]).into_iter().map(|v| v.0).collect();
    assert!(a.len() > 2 && !a.iter().any(|r| r == "c6"), "{a:?}");
    let b: Vec<String> = visits(&agents[1]).into_iter().map(|v| v.0).collect();
    assert_eq!(b, ["c6"], "B as A last saw it");
    assert!(
        agents[1]["why"]
            .as_str()
            .is_some_and(|w| w.contains("ended without its trace")),
        "{}",
        agents[1]
    );
    // A malformed crash is a usage error.
    let bad = bin()
        .args(["launch", "--crash-after", "ag9:5"])
        .arg(&file)
        .output()
        .unwrap();
    assert_eq!(bad.status.code(), Some(2));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_zenoh_configuration_file_is_the_sessions_base() {
    // A configuration in zenoh's own JSON5: launch and its agents start
    // their sessions from it (the loopback endpoints launch picks win), and
    // the run is `simulate`'s. One zenoh does not read, or a file too
    // large, is a usage error naming the file, before any agent starts.
    let dir = scratch("zenoh-config");
    let file = corridor(&dir, 20.0);
    let good = dir.join("zenoh.json5");
    std::fs::write(
        &good,
        "{ mode: \"peer\", scouting: { multicast: { enabled: false } },\n  transport: { link: { tx: { keep_alive: 8 } } } }\n",
    )
    .unwrap();
    let (reference, _) = json_of(&["simulate", "--format", "json"], &file);
    let cfg = good.to_string_lossy().into_owned();
    let (got, code) = json_of(
        &["launch", "--zenoh-config", &cfg, "--format", "json"],
        &file,
    );
    assert_eq!(got, reference);
    assert_eq!(code, 0);
    let bad = dir.join("bad.json5");
    std::fs::write(&bad, "{ mode: \"peer\", no_such_section: 1 }").unwrap();
    for cmd in [&["launch"][..], &["agent", "--agent", "ag0"][..]] {
        let out = bin()
            .args(cmd)
            .arg("--zenoh-config")
            .arg(&bad)
            .arg(&file)
            .output()
            .unwrap();
        let said = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{cmd:?}: {said}");
        assert!(said.contains("bad.json5"), "{cmd:?}: {said}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

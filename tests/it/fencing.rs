//! A process paused past its lease (SIGSTOP, then SIGCONT) rejoins
//! instead of taking the others for lost, on both clocks
//! (docs/DISTRIBUTED.md "Fencing").

use super::launch::{corridor, scratch, shared_stays, spawn_agent, timed, two_ports};
use std::path::{Path, PathBuf};
use std::process::Command;

/// The corridor with slower agents (`u_max`), `dt = 0.002`, so that a run
/// lasts seconds of wall time on either clock.
pub(crate) fn slow_corridor(dir: &Path, u_max: f64, horizon: f64) -> PathBuf {
    let file = corridor(dir, horizon);
    let text = std::fs::read_to_string(&file)
        .unwrap()
        .replace(
            "u_max = 10; gain = 5;",
            &format!("u_max = {u_max}; gain = 1;"),
        )
        .replace("dt = 0.01;", "dt = 0.002;");
    std::fs::write(&file, text).unwrap();
    file
}

#[test]
fn a_paused_agent_rejoins_on_the_wall_clock() {
    paused_agent_rejoins("wall", 1.0, 300.0);
}

#[test]
fn a_paused_agent_rejoins_on_the_shared_clock() {
    // On the shared clock A goes on alone while B is lost, as fast as it
    // can: a long horizon keeps it in the run until B is back.
    paused_agent_rejoins("shared", 0.3, 3000.0);
}

fn paused_agent_rejoins(clock: &str, u_max: f64, horizon: f64) {
    let _timed = timed();
    // B's process is stopped (SIGSTOP) for longer than its lease, then
    // continued: it notices it was paused, asks to be taken back and
    // resumes from the state the others had of it, on either clock. Both
    // complete their tasks and are never in one region at once.
    {
        let dir = scratch(&format!("pause-{clock}"));
        let file = slow_corridor(&dir, u_max, horizon);
        let ports = two_ports();
        let a = spawn_agent(&file, &ports, 0, &["--clock", clock]);
        let b = spawn_agent(&file, &ports, 1, &["--clock", clock]);
        // Stopped once its session is up (a TCP link between the two, as
        // the kernel lists it; however long the models take to build),
        // and a moment into the run.
        let start = std::time::Instant::now();
        while !linked(ports[1]) && start.elapsed() < std::time::Duration::from_secs(60) {
            std::thread::sleep(std::time::Duration::from_millis(50));
        }
        std::thread::sleep(std::time::Duration::from_millis(800));
        let pid = b.id().to_string();
        let signal = |s: &str| {
            Command::new("kill").args([s, &pid]).status().unwrap();
        };
        signal("-STOP");
        std::thread::sleep(std::time::Duration::from_millis(2500));
        signal("-CONT");
        // Never a hung test: both are killed after two minutes.
        let pids = [a.id(), b.id()];
        let over = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
        let guard = {
            let over = std::sync::Arc::clone(&over);
            std::thread::spawn(move || {
                let start = std::time::Instant::now();
                while !over.load(std::sync::atomic::Ordering::SeqCst) {
                    if start.elapsed() > std::time::Duration::from_secs(120) {
                        for p in pids {
                            let _ = Command::new("kill")
                                .args(["-KILL", &p.to_string()])
                                .status();
                        }
                        return;
                    }
                    std::thread::sleep(std::time::Duration::from_millis(100));
                }
            })
        };
        let (a, b) = (a.wait_with_output().unwrap(), b.wait_with_output().unwrap());
        over.store(true, std::sync::atomic::Ordering::SeqCst);
        guard.join().unwrap();
        let a_err = String::from_utf8_lossy(&a.stderr);
        let b_err = String::from_utf8_lossy(&b.stderr);
        assert!(
            b_err.contains("was paused past its lease") && a_err.contains("took agent `ag1` back"),
            "{clock}: A said\n{a_err}\nB said\n{b_err}"
        );
        assert_eq!(
            (a.status.code(), b.status.code()),
            (Some(0), Some(0)),
            "{clock}: A said\n{a_err}\nB said\n{b_err}"
        );
        let mut run = serde_json::json!({"agents": []});
        for o in [&a, &b] {
            let t: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
            run["agents"]
                .as_array_mut()
                .unwrap()
                .push(t["agents"][0].clone());
        }
        let tb = &run["agents"][1];
        assert!(
            tb["events"]
                .as_array()
                .unwrap()
                .iter()
                .any(|e| e["kind"] == "rejoined"),
            "{clock}: {tb}"
        );
        assert_eq!(shared_stays(&run), Vec::<String>::new(), "{clock}");
        let _ = std::fs::remove_dir_all(&dir);
    }
}

/// Whether the kernel lists an established TCP connection to or from
/// loopback port `port` (`/proc/net/tcp`: state `01`).
pub(crate) fn linked(port: u16) -> bool {
    let table = std::fs::read_to_string("/proc/net/tcp").unwrap_or_default();
    let hex = format!(":{port:04X}");
    table.lines().skip(1).any(|l| {
        let f: Vec<&str> = l.split_whitespace().collect();
        f.len() > 3 && f[3] == "01" && (f[1].ends_with(&hex) || f[2].ends_with(&hex))
    })
}

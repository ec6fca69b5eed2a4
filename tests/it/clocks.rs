//! Clock skew between agent processes (docs/DISTRIBUTED.md "Clocks"): one
//! agent's system clock is shifted by libfaketime (`faketime`, a tool of
//! its own, which `.ci/run` installs), and the offset the agents measure
//! by round trip is checked against the shift it was given; the wall clock
//! is refused beyond `--max-skew-ms`, the shared clock is not.

use super::launch::{corridor, scratch, timed, two_ports};
use std::path::Path;
use std::process::{Command, Output, Stdio};

/// Both agents of a two-agent mission, agent 1 with its clock shifted by
/// `shift` (faketime's offset syntax, `+2s`); their outputs.
fn run_pair(file: &Path, shift: &str, extra: &[&str]) -> (Output, Output) {
    let ports = two_ports();
    let bin = assert_cmd::cargo::cargo_bin("missionc");
    let spawn = |i: usize, wrap: Option<&str>| {
        let mut cmd = match wrap {
            Some(shift) => {
                let mut c = Command::new("faketime");
                c.args(["-f", shift]).arg(&bin);
                // The system clock only: monotonic time (timeouts) is
                // untouched, as on a machine whose clock is set wrong.
                c.env("FAKETIME_DONT_FAKE_MONOTONIC", "1");
                c
            }
            None => Command::new(&bin),
        };
        cmd.arg("agent")
            .arg(file)
            .args(["--agent", &format!("ag{i}")])
            .args(["--listen", &format!("tcp/127.0.0.1:{}", ports[i])])
            .args(["--connect", &format!("tcp/127.0.0.1:{}", ports[1 - i])])
            .args(["--timeout-ms", "1000", "--format", "json"])
            .args([
                "--run",
                &format!("clocks-{}-{}", std::process::id(), ports[0]),
            ])
            .args(extra)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap_or_else(|e| panic!("cannot start agent {i} (is faketime installed?): {e}"))
    };
    let (a, b) = (spawn(0, None), spawn(1, Some(shift)));
    (a.wait_with_output().unwrap(), b.wait_with_output().unwrap())
}

/// The offsets (ms) that `text` says were measured: each `+2000.1 ms`.
fn offsets(text: &str) -> Vec<f64> {
    text.split(" ms (± ")
        .filter_map(|before| before.rsplit(' ').next()?.parse::<f64>().ok())
        .collect()
}

#[test]
fn a_wall_clock_run_is_refused_when_a_peers_clock_is_off_by_more_than_the_bound() {
    let _timed = timed();
    let dir = scratch("skew-far");
    let file = corridor(&dir, 30.0);
    let (a, b) = run_pair(&file, "+2s", &["--clock", "wall"]);
    let (ea, eb) = (
        String::from_utf8_lossy(&a.stderr),
        String::from_utf8_lossy(&b.stderr),
    );
    for (who, out, err) in [("A", &a, &ea), ("B", &b, &eb)] {
        assert!(!out.status.success(), "{who} ran:\n{err}");
        assert!(err.contains("refuses the wall clock"), "{who}:\n{err}");
    }
    // A sees B 2 s ahead, B sees A 2 s behind: within 50 ms of the shift
    // faketime was given.
    let (oa, ob) = (offsets(&ea), offsets(&eb));
    assert!(
        oa.len() == 1 && (oa[0] - 2000.0).abs() < 50.0,
        "A measured {oa:?}:\n{ea}"
    );
    assert!(
        ob.len() == 1 && (ob[0] + 2000.0).abs() < 50.0,
        "B measured {ob:?}:\n{eb}"
    );
}

#[test]
fn a_small_offset_is_measured_to_within_the_round_trip() {
    let _timed = timed();
    let dir = scratch("skew-near");
    let file = corridor(&dir, 30.0);
    // 300 ms off: refused with a bound of 200 ms, and the offset measured
    // is the shift; run with the bound of 1000 ms.
    let (a, _) = run_pair(&file, "+0.3s", &["--clock", "wall", "--max-skew-ms", "200"]);
    let ea = String::from_utf8_lossy(&a.stderr);
    assert!(
        !a.status.success() && ea.contains("refuses the wall clock"),
        "{ea}"
    );
    let o = offsets(&ea);
    assert!(o.len() == 1 && (o[0] - 300.0).abs() < 50.0, "{o:?}:\n{ea}");
    let (a, b) = run_pair(
        &file,
        "+0.3s",
        &["--clock", "wall", "--max-skew-ms", "1000"],
    );
    for out in [&a, &b] {
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(out.status.success(), "{err}");
        assert!(!err.contains("refuses"), "{err}");
    }
}

#[test]
fn the_shared_clock_runs_whatever_the_system_clocks_say() {
    let _timed = timed();
    let dir = scratch("skew-shared");
    let file = corridor(&dir, 30.0);
    let (a, b) = run_pair(&file, "+2s", &["--clock", "shared"]);
    for out in [&a, &b] {
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(out.status.success(), "{err}");
    }
    // And its trace is the embedded simulation's.
    let sim = Command::new(assert_cmd::cargo::cargo_bin("missionc"))
        .args(["simulate", "--format", "json"])
        .arg(&file)
        .output()
        .unwrap();
    let sim: serde_json::Value = serde_json::from_slice(&sim.stdout).unwrap();
    for (i, out) in [&a, &b].iter().enumerate() {
        let own: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        assert_eq!(
            own["agents"][0]["visited"], sim["agents"][i]["visited"],
            "agent {i}"
        );
    }
}

//! `verify` against human timing: each mission's verdict is derived here by
//! hand (closed forms of the sampled loop `x⁺ = x + Δt (k (c − x) + u_h)`
//! for `A = 0`, `B = I`, no saturation), not read from the verifier; every
//! counterexample is replayed with `simulate --script`, and the runtime's
//! own report of a hand-written input is compared with the closed form.

use super::{missionc, stderr, stdout, tempdir};
use std::path::{Path, PathBuf};

/// A row of unit boxes `[i, i+1] × [0, 1]`, a cart of gain 2 (`Δt k = 0.1`
/// at `Δt = 0.05`), the agent's fields and its human's bound.
fn row(dir: &Path, name: &str, regions: &[&str], agent: &str, human: f64) -> PathBuf {
    let mut text = format!("mission {name};\n");
    for (i, r) in regions.iter().enumerate() {
        text.push_str(&format!("region {r} = box [{i}, 0] .. [{}, 1];\n", i + 1));
    }
    text.push_str(&format!(
        "label goal = {};\n\
         dynamics cart {{ A = [[0, 0], [0, 0]]; B = [[1, 0], [0, 1]]; u_max = 10; gain = 2; }}\n\
         agent rover {{ dynamics cart; start {}; {agent} human {{ u_max = {human}; }} }}\n\
         simulation {{ dt = 0.05; horizon = 8; }}\n",
        regions[regions.len() - 1],
        regions[0]
    ));
    let file = dir.join(format!("{name}.mission"));
    std::fs::write(&file, text).unwrap();
    file
}

fn verify_json(file: &Path, witnesses: &Path) -> (i32, serde_json::Value) {
    let a = missionc()
        .arg("verify")
        .arg(file)
        .args(["--format", "json", "--witness-out"])
        .arg(witnesses)
        .assert();
    let code = a.get_output().status.code().unwrap();
    (code, serde_json::from_str(&stdout(&a)).unwrap())
}

fn checks(v: &serde_json::Value) -> Vec<serde_json::Value> {
    v["agents"][0]["checks"].as_array().unwrap().clone()
}

/// `simulate --no-shield --script rover=FILE --format json`: the agent's
/// `broken` (null when the run keeps the hard part) and the exit code.
fn replay(file: &Path, script: &Path) -> (i32, serde_json::Value) {
    let a = missionc()
        .arg("simulate")
        .arg(file)
        .args(["--no-shield", "--format", "json", "--script"])
        .arg(format!("rover={}", script.display()))
        .assert();
    let code = a.get_output().status.code().unwrap();
    let v: serde_json::Value = serde_json::from_str(&stdout(&a)).unwrap();
    (code, v["agents"][0]["broken"].clone())
}

/// Every witness `verify` wrote replays: `simulate` exits 1, broken the
/// way the report says.
fn every_witness_replays(file: &Path, v: &serde_json::Value) {
    let written = v["witnesses"].as_array().unwrap();
    assert!(!written.is_empty(), "{v}");
    for w in written {
        let (code, broken) = replay(file, Path::new(w.as_str().unwrap()));
        assert_eq!(code, 1, "{w}");
        assert!(broken.is_object(), "{w}: {broken}");
    }
}

fn outside_every_region(x: &[f64], regions: usize) -> bool {
    let eps = 1e-6;
    x[1] < eps || x[1] > 1.0 - eps || x[0] < eps || x[0] > regions as f64 - eps
}

#[test]
fn a_human_who_outpushes_the_controller_at_the_edge_leaves_every_region() {
    // The centres all have y = 1/2, so whatever the target, the y of the
    // loop under u_h = (0, -H) is y_n = 1/2 - (H/k)(1 - 0.9^n): below 0 for
    // some n exactly when H/k > 1/2. H = 1.5 leaves (between samples 10 and
    // 11, on the chord); H = 0.8 cannot (its fixed point 0.1 is inside,
    // and the same bound holds on every other edge).
    let dir = tempdir();
    let names = ["dock", "lane", "yard", "bay"];
    let y = |n: i32, h: f64| 0.5 - (h / 2.0) * (1.0 - 0.9f64.powi(n));
    let n = (0..40).find(|&n| y(n, 1.5) < 0.0).unwrap();
    assert_eq!(n, 11);
    let crossing = 0.05 * ((n - 1) as f64 + y(n - 1, 1.5) / (y(n - 1, 1.5) - y(n, 1.5)));

    let strong = row(
        &dir,
        "strong",
        &names,
        "hard: G true; soft: F <= 10 goal;",
        1.5,
    );
    let (code, v) = verify_json(&strong, &dir.join("strong"));
    assert_eq!(code, 3, "{v}");
    assert_eq!(v["exit"], 3);
    let left: Vec<_> = checks(&v)
        .into_iter()
        .filter(|c| c["status"] == "counterexample")
        .collect();
    assert!(!left.is_empty());
    for c in &left {
        let r = &c["counterexample"]["runtime"];
        assert_eq!(r["kind"], "left_regions", "{c}");
        let x: Vec<f64> = serde_json::from_value(r["x"].clone()).unwrap();
        assert!(outside_every_region(&x, names.len()), "{x:?}");
    }
    every_witness_replays(&strong, &v);
    // The runtime's watch on the hand-written push: where the closed form
    // says, on the chord between the samples.
    let push = dir.join("push.csv");
    std::fs::write(&push, "t,u0,u1\n0,0,-1.5\n").unwrap();
    let (code, broken) = replay(&strong, &push);
    assert_eq!(code, 1);
    assert_eq!(broken["kind"], "left_regions");
    let t = broken["t"].as_f64().unwrap();
    assert!((t - crossing).abs() < 1e-6, "{t} vs {crossing}");

    // Allowed to leave, the same human breaks nothing.
    let open = row(
        &dir,
        "open",
        &names,
        "outside = allowed; hard: G true; soft: F <= 10 goal;",
        1.5,
    );
    let (code, v) = verify_json(&open, &dir.join("open"));
    assert_eq!(code, 0, "{v}");

    let weak = row(
        &dir,
        "weak",
        &names,
        "hard: G true; soft: F <= 10 goal;",
        0.8,
    );
    let (code, v) = verify_json(&weak, &dir.join("weak"));
    assert_eq!(code, 0, "{v}");
    assert!(checks(&v).iter().all(|c| c["status"] == "proved"), "{v}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_human_who_can_stall_the_agent_breaks_a_hard_deadline() {
    // Hard F[0, 4] lane from the centre of dock, gain 2: the controller's
    // first input is k (1.5 - 0.5) = 2, so a human with H >= 2 holding it
    // back (u_h = (-2, 0)) keeps x at its fixed point 1.5 - 2/2 = 0.5 for
    // ever: the deadline passes in dock. With H = 0.5 the human can only
    // delay (fixed point 1.25 > 1, lane by ln 3 / 2 = 0.55 s): no run
    // breaks it, and verify does not call a deadline with a human proved.
    let dir = tempdir();
    let names = ["dock", "lane"];
    let agent = "outside = allowed; hard: F[0, 4] goal;";
    let strong = row(&dir, "stall", &names, agent, 2.5);
    let (code, v) = verify_json(&strong, &dir.join("stall"));
    assert_eq!(code, 3, "{v}");
    let deadline = checks(&v)
        .into_iter()
        .find(|c| c["check"] == "hard_deadlines")
        .unwrap();
    assert_eq!(deadline["status"], "counterexample", "{deadline}");
    assert_eq!(deadline["counterexample"]["runtime"]["kind"], "deadline");
    every_witness_replays(&strong, &v);
    let hold = dir.join("hold.csv");
    std::fs::write(&hold, "t,u0,u1\n0,-2,0\n").unwrap();
    let (code, broken) = replay(&strong, &hold);
    assert_eq!(code, 1);
    assert_eq!(broken["kind"], "deadline");
    assert_eq!(broken["region"], "dock");
    let t = broken["t"].as_f64().unwrap();
    assert!((4.0..=4.05 + 1e-9).contains(&t), "{t}");
    let x: Vec<f64> = serde_json::from_value(broken["x"].clone()).unwrap();
    assert!((x[0] - 0.5).abs() < 1e-9, "{x:?}");

    let weak = row(&dir, "delay", &names, agent, 0.5);
    let a = missionc().arg("verify").arg(&weak).assert().code(4);
    let out = stdout(&a);
    assert!(out.contains("hard_deadlines"), "{out}");
    assert!(out.contains(" 0 counterexamples, "), "{out}");
    assert!(!stderr(&a).contains("M0605"), "{}", stderr(&a));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn an_agent_held_back_at_a_facet_and_let_go_enters_a_window_early() {
    // Hard G[0, 2] !bay, bay two boxes on: the plan spends the window
    // going back and forth. Held back on its way, the agent is re-planned
    // straight on and the controller drives it into bay before t = 2. The
    // witness's entry is checked here: inside bay's box, inside the window.
    let dir = tempdir();
    let names = ["dock", "lane", "bay"];
    let file = row(
        &dir,
        "early",
        &names,
        "outside = allowed; hard: G[0, 2] !goal; soft: F <= 10 goal;",
        0.01,
    );
    let (code, v) = verify_json(&file, &dir.join("early"));
    assert_eq!(code, 3, "{v}");
    for c in checks(&v)
        .into_iter()
        .filter(|c| c["status"] == "counterexample")
    {
        let r = &c["counterexample"]["runtime"];
        assert_eq!(r["kind"], "entered", "{c}");
        assert_eq!(r["region"], "bay", "{c}");
        let t = r["t"].as_f64().unwrap();
        let x: Vec<f64> = serde_json::from_value(r["x"].clone()).unwrap();
        assert!(t < 2.0, "{c}");
        assert!(
            (2.0 - 1e-6..=3.0).contains(&x[0]) && (0.0..=1.0).contains(&x[1]),
            "{x:?}"
        );
    }
    every_witness_replays(&file, &v);
    // Without the human's input the same run keeps the window.
    let zero = dir.join("zero.csv");
    std::fs::write(&zero, "t,u0,u1\n0,0,0\n").unwrap();
    let (code, broken) = replay(&file, &zero);
    assert_eq!((code, broken), (0, serde_json::Value::Null));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn every_witness_of_the_examples_replays_in_simulate() {
    let dir = tempdir();
    for file in ["examples/unsafe_margin.mission", "examples/tour.mission"] {
        let out = dir.join(file.replace('/', "_"));
        let a = missionc()
            .args(["verify", file, "--format", "json", "--witness-out"])
            .arg(&out)
            .assert()
            .code(3);
        let v: serde_json::Value = serde_json::from_str(&stdout(&a)).unwrap();
        let written = v["witnesses"].as_array().unwrap();
        assert!(!written.is_empty(), "{file}");
        for w in written {
            let script = PathBuf::from(w.as_str().unwrap());
            let name = script.file_name().unwrap().to_string_lossy().to_string();
            let agent = name.rsplit_once('-').unwrap().0.to_string();
            let a = missionc()
                .args(["simulate", file, "--no-shield", "--script"])
                .arg(format!("{agent}={}", script.display()))
                .assert()
                .code(1);
            assert!(
                stdout(&a).contains("HARD PART BROKEN"),
                "{file} {name}: {}",
                stdout(&a)
            );
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
}

//! `missionc import movingai` (LANGUAGE.md "Benchmark maps"): a MovingAI
//! map and scenario become a mission whose cells, walls, starts and goals
//! are the files' (read back from the files here, not from the importer),
//! that checks and runs to completion; broken and hostile files get an
//! error with the line; an output over an input is refused.

use super::{missionc, stderr, stdout};

#[path = "../../../benches/movingai/gen.rs"]
mod gen;

/// The `horizon` an imported mission's `simulation` item gives.
fn horizon_of(mission: &str) -> f64 {
    mission
        .split("horizon = ")
        .nth(1)
        .and_then(|s| s.split(';').next())
        .unwrap()
        .trim()
        .parse()
        .unwrap()
}

fn dir() -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!(
        "missionc-import-{}-{:?}",
        std::process::id(),
        std::thread::current().id()
    ));
    std::fs::create_dir_all(&d).unwrap();
    d
}

#[test]
fn the_example_becomes_a_mission_with_the_files_cells_and_tasks() {
    let (map, scen) = (
        "examples/movingai/rooms-8-4.map",
        "examples/movingai/rooms-8-4.scen",
    );
    let a = missionc()
        .args(["import", "movingai", map, scen])
        .assert()
        .success();
    let text = stdout(&a);
    let rows: Vec<String> = std::fs::read_to_string(map)
        .unwrap()
        .lines()
        .skip(4)
        .map(String::from)
        .collect();
    let h = rows.len();
    // Every obstacle `(x, y)` from the top is the wall cell g_{x+1}_{h-y}.
    let mut walls = Vec::new();
    for (y, row) in rows.iter().enumerate() {
        for (x, c) in row.chars().enumerate() {
            if c == '@' {
                walls.push(format!("g_{}_{}", x + 1, h - y));
            }
        }
    }
    let label = text
        .split("label wall =")
        .nth(1)
        .and_then(|s| s.split(';').next())
        .unwrap();
    let mut listed: Vec<String> = label.split(',').map(|w| w.trim().to_string()).collect();
    listed.sort();
    walls.sort();
    assert_eq!(listed, walls);
    let tasks: Vec<Vec<usize>> = std::fs::read_to_string(scen)
        .unwrap()
        .lines()
        .skip(1)
        .map(|l| {
            l.split('\t')
                .skip(4)
                .take(4)
                .map(|v| v.parse().unwrap())
                .collect()
        })
        .collect();
    for (k, t) in tasks.iter().enumerate() {
        let start = format!("g_{}_{}", t[0] + 1, h - t[1]);
        let goal = format!("g_{}_{}", t[2] + 1, h - t[3]);
        assert!(
            text.contains(&format!(
                "agent a{} {{ dynamics cart; start {start};",
                k + 1
            )),
            "{text}"
        );
        assert!(text.contains(&format!("label goal_{} = {goal};", k + 1)));
    }
    // It checks, and every agent reaches its goal.
    let d = dir();
    let file = d.join("rooms.mission");
    std::fs::write(&file, &text).unwrap();
    missionc().arg("check").arg(&file).assert().success();
    let out = d.join("rooms.json");
    missionc()
        .arg("simulate")
        .arg(&file)
        .arg("--out")
        .arg(&out)
        .assert()
        .success();
    let trace: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
    for (k, t) in tasks.iter().enumerate() {
        let goal = format!("g_{}_{}", t[2] + 1, h - t[3]);
        let visited = trace["agents"][k]["visited"].as_array().unwrap();
        assert!(visited.iter().any(|v| v["region"] == goal.as_str()));
        assert_eq!(trace["agents"][k]["done"], true);
    }
}

#[test]
fn a_crowd_on_a_generated_warehouse_completes() {
    let d = dir();
    let map = gen::Map::warehouse(24, 16, 4, 2);
    let (scen, _, _) = map.scenario("wh", 30, 3);
    std::fs::write(d.join("wh.map"), map.text()).unwrap();
    std::fs::write(d.join("wh.scen"), scen).unwrap();
    let file = d.join("wh.mission");
    missionc()
        .arg("import")
        .arg("movingai")
        .arg(d.join("wh.map"))
        .arg(d.join("wh.scen"))
        .args(["--agents", "30", "-o"])
        .arg(&file)
        .assert()
        .success();
    let a = missionc().arg("simulate").arg(&file).assert().success();
    let text = stdout(&a);
    assert_eq!(text.matches("task done").count(), 30, "{text}");
}

#[test]
fn broken_files_get_an_error_with_their_line() {
    let d = dir();
    let good_map = "type octile\nheight 2\nwidth 3\nmap\n...\n.@.\n";
    let good_scen = "version 1\n0\tm.map\t3\t2\t0\t0\t2\t1\t3\n";
    let cases: [(&str, &str, &str); 6] = [
        (
            "type octile\nheight 2\nwidth 3\nmap\n...\n",
            good_scen,
            "line 6",
        ),
        ("type octile\nwidth 3\nmap\n...\n", good_scen, "needs"),
        (
            "type octile\nheight 99999\nwidth 99999\nmap\n",
            good_scen,
            "MAX_MOVINGAI_CELLS",
        ),
        (
            good_map,
            "version 1\n0\tm.map\t3\t2\t1\t1\t2\t1\t3\n",
            "not a passable cell",
        ),
        (
            good_map,
            "version 1\n0\tm.map\t3\t2\t0\t0\t9\t1\t3\n",
            "not a passable cell",
        ),
        (good_map, "version 1\n0\tm.map\t3\t2\t0\t0\n", "9 fields"),
    ];
    for (k, (map, scen, needle)) in cases.iter().enumerate() {
        let (mp, sp) = (d.join(format!("b{k}.map")), d.join(format!("b{k}.scen")));
        std::fs::write(&mp, map).unwrap();
        std::fs::write(&sp, scen).unwrap();
        let a = missionc()
            .arg("import")
            .arg("movingai")
            .arg(&mp)
            .arg(&sp)
            .assert()
            .code(1);
        assert!(stderr(&a).contains(needle), "case {k}: {}", stderr(&a));
        assert!(stdout(&a).is_empty());
    }
    // More agents than tasks, a directory for a file, and /dev/zero.
    let (mp, sp) = (d.join("ok.map"), d.join("ok.scen"));
    std::fs::write(&mp, good_map).unwrap();
    std::fs::write(&sp, good_scen).unwrap();
    let a = missionc()
        .arg("import")
        .arg("movingai")
        .arg(&mp)
        .arg(&sp)
        .args(["--agents", "5"])
        .assert()
        .code(1);
    assert!(stderr(&a).contains("fewer than --agents 5"));
    for bad in [d.as_os_str(), std::ffi::OsStr::new("/dev/zero")] {
        let a = missionc()
            .arg("import")
            .arg("movingai")
            .arg(bad)
            .arg(&sp)
            .assert()
            .code(1);
        assert!(stderr(&a).contains("cannot read"), "{}", stderr(&a));
    }
    // The output is never written over an input, and nothing is left half.
    let before = std::fs::read_to_string(&sp).unwrap();
    missionc()
        .arg("import")
        .arg("movingai")
        .arg(&mp)
        .arg(&sp)
        .arg("-o")
        .arg(&sp)
        .assert()
        .code(2);
    assert_eq!(std::fs::read_to_string(&sp).unwrap(), before);
}

#[test]
fn a_signal_stops_a_run_and_its_summary_and_reasons_are_still_written() {
    // Two agents walled into a 1×3 closet that must swap ends: the run
    // goes on to its horizon unless stopped.
    let d = dir();
    let map = "type octile\nheight 3\nwidth 5\nmap\n@@@@@\n@...@\n@@@@@\n";
    let scen = "version 1\n0\tm.map\t5\t3\t1\t1\t3\t1\t2\n0\tm.map\t5\t3\t3\t1\t1\t1\t2\n";
    std::fs::write(d.join("c.map"), map).unwrap();
    std::fs::write(d.join("c.scen"), scen).unwrap();
    let file = d.join("c.mission");
    missionc()
        .arg("import")
        .arg("movingai")
        .arg(d.join("c.map"))
        .arg(d.join("c.scen"))
        .args(["--horizon", "40000", "-o"])
        .arg(&file)
        .assert()
        .success();
    let out = d.join("c.json");
    let child = std::process::Command::new(env!("CARGO_BIN_EXE_missionc"))
        .arg("simulate")
        .arg(&file)
        .arg("--out")
        .arg(&out)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(std::time::Duration::from_millis(1500));
    // SAFETY: `kill` on our own child's pid.
    unsafe {
        libc::kill(child.id() as libc::pid_t, libc::SIGINT);
    }
    let o = child.wait_with_output().unwrap();
    let (stdout, stderr) = (
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr),
    );
    assert_eq!(o.status.code(), Some(130), "{stdout}\n{stderr}");
    assert!(
        stdout.contains("agent a1") && stdout.contains("agent a2"),
        "{stdout}"
    );
    assert!(stderr.contains("the run was stopped at t ="), "{stderr}");
    let trace: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
    assert!(trace["end"].as_f64().unwrap() < 40000.0);
}

#[test]
fn a_scenario_without_lengths_still_gets_a_horizon_its_tasks_fit_in() {
    // One 50-cell row, one task end to end, its optimal length given as 0:
    // the horizon is 16 times the octile distance, 49 cells, at 0.15 s.
    let d = tempfile::tempdir().unwrap();
    let map = d.path().join("row.map");
    let scen = d.path().join("row.scen");
    std::fs::write(
        &map,
        format!("type octile\nheight 1\nwidth 50\nmap\n{}\n", ".".repeat(50)),
    )
    .unwrap();
    std::fs::write(&scen, "version 1\n0\trow.map\t50\t1\t0\t0\t49\t0\t0\n").unwrap();
    let a = missionc()
        .args(["import", "movingai"])
        .arg(&map)
        .arg(&scen)
        .assert()
        .success();
    let text = stdout(&a);
    let horizon = horizon_of(&text);
    assert_eq!(horizon, (16.0 * 49.0 * 0.15f64).ceil());
}

#[test]
fn a_large_crowd_gets_the_longest_horizon_a_run_may_simulate() {
    // 900 tasks on an empty 50×50 map: 16 times the longest task (118 s)
    // would be more agent-steps of 0.005 s than a run may take
    // (`MAX_SIM_STEPS`), so the horizon is the most that fits, and the
    // mission checks.
    let d = tempfile::tempdir().unwrap();
    let map = d.path().join("open.map");
    let scen = d.path().join("open.scen");
    let row = ".".repeat(50);
    std::fs::write(
        &map,
        format!(
            "type octile\nheight 50\nwidth 50\nmap\n{}",
            format!("{row}\n").repeat(50)
        ),
    )
    .unwrap();
    let mut text = String::from("version 1\n");
    for k in 0..900 {
        let (x, y) = (k % 50, k / 50);
        text.push_str(&format!(
            "0\topen.map\t50\t50\t{x}\t{y}\t{}\t{}\t0\n",
            49 - x,
            49 - y
        ));
    }
    std::fs::write(&scen, text).unwrap();
    let out = d.path().join("open.mission");
    missionc()
        .args(["import", "movingai"])
        .arg(&map)
        .arg(&scen)
        .arg("-o")
        .arg(&out)
        .assert()
        .success();
    let mission = std::fs::read_to_string(&out).unwrap();
    let horizon = horizon_of(&mission);
    let most = (missionc_diagnostics::limits::MAX_SIM_STEPS as f64 * 0.005 / 900.0).floor();
    assert_eq!(horizon, most);
    assert!(horizon < (16.0 * 49.0 * std::f64::consts::SQRT_2 * 0.15f64).ceil());
    missionc().arg("check").arg(&out).assert().success();
}

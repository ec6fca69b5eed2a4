#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic, missing_docs)]
//! The command line as a user meets it: exit codes, formats, emitted
//! artefacts (INTERFACES.md).

use assert_cmd::Command;
use std::path::PathBuf;

#[path = "cli/import.rs"]
mod import;
#[path = "cli/nested.rs"]
mod nested;
#[path = "cli/timing.rs"]
mod timing;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn missionc() -> Command {
    let mut c = Command::cargo_bin("missionc").unwrap();
    c.current_dir(root()).env("NO_COLOR", "1");
    c
}

fn stdout(a: &assert_cmd::assert::Assert) -> String {
    String::from_utf8(a.get_output().stdout.clone()).unwrap()
}

fn stderr(a: &assert_cmd::assert::Assert) -> String {
    String::from_utf8(a.get_output().stderr.clone()).unwrap()
}

#[test]
fn case_study_checks_clean() {
    let a = missionc()
        .args(["check", "tests/fixtures/partition.mission"])
        .assert()
        .success();
    assert!(
        stderr(&a).contains("ok (16 regions, 2 agents)"),
        "{}",
        stderr(&a)
    );
    let a = missionc()
        .args([
            "--message-format",
            "json",
            "check",
            "tests/fixtures/partition.mission",
        ])
        .assert()
        .success();
    // JSON mode prints diagnostics only (none here), and the summary.
    let summary: serde_json::Value = serde_json::from_str(stderr(&a).trim()).unwrap();
    assert_eq!(summary["summary"]["errors"], 0);
    assert_eq!(summary["summary"]["exit_code"], 0);
}

#[test]
fn exit_codes() {
    missionc()
        .args(["check", "examples/errors/M0203.mission"])
        .assert()
        .code(1);
    missionc()
        .args(["check", "examples/errors/M0404.mission"])
        .assert()
        .code(0); // warning only
    missionc()
        .args(["check", "does/not/exist.mission"])
        .assert()
        .code(2);
    missionc().args(["check"]).assert().code(2);
    missionc()
        .args(["check", "--bogus", "tests/fixtures/partition.mission"])
        .assert()
        .code(2);
    missionc().args(["frobnicate"]).assert().code(2);
    // A directory is its .mission files: those of examples/errors fail.
    missionc().args(["check", "examples"]).assert().code(1);
    missionc().args(["check", "editors"]).assert().code(2);
    missionc().args(["--help"]).assert().code(0);
    // one bad file among good ones still fails
    missionc()
        .args([
            "check",
            "tests/fixtures/partition.mission",
            "examples/errors/M0303.mission",
        ])
        .assert()
        .code(1);
}

#[test]
fn json_columns_count_unicode_scalar_values() {
    let dir = tempdir();
    let p = dir.join("u.mission");
    // `□ ¬` are multi-byte: the unknown name is at column 20 of line 3 (byte 24 of it).
    std::fs::write(&p, "region s = box [0] .. [1];\ndynamics p { A = [[0]]; B = [[1]]; u_max = 1; }\nagent x { hard: □ ¬zz; dynamics p; start s; }\n").unwrap();
    let a = missionc()
        .args(["--message-format", "json", "check", p.to_str().unwrap()])
        .assert()
        .code(1);
    let d: serde_json::Value = serde_json::from_str(stderr(&a).lines().next().unwrap()).unwrap();
    assert_eq!(d["code"], "M0202");
    assert_eq!(d["span"]["line"], 3);
    assert_eq!(d["span"]["column"], 20);
    let text = std::fs::read_to_string(&p).unwrap();
    let off = d["span"]["offset"].as_u64().unwrap() as usize;
    assert_eq!(&text[off..off + 2], "zz");
    // the human report's header counts the same columns (miette's own
    // would say 3:23, the byte column)
    let a = missionc()
        .args(["check", p.to_str().unwrap()])
        .assert()
        .code(1);
    let report = stderr(&a);
    assert!(report.contains("u.mission:3:20]"), "{report}");
}

fn tempdir() -> PathBuf {
    let d = std::env::temp_dir().join(format!(
        "missionc-test-{}-{}",
        std::process::id(),
        rand_suffix()
    ));
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn rand_suffix() -> u128 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .unwrap()
        .as_nanos()
}

#[test]
fn a_file_over_the_size_limit_is_refused_before_reading() {
    let dir = tempdir();
    let p = dir.join("big.mission");
    let f = std::fs::File::create(&p).unwrap();
    f.set_len(missionc_diagnostics::limits::MAX_FILE_BYTES as u64 + 1)
        .unwrap();
    let a = missionc()
        .args(["--message-format", "json", "check", p.to_str().unwrap()])
        .assert()
        .code(1);
    assert!(stderr(&a).contains("\"M0501\""), "{}", stderr(&a));
}

#[test]
fn many_errors_are_capped_with_a_summary() {
    let dir = tempdir();
    let p = dir.join("many.mission");
    let body: String = (0..300)
        .map(|i| format!("transition a{i} -> b{i} : 1;\n"))
        .collect();
    std::fs::write(&p, body).unwrap();
    let a = missionc()
        .args(["--message-format", "json", "check", p.to_str().unwrap()])
        .assert()
        .code(1);
    let mut lines: Vec<serde_json::Value> = stderr(&a)
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    // The last line is the summary record.
    let summary = lines.pop().unwrap();
    assert_eq!(summary["summary"]["exit_code"], 1);
    assert_eq!(
        lines.len(),
        missionc_diagnostics::limits::MAX_DIAGNOSTICS + 1
    );
    assert_eq!(lines.last().unwrap()["code"], "M0509");
}

#[test]
fn compile_emits_ast_and_mitl_for_the_case_study() {
    let ast = missionc()
        .args([
            "compile",
            "tests/fixtures/partition.mission",
            "--emit",
            "ast",
        ])
        .assert()
        .success();
    insta::assert_snapshot!("case_study_ast", stdout(&ast));
    let mitl = missionc()
        .args([
            "compile",
            "tests/fixtures/partition.mission",
            "--emit",
            "mitl",
        ])
        .assert()
        .success();
    insta::assert_snapshot!("case_study_mitl", stdout(&mitl));
    let json = missionc()
        .args([
            "compile",
            "tests/fixtures/partition.mission",
            "--emit",
            "mitl",
            "--format",
            "json",
        ])
        .assert()
        .success();
    let v: serde_json::Value = serde_json::from_str(&stdout(&json)).unwrap();
    insta::assert_snapshot!(
        "case_study_mitl_json",
        serde_json::to_string_pretty(&v).unwrap()
    );
    // Structural checks beside the snapshots.
    let ag1 = &v["agents"][0];
    assert_eq!(ag1["agent"], "ag1");
    let subs = ag1["subformulas"].as_array().unwrap();
    let texts: Vec<&str> = subs.iter().map(|s| s["text"].as_str().unwrap()).collect();
    assert_eq!(texts, ["G !a", "G !b", "F[0, 0.5] c", "F[0, 0.9] d"]);
    let classes: Vec<&str> = subs.iter().map(|s| s["class"].as_str().unwrap()).collect();
    assert_eq!(
        classes,
        [
            "type_ii",
            "type_ii",
            "temporally_bounded",
            "temporally_bounded"
        ]
    );
    assert_eq!(subs[0]["part"], "hard");
    assert_eq!(subs[1]["part"], "soft");
    let ag2: Vec<&str> = v["agents"][1]["subformulas"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s["text"].as_str().unwrap())
        .collect();
    assert_eq!(ag2, ["G !a", "G !b", "F[0, 0.01] e", "F[0, 0.03] f"]);
}

#[test]
fn compile_of_one_agent_and_to_a_file() {
    let dir = tempdir();
    let out = dir.join("mitl.txt");
    missionc()
        .args([
            "compile",
            "tests/fixtures/partition.mission",
            "--emit",
            "mitl",
            "--agent",
            "ag2",
            "-o",
            out.to_str().unwrap(),
        ])
        .assert()
        .success();
    let text = std::fs::read_to_string(&out).unwrap();
    assert!(
        text.contains("agent ag2") && !text.contains("agent ag1"),
        "{text}"
    );
    missionc()
        .args([
            "compile",
            "tests/fixtures/partition.mission",
            "--emit",
            "mitl",
            "--agent",
            "nobody",
        ])
        .assert()
        .code(2);
    let ast = missionc()
        .args([
            "compile",
            "tests/fixtures/partition.mission",
            "--emit",
            "ast",
            "--format",
            "json",
        ])
        .assert()
        .success();
    let v: serde_json::Value = serde_json::from_str(&stdout(&ast)).unwrap();
    assert_eq!(v["items"][0]["item"], "mission");
}

#[test]
fn compile_stops_on_errors() {
    missionc()
        .args(["compile", "examples/errors/M0106.mission", "--emit", "ast"])
        .assert()
        .code(1);
    missionc()
        .args(["compile", "examples/errors/M0203.mission", "--emit", "mitl"])
        .assert()
        .code(1);
}

#[test]
fn tahd_export_is_refused_beyond_the_edge_limit() {
    let dir = tempdir();
    let p = dir.join("wide.mission");
    let mut text = String::from(
        "dynamics p { A = [[0]]; B = [[1]]; u_max = 1; }\nregion s = box [0] .. [1];\n",
    );
    let mut soft = Vec::new();
    for i in 0..10 {
        text.push_str(&format!("region t{i} = box [{}] .. [{}];\n", i + 1, i + 2));
        soft.push(format!("F <= {} t{i}", i + 1));
    }
    text.push_str(&format!(
        "agent x {{ dynamics p; start s; soft: {}; }}\n",
        soft.join(" && ")
    ));
    std::fs::write(&p, text).unwrap();
    missionc()
        .args(["check", p.to_str().unwrap()])
        .assert()
        .success();
    let a = missionc()
        .args([
            "--message-format",
            "json",
            "compile",
            p.to_str().unwrap(),
            "--emit",
            "tahd",
        ])
        .assert()
        .code(1);
    assert!(stderr(&a).contains("\"M0510\""), "{}", stderr(&a));
}

#[test]
fn compile_emits_the_tahd_of_each_case_study_agent() {
    for agent in ["ag1", "ag2"] {
        for format in ["text", "dot"] {
            let a = missionc()
                .args([
                    "compile",
                    "tests/fixtures/partition.mission",
                    "--emit",
                    "tahd",
                    "--agent",
                    agent,
                    "--format",
                    format,
                ])
                .assert()
                .success();
            insta::assert_snapshot!(format!("case_study_tahd_{agent}_{format}"), stdout(&a));
        }
    }
}

#[test]
fn tahd_json_has_the_interfaces_shape() {
    let a = missionc()
        .args([
            "compile",
            "tests/fixtures/partition.mission",
            "--emit",
            "tahd",
            "--agent",
            "ag1",
            "--format",
            "json",
        ])
        .assert()
        .success();
    let v: serde_json::Value = serde_json::from_str(&stdout(&a)).unwrap();
    assert_eq!(v["agent"], "ag1");
    let subs = v["subformulas"].as_array().unwrap();
    assert_eq!(subs[2]["text"], "F[0, 0.5] c");
    assert_eq!(subs[2]["clocks"], serde_json::json!(["x2"]));
    assert_eq!(subs[0]["clocks"], serde_json::json!([]));
    let locs = v["locations"].as_array().unwrap();
    // hard G (unc) × soft G (unc, vio) × two soft deadlines (unc, sat, vio) = 18 tuples, less
    // the two where `F[0, 0.5] c` is still unc while `F[0, 0.9] d` is already late.
    assert_eq!(locs.len(), 18 - 2, "{locs:#?}");
    assert_eq!(
        locs[0]["eval"],
        serde_json::json!(["unc", "unc", "unc", "unc"])
    );
    assert_eq!(locs[0]["initial"], true);
    for l in locs {
        let e: Vec<&str> = l["eval"]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_str().unwrap())
            .collect();
        let dc = e[2..].iter().filter(|x| **x == "vio").count();
        assert_eq!(l["dc"], dc, "{l}");
        assert_eq!(l["dd"], u32::from(e[1] == "vio"), "{l}");
        assert_eq!(
            l["accepting"],
            e[1] == "unc" && e[2] == "sat" && e[3] == "sat",
            "{l}"
        );
    }
    for e in v["edges"].as_array().unwrap() {
        assert!(
            e["action"].as_str().unwrap().contains("!a"),
            "the hard `G !a` is on every edge: {e}"
        );
        for g in e["guard"].as_array().unwrap() {
            assert!(["x2", "x3"].contains(&g["clock"].as_str().unwrap()));
        }
    }
    // Without --agent and with two agents: {"agents": [...]}.
    let a = missionc()
        .args([
            "compile",
            "tests/fixtures/partition.mission",
            "--emit",
            "tahd",
            "--format",
            "json",
        ])
        .assert()
        .success();
    let v: serde_json::Value = serde_json::from_str(&stdout(&a)).unwrap();
    assert_eq!(v["agents"].as_array().unwrap().len(), 2);
}

#[test]
fn tahd_dot_renders_with_graphviz() {
    let Ok(status) = std::process::Command::new("dot").arg("-V").output() else {
        eprintln!("graphviz `dot` is not installed; skipping the render check");
        return;
    };
    assert!(status.status.success());
    let a = missionc()
        .args([
            "compile",
            "tests/fixtures/partition.mission",
            "--emit",
            "tahd",
            "--agent",
            "ag2",
            "--format",
            "dot",
        ])
        .assert()
        .success();
    let mut child = std::process::Command::new("dot")
        .arg("-Tsvg")
        .stdin(std::process::Stdio::piped())
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    use std::io::Write;
    child
        .stdin
        .take()
        .unwrap()
        .write_all(stdout(&a).as_bytes())
        .unwrap();
    let out = child.wait_with_output().unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(String::from_utf8_lossy(&out.stdout).contains("<svg"));
}

#[test]
fn plan_of_the_case_study() {
    let text = missionc()
        .args(["plan", "tests/fixtures/partition.mission"])
        .assert()
        .success();
    insta::assert_snapshot!("case_study_plan", stdout(&text));
    let json = missionc()
        .args([
            "plan",
            "tests/fixtures/partition.mission",
            "--format",
            "json",
        ])
        .assert()
        .success();
    let mut v: serde_json::Value = serde_json::from_str(&stdout(&json)).unwrap();
    for a in v["agents"].as_array_mut().unwrap() {
        assert!(a["stats"]["micros"].is_u64());
        a["stats"]["micros"] = serde_json::json!(0); // timing is not pinned
    }
    insta::assert_snapshot!(
        "case_study_plan_json",
        serde_json::to_string_pretty(&v).unwrap()
    );
    assert_eq!(v["mission"], "case_study");
    let ag1 = &v["agents"][0];
    assert_eq!(ag1["feasible"], true);
    let run = ag1["run"].as_array().unwrap();
    assert_eq!(run[0]["region"], "r1");
    assert_eq!(run[0]["time"], 0.0);
    // Never the hard-forbidden red regions.
    assert!(run
        .iter()
        .all(|s| !["r9", "r11", "r12"].contains(&s["region"].as_str().unwrap())));
}

#[test]
fn plan_reports_infeasibility_with_exit_1() {
    let a = missionc()
        .args(["plan", "examples/errors/M0520.mission", "--format", "json"])
        .assert()
        .code(1);
    assert!(stderr(&a).contains("M0520"));
    missionc()
        .args(["plan", "tests/fixtures/partition.mission", "--h", "2"])
        .assert()
        .code(2);
    missionc()
        .args(["plan", "tests/fixtures/partition.mission", "--agent", "zz"])
        .assert()
        .code(2);
}

#[test]
fn compile_emits_the_product_with_counts_and_safe_sets() {
    let a = missionc()
        .args([
            "compile",
            "tests/fixtures/partition.mission",
            "--emit",
            "product",
            "--agent",
            "ag1",
            "--format",
            "json",
        ])
        .assert()
        .success();
    let v: serde_json::Value = serde_json::from_str(&stdout(&a)).unwrap();
    let states = v["states"].as_array().unwrap();
    assert_eq!(v["state_count"].as_u64().unwrap() as usize, states.len());
    assert_eq!(
        v["edge_count"].as_u64().unwrap() as usize,
        v["edges"].as_array().unwrap().len()
    );
    assert_eq!(states[0]["region"], "r1");
    assert_eq!(states[0]["earliest"], 0.0);
    // No product state lies in a red region: those steps violate the hard part.
    assert!(states
        .iter()
        .all(|s| !["r9", "r11", "r12"].contains(&s["region"].as_str().unwrap())));
    assert!(states.iter().any(|s| s["accepting"] == true));
    let text = missionc()
        .args([
            "compile",
            "tests/fixtures/partition.mission",
            "--emit",
            "product",
            "--agent",
            "ag1",
        ])
        .assert()
        .success();
    assert!(stdout(&text).starts_with(&format!("product ag1: {} states", states.len())));
}

#[test]
fn compile_emits_the_wts_of_the_case_study() {
    let a = missionc()
        .args([
            "compile",
            "tests/fixtures/partition.mission",
            "--emit",
            "wts",
        ])
        .assert()
        .success();
    insta::assert_snapshot!("case_study_wts", stdout(&a));
    let j = missionc()
        .args([
            "compile",
            "tests/fixtures/partition.mission",
            "--emit",
            "wts",
            "--format",
            "json",
        ])
        .assert()
        .success();
    let v: serde_json::Value = serde_json::from_str(&stdout(&j)).unwrap();
    assert_eq!(v["dimension"], 2);
    let states = v["states"].as_array().unwrap();
    assert_eq!(states.len(), 16);
    let r2 = states.iter().find(|s| s["name"] == "r2").unwrap();
    assert_eq!(r2["labels"], serde_json::json!(["r2", "e"]));
    assert_eq!(r2["box"]["min"], serde_json::json!([0.5, 0.0]));
    let ts = v["transitions"].as_array().unwrap();
    assert_eq!(ts.len(), 48, "24 shared facets, both ways");
    assert!(ts
        .iter()
        .all(|t| t["source"] == "auto" && t["duration"].as_f64().unwrap() > 0.0));
}

#[test]
fn learn_on_the_case_study_steered_through_yellow() {
    // §VIII: the human steers agent 1 into the yellow region r5 instead of r3.
    let a = missionc()
        .args([
            "learn",
            "tests/fixtures/partition.mission",
            "--agent",
            "ag1",
            "--followed",
            "r1,r5",
            "--format",
            "json",
        ])
        .assert()
        .success();
    let v: serde_json::Value = serde_json::from_str(&stdout(&a)).unwrap();
    assert_eq!(v["agent"], "ag1");
    assert_eq!(v["learner"], "exact");
    assert_eq!(v["previous_h"], 0.5);
    assert_eq!(v["h"], 1.0);
    assert_eq!(v["consistent"], true);
    assert!(
        v["searches"].as_u64().unwrap() <= 2 * v["envelope"].as_array().unwrap().len() as u64 + 1
    );
    assert_eq!(v["followed"][1]["region"], "r5");
    let run = v["plan"]["run"].as_array().unwrap();
    assert_eq!(run[0]["region"], "r1");
    assert_eq!(
        run[1]["region"], "r5",
        "the new plan starts with the followed run"
    );
    let grid = missionc()
        .args([
            "learn",
            "tests/fixtures/partition.mission",
            "--agent",
            "ag1",
            "--followed",
            "r1,r5",
            "--learner",
            "grid",
        ])
        .assert()
        .success();
    assert!(
        stdout(&grid).contains("h = 1 (was 0.5)"),
        "{}",
        stdout(&grid)
    );
    // Usage errors: a name that is not a region, a run that is not a run.
    missionc()
        .args([
            "learn",
            "tests/fixtures/partition.mission",
            "--agent",
            "ag1",
            "--followed",
            "r1,zz",
        ])
        .assert()
        .code(2);
    missionc()
        .args([
            "learn",
            "tests/fixtures/partition.mission",
            "--agent",
            "ag1",
            "--followed",
            "r1,r16",
        ])
        .assert()
        .code(2);
    missionc()
        .args([
            "learn",
            "tests/fixtures/partition.mission",
            "--agent",
            "ag1",
            "--followed",
            "r3",
        ])
        .assert()
        .code(2);
}

#[test]
fn simulate_the_case_study() {
    let a = missionc()
        .args(["simulate", "tests/fixtures/partition.mission"])
        .assert()
        .success();
    insta::assert_snapshot!("case_study_simulate", stdout(&a));
    let dir = tempdir();
    let out = dir.join("trace.json");
    missionc()
        .args([
            "simulate",
            "tests/fixtures/partition.mission",
            "--out",
            out.to_str().unwrap(),
        ])
        .assert()
        .success();
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
    assert_eq!(v["mission"], "case_study");
    assert_eq!(v["dt"], 0.001);
    let ag1 = &v["agents"][0];
    for key in ["samples", "events", "visited"] {
        assert!(ag1[key].as_array().is_some_and(|a| !a.is_empty()), "{key}");
    }
    for key in ["initial_plan", "final_plan", "real"] {
        assert!(ag1[key]["dh"].is_number(), "{key}");
    }
    assert_eq!(ag1["visited"][0]["region"], "r1");
    assert_eq!(ag1["visited"][1]["region"], "r5");
    assert!(ag1["events"]
        .as_array()
        .unwrap()
        .iter()
        .any(|e| e["kind"] == "h_update" && e["h"] == 1.0));
    // Every sample time is a multiple of dt.
    for s in ag1["samples"].as_array().unwrap() {
        let k = s["t"].as_f64().unwrap() / 0.001;
        assert!((k - k.round()).abs() < 1e-6);
    }
}

#[test]
fn simulate_plots_an_svg_figure() {
    let dir = tempdir();
    let fig = dir.join("fig.svg");
    missionc()
        .args([
            "simulate",
            "tests/fixtures/partition.mission",
            "--plot",
            fig.to_str().unwrap(),
        ])
        .assert()
        .success();
    let svg = std::fs::read_to_string(&fig).unwrap();
    assert!(svg.starts_with("<svg") || svg.contains("<svg"));
    for r in ["r13", "r5", "r16"] {
        assert!(svg.lines().any(|l| l.trim() == r), "{r} is labelled");
    }
    // Dashed plans are drawn as many short segments, beside the trajectories.
    assert!(
        svg.matches("<polyline").count() > 20,
        "plans and trajectories"
    );
}

#[test]
fn verify_proves_the_case_study_with_the_shield() {
    // With the runtime's shield every check of agent 1 is proved, and the
    // search of the runtime's runs finds no breaking input.
    let a = missionc()
        .args([
            "verify",
            "examples/case_study.mission",
            "--agent",
            "ag1",
            "--with-shield",
            "--format",
            "json",
        ])
        .assert()
        .code(0);
    let v: serde_json::Value = serde_json::from_str(&stdout(&a)).unwrap();
    assert_eq!(v["exit"], 0);
    assert_eq!(v["model"], "kappa_and_shield");
    let agents = v["agents"].as_array().unwrap();
    assert_eq!(agents.len(), 1);
    for ag in agents {
        assert!(ag["search_runs"].as_u64().unwrap() > 0, "{ag}");
        let checks = ag["checks"].as_array().unwrap();
        assert!(checks.len() >= 3);
        for c in checks {
            assert_eq!(c["status"], "proved", "{c}");
            assert!(c["millis"].is_u64());
            let kind = c["check"].as_str().unwrap();
            assert!(["kappa_safety", "corridor", "plan_certificate"].contains(&kind));
            if kind != "plan_certificate" {
                assert!(c["transition"].as_str().unwrap().contains("->"));
            }
        }
    }
    // κ alone (the default): the human cancels the controller and the
    // unstable plant drifts out of the workspace; the witness replays.
    let dir = tempdir();
    let a = missionc()
        .args([
            "verify",
            "examples/case_study.mission",
            "--agent",
            "ag1",
            "--witness-out",
        ])
        .arg(&dir)
        .assert()
        .code(3);
    let out = stdout(&a);
    assert!(out.contains("human_run"), "{out}");
    assert!(out.contains("leaves every region"), "{out}");
    assert!(stderr(&a).contains("M0605"), "{}", stderr(&a));
    let script = dir.join("ag1-1.csv");
    let a = missionc()
        .args([
            "simulate",
            "examples/case_study.mission",
            "--no-shield",
            "--script",
        ])
        .arg(format!("ag1={}", script.display()))
        .assert()
        .code(1);
    assert!(
        stdout(&a).contains("HARD PART BROKEN (left_regions)"),
        "{}",
        stdout(&a)
    );
    assert!(stderr(&a).contains("left every region"), "{}", stderr(&a));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn verify_reports_a_reachable_counterexample_with_a_margin() {
    let a = missionc()
        .args([
            "verify",
            "examples/unsafe_margin.mission",
            "--format",
            "json",
        ])
        .assert()
        .code(3);
    let v: serde_json::Value = serde_json::from_str(&stdout(&a)).unwrap();
    let checks = v["agents"][0]["checks"].as_array().unwrap();
    let cex: Vec<&serde_json::Value> = checks
        .iter()
        .filter(|c| c["status"] == "counterexample")
        .collect();
    assert!(!cex.is_empty());
    // Every counterexample is one the runtime's own loop replays.
    for c in &cex {
        assert!(c["counterexample"]["runtime"].is_object(), "{c}");
    }
    let walls: Vec<&&serde_json::Value> = cex
        .iter()
        .filter(|c| {
            c["check"] == "kappa_safety"
                && c["counterexample"]["enters"]
                    .as_str()
                    .is_some_and(|e| e.starts_with("wall"))
        })
        .collect();
    assert!(!walls.is_empty(), "{cex:?}");
    for c in walls {
        let w = &c["counterexample"];
        assert_eq!(w["reachable"], true);
        assert_eq!(w["runtime"]["kind"], "entered");
        assert_eq!(w["x"].as_array().unwrap().len(), 2);
        assert_eq!(w["u_h"].as_array().unwrap().len(), 2);
        assert!(w["safe_margin"].as_f64().unwrap() > 0.01);
    }
    // The diagnostic points at the kappa block and the region, with the margin.
    let err = stderr(&a);
    assert!(err.contains("M0601"), "{err}");
    assert!(
        err.contains("kappa { margin = 0.01; epsilon = 0.01; }"),
        "{err}"
    );
    assert!(err.contains("z3 proves this step safe"), "{err}");
    let a = missionc()
        .args([
            "--message-format",
            "json",
            "verify",
            "examples/unsafe_margin.mission",
        ])
        .assert()
        .code(3);
    let first = stderr(&a);
    let d: serde_json::Value = serde_json::from_str(first.lines().next().unwrap()).unwrap();
    assert_eq!(d["code"], "M0601");
    let text = std::fs::read_to_string(root().join("examples/unsafe_margin.mission")).unwrap();
    let off = d["span"]["offset"].as_u64().unwrap() as usize;
    assert!(text[off..].starts_with("kappa"), "{}", &text[off..off + 20]);
    assert!(d["help"].as_str().unwrap().contains("margin = "));
}

#[test]
fn verify_strict_fails_on_an_inconclusive_check_and_flags_are_checked() {
    // At the human's period, one of agent 1's induction steps is not reachable.
    let args = [
        "verify",
        "tests/fixtures/partition.mission",
        "--agent",
        "ag1",
        "--dt",
        "0.015",
        "--format",
        "json",
    ];
    let a = missionc().args(args).assert().code(3);
    let v: serde_json::Value = serde_json::from_str(&stdout(&a)).unwrap();
    let unknown: Vec<&serde_json::Value> = v["agents"][0]["checks"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|c| c["status"] == "unknown")
        .collect();
    assert!(!unknown.is_empty());
    // Not reachable within the bound, not decided, or not replayable by
    // the runtime (its sample period is not the simulation's): never a
    // counterexample without the runtime's replay.
    for u in &unknown {
        let why = u["reason"].as_str().unwrap();
        assert!(
            why.contains("not reachable")
                || why.contains("not decided")
                || why.contains("gave up")
                || why.contains("not on the plan")
                || why.contains("not the simulation's dt"),
            "{why}"
        );
        assert!(u["counterexample"]["runtime"].is_null(), "{u}");
    }
    // The counterexample is the runtime's own run (its dt is the mission's).
    let runs: Vec<&serde_json::Value> = v["agents"][0]["checks"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|c| c["status"] == "counterexample")
        .collect();
    assert!(runs.iter().all(|c| c["check"] == "human_run"), "{runs:?}");
    assert_eq!(v["exit"], 3);
    // Without the search, every check is proved or inconclusive: exit 4,
    // with --strict or without.
    let bounded = [
        "verify",
        "tests/fixtures/partition.mission",
        "--agent",
        "ag1",
        "--dt",
        "0.015",
        "--bmc-steps",
        "1",
        "--no-search",
    ];
    let a = missionc().args(bounded).assert().code(4);
    let out = stdout(&a);
    assert!(out.contains(" 0 counterexamples, "), "{out}");
    assert!(stderr(&a).contains("M0602"), "{}", stderr(&a));
    missionc().args(bounded).arg("--strict").assert().code(4);
    // The tour's human (the plant's u_max: no human block) outpushes the
    // controller at the workspace's edge: the runtime leaves every region.
    let a = missionc()
        .args(["verify", "examples/tour.mission", "--format", "json"])
        .assert()
        .code(3);
    let v: serde_json::Value = serde_json::from_str(&stdout(&a)).unwrap();
    let run = v["agents"][0]["checks"]
        .as_array()
        .unwrap()
        .iter()
        .find(|c| c["check"] == "human_run")
        .unwrap()
        .clone();
    assert_eq!(run["counterexample"]["runtime"]["kind"], "left_regions");
    missionc()
        .args(["verify", "tests/fixtures/partition.mission", "--dt", "-1"])
        .assert()
        .code(2);
    missionc()
        .args([
            "verify",
            "tests/fixtures/partition.mission",
            "--agent",
            "nobody",
        ])
        .assert()
        .code(2);
    missionc()
        .args(["verify", "examples/errors/M0203.mission"])
        .assert()
        .code(1);
}

#[test]
fn verify_writes_the_smtlib_it_poses() {
    let dir = tempdir();
    missionc()
        .args([
            "verify",
            "examples/unsafe_margin.mission",
            "--no-search",
            "--smt-dir",
        ])
        .arg(&dir)
        .assert()
        .code(3);
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    files.sort();
    assert!(files.len() >= 3, "{files:?}");
    let first = std::fs::read_to_string(&files[0]).unwrap();
    assert!(first.contains("(set-logic QF_LRA)") && first.contains("(check-sat)"));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn simulate_exits_1_when_an_agent_does_not_finish() {
    // Five regions to go and a horizon of 1: the run ends with the task
    // pending, says so, and still writes the trace, whose real dc charges
    // the pending deadline up to the end.
    let dir = tempdir();
    let file = dir.join("short.mission");
    std::fs::write(
        &file,
        "grid g = box [0, 0] .. [6, 1] divide [6, 1];\n\
         dynamics p { A = [[0, 0], [0, 0]]; B = [[1, 0], [0, 1]]; u_max = 100; gain = 2; }\n\
         agent a { dynamics p; start g_1_1; soft: F[0, 0.5] g_6_1; }\n\
         simulation { dt = 0.01; horizon = 1; }\n",
    )
    .unwrap();
    let trace = dir.join("trace.json");
    let a = missionc()
        .args([
            "simulate",
            file.to_str().unwrap(),
            "--out",
            trace.to_str().unwrap(),
        ])
        .assert()
        .code(1);
    assert!(
        stderr(&a).contains("agent `a` did not complete its task by the end of the run"),
        "{}",
        stderr(&a)
    );
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&trace).unwrap()).unwrap();
    let end = v["end"].as_f64().unwrap();
    assert!((end - 1.01).abs() < 1e-9, "{end}");
    let dc = v["agents"][0]["real"]["dc"].as_f64().unwrap();
    assert!((dc - (end - 0.5)).abs() < 1e-6, "{dc}");
}

#[test]
fn simulate_names_the_deadlock_when_agents_cannot_pass() {
    // Two agents swapping the ends of a corridor with no room to pass: the
    // run ends with both not done, each diagnostic names the deadlock, the
    // trace has one wait event per stretch and says why.
    let dir = tempdir();
    let file = dir.join("corridor.mission");
    std::fs::write(
        &file,
        "grid g = box [0, 0] .. [5, 1] divide [5, 1];\n\
         dynamics p { A = [[0, 0], [0, 0]]; B = [[1, 0], [0, 1]]; u_max = 10; gain = 5; }\n\
         agent a { dynamics p; start g_1_1; soft: F g_5_1; }\n\
         agent b { dynamics p; start g_5_1; soft: F g_1_1; }\n\
         simulation { dt = 0.01; horizon = 5; wait_step = 0.1; wait_max = 0.5; }\n",
    )
    .unwrap();
    let trace = dir.join("trace.json");
    let a = missionc()
        .args([
            "simulate",
            file.to_str().unwrap(),
            "--out",
            trace.to_str().unwrap(),
        ])
        .assert()
        .code(1);
    let err = stderr(&a);
    for name in ["a", "b"] {
        assert!(
            err.contains(&format!("error: agent `{name}` did not complete its task"))
                && err.contains("deadlocked with `a`, `b`"),
            "{err}"
        );
    }
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&trace).unwrap()).unwrap();
    for ag in v["agents"].as_array().unwrap() {
        assert_eq!(ag["done"], false);
        assert!(ag["why"].as_str().unwrap().contains("no joint schedule"));
        let waits: Vec<&serde_json::Value> = ag["events"]
            .as_array()
            .unwrap()
            .iter()
            .filter(|e| e["kind"] == "wait")
            .collect();
        assert_eq!(waits.len(), 1, "one wait stretch: {waits:?}");
        assert!(waits[0]["until"].as_f64().unwrap() > 4.9);
    }
}

#[test]
fn simulate_never_writes_over_its_input_and_refuses_special_scripts() {
    let dir = tempdir();
    let file = dir.join("m.mission");
    let text = "region a = box [0, 0] .. [1, 1];\nregion b = box [1, 0] .. [2, 1];\n\
                dynamics p { A = [[0, 0], [0, 0]]; B = [[1, 0], [0, 1]]; u_max = 10; gain = 5; }\n\
                agent r { dynamics p; start a; soft: F b; }\n\
                simulation { dt = 0.01; horizon = 3; }\n";
    std::fs::write(&file, text).unwrap();
    let f = file.to_str().unwrap();
    missionc()
        .args(["simulate", f, "--out", f])
        .assert()
        .code(2);
    missionc()
        .args(["simulate", f, "--plot", f])
        .assert()
        .code(2);
    let same = dir.join("x.json");
    let s = same.to_str().unwrap();
    missionc()
        .args(["simulate", f, "--out", s, "--plot", s])
        .assert()
        .code(2);
    assert_eq!(std::fs::read_to_string(&file).unwrap(), text);
    assert!(!same.exists());
    // An operator script that is a device, not a file.
    let scripted = dir.join("s.mission");
    std::fs::write(
        &scripted,
        format!("{text}operator r {{ script \"/dev/zero\"; }}\n"),
    )
    .unwrap();
    // Outside the mission's directory, it is not even looked at...
    let a = missionc()
        .args(["simulate", scripted.to_str().unwrap()])
        .assert()
        .code(1);
    assert!(stderr(&a).contains("M0318"), "{}", stderr(&a));
    // ...and inside a root that holds it, refused as a device.
    let a = missionc()
        .args(["--root", "/", "simulate", scripted.to_str().unwrap()])
        .assert()
        .code(1);
    assert!(stderr(&a).contains("not a regular file"), "{}", stderr(&a));
}

#[test]
fn hostile_inputs_get_diagnostics_not_wrong_answers() {
    let dir = tempdir();
    // A seed of u64::MAX is read as written, not through f64.
    let seed = dir.join("seed.mission");
    std::fs::write(
        &seed,
        "mission s;\nregion a = box [0, 0] .. [1, 1];\nregion b = box [1, 0] .. [2, 1];\nlabel g = b;\n\
         dynamics p { A = [[0, 0], [0, 0]]; B = [[1, 0], [0, 1]]; u_max = 5.0; gain = 1.0; }\n\
         agent r { dynamics p; start a; hard: F g; soft: F <= 5 g; }\n\
         simulation { horizon = 1.0; seed = 18446744073709551615; }\n",
    )
    .unwrap();
    missionc()
        .args(["check", seed.to_str().unwrap()])
        .assert()
        .code(0);
    // One past it is not a seed.
    let text = std::fs::read_to_string(&seed).unwrap();
    std::fs::write(
        &seed,
        text.replace("18446744073709551615", "18446744073709551616"),
    )
    .unwrap();
    let a = missionc()
        .args(["check", seed.to_str().unwrap()])
        .assert()
        .code(1);
    assert!(stderr(&a).contains("seed"), "{}", stderr(&a));
    // Grid cells too thin for floating point are refused (M0302), quickly.
    let thin = dir.join("thin.mission");
    std::fs::write(
        &thin,
        "mission d;\ngrid c = box [0] .. [1e-323] divide [3];\n",
    )
    .unwrap();
    let a = missionc()
        .args(["check", thin.to_str().unwrap()])
        .timeout(std::time::Duration::from_secs(10))
        .assert()
        .code(1);
    assert!(stderr(&a).contains("M0302"), "{}", stderr(&a));
    // A full standard output is an error (exit 2), not a silent success.
    if std::path::Path::new("/dev/full").exists() {
        let full = std::fs::OpenOptions::new()
            .write(true)
            .open("/dev/full")
            .unwrap();
        let status = std::process::Command::new(assert_cmd::cargo::cargo_bin("missionc"))
            .args(["plan", "examples/tour.mission"])
            .current_dir(env!("CARGO_MANIFEST_DIR"))
            .stdout(full)
            .stderr(std::process::Stdio::null())
            .status()
            .unwrap();
        assert_eq!(status.code(), Some(2));
    }
    // Two agents' products in JSON are one document.
    let a = missionc()
        .args([
            "compile",
            "examples/case_study.mission",
            "--emit",
            "product",
            "--format",
            "json",
        ])
        .assert()
        .code(0);
    let v: serde_json::Value = serde_json::from_str(&stdout(&a)).unwrap();
    assert_eq!(v["agents"].as_array().map(Vec::len), Some(2));
}

#[test]
fn the_language_server_refuses_an_oversized_frame_without_allocating() {
    for header in [
        "Content-Length: 18446744073709551615\r\n\r\n",
        "Content-Length: 4294967296\r\n\r\n",
    ] {
        let a = missionc()
            .args(["lsp"])
            .write_stdin(header)
            .timeout(std::time::Duration::from_secs(10))
            .assert()
            .code(1);
        let err = stderr(&a);
        assert!(err.contains("over the limit"), "{err}");
        assert!(!err.contains("panicked"), "{err}");
    }
}

#[test]
fn command_errors_are_json_diagnostics_in_json_mode() {
    let a = missionc()
        .args(["--message-format", "json", "simulate", "no/such.mission"])
        .assert()
        .code(2);
    let line = stderr(&a);
    let v: serde_json::Value = serde_json::from_str(line.lines().next().unwrap()).unwrap();
    assert_eq!(v["code"], "M0701");
    assert!(v["rendered"].as_str().unwrap().starts_with("error: "));
    assert_eq!(v["severity"], "error");
    assert!(v["message"].as_str().unwrap().contains("no/such.mission"));
}

#[test]
fn usage_errors_in_json_mode_are_json_records() {
    for args in [
        vec![
            "--message-format",
            "json",
            "plan",
            "examples/tour.mission",
            "--format",
            "yaml",
        ],
        vec![
            "--message-format=json",
            "plan",
            "examples/tour.mission",
            "--h",
            "abc",
        ],
        vec![
            "--message-format",
            "json",
            "simulate",
            "--no-such-flag",
            "examples/tour.mission",
        ],
        vec!["--message-format", "json", "no-such-command"],
    ] {
        let o = missionc().args(&args).output().unwrap();
        assert_eq!(o.status.code(), Some(2), "{args:?}");
        let err = String::from_utf8(o.stderr).unwrap();
        let lines: Vec<serde_json::Value> = err
            .lines()
            .map(|l| serde_json::from_str(l).unwrap_or_else(|e| panic!("{args:?}: {l}: {e}")))
            .collect();
        assert_eq!(lines.len(), 2, "{err}");
        assert_eq!(lines[0]["code"], "M0701");
        assert!(!lines[0]["message"].as_str().unwrap().is_empty());
        assert_eq!(lines[1]["summary"]["exit_code"], 2);
    }
    // Without JSON mode, the parser's own text.
    let o = missionc()
        .args(["plan", "examples/tour.mission", "--format", "yaml"])
        .output()
        .unwrap();
    assert!(String::from_utf8_lossy(&o.stderr).starts_with("error: invalid value"));
}

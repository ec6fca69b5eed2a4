//! Nested formulas at the command line (SEMANTICS.md §12): `check` and
//! `plan` take them, `simulate` runs them, `learn` learns on them and
//! `verify` checks what it can, `--emit tahd` lists their obligations,
//! `--emit product` gives each state its obligations (the UPPAAL export,
//! `interop.rs`, writes them as a network), and limits answer with M0524.

use super::{missionc, stderr, stdout};

fn json_lines(s: &str) -> Vec<serde_json::Value> {
    s.lines()
        .filter_map(|l| serde_json::from_str(l).ok())
        .collect()
}

#[test]
fn an_ordered_delivery_is_planned_and_charged_against_its_own_activation() {
    let a = missionc()
        .args(["plan", "examples/delivery.mission", "--format", "json"])
        .assert()
        .success();
    let v: serde_json::Value = serde_json::from_str(&stdout(&a)).unwrap();
    let plan = &v["agents"][0];
    let steps = plan["run"].as_array().unwrap();
    let at = |name: &str| {
        steps
            .iter()
            .find(|s| s["region"] == name)
            .and_then(|s| s["time"].as_f64())
            .unwrap()
    };
    let (depot, office) = (at("depot"), at("office"));
    // Hard: depot within 3, office within 2 of it; no pit.
    assert!(depot <= 3.0 && office - depot <= 2.0 + 1e-9);
    assert!(steps.iter().all(|s| s["region"] != "pit"));
    // Soft F[0,1] (depot && F[0,1] office): the outer deadline is met, the
    // inner one is due a second after the pick-up.
    let late = (depot - 1.0).max(0.0) + (office - (depot + 1.0)).max(0.0);
    assert!((plan["dc"].as_f64().unwrap() - late).abs() < 1e-9, "{v}");
}

#[test]
fn a_nested_mission_runs_and_learns() {
    // simulate: done, the trace's entries meet the response.
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("trace.json");
    let a = missionc()
        .args(["simulate", "examples/response.mission", "--out"])
        .arg(&out)
        .assert()
        .success();
    assert!(stdout(&a).contains("task done"), "{}", stdout(&a));
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
    let agent = &v["agents"][0];
    assert_eq!(agent["done"], true);
    let visited: Vec<(String, f64)> = agent["visited"]
        .as_array()
        .unwrap()
        .iter()
        .map(|e| {
            (
                e["region"].as_str().unwrap().to_string(),
                e["enter"].as_f64().unwrap(),
            )
        })
        .collect();
    let charger = |r: &str| r == "dock" || r == "bay";
    for (r, t) in &visited {
        if r == "hall" {
            assert!(
                visited
                    .iter()
                    .any(|(c, u)| charger(c) && u >= t && u - t <= 2.0 + 1e-9),
                "{visited:?}"
            );
        }
    }
    // learn: the plan goes on from the followed run and answers its hall
    // entry within 2 s.
    let a = missionc()
        .args([
            "learn",
            "examples/response.mission",
            "--agent",
            "keeper",
            "--followed",
            "dock,hall",
            "--format",
            "json",
        ])
        .assert()
        .success();
    let v: serde_json::Value = serde_json::from_str(&stdout(&a)).unwrap();
    let run = v["plan"]["run"].as_array().unwrap();
    assert_eq!(run[1]["region"], "hall");
    let hall = run[1]["time"].as_f64().unwrap();
    assert!(
        run[2..]
            .iter()
            .any(|s| charger(s["region"].as_str().unwrap())
                && s["time"].as_f64().unwrap() - hall <= 2.0 + 1e-9),
        "{v}"
    );
}

#[test]
fn the_tahd_lists_the_obligations_of_nested_conjuncts() {
    // The TAhd's text lists the nested conjuncts' obligations after it:
    // each node with its clock and how a proposition counts.
    let a = missionc()
        .args(["compile", "examples/response.mission", "--emit", "tahd"])
        .assert()
        .success();
    let text = stdout(&a);
    let obligations = text.split("obligations keeper").nth(1).unwrap_or_default();
    assert!(
        obligations.contains("hard G (!hall || F[0, 2] charger)"),
        "{text}"
    );
    let line = |needle: &str| {
        obligations
            .lines()
            .find(|l| l.contains(needle) && !l.contains("||"))
            .unwrap_or_default()
            .to_string()
    };
    // Under the G the F is activated again and again: a clock, the oldest
    // instance kept; `!hall` only settles the `||`; `charger` must hold.
    assert!(line("hard F[0, 2] charger").contains("clock; one instance: the oldest"));
    assert!(line("hard !hall").contains("taken where it holds"));
    assert!(line("soft charger").contains("must hold"));
    // DOT: the obligations as a cluster of the TAhd's graph, one node each
    // with its reading, an edge to each operand; graphviz reads it.
    let a = missionc()
        .args([
            "compile",
            "examples/response.mission",
            "--emit",
            "tahd",
            "--format",
            "dot",
        ])
        .assert()
        .success();
    let dot = stdout(&a);
    assert!(dot.contains("subgraph cluster_obligations"), "{dot}");
    let nodes = dot
        .lines()
        .filter(|l| l.trim_start().starts_with('o') && l.contains("[label=") && !l.contains("->"))
        .count();
    assert_eq!(
        nodes,
        obligations.lines().filter(|l| l.contains("[o")).count(),
        "{dot}"
    );
    assert!(
        dot.contains("o2 hard F[0, 2] charger\\nclock; one instance: the oldest"),
        "{dot}"
    );
    let svg = std::process::Command::new("dot")
        .arg("-Tsvg")
        .stdin(std::process::Stdio::piped())
        .stdout(std::process::Stdio::piped())
        .spawn()
        .and_then(|mut c| {
            use std::io::Write;
            c.stdin.take().unwrap().write_all(dot.as_bytes())?;
            c.wait_with_output()
        });
    if let Ok(out) = svg {
        assert!(out.status.success(), "graphviz refused the DOT");
    }
    // `check`, `plan` and `--emit mitl` take it.
    missionc()
        .args(["check", "examples/response.mission"])
        .assert()
        .success();
    let a = missionc()
        .args([
            "compile",
            "examples/response.mission",
            "--emit",
            "mitl",
            "--format",
            "json",
        ])
        .assert()
        .success();
    let v: serde_json::Value = serde_json::from_str(&stdout(&a)).unwrap();
    let nested = v["agents"][0]["nested"].as_array().unwrap();
    assert_eq!(nested.len(), 2);
    assert_eq!(nested[1]["part"], "soft");
    assert_eq!(nested[1]["class"], "nested");
}

fn mission(spec: &str) -> String {
    format!(
        "region s = box [0, 0] .. [1, 1];\n\
         region a = box [1, 0] .. [2, 1] label p;\n\
         region b = box [2, 0] .. [3, 1] label q;\n\
         region c = box [3, 0] .. [4, 1];\n\
         adjacency auto;\n\
         dynamics d {{ A = [[0, 0], [0, 0]]; B = [[1, 0], [0, 1]]; u_max = 20; gain = 4; }}\n\
         agent x {{ dynamics d; start s; {spec} }}\n"
    )
}

fn plan_diagnostics(spec: &str) -> Vec<serde_json::Value> {
    let a = missionc()
        .args(["--message-format", "json", "plan", "-"])
        .write_stdin(mission(spec))
        .assert()
        .code(1);
    json_lines(&stderr(&a))
}

fn plan_codes(spec: &str) -> Vec<String> {
    plan_diagnostics(spec)
        .iter()
        .filter_map(|d| d["code"].as_str().map(String::from))
        .collect()
}

#[test]
fn a_patrol_no_finite_run_meets_is_planned_as_a_lasso() {
    // Every entry opens an obligation the last entry cannot discharge: no
    // finite plan (decided, the states are finite), so a lasso.
    let lasso = |spec: &str| {
        let a = missionc()
            .args(["plan", "-", "--format", "json"])
            .write_stdin(mission(spec))
            .assert()
            .success();
        let v: serde_json::Value = serde_json::from_str(&stdout(&a)).unwrap();
        v["agents"][0].clone()
    };
    let p = lasso(
        "soft: G (F (p && F q) || F (q && F p) || F (c && F s) || F (s && F c) || F (p && G[0, 3] !q));",
    );
    assert!(p["cycle"].as_array().is_some_and(|c| !c.is_empty()), "{p}");
    // A patrol between two places: the cycle visits both, and on the
    // infinite run every entry sees each within 5 s.
    let p = lasso("hard: G F[0, 5] p && G F[0, 5] q;");
    let entries = |key: &str| -> Vec<(String, f64)> {
        p[key]
            .as_array()
            .unwrap()
            .iter()
            .map(|s| {
                (
                    s["region"].as_str().unwrap().to_string(),
                    s["time"].as_f64().unwrap(),
                )
            })
            .collect()
    };
    let (prefix, cycle) = (entries("run"), entries("cycle"));
    let period = p["period"].as_f64().unwrap();
    assert_eq!(cycle.last().unwrap().0, prefix.last().unwrap().0);
    assert!((cycle.last().unwrap().1 - prefix.last().unwrap().1 - period).abs() < 1e-9);
    let mut run = prefix.clone();
    for k in 0..4 {
        run.extend(
            cycle
                .iter()
                .map(|(r, t)| (r.clone(), t + k as f64 * period)),
        );
    }
    let horizon = run.last().unwrap().1 - 5.0;
    for (i, (_, t)) in run.iter().enumerate().filter(|(_, e)| e.1 <= horizon) {
        for x in ["a", "b"] {
            assert!(
                run[i..].iter().any(|(r, u)| r == x && u - t <= 5.0 + 1e-9),
                "no `{x}` within 5 s of {t}: {run:?}"
            );
        }
    }
    // CSV: the cycle's rows after the prefix's; waypoints: a `cycle:` list.
    let out = |format: &str| {
        let a = missionc()
            .args(["plan", "-", "--format", format])
            .write_stdin(mission("hard: G F[0, 5] p && G F[0, 5] q;"))
            .assert()
            .success();
        stdout(&a)
    };
    let csv = out("csv");
    assert_eq!(csv.lines().count(), 1 + prefix.len() + cycle.len(), "{csv}");
    let yaml = out("waypoints");
    let cycle_at = yaml.find("    cycle:\n").unwrap();
    assert_eq!(yaml[..cycle_at].matches("- region:").count(), prefix.len());
    assert_eq!(yaml[cycle_at..].matches("- region:").count(), cycle.len());
    // Places too far apart for any cycle: M0520, the help naming lassos.
    let diags = plan_diagnostics("hard: G F[0, 0.5] p && G F[0, 0.5] q;");
    let d = diags.iter().find(|d| d["code"] == "M0520");
    assert!(
        d.is_some_and(|d| d["help"].as_str().is_some_and(|h| h.contains("lasso"))),
        "{diags:?}"
    );
}

#[test]
fn too_many_clocks_of_one_subformula_is_a_named_limit() {
    // F[1, 20] p under a G: one instance per entry inside 20 s, kept apart.
    let codes = plan_codes("hard: F[0, 30] c && G (s || F[1, 20] p);");
    assert!(codes.contains(&"M0524".to_string()), "{codes:?}");
}

#[test]
fn the_regions_decide_a_nested_part_only_where_they_do() {
    // The examples' nested parts are neither: no warning.
    for f in ["delivery", "response", "patrol"] {
        let a = missionc()
            .args(["--message-format", "json", "check"])
            .arg(format!("examples/{f}.mission"))
            .assert()
            .success();
        let warned: Vec<_> = json_lines(&stderr(&a))
            .into_iter()
            .filter(|d| d["severity"] == "warning")
            .collect();
        assert!(warned.is_empty(), "{f}: {warned:?}");
    }
    let codes = |spec: &str| -> Vec<String> {
        let a = missionc()
            .args(["--message-format", "json", "check", "-"])
            .write_stdin(mission(spec))
            .assert();
        json_lines(&stderr(&a))
            .iter()
            .filter_map(|d| d["code"].as_str().map(String::from))
            .collect()
    };
    // A region named as a target is one region; `a && b` is no region.
    assert!(codes("soft: F (c && F a);").iter().all(|c| c != "M0406"));
    assert!(codes("soft: F (c && F (a && b));").contains(&"M0406".to_string()));
    assert!(codes("soft: F (c && F (p && q));").contains(&"M0406".to_string()));
    // `!c || p` fails only in c; `s || a || b || c` holds everywhere.
    assert!(codes("soft: F (a && G (!c || p));")
        .iter()
        .all(|c| c != "M0407"));
    assert!(codes("soft: F (a && G (s || a || b || c));").contains(&"M0407".to_string()));
    // A bounded window is never "always": it still needs an entry past it.
    assert!(codes("soft: F (a && G[0, 1] (s || a || b || c));")
        .iter()
        .all(|c| c != "M0407"));
}

#[test]
fn the_product_of_a_nested_mission_gives_each_state_its_obligations() {
    let a = missionc()
        .args([
            "compile",
            "examples/delivery.mission",
            "--emit",
            "product",
            "--format",
            "json",
        ])
        .assert()
        .success();
    let v: serde_json::Value = serde_json::from_str(&stdout(&a)).unwrap();
    let states = v["states"].as_array().unwrap();
    let pending = |s: &serde_json::Value| s["obligations"]["pending"].as_array().unwrap().len();
    // At the start both eventualities (hard and soft) are pending; a run
    // may end only where none is, first in the office.
    let start = &states[v["start"].as_u64().unwrap() as usize];
    assert_eq!(start["region"], "home");
    assert_eq!(pending(start), 2, "{start}");
    let accepting: Vec<&serde_json::Value> =
        states.iter().filter(|s| s["accepting"] == true).collect();
    assert!(!accepting.is_empty());
    let first = accepting
        .iter()
        .min_by(|a, b| {
            a["earliest"]
                .as_f64()
                .unwrap()
                .total_cmp(&b["earliest"].as_f64().unwrap())
        })
        .unwrap();
    assert_eq!(first["region"], "office", "{first}");
    for s in &accepting {
        assert_eq!(pending(s), 0, "{s}");
        assert_eq!(s["q_t"], false);
    }
    // The pit is never entered (the hard `G !pit`), and a state whose hard
    // delivery can no longer be made in time is in Q_T.
    assert!(states.iter().all(|s| s["region"] != "pit"));
    assert!(states.iter().any(|s| s["q_t"] == true));
    // Text: each state's obligations after its flags.
    let a = missionc()
        .args(["compile", "examples/delivery.mission", "--emit", "product"])
        .assert()
        .success();
    let text = stdout(&a);
    assert!(
        text.contains("(each with the obligations of the nested conjuncts"),
        "{text}"
    );
    assert!(
        text.lines()
            .any(|l| l.contains("accepting [nothing pending]")),
        "{text}"
    );
}

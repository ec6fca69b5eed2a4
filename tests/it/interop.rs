#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic, missing_docs)]
//! Plans out for other tools: `plan --format csv` and `--format waypoints`
//! carry what `plan --format json` says, with the region centres taken from
//! the boxes of `compile --emit wts --format json`.

use assert_cmd::Command;
use serde_json::Value;
use std::collections::HashMap;

fn run(args: &[&str]) -> String {
    let o = Command::cargo_bin("missionc")
        .unwrap()
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .args(args)
        .output()
        .unwrap();
    assert_eq!(
        o.status.code(),
        Some(0),
        "{args:?}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    String::from_utf8(o.stdout).unwrap()
}

const FILE: &str = "examples/case_study.mission";

/// Each region's box centre, from the WTS export.
fn centres() -> HashMap<String, Vec<f64>> {
    let wts: Value = serde_json::from_str(&run(&[
        "compile", FILE, "--emit", "wts", "--format", "json",
    ]))
    .unwrap();
    wts["states"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| {
            let lo = s["box"]["min"].as_array().unwrap();
            let hi = s["box"]["max"].as_array().unwrap();
            let c = lo
                .iter()
                .zip(hi)
                .map(|(a, b)| (a.as_f64().unwrap() + b.as_f64().unwrap()) / 2.0)
                .collect();
            (s["name"].as_str().unwrap().to_string(), c)
        })
        .collect()
}

/// `(agent, region, time)` of every step of the JSON plans.
fn json_steps() -> Vec<(String, String, f64)> {
    let plan: Value = serde_json::from_str(&run(&["plan", FILE, "--format", "json"])).unwrap();
    plan["agents"]
        .as_array()
        .unwrap()
        .iter()
        .flat_map(|a| {
            let name = a["agent"].as_str().unwrap().to_string();
            a["run"].as_array().unwrap().iter().map(move |s| {
                (
                    name.clone(),
                    s["region"].as_str().unwrap().to_string(),
                    s["time"].as_f64().unwrap(),
                )
            })
        })
        .collect()
}

#[test]
fn csv_rows_are_the_json_plan_with_centres() {
    let text = run(&["plan", FILE, "--format", "csv"]);
    let mut r = csv::Reader::from_reader(text.as_bytes());
    let header: Vec<String> = r.headers().unwrap().iter().map(str::to_string).collect();
    assert_eq!(
        header,
        ["agent", "step", "region", "time", "dc", "dd", "dh", "x0", "x1"]
    );
    let rows: Vec<csv::StringRecord> = r.records().map(Result::unwrap).collect();
    let steps = json_steps();
    assert_eq!(rows.len(), steps.len());
    let centres = centres();
    let mut step = HashMap::new();
    for (row, (agent, region, time)) in rows.iter().zip(&steps) {
        assert_eq!(&row[0], agent);
        let k = step.entry(agent.clone()).or_insert(0usize);
        assert_eq!(row[1].parse::<usize>().unwrap(), *k);
        *k += 1;
        assert_eq!(&row[2], region);
        assert!((row[3].parse::<f64>().unwrap() - time).abs() < 1e-12);
        let c = &centres[region];
        assert!((row[7].parse::<f64>().unwrap() - c[0]).abs() < 1e-12);
        assert!((row[8].parse::<f64>().unwrap() - c[1]).abs() < 1e-12);
    }
}

#[test]
fn waypoints_are_yaml_poses_of_the_plan() {
    let text = run(&["plan", FILE, "--format", "waypoints"]);
    let docs = yaml_rust2::YamlLoader::load_from_str(&text).unwrap();
    let doc = &docs[0];
    assert_eq!(doc["frame_id"].as_str(), Some("map"));
    let centres = centres();
    let mut got = Vec::new();
    for a in doc["agents"].as_vec().unwrap() {
        let name = a["agent"].as_str().unwrap().to_string();
        for w in a["waypoints"].as_vec().unwrap() {
            let region = w["region"].as_str().unwrap().to_string();
            let p = &w["pose"]["position"];
            let c = &centres[&region];
            assert!((p["x"].as_f64().unwrap() - c[0]).abs() < 1e-12, "{region}");
            assert!((p["y"].as_f64().unwrap() - c[1]).abs() < 1e-12, "{region}");
            assert_eq!(p["z"].as_f64(), Some(0.0));
            assert_eq!(w["pose"]["orientation"]["w"].as_f64(), Some(1.0));
            got.push((name.clone(), region, w["time"].as_f64().unwrap()));
        }
    }
    let want = json_steps();
    assert_eq!(got.len(), want.len());
    for (g, w) in got.iter().zip(&want) {
        assert_eq!((&g.0, &g.1), (&w.0, &w.1));
        assert!((g.2 - w.2).abs() < 1e-12);
    }
}

#[test]
fn the_csv_trace_is_the_json_trace_sample_by_sample() {
    let dir = std::env::temp_dir().join(format!("missionc-interop-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let (j, c) = (dir.join("t.json"), dir.join("t.csv"));
    for out in [&j, &c] {
        Command::cargo_bin("missionc")
            .unwrap()
            .current_dir(env!("CARGO_MANIFEST_DIR"))
            .args([
                "simulate",
                "examples/tour.mission",
                "--out",
                out.to_str().unwrap(),
            ])
            .assert()
            .success();
    }
    let trace: Value = serde_json::from_str(&std::fs::read_to_string(&j).unwrap()).unwrap();
    let text = std::fs::read_to_string(&c).unwrap();
    let mut r = csv::Reader::from_reader(text.as_bytes());
    let header: Vec<String> = r.headers().unwrap().iter().map(str::to_string).collect();
    assert_eq!(
        header,
        ["t", "agent", "x0", "x1", "region", "u_r0", "u_r1", "u_h0", "u_h1", "kappa"]
    );
    let rows: Vec<csv::StringRecord> = r.records().map(Result::unwrap).collect();
    let samples: Vec<(&str, &Value)> = trace["agents"]
        .as_array()
        .unwrap()
        .iter()
        .flat_map(|a| {
            let name = a["agent"].as_str().unwrap();
            a["samples"]
                .as_array()
                .unwrap()
                .iter()
                .map(move |s| (name, s))
        })
        .collect();
    assert_eq!(rows.len(), samples.len());
    assert!(rows.len() > 10);
    let f = |s: &str| s.parse::<f64>().unwrap();
    for (row, (agent, s)) in rows.iter().zip(&samples) {
        assert_eq!(&row[1], *agent);
        assert!((f(&row[0]) - s["t"].as_f64().unwrap()).abs() < 1e-12);
        for i in 0..2 {
            assert!((f(&row[2 + i]) - s["x"][i].as_f64().unwrap()).abs() < 1e-12);
            assert!((f(&row[5 + i]) - s["u_r"][i].as_f64().unwrap()).abs() < 1e-12);
            assert!((f(&row[7 + i]) - s["u_h"][i].as_f64().unwrap()).abs() < 1e-12);
        }
        assert_eq!(&row[4], s["region"].as_str().unwrap_or(""));
        assert!((f(&row[9]) - s["kappa"].as_f64().unwrap()).abs() < 1e-12);
    }
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn the_uppaal_export_has_the_automata_locations_and_edges() {
    let xml = run(&["compile", FILE, "--emit", "tahd", "--format", "uppaal"]);
    let tahd: Value = serde_json::from_str(&run(&[
        "compile", FILE, "--emit", "tahd", "--format", "json",
    ]))
    .unwrap();
    let opts = roxmltree::ParsingOptions {
        allow_dtd: true,
        ..roxmltree::ParsingOptions::default()
    };
    let doc = roxmltree::Document::parse_with_options(&xml, opts).unwrap();
    let nta = doc.root_element();
    assert_eq!(nta.tag_name().name(), "nta");
    let templates: Vec<_> = nta
        .children()
        .filter(|n| n.has_tag_name("template"))
        .collect();
    let agents = tahd["agents"].as_array().unwrap();
    // One template per agent, and the environment.
    assert_eq!(templates.len(), agents.len() + 1);
    for a in agents {
        let name = format!("tahd_{}", a["agent"].as_str().unwrap());
        let t = templates
            .iter()
            .find(|t| {
                t.children()
                    .any(|c| c.has_tag_name("name") && c.text() == Some(&name))
            })
            .unwrap_or_else(|| panic!("{name}"));
        let ids: Vec<&str> = t
            .children()
            .filter(|c| c.has_tag_name("location"))
            .map(|c| c.attribute("id").unwrap())
            .collect();
        assert_eq!(
            ids.len(),
            a["locations"].as_array().unwrap().len(),
            "{name}"
        );
        let init = t.children().find(|c| c.has_tag_name("init")).unwrap();
        assert!(ids.contains(&init.attribute("ref").unwrap()));
        let transitions: Vec<_> = t
            .children()
            .filter(|c| c.has_tag_name("transition"))
            .collect();
        assert_eq!(
            transitions.len(),
            a["edges"].as_array().unwrap().len(),
            "{name}"
        );
        for tr in &transitions {
            for end in ["source", "target"] {
                let r = tr.children().find(|c| c.has_tag_name(end)).unwrap();
                assert!(ids.contains(&r.attribute("ref").unwrap()));
            }
            // Clock bounds are integers, as UPPAAL needs.
            let guard = tr
                .children()
                .find(|c| c.attribute("kind") == Some("guard"))
                .and_then(|g| g.text())
                .unwrap_or("true");
            for w in guard.split_whitespace() {
                if let Ok(x) = w.trim_matches(|c| c == '(' || c == ')').parse::<f64>() {
                    assert_eq!(x.fract(), 0.0, "{guard}");
                }
            }
        }
    }
    // The reachability query of each agent's acceptance.
    let queries = nta.children().find(|n| n.has_tag_name("queries")).unwrap();
    assert_eq!(
        queries
            .children()
            .filter(|n| n.has_tag_name("query"))
            .count(),
        agents.len()
    );
}

#[test]
fn uppaal_gets_a_system_line_for_any_mission_and_no_constant_past_32_bits() {
    let dir = std::env::temp_dir().join(format!("missionc-uppaal-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let export = |text: &str| {
        let f = dir.join("m.mission");
        std::fs::write(&f, text).unwrap();
        Command::cargo_bin("missionc")
            .unwrap()
            .args(["compile", "--emit", "tahd", "--format", "uppaal"])
            .arg(&f)
            .output()
            .unwrap()
    };
    // No agents: the environment alone.
    let o = export("region a = box [0, 0] .. [1, 1];\n");
    assert_eq!(o.status.code(), Some(0));
    assert!(String::from_utf8_lossy(&o.stdout).contains("<system>system Env;</system>"));
    // A bound of 10^10 fits no 32-bit constant at any scale: refused.
    let agent = |bound: &str| {
        format!(
            "region a = box [0, 0] .. [1, 1];\nregion b = box [1, 0] .. [2, 1];\nlabel g = b;\nadjacency auto;\n\
             dynamics p {{ A = [[0, 0], [0, 0]]; B = [[1, 0], [0, 1]]; u_max = 10; }}\n\
             agent x {{ dynamics p; start a; soft: F[0, {bound}] g; }}\n"
        )
    };
    let o = export(&agent("10000000000"));
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("32-bit"));
    assert!(o.stdout.is_empty());
    // 2.5 at scale 10 is 25: taken, with the agent in the system line.
    let o = export(&agent("2.5"));
    assert_eq!(o.status.code(), Some(0));
    let xml = String::from_utf8_lossy(&o.stdout);
    assert!(
        xml.contains("<system>system tahd_x, Env;</system>"),
        "{xml}"
    );
    assert!(xml.contains("25"), "{xml}");
    let _ = std::fs::remove_dir_all(dir);
}

/// The identifiers of a declaration (`bool a, b;`, `int[0,6] t = 6;`,
/// `clock x;`): every name a type introduces.
fn declared(decl: &str, out: &mut std::collections::HashSet<String>) {
    let re = regex::Regex::new(r"(?m)^\s*(bool|clock|int(\[[^\]]*\])?)\s+([^;]+);").unwrap();
    for c in re.captures_iter(decl) {
        for item in c[3].split(',') {
            let name = item.split('=').next().unwrap().trim();
            out.insert(name.to_string());
        }
    }
}

/// Checks an UPPAAL system as UPPAAL would read its structure: one global
/// declaration, every edge between locations of its own template, every
/// name in a guard, invariant or assignment declared (globally or in the
/// template), every clock bound an integer, the system line naming each
/// template once and every query naming a process's location. Returns the
/// processes and the queries' formulas.
fn check_uppaal(xml: &str) -> (Vec<String>, Vec<String>) {
    let opts = roxmltree::ParsingOptions {
        allow_dtd: true,
        ..roxmltree::ParsingOptions::default()
    };
    let doc = roxmltree::Document::parse_with_options(xml, opts).unwrap();
    let nta = doc.root_element();
    let globals: Vec<_> = nta
        .children()
        .filter(|n| n.has_tag_name("declaration"))
        .collect();
    assert_eq!(globals.len(), 1, "one global declaration");
    let mut global = std::collections::HashSet::new();
    declared(globals[0].text().unwrap_or(""), &mut global);
    let word = regex::Regex::new(r"[A-Za-z_][A-Za-z0-9_]*").unwrap();
    let mut locations: HashMap<String, Vec<String>> = HashMap::new();
    for t in nta.children().filter(|n| n.has_tag_name("template")) {
        let name = t
            .children()
            .find(|c| c.has_tag_name("name"))
            .and_then(|c| c.text())
            .unwrap()
            .to_string();
        let mut names = global.clone();
        if let Some(d) = t.children().find(|c| c.has_tag_name("declaration")) {
            declared(d.text().unwrap_or(""), &mut names);
        }
        let locs: Vec<_> = t
            .children()
            .filter(|c| c.has_tag_name("location"))
            .collect();
        let ids: Vec<&str> = locs.iter().map(|l| l.attribute("id").unwrap()).collect();
        let init = t.children().find(|c| c.has_tag_name("init")).unwrap();
        assert!(ids.contains(&init.attribute("ref").unwrap()), "{name}");
        let mut exprs: Vec<String> = Vec::new();
        for l in &locs {
            for lab in l
                .children()
                .filter(|c| c.attribute("kind") == Some("invariant"))
            {
                exprs.push(lab.text().unwrap_or("").to_string());
            }
        }
        for tr in t.children().filter(|c| c.has_tag_name("transition")) {
            for end in ["source", "target"] {
                let r = tr.children().find(|c| c.has_tag_name(end)).unwrap();
                assert!(ids.contains(&r.attribute("ref").unwrap()), "{name}");
            }
            for lab in tr.children().filter(|c| c.has_tag_name("label")) {
                let text = lab.text().unwrap_or("");
                if lab.attribute("kind") == Some("guard") {
                    // Clock bounds are integers.
                    for w in text.split_whitespace() {
                        if let Ok(x) = w.trim_matches(|c| c == '(' || c == ')').parse::<f64>() {
                            assert_eq!(x.fract(), 0.0, "{name}: {text}");
                        }
                    }
                }
                exprs.push(text.to_string());
            }
        }
        for e in &exprs {
            for w in word.find_iter(e) {
                let w = w.as_str();
                assert!(
                    names.contains(w) || w == "true" || w == "false",
                    "{name}: `{w}` undeclared in `{e}`"
                );
            }
        }
        let names: Vec<String> = locs
            .iter()
            .map(|l| {
                l.children()
                    .find(|c| c.has_tag_name("name"))
                    .and_then(|c| c.text())
                    .unwrap()
                    .to_string()
            })
            .collect();
        assert!(
            locations.insert(name, names).is_none(),
            "a template named twice"
        );
    }
    let system = nta
        .children()
        .find(|n| n.has_tag_name("system"))
        .and_then(|n| n.text())
        .unwrap();
    let processes: Vec<String> = system
        .trim()
        .strip_prefix("system ")
        .unwrap()
        .trim_end_matches(';')
        .split(", ")
        .map(str::to_string)
        .collect();
    let mut sorted = processes.clone();
    sorted.sort();
    let mut templates: Vec<String> = locations.keys().cloned().collect();
    templates.sort();
    assert_eq!(
        sorted, templates,
        "the system instantiates each template once"
    );
    let queries: Vec<String> = nta
        .descendants()
        .filter(|n| n.has_tag_name("formula"))
        .map(|n| n.text().unwrap().to_string())
        .collect();
    let dotted = regex::Regex::new(r"([A-Za-z_][A-Za-z0-9_]*)\.([A-Za-z_][A-Za-z0-9_]*)").unwrap();
    for q in &queries {
        assert!(q.starts_with("E<> ("), "{q}");
        for c in dotted.captures_iter(q) {
            assert!(
                locations
                    .get(&c[1])
                    .is_some_and(|l| l.iter().any(|n| n == &c[2])),
                "{q}: no location {}.{}",
                &c[1],
                &c[2]
            );
        }
        let rest = dotted.replace_all(q, "");
        for w in word.find_iter(&rest) {
            assert!(
                global.contains(w.as_str()) || w.as_str() == "E",
                "{q}: `{}`",
                w.as_str()
            );
        }
    }
    (processes, queries)
}

#[test]
fn every_example_exports_a_well_formed_uppaal_system_with_its_nested_conjuncts() {
    let mut nested = 0;
    for entry in std::fs::read_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/examples")).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().and_then(|e| e.to_str()) != Some("mission") {
            continue;
        }
        let file = path.to_str().unwrap();
        let xml = run(&["compile", file, "--emit", "tahd", "--format", "uppaal"]);
        let (processes, queries) = check_uppaal(&xml);
        let mitl: Value = serde_json::from_str(&run(&[
            "compile", file, "--emit", "tahd", "--format", "json",
        ]))
        .unwrap();
        let agents: Vec<Value> = match mitl.get("agents") {
            Some(a) => a.as_array().unwrap().clone(),
            None => vec![mitl.clone()],
        };
        for a in &agents {
            let name = a["agent"].as_str().unwrap();
            let has_nested = a.get("obligations").is_some();
            let driver = format!("entries_{name}");
            assert_eq!(processes.contains(&driver), has_nested, "{file}: {name}");
            if has_nested {
                nested += 1;
                // A process per conjunct's root, and the query of them.
                let roots = a["obligations"]["roots"].as_array().unwrap().len();
                let prefix = format!("obl_{name}_root");
                assert_eq!(
                    processes.iter().filter(|p| p.starts_with(&prefix)).count(),
                    roots
                );
                assert!(queries.iter().any(|q| q.contains(&format!("{driver}.W"))));
            }
        }
    }
    assert!(
        nested >= 3,
        "the ordered delivery, the response and the patrol"
    );
}

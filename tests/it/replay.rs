#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic, missing_docs)]
//! `simulate --html`: the replay page opened in headless Chromium (when it is
//! installed; `.ci/run` installs Debian's `chromium`) shows each agent where
//! the trace says at two times, costs that grow to the run's real ones at
//! its end, and renders to a screenshot.

use std::path::{Path, PathBuf};
use std::process::Command;

pub(crate) fn chromium() -> Option<PathBuf> {
    ["chromium", "chromium-browser"].iter().find_map(|c| {
        Command::new(c)
            .arg("--version")
            .output()
            .ok()
            .filter(|o| o.status.success())
            .map(|_| PathBuf::from(c))
    })
}

pub(crate) fn headless(browser: &Path, profile: &Path) -> Command {
    let mut c = Command::new(browser);
    c.args([
        "--headless",
        "--no-sandbox",
        "--disable-gpu",
        "--disable-quic",
        "--no-first-run",
        "--disable-background-networking",
        "--disable-component-update",
        "--disable-sync",
    ])
    .arg(format!("--user-data-dir={}", profile.display()));
    c
}

/// The page's DOM at time `t`.
fn dom(browser: &Path, dir: &Path, page: &Path, t: f64) -> String {
    let out = headless(browser, &dir.join(format!("profile-{t}")))
        .args(["--virtual-time-budget=3000", "--dump-dom"])
        .arg(format!("file://{}#t={t}", page.display()))
        .output()
        .unwrap();
    String::from_utf8_lossy(&out.stdout).into_owned()
}

/// The `dc dd dh` the page shows for each agent at time `t`.
fn costs(browser: &Path, dir: &Path, page: &Path, t: f64) -> Vec<(String, Vec<f64>)> {
    dom(browser, dir, page, t)
        .split("<td id=\"costs-")
        .skip(1)
        .map(|c| {
            let name = c.split('"').next().unwrap().to_string();
            let key = "data-costs=\"";
            let i = c.find(key).unwrap() + key.len();
            let v = c[i..]
                .split('"')
                .next()
                .unwrap()
                .split_whitespace()
                .map(|x| x.parse().unwrap())
                .collect();
            (name, v)
        })
        .collect()
}

/// The `cx`, `cy` of each agent's circle in the page's DOM at time `t`.
fn positions(browser: &Path, dir: &Path, page: &Path, t: f64) -> Vec<(String, f64, f64)> {
    let dom = dom(browser, dir, page, t);
    let attr = |tag: &str, name: &str| -> String {
        let key = format!(" {name}=\"");
        let i = tag.find(&key).unwrap_or_else(|| panic!("{name} in {tag}")) + key.len();
        tag[i..].split('"').next().unwrap().to_string()
    };
    dom.split("<circle")
        .skip(1)
        .map(|c| c.split('>').next().unwrap())
        .filter(|c| c.contains("class=\"agent\""))
        .map(|c| {
            (
                attr(c, "id").trim_start_matches("agent-").to_string(),
                attr(c, "cx").parse().unwrap(),
                attr(c, "cy").parse().unwrap(),
            )
        })
        .collect()
}

#[test]
fn the_replay_shows_the_agents_where_the_trace_says() {
    let Some(browser) = chromium() else {
        eprintln!("skipped: Chromium is not installed");
        return;
    };
    let dir = std::env::temp_dir().join(format!("missionc-replay-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let (page, trace) = (dir.join("run.html"), dir.join("run.json"));
    let o = Command::new(env!("CARGO_BIN_EXE_missionc"))
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .args(["simulate", "examples/case_study.mission", "--html"])
        .arg(&page)
        .arg("--out")
        .arg(&trace)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let html = std::fs::read_to_string(&page).unwrap();
    // Self-contained: nothing is fetched.
    assert!(
        !html.contains(" src=") && !html.contains("<link"),
        "self-contained"
    );
    let trace: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&trace).unwrap()).unwrap();
    for t in [0.1, 0.3] {
        let shown = positions(&browser, &dir, &page, t);
        let agents = trace["agents"].as_array().unwrap();
        assert_eq!(shown.len(), agents.len(), "t = {t}");
        for a in agents {
            let name = a["agent"].as_str().unwrap();
            // The last sample at or before t.
            let s = a["samples"]
                .as_array()
                .unwrap()
                .iter()
                .rfind(|s| s["t"].as_f64().unwrap() <= t + 1e-12)
                .unwrap();
            let (_, cx, cy) = shown.iter().find(|(n, _, _)| n == name).unwrap();
            assert!(
                (cx - s["x"][0].as_f64().unwrap()).abs() < 1e-9,
                "{name} at {t}"
            );
            assert!(
                (cy - s["x"][1].as_f64().unwrap()).abs() < 1e-9,
                "{name} at {t}"
            );
        }
    }
    // The agents moved between the two times: the page is not static.
    assert_ne!(
        positions(&browser, &dir, &page, 0.1),
        positions(&browser, &dir, &page, 0.3)
    );
    // The costs shown grow with time, and at the end are the run's real ones.
    let end = trace["end"].as_f64().unwrap();
    let early = costs(&browser, &dir, &page, 0.1);
    let last = costs(&browser, &dir, &page, end);
    assert_eq!(last.len(), trace["agents"].as_array().unwrap().len());
    for a in trace["agents"].as_array().unwrap() {
        let name = a["agent"].as_str().unwrap();
        let (_, at_end) = last.iter().find(|(n, _)| n == name).unwrap();
        let (_, before) = early.iter().find(|(n, _)| n == name).unwrap();
        for (i, k) in ["dc", "dd", "dh"].iter().enumerate() {
            assert!(
                (at_end[i] - a["real"][k].as_f64().unwrap()).abs() < 1e-9,
                "{name} {k}"
            );
            assert!(before[i] <= at_end[i] + 1e-12, "{name} {k} shrank");
        }
    }
    let shot = dir.join("shot.png");
    let o = headless(&browser, &dir.join("profile-shot"))
        .args(["--window-size=1000,900", "--virtual-time-budget=3000"])
        .arg(format!("--screenshot={}", shot.display()))
        .arg(format!("file://{}#t=0.3", page.display()))
        .output()
        .unwrap();
    assert!(o.status.success());
    let png = std::fs::read(&shot).unwrap();
    assert!(png.starts_with(b"\x89PNG") && png.len() > 5_000);
    let _ = std::fs::remove_dir_all(dir);
}

//! `missionc console` driven as a page would drive it, over its websocket
//! (tungstenite, a client this project did not write): the token is
//! required, bad messages are refused with a reason and the run goes on,
//! one agent has one operator, a push toward a forbidden region is taken
//! from the human (κ falls to 0) and the agent stays out, and the recorded
//! scripts replay the session exactly with `simulate --script`.

use assert_cmd::cargo::CommandCargoExt;
use std::io::{BufRead, BufReader, Read, Write};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};
use tungstenite::Message;

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("missionc-console-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// The first line of `child`'s stderr that holds `needle`; the rest is read
/// on (and echoed, with `echo`) so that the child never blocks on a full
/// pipe.
fn stderr_line(child: &mut Child, needle: &str, echo: bool) -> String {
    let mut err = BufReader::new(child.stderr.take().unwrap());
    let mut line = String::new();
    loop {
        line.clear();
        assert!(
            err.read_line(&mut line).unwrap() > 0,
            "no `{needle}` on stderr"
        );
        if line.contains(needle) {
            break;
        }
    }
    std::thread::spawn(move || {
        let mut rest = String::new();
        let _ = err.read_to_string(&mut rest);
        if echo {
            eprint!("{rest}");
        }
    });
    line
}

/// Starts the console; returns the child and the URL it printed.
fn console(file: &Path, extra: &[&str]) -> (Child, String) {
    let mut child = Command::cargo_bin("missionc")
        .unwrap()
        .arg("console")
        .arg(file)
        .args(["--port", "0"])
        .args(extra)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let line = stderr_line(&mut child, "http://", true);
    let url = line[line.find("http://").unwrap()..].trim().to_string();
    (child, url)
}

/// The status line of a plain HTTP GET of `path` from the console at `url`.
fn http_status(url: &str, path: &str) -> String {
    let host = url.trim_start_matches("http://").split('/').next().unwrap();
    let mut s = std::net::TcpStream::connect(host).unwrap();
    write!(
        s,
        "GET {path} HTTP/1.1\r\nHost: {host}\r\nConnection: close\r\n\r\n"
    )
    .unwrap();
    let mut out = String::new();
    let _ = s.read_to_string(&mut out);
    out.lines().next().unwrap_or("").to_string()
}

type Ws = tungstenite::WebSocket<tungstenite::stream::MaybeTlsStream<std::net::TcpStream>>;

fn connect(url: &str) -> Ws {
    let ws_url = url
        .replace("http://", "ws://")
        .replace("/?token=", "/ws?token=");
    let (mut ws, _) = tungstenite::connect(ws_url).unwrap();
    if let tungstenite::stream::MaybeTlsStream::Plain(s) = ws.get_mut() {
        s.set_read_timeout(Some(Duration::from_millis(200)))
            .unwrap();
    }
    ws
}

/// The next message of `kind`, skipping others (snapshots).
fn next_of(ws: &mut Ws, kind: &str) -> serde_json::Value {
    let until = Instant::now() + Duration::from_secs(20);
    while Instant::now() < until {
        match ws.read() {
            Ok(Message::Text(t)) => {
                let v: serde_json::Value = serde_json::from_str(&t).unwrap();
                if v["type"] == kind {
                    return v;
                }
            }
            Ok(_) => {}
            Err(tungstenite::Error::Io(e))
                if e.kind() == std::io::ErrorKind::WouldBlock
                    || e.kind() == std::io::ErrorKind::TimedOut => {}
            Err(e) => panic!("waiting for `{kind}`: {e}"),
        }
    }
    panic!("no `{kind}` message");
}

fn send(ws: &mut Ws, v: serde_json::Value) {
    ws.send(Message::Text(v.to_string().into())).unwrap();
}

/// Reads messages for `d` of wall time, keeping the last snapshot.
fn pump(ws: &mut Ws, d: Duration, snaps: &mut Vec<serde_json::Value>) {
    let until = Instant::now() + d;
    while Instant::now() < until {
        if let Ok(Message::Text(t)) = ws.read() {
            let v: serde_json::Value = serde_json::from_str(&t).unwrap();
            if v["type"] == "state" {
                snaps.push(v);
            }
        }
    }
}

/// The console on the case study, `ag1` steerable, 20 times slower than
/// real time, recording into `dir/rec`: the mission, the recording's
/// folder, the console and its URL.
fn steer_case_study(dir: &Path) -> (PathBuf, PathBuf, Child, String) {
    let file = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/case_study.mission");
    let rec = dir.join("rec");
    let (child, url) = console(
        &file,
        &[
            "--agent",
            "ag1",
            "--speed",
            "0.05",
            "--record",
            rec.to_str().unwrap(),
        ],
    );
    (file, rec, child, url)
}

#[test]
fn a_person_steers_through_the_console_and_the_recording_replays() {
    let dir = scratch("steer");
    let (file, rec, mut child, url) = steer_case_study(&dir);
    // The token is required, and must be the one printed.
    let token = url.split("token=").nth(1).unwrap();
    assert!(http_status(&url, "/").contains("403"));
    assert!(http_status(&url, "/?token=0123").contains("403"));
    assert!(http_status(&url, "/ws?token=wrong").contains("403"));
    assert!(http_status(&url, &format!("/?token={token}")).contains("200"));
    let mut ws = connect(&url);
    let hello = next_of(&mut ws, "hello");
    assert_eq!(hello["version"], 1);
    assert_eq!(hello["agents"][0]["steerable"], true);
    assert_eq!(hello["agents"][1]["steerable"], false);
    // Bad messages: each refused with a reason; the run goes on.
    for bad in [
        "not json".to_string(),
        r#"{"agent":"ag1"}"#.to_string(),
        r#"{"type":"fly","agent":"ag1"}"#.to_string(),
        r#"{"type":"take","agent":"nobody"}"#.to_string(),
        r#"{"type":"take","agent":"ag2"}"#.to_string(),
        r#"{"type":"input","agent":"ag1","u":[0,1]}"#.to_string(),
        format!(r#"{{"type":"take","agent":"{}"}}"#, "x".repeat(5000)),
    ] {
        ws.send(Message::Text(bad.clone().into())).unwrap();
        let r = next_of(&mut ws, "refused");
        assert!(!r["reason"].as_str().unwrap().is_empty(), "{bad}");
    }
    // Out of range, wrong length: refused (before the run starts: it
    // starts when a page takes an agent).
    for u in [
        serde_json::json!([0, 6]),
        serde_json::json!([1]),
        serde_json::json!([0, "x"]),
    ] {
        send(
            &mut ws,
            serde_json::json!({"type": "input", "agent": "ag1", "u": u}),
        );
        next_of(&mut ws, "refused");
    }
    send(&mut ws, serde_json::json!({"type": "take", "agent": "ag1"}));
    assert_eq!(next_of(&mut ws, "granted")["agent"], "ag1");
    // Push up, with full authority, from the start.
    send(
        &mut ws,
        serde_json::json!({"type": "input", "agent": "ag1", "u": [0, 5]}),
    );
    next_of(&mut ws, "accepted");
    // A second page cannot take an agent the first holds.
    let mut other = connect(&url);
    next_of(&mut other, "hello");
    send(
        &mut other,
        serde_json::json!({"type": "take", "agent": "ag1"}),
    );
    assert!(next_of(&mut other, "refused")["reason"]
        .as_str()
        .unwrap()
        .contains("operator"));
    drop(other);
    // Held up: in the start r1 that is toward the red cells above (κ must
    // take the human's say), from the junction r2 toward the yellow r5, a
    // shortcut its plan avoids, from which the run learns h.
    let mut snaps = Vec::new();
    let region =
        |s: &serde_json::Value| s["agents"][0]["region"].as_str().unwrap_or("").to_string();
    let until = Instant::now() + Duration::from_secs(6);
    while snaps.last().is_none_or(|s| region(s) != "r5") && Instant::now() < until {
        pump(&mut ws, Duration::from_millis(20), &mut snaps);
    }
    send(
        &mut ws,
        serde_json::json!({"type": "input", "agent": "ag1", "u": [0, 0]}),
    );
    let end = next_of(&mut ws, "end");
    let status = child.wait().unwrap();
    assert!(
        snaps
            .iter()
            .any(|s| s["agents"][0]["h"].as_f64() != Some(0.5)),
        "the page never showed a learned h"
    );
    assert!(end["t"].as_f64().unwrap() > 0.0);
    assert!(!snaps.is_empty(), "no snapshots");
    // The page saw the push and κ fall to 0 under it.
    let pushed: Vec<f64> = snaps
        .iter()
        .map(|s| &s["agents"][0])
        .filter(|a| a["u_h"][1].as_f64() == Some(5.0))
        .map(|a| a["kappa"].as_f64().unwrap())
        .collect();
    assert!(!pushed.is_empty(), "no snapshot shows the push");
    check_session(&file, &rec, status.code());
}

/// What a session must show in its recording: the push reached the agent
/// and κ fell to 0 under it near the red cells, the agent stayed out of
/// them, it was steered into the yellow r5 and learned h, and the recorded
/// scripts replay the session exactly.
fn check_session(file: &Path, rec: &Path, code: Option<i32>) {
    let trace: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(rec.join("trace.json")).unwrap()).unwrap();
    let ag1 = &trace["agents"][0];
    let samples = ag1["samples"].as_array().unwrap();
    let under: Vec<&serde_json::Value> = samples
        .iter()
        .filter(|s| s["u_h"][1].as_f64() == Some(5.0))
        .collect();
    assert!(!under.is_empty(), "the input reached the agent");
    let least = under
        .iter()
        .map(|s| s["kappa"].as_f64().unwrap())
        .fold(f64::INFINITY, f64::min);
    assert!(least < 1e-9, "κ under the push fell to {least}");
    // It never entered a red (`a`) cell, and the hard part held.
    assert!(ag1["broken"].is_null());
    for v in ag1["visited"].as_array().unwrap() {
        let r = v["region"].as_str().unwrap();
        assert!(!r.starts_with('w'), "entered {r}");
    }
    // Steered into the yellow r5, the run learned h: the page showed it.
    let visited: Vec<&str> = ag1["visited"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v["region"].as_str().unwrap())
        .collect();
    assert!(visited.contains(&"r5"), "{visited:?}");
    assert_ne!(ag1["h"].as_f64().unwrap(), 0.5, "h was not learned");
    // The replay of the recorded scripts is the session, exactly.
    let script = rec.join("ag1.csv");
    assert!(std::fs::read_to_string(&script).unwrap().lines().count() >= 3);
    let replay = Command::cargo_bin("missionc")
        .unwrap()
        .args(["simulate", "--format", "json"])
        .arg(file)
        .arg("--script")
        .arg(format!("ag1={}", script.display()))
        .output()
        .unwrap();
    assert_eq!(replay.status.code(), code);
    let again: serde_json::Value = serde_json::from_slice(&replay.stdout).unwrap();
    for (a, b) in trace["agents"]
        .as_array()
        .unwrap()
        .iter()
        .zip(again["agents"].as_array().unwrap())
    {
        assert_eq!(a["visited"], b["visited"], "{}", a["agent"]);
        assert_eq!(a["events"], b["events"], "{}", a["agent"]);
        assert_eq!(a["real"], b["real"], "{}", a["agent"]);
        assert_eq!(a["h"], b["h"], "{}", a["agent"]);
    }
}

/// A DevTools-protocol session with one page of a headless Chromium.
struct Devtools {
    ws: tungstenite::WebSocket<tungstenite::stream::MaybeTlsStream<std::net::TcpStream>>,
    id: u64,
}

impl Devtools {
    fn call(&mut self, method: &str, params: serde_json::Value) -> serde_json::Value {
        self.id += 1;
        let id = self.id;
        self.ws
            .send(Message::Text(
                serde_json::json!({"id": id, "method": method, "params": params})
                    .to_string()
                    .into(),
            ))
            .unwrap();
        loop {
            if let Message::Text(t) = self.ws.read().unwrap() {
                let v: serde_json::Value = serde_json::from_str(&t).unwrap();
                if v["id"] == id {
                    return v["result"].clone();
                }
            }
        }
    }

    fn eval(&mut self, js: &str) -> serde_json::Value {
        self.call(
            "Runtime.evaluate",
            serde_json::json!({"expression": js, "returnByValue": true}),
        )["result"]["value"]
            .clone()
    }

    fn key(&mut self, kind: &str, key: &str, code: u32) {
        self.call(
            "Input.dispatchKeyEvent",
            serde_json::json!({"type": kind, "key": key, "code": key, "windowsVirtualKeyCode": code}),
        );
    }

    fn click(&mut self, id: &str) {
        let r = self.eval(&format!(
            "(() => {{ const b = document.getElementById('{id}').getBoundingClientRect(); return [b.x + b.width / 2, b.y + b.height / 2]; }})()"
        ));
        let (x, y) = (r[0].as_f64().unwrap(), r[1].as_f64().unwrap());
        for kind in ["mousePressed", "mouseReleased"] {
            self.call(
                "Input.dispatchMouseEvent",
                serde_json::json!({"type": kind, "x": x, "y": y, "button": "left", "clickCount": 1}),
            );
        }
    }

    fn screenshot(&mut self, path: &Path) {
        use base64::Engine;
        let shot = self.call(
            "Page.captureScreenshot",
            serde_json::json!({"format": "png"}),
        );
        let png = base64::engine::general_purpose::STANDARD
            .decode(shot["data"].as_str().unwrap())
            .unwrap();
        assert!(png.starts_with(b"\x89PNG"));
        std::fs::write(path, png).unwrap();
        eprintln!("screenshot: {}", path.display());
    }
}

/// Opens `url` in a headless Chromium with its DevTools on a free port.
fn browser(url: &str, dir: &Path) -> Option<(Child, Devtools)> {
    let chromium = super::replay::chromium()?;
    let mut child = super::replay::headless(&chromium, &dir.join("profile"))
        .args(["--remote-debugging-port=0", "--window-size=1200,1000"])
        .arg(url)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let line = stderr_line(&mut child, "ws://127.0.0.1:", false);
    let rest = &line[line.find("ws://127.0.0.1:").unwrap() + "ws://127.0.0.1:".len()..];
    let port = rest.split('/').next().unwrap().to_string();
    // The page's own DevTools socket, from the list of targets.
    let until = Instant::now() + Duration::from_secs(20);
    let target = loop {
        let mut s = std::net::TcpStream::connect(format!("127.0.0.1:{port}")).unwrap();
        write!(
            s,
            "GET /json/list HTTP/1.1\r\nHost: 127.0.0.1:{port}\r\nConnection: close\r\n\r\n"
        )
        .unwrap();
        // Chromium may keep the connection open: read what comes within a
        // moment.
        s.set_read_timeout(Some(Duration::from_millis(500)))
            .unwrap();
        let mut bytes = Vec::new();
        let mut buf = [0u8; 4096];
        while let Ok(n) = s.read(&mut buf) {
            if n == 0 {
                break;
            }
            bytes.extend_from_slice(&buf[..n]);
        }
        let out = String::from_utf8_lossy(&bytes).into_owned();
        let body = out.split("\r\n\r\n").nth(1).unwrap_or("[]");
        let list: serde_json::Value = serde_json::from_str(body).unwrap_or_default();
        let found = list.as_array().into_iter().flatten().find(|t| {
            t["type"] == "page" && t["url"].as_str().is_some_and(|u| u.contains("token="))
        });
        if let Some(t) = found {
            break t["webSocketDebuggerUrl"].as_str().unwrap().to_string();
        }
        assert!(Instant::now() < until, "no page target: {body}");
        std::thread::sleep(Duration::from_millis(100));
    };
    let (ws, _) = tungstenite::connect(target).unwrap();
    Some((child, Devtools { ws, id: 0 }))
}

#[test]
fn a_person_steers_from_the_page_in_a_real_browser() {
    let dir = scratch("browser");
    let (file, rec, mut child, url) = steer_case_study(&dir);
    eprintln!("console at {url}");
    let Some((mut chrome, mut dt)) = browser(&url, &dir) else {
        eprintln!("skipped: Chromium is not installed");
        let _ = child.kill();
        return;
    };
    // The page connects and offers ag1.
    let until = Instant::now() + Duration::from_secs(20);
    while !dt
        .eval("document.getElementById('status').textContent")
        .as_str()
        .is_some_and(|s| s.contains("take the controls"))
    {
        assert!(Instant::now() < until, "the page did not connect");
        std::thread::sleep(Duration::from_millis(50));
    }
    // A person clicks "take the controls" and holds the up arrow.
    dt.click("take");
    let until = Instant::now() + Duration::from_secs(10);
    while !dt
        .eval("document.getElementById('status').textContent")
        .as_str()
        .is_some_and(|s| s.contains("you steer ag1"))
    {
        assert!(Instant::now() < until, "the controls were not granted");
        std::thread::sleep(Duration::from_millis(20));
    }
    dt.key("keyDown", "ArrowUp", 38);
    let until = Instant::now() + Duration::from_secs(8);
    let mut shot = false;
    loop {
        let region = dt.eval("document.getElementById('region-ag1').textContent");
        if !shot && region == "r2" {
            dt.screenshot(&dir.join("console-steering.png"));
            shot = true;
        }
        if region == "r5" || Instant::now() > until {
            break;
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    // The page shows the learned h while the key is held.
    let until = Instant::now() + Duration::from_secs(5);
    while dt.eval("Number(document.getElementById('h-ag1').getAttribute('data-h'))") == 0.5
        && Instant::now() < until
    {
        std::thread::sleep(Duration::from_millis(20));
    }
    let h_shown = dt.eval("Number(document.getElementById('h-ag1').getAttribute('data-h'))");
    dt.key("keyUp", "ArrowUp", 38);
    dt.screenshot(&dir.join("console-learned.png"));
    let status = child.wait().unwrap();
    let _ = chrome.kill();
    assert_ne!(h_shown, 0.5, "the page never showed a learned h");
    check_session(&file, &rec, status.code());
}

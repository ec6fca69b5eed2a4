#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic, missing_docs)]
//! A run under `--tls DIR` (docs/DISTRIBUTED.md "Security"), with
//! certificates made at test time by `openssl`: it gives `simulate`'s
//! trace; a peer whose certificate another authority signed, or that has
//! none, is refused; and a member publishing on another agent's key is
//! rejected by zenoh's access control, where without `--tls` the same
//! messages reach the agents (and are refused by them, and reported).

use super::launch::{corridor, json_of, scratch, timed};
use assert_cmd::cargo::CommandCargoExt;
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::time::Duration;

fn bin() -> Command {
    Command::cargo_bin("missionc").unwrap()
}

fn openssl(dir: &Path, args: &[&str]) {
    let out = Command::new("openssl")
        .args(args)
        .current_dir(dir)
        .output()
        .expect("openssl (the tests make their certificates with it)");
    assert!(
        out.status.success(),
        "openssl {args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// A certificate authority in `dir` (`ca.pem`, `ca.key`) and, for each of
/// `names`, `<name>.pem` and `<name>.key` signed by it, with that common
/// name.
pub(crate) fn certificates(dir: &Path, names: &[&str]) {
    std::fs::create_dir_all(dir).unwrap();
    let ec = [
        "-newkey",
        "ec",
        "-pkeyopt",
        "ec_paramgen_curve:prime256v1",
        "-nodes",
    ];
    let mut ca = vec!["req", "-x509"];
    ca.extend(ec);
    ca.extend([
        "-keyout",
        "ca.key",
        "-out",
        "ca.pem",
        "-days",
        "2",
        "-subj",
        "/CN=missionc test authority",
    ]);
    openssl(dir, &ca);
    std::fs::write(
        dir.join("member.ext"),
        "basicConstraints=CA:FALSE\nextendedKeyUsage=serverAuth,clientAuth\nsubjectAltName=DNS:localhost,IP:127.0.0.1\n",
    )
    .unwrap();
    for name in names {
        let (key, csr, pem, subj) = (
            format!("{name}.key"),
            format!("{name}.csr"),
            format!("{name}.pem"),
            format!("/CN={name}"),
        );
        let mut req = vec!["req"];
        req.extend(ec);
        req.extend(["-keyout", &key, "-out", &csr, "-subj", &subj]);
        openssl(dir, &req);
        openssl(
            dir,
            &[
                "x509",
                "-req",
                "-in",
                &csr,
                "-CA",
                "ca.pem",
                "-CAkey",
                "ca.key",
                "-CAcreateserial",
                "-out",
                &pem,
                "-days",
                "2",
                "-extfile",
                "member.ext",
            ],
        );
    }
}

/// Free UDP ports on loopback (for QUIC endpoints).
pub(crate) fn udp_ports(n: usize) -> Vec<u16> {
    let held: Vec<std::net::UdpSocket> = (0..n)
        .map(|_| std::net::UdpSocket::bind("127.0.0.1:0").unwrap())
        .collect();
    held.iter()
        .map(|s| s.local_addr().unwrap().port())
        .collect()
}

/// Agent `ag{i}` of `file` on `protocol` (`quic` or `tcp`), listening on
/// `ports[i]` (`ag1` only if it has a certificate: `--tls` among `extra`),
/// agent 1 connecting to agent 0.
fn agent(file: &Path, protocol: &str, ports: &[u16], i: usize, extra: &[&str]) -> Child {
    let me = format!("{protocol}/127.0.0.1:{}", ports[i]);
    let listens = i == 0 || protocol == "tcp" || extra.contains(&"--tls");
    let mut cmd = bin();
    cmd.arg("agent")
        .arg(file)
        .args(["--agent", &format!("ag{i}")])
        .args(listens.then_some(["--listen", &me]).into_iter().flatten())
        .args(["--run", "secured", "--timeout-ms", "1000"])
        .args(extra)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped());
    if i == 1 {
        cmd.args(["--connect", &format!("{protocol}/127.0.0.1:{}", ports[0])]);
    }
    cmd.spawn().unwrap()
}

fn finish(child: Child) -> (i32, String, String) {
    let out = child.wait_with_output().unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn a_secured_launch_gives_simulates_trace() {
    // Held by every test here: they run processes side by side, which
    // starves the wall-clock tests running beside them.
    let _timed = timed();
    let dir = scratch("tls-launch");
    let file = corridor(&dir, 8.0);
    let tls = dir.join("tls");
    certificates(&tls, &["ag0", "ag1"]);
    let (reference, code) = json_of(&["simulate", "--format", "json"], &file);
    let tls_dir = tls.to_str().unwrap();
    let (got, launched) = json_of(&["launch", "--format", "json", "--tls", tls_dir], &file);
    assert_eq!(got, reference);
    assert_eq!(launched, code);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_peer_without_a_certificate_of_the_runs_authority_is_refused() {
    let _timed = timed();
    let dir = scratch("tls-stranger");
    let file = corridor(&dir, 4.0);
    let (ours, theirs) = (dir.join("ours"), dir.join("theirs"));
    certificates(&ours, &["ag0", "ag1"]);
    // Another authority's certificates, named as the run's agents.
    certificates(&theirs, &["ag0", "ag1"]);
    // A session that trusts the run's authority but shows no certificate.
    let bare = dir.join("bare.json5");
    std::fs::write(
        &bare,
        format!(
            "{{ mode: \"peer\", scouting: {{ multicast: {{ enabled: false }} }}, transport: {{ link: {{ tls: {{ root_ca_certificate: \"{}\", verify_name_on_connect: false }} }} }} }}",
            ours.join("ca.pem").display()
        ),
    )
    .unwrap();
    let ours_dir = ours.to_str().unwrap();
    for stranger in [
        vec!["--tls", theirs.to_str().unwrap()],
        vec!["--zenoh-config", bare.to_str().unwrap()],
    ] {
        let ports = udp_ports(2);
        let a = agent(
            &file,
            "quic",
            &ports,
            0,
            &["--tls", ours_dir, "--join-ms", "3000"],
        );
        let mut extra = stranger.clone();
        extra.extend(["--join-ms", "3000"]);
        let b = agent(&file, "quic", &ports, 1, &extra);
        let (code_a, _, err_a) = finish(a);
        let (code_b, _, err_b) = finish(b);
        for (code, err) in [(code_a, &err_a), (code_b, &err_b)] {
            assert_eq!(code, 1, "{stranger:?}: {err}");
            assert!(err.contains("heard nothing"), "{stranger:?}: {err}");
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// A zenoh session of the test's own (zenoh is the client here, not
/// missionc), listening on `endpoint` (the agent connects to it), putting
/// bytes on `key` every 2 ms until `stop`.
fn forge(config: zenoh::Config, key: String, stop: std::sync::Arc<std::sync::atomic::AtomicBool>) {
    use zenoh::Wait;
    let session = zenoh::open(config).wait().unwrap();
    while !stop.load(std::sync::atomic::Ordering::Relaxed) {
        let _ = session.put(&key, b"not a state of ag1".to_vec()).wait();
        std::thread::sleep(Duration::from_millis(2));
    }
    let _ = session.close().wait();
}

fn forger_config(endpoint: &str, tls: Option<&Path>) -> zenoh::Config {
    let link = tls.map_or_else(String::new, |d| {
        let f = |n: &str| d.join(n).display().to_string();
        let (pem, key) = (f("human-ag1.pem"), f("human-ag1.key"));
        format!(
            ", transport: {{ link: {{ tls: {{ root_ca_certificate: \"{}\", listen_certificate: \"{pem}\", listen_private_key: \"{key}\", connect_certificate: \"{pem}\", connect_private_key: \"{key}\", enable_mtls: true, verify_name_on_connect: false }} }} }}",
            f("ca.pem"),
        )
    });
    zenoh::Config::from_json5(&format!(
        "{{ mode: \"peer\", scouting: {{ multicast: {{ enabled: false }}, gossip: {{ enabled: false }} }}, listen: {{ endpoints: [\"{endpoint}\"] }}{link} }}"
    ))
    .unwrap()
}

/// The `visited:` line of agent `name`'s part of a summary.
fn visited(summary: &str, name: &str) -> String {
    let part = summary
        .split(&format!("agent {name} "))
        .nth(1)
        .unwrap_or("");
    part.lines()
        .find(|l| l.trim_start().starts_with("visited:"))
        .unwrap_or("")
        .to_string()
}

#[test]
fn a_member_publishing_on_another_agents_key_is_rejected() {
    let _timed = timed();
    let dir = scratch("tls-forger");
    let file = corridor(&dir, 8.0);
    let tls = dir.join("tls");
    // The forger holds a certificate of the run: ag1's operator's, which
    // may publish ag1's human input, and nothing else.
    certificates(&tls, &["ag0", "ag1", "human-ag1"]);
    let reference = bin().arg("simulate").arg(&file).output().unwrap();
    let reference = String::from_utf8_lossy(&reference.stdout).into_owned();
    let tls_dir = tls.to_str().unwrap();
    for secured in [false, true] {
        let (protocol, ports) = if secured {
            ("quic", udp_ports(3))
        } else {
            let mut p = super::launch::two_ports();
            p.extend(super::launch::two_ports());
            ("tcp", p)
        };
        // The forger listens first, and ag0 connects to it at its start.
        let forger_at = format!("{protocol}/127.0.0.1:{}", ports[2]);
        let stop = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
        let forger = {
            let (stop, config) = (
                std::sync::Arc::clone(&stop),
                forger_config(&forger_at, secured.then_some(tls.as_path())),
            );
            std::thread::spawn(move || {
                forge(config, "missionc/secured/agent/ag1".to_string(), stop)
            })
        };
        std::thread::sleep(Duration::from_millis(300));
        let mut extra = vec!["--connect", &forger_at];
        if secured {
            extra.extend(["--tls", tls_dir]);
        }
        let a = agent(&file, protocol, &ports, 0, &extra);
        let b = agent(&file, protocol, &ports, 1, &extra[2..]);
        let (code_a, summary_a, err_a) = finish(a);
        let (code_b, summary_b, err_b) = finish(b);
        stop.store(true, std::sync::atomic::Ordering::Relaxed);
        forger.join().unwrap();
        let refused = err_a.contains("message(s) on the run's keys");
        if secured {
            assert!(!refused, "the forger's messages reached ag0:\n{err_a}");
        } else {
            assert!(
                refused,
                "without --tls the forger's messages reach ag0:\n{err_a}"
            );
        }
        // Either way the run is `simulate`'s: refused or never delivered,
        // a forged message changes nothing.
        for (name, summary) in [("ag0", &summary_a), ("ag1", &summary_b)] {
            assert_eq!(
                visited(summary, name),
                visited(&reference, name),
                "secured {secured}: {name}\n{err_a}\n{err_b}"
            );
            assert!(!visited(summary, name).is_empty(), "{summary}");
        }
        assert_eq!(
            (code_a, code_b),
            (0, 0),
            "secured {secured}:\n{err_a}\n{err_b}"
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn an_operators_certificate_may_steer_its_agent() {
    let _timed = timed();
    let dir = scratch("tls-operator");
    certificates(&dir, &["ag0", "human-ag0"]);
    super::launch::human_input_run(Some(&dir));
    let _ = std::fs::remove_dir_all(&dir);
}

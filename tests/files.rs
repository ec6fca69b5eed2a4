#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic, missing_docs)]
//! Inputs and outputs on the file system: special files are refused without
//! being read, an output never lands on its input (however it is named),
//! standard input is `-`, and a write error is exit 2.

use assert_cmd::Command;
use std::path::Path;

const TOUR: &str = include_str!("../examples/tour.mission");

fn missionc(dir: &Path) -> Command {
    let mut c = Command::cargo_bin("missionc").unwrap();
    c.current_dir(dir).env("NO_COLOR", "1");
    c
}

fn scratch(name: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("missionc-files-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    std::fs::write(d.join("m.mission"), TOUR).unwrap();
    d
}

#[test]
fn an_output_is_never_written_over_its_input() {
    let d = scratch("over");
    std::fs::hard_link(d.join("m.mission"), d.join("link.mission")).unwrap();
    std::fs::create_dir_all(d.join("sub")).unwrap();
    for out in [
        "m.mission",
        "./m.mission",
        "sub/../m.mission",
        "link.mission",
    ] {
        let o = missionc(&d)
            .args(["compile", "m.mission", "--emit", "mitl", "-o", out])
            .output()
            .unwrap();
        assert_eq!(o.status.code(), Some(2), "-o {out}");
        assert!(String::from_utf8_lossy(&o.stderr).contains("over the input"));
        assert_eq!(std::fs::read_to_string(d.join("m.mission")).unwrap(), TOUR);
    }
    // Another path is written, whole.
    let o = missionc(&d)
        .args(["compile", "m.mission", "--emit", "mitl", "-o", "out.txt"])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(0));
    assert!(std::fs::read_to_string(d.join("out.txt"))
        .unwrap()
        .contains("agent scout"));
}

#[test]
fn special_files_are_refused_and_standard_input_is_a_dash() {
    let d = scratch("special");
    let fifo = d.join("pipe.mission");
    assert!(std::process::Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .unwrap()
        .success());
    // A FIFO with no writer would block an `open`; it is refused first.
    // (`check` takes a directory for the missions below it; `plan` does not.)
    for (cmd, path) in [
        ("check", fifo.to_str().unwrap()),
        ("check", "/dev/zero"),
        ("plan", "/"),
    ] {
        let o = missionc(&d)
            .args([cmd, path])
            .timeout(std::time::Duration::from_secs(20))
            .output()
            .unwrap();
        assert_eq!(o.status.code(), Some(2), "{path}");
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(err.contains("not a mission file"), "{path}: {err}");
    }
    let o = missionc(&d)
        .args(["check", "-"])
        .write_stdin(TOUR)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(0));
    assert!(String::from_utf8_lossy(&o.stderr).contains("<stdin>: ok"));
}

#[test]
fn a_full_device_is_an_error() {
    let d = scratch("full");
    if !Path::new("/dev/full").exists() {
        return;
    }
    for args in [
        vec!["compile", "m.mission", "--emit", "mitl"],
        vec!["plan", "m.mission"],
        vec!["explain", "M0201"],
    ] {
        let full = std::fs::OpenOptions::new()
            .write(true)
            .open("/dev/full")
            .unwrap();
        let o = std::process::Command::new(env!("CARGO_BIN_EXE_missionc"))
            .current_dir(&d)
            .args(&args)
            .stdout(full)
            .output()
            .unwrap();
        assert_eq!(o.status.code(), Some(2), "{args:?}");
    }
}

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic, missing_docs)]
//! Inputs and outputs on the file system: special files are refused without
//! being read, an output never lands on its input (however it is named),
//! standard input is `-`, and a write error is exit 2.

use assert_cmd::Command;
use std::path::Path;

const TOUR: &str = include_str!("../../examples/tour.mission");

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

#[test]
fn no_output_lands_on_any_file_the_mission_names_nor_on_another_output() {
    // The map example in a scratch directory: its YAML, its images and an
    // operator script are inputs as much as the mission is.
    let d = scratch("inputs");
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    std::fs::create_dir_all(d.join("maps")).unwrap();
    for f in ["maps/lab.yaml", "maps/lab.pgm", "maps/lab_wet.pgm"] {
        std::fs::copy(root.join("examples").join(f), d.join(f)).unwrap();
    }
    std::fs::copy(root.join("examples/map.mission"), d.join("map.mission")).unwrap();
    let before = |f: &str| std::fs::read(d.join(f)).unwrap();
    let kept: Vec<(&str, Vec<u8>)> = ["maps/lab.yaml", "maps/lab.pgm", "maps/lab_wet.pgm"]
        .into_iter()
        .map(|f| (f, before(f)))
        .collect();
    for (cmd, out) in [
        (vec!["plan", "map.mission", "-o"], "maps/lab.yaml"),
        (
            vec!["compile", "map.mission", "--emit", "wts", "-o"],
            "maps/lab.pgm",
        ),
        (
            vec!["plan", "map.mission", "-o"],
            "./maps/../maps/lab_wet.pgm",
        ),
    ] {
        let o = missionc(&d).args(&cmd).arg(out).output().unwrap();
        assert_eq!(o.status.code(), Some(2), "{cmd:?} {out}");
        assert!(
            String::from_utf8_lossy(&o.stderr).contains("an input of this command"),
            "{}",
            String::from_utf8_lossy(&o.stderr)
        );
    }
    for (f, bytes) in &kept {
        assert_eq!(&before(f), bytes, "{f} was changed");
    }
    // Two outputs onto one new file, named two ways.
    let o = missionc(&d)
        .args([
            "simulate",
            "m.mission",
            "--out",
            "a.json",
            "--plot",
            "./a.json",
        ])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(!d.join("a.json").exists());
    // A name near the OS's limit (255 bytes) is written.
    let long = format!("{}.txt", "n".repeat(250));
    let o = missionc(&d)
        .args(["compile", "m.mission", "--emit", "mitl", "-o", &long])
        .output()
        .unwrap();
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(d.join(&long).exists());
}

#[test]
fn a_rosbag_is_a_new_directory_written_whole() {
    let dir = scratch("rosbag");
    std::fs::write(dir.join("tour.mission"), TOUR).unwrap();
    let out = missionc(&dir)
        .args(["simulate", "tour.mission", "--rosbag", "bag"])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let mut files: Vec<String> = std::fs::read_dir(dir.join("bag"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    files.sort();
    assert_eq!(files, ["bag_0.mcap", "metadata.yaml"]);
    let mcap = std::fs::read(dir.join("bag/bag_0.mcap")).unwrap();
    assert!(mcap.starts_with(b"\x89MCAP0\r\n") && mcap.ends_with(b"\x89MCAP0\r\n"));
    // An existing directory is refused before the run, and left as it is;
    // nothing half-written stays beside it.
    let again = missionc(&dir)
        .args(["simulate", "tour.mission", "--rosbag", "bag"])
        .output()
        .unwrap();
    assert_eq!(again.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&again.stderr).contains("exists"));
    assert_eq!(std::fs::read(dir.join("bag/bag_0.mcap")).unwrap(), mcap);
    let left: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert!(left.iter().all(|n| !n.starts_with(".bag")), "{left:?}");
    let _ = std::fs::remove_dir_all(&dir);
}

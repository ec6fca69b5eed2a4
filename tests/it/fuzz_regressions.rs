#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic, missing_docs)]
//! Every file under `fuzz/regressions/TARGET/` replayed through the entry
//! point of that fuzz target, on stable: an input that once crashed, hung or
//! blew up a target (or that stands for a class of hostile input) stays
//! fixed. CONTRIBUTING.md says how to add one.

use std::path::Path;

fn files(target: &str) -> Vec<std::path::PathBuf> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("fuzz/regressions")
        .join(target);
    let mut v: Vec<_> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| e.unwrap().path())
        .filter(|p| p.is_file() && p.file_name().is_some_and(|n| n != ".gitkeep"))
        .collect();
    v.sort();
    assert!(!v.is_empty(), "no regression files under {}", dir.display());
    v
}

#[test]
fn check_bytes_regressions_pass() {
    for f in files("check_bytes") {
        eprintln!("{}", f.display());
        missionc_compiler::fuzzing::check_bytes(&std::fs::read(&f).unwrap());
    }
}

#[test]
fn structured_regressions_pass() {
    for f in files("structured") {
        eprintln!("{}", f.display());
        missionc_compiler::fuzzing::pipeline(&std::fs::read_to_string(&f).unwrap());
    }
}

#[test]
fn lsp_frames_regressions_pass() {
    for f in files("lsp_frames") {
        eprintln!("{}", f.display());
        // At least the handshake's answer and shutdown's.
        let sent = missionc_lsp::fuzzing::session(&std::fs::read(&f).unwrap());
        assert!(
            sent >= 2,
            "{}: the server sent {sent} messages",
            f.display()
        );
    }
}

#[test]
fn map_files_regressions_pass() {
    for f in files("map_files") {
        eprintln!("{}", f.display());
        let d = missionc_compiler::fuzzing::map_files(&std::fs::read(&f).unwrap());
        let errors: Vec<_> = d.iter().filter(|d| d.is_error()).collect();
        // The one well-formed map checks; every hostile one is refused with
        // a map diagnostic.
        if f.ends_with("valid") {
            assert!(errors.is_empty(), "{errors:?}");
        } else {
            assert!(
                errors
                    .iter()
                    .any(|d| d.code == missionc_diagnostics::Code::MapUnreadable),
                "{}: {d:?}",
                f.display()
            );
        }
    }
}

#[cfg(unix)]
#[test]
fn launch_signals_regressions_pass() {
    let bin = assert_cmd::cargo::cargo_bin("missionc");
    let mission = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/case_study.mission");
    for f in files("launch_signals") {
        eprintln!("{}", f.display());
        crate::launch_session::session(&std::fs::read(&f).unwrap(), &bin, &mission);
    }
}

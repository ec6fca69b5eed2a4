#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic, missing_docs)]
//! `run_captured`, what the Python package stands on: a command run in
//! process gives what the binary gives (stdout, the diagnostics, the exit
//! code), reads a mission on `-` from the text handed to it, and leaves the
//! process's own streams alone.

use assert_cmd::Command;

fn root() -> std::path::PathBuf {
    std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn args(a: &[&str]) -> Vec<String> {
    a.iter().map(|s| s.to_string()).collect()
}

fn binary(a: &[&str], stdin: Option<&str>) -> (i32, String, String) {
    let mut c = Command::cargo_bin("missionc").unwrap();
    c.current_dir(root()).args(a);
    if let Some(s) = stdin {
        c.write_stdin(s);
    }
    let out = c.output().unwrap();
    (
        out.status.code().unwrap(),
        String::from_utf8(out.stdout).unwrap(),
        String::from_utf8(out.stderr).unwrap(),
    )
}

/// The stdout of `plan --format json` without the timing (`micros`).
fn without_micros(s: &str) -> serde_json::Value {
    let mut v: serde_json::Value = serde_json::from_str(s).unwrap();
    for a in v["agents"].as_array_mut().unwrap() {
        if let Some(st) = a.get_mut("stats").and_then(|x| x.as_object_mut()) {
            st.remove("micros");
        }
    }
    v
}

#[test]
fn a_captured_command_gives_what_the_binary_gives() {
    let case = root().join("examples/case_study.mission");
    let case = case.to_str().unwrap();
    let line = ["plan", case, "--format", "json", "--message-format", "json"];
    let ours = missionc::run_captured(&args(&line), None);
    let (code, out, err) = binary(&line, None);
    assert_eq!(ours.code, code);
    assert_eq!(without_micros(&ours.stdout), without_micros(&out));
    assert_eq!(ours.stderr, err);
    // And for a broken mission on standard input: the same diagnostics.
    let broken = "mission m;\nregion a = box [0, 0] .. [1, 1];\nagent x { start b; }\n";
    let line = ["check", "-", "--message-format", "json"];
    let ours = missionc::run_captured(&args(&line), Some(broken));
    let (code, out, err) = binary(&line, Some(broken));
    assert_eq!((ours.code, ours.stdout.as_str()), (code, out.as_str()));
    assert_eq!(code, missionc::EXIT_INPUT);
    assert_eq!(ours.stderr, err);
    assert!(ours.stderr.contains("<stdin>"));
}

#[test]
fn the_counters_start_afresh_and_usage_errors_are_exit_2() {
    let broken = "mission m;\nregion a = box [0, 0] .. [1, 1];\nagent x { start b; }\n";
    let line = args(&["check", "-", "--message-format", "json"]);
    let first = missionc::run_captured(&line, Some(broken));
    let second = missionc::run_captured(&line, Some(broken));
    // The summary record counts this run's diagnostics, not the runs' sum.
    assert_eq!(first.stderr, second.stderr);
    let bad = missionc::run_captured(&args(&["plan", "-", "--search", "fastest"]), Some(""));
    assert_eq!(bad.code, missionc::EXIT_USAGE);
    assert!(bad.stderr.contains("fastest"), "{}", bad.stderr);
    let help = missionc::run_captured(&args(&["--help"]), None);
    assert_eq!(help.code, missionc::EXIT_OK);
    assert!(help.stdout.contains("Usage"));
}

#[test]
fn a_captured_text_is_held_to_the_file_limit() {
    let huge = "/".repeat(missionc_diagnostics::limits::MAX_FILE_BYTES + 1);
    let line = args(&["check", "-", "--message-format", "json"]);
    let r = missionc::run_captured(&line, Some(&huge));
    assert_eq!(r.code, missionc::EXIT_INPUT);
    assert!(r.stderr.contains("M0501"), "{}", r.stderr);
}

#[test]
fn the_language_server_is_not_run_in_process() {
    let r = missionc::run_captured(&args(&["lsp"]), None);
    assert_eq!(r.code, missionc::EXIT_USAGE);
    assert!(r.stderr.contains("missionc lsp"));
}

/// Every write of a command goes through its `Ctx`: a `println!` in a
/// command would escape a Python caller's capture.
#[test]
fn no_command_writes_around_the_capture() {
    let files = crate::conventions::rust_sources(&["src"]);
    assert!(files.len() > 20, "{} sources", files.len());
    // ctx.rs holds the streams; main.rs runs outside a command; lsp.rs is
    // refused in process (above).
    let exempt = ["src/ctx.rs", "src/main.rs", "src/commands/lsp.rs"];
    let mut found = vec![];
    for (_, p) in files {
        if exempt.iter().any(|x| p.ends_with(x)) {
            continue;
        }
        let text = std::fs::read_to_string(&p).unwrap();
        for (i, line) in text.lines().enumerate() {
            if [
                "println!(",
                "print!(",
                "std::io::stdout()",
                "std::io::stderr()",
            ]
            .iter()
            .any(|w| line.contains(w) && !line.trim_start().starts_with("//"))
            {
                found.push(format!("{}:{}: {}", p.display(), i + 1, line.trim()));
            }
        }
    }
    assert!(found.is_empty(), "{}", found.join("\n"));
}

#[test]
fn captured_commands_run_at_once_each_give_what_it_gives_alone() {
    // Eight commands of different kinds (diagnostics on stdin, JSON plans,
    // usage errors, an output refused over an input), run together from
    // eight threads, twice over: each one's code, stdout and stderr are
    // those of the same command run alone (no shared counters, buffers,
    // inputs or roots between runs).
    let case = root().join("examples/case_study.mission");
    let case = case.to_str().unwrap().to_string();
    let broken = "mission m;\nregion a = box [0, 0] .. [1, 1];\nagent x { start b; }\n";
    let warned = "mission w;\nregion a = box [0, 0] .. [1, 1];\nregion b = box [2, 0] .. [3, 1];\n";
    let lines: Vec<(Vec<String>, Option<&str>)> = vec![
        (
            args(&["check", "-", "--message-format", "json"]),
            Some(broken),
        ),
        (
            args(&["check", "-", "--message-format", "json"]),
            Some(warned),
        ),
        (
            args(&[
                "plan",
                &case,
                "--format",
                "json",
                "--message-format",
                "json",
            ]),
            None,
        ),
        (
            args(&["plan", "-", "--h", "2", "--message-format", "json"]),
            Some(broken),
        ),
        (args(&["explain", "M0203"]), None),
        (
            args(&["compile", &case, "--emit", "mitl", "-o", &case]),
            None,
        ),
        (args(&["check", &case]), None),
        (
            args(&["--root", "/nonexistent", "check", "-"]),
            Some(broken),
        ),
    ];
    let alone: Vec<_> = lines
        .iter()
        .map(|(l, s)| missionc::run_captured(l, *s))
        .collect();
    let normal = |c: &missionc::Captured| {
        let out = if c.stdout.starts_with('{') && c.stdout.contains("\"agents\"") {
            without_micros(&c.stdout).to_string()
        } else {
            c.stdout.clone()
        };
        (c.code, out, c.stderr.clone())
    };
    for _ in 0..2 {
        let together: Vec<_> = std::thread::scope(|s| {
            let handles: Vec<_> = lines
                .iter()
                .map(|(l, i)| s.spawn(move || missionc::run_captured(l, *i)))
                .collect();
            handles.into_iter().map(|h| h.join().unwrap()).collect()
        });
        for (k, (a, t)) in alone.iter().zip(&together).enumerate() {
            assert_eq!(normal(a), normal(t), "command {k}: {:?}", lines[k].0);
        }
    }
    // And the runs differ from one another, so the comparison means something.
    assert_eq!(alone[0].code, missionc::EXIT_INPUT);
    assert_eq!(alone[3].code, missionc::EXIT_USAGE);
    assert_eq!(alone[5].code, missionc::EXIT_USAGE);
    assert!(
        alone[5].stderr.contains("over the input"),
        "{}",
        alone[5].stderr
    );
    assert_eq!(alone[2].code, missionc::EXIT_OK);
}

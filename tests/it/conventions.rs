#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic, missing_docs)]
//! Command-line conventions: directories are checked file by file, every
//! code can be listed, formats are offered only where they work, and a
//! misspelt `--agent` gets the closest name.

use assert_cmd::Command;

fn missionc(args: &[&str]) -> std::process::Output {
    Command::cargo_bin("missionc")
        .unwrap()
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .env("NO_COLOR", "1")
        .args(args)
        .output()
        .unwrap()
}

fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

#[test]
fn a_directory_is_checked_file_by_file() {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/examples/errors");
    let mut files: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".mission"))
        .collect();
    files.sort();
    let o = missionc(&["check", "examples/errors"]);
    // Every fixture has an error.
    assert_eq!(o.status.code(), Some(1));
    let summaries: Vec<String> = text(&o.stderr)
        .lines()
        .filter(|l| l.starts_with("examples/errors/") && !l.contains('['))
        .map(|l| {
            l.split(':')
                .next()
                .unwrap()
                .trim_start_matches("examples/errors/")
                .to_string()
        })
        .collect();
    assert_eq!(summaries, files);
    // A directory without missions is a usage error.
    let o = missionc(&["check", "editors"]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o.stderr));
}

#[test]
fn every_code_is_listed_once_in_order() {
    let o = missionc(&["explain", "--list"]);
    assert_eq!(o.status.code(), Some(0));
    let listed: Vec<String> = text(&o.stdout)
        .lines()
        .map(|l| l.split_whitespace().next().unwrap().to_string())
        .collect();
    let mut sorted = listed.clone();
    sorted.sort();
    sorted.dedup();
    assert_eq!(listed, sorted);
    // Every code with an example file is there, and each explains.
    for e in std::fs::read_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/examples/errors")).unwrap() {
        let name = e
            .unwrap()
            .file_name()
            .to_string_lossy()
            .replace(".mission", "");
        assert!(listed.contains(&name), "{name}");
    }
    for code in &listed {
        assert_eq!(
            missionc(&["explain", code]).status.code(),
            Some(0),
            "{code}"
        );
    }
}

#[test]
fn reports_offer_only_text_and_json() {
    for cmd in ["plan", "learn", "verify", "simulate"] {
        let help = text(&missionc(&[cmd, "--help"]).stdout);
        let at = help
            .find("--format")
            .unwrap_or_else(|| panic!("{cmd}: {help}"));
        let section = &help[at..];
        let section = &section[..section.find("[default").unwrap()];
        assert!(section.contains("- json"), "{cmd}: {section}");
        assert!(!section.contains("dot"), "{cmd}: {section}");
    }
    let o = missionc(&["plan", "examples/tour.mission", "--format", "dot"]);
    assert_eq!(o.status.code(), Some(2));
    let help = text(&missionc(&["compile", "--help"]).stdout);
    assert!(help.contains("dot"), "{help}");
}

#[test]
fn a_misspelt_agent_gets_the_closest_name() {
    for cmd in [
        vec!["plan", "examples/tour.mission", "--agent", "scoutt"],
        vec![
            "compile",
            "examples/tour.mission",
            "--emit",
            "mitl",
            "--agent",
            "scoutt",
        ],
        vec!["verify", "examples/tour.mission", "--agent", "scoutt"],
        vec![
            "learn",
            "examples/tour.mission",
            "--agent",
            "scoutt",
            "--followed",
            "home",
        ],
    ] {
        let o = missionc(&cmd);
        assert_eq!(o.status.code(), Some(2), "{cmd:?}");
        assert!(
            text(&o.stderr).contains("did you mean `scout`?"),
            "{cmd:?}: {}",
            text(&o.stderr)
        );
    }
}

#[test]
fn colours_follow_the_flag_and_the_usual_variables() {
    let run = |args: &[&str], env: &[(&str, &str)]| {
        let mut c = Command::cargo_bin("missionc").unwrap();
        c.current_dir(env!("CARGO_MANIFEST_DIR"))
            .env_remove("NO_COLOR")
            .env_remove("FORCE_COLOR")
            .env_remove("CLICOLOR_FORCE");
        for (k, v) in env {
            c.env(k, v);
        }
        let o = c.args(args).output().unwrap();
        String::from_utf8_lossy(&o.stderr).contains("\u{1b}[")
    };
    let file = "examples/errors/M0201.mission";
    // Not a terminal: no colours by default.
    assert!(!run(&["check", file], &[]));
    assert!(run(&["--color", "always", "check", file], &[]));
    assert!(run(&["check", file], &[("FORCE_COLOR", "1")]));
    assert!(run(&["check", file], &[("CLICOLOR_FORCE", "1")]));
    assert!(!run(
        &["--color", "never", "check", file],
        &[("FORCE_COLOR", "1")]
    ));
}

#[test]
fn completion_scripts_name_every_subcommand() {
    for shell in ["bash", "zsh", "fish"] {
        let o = missionc(&["completions", shell]);
        assert_eq!(o.status.code(), Some(0), "{shell}");
        let script = text(&o.stdout);
        for sub in [
            "check", "compile", "plan", "learn", "simulate", "verify", "explain", "lsp",
        ] {
            assert!(script.contains(sub), "{shell}: {sub}");
        }
    }
    // bash accepts the script.
    if std::process::Command::new("bash")
        .arg("--version")
        .output()
        .is_ok()
    {
        let o = missionc(&["completions", "bash"]);
        let dir = std::env::temp_dir().join(format!("missionc-completions-{}", std::process::id()));
        std::fs::write(&dir, &o.stdout).unwrap();
        let ok = std::process::Command::new("bash")
            .arg("-n")
            .arg(&dir)
            .status()
            .unwrap();
        let _ = std::fs::remove_file(&dir);
        assert!(ok.success());
    }
}

#[test]
fn an_infeasible_specification_still_has_its_artefacts_and_other_agents_answer() {
    // M0520's agent cannot meet its deadline: the artefacts that show why
    // are written, and the command still fails with the diagnostic.
    for emit in ["wts", "tahd", "product", "mitl"] {
        let o = missionc(&["compile", "examples/errors/M0520.mission", "--emit", emit]);
        assert_eq!(o.status.code(), Some(1), "{emit}");
        assert!(!o.stdout.is_empty(), "{emit}: nothing written");
        assert!(text(&o.stderr).contains("M0520"), "{emit}");
    }
    // A second, feasible agent is answered by the per-agent commands.
    let two = std::env::temp_dir().join(format!("missionc-two-{}.mission", std::process::id()));
    let mut t = include_str!("../../examples/errors/M0520.mission").to_string();
    t.push_str("agent ag2 { dynamics p; start r1; soft: F <= 5 r3; }\n");
    std::fs::write(&two, t).unwrap();
    let two = two.to_str().unwrap();
    assert_eq!(
        missionc(&["plan", two, "--agent", "ag2"]).status.code(),
        Some(0)
    );
    let o = missionc(&["learn", two, "--agent", "ag2", "--followed", "r1,r2"]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    assert_eq!(
        missionc(&["learn", two, "--agent", "ag1", "--followed", "r1,r2"])
            .status
            .code(),
        Some(1)
    );
    let _ = std::fs::remove_file(two);
}

#[test]
fn spot_and_nusmv_spellings_are_understood() {
    let dir = std::env::temp_dir().join(format!("missionc-ltl-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let head = "region a = box [0] .. [1] label p;\nregion b = box [1] .. [2] label q;\n\
                dynamics d { A = [[0]]; B = [[1]]; u_max = 1; }\n";
    let mitl = |spec: &str| {
        let f = dir.join("m.mission");
        std::fs::write(
            &f,
            format!("{head}agent x {{ dynamics d; start a; {spec} }}\n"),
        )
        .unwrap();
        let o = missionc(&["compile", f.to_str().unwrap(), "--emit", "mitl"]);
        (text(&o.stdout), text(&o.stderr))
    };
    // `[]` and `<>` are `G` and `F`.
    assert_eq!(
        mitl("hard: [] !q; soft: <> [0, 3] b;").0,
        mitl("hard: G !q; soft: F [0, 3] b;").0
    );
    // `X` is not in the fragment, and the help says so.
    let (_, err) = mitl("soft: X p;");
    assert!(
        err.contains("`X` (next) is not part of the fragment"),
        "{err}"
    );
    let _ = std::fs::remove_dir_all(dir);
}

/// ARCHITECTURE.md: one integration-test binary per crate (`tests/it/`),
/// and every file of it a module of its `main.rs`; only
/// `verifier/tests/memory.rs` (a process-wide z3 parameter) stands alone.
#[test]
fn each_crate_links_its_integration_tests_once() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut crates = 0;
    for krate in [
        ".",
        "compiler",
        "diagnostics",
        "grammar",
        "runtime",
        "verifier",
        "lsp",
        "net",
        "python",
    ] {
        let tests = root.join(krate).join("tests");
        let Ok(entries) = std::fs::read_dir(&tests) else {
            continue;
        };
        for e in entries {
            let name = e.unwrap().file_name().to_string_lossy().into_owned();
            if name.ends_with(".rs") {
                assert_eq!(
                    (krate, name.as_str()),
                    ("verifier", "memory.rs"),
                    "a test binary of its own: make it a module of {krate}/tests/it/main.rs"
                );
            }
        }
        let it = tests.join("it");
        let Ok(main) = std::fs::read_to_string(it.join("main.rs")) else {
            continue;
        };
        crates += 1;
        for e in std::fs::read_dir(&it).unwrap() {
            let name = e.unwrap().file_name().to_string_lossy().into_owned();
            if let Some(module) = name.strip_suffix(".rs").filter(|m| *m != "main") {
                assert!(
                    main.contains(&format!("mod {module};")),
                    "{krate}/tests/it/{name} is not a module of its main.rs"
                );
            }
        }
    }
    assert!(crates >= 5, "{crates} crates with tests/it");
}

/// The `.rs` files under `dirs` (relative to the repository; missing ones
/// skipped), with their paths relative to it.
pub(crate) fn rust_sources(dirs: &[&str]) -> Vec<(String, std::path::PathBuf)> {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut out = Vec::new();
    let mut stack: Vec<std::path::PathBuf> = dirs
        .iter()
        .map(|d| root.join(d))
        .filter(|d| d.is_dir())
        .collect();
    while let Some(dir) = stack.pop() {
        for e in std::fs::read_dir(&dir).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else if p.extension().is_some_and(|x| x == "rs") {
                let rel = p
                    .strip_prefix(root)
                    .unwrap()
                    .to_string_lossy()
                    .replace('\\', "/");
                out.push((rel, p));
            }
        }
    }
    out
}

/// ARCHITECTURE.md: every limit (`MAX_*`) is defined once, in
/// `diagnostics/src/limits.rs`; a module re-exports the ones it bounds.
#[test]
fn every_limit_lives_in_limits_rs() {
    let files = rust_sources(&[
        "src",
        "compiler/src",
        "grammar/src",
        "runtime/src",
        "verifier/src",
        "lsp/src",
        "net/src",
        "python/src",
    ]);
    assert!(files.len() > 50, "{} sources", files.len());
    let mut outside = Vec::new();
    for (rel, f) in &files {
        for (i, line) in std::fs::read_to_string(f).unwrap().lines().enumerate() {
            let l = line.trim_start();
            let l = l
                .strip_prefix("pub(crate) ")
                .or_else(|| l.strip_prefix("pub "))
                .unwrap_or(l);
            if l.starts_with("const MAX_") {
                outside.push(format!("{rel}:{}: {line}", i + 1));
            }
        }
    }
    assert!(
        outside.is_empty(),
        "limits outside limits.rs:\n{}",
        outside.join("\n")
    );
    let limits = std::fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("diagnostics/src/limits.rs"),
    )
    .unwrap();
    assert!(limits.matches("pub const MAX_").count() >= 50);
}

/// ARCHITECTURE.md's invariant: library crates do no file or console IO
/// but in three named files (and `net`, a transport).
#[test]
fn library_crates_do_io_only_where_named() {
    let allowed = [
        "compiler/src/access.rs",
        "lsp/src/files.rs",
        "lsp/src/transport.rs",
    ];
    let files = rust_sources(&[
        "compiler/src",
        "grammar/src",
        "diagnostics/src",
        "runtime/src",
        "verifier/src",
        "lsp/src",
    ]);
    assert!(files.len() > 50, "{} files", files.len());
    let io = [
        "std::fs::",
        "File::open",
        "io::stdin",
        "io::stdout",
        "TcpStream",
        "TcpListener",
    ];
    let mut found = Vec::new();
    for (rel, p) in &files {
        let text = std::fs::read_to_string(p).unwrap();
        // Unit tests may make scratch files.
        let code = text.split("#[cfg(test)]").next().unwrap_or("");
        if io.iter().any(|w| code.contains(w)) && !allowed.contains(&rel.as_str()) {
            found.push(rel.clone());
        }
    }
    assert!(found.is_empty(), "IO outside the named files: {found:?}");
}

/// ARCHITECTURE.md: a command keeps nothing in a process-wide static (its
/// output, counters, inputs and root are its `Ctx`'s), so that commands can
/// run at once in one process. The statics left are process-wide by nature,
/// each named here with why.
#[test]
fn the_binary_keeps_no_command_state_in_statics() {
    let allowed = [
        // The global allocator.
        ("src/main.rs", "static ALLOCATOR"),
        // A counter that only makes temporary names unique in the process.
        ("src/output.rs", "static NEXT"),
        // The signal a handler caught: signals are per process.
        ("src/signals.rs", "static CAUGHT"),
    ];
    let mut found = vec![];
    for (rel, p) in rust_sources(&["src"]) {
        let text = std::fs::read_to_string(&p).unwrap();
        for (i, line) in text.lines().enumerate() {
            let code = line.trim_start();
            if code.starts_with("//") {
                continue;
            }
            let is_static = ["static ", "pub static ", "pub(crate) static "]
                .iter()
                .any(|w| code.starts_with(w))
                || code.contains("thread_local!");
            if is_static && !allowed.iter().any(|(f, w)| rel == *f && code.contains(w)) {
                found.push(format!("{rel}:{}: {code}", i + 1));
            }
        }
    }
    assert!(found.is_empty(), "{}", found.join("\n"));
}

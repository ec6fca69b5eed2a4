//! One `missionc launch` run under arguments and a termination signal drawn
//! from arbitrary bytes: the `launch_signals` fuzz target runs it, and
//! `tests/it/fuzz_regressions.rs` replays `fuzz/regressions/launch_signals/`
//! through it on stable (one implementation, included by both).
//!
//! Whatever the bytes, `launch` must end within [`END_WITHIN`] with a
//! documented exit code (0, 1, 2; 130 or 143 after SIGINT or SIGTERM),
//! leave no scratch directory and no agent process behind, and leave a
//! mission it read from its file as it was. It runs on a copy of the
//! mission, so the one given is never touched.

use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// How long one run may take before it counts as a hang (the fuzzer's own
/// timeout is 10 s).
pub const END_WITHIN: Duration = Duration::from_secs(8);

/// When a run still going gets SIGTERM (it must then end by
/// [`END_WITHIN`]).
pub const FINISH_BY: Duration = Duration::from_secs(4);

/// Runs `bin launch …` on `mission` (or a path drawn from the bytes) and
/// checks what it leaves. Panics on a finding.
pub fn session(data: &[u8], bin: &Path, mission: &Path) {
    // A fuzz target has libFuzzer's `main`, not Rust's, so SIGPIPE is not
    // ignored: writing the mission to an agent that has already exited (a
    // usage error) would end the fuzzer instead of failing the write.
    // SAFETY: setting a signal's disposition to SIG_IGN.
    unsafe { libc::signal(libc::SIGPIPE, libc::SIG_IGN) };
    let mut bytes = data.iter().copied();
    let mut next = move || bytes.next().unwrap_or(0);
    let scratch = std::env::temp_dir().join(format!(
        "missionc-fuzz-launch-{}-{}",
        std::process::id(),
        fastrand_u32(data)
    ));
    let _ = std::fs::create_dir_all(&scratch);
    // A copy of the mission, so that no run can touch the one given (an
    // output named after it is fine when the mission came from stdin).
    let copy = scratch.join("mission.mission");
    if let Err(e) = std::fs::copy(mission, &copy) {
        panic!("cannot copy {}: {e}", mission.display());
    }
    let mission = copy.as_path();
    let before = std::fs::read(mission).ok();
    let mut args: Vec<String> = vec!["launch".into()];
    let mut stdin_text: Option<Vec<u8>> = None;
    for _ in 0..next() % 6 {
        let (kind, v) = (next(), next());
        let frac =
            || ["0", "0.5", "1", "1.5", "-1", "nan", "inf", "0.25"][v as usize % 8].to_string();
        let ms =
            || ["0", "1", "30", "100000", "-5", "99999999999999999999"][v as usize % 6].to_string();
        match kind % 10 {
            0 => args.extend(["--drop".into(), frac()]),
            1 => args.extend(["--late".into(), frac()]),
            2 => args.extend(["--delay-ms".into(), ms()]),
            3 => args.extend(["--timeout-ms".into(), ms()]),
            4 => args.extend([
                "--clock".into(),
                ["shared", "wall", "bogus"][v as usize % 3].into(),
            ]),
            5 => args.push("--stats".into()),
            6 => args.extend([
                "--format".into(),
                ["json", "text", "yaml"][v as usize % 3].into(),
            ]),
            // An output on the mission itself must be refused, one in the
            // scratch directory written whole.
            7 if v % 2 == 0 => args.extend(["--out".into(), mission.display().to_string()]),
            7 => args.extend(["--out".into(), scratch.join("t.json").display().to_string()]),
            8 => args.extend(["--message-format".into(), "json".into()]),
            _ => {
                let n = (v % 12) as usize;
                let raw: Vec<u8> = (0..n).map(|_| next()).collect();
                let t = String::from_utf8_lossy(&raw).replace('\0', "");
                if !t.is_empty() {
                    args.push(t);
                }
            }
        }
    }
    let choice = next() % 4;
    // Read from this file (not stdin, not a missing path): then it is an
    // input, and no output may go over it.
    let by_path = choice >= 2;
    match choice {
        0 => {
            args.push("-".into());
            stdin_text = Some(std::fs::read(mission).unwrap_or_default());
        }
        1 => args.push(scratch.join("no_such.mission").display().to_string()),
        _ => args.push(mission.display().to_string()),
    }
    let signal = match next() % 3 {
        0 => None,
        1 => Some(libc::SIGINT),
        _ => Some(libc::SIGTERM),
    };
    let delay = Duration::from_millis(u64::from(next()) * 4);
    let mut child = match Command::new(bin)
        .args(&args)
        .stdin(if stdin_text.is_some() {
            Stdio::piped()
        } else {
            Stdio::null()
        })
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
    {
        Ok(c) => c,
        Err(e) => panic!("cannot start {}: {e}", bin.display()),
    };
    if let (Some(text), Some(mut pipe)) = (stdin_text, child.stdin.take()) {
        std::thread::spawn(move || {
            use std::io::Write;
            let _ = pipe.write_all(&text);
        });
    }
    let pid = child.id();
    let t0 = Instant::now();
    let mut signalled = false;
    let status = loop {
        if let Some(s) = child.try_wait().ok().flatten() {
            break s;
        }
        // A run the bytes made long (messages held back for a minute, a
        // join that waits for an agent that never comes) is ended by
        // SIGTERM after FINISH_BY: what is checked then is that it ends.
        let due = match signal {
            Some(sig) if t0.elapsed() >= delay => Some(sig),
            _ if t0.elapsed() >= FINISH_BY => Some(libc::SIGTERM),
            _ => None,
        };
        if let Some(sig) = due.filter(|_| !signalled) {
            // SAFETY: a signal to the child this function started.
            unsafe { libc::kill(pid as libc::pid_t, sig) };
            signalled = true;
        }
        if t0.elapsed() > END_WITHIN {
            let _ = child.kill();
            let _ = child.wait();
            panic!(
                "`missionc {}` did not end within {END_WITHIN:?}",
                args.join(" ")
            );
        }
        std::thread::sleep(Duration::from_millis(5));
    };
    let code = status.code();
    let allowed: &[i32] = if signalled {
        &[0, 1, 2, 130, 143]
    } else {
        &[0, 1, 2]
    };
    // A signal before launch could catch it (while the process starts)
    // ends it by the signal's default action: nothing exists yet to leave.
    use std::os::unix::process::ExitStatusExt;
    let killed = signalled && matches!(status.signal(), Some(libc::SIGINT | libc::SIGTERM));
    assert!(
        killed || code.is_some_and(|c| allowed.contains(&c)),
        "`missionc {}` exited with {status}",
        args.join(" ")
    );
    // Nothing left behind: the scratch directory and the agents' processes
    // are named after launch's process id.
    let prefix = format!("missionc-launch-{pid}-");
    let left: Vec<String> = std::fs::read_dir(std::env::temp_dir())
        .map(|d| {
            d.filter_map(Result::ok)
                .map(|e| e.file_name().to_string_lossy().into_owned())
                .filter(|n| n.starts_with(&prefix))
                .collect()
        })
        .unwrap_or_default();
    assert!(
        left.is_empty(),
        "`missionc {}` left {left:?}",
        args.join(" ")
    );
    let running = processes_with(&prefix);
    assert_eq!(
        running,
        0,
        "`missionc {}` left {running} agents running",
        args.join(" ")
    );
    if by_path {
        assert_eq!(
            std::fs::read(mission).ok(),
            before,
            "the mission was changed"
        );
    }
    let _ = std::fs::remove_dir_all(&scratch);
}

/// The live processes whose command line holds `needle` (read from /proc,
/// so no procps is needed; 0 without /proc).
pub fn processes_with(needle: &str) -> usize {
    std::fs::read_dir("/proc")
        .map(|d| {
            d.filter_map(Result::ok)
                .filter(|e| {
                    e.file_name()
                        .to_string_lossy()
                        .chars()
                        .all(|c| c.is_ascii_digit())
                })
                .filter_map(|e| std::fs::read(e.path().join("cmdline")).ok())
                .filter(|c| String::from_utf8_lossy(c).contains(needle))
                .count()
        })
        .unwrap_or(0)
}

/// A number from the input, to keep two runs' scratch directories apart.
fn fastrand_u32(data: &[u8]) -> u32 {
    data.iter().fold(2_166_136_261u32, |h, &b| {
        (h ^ u32::from(b)).wrapping_mul(16_777_619)
    })
}

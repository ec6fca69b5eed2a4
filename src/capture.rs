//! Running a command in process with its standard streams captured: what
//! the Python package (`python/`) calls, so that `missionc.plan(...)` is
//! `missionc plan` itself, with the same checks, JSON and exit codes.
//!
//! While a captured run is under way, everything the command would write to
//! standard output or standard error goes to its buffers (from any thread
//! of the run), a mission named `-` is read from the text given, and no
//! progress bar is drawn. Captured runs are serialised by one lock, since a
//! command's counters (the JSON summary's) are process-wide.

use std::sync::Mutex;

/// The buffers of the run under way, if one is.
static SINK: Mutex<Option<Sink>> = Mutex::new(None);
/// Held for the whole of a captured run.
static RUN: Mutex<()> = Mutex::new(());

#[derive(Default)]
struct Sink {
    stdout: String,
    stderr: String,
    stdin: Option<String>,
}

/// What a captured command did.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Captured {
    /// Its exit code (`EXIT_OK`, `EXIT_INPUT`, `EXIT_USAGE`; 101 for an
    /// internal error).
    pub code: i32,
    /// What it wrote to standard output.
    pub stdout: String,
    /// What it wrote to standard error.
    pub stderr: String,
}

/// Runs the command line `args` (without the program name) in process,
/// capturing its output; `stdin` is the text of a mission named `-`. A
/// command line clap refuses gives its message on `stderr` and
/// `EXIT_USAGE` (`--help` its text on `stdout` and `EXIT_OK`).
pub fn run_captured(args: &[String], stdin: Option<&str>) -> Captured {
    use clap::Parser;
    let _run = RUN.lock().unwrap_or_else(|e| e.into_inner());
    let argv = std::iter::once("missionc".to_string()).chain(args.iter().cloned());
    let cli = match crate::Cli::try_parse_from(argv) {
        Ok(cli) => cli,
        Err(e) => {
            let mut text = e.render().to_string();
            if e.use_stderr() && crate::wants_json(args) {
                text = crate::usage_error_json(&text);
            }
            return if e.use_stderr() {
                Captured {
                    code: crate::EXIT_USAGE,
                    stdout: String::new(),
                    stderr: text,
                }
            } else {
                Captured {
                    code: crate::EXIT_OK,
                    stdout: text,
                    stderr: String::new(),
                }
            };
        }
    };
    if matches!(cli.command, crate::Command::Lsp { .. }) {
        // The server speaks on the process's own stdin and stdout.
        return Captured {
            code: crate::EXIT_USAGE,
            stdout: String::new(),
            stderr: "error: the language server runs as `missionc lsp`, not in process\n"
                .to_string(),
        };
    }
    *lock() = Some(Sink {
        stdin: stdin.map(str::to_string),
        ..Sink::default()
    });
    let code = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| crate::run(cli)))
        .unwrap_or_else(|_| {
            err("error: internal error in missionc (please report it with the input file)\n");
            101
        });
    let sink = lock().take().unwrap_or_default();
    Captured {
        code,
        stdout: sink.stdout,
        stderr: sink.stderr,
    }
}

fn lock() -> std::sync::MutexGuard<'static, Option<Sink>> {
    SINK.lock().unwrap_or_else(|e| e.into_inner())
}

/// Whether a captured run is under way.
pub(crate) fn active() -> bool {
    lock().is_some()
}

/// Writes `text` to standard output, or to the captured run's buffer.
pub(crate) fn out(text: &str) -> std::io::Result<()> {
    use std::io::Write;
    if let Some(s) = lock().as_mut() {
        s.stdout.push_str(text);
        return Ok(());
    }
    let mut out = std::io::stdout().lock();
    out.write_all(text.as_bytes()).and_then(|()| out.flush())
}

/// Writes `text` to standard error, or to the captured run's buffer.
pub(crate) fn err(text: &str) {
    use std::io::Write;
    if let Some(s) = lock().as_mut() {
        s.stderr.push_str(text);
        return;
    }
    let _ = std::io::stderr().lock().write_all(text.as_bytes());
}

/// The captured run's standard input, if one is under way with a text.
pub(crate) fn stdin() -> Option<String> {
    lock().as_ref().and_then(|s| s.stdin.clone())
}

/// Whether standard error is a terminal (never in a captured run).
pub(crate) fn stderr_is_terminal() -> bool {
    use std::io::IsTerminal;
    !active() && std::io::stderr().is_terminal()
}

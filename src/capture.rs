//! Running a command in process with its standard streams captured: what
//! the Python package (`python/`) calls, so that `missionc.plan(...)` is
//! `missionc plan` itself, with the same checks, JSON and exit codes.
//!
//! A captured run has a context of its own ([`crate::ctx::Ctx`]):
//! everything the command would write to standard output or standard error
//! goes to its buffers (from any thread of the run), a mission named `-` is
//! read from the text given, and no progress bar is drawn. Nothing is
//! shared between runs, so several may run at once (from several Python
//! threads).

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
    let cx = crate::ctx::Ctx::captured(
        cli.message_format,
        cli.color,
        cli.root.clone(),
        stdin.map(str::to_string),
    );
    let code = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        crate::run_in(&cx, cli.command)
    }))
    .unwrap_or_else(|_| {
        cx.err("error: internal error in missionc (please report it with the input file)\n");
        101
    });
    let (stdout, stderr) = cx.into_captured();
    Captured {
        code,
        stdout,
        stderr,
    }
}

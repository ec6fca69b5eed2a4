//! The `missionc` command line: reads files, runs the pipeline, prints
//! artefacts and diagnostics, and chooses exit codes (docs/INTERFACES.md).
//! The library crates do no IO; everything that touches files or terminals
//! is here: `cli` (the grammar), `shared` (loading and output), and one file
//! per subcommand under `commands/`.

mod args;
mod capture;
mod cli;
mod commands;
#[cfg(feature = "console")]
mod console;
mod ctx;
mod input;
mod output;
mod paths;
pub mod plot;
pub mod render;
mod replay;
#[cfg(feature = "net")]
mod rosbag;
mod shared;
mod signals;

pub use args::{
    ClockArg, ColorArg, Emit, Format, LearnerArg, PlanFormat, Report, SearchArg, SimFormat,
};
pub use capture::{run_captured, Captured};
pub use cli::{Cli, Command};

/// Exit code: success.
pub const EXIT_OK: i32 = 0;
/// Exit code: the input has errors.
pub const EXIT_INPUT: i32 = 1;
/// Exit code: usage error (unknown flag, missing file).
pub const EXIT_USAGE: i32 = 2;

/// Whether a command line asks for JSON diagnostics (`--message-format
/// json` or `--message-format=json` before any `--`): then even an argument
/// the parser refuses is reported as JSON.
pub fn wants_json<S: AsRef<str>>(args: &[S]) -> bool {
    let args: Vec<&str> = args
        .iter()
        .map(AsRef::as_ref)
        .take_while(|a| *a != "--")
        .collect();
    args.windows(2)
        .any(|w| w[0] == "--message-format" && w[1] == "json")
        || args.contains(&"--message-format=json")
}

/// The JSON lines of a usage error the argument parser found (`rendered`
/// its own text): an `M0701` record, then the closing summary with
/// [`EXIT_USAGE`] (docs/INTERFACES.md).
pub fn usage_error_json(rendered: &str) -> String {
    let message = rendered
        .lines()
        .next()
        .unwrap_or_default()
        .trim_start_matches("error: ")
        .to_string();
    let record = serde_json::json!({
        "severity": "error",
        "code": missionc_diagnostics::Code::CommandFailed.as_str(),
        "message": message,
        "file": null,
        "span": null,
        "labels": [],
        "help": null,
        "rendered": rendered,
    });
    let summary = serde_json::json!({
        "summary": {"errors": 1, "warnings": 0, "exit_code": EXIT_USAGE}
    });
    format!("{record}\n{summary}\n")
}

/// Runs a parsed command line on the process's own streams; returns the
/// exit code.
pub fn run(cli: Cli) -> i32 {
    let cx = ctx::Ctx::process(cli.message_format, cli.color, cli.root.clone());
    run_in(&cx, cli.command)
}

/// Runs `command` in the context `cx`; with `--message-format json` closes
/// with the summary record.
fn run_in(cx: &ctx::Ctx, command: Command) -> i32 {
    let code = match dispatch(cx, command) {
        Ok(code) | Err(ctx::Stop(code)) => code,
    };
    if cx.json() {
        shared::print_summary(cx, code);
    }
    code
}

fn dispatch(cx: &ctx::Ctx, command: Command) -> ctx::Exit {
    match command {
        Command::Check(a) => commands::check::command(cx, a),
        Command::Compile(a) => commands::compile::command(cx, a),
        Command::Plan(a) => commands::plan::command(cx, a),
        Command::Verify(a) => commands::verify::command(cx, a),
        Command::Learn(a) => commands::learn::command(cx, a),
        Command::Simulate(a) => commands::simulate::command(cx, a),
        #[cfg(feature = "console")]
        Command::Console(a) => commands::console::command(cx, a),
        Command::Agent(a) => commands::agent::command(cx, a),
        Command::Launch(a) => commands::launch::command(cx, a),
        Command::Explain(a) => commands::explain::command(cx, a),
        Command::Import(a) => commands::import::command(cx, a),
        Command::Lsp(a) => commands::lsp::command(cx, a),
        Command::Completions(a) => commands::completions::command(cx, a),
    }
}

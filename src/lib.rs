//! The `missionc` command line: reads files, runs the pipeline, prints
//! artefacts and diagnostics, and chooses exit codes (docs/INTERFACES.md).
//! The library crates do no IO; everything that touches files or terminals
//! is here: `cli` (the grammar), `shared` (loading and output), and one file
//! per subcommand under `commands/`.

mod capture;
mod cli;
mod commands;
mod input;
mod output;
pub mod plot;
pub mod render;
mod replay;
mod shared;
#[cfg(feature = "net")]
mod signals;

pub use capture::{run_captured, Captured};
pub use cli::{
    Cli, ClockArg, ColorArg, Command, Emit, Format, LearnerArg, PlanFormat, Report, SearchArg,
    SimFormat,
};
use render::MessageFormat;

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

/// Runs a parsed command line; returns the exit code.
pub fn run(cli: Cli) -> i32 {
    // Every command starts afresh (one process may run several: the Python
    // package, through `capture`).
    input::reset_inputs();
    shared::reset_counters();
    input::set_root(cli.root.clone());
    let fmt = cli.message_format;
    shared::COLOR.store(
        cli.color.colours_stderr(),
        std::sync::atomic::Ordering::Relaxed,
    );
    shared::JSON_ERRORS.store(
        fmt == MessageFormat::Json,
        std::sync::atomic::Ordering::Relaxed,
    );
    let code = match cli.command {
        Command::Check(a) => commands::check::command(fmt, a),
        Command::Compile(a) => commands::compile::command(fmt, a),
        Command::Plan(a) => commands::plan::command(fmt, a),
        Command::Verify(a) => commands::verify::command(fmt, a),
        Command::Learn(a) => commands::learn::command(fmt, a),
        Command::Simulate(a) => commands::simulate::command(fmt, a),
        #[cfg(feature = "net")]
        Command::Agent {
            file,
            agent,
            listen,
            connect,
            timeout_ms,
            faults,
            crash_after,
            rejoin,
            clock,
            human_topic,
            report,
            format,
        } => commands::agent::run(
            fmt,
            &file,
            commands::agent::AgentArgs {
                agent: &agent,
                listen: &listen,
                connect: &connect,
                timeout_ms,
                faults,
                crash_after,
                rejoin,
                clock,
                human_topic,
                report: report.as_deref(),
                format,
            },
        ),
        #[cfg(feature = "net")]
        Command::Launch {
            file,
            run,
            timeout_ms,
            faults,
            clock,
            stats,
        } => commands::launch::run(
            fmt,
            &file,
            commands::launch::LaunchArgs {
                outputs: commands::simulate::Outputs::of(&run),
                format: run.format,
                timeout_ms,
                faults,
                clock,
                stats,
            },
        ),
        #[cfg(not(feature = "net"))]
        Command::Agent { .. } | Command::Launch { .. } => crate::shared::usage_error(
            "this build of missionc has no distributed run (built without the `net` feature)",
        ),
        Command::Explain(a) => commands::explain::command(a),
        Command::Lsp(a) => commands::lsp::command(a),
        Command::Completions(a) => commands::completions::command(a),
    };
    if fmt == MessageFormat::Json {
        shared::print_summary(code);
    }
    code
}

//! The command line's grammar (clap): the global flags and the
//! subcommands, each with the flags its command file defines; the value
//! types several commands share are in `args.rs`.

use crate::args::ColorArg;
use crate::render::MessageFormat;
use clap::{Parser, Subcommand};
use std::path::PathBuf;

/// missionc: compiler, verifier and runtime for human-in-the-loop planning of
/// multi-agent robot missions under hard and soft MITL specifications.
#[derive(Parser, Debug)]
#[command(name = "missionc", version, about, max_term_width = 100)]
pub struct Cli {
    /// How diagnostics are printed on stderr.
    #[arg(long, global = true, value_enum, default_value_t = MessageFormat::Human)]
    pub message_format: MessageFormat,
    /// Colours in diagnostics: `auto` colours a terminal unless `NO_COLOR`
    /// is set, or anything when `CLICOLOR_FORCE` or `FORCE_COLOR` is.
    #[arg(long, global = true, value_enum, default_value_t = ColorArg::Auto)]
    pub color: ColorArg,
    /// The file-access root: every file a mission names (maps, images,
    /// operator scripts) must lie inside it; default: the mission file's
    /// directory. A path that leaves it is M0318.
    #[arg(long, global = true, value_name = "DIR")]
    pub root: Option<PathBuf>,
    /// The command.
    #[command(subcommand)]
    pub command: Command,
}

/// The subcommands.
#[derive(Subcommand, Debug)]
pub enum Command {
    /// Parse and check mission files; print diagnostics.
    Check(crate::commands::check::CheckArgs),
    /// Print an artefact of the pipeline.
    Compile(crate::commands::compile::CompileArgs),
    /// The least-violating plan of each agent (Problem 1).
    Plan(crate::commands::plan::PlanArgs),
    /// One step of Algorithm 2: learn h from the run a human steered, re-plan.
    Learn(crate::commands::learn::LearnArgs),
    /// Prove with z3 that no bounded human input breaks the hard
    /// specification (docs/SEMANTICS.md §11), or give a counterexample.
    Verify(crate::commands::verify::VerifyArgs),
    /// Run the embedded multi-agent simulation; print the Table-II summary.
    Simulate(crate::commands::simulate::SimulateArgs),
    /// Run the mission on the wall clock and serve a local page from which a
    /// person steers agents, watching κ, the shield and the learned h.
    #[cfg(feature = "console")]
    Console(crate::commands::console::ConsoleArgs),
    /// Run one agent of the mission as its own process, talking to the other
    /// agents' processes over zenoh (`launch` starts them all).
    Agent(crate::commands::agent::AgentArgs),
    /// Run every agent as its own process (`missionc agent`) over zenoh on
    /// loopback; print the same summary and trace as `simulate`.
    Launch(crate::commands::launch::LaunchArgs),
    /// Write a `.mission` from another tool's files (MovingAI benchmark maps
    /// and scenarios).
    Import(crate::commands::import::ImportArgs),
    /// Print the long explanation of a diagnostic code, with an example.
    Explain(crate::commands::explain::ExplainArgs),
    /// Print a shell completion script (for example
    /// `missionc completions bash > ~/.local/share/bash-completion/completions/missionc`).
    Completions(crate::commands::completions::CompletionsArgs),
    /// Run the language server (LSP over stdin/stdout) for editors.
    Lsp(crate::commands::lsp::LspArgs),
}

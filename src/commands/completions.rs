//! `missionc completions SHELL`: the shell completion script (clap_complete).

use crate::ctx::{Ctx, Exit};
use crate::shared::write_output;
use clap::CommandFactory;

/// The flags of `missionc completions` (its `--help`; the subcommand's own line
/// is the doc comment of `Command::Completions`).
#[derive(clap::Args, Debug)]
pub struct CompletionsArgs {
    /// The shell.
    #[arg(value_enum)]
    pub shell: clap_complete::Shell,
}

/// Runs the subcommand.
pub(crate) fn command(cx: &Ctx, a: CompletionsArgs) -> Exit {
    completions(cx, a.shell)
}

pub(crate) fn completions(cx: &Ctx, shell: clap_complete::Shell) -> Exit {
    let mut cmd = crate::Cli::command();
    let mut script = Vec::new();
    clap_complete::generate(shell, &mut cmd, "missionc", &mut script);
    write_output(cx, &None, &String::from_utf8_lossy(&script))
}

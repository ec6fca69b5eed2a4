//! `missionc completions SHELL`: the shell completion script (clap_complete).

use crate::shared::write_output;
use clap::CommandFactory;

pub(crate) fn completions(shell: clap_complete::Shell) -> i32 {
    let mut cmd = crate::Cli::command();
    let mut script = Vec::new();
    clap_complete::generate(shell, &mut cmd, "missionc", &mut script);
    write_output(&None, &String::from_utf8_lossy(&script))
}

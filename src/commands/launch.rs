//! `missionc launch`: starts one `missionc agent` process per agent of the
//! mission on loopback and gathers their traces into `simulate`'s. Its
//! flags are here in every build; the run itself (`net.rs`) only with the
//! `net` feature, and a build without it says it has none.

use crate::args::{ClockArg, FaultArgs, RunOutputs, SessionArgs};
use crate::ctx::{Ctx, Exit};
use clap::Args;
use std::path::PathBuf;

#[cfg(feature = "net")]
mod net;

/// `missionc launch`'s flags.
#[derive(Args, Debug)]
pub struct LaunchArgs {
    /// Mission file.
    pub file: PathBuf,
    /// Where the run goes, as for `simulate`.
    #[command(flatten)]
    pub run: RunOutputs,
    /// How the processes find and wait for each other.
    #[command(flatten)]
    pub session: SessionArgs,
    /// Messages each agent drops or holds back, for fault tests.
    #[command(flatten)]
    pub faults: FaultArgs,
    /// For fault tests: agent AGENT's process exits at once, as if
    /// killed, after its step K.
    #[arg(long, value_name = "AGENT:K")]
    pub crash_after: Option<String>,
    /// The clock of the run: `shared` repeats `simulate` exactly.
    #[arg(long, value_enum, default_value_t = ClockArg::Shared)]
    pub clock: ClockArg,
    /// Print each agent's message counts and rate to stderr.
    #[arg(long)]
    pub stats: bool,
}

/// Runs `missionc launch`.
pub(crate) fn command(cx: &Ctx, a: LaunchArgs) -> Exit {
    #[cfg(feature = "net")]
    return net::run(cx, &a);
    #[cfg(not(feature = "net"))]
    {
        let _ = a;
        Err(crate::shared::usage_error(cx, super::NO_NET))
    }
}

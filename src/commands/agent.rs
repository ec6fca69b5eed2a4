//! `missionc agent`: runs one agent of the mission as its own process,
//! talking to the other agents' processes over zenoh (docs/DISTRIBUTED.md).
//! Its flags are here in every build; the run itself (`net.rs`) only with
//! the `net` feature, and a build without it says it has none.

use crate::args::{ClockArg, FaultArgs, SessionArgs};
use crate::ctx::{Ctx, Exit};
use crate::SimFormat;
use clap::Args;
use std::path::PathBuf;

#[cfg(feature = "net")]
mod net;
#[cfg(feature = "net")]
mod tls;
#[cfg(feature = "net")]
pub(crate) use net::{mission_key, offset_text, zenoh_config};
#[cfg(feature = "net")]
pub(crate) use tls::{check_secure_endpoints, read_tls};

/// `missionc agent`'s flags.
#[derive(Args, Debug)]
pub struct AgentArgs {
    /// Mission file.
    pub file: PathBuf,
    /// The agent this process runs.
    #[arg(long)]
    pub agent: String,
    /// A zenoh endpoint to listen on, such as `tcp/127.0.0.1:7447`
    /// (repeatable).
    #[arg(long)]
    pub listen: Vec<String>,
    /// Another agent's endpoint to connect to (repeatable; multicast
    /// scouting is off).
    #[arg(long)]
    pub connect: Vec<String>,
    /// How the processes find and wait for each other.
    #[command(flatten)]
    pub session: SessionArgs,
    /// Messages dropped or held back, for fault tests.
    #[command(flatten)]
    pub faults: FaultArgs,
    /// For fault tests: exit at once, as if killed, after step K.
    #[arg(long, value_name = "K")]
    pub crash_after: Option<u64>,
    /// This agent's process was restarted: ask the running agents to
    /// take it back and resume from the state it last published.
    #[arg(long)]
    pub rejoin: bool,
    /// The clock every agent of the run uses.
    #[arg(long, value_enum, default_value_t = ClockArg::Shared)]
    pub clock: ClockArg,
    /// Take the human's input from the topic
    /// `missionc/<run>/human/<agent>` (text such as `0.5, 0`, held
    /// until the next), as well as from the mission's script.
    #[arg(long)]
    pub human_topic: bool,
    /// Write the agent's trace for `launch` to this file instead of
    /// printing its summary.
    #[arg(long)]
    pub report: Option<PathBuf>,
    /// What stdout gets: the agent's summary, or its trace as JSON or CSV.
    #[arg(long, value_enum, default_value_t = SimFormat::Text)]
    pub format: SimFormat,
}

/// Runs `missionc agent`.
pub(crate) fn command(cx: &Ctx, a: AgentArgs) -> Exit {
    #[cfg(feature = "net")]
    return net::run(cx, &a);
    #[cfg(not(feature = "net"))]
    {
        let _ = a;
        Err(crate::shared::usage_error(cx, super::NO_NET))
    }
}

//! The flags and values several subcommands share (`--color`, a run's
//! outputs, faults, clocks, formats), beside the grammar (`cli.rs`) and
//! below the commands that read them.

use clap::{Args, ValueEnum};
use std::path::PathBuf;

/// `--color`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum ColorArg {
    /// On a terminal, unless `NO_COLOR`; always with `CLICOLOR_FORCE`/`FORCE_COLOR`.
    Auto,
    /// Always.
    Always,
    /// Never.
    Never,
}

impl ColorArg {
    /// Whether stderr gets colours, `terminal` whether it is one.
    pub fn colours_stderr(self, terminal: bool) -> bool {
        let set = |v: &str| std::env::var_os(v).is_some_and(|x| !x.is_empty() && x != "0");
        match self {
            ColorArg::Always => true,
            ColorArg::Never => false,
            ColorArg::Auto => {
                if set("CLICOLOR_FORCE") || set("FORCE_COLOR") {
                    true
                } else {
                    terminal && std::env::var_os("NO_COLOR").is_none()
                }
            }
        }
    }
}

/// Where a run's trace goes and what stdout gets (`simulate`, `launch`).
#[derive(Args, Debug)]
pub struct RunOutputs {
    /// Write the trace here: CSV when the name ends in `.csv`, else JSON.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Draw the workspace, plans and trajectories to this SVG file.
    #[arg(long)]
    pub plot: Option<PathBuf>,
    /// Write a self-contained page that replays the run in a browser.
    #[arg(long)]
    pub html: Option<PathBuf>,
    /// Write the run as a rosbag2 directory (MCAP): each agent's
    /// `/<agent>/pose`, `/<agent>/plan` and `/<agent>/events`, as
    /// `--ros2` publishes them.
    #[arg(long, value_name = "DIR")]
    pub rosbag: Option<PathBuf>,
    /// What stdout gets: the summary (`text`), or the trace as JSON or
    /// CSV (one row per agent and sample: t, agent, x…, region, u_r…,
    /// u_h…, kappa).
    #[arg(long, value_enum, default_value_t = SimFormat::Text)]
    pub format: SimFormat,
}

/// How a distributed run's processes find and wait for each other
/// (`agent`, `launch`).
#[derive(Args, Debug, Clone)]
pub struct SessionArgs {
    /// Milliseconds without a message after which another agent is lost
    /// (a static obstacle where it was last seen): zenoh's lease.
    #[arg(long, default_value_t = 3000)]
    pub timeout_ms: u64,
    /// Milliseconds to wait at the start for every other agent (default:
    /// 20 s and 250 ms per agent).
    #[arg(long, value_name = "MS")]
    pub join_ms: Option<u64>,
    /// A zenoh configuration file (zenoh's own JSON5: mode, routers,
    /// transports, …) to start each session from; the endpoints given or
    /// picked still win, and the lease is `--timeout-ms`.
    #[arg(long, value_name = "FILE")]
    pub zenoh_config: Option<std::path::PathBuf>,
    /// Mutual TLS and access control (QUIC endpoints only): DIR holds
    /// `ca.pem`, the authority that signed every member's certificate,
    /// and `<agent>.pem` and `<agent>.key`, each agent's certificate
    /// (whose common name is the agent's name) and key; a peer may then
    /// publish only on its own agent's keys.
    #[arg(long, value_name = "DIR")]
    pub tls: Option<std::path::PathBuf>,
    /// Be seen by ROS 2 (rmw_zenoh): each agent is the node
    /// `missionc_<agent>` publishing `/<agent>/pose` (PoseStamped),
    /// `/<agent>/plan` (Path) and `/<agent>/events` (String), and with
    /// `--human-topic` taking `/<agent>/cmd_vel` (Twist) and `/<agent>/joy`
    /// (Joy) as human input.
    #[arg(long)]
    pub ros2: bool,
    /// The ROS 2 domain of `--ros2` (default: `ROS_DOMAIN_ID`, else 0).
    #[arg(long, value_name = "ID")]
    pub ros_domain: Option<u32>,
    /// The run's id, in every key and message: agents of another run are
    /// ignored (default for `agent`: the mission's name, or the file's
    /// stem; for `launch`: that and a random suffix, new every launch).
    #[arg(long = "run", value_name = "ID")]
    pub run_id: Option<String>,
    /// The wall clock is refused when a peer's system clock is certainly
    /// further than this many milliseconds from this process's (measured
    /// by round trip at join; synchronise the machines' clocks).
    #[arg(long, default_value_t = 100, value_name = "MS")]
    pub max_skew_ms: u64,
}

/// Faults a distributed run's processes inject into what they send
/// (`agent`, `launch`), for tests.
#[derive(Args, Debug, Clone, Copy)]
pub struct FaultArgs {
    /// For fault tests: drop this fraction of the messages sent.
    #[arg(long, default_value_t = 0.0)]
    pub drop: f64,
    /// For fault tests: hold back this fraction of the messages sent for
    /// `--delay-ms`, so that they arrive late and out of order.
    #[arg(long, default_value_t = 0.0)]
    pub late: f64,
    /// How long `--late` holds a message back.
    #[arg(long, default_value_t = 50, value_name = "MS")]
    pub delay_ms: u64,
}

#[cfg_attr(not(feature = "net"), allow(dead_code))] // used by `agent` and `launch`
impl FaultArgs {
    /// The fault fractions are fractions, and the delay is below a minute.
    pub(crate) fn check(&self) -> Result<(), String> {
        if !(0.0..1.0).contains(&self.drop) {
            return Err("`--drop` is a fraction in [0, 1)".into());
        }
        if !(0.0..=1.0).contains(&self.late) {
            return Err("`--late` is a fraction in [0, 1]".into());
        }
        if self.delay_ms > MAX_DELAY_MS {
            return Err(format!("`--delay-ms` is at most {MAX_DELAY_MS}"));
        }
        Ok(())
    }
}

use missionc_diagnostics::limits::MAX_DELAY_MS;

#[cfg_attr(not(feature = "net"), allow(dead_code))] // used by `agent` and `launch`
impl ClockArg {
    /// The value's name on the command line.
    pub(crate) fn name(self) -> &'static str {
        match self {
            ClockArg::Shared => "shared",
            ClockArg::Wall => "wall",
        }
    }
}

/// Artefacts of `compile --emit`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum Emit {
    /// The syntax tree.
    Ast,
    /// The normalised MITL subformulas and their classes.
    Mitl,
    /// The weighted transition system.
    Wts,
    /// The timed automata with hybrid distance.
    Tahd,
    /// The product automaton.
    Product,
}

/// `--search`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum SearchArg {
    /// The exact search of docs/SEMANTICS.md §5.
    Exact,
    /// The paper's dijkstraHD (Algorithm 1).
    Paper,
}

/// `--learner`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum LearnerArg {
    /// Parametric search on the lower envelope of Cost*(h).
    Exact,
    /// Algorithm 2 as written: h = 0, δ, …, 1.
    Grid,
}

/// Output formats.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum Format {
    /// Human-readable text.
    Text,
    /// Graphviz DOT.
    Dot,
    /// JSON.
    Json,
    /// UPPAAL 4.x XML (`--emit tahd` only).
    Uppaal,
}

/// The output format of `plan`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum PlanFormat {
    /// Human-readable table.
    Text,
    /// JSON.
    Json,
    /// CSV, one row per step: agent, step, region, time, dc, dd, dh, the
    /// region centre's coordinates.
    Csv,
    /// YAML waypoints: per agent, the poses of the region centres in order.
    Waypoints,
}

/// The clock of a distributed run (`agent`, `launch`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum ClockArg {
    /// Rounds of simulated time, the agents in turn: the run is
    /// `simulate`'s.
    Shared,
    /// Each agent at `dt` of real time on the latest states received,
    /// entering a region only once every other agent granted its claim.
    Wall,
}

/// The output format of `simulate`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum SimFormat {
    /// The Table-II summary.
    Text,
    /// The trace, JSON.
    Json,
    /// The trace's samples, CSV.
    Csv,
}

/// The output format of a report (`plan`, `learn`, `simulate`, `verify`):
/// no DOT, so `--help` lists only what works.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum Report {
    /// Human-readable text.
    Text,
    /// JSON.
    Json,
}

//! One missionc agent per process: the messages of a distributed run
//! ([`wire`]), what an agent has received ([`inbox`]) and their transport
//! over zenoh ([`peers`]). The run itself is the runtime's
//! (`missionc_runtime::sim::simulate_as`).

mod claims;
pub mod clocks;
mod config;
mod faults;
pub mod human;
pub mod inbox;
pub mod peers;
mod presence;
mod protocol;
pub mod ros;
pub mod secure;
pub mod wire;

pub use config::{check_endpoints, check_zenoh_config, default_join, Crash};
pub use peers::{check_run, Counts, Options, ZenohPeers, MAX_RUN_ID_CHARS};

/// zenoh's own log on stderr when `RUST_LOG` is set (such as
/// `RUST_LOG=zenoh=debug`, to see a link that does not come up or an
/// access-control denial); nothing otherwise. Not on stdout, which holds
/// the agent's summary or trace.
pub fn zenoh_log_from_env() {
    if let Ok(filter) = tracing_subscriber::EnvFilter::try_from_default_env() {
        let _ = tracing_subscriber::fmt()
            .with_env_filter(filter)
            .with_writer(std::io::stderr)
            .with_ansi(std::io::IsTerminal::is_terminal(&std::io::stderr()))
            .try_init();
    }
}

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
pub mod wire;

pub use config::{check_endpoints, check_zenoh_config, default_join, Crash};
pub use peers::{check_run, Counts, Options, ZenohPeers, MAX_RUN_ID_CHARS};

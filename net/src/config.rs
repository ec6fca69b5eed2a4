//! How an agent process reaches the others: its options and the zenoh
//! session they open. Below the transport (`peers.rs`), fault injection
//! (`faults.rs`) and the human input topic (`human.rs`), which all read it.

use std::time::Duration;
use zenoh::Wait;

/// How an agent process reaches the others.
#[derive(Clone, Debug)]
pub struct Options {
    /// Endpoints to listen on (`tcp/127.0.0.1:7447`).
    pub listen: Vec<String>,
    /// Endpoints of other agents to connect to.
    pub connect: Vec<String>,
    /// A peer silent this long is lost.
    pub timeout: Duration,
    /// How long a state is waited for before it is asked for again (the
    /// first wait; each next one half as long again, up to the heartbeat).
    pub resend: Duration,
    /// How long to wait for every agent at the start.
    pub join: Duration,
    /// Fault injection for tests: drop this fraction of outgoing messages
    /// (a fixed generator, so runs repeat).
    pub drop: f64,
    /// Fault injection for tests: hold back this fraction of outgoing
    /// messages for [`Options::delay`], so that they arrive late and out of
    /// order.
    pub late: f64,
    /// How long a late message is held back.
    pub delay: Duration,
    /// Fault injection for tests: the process ends, as if killed, right
    /// after publishing a step (`missionc agent --crash-after`).
    pub crash: Option<Crash>,
}

/// A crash injected for tests: after publishing step `after`, `exit` is
/// called (the binary's: it ends the process with 137, as a kill does). The
/// library never ends a process itself.
#[derive(Clone, Copy, Debug)]
pub struct Crash {
    /// The last step published.
    pub after: u64,
    /// Ends the process.
    pub exit: fn() -> !,
}

impl Default for Options {
    fn default() -> Options {
        Options {
            listen: Vec::new(),
            connect: Vec::new(),
            timeout: Duration::from_secs(3),
            resend: Duration::from_millis(20),
            join: Duration::from_secs(20),
            drop: 0.0,
            late: 0.0,
            delay: Duration::from_millis(50),
            crash: None,
        }
    }
}

/// A zenoh session in peer mode on the given endpoints, multicast
/// scouting off.
pub(crate) fn session(listen: &[String], connect: &[String]) -> Result<zenoh::Session, String> {
    let mut config = zenoh::Config::default();
    let set = |c: &mut zenoh::Config, key: &str, value: &str| {
        c.insert_json5(key, value)
            .map_err(|e| format!("zenoh configuration `{key}`: {e}"))
    };
    set(&mut config, "mode", "\"peer\"")?;
    set(&mut config, "scouting/multicast/enabled", "false")?;
    set(&mut config, "listen/endpoints", &endpoints(listen))?;
    set(&mut config, "connect/endpoints", &endpoints(connect))?;
    zenoh::open(config)
        .wait()
        .map_err(|e| format!("cannot open a zenoh session: {e}"))
}

/// A JSON5 list of endpoints (serde_json's quoting: JSON is JSON5).
fn endpoints(list: &[String]) -> String {
    serde_json::to_string(list).unwrap_or_else(|_| "[]".into())
}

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
    /// first wait; each next one half as long again, up to [`Options::longest_wait`]).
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
    /// A zenoh configuration (zenoh's own JSON5, `--zenoh-config`): the
    /// session starts from it instead of the defaults (peer mode,
    /// multicast scouting off); the endpoints given still win, and the
    /// lease is `timeout`.
    pub zenoh: Option<String>,
    /// Mutual TLS and access control (`--tls`): the session listens and
    /// connects on QUIC only, and admits from each peer what its
    /// certificate's name allows ([`crate::secure`]).
    pub tls: Option<crate::secure::Tls>,
    /// The agent as a ROS 2 node on rmw_zenoh's keys (`--ros2`,
    /// [`crate::ros`]).
    pub ros2: Option<crate::ros::RosOptions>,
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

/// How long a process waits for every agent at the start unless told
/// (`--join-ms`): 20 s, and 250 ms more per agent (each process builds
/// every agent's models before it says hello, and on a shared machine the
/// processes of a large run start one after another).
pub fn default_join(agents: usize) -> Duration {
    Duration::from_secs(20) + Duration::from_millis(250).saturating_mul(agents as u32)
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
            zenoh: None,
            tls: None,
            ros2: None,
        }
    }
}

/// A zenoh session in peer mode on the given endpoints, multicast
/// scouting off. Each endpoint is first read as zenoh's own
/// [`EndPoint`](zenoh::config::EndPoint), so a malformed one is refused
/// with its name before any session opens; the values then reach zenoh's
/// configuration through its stable API (`insert_json5` of zenoh's types
/// serialised by serde: zenoh 1.x keeps typed setters behind `unstable`).
pub(crate) fn session(
    listen: &[String],
    connect: &[String],
    lease: Option<Duration>,
    base: Option<&str>,
    tls: Option<&crate::secure::Tls>,
) -> Result<zenoh::Session, String> {
    let mut c = match base {
        Some(text) => configured(text, listen, connect)?,
        None => config(listen, connect)?,
    };
    if let Some(tls) = tls {
        crate::secure::apply(&mut c, tls)?;
    }
    if let Some(lease) = lease {
        // zenoh's lease: a session silent this long is closed, and its
        // liveliness tokens go (presence.rs).
        c.insert_json5(
            "transport/link/tx/lease",
            &(lease.as_millis().max(1) as u64).to_string(),
        )
        .map_err(|e| format!("zenoh configuration `transport/link/tx/lease`: {e}"))?;
    }
    zenoh::open(c)
        .wait()
        .map_err(|e| format!("cannot open a zenoh session: {e}"))
}

/// The configuration [`session`] opens.
pub(crate) fn config(listen: &[String], connect: &[String]) -> Result<zenoh::Config, String> {
    let listen = endpoints(listen)?;
    let connect = endpoints(connect)?;
    let mut config = zenoh::Config::default();
    let mut set = |key: &str, value: serde_json::Value| {
        config
            .insert_json5(key, &value.to_string())
            .map_err(|e| format!("zenoh configuration `{key}`: {e}"))
    };
    let peer = serde_json::to_value(zenoh::config::WhatAmI::Peer).map_err(|e| e.to_string())?;
    set("mode", peer)?;
    set("scouting/multicast/enabled", serde_json::Value::Bool(false))?;
    // No links but the ones given: gossip would have every peer connect
    // to every peer it hears of, so that two links race between a pair,
    // and with dozens of agents the data of one pair stopped flowing.
    set("scouting/gossip/enabled", serde_json::Value::Bool(false))?;
    set("listen/endpoints", listen)?;
    set("connect/endpoints", connect)?;
    Ok(config)
}

/// A configuration read from zenoh's JSON5 `text` (`--zenoh-config`),
/// with the endpoints given, if any, in place of its own.
pub(crate) fn configured(
    text: &str,
    listen: &[String],
    connect: &[String],
) -> Result<zenoh::Config, String> {
    let mut config = zenoh::Config::from_json5(text)
        .map_err(|e| format!("the zenoh configuration is not one zenoh reads: {e}"))?;
    for (key, list) in [("listen/endpoints", listen), ("connect/endpoints", connect)] {
        if !list.is_empty() {
            config
                .insert_json5(key, &endpoints(list)?.to_string())
                .map_err(|e| format!("zenoh configuration `{key}`: {e}"))?;
        }
    }
    Ok(config)
}

/// Whether a zenoh configuration's text is one zenoh reads (for the
/// command line's usage errors, before any session opens).
pub fn check_zenoh_config(text: &str) -> Result<(), String> {
    configured(text, &[], &[]).map(|_| ())
}

/// Whether every endpoint of `list` is one zenoh reads, or the message
/// about the first that is not (for the command line's usage errors).
pub fn check_endpoints(list: &[String]) -> Result<(), String> {
    endpoints(list).map(|_| ())
}

/// The endpoints given, each read as zenoh's [`zenoh::config::EndPoint`],
/// as the JSON list zenoh's configuration takes.
fn endpoints(list: &[String]) -> Result<serde_json::Value, String> {
    let typed: Vec<zenoh::config::EndPoint> = list
        .iter()
        .map(|e| {
            if e.starts_with("tls/") {
                return Err(format!("`{e}`: the `tls/` transport is not built (zenoh 1.10's TLS-over-TCP link drops under load, eclipse-zenoh/zenoh issue 2557); use `quic/`, the same TLS 1.3 with mutual authentication, with `--tls DIR`"));
            }
            e.parse().map_err(|_| {
                format!("`{e}` is not a zenoh endpoint: write one as PROTOCOL/ADDRESS, such as `tcp/127.0.0.1:7447`")
            })
        })
        .collect::<Result<_, _>>()?;
    serde_json::to_value(typed).map_err(|e| e.to_string())
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn a_zenoh_configuration_file_is_the_base_and_the_endpoints_given_win() {
        let text = r#"{ mode: "peer", scouting: { multicast: { enabled: false } },
                       listen: { endpoints: ["tcp/127.0.0.1:9000"] },
                       transport: { link: { tx: { keep_alive: 8 } } } }"#;
        let c = configured(text, &["tcp/127.0.0.1:7447".to_string()], &[]).unwrap();
        let get = |k: &str| -> serde_json::Value {
            serde_json::from_str(&c.get_json(k).unwrap()).unwrap()
        };
        assert_eq!(
            get("listen/endpoints"),
            serde_json::json!(["tcp/127.0.0.1:7447"])
        );
        assert_eq!(get("transport/link/tx/keep_alive"), serde_json::json!(8));
        assert!(check_zenoh_config("{ mode: ").is_err());
        assert!(check_zenoh_config("{ no_such_key: 1 }").is_err());
    }

    #[test]
    fn the_configuration_holds_the_endpoints_given_and_refuses_a_malformed_one() {
        let c = config(
            &["tcp/127.0.0.1:7447".to_string()],
            &[
                "tcp/127.0.0.1:7448".to_string(),
                "tcp/[::1]:7449".to_string(),
            ],
        )
        .unwrap();
        let get = |k: &str| -> serde_json::Value {
            serde_json::from_str(&c.get_json(k).unwrap()).unwrap()
        };
        assert_eq!(get("mode"), serde_json::json!("peer"));
        assert_eq!(get("scouting/multicast/enabled"), serde_json::json!(false));
        assert_eq!(
            get("listen/endpoints"),
            serde_json::json!(["tcp/127.0.0.1:7447"])
        );
        assert_eq!(
            get("connect/endpoints"),
            serde_json::json!(["tcp/127.0.0.1:7448", "tcp/[::1]:7449"])
        );
        let bad = config(&["127.0.0.1:7447".to_string()], &[]).unwrap_err();
        assert!(
            bad.contains("`127.0.0.1:7447` is not a zenoh endpoint"),
            "{bad}"
        );
    }
}

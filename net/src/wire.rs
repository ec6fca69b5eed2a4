//! The messages agents exchange, serde-encoded with postcard (exact
//! floating point, infinities included), each with the format's version,
//! the sender and its sequence number.

use missionc_runtime::sim::{Resume, Snapshot};
use serde::{Deserialize, Serialize};

/// The message format's version; a message of another version is refused.
pub const VERSION: u16 = 8;

pub use missionc_diagnostics::limits::MAX_NET_MESSAGE_BYTES;

/// The tag of run id `run` that every message carries (FNV-1a, 64 bits:
/// the same in every process and build).
pub fn run_tag(run: &str) -> u64 {
    run.bytes().fold(0xcbf2_9ce4_8422_2325, |h, b| {
        (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3)
    })
}

/// One message.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Envelope {
    /// [`VERSION`] of the sender.
    pub version: u16,
    /// The sender's run ([`run_tag`] of its run id): a message of another
    /// run is refused.
    pub run: u64,
    /// The sender's mission index.
    pub from: u32,
    /// The sender's count of messages (a resent message keeps its number).
    pub seq: u64,
    /// What it says.
    pub body: Body,
}

/// What a message says.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum Body {
    /// The sender is up and listening (sent until every agent is heard).
    Hello {
        /// Its process was restarted and asks to rejoin the run.
        rejoin: bool,
        /// Which start of the process this is (a rejoin's is new each
        /// time; a first start's is 0).
        incarnation: u64,
        /// When the process was ready (milliseconds since the Unix epoch):
        /// a wall-clock run starts shortly after the last agent was.
        ready_ms: u64,
        /// An answer to another's hello (not answered again).
        answer: bool,
    },
    /// In a wall-clock run: the sender's latest state (after its tick
    /// `k`), its claim on a region and the claims it grants.
    Live {
        /// The tick.
        k: u64,
        /// The state.
        snapshot: Box<Snapshot>,
        /// The region it claims, with the claim's stamp (a Lamport clock).
        claim: Option<(u32, u64)>,
        /// The claims it grants: (agent, stamp, the tick since which the
        /// sender has been out of the claimed region, 0 if never in it).
        grants: Vec<(u32, u64, u64)>,
    },
    /// The sender's state after its step `k`.
    State {
        /// The step.
        k: u64,
        /// The state.
        snapshot: Box<Snapshot>,
        /// From the leader (the lowest-numbered agent still in the run):
        /// the lost agents it readmits, who return in round `k + 1`.
        readmit: Vec<u32>,
    },
    /// From the leader to returning agents `to`: the state of the run at
    /// the start of the round they return in.
    Resume {
        /// The agents it is for.
        to: Vec<u32>,
        /// The state.
        state: Box<Resume>,
        /// On the wall clock, when its tick 0 was (ms since the Unix
        /// epoch); 0 on the shared clock.
        epoch_ms: u64,
    },
    /// The sender's run ended after step `k`.
    Bye {
        /// The last step.
        k: u64,
    },
    /// The sender has waited a while for agent `of`'s state after step
    /// `k`: `of` sends it again (or its bye, if it ended before `k`).
    Want {
        /// The agent asked.
        of: u32,
        /// The step.
        k: u64,
    },
}

/// Why bytes are not a message.
#[derive(Clone, Debug, PartialEq)]
pub enum DecodeError {
    /// Over [`MAX_NET_MESSAGE_BYTES`].
    TooLarge(usize),
    /// Not a message of this format.
    Malformed(String),
    /// A message of another version.
    Version(u16),
}

impl std::fmt::Display for DecodeError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            DecodeError::TooLarge(n) => {
                write!(
                    f,
                    "a message of {n} bytes, more than {MAX_NET_MESSAGE_BYTES}"
                )
            }
            DecodeError::Malformed(e) => write!(f, "a malformed message: {e}"),
            DecodeError::Version(v) => {
                write!(f, "a message of format version {v}, not {VERSION}")
            }
        }
    }
}

/// The bytes of a message.
pub fn encode(e: &Envelope) -> Vec<u8> {
    // Encoding into a vector fails only for types serde cannot express.
    postcard::to_stdvec(e).unwrap_or_default()
}

/// The message in `bytes`.
pub fn decode(bytes: &[u8]) -> Result<Envelope, DecodeError> {
    if bytes.len() > MAX_NET_MESSAGE_BYTES {
        return Err(DecodeError::TooLarge(bytes.len()));
    }
    // The version comes first: read it alone, so a future format that
    // changes the rest is refused by its number, not as garbage.
    let (version, _): (u16, _) =
        postcard::take_from_bytes(bytes).map_err(|e| DecodeError::Malformed(e.to_string()))?;
    if version != VERSION {
        return Err(DecodeError::Version(version));
    }
    postcard::from_bytes(bytes).map_err(|e| DecodeError::Malformed(e.to_string()))
}

/// What an agent process reports to `missionc launch` at its end (a file,
/// in this encoding).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Report {
    /// [`VERSION`].
    pub version: u16,
    /// The agent's mission index.
    pub agent: u32,
    /// Its own trace.
    pub trace: missionc_runtime::sim::AgentTrace,
    /// When the run stopped.
    pub end: f64,
    /// The agents it lost (by mission index).
    pub lost: Vec<u32>,
    /// Its copies of the agents it lost, in `lost`'s order, as it last
    /// saw them (their regions, costs and end; no samples), for `launch`
    /// to report an agent whose process left no trace.
    pub seen: Vec<missionc_runtime::sim::AgentTrace>,
    /// Messages: sent, dropped by fault injection, received, duplicates,
    /// refused, and of those sent the wants.
    pub counts: [u64; 7],
    /// Wall-clock seconds of the run (after the join).
    pub seconds: f64,
    /// The peer whose clock was certainly furthest off, with its offset
    /// and the measurement's uncertainty (µs; [`crate::clocks`]).
    pub clock: Option<(u32, i64, u64)>,
}

/// The bytes of a report.
pub fn encode_report(r: &Report) -> Vec<u8> {
    postcard::to_stdvec(r).unwrap_or_default()
}

/// The report in `bytes`.
pub fn decode_report(bytes: &[u8]) -> Result<Report, DecodeError> {
    let (version, _): (u16, _) =
        postcard::take_from_bytes(bytes).map_err(|e| DecodeError::Malformed(e.to_string()))?;
    if version != VERSION {
        return Err(DecodeError::Version(version));
    }
    postcard::from_bytes(bytes).map_err(|e| DecodeError::Malformed(e.to_string()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn messages_round_trip_and_other_versions_are_refused() {
        let e = Envelope {
            version: VERSION,
            run: run_tag("r"),
            from: 3,
            seq: 17,
            body: Body::Bye { k: 99 },
        };
        let bytes = encode(&e);
        assert_eq!(decode(&bytes), Ok(e.clone()));
        let mut other = e;
        other.version = VERSION + 1;
        assert_eq!(
            decode(&encode(&other)),
            Err(DecodeError::Version(VERSION + 1))
        );
        assert!(matches!(decode(&[0xff; 3]), Err(DecodeError::Malformed(_))));
        assert!(matches!(
            decode(&bytes[..bytes.len() - 1]),
            Err(DecodeError::Malformed(_))
        ));
        let big = vec![0u8; MAX_NET_MESSAGE_BYTES + 1];
        assert_eq!(decode(&big), Err(DecodeError::TooLarge(big.len())));
    }
}

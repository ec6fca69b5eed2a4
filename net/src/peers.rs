//! [`Peers`] over zenoh: one session per agent process, in peer mode, on
//! the endpoints it is given (multicast scouting off: peers find each other
//! only through `connect`, so tests stay on loopback). Every agent
//! publishes on `missionc/<mission>/agent/<name>` and subscribes to
//! `missionc/<mission>/agent/*`.
//!
//! Delivery: while waiting for a peer's state, the agent sends its own
//! last message again every [`Options::resend`], so a dropped message is
//! made up for and a late one is a duplicate the [`Inbox`] drops. A peer
//! silent for [`Options::timeout`] is lost: the run treats it as a static
//! obstacle where it was last seen.

use crate::inbox::{Fate, Inbox, Item};
use crate::wire::{decode, encode, Body, Envelope, VERSION};
use missionc_runtime::sim::{Peers, Snapshot};
use std::time::{Duration, Instant};
use zenoh::handlers::FifoChannelHandler;
use zenoh::pubsub::{Publisher, Subscriber};
use zenoh::qos::CongestionControl;
use zenoh::sample::{Locality, Sample};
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
    /// How often the last message is sent again while waiting.
    pub resend: Duration,
    /// How long to wait for every agent at the start.
    pub join: Duration,
    /// Fault injection for tests: drop this fraction of outgoing messages
    /// (a fixed generator, so runs repeat).
    pub drop: f64,
    /// Fault injection for tests: the process exits, as if killed, right
    /// after publishing this step.
    pub crash_after: Option<u64>,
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
            crash_after: None,
        }
    }
}

/// What the agent counted on the network.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Counts {
    /// Messages published (resent ones included).
    pub sent: u64,
    /// Of those, dropped by the fault injection.
    pub dropped: u64,
    /// Messages received.
    pub received: u64,
    /// Of those, duplicates (resent or late).
    pub duplicates: u64,
    /// Of those, refused (another version, malformed, a stranger).
    pub refused: u64,
}

/// One agent's connection to the others.
pub struct ZenohPeers {
    me: usize,
    agents: Vec<String>,
    _session: zenoh::Session,
    publisher: Publisher<'static>,
    subscriber: Subscriber<FifoChannelHandler<Sample>>,
    prefix: String,
    inbox: Inbox<Snapshot>,
    seq: u64,
    last: Option<Vec<u8>>,
    /// When something was last sent.
    sent_at: Instant,
    options: Options,
    rng: u64,
    counts: Counts,
}

fn endpoints(list: &[String]) -> String {
    let quoted: Vec<String> = list
        .iter()
        .map(|e| format!("\"{}\"", e.replace(['"', '\\'], "")))
        .collect();
    format!("[{}]", quoted.join(", "))
}

impl ZenohPeers {
    /// Opens agent `me`'s session of mission `mission` with agents `agents`
    /// (mission order).
    pub fn open(
        mission: &str,
        agents: Vec<String>,
        me: usize,
        options: Options,
    ) -> Result<ZenohPeers, String> {
        let mut config = zenoh::Config::default();
        let set = |c: &mut zenoh::Config, key: &str, value: &str| {
            c.insert_json5(key, value)
                .map_err(|e| format!("zenoh configuration `{key}`: {e}"))
        };
        set(&mut config, "mode", "\"peer\"")?;
        set(&mut config, "scouting/multicast/enabled", "false")?;
        set(&mut config, "listen/endpoints", &endpoints(&options.listen))?;
        set(
            &mut config,
            "connect/endpoints",
            &endpoints(&options.connect),
        )?;
        let session = zenoh::open(config)
            .wait()
            .map_err(|e| format!("cannot open a zenoh session: {e}"))?;
        let prefix = format!("missionc/{mission}/agent/");
        let name = agents.get(me).cloned().unwrap_or_default();
        let publisher = session
            .declare_publisher(format!("{prefix}{name}"))
            // Never block on a peer that is gone: a message dropped under
            // congestion is sent again.
            .congestion_control(CongestionControl::Drop)
            // Its own messages do not come back to it.
            .allowed_destination(Locality::Remote)
            .wait()
            .map_err(|e| format!("cannot publish: {e}"))?;
        let subscriber = session
            .declare_subscriber(format!("{prefix}*"))
            .wait()
            .map_err(|e| format!("cannot subscribe: {e}"))?;
        let n = agents.len();
        Ok(ZenohPeers {
            me,
            agents,
            _session: session,
            publisher,
            subscriber,
            prefix,
            inbox: Inbox::new(n),
            seq: 0,
            last: None,
            sent_at: Instant::now(),
            rng: 0x9e37_79b9_7f4a_7c15 ^ me as u64,
            options,
            counts: Counts::default(),
        })
    }

    /// What was counted so far.
    pub fn counts(&self) -> Counts {
        self.counts
    }

    fn send(&mut self, bytes: &[u8]) {
        self.counts.sent += 1;
        self.sent_at = Instant::now();
        if self.options.drop > 0.0 {
            self.rng = self
                .rng
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            if ((self.rng >> 11) as f64 / (1u64 << 53) as f64) < self.options.drop {
                self.counts.dropped += 1;
                return;
            }
        }
        // A failed put is a dropped message: the resend makes up for it.
        let _ = self.publisher.put(bytes.to_vec()).wait();
    }

    fn say(&mut self, body: Body) {
        self.seq += 1;
        let bytes = encode(&Envelope {
            version: VERSION,
            from: self.me as u32,
            seq: self.seq,
            body,
        });
        self.send(&bytes);
        self.last = Some(bytes);
    }

    /// Files what arrives until the next resend is due, then sends
    /// `again` (the last messages) if it is.
    fn wait_a_little(&mut self, again: &[Vec<u8>]) {
        let due = self.options.resend.saturating_sub(self.sent_at.elapsed());
        if let Ok(Some(sample)) = self.subscriber.recv_timeout(due) {
            let mut next = Some(sample);
            while let Some(s) = next {
                self.file(&s);
                next = self.subscriber.try_recv().ok().flatten();
            }
        }
        if self.sent_at.elapsed() >= self.options.resend {
            for bytes in again {
                self.send(bytes);
            }
            if again.is_empty() {
                self.sent_at = Instant::now();
            }
        }
    }

    fn last_message(&self) -> Vec<Vec<u8>> {
        self.last.iter().cloned().collect()
    }

    fn file(&mut self, s: &Sample) {
        self.counts.received += 1;
        let key = s.key_expr().as_str();
        let sender = key
            .strip_prefix(&self.prefix)
            .and_then(|name| self.agents.iter().position(|a| a == name));
        let bytes = s.payload().to_bytes();
        let envelope = decode(&bytes);
        let (Some(from), Ok(e)) = (sender, envelope) else {
            self.counts.refused += 1;
            return;
        };
        if e.from as usize != from || from == self.me {
            if from != self.me {
                self.counts.refused += 1;
            }
            return;
        }
        let item = match e.body {
            Body::Hello => Item::Hello,
            Body::Bye { k } => Item::Bye(k),
            Body::State { k, snapshot } => Item::State(k, *snapshot),
        };
        match self.inbox.accept(from, item, Instant::now()) {
            Fate::Kept => {}
            Fate::Duplicate => self.counts.duplicates += 1,
            Fate::Stranger => self.counts.refused += 1,
        }
    }

    /// Says hello until every other agent has been heard from, within
    /// [`Options::join`]; the agents not heard from by then.
    pub fn join(&mut self) -> Vec<usize> {
        let start = Instant::now();
        self.say(Body::Hello);
        loop {
            let missing: Vec<usize> = (0..self.agents.len())
                .filter(|&j| j != self.me && self.inbox.heard(j).is_none())
                .collect();
            if missing.is_empty() || start.elapsed() > self.options.join {
                return missing;
            }
            let again = self.last_message();
            self.wait_a_little(&again);
        }
    }

    /// Says bye after step `k`, and stays to answer (resending its last
    /// state) until every other agent said bye or fell silent.
    pub fn finish(&mut self, k: u64) {
        // The others may still need the last state, then the bye.
        let mut again = self.last_message();
        self.say(Body::Bye { k });
        again.extend(self.last_message());
        loop {
            let waiting = (0..self.agents.len()).any(|j| {
                j != self.me
                    && self.inbox.bye(j).is_none()
                    && self
                        .inbox
                        .heard(j)
                        .is_some_and(|t| t.elapsed() < self.options.timeout)
            });
            if !waiting {
                return;
            }
            self.wait_a_little(&again);
        }
    }
}

impl Peers for ZenohPeers {
    fn me(&self) -> usize {
        self.me
    }

    fn publish(&mut self, k: usize, snapshot: &Snapshot) {
        // File what came meanwhile, so the subscriber's queue never fills
        // while no state is awaited (every other agent lost).
        while let Ok(Some(s)) = self.subscriber.try_recv() {
            self.file(&s);
        }
        self.say(Body::State {
            k: k as u64,
            snapshot: Box::new(snapshot.clone()),
        });
        if self.options.crash_after.is_some_and(|c| k as u64 >= c) {
            // No bye, no flush: what the others see of a killed process.
            std::process::exit(137);
        }
    }

    fn receive(&mut self, s: usize, k: usize) -> Option<Snapshot> {
        loop {
            if let Some(snap) = self.inbox.take(s, k as u64) {
                return Some(snap);
            }
            let silent = self
                .inbox
                .heard(s)
                .is_none_or(|t| t.elapsed() > self.options.timeout);
            let ended = self.inbox.bye(s).is_some_and(|b| b < k as u64);
            if silent || ended {
                return None;
            }
            let again = self.last_message();
            self.wait_a_little(&again);
        }
    }
}

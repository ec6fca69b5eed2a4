//! [`Peers`] over zenoh: one session per agent process, in peer mode, on
//! the endpoints it is given (multicast scouting off: peers find each other
//! only through `connect`, so tests stay on loopback). Every agent
//! publishes on `missionc/<run>/agent/<name>` and subscribes to
//! `missionc/<run>/agent/*`.
//!
//! Delivery is driven by the receiver: an agent that has waited for a
//! peer's state longer than states usually take (at least
//! [`Options::resend`]) says so (`Want`), and only that peer answers, by
//! sending the state again; the wait before the next `Want` grows by half up to
//! a third of the timeout. A dropped message is made up for
//! by the answer, a late one is a duplicate the [`Inbox`] drops, and an
//! agent that waits sends nothing else, so a long chain of waiting agents
//! is quiet. Presence is zenoh's ([`crate::presence`]): a peer whose
//! liveliness token went (its process ended, or hung past zenoh's lease,
//! [`Options::timeout`]) is lost: the run treats it as a static obstacle
//! where it was last seen. A long step (a re-planning on a big map) is not
//! taken for a crash, since zenoh's own threads keep the session alive.

use crate::claims::{Claims, Said};
use crate::config::session;
pub use crate::config::Options;
use crate::faults::Faults;
use crate::inbox::{Fate, Inbox, Item};
use crate::presence::{Presence, Seen, Watchdog};
use crate::protocol::{others, Answers, Backoff, Next, Rejoin, Restart, Retry, WaitTime};
use crate::wire::{decode, encode, run_tag, Body, Envelope, VERSION};
use missionc_runtime::sim::{Fence, Peers, Resume, Snapshot};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};
use zenoh::handlers::FifoChannelHandler;
use zenoh::pubsub::{Publisher, Subscriber};
use zenoh::qos::CongestionControl;
use zenoh::sample::{Locality, Sample};
use zenoh::Wait;

mod clock;
mod wall;

impl Options {
    /// The longest wait between two sends of a repeated message (a
    /// hello, a `Want`): a third of the timeout.
    pub fn longest_wait(&self) -> Duration {
        (self.timeout / 3).max(Duration::from_millis(1))
    }
}

/// What the agent counted on the network.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Counts {
    /// Messages published (answers to `Want` included).
    pub sent: u64,
    /// Of those, dropped by the fault injection.
    pub dropped: u64,
    /// Messages received.
    pub received: u64,
    /// Of those, duplicates (resent or late).
    pub duplicates: u64,
    /// Of those, refused (another version, malformed, a stranger).
    pub refused: u64,
    /// `Want`s sent (waits longer than the resend time).
    pub wants: u64,
    /// States of agents this process steps itself that their owners sent
    /// otherwise (their owner's won).
    pub diverged: u64,
}

/// One agent's connection to the others.
pub struct ZenohPeers {
    me: usize,
    agents: Vec<String>,
    publisher: Publisher<'static>,
    subscriber: Subscriber<FifoChannelHandler<Sample>>,
    presence: Presence,
    /// Answers for this process's clock.
    clock: zenoh::query::Queryable<()>,
    /// Notices this process's own pauses past the lease, and how many were
    /// answered by a rejoin.
    watchdog: Watchdog,
    pauses_handled: u64,
    /// Times it rejoined after a pause.
    fenced: u32,
    // Declared after the publishers, so it closes after them.
    session: zenoh::Session,
    prefix: String,
    /// The run's tag ([`run_tag`] of its id).
    run: u64,
    /// While joining: every agent key of any run of this network, to name
    /// the other runs of this mission heard (whose messages are ignored).
    scout: Option<Subscriber<()>>,
    other_runs: Arc<std::sync::Mutex<std::collections::BTreeSet<String>>>,
    inbox: Inbox<Snapshot>,
    seq: Arc<AtomicU64>,
    /// The last state and the bye, sent again when wanted.
    answers: Answers,
    options: Options,
    /// The agent as a ROS 2 node (`--ros2`).
    ros: Option<crate::ros::Ros2>,
    faults: Faults,
    counts: Counts,
    wait: WaitTime,
    rejoin: Rejoin,
    /// When this process was ready (ms since the Unix epoch), and when
    /// each other agent's was, from its hello.
    ready_ms: u64,
    ready: Vec<Option<u64>>,
    /// The wall-clock run: claims and the others' latest states.
    claims: Claims<Snapshot>,
    /// The wall-clock run's tick, and when its tick 0 is.
    dt: Duration,
    epoch: Option<Instant>,
    /// Tick 0 by the system clock (ms since the Unix epoch), once known.
    epoch_ms: Option<u64>,
    /// The wall clock's current tick.
    tick_now: u64,
    /// The own agent's human input topic, with the plant's input count.
    human: Option<(Subscriber<FifoChannelHandler<Sample>>, usize)>,
    /// Its key, to subscribe again on a new session.
    human_key: Option<(String, usize)>,
    /// What was wrong with the last refused human input.
    human_refused: Option<String>,
    /// The peers' clocks, and when this process last asked for them; its
    /// own clock's queryable.
    clocks: clock::SharedClocks,
    last_ping: Option<Instant>,
    /// The run's id.
    run_id: String,
}

pub use missionc_diagnostics::limits::MAX_RUN_ID_CHARS;

/// Whether `run` may be a run id: 1 to [`MAX_RUN_ID_CHARS`] ASCII letters,
/// digits, `_` and `-` (one chunk of a zenoh key).
pub fn check_run(run: &str) -> Result<(), String> {
    let fine = !run.is_empty()
        && run.len() <= MAX_RUN_ID_CHARS
        && run
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-');
    if fine {
        Ok(())
    } else {
        Err(format!(
            "`--run` takes 1 to {MAX_RUN_ID_CHARS} ASCII letters, digits, `_` and `-`, not `{}`",
            run.chars().take(80).collect::<String>()
        ))
    }
}

/// A session for agent `me` of run `run`: its state publisher (reliable,
/// blocking, batched), its subscriber to the run's agents, its presence,
/// its clock and, with `--ros2`, its ROS 2 node.
fn connect(
    run: &str,
    agents: &[String],
    me: usize,
    options: &Options,
) -> Result<Connection, String> {
    let session = session(
        &options.listen,
        &options.connect,
        Some(options.timeout),
        options.zenoh.as_deref(),
        options.tls.as_ref(),
    )?;
    let name = agents.get(me).cloned().unwrap_or_default();
    let publisher = session
        .declare_publisher(agent_key(run, &name))
        // Reliable and blocking: a state is never dropped under congestion
        // (a peer that is gone has its links closed, which unblocks; fault
        // injection's drops are made up for by `Want`).
        .congestion_control(CongestionControl::Block)
        // Not express: zenoh's transmit task then sends what queued up
        // meanwhile in one batch (a state, a want, an answer) instead of a
        // write each. With 20 agents on the 50×50 bench, express took
        // 16.0 s of launch against 9.4 s without (both `simulate`'s
        // summary; docs/DISTRIBUTED.md "Load").
        .express(false)
        // Its own messages do not come back to it.
        .allowed_destination(Locality::Remote)
        .wait()
        .map_err(|e| format!("cannot publish: {e}"))?;
    let subscriber = session
        .declare_subscriber(agent_key(run, "*"))
        // Room for what the peers may send while this process is busy (in
        // a step, or blocked sending): a full queue stalls zenoh's receive
        // thread, which stalls the senders (blocking congestion control),
        // and with many agents such stalls close links. Its default (256)
        // held 6 rounds of 40 agents.
        .with(zenoh::handlers::FifoChannel::new(queue_for(agents.len())))
        .wait()
        .map_err(|e| format!("cannot subscribe: {e}"))?;
    let presence = Presence::declare(&session, run, agents, me)?;
    let clock = clock::declare_clock(&session, run, &name)?;
    let ros = match &options.ros2 {
        Some(o) => Some(crate::ros::Ros2::declare(&session, &name, o.clone())?),
        None => None,
    };
    Ok((session, publisher, subscriber, presence, clock, ros))
}

pub(crate) use clock::clock_key;

/// The key agent `name` of run `run` publishes its messages on.
pub(crate) fn agent_key(run: &str, name: &str) -> String {
    format!("missionc/{run}/agent/{name}")
}

/// The subscriber's queue for a run of `n` agents: 64 messages per agent,
/// and 256 more.
fn queue_for(n: usize) -> usize {
    n.saturating_mul(64).saturating_add(256)
}

/// What [`connect`] opens.
type Connection = (
    zenoh::Session,
    Publisher<'static>,
    Subscriber<FifoChannelHandler<Sample>>,
    Presence,
    zenoh::query::Queryable<()>,
    Option<crate::ros::Ros2>,
);

/// Notes the run of `key` (`missionc/<run>/agent/<name>`) in `seen` if it
/// is not `run` and names one of `agents` (at most 8 runs are kept).
fn note_run(
    seen: &std::sync::Mutex<std::collections::BTreeSet<String>>,
    run: &str,
    agents: &[String],
    key: &str,
) {
    let mut chunks = key.split('/');
    let (Some(_), Some(other), Some(_), Some(name)) =
        (chunks.next(), chunks.next(), chunks.next(), chunks.next())
    else {
        return;
    };
    if other == run || !agents.iter().any(|a| a == name) {
        return;
    }
    if let Ok(mut seen) = seen.lock() {
        if seen.len() < 8 {
            seen.insert(other.chars().take(MAX_RUN_ID_CHARS).collect());
        }
    }
}

fn unix_ms() -> u64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_millis() as u64)
}

impl ZenohPeers {
    /// Opens agent `me`'s session of run `run` with agents `agents`
    /// (mission order): its keys are `missionc/<run>/agent/<name>`.
    pub fn open(
        run: &str,
        agents: Vec<String>,
        me: usize,
        options: Options,
    ) -> Result<ZenohPeers, String> {
        check_run(run)?;
        let prefix = agent_key(run, "");
        let (session, publisher, subscriber, presence, clock, ros) =
            connect(run, &agents, me, &options)?;
        let other_runs = Arc::new(std::sync::Mutex::new(std::collections::BTreeSet::new()));
        let scout = {
            let (seen, run, agents) = (Arc::clone(&other_runs), run.to_string(), agents.clone());
            session
                .declare_subscriber("missionc/*/agent/*")
                .callback(move |s| note_run(&seen, &run, &agents, s.key_expr().as_str()))
                .wait()
                .map_err(|e| format!("cannot subscribe: {e}"))?
        };
        let seq = Arc::new(AtomicU64::new(0));
        let n = agents.len();
        Ok(ZenohPeers {
            me,
            agents,
            publisher,
            subscriber,
            presence,
            watchdog: Watchdog::start(options.timeout),
            pauses_handled: 0,
            fenced: 0,
            session,
            prefix,
            run: run_tag(run),
            scout: Some(scout),
            other_runs,
            inbox: Inbox::new(n),
            seq,
            answers: Answers::default(),
            faults: Faults::new(&options, me as u64),
            wait: WaitTime::new(options.resend),
            rejoin: Rejoin::new(n),
            ready_ms: unix_ms(),
            ready: vec![None; n],
            claims: Claims::new(n, me),
            dt: Duration::from_millis(10),
            epoch: None,
            epoch_ms: None,
            tick_now: 0,
            human: None,
            human_key: None,
            human_refused: None,
            clocks: Arc::new(std::sync::Mutex::new(crate::clocks::Clocks::new(n))),
            last_ping: None,
            clock,
            run_id: run.to_string(),
            ros,
            options,
            counts: Counts::default(),
        })
    }

    /// How many times this process was paused past its lease and asked
    /// to be taken back.
    pub fn fenced(&self) -> u32 {
        self.fenced
    }

    /// The agents taken back after a restart, with the round each returned
    /// in.
    pub fn returned(&self) -> &[(usize, u64)] {
        &self.rejoin.log
    }

    /// What was counted so far.
    pub fn counts(&self) -> Counts {
        self.counts
    }

    fn send(&mut self, bytes: &[u8]) {
        self.counts.sent += 1;
        if self.faults.lose() {
            self.counts.dropped += 1;
            return;
        }
        if self.faults.hold(bytes) {
            return;
        }
        // A failed put is a dropped message: the receiver asks again.
        let _ = self.publisher.put(bytes.to_vec()).wait();
    }

    /// Sends what the fault injection held back and is now due.
    fn release(&mut self) {
        for bytes in self.faults.due(Instant::now()) {
            let _ = self.publisher.put(bytes).wait();
        }
    }

    fn say(&mut self, body: Body) -> Vec<u8> {
        let bytes = encode(&Envelope {
            version: VERSION,
            run: self.run,
            from: self.me as u32,
            seq: self.seq.fetch_add(1, Ordering::Relaxed) + 1,
            body,
        });
        self.send(&bytes);
        bytes
    }

    /// Files what arrives until `until` (or until a held-back message is
    /// due, whichever is first); returns at once if something came.
    fn wait_until(&mut self, until: Instant) {
        let until = self.faults.next_due().map_or(until, |d| d.min(until));
        let due = until.saturating_duration_since(Instant::now());
        if let Ok(Some(sample)) = self.subscriber.recv_timeout(due) {
            self.file(&sample);
        }
        self.drain();
        self.release();
    }

    /// Files whatever has arrived, without waiting.
    fn drain(&mut self) {
        while let Ok(Some(s)) = self.subscriber.try_recv() {
            self.file(&s);
        }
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
        if e.run != self.run {
            self.counts.refused += 1;
            return;
        }
        if e.from as usize != from || from == self.me {
            if from != self.me {
                self.counts.refused += 1;
            }
            return;
        }
        let item = match e.body {
            Body::Hello {
                rejoin,
                incarnation,
                ready_ms,
                answer,
            } => {
                self.ready[from] = Some(ready_ms);
                // The sender may not have heard this process yet: answer
                // at once (an answer is not answered).
                if !answer {
                    self.hello(false, 0, true);
                }
                if rejoin {
                    self.restart_of(from, incarnation);
                }
                Item::Alive
            }
            Body::Resume {
                to,
                state,
                epoch_ms,
            } => {
                if to.contains(&(self.me as u32)) && self.rejoin.resumed.is_none() {
                    self.rejoin.resumed = Some(*state);
                    self.epoch_ms = (epoch_ms > 0).then_some(epoch_ms);
                }
                Item::Alive
            }
            Body::Live {
                k: _,
                snapshot,
                claim,
                grants,
            } => {
                let said = Said {
                    seq: e.seq,
                    region: snapshot.region().0,
                    claim,
                    grants,
                };
                if !self.claims.file(from, said, *snapshot) {
                    self.counts.duplicates += 1;
                }
                Item::Alive
            }
            Body::Want { of, k } => {
                if of as usize == self.me {
                    self.answer(k);
                }
                Item::Alive
            }
            Body::Bye { k } => Item::Bye(k),
            Body::State {
                k,
                snapshot,
                readmit,
            } => {
                self.rejoin.readmitted_with(&readmit, k);
                Item::State(k, *snapshot)
            }
        };
        match self.inbox.accept(from, item, Instant::now()) {
            Fate::Kept => {}
            Fate::Duplicate => self.counts.duplicates += 1,
            Fate::Stranger => self.counts.refused += 1,
        }
    }

    fn hello(&mut self, rejoin: bool, incarnation: u64, answer: bool) {
        self.say(Body::Hello {
            rejoin,
            incarnation,
            ready_ms: self.ready_ms,
            answer,
        });
    }

    /// Agent `from`'s process says it restarted (start `incarnation`).
    fn restart_of(&mut self, from: usize, incarnation: u64) {
        match self.rejoin.restart_of(from, incarnation) {
            Restart::Echo(Some(bytes)) => self.send(&bytes),
            Restart::Echo(None) => {}
            // Its new process numbers its states from 1 again.
            Restart::New => self.claims.forget(from),
        }
    }

    /// A peer wants the state after step `k`: sends it again if it is the
    /// last one sent, or the bye if the run ended before `k`
    /// ([`Answers`]).
    fn answer(&mut self, k: u64) {
        if let Some(bytes) = self.answers.answer(k, Instant::now(), self.options.resend) {
            self.send(&bytes);
        }
    }

    /// Says hello until every other agent has been heard from, within
    /// [`Options::join`]; the agents not heard from by then.
    pub fn join(&mut self) -> Vec<usize> {
        let missing = self.join_inner();
        self.scout = None;
        self.clocks_start();
        missing
    }

    /// The ids of the other runs of this mission whose agents were heard
    /// on this network while joining (their messages are ignored).
    pub fn other_runs(&self) -> Vec<String> {
        self.other_runs
            .lock()
            .map(|s| s.iter().cloned().collect())
            .unwrap_or_default()
    }

    fn join_inner(&mut self) -> Vec<usize> {
        let start = Instant::now();
        let hellos = Backoff::new(start, self.options.resend, self.options.longest_wait());
        let mut wait = Retry::new(Some(start + self.options.join), hellos);
        let mut asked = vec![false; self.agents.len()];
        loop {
            let missing = others(self.agents.len(), self.me, |j| self.ready[j].is_none());
            // Every peer heard, and its clock measured (a peer whose
            // clock is not measured by the join time is not missing).
            let unmeasured = others(self.agents.len(), self.me, |j| !self.clock_measured(j));
            // A peer heard is asked for its clock at once (then again at
            // every hello until it answers).
            for &j in unmeasured.iter().filter(|&&j| self.ready[j].is_some()) {
                if !asked[j] {
                    asked[j] = true;
                    self.ask_clock(j);
                }
            }
            match wait.next(Instant::now(), missing.is_empty() && unmeasured.is_empty()) {
                Next::Done | Next::Expired => return missing,
                Next::Send(until) => {
                    self.hello(false, 0, false);
                    for &j in unmeasured.iter().filter(|&&j| self.ready[j].is_some()) {
                        self.ask_clock(j);
                    }
                    self.wait_until(until);
                }
                Next::Wait(until) => self.wait_until(until),
            }
        }
    }

    /// Ends this process's part in the run, for a process about to exit
    /// (its peers have its bye): its session is closed (what is queued
    /// goes out, the peers' links close), but waited for at most a second.
    /// A close can wait for a reconnection zenoh began to a peer that
    /// already ended, up to zenoh's open timeout (10 s on QUIC, where a
    /// closed port does not answer); the process's end then closes the
    /// links.
    pub fn leave(self) {
        let (done, closed) = std::sync::mpsc::channel();
        let session = self.session.clone();
        std::thread::spawn(move || {
            let _ = session.close().wait();
            let _ = done.send(());
        });
        let _ = closed.recv_timeout(Duration::from_secs(1));
        std::mem::forget(self);
    }

    /// Says bye after step `k`, and stays to answer until every other
    /// agent said bye or fell silent (asking those whose bye is missing).
    pub fn finish(&mut self, k: u64) {
        let bytes = self.say(Body::Bye { k });
        self.answers.bye = Some((k, bytes));
        let asks = Backoff::new(
            Instant::now() + self.options.resend,
            self.options.resend,
            self.options.longest_wait(),
        );
        // No deadline: an agent that falls silent stops being waited for.
        let mut wait = Retry::new(None, asks);
        loop {
            let waiting = others(self.agents.len(), self.me, |j| {
                self.inbox.bye(j).is_none() && !self.gone(j)
            });
            match wait.next(Instant::now(), waiting.is_empty()) {
                Next::Done | Next::Expired => break,
                Next::Send(until) => {
                    // Any step: what is wanted is the bye.
                    for j in waiting {
                        self.want(j, u64::MAX);
                    }
                    self.wait_until(until);
                }
                Next::Wait(until) => self.wait_until(until),
            }
        }
        // What was held back goes out before the process ends.
        for bytes in self.faults.all() {
            let _ = self.publisher.put(bytes).wait();
        }
    }

    /// Hands `state` to the returning agents `to` (`epoch_ms`: the wall
    /// clock's tick 0, or 0).
    fn hand(&mut self, to: &[usize], state: &Resume, epoch_ms: u64) {
        let to: Vec<u32> = to.iter().map(|&s| s as u32).collect();
        let bytes = self.say(Body::Resume {
            to: to.clone(),
            state: Box::new(state.clone()),
            epoch_ms,
        });
        self.rejoin.handed = Some((to, bytes));
    }

    /// For a restarted process: asks the others to take its agent back,
    /// until the leader hands it the state of the run (within
    /// [`Options::join`]); `None` if none came.
    pub fn rejoin(&mut self) -> Option<Resume> {
        let r = self.rejoin_inner();
        self.scout = None;
        r
    }

    fn rejoin_inner(&mut self) -> Option<Resume> {
        let start = Instant::now();
        // A start of its own: the time is as good as any number.
        let incarnation = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map_or(1, |d| d.as_nanos() as u64)
            | 1;
        let hellos = Backoff::new(start, self.options.resend, self.options.longest_wait());
        let mut wait = Retry::new(Some(start + self.options.join), hellos);
        loop {
            match wait.next(Instant::now(), self.rejoin.resumed.is_some()) {
                Next::Done => return self.rejoin.resumed.take(),
                Next::Expired => return None,
                Next::Send(until) => {
                    self.hello(true, incarnation, false);
                    self.wait_until(until);
                }
                Next::Wait(until) => self.wait_until(until),
            }
        }
    }

    /// Whether agent `s`'s process is gone: its liveliness token went;
    /// or, if it never appeared, nothing was heard from it for the
    /// timeout.
    pub(crate) fn gone(&self, s: usize) -> bool {
        match self.presence.of(s) {
            Seen::Down(_) => true,
            Seen::Up => false,
            Seen::Never => self
                .inbox
                .heard(s)
                .is_none_or(|t| t.elapsed() > self.options.timeout),
        }
    }

    fn want(&mut self, of: usize, k: u64) {
        self.counts.wants += 1;
        self.say(Body::Want { of: of as u32, k });
    }
}

impl Peers for ZenohPeers {
    fn me(&self) -> usize {
        self.me
    }

    fn publish(&mut self, k: usize, snapshot: &Snapshot) {
        // File what came meanwhile, so the subscriber's queue never fills
        // while no state is awaited (every other agent lost).
        self.drain();
        self.release();
        self.ask_clocks_if_due();
        let readmit = self.rejoin.take_readmit();
        let bytes = self.say(Body::State {
            k: k as u64,
            snapshot: Box::new(snapshot.clone()),
            readmit,
        });
        self.answers.sent(k as u64, bytes);
        if let Some(ros) = &mut self.ros {
            ros.step(k, snapshot);
        }
        if let Some(crash) = self.options.crash.filter(|c| k as u64 >= c.after) {
            // No bye, no flush: what the others see of a killed process.
            (crash.exit)();
        }
    }

    fn returning(&mut self, k: usize, lost: &[usize]) -> Vec<usize> {
        self.rejoin.returning(self.me, k as u64, lost)
    }

    fn human(&mut self) -> Option<Vec<f64>> {
        self.human_input()
    }

    fn resume(&mut self, to: &[usize], state: &Resume) {
        self.hand(to, state, 0);
    }

    fn fence(&mut self) -> Fence {
        self.fence_now()
    }

    fn diverged(&mut self, _s: usize, _k: usize) {
        self.counts.diverged += 1;
    }

    fn receive(&mut self, s: usize, k: usize) -> Option<Snapshot> {
        let k = k as u64;
        let start = Instant::now();
        // At least the resend time, and 2 ms per agent: with many
        // processes on few cores a round takes that long to be scheduled,
        // and a `Want` sent sooner (to every peer, answered to every
        // peer) only adds to the load.
        let least = self
            .options
            .resend
            .max(Duration::from_millis(2).saturating_mul(self.agents.len() as u32));
        let patience = self.wait.patience(least, self.options.longest_wait());
        let mut asked = false;
        let asks = Backoff::new(start + patience, patience, self.options.longest_wait());
        // No deadline of its own: the wait ends when the state comes or
        // the peer is gone (silent for the timeout, ended, restarted).
        let mut wait = Retry::new(None, asks);
        loop {
            if let Some(snap) = self.inbox.take(s, k) {
                // Only a wait that needed no `Want` tells how long states
                // take (as Karn's rule for TCP's round trip).
                if !asked {
                    self.wait.note(start.elapsed());
                }
                return Some(snap);
            }
            let silent = self.gone(s);
            // Its run ended before `k`; or after it, and the state is no
            // longer among the two it keeps to answer with: wanting it
            // for the timeout is enough.
            let ended = self
                .inbox
                .bye(s)
                .is_some_and(|b| b < k || start.elapsed() > self.options.timeout);
            // This process was paused past its lease: the peer may have
            // taken it for lost and gone on (its state of `k` no longer
            // kept), so the wait ends and the caller fences.
            let paused = self.watchdog.pauses() > self.pauses_handled;
            let gone = silent || ended || paused || self.rejoin.restarted(s);
            match wait.next(Instant::now(), gone) {
                Next::Done | Next::Expired => return None,
                Next::Send(until) => {
                    self.want(s, k);
                    asked = true;
                    self.wait_until(until);
                }
                Next::Wait(until) => self.wait_until(until),
            }
        }
    }
}

impl ZenohPeers {
    /// Opens the session again (after a pause past the lease), with the
    /// same run, endpoints and human topic.
    fn reopen(&mut self) -> Result<(), String> {
        // The old one closed first: the new one listens on its endpoints.
        let _ = self.session.close().wait();
        let (session, publisher, subscriber, presence, clock, ros) =
            connect(&self.run_id, &self.agents, self.me, &self.options)?;
        self.clock = clock;
        self.publisher = publisher;
        self.subscriber = subscriber;
        self.presence = presence;
        self.session = session;
        self.ros = ros;
        if let Some((key, inputs)) = self.human_key.clone() {
            self.subscribe_human(key, inputs)?;
        }
        Ok(())
    }

    /// Whether this process was paused past its lease since it last
    /// asked; if so, it asks to be taken back ([`Fence`]).
    fn fence_now(&mut self) -> Fence {
        let pauses = self.watchdog.pauses();
        if pauses <= self.pauses_handled {
            return Fence::Clear;
        }
        self.pauses_handled = pauses;
        // Paused past the lease: the others may have taken this agent for
        // lost. It asks to be taken back, as a restarted process does.
        self.fenced += 1;
        // Its links were closed while it was paused, and zenoh does not
        // always open them again: a new session (a new token) does.
        if self.reopen().is_err() {
            return Fence::Failed;
        }
        match self.rejoin_inner() {
            Some(r) => Fence::Rejoined(Box::new(r)),
            None => Fence::Failed,
        }
    }
}

impl ZenohPeers {
    /// Takes the own agent's human input from its topic
    /// ([`crate::human`]), `inputs` numbers each.
    pub fn listen_human(&mut self, mission: &str, inputs: usize) -> Result<(), String> {
        let name = self.agents.get(self.me).cloned().unwrap_or_default();
        self.subscribe_human(crate::human::human_key(mission, &name), inputs)
    }

    /// Subscribes this session to the human input on `key` (and, with
    /// `--ros2`, to its ROS 2 topics): at the start, and again after a
    /// reopen.
    fn subscribe_human(&mut self, key: String, inputs: usize) -> Result<(), String> {
        let sub = self
            .session
            .declare_subscriber(key.clone())
            .wait()
            .map_err(|e| format!("cannot subscribe to the human input: {e}"))?;
        self.human = Some((sub, inputs));
        self.human_key = Some((key, inputs));
        if let Some(ros) = &mut self.ros {
            ros.listen(&self.session)?;
        }
        Ok(())
    }

    /// The last human input refused, and why (for the report at the end).
    pub fn human_refused(&self) -> Option<&str> {
        self.human_refused.as_deref()
    }

    /// The latest valid human input that came since the last call.
    fn human_input(&mut self) -> Option<Vec<f64>> {
        let (sub, inputs) = self.human.as_ref()?;
        let inputs = *inputs;
        let mut last = None;
        while let Ok(Some(s)) = sub.try_recv() {
            match crate::human::parse_human(&s.payload().to_bytes(), inputs) {
                Ok(u) => last = Some(u),
                Err(e) => self.human_refused = Some(e),
            }
        }
        if let Some(ros) = &mut self.ros {
            let (from_ros, refused) = ros.input(inputs);
            last = from_ros.or(last);
            if refused.is_some() {
                self.human_refused = refused;
            }
        }
        last
    }
}

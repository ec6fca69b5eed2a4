//! `missionc console`: a person in the loop. The run goes on the wall clock
//! in this process (the runtime's loop, [`missionc_runtime::sim::LiveInput`]);
//! a local page (`page.html`, served by `server.rs`) shows it and sends the
//! operator's input over a websocket (protocol `PROTOCOL`, docs/INTERFACES.md
//! "Console protocol"). Every input that reaches the run joins its agent's
//! operator script at the step it arrives in, so the scripts written by
//! `--record` replay the session exactly with `simulate --script`.

pub(crate) mod protocol;
pub(crate) mod server;

use missionc_compiler::model::RegionId;
use missionc_compiler::CheckedMission;
use missionc_runtime::sim::{LiveAgent, LiveInput, Script};
use std::sync::{Arc, Mutex, MutexGuard};
use std::time::{Duration, Instant};

/// The version of the websocket protocol (`hello.version`).
pub(crate) const PROTOCOL: u32 = 1;

/// How often the page gets a state snapshot at most (the display rate).
pub(crate) const FRAME_EVERY: Duration = Duration::from_millis(50);

/// The most bytes a message from a page may have; a longer one is refused.
pub(crate) use missionc_diagnostics::limits::MAX_CONSOLE_MESSAGE_BYTES as MAX_MESSAGE_BYTES;

/// The most events of each agent a snapshot carries (its latest).
const FRAME_EVENTS: usize = 12;

/// What the run thread and the server share.
pub(crate) struct Shared {
    inner: Mutex<Inner>,
    /// The latest snapshot, for every page.
    pub(crate) frames: tokio::sync::watch::Sender<Arc<String>>,
    /// Set once a page has connected: the run starts then.
    pub(crate) started: tokio::sync::watch::Sender<bool>,
}

#[derive(Default)]
struct Inner {
    /// Inputs accepted since the run last took them: `(agent, u_h)`.
    pending: Vec<(usize, Vec<f64>)>,
    /// Which connection holds each agent's controls.
    owner: Vec<Option<u64>>,
    /// Each steerable agent's inputs as they joined the run, `(t, u_h)`.
    recorded: Vec<Script>,
    /// The run's time now.
    t: f64,
}

impl Shared {
    pub(crate) fn new(agents: usize) -> Arc<Shared> {
        Arc::new(Shared {
            inner: Mutex::new(Inner {
                owner: vec![None; agents],
                recorded: vec![Vec::new(); agents],
                ..Inner::default()
            }),
            frames: tokio::sync::watch::channel(Arc::new(String::new())).0,
            started: tokio::sync::watch::channel(false).0,
        })
    }

    fn lock(&self) -> MutexGuard<'_, Inner> {
        // A panic elsewhere leaves the data usable: take it as it is.
        self.inner
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner)
    }

    /// Gives connection `conn` the controls of `agent`, unless another
    /// connection holds them.
    pub(crate) fn take(&self, agent: usize, conn: u64) -> Result<(), u64> {
        let mut g = self.lock();
        match g.owner[agent] {
            Some(other) if other != conn => Err(other),
            _ => {
                g.owner[agent] = Some(conn);
                Ok(())
            }
        }
    }

    /// Ends connection `conn`'s hold of `agent` (every agent: `None`); the
    /// agents it let go get a zero input.
    pub(crate) fn release(&self, agent: Option<usize>, conn: u64) {
        let mut g = self.lock();
        let mut freed = Vec::new();
        for (j, o) in g.owner.iter_mut().enumerate() {
            if *o == Some(conn) && agent.is_none_or(|a| a == j) {
                *o = None;
                freed.push(j);
            }
        }
        for j in freed {
            let n = g
                .recorded
                .get(j)
                .and_then(|s| s.last())
                .map_or(0, |(_, u)| u.len());
            if n > 0 {
                g.pending.push((j, vec![0.0; n]));
            }
        }
    }

    /// Whether `conn` holds `agent`'s controls.
    pub(crate) fn holds(&self, agent: usize, conn: u64) -> bool {
        self.lock().owner.get(agent) == Some(&Some(conn))
    }

    /// Queues an input (already checked) for the run's next step.
    pub(crate) fn input(&self, agent: usize, u: Vec<f64>) {
        self.lock().pending.push((agent, u));
    }

    /// The run's time now.
    pub(crate) fn now(&self) -> f64 {
        self.lock().t
    }

    /// Each agent's inputs as they joined the run.
    pub(crate) fn recorded(&self) -> Vec<Script> {
        self.lock().recorded.clone()
    }
}

/// The run's side of the console: paces the steps on the wall clock and
/// turns each snapshot into the page's `state` message.
pub(crate) struct Pacer<'m> {
    pub(crate) m: &'m CheckedMission,
    pub(crate) shared: Arc<Shared>,
    /// Simulated seconds per wall-clock second.
    pub(crate) speed: f64,
    /// When simulated time 0 was (set when the run starts).
    pub(crate) start: Mutex<Option<Instant>>,
    pub(crate) last_frame: Mutex<Option<Instant>>,
    /// Whether the run should stop now (a signal).
    pub(crate) stop: &'m (dyn Fn() -> bool + Sync),
}

impl LiveInput for Pacer<'_> {
    fn inputs(&self, _k: usize, t: f64) -> Vec<(usize, Vec<f64>)> {
        let start = *self
            .start
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner)
            .get_or_insert_with(Instant::now);
        let due = start + Duration::from_secs_f64((t / self.speed).max(0.0));
        // Sleep in short slices so a signal is seen promptly.
        while !(self.stop)() {
            let now = Instant::now();
            if now >= due {
                break;
            }
            std::thread::sleep((due - now).min(Duration::from_millis(20)));
        }
        let mut g = self.shared.lock();
        g.t = t;
        let taken = std::mem::take(&mut g.pending);
        for (j, u) in &taken {
            if let Some(r) = g.recorded.get_mut(*j) {
                r.push((t, u.clone()));
            }
        }
        taken
    }

    fn due(&self) -> bool {
        let mut last = self
            .last_frame
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner);
        let now = Instant::now();
        if last.is_some_and(|l| now - l < FRAME_EVERY) {
            return false;
        }
        *last = Some(now);
        true
    }

    fn after(&self, t: f64, agents: &[LiveAgent<'_>]) {
        let frame = protocol::state(self.m, t, agents, FRAME_EVENTS);
        self.shared.frames.send_replace(Arc::new(frame));
    }
}

/// The region's name.
pub(crate) fn region_name(m: &CheckedMission, r: RegionId) -> String {
    m.regions.get(r.0 as usize).name.to_string()
}

/// A random access token: 128 bits from the operating system, as hex.
pub(crate) fn token() -> Result<String, String> {
    let mut b = [0u8; 16];
    getrandom::fill(&mut b).map_err(|e| format!("no random bytes for the access token: {e}"))?;
    Ok(b.iter().map(|x| format!("{x:02x}")).collect())
}

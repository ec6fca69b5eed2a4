//! Who is in the run, by zenoh's liveliness tokens: every session declares
//! `missionc/<run>/alive/<name>/<session>` and watches
//! `missionc/<run>/alive/*/*`; an agent is up while one of its sessions'
//! tokens is (a process that opened a new session after a pause has a
//! new token, and its old one's going does not take it down). A
//! token appears when its process's session reaches this one and goes when
//! the session ends: at once when the process exits or is killed (its
//! links close), after zenoh's lease (`--timeout-ms`) when it hangs or is
//! paused. No thread of ours says "alive", and no timer of ours decides.

use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};
use zenoh::liveliness::LivelinessToken;
use zenoh::pubsub::Subscriber;
use zenoh::sample::SampleKind;
use zenoh::Wait;

/// What this process knows of one agent's presence.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Seen {
    /// Its token has not appeared yet.
    #[default]
    Never,
    /// Its token is live.
    Up,
    /// Its token went (its process ended, or was silent past the lease),
    /// at that instant.
    Down(Instant),
}

/// The own token and the watch over the others'.
pub(crate) struct Presence {
    seen: Arc<Mutex<Vec<Tokens>>>,
    _token: LivelinessToken,
    _watch: Subscriber<()>,
}

/// The live tokens of one agent, by session, and when the last went.
#[derive(Clone, Debug, Default)]
struct Tokens {
    live: std::collections::BTreeSet<String>,
    ever: bool,
    went: Option<Instant>,
}

impl Tokens {
    fn seen(&self) -> Seen {
        match (self.live.is_empty(), self.ever, self.went) {
            (false, _, _) => Seen::Up,
            (true, true, Some(t)) => Seen::Down(t),
            _ => Seen::Never,
        }
    }
}

/// The key of agent `name`'s token in run `run`, for its session
/// `session` (`*` for every session).
pub(crate) fn token_key(run: &str, name: &str, session: &str) -> String {
    format!("missionc/{run}/alive/{name}/{session}")
}

impl Presence {
    /// Declares agent `me`'s token and watches the others' (`agents` in
    /// mission order), the tokens already live included.
    pub(crate) fn declare(
        session: &zenoh::Session,
        run: &str,
        agents: &[String],
        me: usize,
    ) -> Result<Presence, String> {
        let name = agents.get(me).cloned().unwrap_or_default();
        let token = session
            .liveliness()
            .declare_token(token_key(run, &name, &session.zid().to_string()))
            .wait()
            .map_err(|e| format!("cannot declare the agent's liveliness token: {e}"))?;
        let seen = Arc::new(Mutex::new(vec![Tokens::default(); agents.len()]));
        let prefix = format!("missionc/{run}/alive/");
        let (s, names) = (Arc::clone(&seen), agents.to_vec());
        let watch = session
            .liveliness()
            .declare_subscriber(token_key(run, "*", "*"))
            .history(true)
            .callback(move |sample| {
                let key = sample.key_expr().as_str();
                let Some((name, session)) =
                    key.strip_prefix(&prefix).and_then(|r| r.split_once('/'))
                else {
                    return;
                };
                let Some(j) = names.iter().position(|a| a == name) else {
                    return;
                };
                if let Ok(mut s) = s.lock() {
                    let t = &mut s[j];
                    match sample.kind() {
                        SampleKind::Put => {
                            t.ever = true;
                            // A few sessions at once at most (a restart, a
                            // pause): more is not an agent of ours.
                            if t.live.len() < 8 {
                                t.live.insert(session.chars().take(64).collect());
                            }
                        }
                        SampleKind::Delete => {
                            t.live.remove(session);
                            t.went = Some(Instant::now());
                        }
                    }
                }
            })
            .wait()
            .map_err(|e| format!("cannot watch the agents' liveliness: {e}"))?;
        Ok(Presence {
            seen,
            _token: token,
            _watch: watch,
        })
    }

    /// What is known of agent `s`'s presence.
    pub(crate) fn of(&self, s: usize) -> Seen {
        self.seen
            .lock()
            .ok()
            .and_then(|v| v.get(s).map(Tokens::seen))
            .unwrap_or_default()
    }
}

/// A thread that notices when this process was paused (SIGSTOP, a
/// suspended machine, a starved scheduler) for longer than the lease: it
/// wakes every [`Watchdog::TICK`] and counts a pause when more than the
/// lease passed between two wakes. A long computation of the run does not
/// count: this thread goes on meanwhile.
pub(crate) struct Watchdog {
    base: Instant,
    /// Nanoseconds after `base` of the last wake.
    last: Arc<AtomicU64>,
    pauses: Arc<AtomicU64>,
    stop: Arc<AtomicBool>,
    lease: Duration,
    thread: Option<std::thread::JoinHandle<()>>,
}

impl Watchdog {
    /// How often it wakes.
    pub(crate) const TICK: Duration = Duration::from_millis(50);

    pub(crate) fn start(lease: Duration) -> Watchdog {
        let base = Instant::now();
        let (last, pauses, stop) = (
            Arc::new(AtomicU64::new(0)),
            Arc::new(AtomicU64::new(0)),
            Arc::new(AtomicBool::new(false)),
        );
        let (l, p, s) = (Arc::clone(&last), Arc::clone(&pauses), Arc::clone(&stop));
        let thread = std::thread::spawn(move || {
            let mut before = Instant::now();
            while !s.load(Ordering::Relaxed) {
                std::thread::sleep(Watchdog::TICK);
                let now = Instant::now();
                if now.duration_since(before) > lease {
                    p.fetch_add(1, Ordering::SeqCst);
                }
                before = now;
                l.store(now.duration_since(base).as_nanos() as u64, Ordering::SeqCst);
            }
        });
        Watchdog {
            base,
            last,
            pauses,
            stop,
            lease,
            thread: Some(thread),
        }
    }

    /// Pauses counted so far, and one more if the thread has not woken
    /// for longer than the lease (it is about to count it).
    pub(crate) fn pauses(&self) -> u64 {
        let last = self.base + Duration::from_nanos(self.last.load(Ordering::SeqCst));
        let counted = self.pauses.load(Ordering::SeqCst);
        let silent = Instant::now().duration_since(last.max(self.base));
        if silent > self.lease + Watchdog::TICK {
            counted + 1
        } else {
            counted
        }
    }
}

impl Drop for Watchdog {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

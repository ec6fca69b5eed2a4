//! Who is in the run, by zenoh's liveliness tokens: every process declares
//! `missionc/<run>/alive/<name>` and watches `missionc/<run>/alive/*`. A
//! token appears when its process's session reaches this one and goes when
//! the session ends: at once when the process exits or is killed (its
//! links close), after zenoh's lease (`--timeout-ms`) when it hangs or is
//! paused. No thread of ours says "alive", and no timer of ours decides.

use std::sync::{Arc, Mutex};
use std::time::Instant;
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
    seen: Arc<Mutex<Vec<Seen>>>,
    _token: LivelinessToken,
    _watch: Subscriber<()>,
}

/// The key of agent `name`'s token in run `run`.
pub(crate) fn token_key(run: &str, name: &str) -> String {
    format!("missionc/{run}/alive/{name}")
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
            .declare_token(token_key(run, &name))
            .wait()
            .map_err(|e| format!("cannot declare the agent's liveliness token: {e}"))?;
        let seen = Arc::new(Mutex::new(vec![Seen::Never; agents.len()]));
        let prefix = token_key(run, "");
        let (s, names) = (Arc::clone(&seen), agents.to_vec());
        let watch = session
            .liveliness()
            .declare_subscriber(token_key(run, "*"))
            .history(true)
            .callback(move |sample| {
                let key = sample.key_expr().as_str();
                let Some(j) = key
                    .strip_prefix(&prefix)
                    .and_then(|n| names.iter().position(|a| a == n))
                else {
                    return;
                };
                let now = match sample.kind() {
                    SampleKind::Put => Seen::Up,
                    SampleKind::Delete => Seen::Down(Instant::now()),
                };
                if let Ok(mut s) = s.lock() {
                    s[j] = now;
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
            .and_then(|v| v.get(s).copied())
            .unwrap_or_default()
    }
}

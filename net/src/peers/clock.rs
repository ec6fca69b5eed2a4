//! Measuring the peers' clocks ([`crate::clocks`]) over [`ZenohPeers`]:
//! every session declares a queryable `missionc/<run>/clock/<name>` that
//! answers with its clock at once (in zenoh's own thread, so the answer
//! does not wait for the run's loop); a process asks each peer's while
//! joining, as soon as the peer is heard, and again every
//! [`PING_EVERY`] during the run. Only the asker gets the answer.

use super::ZenohPeers;
use crate::clocks::{unix_us, Clocks, Offset, PING_EVERY};
use std::sync::{Arc, Mutex};
use std::time::Instant;
use zenoh::query::Queryable;
use zenoh::Wait;

/// The key of agent `name`'s clock in run `run`.
pub(crate) fn clock_key(run: &str, name: &str) -> String {
    format!("missionc/{run}/clock/{name}")
}

/// Agent `name`'s clock, answered to whoever asks.
pub(super) fn declare_clock(
    session: &zenoh::Session,
    run: &str,
    name: &str,
) -> Result<Queryable<()>, String> {
    let key = clock_key(run, name);
    session
        .declare_queryable(key)
        .callback(|q| {
            let _ = q
                .reply(q.key_expr().clone(), unix_us().to_le_bytes().to_vec())
                .wait();
        })
        .wait()
        .map_err(|e| format!("cannot answer for the clock: {e}"))
}

/// What a process has measured, filed from zenoh's threads.
pub(super) type SharedClocks = Arc<Mutex<Clocks>>;

impl ZenohPeers {
    /// What was measured of the peers' clocks.
    pub fn clocks(&self) -> Clocks {
        self.clocks
            .lock()
            .map(|c| c.clone())
            .unwrap_or_else(|e| e.into_inner().clone())
    }

    /// Whether agent `s`'s clock was measured.
    pub(super) fn clock_measured(&self, s: usize) -> bool {
        self.clocks.lock().is_ok_and(|c| c.measured(s))
    }

    /// The run starts: later samples are the run's.
    pub(super) fn clocks_start(&mut self) {
        if let Ok(mut c) = self.clocks.lock() {
            c.start();
        }
    }

    /// Asks agent `s` for its clock; the answer is filed when it comes.
    pub(super) fn ask_clock(&self, s: usize) {
        let Some(name) = self.agents.get(s) else {
            return;
        };
        let clocks = Arc::clone(&self.clocks);
        let sent_us = unix_us();
        let _ = self
            .session
            .get(clock_key(&self.run_id, name))
            .timeout(self.options.timeout)
            .callback(move |reply| {
                let back_us = unix_us();
                let Ok(sample) = reply.result() else {
                    return;
                };
                let bytes = sample.payload().to_bytes();
                let Ok(at) = <[u8; 8]>::try_from(&bytes[..]) else {
                    return;
                };
                if let (Some(o), Ok(mut c)) = (
                    Offset::of(sent_us, u64::from_le_bytes(at), back_us),
                    clocks.lock(),
                ) {
                    c.file(s, o);
                }
            })
            .wait();
    }

    /// During the run: every peer asked again if the last time was
    /// [`PING_EVERY`] ago.
    pub(super) fn ask_clocks_if_due(&mut self) {
        if self.last_ping.is_some_and(|t| t.elapsed() < PING_EVERY) {
            return;
        }
        self.last_ping = Some(Instant::now());
        for s in (0..self.agents.len()).filter(|&s| s != self.me) {
            self.ask_clock(s);
        }
    }
}

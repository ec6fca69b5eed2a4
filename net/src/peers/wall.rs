//! The wall-clock side of [`ZenohPeers`]: the runtime's [`Live`] (ticks
//! of real time from an agreed tick 0, the others' latest states, claims on
//! regions, rejoining).

use super::{unix_ms, ZenohPeers};
use crate::wire::Body;
use missionc_compiler::model::RegionId;
use missionc_runtime::sim::Fence;
use missionc_runtime::sim::{Grant, Live, Resume, Snapshot};
use std::time::{Duration, Instant};

/// A wall-clock run starts this long after the last agent was ready, so
/// that every agent has heard every other's hello by then.
const START_MARGIN: Duration = Duration::from_millis(300);

impl ZenohPeers {
    /// Sets the wall-clock run's tick (the mission's `dt`).
    pub fn wall_clock(&mut self, dt: Duration) {
        self.dt = dt;
    }

    /// Whether agent `s` has left the run: said bye, or its process is
    /// gone.
    fn left(&self, s: usize) -> bool {
        self.inbox.bye(s).is_some() || self.gone(s)
    }

    /// Tick 0 of a wall-clock run: [`START_MARGIN`] after the last agent
    /// was ready, by the system clock (the same instant in every process
    /// on one machine, or on machines whose clocks agree).
    fn epoch(&mut self) -> Instant {
        if let Some(e) = self.epoch {
            return e;
        }
        let last = self
            .ready
            .iter()
            .flatten()
            .copied()
            .fold(self.ready_ms, u64::max);
        // A rejoining process takes the run's tick 0 from the state it
        // was handed.
        let epoch_ms = *self
            .epoch_ms
            .get_or_insert(last.saturating_add(START_MARGIN.as_millis() as u64));
        // A peer's clock may be wrong (or its message hostile): tick 0 is
        // never later than the join time from now, so no process waits
        // longer than it would for a missing peer.
        let most = self.options.join.as_millis() as i128;
        let start = (epoch_ms as i128 - unix_ms() as i128).min(most);
        let now = Instant::now();
        let e = if start >= 0 {
            now + Duration::from_millis(start as u64)
        } else {
            now.checked_sub(Duration::from_millis(start.unsigned_abs() as u64))
                .unwrap_or(now)
        };
        self.epoch = Some(e);
        e
    }
}

impl Live for ZenohPeers {
    fn me(&self) -> usize {
        self.me
    }

    fn tick(&mut self, k: usize) {
        self.tick_now = k as u64;
        self.ask_clocks_if_due();
        let due = self.epoch() + self.dt.saturating_mul(k.min(u32::MAX as usize) as u32);
        loop {
            self.drain();
            self.release();
            if Instant::now() >= due {
                return;
            }
            self.wait_until(due);
        }
    }

    fn human(&mut self) -> Option<Vec<f64>> {
        self.human_input()
    }

    fn returning(&mut self) -> Vec<usize> {
        self.rejoin.take_all_back(self.tick_now)
    }

    fn fence(&mut self) -> Fence {
        self.fence_now()
    }

    fn resume(&mut self, to: &[usize], state: &Resume) {
        self.epoch();
        let epoch_ms = self.epoch_ms.unwrap_or(0);
        self.hand(to, state, epoch_ms);
    }

    fn latest(&mut self, s: usize) -> Option<Snapshot> {
        self.claims.take(s)
    }

    fn gone(&self, s: usize) -> bool {
        self.left(s)
    }

    fn ended(&self, s: usize) -> bool {
        self.inbox.bye(s).is_some()
    }

    fn claim(&mut self, r: Option<RegionId>) -> Grant {
        let gone: Vec<bool> = (0..self.agents.len()).map(|j| self.left(j)).collect();
        self.claims.claim(r.map(|r| r.0), self.tick_now, &|j| {
            gone.get(j).copied().unwrap_or(true)
        })
    }

    fn publish(&mut self, k: usize, snapshot: &Snapshot) {
        self.drain();
        self.release();
        let grants = self.claims.grants(snapshot.region().0, k as u64);
        let bytes = self.say(Body::Live {
            k: k as u64,
            snapshot: Box::new(snapshot.clone()),
            claim: self.claims.mine(),
            grants,
        });
        self.answers.sent(k as u64, bytes);
        if let Some(ros) = &mut self.ros {
            ros.step(k, snapshot);
        }
        if let Some(crash) = self.options.crash.filter(|c| k as u64 >= c.after) {
            (crash.exit)();
        }
    }
}

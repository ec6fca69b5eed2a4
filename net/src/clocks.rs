//! How far each peer's system clock is from this process's, measured by
//! round trip (docs/DISTRIBUTED.md "Clocks"): a ping carries the sender's
//! time; the peer answers at once with it and its own time; the offset is
//! the peer's time less the middle of the round trip, known to within half
//! the round trip. Of the samples of a peer, the one of the shortest round
//! trip is the best estimate; the skew is the largest offset seen.

use std::time::Duration;

/// How often a wall-clock run measures again.
pub const PING_EVERY: Duration = Duration::from_secs(1);

/// One measurement of a peer's clock (microseconds).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Offset {
    /// The peer's clock less this process's.
    pub offset_us: i64,
    /// Within this much (half the round trip).
    pub within_us: u64,
}

impl Offset {
    /// The sample of a ping sent at `sent_us` (this clock), answered at
    /// `at_us` (the peer's clock) and heard back at `back_us` (this
    /// clock); `None` if the answer seems to come before its ping.
    pub fn of(sent_us: u64, at_us: u64, back_us: u64) -> Option<Offset> {
        let rtt = back_us.checked_sub(sent_us)?;
        let middle = sent_us as i128 + (rtt / 2) as i128;
        let offset = (at_us as i128 - middle).clamp(i64::MIN as i128, i64::MAX as i128) as i64;
        Some(Offset {
            offset_us: offset,
            within_us: rtt.div_ceil(2),
        })
    }

    /// How far off the peer's clock certainly is (0 when the
    /// measurement cannot tell it from this one's).
    pub fn at_least_us(&self) -> u64 {
        self.offset_us.unsigned_abs().saturating_sub(self.within_us)
    }

    /// How samples are ranked: the further off for certain the greater;
    /// of those as far, the tighter.
    fn rank(&self) -> (u64, std::cmp::Reverse<u64>) {
        (self.at_least_us(), std::cmp::Reverse(self.within_us))
    }
}

/// What a process has measured of its peers' clocks.
#[derive(Clone, Debug)]
pub struct Clocks {
    /// Per agent: the best sample (shortest round trip) at join.
    joined: Vec<Option<Offset>>,
    /// Per agent: the sample whose offset was the largest during the run.
    worst: Vec<Option<Offset>>,
    /// Whether the run started (later samples are the run's).
    running: bool,
}

impl Clocks {
    /// For a run of `n` agents.
    pub fn new(n: usize) -> Clocks {
        Clocks {
            joined: vec![None; n],
            worst: vec![None; n],
            running: false,
        }
    }

    /// Agent `from` answered a ping: files the sample.
    pub fn file(&mut self, from: usize, sample: Offset) {
        let (Some(joined), Some(worst)) = (self.joined.get_mut(from), self.worst.get_mut(from))
        else {
            return;
        };
        if !self.running && joined.is_none_or(|j| sample.within_us < j.within_us) {
            *joined = Some(sample);
        }
        if worst.is_none_or(|w| sample.rank() > w.rank()) {
            *worst = Some(sample);
        }
    }

    /// The run starts: the samples from now on are the run's.
    pub fn start(&mut self) {
        self.running = true;
    }

    /// Whether agent `s`'s clock was measured.
    pub fn measured(&self, s: usize) -> bool {
        self.joined.get(s).is_some_and(Option::is_some)
    }

    /// Per agent, its clock's offset as measured at join.
    pub fn at_join(&self) -> &[Option<Offset>] {
        &self.joined
    }

    /// The agent whose clock is certainly furthest off, with its sample
    /// (at join, or during the run with `run`).
    pub fn furthest(&self, run: bool) -> Option<(usize, Offset)> {
        let of = if run { &self.worst } else { &self.joined };
        of.iter()
            .enumerate()
            .filter_map(|(s, o)| o.map(|o| (s, o)))
            .max_by_key(|(_, o)| o.rank())
    }

    /// The agents at join whose clocks are certainly further off than
    /// `bound`.
    pub fn over(&self, bound: Duration) -> Vec<(usize, Offset)> {
        let bound = bound.as_micros().min(u64::MAX as u128) as u64;
        self.joined
            .iter()
            .enumerate()
            .filter_map(|(s, o)| o.filter(|o| o.at_least_us() > bound).map(|o| (s, o)))
            .collect()
    }
}

/// This clock, in microseconds since the Unix epoch.
pub fn unix_us() -> u64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_micros().min(u64::MAX as u128) as u64)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_offset_is_the_peers_time_less_the_middle_of_the_round_trip() {
        // Sent at 1000, the peer (2 s ahead) answers at its 2001500, heard
        // back at 2000: the middle is 1500.
        let o = Offset::of(1_000, 2_001_500, 2_000).unwrap();
        assert_eq!(o.offset_us, 2_000_000);
        assert_eq!(o.within_us, 500);
        assert_eq!(o.at_least_us(), 1_999_500);
        // A peer behind.
        let o = Offset::of(10_000, 4_000, 10_010).unwrap();
        assert_eq!(o.offset_us, -6_005);
        // An answer before its ping is no sample.
        assert_eq!(Offset::of(10, 5, 9), None);
        // Within the round trip: nothing certain.
        assert_eq!(Offset::of(0, 30, 100).unwrap().at_least_us(), 0);
    }

    #[test]
    fn the_join_keeps_the_tightest_sample_and_the_run_the_furthest() {
        let mut c = Clocks::new(3);
        c.file(1, Offset::of(0, 5_000, 1_000).unwrap()); // 4500 ± 500
        c.file(1, Offset::of(0, 4_100, 200).unwrap()); // 4000 ± 100
        c.file(1, Offset::of(0, 9_000, 4_000).unwrap()); // 7000 ± 2000
        assert_eq!(c.at_join()[1].unwrap().offset_us, 4_000);
        assert!(c.measured(1) && !c.measured(2));
        c.file(7, Offset::of(0, 1, 2).unwrap()); // not an agent: ignored
        assert!(c.over(Duration::from_millis(3)).iter().any(|x| x.0 == 1));
        assert!(c.over(Duration::from_millis(4)).is_empty());
        c.start();
        c.file(1, Offset::of(0, 50_000, 100).unwrap());
        assert_eq!(c.at_join()[1].unwrap().offset_us, 4_000);
        assert_eq!(c.furthest(true).unwrap().1.offset_us, 49_950);
        assert_eq!(c.furthest(false).unwrap().0, 1);
    }
}

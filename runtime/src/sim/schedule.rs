//! A joint schedule being executed (`coord.rs` plans them): its moves in
//! schedule order, which are complete, and an index of the incomplete ones
//! by agent and by region, so that asking whether an agent's next move may
//! start is a lookup, not a scan of a schedule that may hold tens of
//! thousands of moves (a crowd of hundreds of agents).

use missionc_compiler::model::RegionId;
use std::collections::{BTreeSet, HashMap, VecDeque};

/// A joint schedule being executed.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub(crate) struct GroupRun {
    /// Mission indices of its agents.
    pub(super) agents: Vec<usize>,
    /// `(agent, from, to)` in schedule order.
    pub(super) moves: Vec<(usize, RegionId, RegionId)>,
    pub(super) complete: Vec<bool>,
    pub(super) active: bool,
    /// When it was planned.
    pub(super) since: f64,
    /// Since when no member could move, if none can.
    pub(super) stalled_since: Option<f64>,
    /// `moves` and `complete` indexed (built on first use, kept up to date
    /// as moves complete; rebuilt after a snapshot is read), so that a
    /// schedule of tens of thousands of moves costs each agent's step
    /// O(log moves), not a scan.
    #[serde(skip)]
    index: std::cell::OnceCell<MoveIndex>,
}

/// Equal schedules in the same state of execution (the index is derived).
impl PartialEq for GroupRun {
    fn eq(&self, o: &GroupRun) -> bool {
        (&self.agents, &self.moves, &self.complete, self.active)
            == (&o.agents, &o.moves, &o.complete, o.active)
            && self.since.to_bits() == o.since.to_bits()
            && self.stalled_since.map(f64::to_bits) == o.stalled_since.map(f64::to_bits)
    }
}

/// The incomplete moves of a [`GroupRun`]: each agent's in order, each
/// region's (into or out of it) in order, and how many there are.
#[derive(Clone, Debug, Default)]
struct MoveIndex {
    by_agent: HashMap<usize, VecDeque<usize>>,
    by_region: HashMap<RegionId, BTreeSet<usize>>,
    left: usize,
}

impl MoveIndex {
    fn build(moves: &[(usize, RegionId, RegionId)], complete: &[bool]) -> MoveIndex {
        let mut ix = MoveIndex::default();
        for (k, &(a, from, to)) in moves.iter().enumerate() {
            if complete[k] {
                continue;
            }
            ix.by_agent.entry(a).or_default().push_back(k);
            ix.by_region.entry(from).or_default().insert(k);
            ix.by_region.entry(to).or_default().insert(k);
            ix.left += 1;
        }
        ix
    }
}

impl GroupRun {
    pub(super) fn new(
        agents: Vec<usize>,
        moves: Vec<(usize, RegionId, RegionId)>,
        t: f64,
    ) -> GroupRun {
        GroupRun {
            agents,
            complete: vec![false; moves.len()],
            moves,
            active: true,
            since: t,
            stalled_since: None,
            index: std::cell::OnceCell::new(),
        }
    }

    fn index(&self) -> &MoveIndex {
        self.index
            .get_or_init(|| MoveIndex::build(&self.moves, &self.complete))
    }

    /// The first move of `agent` not yet complete.
    pub(super) fn next_move(&self, agent: usize) -> Option<usize> {
        self.index()
            .by_agent
            .get(&agent)
            .and_then(|q| q.front().copied())
    }

    /// The region `agent` may head for now, if its next move may start:
    /// every earlier move into or out of that region is complete (the
    /// agent's own earlier moves are).
    pub(super) fn permit(&self, agent: usize) -> Option<RegionId> {
        let k = self.next_move(agent)?;
        let to = self.moves[k].2;
        let first = self
            .index()
            .by_region
            .get(&to)
            .and_then(|s| s.first().copied());
        (first == Some(k)).then_some(to)
    }

    /// Marks move `k` (its agent's next) complete.
    pub(super) fn complete_move(&mut self, k: usize) {
        if std::mem::replace(&mut self.complete[k], true) {
            return;
        }
        let (a, from, to) = self.moves[k];
        if let Some(ix) = self.index.get_mut() {
            if let Some(q) = ix.by_agent.get_mut(&a) {
                if q.front() == Some(&k) {
                    q.pop_front();
                } else {
                    q.retain(|&j| j != k);
                }
            }
            for r in [from, to] {
                if let Some(s) = ix.by_region.get_mut(&r) {
                    s.remove(&k);
                }
            }
            ix.left -= 1;
        }
    }

    /// Whether every move is complete.
    pub(super) fn finished(&self) -> bool {
        self.index().left == 0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The rule `permit` keeps, read off the moves directly: every earlier
    /// move by another agent into or out of the target region is complete.
    fn permit_by_scan(g: &GroupRun, agent: usize) -> Option<RegionId> {
        let k = (0..g.moves.len()).find(|&k| g.moves[k].0 == agent && !g.complete[k])?;
        let to = g.moves[k].2;
        (0..k)
            .all(|j| {
                g.complete[j] || g.moves[j].0 == agent || (g.moves[j].1 != to && g.moves[j].2 != to)
            })
            .then_some(to)
    }

    #[test]
    fn the_index_permits_exactly_what_the_rule_does() {
        // Random schedules over a few agents and regions, executed by
        // completing, at each turn, one permitted move chosen at random.
        let mut seed = 0x9e37_79b9_7f4a_7c15u64;
        let mut rnd = |m: u64| {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            seed % m
        };
        for _ in 0..300 {
            let agents = 1 + rnd(4) as usize;
            let mut at: Vec<u32> = (0..agents as u32).collect();
            let mut moves = Vec::new();
            for _ in 0..rnd(30) {
                let a = rnd(agents as u64) as usize;
                let to = rnd(8) as u32;
                if to != at[a] {
                    moves.push((a, RegionId(at[a]), RegionId(to)));
                    at[a] = to;
                }
            }
            let mut g = GroupRun::new((0..agents).collect(), moves, 0.0);
            // A copy read back as a snapshot is: no index until first use.
            loop {
                let allowed: Vec<usize> = (0..agents)
                    .filter(|&a| {
                        assert_eq!(g.permit(a), permit_by_scan(&g, a));
                        g.permit(a).is_some()
                    })
                    .collect();
                assert_eq!(g.finished(), g.complete.iter().all(|&c| c));
                if allowed.is_empty() {
                    break;
                }
                let a = allowed[rnd(allowed.len() as u64) as usize];
                let k = g.next_move(a).unwrap();
                g.complete_move(k);
                if rnd(5) == 0 {
                    g = postcard::from_bytes(&postcard::to_stdvec(&g).unwrap()).unwrap();
                }
            }
            // A schedule in order is always executable to its end.
            assert!(g.finished(), "{:?}", g.moves);
        }
    }
}

//! Group planning: a joint schedule for a deadlocked group of agents over
//! the region graph, found by a weighted A* over the group's joint
//! configurations (one agent moves to a free neighbouring region per step;
//! the agents outside the group stay where they are). The cost of a move is
//! the sum of the weights of the agents still on their way, so an agent of
//! higher priority (a larger weight) reaches its goal earlier; the heuristic
//! (each such agent's weighted distance to its goal) is a lower bound.

use std::cmp::Ordering;
use std::collections::{BinaryHeap, HashMap};

/// Most joint configurations one group search may store; the limit keeps a
/// large group from exhausting memory (a configuration of 8 agents is about
/// 100 bytes).
pub const MAX_GROUP_NODES: usize = 300_000;

/// Most agents planned jointly.
pub const MAX_GROUP_AGENTS: usize = 12;

/// One agent of the group.
pub(crate) struct Member {
    pub start: u32,
    /// The region it must reach, if it still has one.
    pub goal: Option<u32>,
    pub weight: f64,
    /// Its neighbours, for every region (the regions it may enter only).
    pub next: Vec<Vec<u32>>,
}

/// Why there is no schedule.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum NoSchedule {
    /// A member cannot reach its goal even alone.
    Unreachable(usize),
    /// Every configuration reachable was tried.
    None,
    /// [`MAX_GROUP_NODES`] was reached.
    Budget,
}

/// A move: `(member, from, to)`.
pub(crate) type Move = (usize, u32, u32);

struct Node {
    pos: Vec<u32>,
    bits: u32,
    g: f64,
    parent: u32,
    mv: Move,
}

#[derive(PartialEq)]
struct Open(f64, u32);
impl Eq for Open {}
impl Ord for Open {
    fn cmp(&self, o: &Self) -> Ordering {
        o.0.total_cmp(&self.0).then(o.1.cmp(&self.1))
    }
}
impl PartialOrd for Open {
    fn partial_cmp(&self, o: &Self) -> Option<Ordering> {
        Some(self.cmp(o))
    }
}

/// Distances to `goal` over `next` (breadth first on the reversed graph).
fn distances(next: &[Vec<u32>], goal: u32) -> Vec<u32> {
    let n = next.len();
    let mut rev: Vec<Vec<u32>> = vec![Vec::new(); n];
    for (r, out) in next.iter().enumerate() {
        for &q in out {
            rev[q as usize].push(r as u32);
        }
    }
    let mut d = vec![u32::MAX; n];
    d[goal as usize] = 0;
    let mut queue = std::collections::VecDeque::from([goal]);
    while let Some(r) = queue.pop_front() {
        for &p in &rev[r as usize] {
            if d[p as usize] == u32::MAX {
                d[p as usize] = d[r as usize] + 1;
                queue.push_back(p);
            }
        }
    }
    d
}

/// A joint schedule of `members` among the regions `fixed` (occupied by
/// agents outside the group), or why there is none.
pub(crate) fn schedule(
    members: &[Member],
    fixed: &[bool],
    inflation: f64,
) -> Result<Vec<Move>, NoSchedule> {
    let dist: Vec<Option<Vec<u32>>> = members
        .iter()
        .map(|mb| mb.goal.map(|g| distances(&mb.next, g)))
        .collect();
    for (i, (mb, d)) in members.iter().zip(&dist).enumerate() {
        if d.as_ref().is_some_and(|d| d[mb.start as usize] == u32::MAX) {
            return Err(NoSchedule::Unreachable(i));
        }
    }
    let all: u32 = members
        .iter()
        .enumerate()
        .filter(|(_, mb)| mb.goal.is_some())
        .fold(0, |acc, (i, _)| acc | (1 << i));
    let reached = |pos: &[u32], bits: u32| {
        members.iter().enumerate().fold(bits, |acc, (i, mb)| {
            if mb.goal == Some(pos[i]) {
                acc | (1 << i)
            } else {
                acc
            }
        })
    };
    let h = |pos: &[u32], bits: u32| -> f64 {
        members
            .iter()
            .enumerate()
            .filter(|(i, _)| bits & (1 << i) == 0)
            .map(|(i, mb)| {
                dist[i]
                    .as_ref()
                    .map_or(0.0, |d| mb.weight * f64::from(d[pos[i] as usize]))
            })
            .sum()
    };
    let pending = |bits: u32| -> f64 {
        members
            .iter()
            .enumerate()
            .filter(|(i, mb)| mb.goal.is_some() && bits & (1 << i) == 0)
            .map(|(_, mb)| mb.weight)
            .sum::<f64>()
            + 1e-3
    };
    let start: Vec<u32> = members.iter().map(|mb| mb.start).collect();
    let bits0 = reached(&start, 0);
    let mut nodes = vec![Node {
        pos: start.clone(),
        bits: bits0,
        g: 0.0,
        parent: u32::MAX,
        mv: (0, 0, 0),
    }];
    let mut best: HashMap<(Vec<u32>, u32), u32> = HashMap::from([((start.clone(), bits0), 0)]);
    let mut open = BinaryHeap::from([Open(inflation * h(&start, bits0), 0)]);
    let mut closed = vec![false];
    while let Some(Open(_, id)) = open.pop() {
        let id_us = id as usize;
        if closed[id_us] {
            continue;
        }
        closed[id_us] = true;
        if nodes[id_us].bits & all == all {
            let mut moves = Vec::new();
            let mut cur = id;
            while nodes[cur as usize].parent != u32::MAX {
                moves.push(nodes[cur as usize].mv);
                cur = nodes[cur as usize].parent;
            }
            moves.reverse();
            return Ok(moves);
        }
        let (pos, bits, g) = (nodes[id_us].pos.clone(), nodes[id_us].bits, nodes[id_us].g);
        let cost = pending(bits);
        for (i, mb) in members.iter().enumerate() {
            for &q in &mb.next[pos[i] as usize] {
                if fixed[q as usize] || pos.contains(&q) {
                    continue;
                }
                let mut p2 = pos.clone();
                p2[i] = q;
                let b2 = reached(&p2, bits);
                let g2 = g + cost;
                let key = (p2, b2);
                if let Some(&old) = best.get(&key) {
                    if nodes[old as usize].g <= g2 {
                        continue;
                    }
                }
                if nodes.len() >= MAX_GROUP_NODES {
                    return Err(NoSchedule::Budget);
                }
                let nid = nodes.len() as u32;
                let f = g2 + inflation * h(&key.0, b2);
                nodes.push(Node {
                    pos: key.0.clone(),
                    bits: b2,
                    g: g2,
                    parent: id,
                    mv: (i, pos[i], q),
                });
                closed.push(false);
                best.insert(key, nid);
                open.push(Open(f, nid));
            }
        }
    }
    Err(NoSchedule::None)
}

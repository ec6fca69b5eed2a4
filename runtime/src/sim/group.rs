//! Group planning: a joint schedule for a deadlocked group of agents over
//! the region graph (one agent moves to a free neighbouring region per step;
//! the agents outside the group stay where they are).
//!
//! An agent's task here is to *reach* its goal region once: after that it
//! may be moved anywhere (its `F` task stays satisfied). Moves are
//! reversible, so from any configuration reachable from the start every
//! other one is reachable again: if some schedule gets every agent to its
//! goal, then after any agent has reached its own, one still exists. The
//! schedule is therefore built one agent at a time, in priority order: an
//! A* over joint configurations that ends when that agent reaches its goal
//! (moving the others out of the way as needed), then the next agent from
//! where everyone is. This is complete (within the budget) and far smaller
//! than a search for all goals at once.

use std::cmp::Ordering;
use std::collections::{BinaryHeap, HashMap, VecDeque};

pub use missionc_diagnostics::limits::MAX_GROUP_NODES;

pub use missionc_diagnostics::limits::MAX_GROUP_AGENTS;

/// One agent of the group, in priority order (the first goes first).
pub(crate) struct Member {
    pub start: u32,
    /// The region it must reach, if it still has one.
    pub goal: Option<u32>,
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
    g: u32,
    parent: u32,
    mv: Move,
}

#[derive(PartialEq, Eq)]
struct Open(u32, u32, u32);
impl Ord for Open {
    fn cmp(&self, o: &Self) -> Ordering {
        // Smallest f first, then the deepest (largest g), then the oldest.
        o.0.cmp(&self.0)
            .then(self.1.cmp(&o.1))
            .then(o.2.cmp(&self.2))
    }
}
impl PartialOrd for Open {
    fn partial_cmp(&self, o: &Self) -> Option<Ordering> {
        Some(self.cmp(o))
    }
}

/// Distances to `goal` over `next` (breadth first on the reversed graph).
fn distances(next: &[Vec<u32>], goal: u32) -> Vec<u32> {
    distances_over(next, goal, &|_| true)
}

/// Distances to `goal` over the regions `open` admits (breadth first on
/// the reversed graph; `u32::MAX` where it cannot be reached).
pub(crate) fn distances_over(next: &[Vec<u32>], goal: u32, open: &dyn Fn(u32) -> bool) -> Vec<u32> {
    let n = next.len();
    let mut rev: Vec<Vec<u32>> = vec![Vec::new(); n];
    for (r, out) in next.iter().enumerate() {
        for &q in out {
            rev[q as usize].push(r as u32);
        }
    }
    let mut d = vec![u32::MAX; n];
    d[goal as usize] = 0;
    let mut queue = VecDeque::from([goal]);
    while let Some(r) = queue.pop_front() {
        for &p in &rev[r as usize] {
            if d[p as usize] == u32::MAX && open(p) {
                d[p as usize] = d[r as usize] + 1;
                queue.push_back(p);
            }
        }
    }
    d
}

/// A joint schedule of `members` among the regions `fixed` (occupied by
/// agents outside the group), or why there is none.
///
/// `full`: after the first A* (at most [`MAX_GROUP_NODES`]/30
/// configurations, the fewest moves) runs out, a greedier one gets the
/// whole budget; without it the caller has the crowd search to try next.
pub(crate) fn schedule(
    members: &[Member],
    fixed: &[bool],
    full: bool,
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
    let mut pos: Vec<u32> = members.iter().map(|mb| mb.start).collect();
    let mut reached: Vec<bool> = members
        .iter()
        .zip(&pos)
        .map(|(mb, &p)| mb.goal.is_none_or(|g| g == p))
        .collect();
    let mut moves = Vec::new();
    for i in 0..members.len() {
        if reached[i] {
            continue;
        }
        let Some(d) = dist[i].as_ref() else { continue };
        // Shortest first; when that is too large, greedier.
        let part = match reach(members, fixed, &pos, i, d, 1, MAX_GROUP_NODES / 30) {
            Err(NoSchedule::Budget) if full => {
                reach(members, fixed, &pos, i, d, 4, MAX_GROUP_NODES)?
            }
            r => r?,
        };
        for &(j, _, to) in &part {
            pos[j] = to;
            if members[j].goal == Some(to) {
                reached[j] = true;
            }
        }
        moves.extend(part);
    }
    Ok(moves)
}

/// The fewest moves from `start` after which member `i` is at its goal
/// (`d`: distances to it), by A* over joint configurations (with the
/// heuristic multiplied by `inflation`: at most that many times the fewest)
/// storing at most `budget` configurations.
fn reach(
    members: &[Member],
    fixed: &[bool],
    start: &[u32],
    i: usize,
    d: &[u32],
    inflation: u32,
    budget: usize,
) -> Result<Vec<Move>, NoSchedule> {
    // The target's distance, plus how many others stand on its shortest
    // way (each must move at least once): still a lower bound on the moves.
    let on_way = |pos: &[u32]| -> u32 {
        let mut cur = pos[i];
        let mut blockers = 0;
        while d[cur as usize] > 0 {
            let Some(&nx) = members[i].next[cur as usize]
                .iter()
                .find(|&&q| d[q as usize] + 1 == d[cur as usize])
            else {
                break;
            };
            if pos.contains(&nx) {
                blockers += 1;
            }
            cur = nx;
        }
        blockers
    };
    let h = |pos: &[u32]| {
        d[pos[i] as usize]
            .saturating_add(on_way(pos))
            .saturating_mul(inflation)
    };
    let mut nodes = vec![Node {
        pos: start.to_vec(),
        g: 0,
        parent: u32::MAX,
        mv: (0, 0, 0),
    }];
    let mut best: HashMap<Vec<u32>, u32> = HashMap::from([(start.to_vec(), 0)]);
    let mut open = BinaryHeap::from([Open(h(start), 0, 0)]);
    while let Some(Open(_, _, id)) = open.pop() {
        let (pos, g) = (nodes[id as usize].pos.clone(), nodes[id as usize].g);
        if best.get(&pos) != Some(&id) {
            continue;
        }
        if d[pos[i] as usize] == 0 {
            let mut out = Vec::new();
            let mut cur = id;
            while nodes[cur as usize].parent != u32::MAX {
                out.push(nodes[cur as usize].mv);
                cur = nodes[cur as usize].parent;
            }
            out.reverse();
            return Ok(out);
        }
        for (j, mb) in members.iter().enumerate() {
            for &q in &mb.next[pos[j] as usize] {
                if fixed[q as usize] || pos.contains(&q) {
                    continue;
                }
                let mut p2 = pos.clone();
                p2[j] = q;
                if let Some(&old) = best.get(&p2) {
                    if nodes[old as usize].g <= g + 1 {
                        continue;
                    }
                }
                if nodes.len() >= budget {
                    return Err(NoSchedule::Budget);
                }
                let nid = nodes.len() as u32;
                let f = (g + 1).saturating_add(h(&p2));
                best.insert(p2.clone(), nid);
                nodes.push(Node {
                    pos: p2,
                    g: g + 1,
                    parent: id,
                    mv: (j, pos[j], q),
                });
                open.push(Open(f, g + 1, nid));
            }
        }
    }
    Err(NoSchedule::None)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A path graph `0 - 1 - … - (n-1)` with a pocket `n` above `pocket`.
    fn corridor(n: u32, pocket: Option<u32>) -> Vec<Vec<u32>> {
        let mut next: Vec<Vec<u32>> = (0..n)
            .map(|r| {
                let mut v = Vec::new();
                if r > 0 {
                    v.push(r - 1);
                }
                if r + 1 < n {
                    v.push(r + 1);
                }
                v
            })
            .collect();
        if let Some(p) = pocket {
            next[p as usize].push(n);
            next.push(vec![p]);
        }
        next
    }

    fn check(members: &[Member], fixed: &[bool], moves: &[Move]) {
        let mut pos: Vec<u32> = members.iter().map(|m| m.start).collect();
        let mut reached: Vec<bool> = members.iter().map(|m| m.goal.is_none()).collect();
        for (i, m) in members.iter().enumerate() {
            reached[i] |= m.goal == Some(pos[i]);
        }
        for &(j, from, to) in moves {
            assert_eq!(pos[j], from);
            assert!(members[j].next[from as usize].contains(&to));
            assert!(!fixed[to as usize] && !pos.contains(&to), "{to} is taken");
            pos[j] = to;
            reached[j] |= members[j].goal == Some(to);
        }
        assert!(reached.iter().all(|&r| r), "{moves:?}");
    }

    #[test]
    fn a_swap_needs_the_pocket() {
        let next = corridor(5, Some(2));
        let members = vec![
            Member {
                start: 0,
                goal: Some(4),
                next: next.clone(),
            },
            Member {
                start: 4,
                goal: Some(0),
                next: next.clone(),
            },
        ];
        let fixed = vec![false; 6];
        let moves = schedule(&members, &fixed, true).unwrap();
        check(&members, &fixed, &moves);
        let next = corridor(5, None);
        let members: Vec<Member> = members
            .into_iter()
            .map(|m| Member {
                next: next.clone(),
                ..m
            })
            .collect();
        assert_eq!(schedule(&members, &[false; 5], true), Err(NoSchedule::None));
    }

    #[test]
    fn eight_agents_pass_each_other_through_four_pockets() {
        // Cells 0..11 in a row, pockets above 2, 4, 6, 8; four agents each
        // side swap ends.
        let mut next = corridor(11, None);
        for (k, p) in [2u32, 4, 6, 8].iter().enumerate() {
            let id = 11 + k as u32;
            next[*p as usize].push(id);
            next.push(vec![*p]);
        }
        let starts = [0u32, 1, 2, 3, 7, 8, 9, 10];
        let members: Vec<Member> = (0..8)
            .map(|i| Member {
                start: starts[i],
                goal: Some(starts[7 - i]),
                next: next.clone(),
            })
            .collect();
        let fixed = vec![false; 15];
        let t0 = std::time::Instant::now();
        let moves = schedule(&members, &fixed, true).unwrap();
        check(&members, &fixed, &moves);
        eprintln!("{} moves in {:?}", moves.len(), t0.elapsed());
    }
}

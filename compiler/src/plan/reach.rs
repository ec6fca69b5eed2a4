//! Which targets an agent can reach at all, for many agents at once: the
//! first check of `check`'s feasibility (`feasibility.rs`, "a target no
//! run reaches, ignoring time").
//!
//! For each transition system and set of regions an unbounded hard `G`
//! forbids, the open regions are split once into strongly connected
//! components (petgraph's Tarjan), which the system's transitions order
//! into a DAG. An agent's question is then where its start's component
//! leads, asked once per component, and whether a target holds in one of
//! those components, looked up through the regions its propositions name
//! instead of evaluated in every region. So a mission of thousands of
//! agents on one map costs about one pass over the map, not one per agent.

use crate::mitl::Beta;
use crate::model::{CheckedMission, RegionId};
use crate::wts::Wts;
use petgraph::graph::{DiGraph, NodeIndex};
use rustc_hash::FxHashMap as HashMap;

/// Reachability over the open regions of one transition system.
pub(super) struct Reach {
    /// Each region's component; [`CLOSED`] for a forbidden region.
    comp: Vec<u32>,
    /// The components each component has transitions into (itself not).
    next: Vec<Vec<u32>>,
    /// The regions of each component (for targets a negation makes hold
    /// almost everywhere).
    members: Vec<Vec<u32>>,
    /// Per start component, the components reachable from it, sorted.
    from: HashMap<u32, Vec<u32>>,
}

const CLOSED: u32 = u32::MAX;

impl Reach {
    /// The components of `wts` without the regions `forbidden` marks.
    pub(super) fn new(wts: &Wts, forbidden: &[bool]) -> Reach {
        let n = forbidden.len();
        let mut g: DiGraph<(), ()> = DiGraph::with_capacity(n, wts.len());
        for _ in 0..n {
            g.add_node(());
        }
        for r in (0..n).filter(|&r| !forbidden[r]) {
            for t in wts.outgoing(RegionId(r as u32)) {
                let to = t.to.0 as usize;
                if to < n && !forbidden[to] {
                    g.add_edge(NodeIndex::new(r), NodeIndex::new(to), ());
                }
            }
        }
        let mut comp = vec![CLOSED; n];
        let mut members = Vec::new();
        for scc in petgraph::algo::tarjan_scc(&g) {
            let c = members.len() as u32;
            let open: Vec<u32> = scc
                .iter()
                .map(|v| v.index() as u32)
                .filter(|&r| !forbidden[r as usize])
                .collect();
            if open.is_empty() {
                continue;
            }
            for &r in &open {
                comp[r as usize] = c;
            }
            members.push(open);
        }
        let mut next = vec![Vec::new(); members.len()];
        for (r, &c) in comp.iter().enumerate() {
            if c == CLOSED {
                continue;
            }
            for t in wts.outgoing(RegionId(r as u32)) {
                let d = comp.get(t.to.0 as usize).copied().unwrap_or(CLOSED);
                if d != CLOSED && d != c {
                    next[c as usize].push(d);
                }
            }
        }
        for v in &mut next {
            v.sort_unstable();
            v.dedup();
        }
        Reach {
            comp,
            next,
            members,
            from: HashMap::default(),
        }
    }

    /// Whether a region where `target` holds can be reached from `start`
    /// without entering a forbidden region (`start` itself counts).
    pub(super) fn reaches(&mut self, m: &CheckedMission, start: RegionId, target: &Beta) -> bool {
        let Some(&c) = self.comp.get(start.0 as usize).filter(|&&c| c != CLOSED) else {
            // A forbidden start reaches nothing (the hard part fails at
            // time 0, which another check reports).
            return false;
        };
        let next = &self.next;
        let comps = self.from.entry(c).or_insert_with(|| {
            let mut seen = vec![c];
            let mut stack = vec![c];
            let mut mark: HashMap<u32, ()> = HashMap::default();
            mark.insert(c, ());
            while let Some(x) = stack.pop() {
                for &y in &next[x as usize] {
                    if mark.insert(y, ()).is_none() {
                        seen.push(y);
                        stack.push(y);
                    }
                }
            }
            seen.sort_unstable();
            seen
        });
        let holds = |r: u32| target.eval(&|p| m.holds(p, RegionId(r)));
        let inside = |r: u32| {
            let rc = self.comp.get(r as usize).copied().unwrap_or(CLOSED);
            rc != CLOSED && comps.binary_search(&rc).is_ok()
        };
        match candidates(m, target) {
            Some(rs) => rs.into_iter().any(|r| inside(r) && holds(r)),
            None => comps
                .iter()
                .any(|&x| self.members[x as usize].iter().any(|&r| holds(r))),
        }
    }
}

/// The regions outside which `target` cannot hold, when it has no
/// negation (so holds only where one of its propositions does), else
/// `None`.
fn candidates(m: &CheckedMission, target: &Beta) -> Option<Vec<u32>> {
    fn collect(m: &CheckedMission, b: &Beta, out: &mut Vec<u32>) -> bool {
        match b {
            Beta::False => true,
            Beta::True | Beta::Not(_) => false,
            Beta::Atom(p) => {
                out.extend(m.regions_where(p).iter().map(|r| r.0));
                true
            }
            Beta::And(bs) | Beta::Or(bs) => bs.iter().all(|b| collect(m, b, out)),
        }
    }
    let mut out = Vec::new();
    if !collect(m, target, &mut out) {
        return None;
    }
    out.sort_unstable();
    out.dedup();
    Some(out)
}

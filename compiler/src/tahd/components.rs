//! The TAhd's reachable locations, component by component: monitors that
//! share a proposition are searched together (petgraph's union-find), over
//! the time regions the specification's constants cut; `mod.rs` combines
//! the components' evaluations.

use super::*;

/// A time region: a point `{c}` or an open interval.
#[derive(Clone, Copy, Debug)]
pub(super) struct Region {
    pub(super) lo: f64,
    pub(super) hi: f64,
    pub(super) point: bool,
}

impl Region {
    pub(super) fn representative(&self) -> f64 {
        if self.point {
            self.lo
        } else if self.hi.is_infinite() {
            self.lo + 1.0
        } else {
            (self.lo + self.hi) / 2.0
        }
    }
}

pub(super) fn regions(subs: &[Subformula]) -> Vec<Region> {
    let mut cs: Vec<f64> = vec![0.0];
    for s in subs {
        for c in [s.a, s.b] {
            if c.is_finite() {
                cs.push(c);
            }
        }
    }
    cs.sort_by(f64::total_cmp);
    cs.dedup_by(|x, y| (*x - *y).abs() <= TIME_EPS);
    let mut rs = Vec::with_capacity(2 * cs.len());
    for (i, &c) in cs.iter().enumerate() {
        rs.push(Region {
            lo: c,
            hi: c,
            point: true,
        });
        let next = cs.get(i + 1).copied().unwrap_or(f64::INFINITY);
        rs.push(Region {
            lo: c,
            hi: next,
            point: false,
        });
    }
    rs
}

pub(super) fn atoms(b: &Beta, out: &mut Vec<Prop>) {
    match b {
        Beta::Atom(p) => out.push(*p),
        Beta::Not(x) => atoms(x, out),
        Beta::And(xs) | Beta::Or(xs) => xs.iter().for_each(|x| atoms(x, out)),
        Beta::True | Beta::False => {}
    }
}

/// A group of monitors searched together.
pub(super) struct Component {
    pub(super) monitors: Vec<usize>,
    /// Possible truth vectors of all inputs of the component, in monitor order.
    pub(super) outcomes: Vec<Vec<bool>>,
}

pub(super) fn components(monitors: &[Monitor]) -> Vec<Component> {
    let n = monitors.len();
    // Monitors that share a proposition are one component (petgraph's union-find).
    let mut sets: petgraph::unionfind::UnionFind<usize> = petgraph::unionfind::UnionFind::new(n);
    let atom_lists: Vec<Vec<Prop>> = monitors
        .iter()
        .map(|m| {
            let mut v = Vec::new();
            m.inputs().iter().for_each(|b| atoms(b, &mut v));
            v.sort_unstable();
            v.dedup();
            v
        })
        .collect();
    let mut owner: HashMap<Prop, usize> = HashMap::new();
    for (i, atoms) in atom_lists.iter().enumerate() {
        for p in atoms {
            match owner.get(p) {
                Some(&j) => {
                    sets.union(i, j);
                }
                None => {
                    owner.insert(*p, i);
                }
            }
        }
    }
    let mut groups: Vec<Vec<usize>> = Vec::new();
    let mut root_of: HashMap<usize, usize> = HashMap::new();
    for i in 0..n {
        let r = sets.find_mut(i);
        let g = *root_of.entry(r).or_insert_with(|| {
            groups.push(Vec::new());
            groups.len() - 1
        });
        groups[g].push(i);
    }
    let mut out = Vec::new();
    for g in groups {
        let mut all: Vec<Prop> = g
            .iter()
            .flat_map(|&i| atom_lists[i].iter().copied())
            .collect();
        all.sort_unstable();
        all.dedup();
        let split = all.len() > MAX_COMPONENT_ATOMS || g.len() > MAX_COMPONENT_MONITORS;
        let parts: Vec<Vec<usize>> = if split {
            g.iter().map(|&i| vec![i]).collect()
        } else {
            vec![g]
        };
        for part in parts {
            let mut atoms: Vec<Prop> = part
                .iter()
                .flat_map(|&i| atom_lists[i].iter().copied())
                .collect();
            atoms.sort_unstable();
            atoms.dedup();
            let inputs: Vec<&Beta> = part.iter().flat_map(|&i| monitors[i].inputs()).collect();
            let outcomes = if atoms.len() <= MAX_COMPONENT_ATOMS {
                let mut set: Vec<Vec<bool>> = Vec::new();
                let mut seen = HashSet::new();
                for bits in 0..(1u64 << atoms.len()) {
                    let val = |p: Prop| atoms.binary_search(&p).is_ok_and(|k| bits & (1 << k) != 0);
                    let v: Vec<bool> = inputs.iter().map(|b| b.eval(&val)).collect();
                    if seen.insert(v.clone()) {
                        set.push(v);
                    }
                }
                set
            } else {
                // One monitor over too many atoms: every input vector is assumed possible.
                let q = inputs.len();
                (0..(1u32 << q))
                    .map(|bits| (0..q).map(|i| bits & (1 << i) != 0).collect())
                    .collect()
            };
            out.push(Component {
                monitors: part,
                outcomes,
            });
        }
    }
    out
}

/// A set of region indices (at most `2 · (2 · MAX_SUBFORMULAS + 1)` regions).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub(super) struct RegionSet([u64; 3]);

impl RegionSet {
    pub(super) fn insert(&mut self, r: usize) {
        if r < 192 {
            self.0[r / 64] |= 1 << (r % 64);
        }
    }
    pub(super) fn and(self, o: RegionSet) -> RegionSet {
        RegionSet([self.0[0] & o.0[0], self.0[1] & o.0[1], self.0[2] & o.0[2]])
    }
    pub(super) fn first(self) -> Option<usize> {
        self.0
            .iter()
            .enumerate()
            .find(|(_, w)| **w != 0)
            .map(|(i, w)| i * 64 + w.trailing_zeros() as usize)
    }
    pub(super) const ALL: RegionSet = RegionSet([u64::MAX; 3]);
}

/// Search of one component over (evaluations, region of the last
/// observation); returns the reachable tuples, sorted, each with the
/// regions in which it is reached.
pub(super) fn search_component(
    monitors: &[Monitor],
    c: &Component,
    regions: &[Region],
) -> Vec<(Vec<Eval>, RegionSet)> {
    let n = regions.len();
    let mut per: Vec<HashSet<Vec<Eval>>> = vec![HashSet::new(); n];
    let start = vec![Eval::Unc; c.monitors.len()];
    let mut queue: Vec<(Vec<Eval>, i32)> = vec![(start, -1)];
    let mut seen: HashSet<(Vec<Eval>, i32)> = HashSet::new();
    let widths: Vec<usize> = c
        .monitors
        .iter()
        .map(|&m| monitors[m].inputs().len())
        .collect();
    while let Some((tuple, r)) = queue.pop() {
        let next_regions: Vec<usize> = if r < 0 {
            vec![0]
        } else if regions[r as usize].point {
            (r as usize + 1..n).collect()
        } else {
            (r as usize..n).collect()
        };
        for r2 in next_regions {
            let tau = regions[r2].representative();
            'outcome: for o in &c.outcomes {
                let mut next = Vec::with_capacity(tuple.len());
                let mut at = 0;
                for (j, &m) in c.monitors.iter().enumerate() {
                    let ins = &o[at..at + widths[j]];
                    at += widths[j];
                    match monitors[m].step(tuple[j], ins, tau) {
                        Some(e) => next.push(e),
                        None => continue 'outcome,
                    }
                }
                let key = (next, r2 as i32);
                if seen.insert(key.clone()) {
                    per[r2].insert(key.0.clone());
                    queue.push(key);
                }
            }
        }
    }
    // Each tuple with the set of regions it is reached in.
    let mut masks: HashMap<Vec<Eval>, RegionSet> = HashMap::new();
    for (r, set) in per.into_iter().enumerate() {
        for t in set {
            masks.entry(t).or_default().insert(r);
        }
    }
    let mut v: Vec<(Vec<Eval>, RegionSet)> = masks.into_iter().collect();
    v.sort_by(|a, b| a.0.cmp(&b.0));
    v
}

//! Nested conjuncts whose propositions decide them over the mission's
//! regions (SEMANTICS.md §12.1): an `F` or `U` whose target holds in no
//! region can never be met (M0406), a `G` whose body holds in every region
//! always holds (M0407). Warnings with the reason; the planner still reads
//! the formula as written.

use crate::ids::Prop;
use crate::mitl::{Beta, Nested, Tree};
use crate::regions::Regions;
use missionc_diagnostics::{Code, Diagnostic};

/// The ways a proposition can be valued in some region: each label set in
/// use with no region atom true, and each region a formula names.
struct Valuations<'r> {
    regions: &'r Regions,
    /// Per label set, how many regions carry it.
    counts: Vec<usize>,
    sets: Vec<Vec<crate::ids::LabelId>>,
}

impl<'r> Valuations<'r> {
    fn new(regions: &'r Regions) -> Self {
        let mut sets: Vec<Vec<crate::ids::LabelId>> = Vec::new();
        let mut counts: Vec<usize> = Vec::new();
        let mut index: rustc_hash::FxHashMap<&[crate::ids::LabelId], usize> = Default::default();
        for i in 0..regions.len() {
            let l = regions.labels(i);
            let k = *index.entry(l).or_insert_with(|| {
                sets.push(l.to_vec());
                counts.push(0);
                sets.len() - 1
            });
            counts[k] += 1;
        }
        Valuations {
            regions,
            counts,
            sets,
        }
    }

    /// Whether `t` (propositional) holds in some region, and in every one.
    fn some_all(&self, t: &Tree) -> (bool, bool) {
        let mut named = Vec::new();
        regions_in(t, &mut named);
        named.sort_unstable();
        named.dedup();
        let (mut some, mut all) = (false, true);
        let mut see = |v: bool| {
            some |= v;
            all &= v;
        };
        for &q in &named {
            let labels = self.regions.labels(q.0 as usize);
            see(value(t, &|p| match p {
                Prop::Region(r) => r == q,
                Prop::Label(l) => labels.binary_search(&l).is_ok(),
            }));
        }
        for (k, set) in self.sets.iter().enumerate() {
            let mentioned = named
                .iter()
                .filter(|q| self.regions.labels(q.0 as usize) == set.as_slice())
                .count();
            if self.counts[k] > mentioned {
                see(value(t, &|p| match p {
                    Prop::Region(_) => false,
                    Prop::Label(l) => set.binary_search(&l).is_ok(),
                }));
            }
        }
        (some, all)
    }
}

fn regions_in(t: &Tree, out: &mut Vec<crate::ids::RegionId>) {
    fn beta(b: &Beta, out: &mut Vec<crate::ids::RegionId>) {
        match b {
            Beta::Atom(Prop::Region(r)) => out.push(*r),
            Beta::Not(b) => beta(b, out),
            Beta::And(bs) | Beta::Or(bs) => bs.iter().for_each(|b| beta(b, out)),
            _ => {}
        }
    }
    match t {
        Tree::Beta(b) => beta(b, out),
        Tree::And(ts) | Tree::Or(ts) => ts.iter().for_each(|t| regions_in(t, out)),
        Tree::F(_, _, t) | Tree::G(_, _, t) => regions_in(t, out),
        Tree::U(_, _, l, r) => {
            regions_in(l, out);
            regions_in(r, out);
        }
    }
}

fn propositional(t: &Tree) -> bool {
    match t {
        Tree::Beta(_) => true,
        Tree::And(ts) | Tree::Or(ts) => ts.iter().all(propositional),
        _ => false,
    }
}

fn value(t: &Tree, holds: &dyn Fn(Prop) -> bool) -> bool {
    match t {
        Tree::Beta(b) => b.eval(holds),
        Tree::And(ts) => ts.iter().all(|t| value(t, holds)),
        Tree::Or(ts) => ts.iter().any(|t| value(t, holds)),
        _ => false,
    }
}

/// The first finding in `t`: the subtree and whether it never or always
/// holds.
fn find<'t>(v: &Valuations<'_>, t: &'t Tree) -> Option<(&'t Tree, &'t Tree, bool)> {
    match t {
        Tree::F(_, _, body) | Tree::U(_, _, _, body) if propositional(body) => {
            (!v.some_all(body).0).then_some((t, &**body, false))
        }
        // Only an unbounded one: a bounded window still needs an entry
        // past its end on a finite run (§12.2).
        Tree::G(_, b, body) if b.is_infinite() && propositional(body) => {
            v.some_all(body).1.then_some((t, &**body, true))
        }
        Tree::Beta(_) => None,
        Tree::And(ts) | Tree::Or(ts) => ts.iter().find_map(|t| find(v, t)),
        Tree::F(_, _, t) | Tree::G(_, _, t) => find(v, t),
        Tree::U(_, _, l, r) => find(v, l).or_else(|| find(v, r)),
    }
}

/// M0406/M0407 for the nested conjuncts of an agent's parts.
pub(super) fn findings<'n>(
    regions: &Regions,
    conjuncts: impl Iterator<Item = &'n Nested>,
    name: &dyn Fn(Prop) -> String,
) -> Vec<Diagnostic> {
    let v = Valuations::new(regions);
    let mut out = Vec::new();
    for c in conjuncts {
        let Some((sub, body, always)) = find(&v, &c.tree) else {
            continue;
        };
        let (sub, body) = (sub.text(name), body.text(name));
        out.push(if always {
            Diagnostic::new(
                Code::NestedAlwaysHolds,
                c.span,
                format!("`{sub}` always holds: `{body}` is true in every region"),
            )
            .label("constrains nothing")
            .help("a `G` of what every region satisfies is met by every run; say what must not happen, or remove it")
        } else {
            Diagnostic::new(
                Code::NestedNeverMet,
                c.span,
                format!("`{sub}` can never be met: `{body}` holds in no region"),
            )
            .label("no witness exists")
            .help("an `F` or `U` needs an entry where its target holds; label a region with it, or fix the target")
        });
    }
    out
}

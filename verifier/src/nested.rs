//! The plan certificate's reading of nested conjuncts (SEMANTICS.md
//! §12.2, §12.5): satisfaction evaluated directly on the plan's run, from
//! the definition, without the obligations automaton the planner and the
//! runtime read them with.
//!
//! A finite run is read as §12.2 says (a bounded `G` needs an entry past
//! its window). A lasso is read on its infinite run: the semantics looks
//! only forward, and from any entry of the cycle part the run is the same
//! in every period, so a subformula's truth there depends only on the
//! entry's place in the cycle; a window needs entries until it ends, an
//! unbounded one until one whole period past its start.

use missionc_compiler::mitl::{Beta, Tree, TIME_EPS};

/// A plan's run: its entries, and for a lasso the entries of one period of
/// its cycle (the last back where the cycle starts).
pub(crate) struct Run<'a> {
    /// Entry times of the prefix (or the whole finite run).
    pub times: &'a [f64],
    /// Entry times of one period of the cycle (empty for a finite run).
    pub cycle: &'a [f64],
    /// Whether `β` holds at entry `j` (prefix first, then the cycle).
    pub holds: &'a dyn Fn(&Beta, usize) -> bool,
}

impl Run<'_> {
    fn lasso(&self) -> bool {
        !self.cycle.is_empty()
    }

    fn period(&self) -> f64 {
        match (self.cycle.last(), self.times.last()) {
            (Some(c), Some(p)) => c - p,
            _ => 0.0,
        }
    }

    /// Entry `j` of the run (unrolled for a lasso): its place among the
    /// given entries and its time, or `None` past a finite run's end.
    fn at(&self, j: usize) -> Option<(usize, f64)> {
        let n = self.times.len();
        if j < n {
            return Some((j, self.times[j]));
        }
        if !self.lasso() {
            return None;
        }
        let (k, r) = ((j - n) / self.cycle.len(), (j - n) % self.cycle.len());
        Some((n + r, self.cycle[r] + k as f64 * self.period()))
    }

    /// Whether `f` (in negation normal form) holds at entry `i`.
    pub(crate) fn holds(&self, f: &Tree, i: usize) -> bool {
        let Some((place, _)) = self.at(i) else {
            return false;
        };
        // On a lasso, entry `i` behaves as its first copy.
        let i = if self.lasso() { place } else { i };
        let Some((_, t0)) = self.at(i) else {
            return false;
        };
        match f {
            Tree::Beta(b) => (self.holds)(b, place),
            Tree::And(fs) => fs.iter().all(|g| self.holds(g, i)),
            Tree::Or(fs) => fs.iter().any(|g| self.holds(g, i)),
            Tree::F(a, b, g) => self
                .window(i, t0, *a, *b)
                .0
                .into_iter()
                .any(|(j, inside)| inside && self.holds(g, j)),
            Tree::G(a, b, g) => {
                let (entries, closed) = self.window(i, t0, *a, *b);
                closed
                    && entries
                        .into_iter()
                        .all(|(j, inside)| !inside || self.holds(g, j))
            }
            Tree::U(a, b, l, r) => {
                for (j, inside) in self.window(i, t0, *a, *b).0 {
                    if inside && self.holds(r, j) {
                        return true;
                    }
                    if !self.holds(l, j) {
                        return false;
                    }
                }
                false
            }
        }
    }

    /// The entries `j ≥ i` to look at for the window `[a, b]` from `t0`,
    /// each with whether it lies inside, and whether the run goes past the
    /// window (always on a lasso; a finite run needs an entry after `b`).
    fn window(&self, i: usize, t0: f64, a: f64, b: f64) -> (Vec<(usize, bool)>, bool) {
        let mut out = Vec::new();
        let mut j = i;
        while let Some((_, t)) = self.at(j) {
            let d = t - t0;
            if d > b + TIME_EPS {
                return (out, true);
            }
            let inside = d >= a - TIME_EPS;
            out.push((j, inside));
            if self.lasso() && b.is_infinite() && inside && j >= self.times.len() {
                out.extend((1..=self.cycle.len()).map(|k| (j + k, true)));
                return (out, true);
            }
            j += 1;
        }
        // A finite run ended inside the window: only an unbounded `G`
        // needs no closing entry.
        (out, b.is_infinite())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use missionc_compiler::ids::{LabelId, Prop};

    fn p(i: u32) -> Tree {
        Tree::Beta(Beta::Atom(Prop::Label(LabelId(i))))
    }

    /// A run whose entry `j` carries the labels `labels[j]`.
    fn check(f: &Tree, times: &[f64], cycle: &[f64], labels: &[&[u32]]) -> bool {
        let holds = |b: &Beta, j: usize| {
            b.eval(&|q| matches!(q, Prop::Label(LabelId(l)) if labels[j].contains(&l)))
        };
        Run {
            times,
            cycle,
            holds: &holds,
        }
        .holds(f, 0)
    }

    #[test]
    fn an_ordered_task_and_a_stay_read_as_section_12_2_says() {
        // F[0, 2] (p && F[0, 1] q).
        let task = Tree::F(
            0.0,
            2.0,
            Box::new(Tree::And(vec![p(0), Tree::F(0.0, 1.0, Box::new(p(1)))])),
        );
        assert!(check(&task, &[0.0, 1.5, 2.5], &[], &[&[], &[0], &[1]]));
        assert!(!check(&task, &[0.0, 1.5, 2.6], &[], &[&[], &[0], &[1]]));
        assert!(!check(&task, &[0.0, 1.5], &[], &[&[], &[0]]));
        // F (p && G[0, 1] p): the window needs an entry past its end.
        let stay = Tree::F(
            0.0,
            f64::INFINITY,
            Box::new(Tree::And(vec![p(0), Tree::G(0.0, 1.0, Box::new(p(0)))])),
        );
        assert!(!check(&stay, &[0.0, 1.0], &[], &[&[], &[0]]));
        assert!(check(&stay, &[0.0, 1.0, 2.5], &[], &[&[], &[0], &[]]));
    }

    #[test]
    fn a_lasso_is_read_on_its_infinite_run() {
        // p at 0, then q at 1 and p at 2 for ever (period 2).
        let gf = |b: f64, x: u32| {
            Tree::G(
                0.0,
                f64::INFINITY,
                Box::new(Tree::F(0.0, b, Box::new(p(x)))),
            )
        };
        let labels: &[&[u32]] = &[&[0], &[1], &[0]];
        assert!(check(&gf(2.0, 0), &[0.0], &[1.0, 2.0], labels));
        assert!(check(&gf(1.0, 1), &[0.0], &[1.0, 2.0], labels));
        assert!(!check(&gf(0.9, 0), &[0.0], &[1.0, 2.0], labels));
        // Read as a finite run, the same entries fail at their end.
        assert!(!check(&gf(1.0, 1), &[0.0, 1.0, 2.0], &[], labels));
        // A bounded window needs no closing entry on an infinite run.
        let window = Tree::G(0.0, 5.0, Box::new(Tree::Or(vec![p(0), p(1)])));
        assert!(check(&window, &[0.0], &[1.0, 2.0], labels));
    }
}

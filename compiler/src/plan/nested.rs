//! The product's automaton state when an agent has nested conjuncts
//! (SEMANTICS.md §12): a TAhd location of its flat subformulas and a state
//! of its obligations, interned by one search under one `LocationId`.
//! Without nested conjuncts a location is the TAhd's own, unchanged.

use super::Product;
use crate::obligations::{Formula, Overflow, State};
use crate::tahd::LocationId;
use rustc_hash::FxHashMap as HashMap;

/// The (TAhd location, obligations state) pairs one search (or one
/// materialised product) has met.
#[derive(Clone, Debug, Default)]
pub struct Locations {
    pairs: Vec<(LocationId, u32)>,
    by_pair: HashMap<(u32, u32), u32>,
    states: Vec<State>,
    by_state: HashMap<State, u32>,
}

impl Locations {
    /// The id of the pair.
    pub(crate) fn intern(&mut self, flat: LocationId, s: State) -> LocationId {
        let n = match self.by_state.get(&s) {
            Some(&n) => n,
            None => {
                let n = self.states.len() as u32;
                self.states.push(s.clone());
                self.by_state.insert(s, n);
                n
            }
        };
        let next = self.pairs.len() as u32;
        let id = *self.by_pair.entry((flat.0, n)).or_insert(next);
        if id == next {
            self.pairs.push((flat, n));
        }
        LocationId(id)
    }

    /// The TAhd location of a pair; without nested conjuncts nothing is
    /// interned and a location is the TAhd's own.
    pub fn flat(&self, l: LocationId) -> LocationId {
        if self.pairs.is_empty() {
            return l;
        }
        self.pairs[l.0 as usize].0
    }

    /// The obligations state of a pair.
    pub fn state(&self, l: LocationId) -> &State {
        &self.states[self.pairs[l.0 as usize].1 as usize]
    }

    /// The obligations state of a pair, `None` without nested conjuncts.
    pub fn obligations(&self, l: LocationId) -> Option<&State> {
        (!self.pairs.is_empty()).then(|| self.state(l))
    }
}

impl Product<'_> {
    /// The first locations of a search or a materialised product from
    /// `start`, each with its accrued `(dc, dd)`: the start's own location
    /// without `f`, else one pair per reading of the start region (those
    /// `start` carries, else those of entering it), interned in `pairs`.
    pub(super) fn start_pairs(
        &self,
        f: Option<&Formula>,
        start: &super::Start,
        pairs: &mut Locations,
    ) -> Result<Vec<(LocationId, f64, f64)>, Overflow> {
        let here = start.state.location;
        Ok(match (f, &start.obligations) {
            (None, _) => vec![(here, start.dc, start.dd)],
            (Some(_), Some(branches)) => branches
                .iter()
                .map(|b| (pairs.intern(here, b.obligations.clone()), b.dc, b.dd))
                .collect(),
            (Some(_), None) => self
                .nested_starts(start.state.region, start.tau)
                .ok_or(Overflow::Choices)?
                .into_iter()
                .map(|o| (pairs.intern(here, o), start.dc, start.dd))
                .collect(),
        })
    }

    /// Whether a run may end at location `l` (a pair of `pairs` with `f`):
    /// its TAhd location accepts and so do its obligations.
    pub(super) fn pair_accepting(
        &self,
        f: Option<&Formula>,
        pairs: &Locations,
        l: LocationId,
    ) -> bool {
        self.tahd.accepting(pairs.flat(l)) && f.is_none_or(|f| f.accepting(pairs.state(l)))
    }

    /// The successors of the product state `cur` (its location a pair of
    /// `pairs`) at `tau`: each flat successor (`Product::successors`)
    /// read by the obligations of `f`, one per choice (§12.3), interned.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn pair_successors(
        &self,
        f: &Formula,
        pairs: &mut Locations,
        cur: super::State,
        tau: f64,
        first: bool,
        scratch: &mut Scratch,
        succ: &mut Vec<(super::State, f64)>,
    ) -> Result<(), Overflow> {
        let here = super::State {
            region: cur.region,
            location: pairs.flat(cur.location),
        };
        self.successors(here, tau, first, &mut scratch.flat, &mut scratch.cache);
        succ.clear();
        let from = pairs.state(cur.location).clone();
        for &(next, arrive) in &scratch.flat {
            let r = next.region;
            f.enter(
                &from,
                tau,
                false,
                &|p| self.mission.holds(p, r),
                arrive,
                &mut scratch.obligations,
            )?;
            for o in scratch.obligations.drain(..) {
                let location = pairs.intern(next.location, o);
                succ.push((
                    super::State {
                        region: r,
                        location,
                    },
                    arrive,
                ));
            }
        }
        Ok(())
    }
}

/// The buffers [`Product::pair_successors`] reuses between calls.
#[derive(Default)]
pub(super) struct Scratch {
    pub(super) flat: Vec<(super::State, f64)>,
    obligations: Vec<State>,
    pub(super) cache: super::StepCache,
}

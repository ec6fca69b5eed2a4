//! The product's automaton state when an agent has nested conjuncts
//! (SEMANTICS.md §12): a TAhd location of its flat subformulas and a state
//! of its obligations, interned by one search under one `LocationId`.
//! Without nested conjuncts a location is the TAhd's own, unchanged.

use crate::obligations::State;
use crate::tahd::LocationId;
use rustc_hash::FxHashMap as HashMap;

/// The (TAhd location, obligations state) pairs one search has met.
#[derive(Default)]
pub(super) struct Locations {
    pairs: Vec<(LocationId, u32)>,
    by_pair: HashMap<(u32, u32), u32>,
    states: Vec<State>,
    by_state: HashMap<State, u32>,
}

impl Locations {
    /// The id of the pair.
    pub(super) fn intern(&mut self, flat: LocationId, s: State) -> LocationId {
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
    pub(super) fn flat(&self, l: LocationId) -> LocationId {
        if self.pairs.is_empty() {
            return l;
        }
        self.pairs[l.0 as usize].0
    }

    /// The obligations state of a pair.
    pub(super) fn state(&self, l: LocationId) -> &State {
        &self.states[self.pairs[l.0 as usize].1 as usize]
    }
}

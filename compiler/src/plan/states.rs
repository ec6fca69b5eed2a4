//! Values by product state for the searches: a dense region × location
//! index where it fits the budget, else a hash map.
//!
//! The dense index holds a value's slot plus one, 0 for none, so it is
//! allocated zeroed: the system hands out zero pages that cost nothing
//! until written, and a search that settles a corner of a large product
//! touches only that corner's pages.

use super::State;
use rustc_hash::FxHashMap as HashMap;

/// Values by product state: a dense index (region × location, 4 bytes a
/// state, see the module docs) when that is at most `max_entries`, else a
/// hash map.
pub(super) struct StateMap<V> {
    dense: Option<(Vec<u32>, u64)>,
    sparse: HashMap<u64, u32>,
    values: Vec<V>,
}

impl<V> StateMap<V> {
    pub(super) fn new(regions: usize, locations: usize, max_entries: usize) -> StateMap<V> {
        let dense = regions
            .checked_mul(locations)
            .filter(|&n| n <= max_entries)
            .map(|n| (vec![0u32; n], locations as u64));
        StateMap {
            dense,
            sparse: HashMap::default(),
            values: Vec::new(),
        }
    }

    fn slot(&self, s: State) -> Option<usize> {
        let i = match &self.dense {
            Some((slots, locations)) => {
                slots[(u64::from(s.region.0) * locations + u64::from(s.location.0)) as usize]
            }
            None => *self.sparse.get(&s.key())?,
        };
        (i != 0).then(|| i as usize - 1)
    }

    pub(super) fn get(&self, s: State) -> Option<&V> {
        self.slot(s).map(|i| &self.values[i])
    }

    /// The value of `s`, `make` if it had none.
    pub(super) fn get_or_insert(&mut self, s: State, make: impl FnOnce() -> V) -> &mut V {
        let i = match self.slot(s) {
            Some(i) => i,
            None => {
                let i = self.values.len();
                self.values.push(make());
                match &mut self.dense {
                    Some((slots, locations)) => {
                        slots[(u64::from(s.region.0) * *locations + u64::from(s.location.0))
                            as usize] = i as u32 + 1;
                    }
                    None => {
                        self.sparse.insert(s.key(), i as u32 + 1);
                    }
                }
                i
            }
        };
        &mut self.values[i]
    }

    pub(super) fn len(&self) -> usize {
        self.values.len()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::RegionId;
    use crate::tahd::LocationId;

    #[test]
    fn a_dense_and_a_sparse_state_map_agree() {
        // 50 regions × 7 locations; the same insertions into a dense map and
        // a hash map, in a scrambled order with repeats.
        let (regions, locations) = (50usize, 7usize);
        let mut dense: StateMap<u32> = StateMap::new(regions, locations, usize::MAX);
        let mut sparse: StateMap<u32> = StateMap::new(regions, locations, 0);
        assert!(dense.dense.is_some() && sparse.dense.is_none());
        let state = |i: usize| State {
            region: RegionId((i * 31 % regions) as u32),
            location: LocationId((i * 17 % locations) as u32),
        };
        for i in 0..600 {
            let s = state(i * 7 % 523);
            *dense.get_or_insert(s, || 0) += i as u32;
            *sparse.get_or_insert(s, || 0) += i as u32;
            assert_eq!(dense.len(), sparse.len());
        }
        for i in 0..regions * locations {
            let s = State {
                region: RegionId((i / locations) as u32),
                location: LocationId((i % locations) as u32),
            };
            assert_eq!(dense.get(s), sparse.get(s), "{s:?}");
        }
        assert!(dense.len() > 100 && dense.len() <= regions * locations);
    }
}

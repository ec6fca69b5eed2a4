//! The searches' priority queue: a binary min-heap of labels that knows
//! where each label sits, so a label replaced (paper search) or dominated
//! (exact search) leaves the queue at once instead of staying as a dead
//! entry to be popped and skipped.

use std::cmp::Ordering;

/// A queued label: its priority, then the tie order of §5 (state key,
/// then label id, which makes every entry distinct).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct Entry {
    /// What the queue orders by first: the cost `dh`, plus the remaining
    /// cost's lower bound in the exact search.
    pub prio: f64,
    pub tau: f64,
    pub key: u64,
    pub label: u32,
}

impl Entry {
    fn cmp(&self, o: &Entry) -> Ordering {
        self.prio
            .total_cmp(&o.prio)
            .then(self.tau.total_cmp(&o.tau))
            .then(self.key.cmp(&o.key))
            .then(self.label.cmp(&o.label))
    }
}

const ABSENT: u32 = u32::MAX;

/// A min-heap of [`Entry`] with removal by label id.
#[derive(Default)]
pub(super) struct LabelHeap {
    heap: Vec<Entry>,
    /// Where each label sits in `heap`, [`ABSENT`] when it is not queued.
    at: Vec<u32>,
}

impl LabelHeap {
    #[cfg(test)]
    pub(super) fn len(&self) -> usize {
        self.heap.len()
    }

    /// Queues `e` (its label must not be queued).
    pub(super) fn push(&mut self, e: Entry) {
        let l = e.label as usize;
        if self.at.len() <= l {
            self.at.resize(l + 1, ABSENT);
        }
        self.heap.push(e);
        self.at[l] = (self.heap.len() - 1) as u32;
        self.up(self.heap.len() - 1);
    }

    /// The least entry, removed.
    pub(super) fn pop(&mut self) -> Option<Entry> {
        let top = *self.heap.first()?;
        self.take(0);
        Some(top)
    }

    /// Takes `label` out of the queue, if it is there.
    pub(super) fn remove(&mut self, label: u32) {
        if let Some(&i) = self.at.get(label as usize) {
            if i != ABSENT {
                self.take(i as usize);
            }
        }
    }

    fn take(&mut self, i: usize) {
        let last = self.heap.len() - 1;
        self.swap(i, last);
        let gone = self.heap.pop().map_or(0, |e| e.label as usize);
        self.at[gone] = ABSENT;
        if i < self.heap.len() {
            self.down(i);
            self.up(i);
        }
    }

    fn swap(&mut self, i: usize, j: usize) {
        self.heap.swap(i, j);
        self.at[self.heap[i].label as usize] = i as u32;
        self.at[self.heap[j].label as usize] = j as u32;
    }

    fn up(&mut self, mut i: usize) {
        while i > 0 {
            let parent = (i - 1) / 2;
            if self.heap[i].cmp(&self.heap[parent]) != Ordering::Less {
                break;
            }
            self.swap(i, parent);
            i = parent;
        }
    }

    fn down(&mut self, mut i: usize) {
        loop {
            let (l, r) = (2 * i + 1, 2 * i + 2);
            let mut least = i;
            for c in [l, r] {
                if c < self.heap.len() && self.heap[c].cmp(&self.heap[least]) == Ordering::Less {
                    least = c;
                }
            }
            if least == i {
                return;
            }
            self.swap(i, least);
            i = least;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pops_in_order_without_the_removed_entries() {
        // Against a sorted list: seeded pushes, removals and pops.
        let mut seed: u64 = 3;
        let mut next = |n: u64| {
            seed = seed.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1);
            (seed >> 33) % n
        };
        let mut heap = LabelHeap::default();
        let mut reference: Vec<Entry> = Vec::new();
        let mut label = 0u32;
        for _ in 0..5000 {
            match next(4) {
                0 | 1 => {
                    let e = Entry {
                        prio: next(20) as f64,
                        tau: next(5) as f64,
                        key: next(3),
                        label,
                    };
                    label += 1;
                    heap.push(e);
                    reference.push(e);
                }
                2 if label > 0 => {
                    let gone = next(u64::from(label)) as u32;
                    heap.remove(gone);
                    reference.retain(|e| e.label != gone);
                }
                _ => {
                    reference.sort_by(Entry::cmp);
                    let want = (!reference.is_empty()).then(|| reference.remove(0));
                    assert_eq!(heap.pop(), want);
                }
            }
            assert_eq!(heap.len(), reference.len());
        }
        assert!(label > 1000);
    }
}

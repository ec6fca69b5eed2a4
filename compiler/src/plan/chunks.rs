//! The searches' label store: a vector in fixed chunks. A search's labels
//! only grow, and a plain vector that doubles copies them into memory
//! twice their size (both live during the copy, every new page faulted
//! in): at a million regions that is most of a search's peak memory and a
//! fifth of its time. Chunks are never moved, so the peak is the labels.

use std::ops::Index;

/// Values per chunk (a power of two).
const CHUNK: usize = 1 << 16;

/// A growing vector of `T` in chunks of [`CHUNK`].
pub(super) struct Chunks<T> {
    chunks: Vec<Vec<T>>,
    len: usize,
}

impl<T> Default for Chunks<T> {
    fn default() -> Chunks<T> {
        Chunks {
            chunks: Vec::new(),
            len: 0,
        }
    }
}

impl<T> Chunks<T> {
    pub(super) fn len(&self) -> usize {
        self.len
    }

    pub(super) fn push(&mut self, v: T) {
        if self.len.is_multiple_of(CHUNK) {
            self.chunks.push(Vec::with_capacity(CHUNK));
        }
        if let Some(last) = self.chunks.last_mut() {
            last.push(v);
        }
        self.len += 1;
    }
}

impl<T> Index<usize> for Chunks<T> {
    type Output = T;

    fn index(&self, i: usize) -> &T {
        &self.chunks[i / CHUNK][i % CHUNK]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn chunks_index_as_a_vector_does() {
        let mut c = Chunks::default();
        let mut v = Vec::new();
        for i in 0..(3 * CHUNK + 17) {
            c.push(i * 7);
            v.push(i * 7);
        }
        assert_eq!(c.len(), v.len());
        for i in [0, 1, CHUNK - 1, CHUNK, 2 * CHUNK + 5, v.len() - 1] {
            assert_eq!(c[i], v[i]);
        }
        assert_eq!(c.chunks.len(), 4);
    }
}

//! MovingAI-format benchmark instances made here (the published benchmark
//! files are not ours to ship): maps of the benchmark's kinds (random
//! obstacles, empty, a warehouse of shelves) and scenarios of distinct
//! starts and goals in the map's largest connected part, each task with
//! its 4-connected shortest length. Shared by `benches/crowd.rs` and the
//! import tests; independent of `missionc` (its own breadth-first search).
#![allow(dead_code)]

use std::collections::VecDeque;

/// A map: `free[y][x]`, `y` from the top.
pub struct Map {
    pub free: Vec<Vec<bool>>,
}

struct Lcg(u64);
impl Lcg {
    fn next(&mut self, m: usize) -> usize {
        self.0 = self
            .0
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        ((self.0 >> 33) % m as u64) as usize
    }
}

impl Map {
    pub fn width(&self) -> usize {
        self.free[0].len()
    }
    pub fn height(&self) -> usize {
        self.free.len()
    }

    /// `w`×`h` with each cell an obstacle with probability `percent`/100.
    pub fn random(w: usize, h: usize, percent: usize, seed: u64) -> Map {
        let mut r = Lcg(seed);
        Map {
            free: (0..h)
                .map(|_| (0..w).map(|_| r.next(100) >= percent).collect())
                .collect(),
        }
    }

    pub fn empty(w: usize, h: usize) -> Map {
        Map {
            free: vec![vec![true; w]; h],
        }
    }

    /// Shelves of `len` cells in rows two apart, blocks `len + 2` apart,
    /// with a margin of `margin` cells around them.
    pub fn warehouse(w: usize, h: usize, len: usize, margin: usize) -> Map {
        let mut free = vec![vec![true; w]; h];
        for (y, row) in free.iter_mut().enumerate() {
            if y < margin || y + margin >= h || (y - margin) % 3 == 2 {
                continue;
            }
            for (x, c) in row.iter_mut().enumerate() {
                if x >= margin && x + margin < w && (x - margin) % (len + 2) < len {
                    *c = false;
                }
            }
        }
        Map { free }
    }

    /// The `.map` text.
    pub fn text(&self) -> String {
        let mut s = format!(
            "type octile\nheight {}\nwidth {}\nmap\n",
            self.height(),
            self.width()
        );
        for row in &self.free {
            s.extend(row.iter().map(|&f| if f { '.' } else { '@' }));
            s.push('\n');
        }
        s
    }

    fn near(&self, (x, y): (usize, usize)) -> impl Iterator<Item = (usize, usize)> + '_ {
        [
            (x.wrapping_sub(1), y),
            (x + 1, y),
            (x, y.wrapping_sub(1)),
            (x, y + 1),
        ]
        .into_iter()
        .filter(|&(a, b)| b < self.height() && a < self.width() && self.free[b][a])
    }

    /// Shortest 4-connected lengths from `a` to every cell.
    pub fn lengths(&self, a: (usize, usize)) -> Vec<Vec<usize>> {
        let mut d = vec![vec![usize::MAX; self.width()]; self.height()];
        d[a.1][a.0] = 0;
        let mut q = VecDeque::from([a]);
        while let Some(c) = q.pop_front() {
            for n in self.near(c) {
                if d[n.1][n.0] == usize::MAX {
                    d[n.1][n.0] = d[c.1][c.0] + 1;
                    q.push_back(n);
                }
            }
        }
        d
    }

    /// The cells of the largest connected part.
    pub fn largest_part(&self) -> Vec<(usize, usize)> {
        let mut seen = vec![vec![false; self.width()]; self.height()];
        let mut best = Vec::new();
        for y in 0..self.height() {
            for x in 0..self.width() {
                if !self.free[y][x] || seen[y][x] {
                    continue;
                }
                let mut part = vec![(x, y)];
                seen[y][x] = true;
                let mut i = 0;
                while i < part.len() {
                    let c = part[i];
                    i += 1;
                    for n in self.near(c) {
                        if !seen[n.1][n.0] {
                            seen[n.1][n.0] = true;
                            part.push(n);
                        }
                    }
                }
                if part.len() > best.len() {
                    best = part;
                }
            }
        }
        best
    }

    /// A scenario of `n` tasks (distinct starts, distinct goals) in the
    /// largest part, as `.scen` text, with the sum and the largest of the
    /// tasks' shortest lengths.
    pub fn scenario(&self, name: &str, n: usize, seed: u64) -> (String, usize, usize) {
        let mut cells = self.largest_part();
        let mut r = Lcg(seed ^ 0x9e37_79b9_7f4a_7c15);
        let mut pick = |cells: &mut Vec<(usize, usize)>| {
            let mut c = cells.clone();
            (0..n.min(c.len()))
                .map(|_| c.swap_remove(r.next(c.len())))
                .collect::<Vec<_>>()
        };
        let starts = pick(&mut cells);
        let goals = pick(&mut cells);
        let mut s = String::from("version 1\n");
        let (mut sum, mut max) = (0, 0);
        for (a, b) in starts.iter().zip(&goals) {
            let d = self.lengths(*a)[b.1][b.0];
            sum += d;
            max = max.max(d);
            s.push_str(&format!(
                "0\t{name}.map\t{}\t{}\t{}\t{}\t{}\t{}\t{d}\n",
                self.width(),
                self.height(),
                a.0,
                a.1,
                b.0,
                b.1
            ));
        }
        (s, sum, max)
    }
}

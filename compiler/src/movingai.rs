//! MovingAI benchmark files (the grid maps and scenarios of the multi-agent
//! path-finding benchmarks, <https://movingai.com/benchmarks/formats.html>):
//! the `.map` grid, the `.scen` tasks, and the `.mission` they make
//! (`missionc import movingai`, docs/LANGUAGE.md "Importing benchmark
//! maps"). Pure: text in, text out.
//!
//! A map is `type octile`, `height H`, `width W`, `map`, then `H` rows of
//! `W` characters from the top: `.`, `G` and `S` are passable, anything else
//! (`@`, `O`, `T`, `W`) is an obstacle. A scenario is `version 1` (or
//! `version 1.0`), then one task a line: bucket, map name, width, height,
//! start x and y, goal x and y, the optimal (8-connected) length; `x` counts
//! columns from the left and `y` rows from the top.

pub use missionc_diagnostics::limits::MAX_MOVINGAI_CELLS;

/// A grid map: `passable[y * width + x]`, `y` from the top.
#[derive(Clone, Debug, PartialEq)]
pub struct Grid {
    /// Columns.
    pub width: usize,
    /// Rows.
    pub height: usize,
    /// Whether each cell is free, row by row from the top.
    pub passable: Vec<bool>,
}

/// The simulation step of an imported mission (s).
pub const DT: f64 = 0.005;

/// One task of a scenario: from `start` to `goal`, each `(x, y)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Task {
    /// Where the agent starts.
    pub start: (usize, usize),
    /// Where it must go.
    pub goal: (usize, usize),
    /// The scenario's optimal length (8-connected, `√2` a diagonal).
    pub optimal: f64,
}

impl Task {
    /// A length no path of the task is shorter than: the scenario's
    /// optimal length, or the octile distance from start to goal where the
    /// file gives less (a scenario written with 0 there).
    pub fn length_at_least(&self) -> f64 {
        let dx = self.start.0.abs_diff(self.goal.0) as f64;
        let dy = self.start.1.abs_diff(self.goal.1) as f64;
        let octile = dx.max(dy) + (std::f64::consts::SQRT_2 - 1.0) * dx.min(dy);
        self.optimal.max(octile)
    }
}

impl Grid {
    /// Whether `(x, y)` is a cell of the map and free.
    pub fn passable(&self, x: usize, y: usize) -> bool {
        x < self.width && y < self.height && self.passable[y * self.width + x]
    }

    /// The mission's name of the cell at `(x, y)`: `g_I_J`, `I` along x
    /// from 1 and `J` along y from 1 at the bottom row.
    pub fn cell(&self, (x, y): (usize, usize)) -> String {
        format!("g_{}_{}", x + 1, self.height - y)
    }

    /// The fewest 4-connected moves from `a` to `b` over passable cells
    /// (`None`: unreachable), by breadth-first search.
    pub fn moves(&self, a: (usize, usize), b: (usize, usize)) -> Option<usize> {
        let (w, h) = (self.width, self.height);
        if !self.passable(a.0, a.1) || !self.passable(b.0, b.1) {
            return None;
        }
        let mut dist = vec![usize::MAX; w * h];
        let mut queue = std::collections::VecDeque::from([a]);
        dist[a.1 * w + a.0] = 0;
        while let Some((x, y)) = queue.pop_front() {
            let d = dist[y * w + x];
            if (x, y) == b {
                return Some(d);
            }
            let near = [
                (x.wrapping_sub(1), y),
                (x + 1, y),
                (x, y.wrapping_sub(1)),
                (x, y + 1),
            ];
            for (nx, ny) in near {
                if self.passable(nx, ny) && dist[ny * w + nx] == usize::MAX {
                    dist[ny * w + nx] = d + 1;
                    queue.push_back((nx, ny));
                }
            }
        }
        None
    }
}

/// What is wrong with a file, with its 1-based line.
#[derive(Clone, Debug, PartialEq)]
pub struct FormatError {
    /// The line (1-based).
    pub line: usize,
    /// What is wrong there.
    pub message: String,
}

fn error(line: usize, message: impl Into<String>) -> FormatError {
    FormatError {
        line,
        message: message.into(),
    }
}

/// A `.map` file, or what is wrong with it. The size is checked against
/// [`MAX_MOVINGAI_CELLS`] before anything is stored.
pub fn parse_map(text: &str) -> Result<Grid, FormatError> {
    let mut lines = text.lines().enumerate().map(|(i, l)| (i + 1, l.trim_end()));
    let (mut width, mut height) = (None, None);
    let mut last = 0;
    for (n, line) in lines.by_ref() {
        last = n;
        let mut words = line.split_whitespace();
        match (words.next(), words.next(), words.next()) {
            (None, ..) => continue,
            (Some("map"), None, _) => break,
            (Some("type"), Some(_), None) => {}
            (Some(key @ ("height" | "width")), Some(v), None) => {
                let v: usize = v
                    .parse()
                    .map_err(|_| error(n, format!("`{key}` must be a whole number, not `{v}`")))?;
                if v == 0 {
                    return Err(error(n, format!("`{key}` must be at least 1")));
                }
                if key == "height" {
                    height = Some(v);
                } else {
                    width = Some(v);
                }
            }
            _ => {
                return Err(error(
                    n,
                    format!(
                        "expected `type`, `height N`, `width N` or `map`, found `{}`",
                        clip(line)
                    ),
                ))
            }
        }
    }
    let (Some(width), Some(height)) = (width, height) else {
        return Err(error(
            last.max(1),
            "the header needs `height N`, `width N` and then `map`",
        ));
    };
    if width
        .checked_mul(height)
        .is_none_or(|c| c > MAX_MOVINGAI_CELLS)
    {
        return Err(error(
            last,
            format!(
                "a {width}×{height} map has more than {MAX_MOVINGAI_CELLS} cells (MAX_MOVINGAI_CELLS)"
            ),
        ));
    }
    let mut passable = Vec::with_capacity(width * height);
    let mut rows = 0;
    for (n, line) in lines {
        if rows == height {
            if line.trim().is_empty() {
                continue;
            }
            return Err(error(
                n,
                format!("more than the {height} rows the header says"),
            ));
        }
        let row: Vec<char> = line.chars().take(width + 1).collect();
        if row.len() != width {
            return Err(error(
                n,
                format!(
                    "row {} has {} characters, the header says {width}",
                    rows + 1,
                    if row.len() > width {
                        format!("more than {width}")
                    } else {
                        row.len().to_string()
                    }
                ),
            ));
        }
        passable.extend(row.iter().map(|&c| matches!(c, '.' | 'G' | 'S')));
        rows += 1;
    }
    if rows < height {
        return Err(error(
            last + rows + 1,
            format!("the file ends after only {rows} of the {height} rows the header says"),
        ));
    }
    Ok(Grid {
        width,
        height,
        passable,
    })
}

fn clip(s: &str) -> String {
    let c: String = s.chars().take(40).collect();
    if c.len() < s.len() {
        format!("{c}…")
    } else {
        c
    }
}

/// The first `limit` tasks of a `.scen` file for `grid`, or what is wrong
/// with it: every start and goal on a passable cell of the map, no two
/// starts and no two goals on one cell.
pub fn parse_scen(text: &str, grid: &Grid, limit: usize) -> Result<Vec<Task>, FormatError> {
    let mut tasks: Vec<Task> = Vec::new();
    let mut starts = std::collections::HashSet::new();
    let mut goals = std::collections::HashSet::new();
    for (i, line) in text.lines().enumerate() {
        let n = i + 1;
        if tasks.len() == limit {
            break;
        }
        let line = line.trim();
        if line.is_empty() || (n == 1 && line.starts_with("version")) {
            continue;
        }
        let f: Vec<&str> = line.split('\t').collect();
        let f: Vec<&str> = if f.len() >= 9 {
            f
        } else {
            line.split_whitespace().collect()
        };
        if f.len() < 9 {
            return Err(error(
                n,
                "a task is 9 fields: bucket, map, width, height, start x, start y, goal x, goal y, optimal length",
            ));
        }
        let k = f.len() - 9;
        let num = |j: usize, what: &str| -> Result<usize, FormatError> {
            f[j + k].trim().parse().map_err(|_| {
                error(
                    n,
                    format!("{what} must be a whole number, not `{}`", clip(f[j + k])),
                )
            })
        };
        let (w, h) = (num(2, "the width")?, num(3, "the height")?);
        if (w, h) != (grid.width, grid.height) {
            return Err(error(
                n,
                format!(
                    "the task is for a {w}×{h} map; this map is {}×{}",
                    grid.width, grid.height
                ),
            ));
        }
        let start = (num(4, "start x")?, num(5, "start y")?);
        let goal = (num(6, "goal x")?, num(7, "goal y")?);
        let optimal: f64 = f[8 + k]
            .trim()
            .parse()
            .ok()
            .filter(|v: &f64| v.is_finite() && *v >= 0.0)
            .ok_or_else(|| error(n, "the optimal length must be a number ≥ 0"))?;
        for (what, (x, y)) in [("start", start), ("goal", goal)] {
            if !grid.passable(x, y) {
                return Err(error(
                    n,
                    format!("the {what} ({x}, {y}) is not a passable cell of the map"),
                ));
            }
        }
        if !starts.insert(start) {
            return Err(error(n, format!("two tasks start at {start:?}")));
        }
        if !goals.insert(goal) {
            return Err(error(n, format!("two tasks end at {goal:?}")));
        }
        tasks.push(Task {
            start,
            goal,
            optimal,
        });
    }
    Ok(tasks)
}

/// What the mission of an imported benchmark looks like.
#[derive(Clone, Debug)]
pub struct Options {
    /// The mission's name (an identifier).
    pub name: String,
    /// The simulation's horizon (s).
    pub horizon: f64,
    /// What the source files were, for the header comment.
    pub sources: String,
}

/// A name made an identifier: letters, digits and `_`, not starting with
/// a digit.
pub fn identifier(s: &str) -> String {
    let mut out: String = s
        .chars()
        .map(|c| if c.is_ascii_alphanumeric() { c } else { '_' })
        .take(64)
        .collect();
    if out.is_empty() || out.starts_with(|c: char| c.is_ascii_digit()) {
        out.insert_str(0, "m_");
    }
    out
}

/// The `.mission` of `tasks` on `grid`: one unit cell per map cell (a
/// `grid` item `g`, 4-connected by `adjacency auto`), the obstacles
/// labelled `wall`, and per task an agent starting at its start with
/// `hard: G !wall` and `soft: F goal_K` (its goal cell).
pub fn mission(grid: &Grid, tasks: &[Task], o: &Options) -> String {
    use std::fmt::Write;
    let mut s = String::new();
    let _ = writeln!(
        s,
        "// Imported by `missionc import movingai` from {}.\n// {} agents on a grid map of {}×{} cells: one unit cell per map cell,\n// obstacles labelled `wall`; each agent must stay off walls and reach its\n// goal.\nmission {};\n",
        o.sources,
        tasks.len(),
        grid.width,
        grid.height,
        o.name
    );
    let _ = writeln!(
        s,
        "grid g = box [0, 0] .. [{w}, {h}] divide [{w}, {h}];\nadjacency auto;",
        w = grid.width,
        h = grid.height
    );
    let walls: Vec<String> = (0..grid.height)
        .flat_map(|y| (0..grid.width).map(move |x| (x, y)))
        .filter(|&(x, y)| !grid.passable(x, y))
        .map(|c| grid.cell(c))
        .collect();
    // A label needs a region; a map without obstacles names a wall of none
    // by leaving the label and the hard part out.
    if !walls.is_empty() {
        s.push_str("label wall =");
        for (i, w) in walls.iter().enumerate() {
            s.push_str(if i % 12 == 0 { "\n  " } else { " " });
            s.push_str(w);
            if i + 1 < walls.len() {
                s.push(',');
            }
        }
        s.push_str(";\n");
    }
    for (k, t) in tasks.iter().enumerate() {
        let _ = writeln!(s, "label goal_{} = {};", k + 1, grid.cell(t.goal));
    }
    s.push_str(
        "\ndynamics cart { A = [[0, 0], [0, 0]]; B = [[1, 0], [0, 1]]; u_max = 40; gain = 20; }\n\n",
    );
    let hard = if walls.is_empty() {
        String::new()
    } else {
        " hard: G !wall;".to_string()
    };
    for (k, t) in tasks.iter().enumerate() {
        let _ = writeln!(
            s,
            "agent a{n} {{ dynamics cart; start {};{hard} soft: F goal_{n}; }}",
            grid.cell(t.start),
            n = k + 1
        );
    }
    let _ = writeln!(
        s,
        "\nsimulation {{ dt = {DT}; horizon = {}; wait_step = 0.05; wait_max = 0.2; }}",
        o.horizon
    );
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    const MAP: &str = "type octile\nheight 3\nwidth 4\nmap\n.@..\n....\n..T.\n";

    #[test]
    fn a_map_reads_rows_from_the_top_and_cells_from_the_bottom() {
        let g = parse_map(MAP).unwrap();
        assert_eq!((g.width, g.height), (4, 3));
        assert!(!g.passable(1, 0) && !g.passable(2, 2) && g.passable(0, 0));
        // (1, 0) is the top row's second cell: column 2, row 3 from the bottom.
        assert_eq!(g.cell((1, 0)), "g_2_3");
        assert_eq!(g.moves((0, 0), (2, 0)), Some(4));
        assert_eq!(g.moves((0, 0), (1, 0)), None);
    }

    #[test]
    fn broken_maps_say_where() {
        let cases = [
            (
                "type octile\nheight 2\nwidth 2\nmap\n..\n",
                6,
                "only 1 of the 2 rows",
            ),
            (
                "type octile\nheight 2\nwidth 2\nmap\n..\n...\n",
                6,
                "more than 2",
            ),
            ("type octile\nheight x\nwidth 2\nmap\n", 2, "whole number"),
            ("hello\n", 1, "expected"),
            ("type octile\nheight 1\nmap\n.\n", 3, "needs"),
            (
                "type octile\nheight 100000\nwidth 100000\nmap\n",
                4,
                "MAX_MOVINGAI_CELLS",
            ),
        ];
        for (text, line, needle) in cases {
            let e = parse_map(text).unwrap_err();
            assert_eq!(e.line, line, "{text:?}: {e:?}");
            assert!(e.message.contains(needle), "{text:?}: {e:?}");
        }
    }

    #[test]
    fn a_scenario_is_checked_against_its_map() {
        let g = parse_map(MAP).unwrap();
        let ok = "version 1\n0\tm.map\t4\t3\t0\t0\t3\t2\t5\n0\tm.map\t4\t3\t3\t0\t0\t2\t3.5\n";
        let t = parse_scen(ok, &g, 10).unwrap();
        assert_eq!(t.len(), 2);
        assert_eq!(t[1].start, (3, 0));
        assert_eq!(parse_scen(ok, &g, 1).unwrap().len(), 1);
        let wall = "version 1\n0\tm.map\t4\t3\t1\t0\t3\t2\t5\n";
        assert!(parse_scen(wall, &g, 10)
            .unwrap_err()
            .message
            .contains("passable"));
        let size = "version 1\n0\tm.map\t5\t3\t0\t0\t3\t2\t5\n";
        assert!(parse_scen(size, &g, 10)
            .unwrap_err()
            .message
            .contains("4×3"));
        let twice = "version 1\n0\tm.map\t4\t3\t0\t0\t3\t2\t5\n0\tm.map\t4\t3\t0\t0\t0\t2\t5\n";
        assert_eq!(parse_scen(twice, &g, 10).unwrap_err().line, 3);
    }

    #[test]
    fn names_become_identifiers() {
        assert_eq!(identifier("random-32-32-10"), "random_32_32_10");
        assert_eq!(identifier("8x8"), "m_8x8");
        assert_eq!(identifier(""), "m_");
    }
}

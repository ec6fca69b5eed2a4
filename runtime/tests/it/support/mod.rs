//! Scenario maps shared by the scenario tests and the simulation
//! benchmark: a map of cells becomes a mission.
//!
//! Map cells: `#` no region (a wall outside the workspace), `x` a region
//! labelled `red` that every agent's hard part forbids, `y` a region
//! labelled `yellow` that every agent's soft part avoids, `.` free, `A`-`H`
//! an agent's start, `a`-`h` its goal.
#![allow(dead_code)]

/// One agent's mission beyond the map.
#[derive(Clone, Default)]
pub struct Spec {
    /// `hard: F[0, T] goal` instead of `soft: F goal`.
    pub hard_deadline: Option<f64>,
    /// `soft: F[0, T] goal`.
    pub soft_deadline: Option<f64>,
    /// `(u_max, gain)` of its dynamics (default 10, 5).
    pub speed: Option<(f64, f64)>,
    /// An operator: `true_h` (its `h` prior is 0.5).
    pub true_h: Option<f64>,
    /// Its goal is where this other agent starts (an agent parked on it).
    pub goal_at_start_of: Option<usize>,
}

pub struct Scenario {
    pub map: Vec<&'static str>,
    pub specs: Vec<Spec>,
    pub horizon: f64,
}

pub struct Grid {
    pub cells: Vec<(usize, usize, char)>,
    pub starts: Vec<usize>,
    pub goals: Vec<usize>,
}

pub fn grid(map: &[&str]) -> Grid {
    let mut cells = Vec::new();
    let (mut starts, mut goals) = (vec![usize::MAX; 8], vec![usize::MAX; 8]);
    for (row, line) in map.iter().enumerate() {
        for (col, ch) in line.chars().enumerate() {
            if ch == '#' {
                continue;
            }
            if ch.is_ascii_uppercase() {
                starts[(ch as u8 - b'A') as usize] = cells.len();
            }
            if ch.is_ascii_lowercase() && ch != 'x' && ch != 'y' {
                goals[(ch as u8 - b'a') as usize] = cells.len();
            }
            cells.push((row, col, ch));
        }
    }
    let n = starts.iter().filter(|&&s| s != usize::MAX).count();
    starts.truncate(n);
    goals.truncate(n);
    Grid {
        cells,
        starts,
        goals,
    }
}

impl Scenario {
    pub fn grid(&self) -> Grid {
        let mut g = grid(&self.map);
        for (i, sp) in self.specs.iter().enumerate() {
            if let Some(j) = sp.goal_at_start_of {
                g.goals[i] = g.starts[j];
            }
        }
        assert!(
            g.goals.iter().all(|&x| x != usize::MAX),
            "every agent needs a goal"
        );
        g
    }

    pub fn text(&self) -> String {
        let g = self.grid();
        let rows = self.map.len();
        let mut s = String::from("mission scenario;\n");
        for (i, &(row, col, _)) in g.cells.iter().enumerate() {
            let y = (rows - 1 - row) as f64;
            s.push_str(&format!(
                "region c{i} = box [{col}, {y}] .. [{}, {}];\n",
                col + 1,
                y + 1.0
            ));
        }
        let marked = |ch: char| -> Vec<String> {
            g.cells
                .iter()
                .enumerate()
                .filter(|(_, c)| c.2 == ch)
                .map(|(i, _)| format!("c{i}"))
                .collect()
        };
        let red = marked('x');
        if !red.is_empty() {
            s.push_str(&format!("label red = {};\n", red.join(", ")));
        }
        let yellow = marked('y');
        if !yellow.is_empty() {
            s.push_str(&format!("label yellow = {};\n", yellow.join(", ")));
        }
        for (i, &goal) in g.goals.iter().enumerate() {
            s.push_str(&format!("label goal{i} = c{goal};\n"));
        }
        s.push_str("adjacency auto;\n");
        for (i, &start) in g.starts.iter().enumerate() {
            let sp = self.specs.get(i).cloned().unwrap_or_default();
            let (u, k) = sp.speed.unwrap_or((10.0, 5.0));
            s.push_str(&format!(
                "dynamics d{i} {{ A = [[0, 0], [0, 0]]; B = [[1, 0], [0, 1]]; u_max = {u}; gain = {k}; }}\n"
            ));
            let mut hard = Vec::new();
            if !red.is_empty() {
                hard.push("G !red".to_string());
            }
            let soft = match (sp.hard_deadline, sp.soft_deadline) {
                (Some(t), _) => {
                    hard.push(format!("F[0, {t}] goal{i}"));
                    "true".to_string()
                }
                (None, Some(t)) => format!("F[0, {t}] goal{i}"),
                (None, None) => format!("F goal{i}"),
            };
            let soft = if yellow.is_empty() {
                soft
            } else {
                format!("G !yellow && {soft}")
            };
            let hard = if hard.is_empty() {
                String::new()
            } else {
                format!("hard: {};", hard.join(" && "))
            };
            s.push_str(&format!(
                "agent ag{i} {{ dynamics d{i}; start c{start}; {hard} soft: {soft}; human {{ u_max = 3; }} }}\n"
            ));
            if let Some(h) = sp.true_h {
                s.push_str(&format!("operator ag{i} {{ true_h = {h}; }}\n"));
            }
        }
        s.push_str(&format!(
            "simulation {{ dt = 0.01; horizon = {}; wait_step = 0.1; wait_max = 0.5; human_period = 0.2; }}\n",
            self.horizon
        ));
        s
    }
}

pub fn plain(map: Vec<&'static str>, horizon: f64) -> Scenario {
    let n = map
        .iter()
        .flat_map(|l| l.chars())
        .filter(char::is_ascii_uppercase)
        .count();
    Scenario {
        map,
        specs: vec![Spec::default(); n],
        horizon,
    }
}

/// `rows` with agents swapping: agent `i`'s goal is where agent
/// `swap[i]` starts.
pub fn swap(rows: &[&'static str], swap: &[usize], horizon: f64) -> Scenario {
    let mut sc = plain(rows.to_vec(), horizon);
    for (i, &j) in swap.iter().enumerate() {
        sc.specs[i].goal_at_start_of = Some(j);
    }
    sc
}

/// Four corridors joined by rungs: eight agents at their ends.
pub const CORRIDOR_SYSTEM: [&str; 7] = [
    "A.......E",
    ".#.#.#.#.",
    "B.......F",
    ".#.#.#.#.",
    "C.......G",
    ".#.#.#.#.",
    "D.......H",
];

/// No two agents occupy a region at the same time (from the entry times).
pub fn audit_collisions(m: &missionc_compiler::CheckedMission, t: &missionc_runtime::sim::Trace) {
    let stays = |tr: &missionc_runtime::sim::AgentTrace| -> Vec<(u32, f64, f64)> {
        tr.visited
            .iter()
            .enumerate()
            .map(|(i, &(r, t0))| {
                (
                    r.0,
                    t0,
                    tr.visited.get(i + 1).map_or(f64::INFINITY, |v| v.1),
                )
            })
            .collect()
    };
    for i in 0..t.agents.len() {
        for j in 0..i {
            for (r1, a0, a1) in stays(&t.agents[i]) {
                for (r2, b0, b1) in stays(&t.agents[j]) {
                    assert!(
                        r1 != r2 || a1 <= b0 || b1 <= a0,
                        "{} and {} both in {} around {a0}..{a1} / {b0}..{b1}",
                        t.agents[i].agent,
                        t.agents[j].agent,
                        m.regions.get(r1 as usize).name
                    );
                }
            }
        }
    }
}

/// `agents` agents crossing a `side`×`side` grid: starts along the bottom
/// row, targets (by a deadline of 2) along the top row in reverse order, so
/// the routes cross; `simulation` is the body of the simulation block.
pub fn crossing_grid(agents: usize, side: usize, simulation: &str) -> String {
    let mut s = format!("mission load;\ngrid g = box [0, 0] .. [1, 1] divide [{side}, {side}];\n");
    s.push_str(
        "dynamics p { A = [[0, 0], [0, 0]]; B = [[1, 0], [0, 1]]; u_max = 20; gain = 40; }\n",
    );
    for i in 0..agents {
        let (sx, tx) = (1 + i * side / agents, side - i * side / agents);
        s.push_str(&format!(
            "agent a{i} {{ dynamics p; start g_{sx}_1; soft: F <= 2 g_{tx}_{side}; }}\n"
        ));
    }
    s.push_str(&format!("simulation {{ {simulation} }}\n"));
    s
}

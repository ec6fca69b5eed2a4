#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic, missing_docs)]
//! Multi-agent scenarios drawn as maps, each judged by an independent
//! reference: a breadth-first search over the joint states of the region
//! graph (every agent's cell, and which agents have reached their goal; one
//! agent moves to a free neighbouring cell per step) says whether the
//! mission has a collision-free schedule. Every solvable scenario must
//! finish with no collision, no hard violation and honest costs; every
//! unsolvable one must end with an agent not done and a reason.
//!
//! Map cells: `#` no region (a wall outside the workspace), `x` a region
//! labelled `red` that every agent's hard part forbids, `.` free, `A`-`H`
//! an agent's start, `a`-`h` its goal.

use missionc_compiler::check;
use missionc_compiler::model::CheckedMission;
use missionc_compiler::tahd::{Step, Tahd};
use missionc_runtime::sim::{
    real_costs_until, simulate, simulate_with, EventKind, Models, Script, Trace,
};
use std::collections::{HashSet, VecDeque};

use crate::support;
use support::{plain, swap, Scenario};

/// The reference: whether some sequence of single moves (to a free
/// 4-neighbour that is not red) gets every agent to its goal at some time.
fn solvable(sc: &Scenario) -> bool {
    let g = sc.grid();
    let at = |r: usize, c: usize| {
        g.cells
            .iter()
            .position(|&(r2, c2, ch)| r2 == r && c2 == c && ch != 'x')
    };
    let nbrs: Vec<Vec<usize>> = g
        .cells
        .iter()
        .map(|&(r, c, _)| {
            let mut v = Vec::new();
            if r > 0 {
                v.extend(at(r - 1, c));
            }
            v.extend(at(r + 1, c));
            if c > 0 {
                v.extend(at(r, c - 1));
            }
            v.extend(at(r, c + 1));
            v
        })
        .collect();
    let n = g.starts.len();
    let all = (1u32 << n) - 1;
    let bits = |pos: &[usize], b: u32| {
        (0..n).fold(b, |acc, i| {
            if pos[i] == g.goals[i] {
                acc | 1 << i
            } else {
                acc
            }
        })
    };
    // Distances to each goal, for the search order only: the search is
    // exhaustive, so the answer does not depend on it.
    let dist: Vec<Vec<usize>> = g
        .goals
        .iter()
        .map(|&goal| {
            let mut d = vec![usize::MAX; g.cells.len()];
            d[goal] = 0;
            let mut q = VecDeque::from([goal]);
            while let Some(c) = q.pop_front() {
                for &n2 in &nbrs[c] {
                    if d[n2] == usize::MAX {
                        d[n2] = d[c] + 1;
                        q.push_back(n2);
                    }
                }
            }
            d
        })
        .collect();
    let h = |pos: &[usize], b: u32| -> usize {
        (0..n)
            .filter(|i| b & (1 << i) == 0)
            .map(|i| dist[i][pos[i]].min(1000))
            .sum()
    };
    let start = (g.starts.clone(), bits(&g.starts, 0));
    let mut seen: HashSet<(Vec<usize>, u32)> = HashSet::from([start.clone()]);
    let mut open = std::collections::BinaryHeap::new();
    open.push((std::cmp::Reverse(h(&start.0, start.1)), start));
    while let Some((_, (pos, b))) = open.pop() {
        if b == all {
            return true;
        }
        for i in 0..n {
            for &q in &nbrs[pos[i]] {
                if pos.contains(&q) {
                    continue;
                }
                let mut p2 = pos.clone();
                p2[i] = q;
                let b2 = bits(&p2, b);
                if seen.insert((p2.clone(), b2)) {
                    open.push((std::cmp::Reverse(h(&p2, b2)), (p2, b2)));
                }
            }
        }
    }
    false
}

fn mission(text: &str) -> CheckedMission {
    let c = check(text);
    c.mission
        .unwrap_or_else(|| panic!("{text}\n{:#?}", c.diagnostics))
}

/// The run as a user checks it: which agents finished, and that it was
/// safe and honest whatever the outcome.
fn audit(m: &CheckedMission, t: &Trace) {
    let g_names: Vec<String> = (0..m.agents.len()).map(|i| format!("goal{i}")).collect();
    for (i, (a, tr)) in m.agents.iter().zip(&t.agents).enumerate() {
        let tahd = Tahd::build(m, a);
        let mut loc = tahd.initial();
        for &(r, time) in &tr.visited {
            let reg = &m.regions.get(r.0 as usize);
            let red = m.labels.iter().position(|l| l.name == "red");
            assert!(
                red.is_none_or(|l| !reg.labels.iter().any(|x| x.0 as usize == l)),
                "{} entered red {} at {time}",
                tr.agent,
                reg.name
            );
            match tahd.step(loc, &|p| m.holds(p, r), time) {
                Step::To(l) => loc = l,
                other => panic!("{} entered {} at {time}: {other:?}", tr.agent, reg.name),
            }
        }
        // Done means the goal was entered (F goal is the task).
        let goal = m.labels.iter().position(|l| l.name == g_names[i]).unwrap();
        let reached = tr.visited.iter().find(|(r, _)| {
            m.regions
                .get(r.0 as usize)
                .labels
                .iter()
                .any(|x| x.0 as usize == goal)
        });
        assert_eq!(
            tr.done,
            reached.is_some(),
            "{}: done = {}",
            tr.agent,
            tr.done
        );
        if !tr.done {
            assert!(tr.why.is_some(), "{} not done without a reason", tr.agent);
        }
        // Costs: the recorded real costs are the §4 costs of the run.
        let until = (!tr.done).then_some(t.end);
        let model = missionc_compiler::plan::AgentModel::build(m, a);
        let real = real_costs_until(&model.product(m, a), &tr.visited, tr.h, until).unwrap();
        assert!((real.dc - tr.real.dc).abs() < 1e-9 && (real.dd - tr.real.dd).abs() < 1e-9);
    }
    // No two agents in one region at once.
    support::audit_collisions(m, t);
}

fn describe(t: &Trace) -> String {
    t.agents
        .iter()
        .map(|a| {
            format!(
                "{} done={} why={:?} visited={:?}\n  events={:?}",
                a.agent,
                a.done,
                a.why,
                a.visited.iter().map(|v| v.0 .0).collect::<Vec<_>>(),
                a.events
                    .iter()
                    .filter(|e| !matches!(e.kind, EventKind::Shield | EventKind::HumanInput))
                    .collect::<Vec<_>>()
            )
        })
        .collect::<Vec<_>>()
        .join("\n")
}

/// Runs a scenario and checks it against the reference.
fn run(name: &str, sc: &Scenario) -> Trace {
    run_with(name, sc, &[])
}

fn run_with(name: &str, sc: &Scenario, scripts: &[Option<Script>]) -> Trace {
    run_expecting(name, sc, scripts, solvable(sc))
}

/// [`run_with`] with the verdict given (for maps too large for the
/// reference).
fn run_expecting(name: &str, sc: &Scenario, scripts: &[Option<Script>], expected: bool) -> Trace {
    let text = sc.text();
    let m = mission(&text);
    let models = Models::new(&m);
    let t = simulate_with(&m, &models, scripts, &mut |_| {}).unwrap();
    audit(&m, &t);
    let finished = t.agents.iter().all(|a| a.done);
    assert_eq!(
        finished,
        expected,
        "{name}: reference says solvable = {expected}\n{}\n{}",
        sc.map.join("\n"),
        describe(&t)
    );
    t
}

#[test]
fn the_reference_knows_corridors() {
    assert!(solvable(&plain(vec!["A.b", "B.a"], 1.0)));
    // Swapping the ends of a corridor with no pocket is impossible, with
    // one it is possible.
    assert!(!solvable(&swap(&["A...B"], &[1, 0], 1.0)));
    assert!(solvable(&swap(&["##.##", "A...B"], &[1, 0], 1.0)));
    // Four agents rotating on a ring of four cells cannot (no free cell);
    // three can.
    assert!(!solvable(&swap(&["AB", "DC"], &[1, 2, 3, 0], 1.0)));
    assert!(solvable(&swap(&["AB", ".C"], &[1, 2, 0], 1.0)));
}

#[test]
fn corridor_swaps_with_a_pocket_at_the_start_middle_or_end() {
    for rows in [
        [".######", "A.....B"],
        ["###.###", "A.....B"],
        ["######.", "A.....B"],
        ["#.#####", "A.....B"],
    ] {
        run(&rows.join("/"), &swap(&rows, &[1, 0], 40.0));
    }
}

#[test]
fn corridor_swaps_with_two_pockets_and_none() {
    run("two pockets", &swap(&["#.###.#", "A.....B"], &[1, 0], 40.0));
    run("no pocket", &swap(&["A.....B"], &[1, 0], 15.0));
}

#[test]
fn long_chains_in_both_directions() {
    // Two agents go right, two go left, through one corridor with pockets.
    let rows = ["##.##.####", "AB......DC"];
    run("chains", &swap(&rows, &[2, 3, 0, 1], 60.0));
    // Four each way through one corridor with four pockets. Too large for
    // the reference; solvable: group.rs's test checks a schedule for it
    // move by move.
    let rows = ["##.#.#.#.##", "ABCD...EFGH"];
    let sc = swap(&rows, &[7, 6, 5, 4, 3, 2, 1, 0], 200.0);
    run_expecting("four against four", &sc, &[], true);
    // Three in a row one way against one the other way, a pocket each.
    let rows = ["#.#.#.###", "ABC.....D"];
    run("three against one", &swap(&rows, &[3, 3, 3, 0], 80.0));
}

#[test]
fn eight_agents_in_a_corridor_system() {
    // Four corridors joined by rungs; the agents at the west ends swap with
    // those at the east ends. Too large for the reference, solvable by
    // construction: the free cells form a 2-connected graph with more than
    // two cells to spare, on which every arrangement of the agents is
    // reachable (Kornhauser, Miller and Spirakis 1984).
    let rows = support::CORRIDOR_SYSTEM;
    let sc = swap(&rows, &[4, 5, 6, 7, 0, 1, 2, 3], 120.0);
    let t = run_expecting("corridor system", &sc, &[], true);
    assert!(t.agents.iter().all(|a| a.done));
}

#[test]
fn doors_between_rooms() {
    // Two rooms of 3×3 joined by a one-cell door; agents swap rooms.
    let rows = ["...#...", "A.....B", "...#..."];
    run("door, 2 agents", &swap(&rows, &[1, 0], 40.0));
    let rows = ["A..#..C", ".......", "B..#..D"];
    run("door, 4 agents", &swap(&rows, &[2, 3, 0, 1], 80.0));
}

#[test]
fn plazas_with_three_to_eight_agents() {
    run(
        "plaza 3",
        &swap(&["A...", "....", "..B.", "C..."], &[1, 2, 0], 40.0),
    );
    run(
        "plaza 5",
        &swap(&["AB..", "C...", "...D", "..E."], &[4, 3, 1, 0, 2], 60.0),
    );
    run(
        "plaza 8",
        &swap(
            &["ABCD", "....", "....", "EFGH"],
            &[7, 6, 5, 4, 3, 2, 1, 0],
            80.0,
        ),
    );
}

#[test]
fn rotations_on_rings_and_blocks() {
    // A ring of eight cells around a wall.
    let ring = ["A.B", ".#.", "..C"];
    run("ring", &swap(&ring, &[1, 2, 0], 60.0));
    // A 2×3 block with three and with five agents.
    run("block 3", &swap(&["A.B", "..C"], &[1, 2, 0], 60.0));
    run("block 5", &swap(&["ABC", "D.E"], &[1, 2, 4, 0, 3], 80.0));
    // A full ring of four cannot rotate.
    run("full ring", &swap(&["AB", "DC"], &[1, 2, 3, 0], 10.0));
}

#[test]
fn an_agent_parked_on_another_agents_goal_or_way() {
    // B is done where it starts (its goal is its start) and sits on A's
    // way; there is a pocket.
    let mut sc = plain(vec!["###.##", "A..B.a"], 40.0);
    sc.specs[1].goal_at_start_of = Some(1);
    run("parked in a corridor", &sc);
    // B is parked on A's goal.
    let mut sc = plain(vec!["##.##", "A...B"], 40.0);
    sc.specs[0].goal_at_start_of = Some(1);
    sc.specs[1].goal_at_start_of = Some(1);
    let t = run("parked on the goal", &sc);
    assert!(t.agents[1].visited.len() > 1, "B moved aside");
    // B is parked in a door.
    let mut sc = plain(vec!["..#..", "A.B.a", "..#.."], 40.0);
    sc.specs[1].goal_at_start_of = Some(1);
    run("parked in a door", &sc);
}

#[test]
fn agents_of_different_speeds() {
    let mut sc = swap(&["###.###", "A.....B"], &[1, 0], 80.0);
    sc.specs[0].speed = Some((2.0, 1.0));
    run("slow A", &sc);
    let mut sc = swap(&["A..#..C", ".......", "B..#..D"], &[2, 3, 0, 1], 120.0);
    sc.specs[1].speed = Some((3.0, 1.5));
    sc.specs[2].speed = Some((20.0, 8.0));
    run("mixed speeds through a door", &sc);
}

#[test]
fn humans_pushing_agents_into_each_other() {
    // Scripted pushes towards the other agent, all the way.
    let sc = swap(&["###.###", "A.....B"], &[1, 0], 40.0);
    let scripts = vec![
        Some(vec![(0.0, vec![3.0, 0.0])]),
        Some(vec![(0.0, vec![-3.0, 0.0]), (2.0, vec![0.0, 3.0])]),
    ];
    run_with("scripted pushes", &sc, &scripts);
    // Operators of known h (nothing to trade off here: they follow).
    let mut sc = swap(&["A..#..C", ".......", "B..#..D"], &[2, 3, 0, 1], 80.0);
    sc.specs[0].true_h = Some(1.0);
    sc.specs[3].true_h = Some(0.0);
    run("operators", &sc);
    // A yellow shortcut: the operator of A cares only for the deadline
    // (h = 1) and steers it into the yellow lane, where B may be.
    let mut sc = plain(vec!["Ayyyyya", ".#####B", "b......"], 60.0);
    sc.specs[0].soft_deadline = Some(3.0);
    sc.specs[0].true_h = Some(1.0);
    sc.specs[1].soft_deadline = Some(3.0);
    sc.specs[1].true_h = Some(1.0);
    let t = run("operators and a yellow shortcut", &sc);
    assert!(t.agents[0]
        .events
        .iter()
        .any(|e| e.kind == EventKind::HumanInput));
}

#[test]
fn a_hard_deadline_takes_the_way() {
    // A (declared first, no deadline) and B (a hard deadline) meet head-on
    // in a corridor with a pocket in the middle: if B yielded it would be
    // late; the agent with the deadline goes first.
    let mut sc = swap(&["###.###", "A.....B"], &[1, 0], 40.0);
    sc.specs[1].hard_deadline = Some(5.0);
    let t = run("hard deadline", &sc);
    let b = &t.agents[1];
    assert!(b.done_at.unwrap() <= 5.0, "{:?}", b.done_at);
    assert!(t.agents[0]
        .events
        .iter()
        .any(|e| matches!(e.kind, EventKind::TemporaryTask { .. })));
}

#[test]
fn a_soft_deadline_is_charged_honestly() {
    let mut sc = swap(&["###.###", "A.....B"], &[1, 0], 40.0);
    sc.specs[0].soft_deadline = Some(1.0);
    let t = run("soft deadline", &sc);
    // dc of F[0, 1] goal is the time past 1 until the goal is entered.
    let a = &t.agents[0];
    let m = mission(&sc.text());
    let goal = m.labels.iter().position(|l| l.name == "goal0").unwrap();
    let first = a
        .visited
        .iter()
        .find(|(r, _)| {
            m.regions
                .get(r.0 as usize)
                .labels
                .iter()
                .any(|x| x.0 as usize == goal)
        })
        .unwrap()
        .1;
    assert!(
        (a.real.dc - (first - 1.0).max(0.0)).abs() < 1e-9,
        "{} vs {first}",
        a.real.dc
    );
}

#[test]
fn unsolvable_missions_end_with_a_reason() {
    let t = run("full ring", &swap(&["AB", "DC"], &[1, 2, 3, 0], 10.0));
    for a in &t.agents {
        assert!(!a.done);
        assert!(
            a.why.as_deref().is_some_and(|w| w.contains("deadlock")),
            "{:?}",
            a.why
        );
    }
    // The same through `simulate`, the entry point without scripts.
    let m = mission(&swap(&["A...B"], &[1, 0], 10.0).text());
    let t = simulate(&m, &Models::new(&m)).unwrap();
    assert!(t.agents.iter().all(|a| !a.done && a.why.is_some()));
}

/// A small deterministic generator (xorshift), so the random scenarios are
/// the same on every run.
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        self.0
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n as u64) as usize
    }
}

/// A random map of `rows × cols` with walls, `n` agents at random starts
/// and random goals (`None` when the cells do not fit).
fn random_scenario(
    rng: &mut Rng,
    rows: usize,
    cols: usize,
    n: usize,
    walls: usize,
) -> Option<Scenario> {
    let mut cells: Vec<Vec<char>> = vec![vec!['.'; cols]; rows];
    for _ in 0..walls {
        let (r, c) = (rng.below(rows), rng.below(cols));
        // Half the obstacles are red regions the hard part forbids.
        cells[r][c] = if rng.below(2) == 0 { '#' } else { 'x' };
    }
    let free: Vec<(usize, usize)> = (0..rows)
        .flat_map(|r| (0..cols).map(move |c| (r, c)))
        .filter(|&(r, c)| cells[r][c] == '.')
        .collect();
    if free.len() < 2 * n + 1 {
        return None;
    }
    // The free cells must be connected (one workspace).
    let mut seen = vec![free[0]];
    let mut i = 0;
    while i < seen.len() {
        let (r, c) = seen[i];
        for (dr, dc) in [(0i32, 1i32), (1, 0), (0, -1), (-1, 0)] {
            let (r2, c2) = (r as i32 + dr, c as i32 + dc);
            if r2 >= 0 && c2 >= 0 && (r2 as usize) < rows && (c2 as usize) < cols {
                let p = (r2 as usize, c2 as usize);
                if cells[p.0][p.1] == '.' && !seen.contains(&p) {
                    seen.push(p);
                }
            }
        }
        i += 1;
    }
    if seen.len() != free.len() {
        return None;
    }
    let mut pool = free.clone();
    for k in 0..2 * n {
        let j = rng.below(pool.len());
        let (r, c) = pool.swap_remove(j);
        let ch = if k < n {
            b'A' + k as u8
        } else {
            b'a' + (k - n) as u8
        } as char;
        cells[r][c] = ch;
    }
    let map: Vec<&'static str> = cells
        .into_iter()
        .map(|row| &*row.into_iter().collect::<String>().leak())
        .collect();
    Some(plain(map, 30.0 + 15.0 * n as f64))
}

#[test]
fn random_maps_agree_with_the_reference() {
    let seed = std::env::var("MISSIONC_SEED")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(0x9e37_79b9_7f4a_7c15);
    let mut rng = Rng(seed);
    let (mut solvable_runs, mut unsolvable_runs) = (0, 0);
    let cases: usize = std::env::var("MISSIONC_SCENARIOS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(12);
    let mut k = 0;
    while k < cases {
        let big = k % 3 == 2;
        let (rows, cols) = if big {
            (3 + rng.below(3), 4 + rng.below(4))
        } else {
            (2 + rng.below(3), 3 + rng.below(4))
        };
        let n = 2 + rng.below(if big { 4 } else { 2 });
        let walls = rng.below(rows * cols / 3 + 1);
        let Some(sc) = random_scenario(&mut rng, rows, cols, n, walls) else {
            continue;
        };
        k += 1;
        let t = run(&format!("random {k}"), &sc);
        if t.agents.iter().all(|a| a.done) {
            solvable_runs += 1;
        } else {
            unsolvable_runs += 1;
        }
    }
    eprintln!("{solvable_runs} solvable, {unsolvable_runs} unsolvable");
}

#[test]
fn the_cheaper_yield_wins() {
    // A and B (no deadlines) meet head-on in a corridor with a pocket two
    // cells behind A's side of the meeting and one past B's start: B would
    // have to go back four cells, A only three. A steps aside, and B goes
    // straight to its goal.
    let sc = swap(&["##.######.", "A.......B."], &[1, 0], 60.0);
    let t = run("cheaper yield", &sc);
    let yields = |k: usize| {
        t.agents[k].events.iter().find_map(|e| match &e.kind {
            EventKind::TemporaryTask { route, .. } => Some(route.len()),
            _ => None,
        })
    };
    assert_eq!(yields(0), Some(3), "{}", describe(&t));
    assert_eq!(yields(1), None, "{}", describe(&t));
    // B's eight cells to its goal, and not one more.
    assert_eq!(t.agents[1].visited.len(), 9, "{}", describe(&t));
}

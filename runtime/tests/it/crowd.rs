//! Crowds (docs/coordination.md "Crowds"): dense maps complete without a
//! collision, a sealed-off agent is reported with a true reason while the
//! others finish, and on small maps the run completes exactly when a
//! search over every joint configuration (the reference, written here)
//! says each agent can reach its goal.

use super::support::audit_collisions;
use missionc_compiler::movingai::{mission, Grid, Options, Task};
use missionc_runtime::sim::{simulate, Models, Trace};
use std::collections::{HashSet, VecDeque};

struct Lcg(u64);
impl Lcg {
    fn below(&mut self, m: usize) -> usize {
        self.0 = self
            .0
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        ((self.0 >> 33) % m as u64) as usize
    }
}

fn run(grid: &Grid, tasks: &[Task], horizon: f64) -> (missionc_compiler::CheckedMission, Trace) {
    let text = mission(
        grid,
        tasks,
        &Options {
            name: "crowd".into(),
            horizon,
            sources: "a test".into(),
        },
    );
    let c = missionc_compiler::check(&text);
    let m = c
        .mission
        .unwrap_or_else(|| panic!("{:?}\n{text}", c.diagnostics));
    let trace = simulate(&m, &Models::new(&m)).unwrap();
    (m, trace)
}

/// Distinct random free cells.
fn cells(grid: &Grid, n: usize, r: &mut Lcg) -> Vec<(usize, usize)> {
    let mut free: Vec<(usize, usize)> = (0..grid.height)
        .flat_map(|y| (0..grid.width).map(move |x| (x, y)))
        .filter(|&(x, y)| grid.passable(x, y))
        .collect();
    (0..n)
        .map(|_| free.swap_remove(r.below(free.len())))
        .collect()
}

fn tasks(starts: &[(usize, usize)], goals: &[(usize, usize)]) -> Vec<Task> {
    starts
        .iter()
        .zip(goals)
        .map(|(&start, &goal)| Task {
            start,
            goal,
            optimal: 0.0,
        })
        .collect()
}

/// Whether agent `i`'s run entered `cell` (a "done" for `F goal` is true).
fn visited(m: &missionc_compiler::CheckedMission, t: &Trace, i: usize, cell: &str) -> bool {
    t.agents[i]
        .visited
        .iter()
        .any(|&(r, _)| m.regions.get(r.0 as usize).name == cell)
}

#[test]
fn every_dense_eight_by_eight_completes_without_a_collision() {
    let grid = Grid {
        width: 8,
        height: 8,
        passable: vec![true; 64],
    };
    for (seed, n) in [(1u64, 40usize), (2, 48), (3, 56)] {
        let mut r = Lcg(seed);
        let starts = cells(&grid, n, &mut r);
        let goals = cells(&grid, n, &mut r);
        let ts = tasks(&starts, &goals);
        let (m, trace) = run(&grid, &ts, 60.0);
        audit_collisions(&m, &trace);
        for (i, t) in ts.iter().enumerate() {
            assert!(
                trace.agents[i].done,
                "{n} agents, seed {seed}: a{} not done: {:?}",
                i + 1,
                trace.agents[i].why
            );
            assert!(
                visited(&m, &trace, i, &grid.cell(t.goal)),
                "{n}, a{}",
                i + 1
            );
        }
    }
}

#[test]
fn a_sealed_pair_is_reported_once_and_the_others_finish() {
    // A 10×6 room and, walled off from it, a 1×3 closet whose two agents
    // must swap ends: each could alone, together they never can.
    let rows = [
        "......@...",
        "......@@@@",
        "..........",
        "..........",
        "..........",
        "..........",
    ];
    let grid = Grid {
        width: 10,
        height: 6,
        passable: rows
            .iter()
            .flat_map(|r| r.chars().map(|c| c == '.'))
            .collect(),
    };
    let mut r = Lcg(9);
    let mut free: Vec<(usize, usize)> = (0..6)
        .flat_map(|y| (0..10).map(move |x| (x, y)))
        .filter(|&(x, y)| y >= 2 && grid.passable(x, y))
        .collect();
    let mut pick = |k: usize| -> Vec<(usize, usize)> {
        (0..k)
            .map(|_| free.swap_remove(r.below(free.len())))
            .collect()
    };
    let mut starts = pick(10);
    let mut goals = pick(10);
    starts.extend([(7, 0), (9, 0)]);
    goals.extend([(9, 0), (7, 0)]);
    let ts = tasks(&starts, &goals);
    let (m, trace) = run(&grid, &ts, 20.0);
    audit_collisions(&m, &trace);
    for i in 0..10 {
        assert!(
            trace.agents[i].done,
            "a{}: {:?}",
            i + 1,
            trace.agents[i].why
        );
    }
    for a in &trace.agents[10..] {
        assert!(!a.done);
        let why = a.why.as_deref().unwrap_or("");
        // The closet is its own world: every configuration of it was
        // searched, so "no schedule exists" is true here.
        assert!(
            why.contains("no joint schedule exists"),
            "{}: {why}",
            a.agent
        );
        assert!(
            why.contains("`a11`") && why.contains("`a12`") && !why.contains("`a1`"),
            "{why}"
        );
    }
    // The room's agents are planned jointly from the start: the closet,
    // which no way connects to the room, is searched apart and does not
    // sink the room's schedule.
    for a in &trace.agents[..10] {
        assert!(
            a.events.iter().any(|e| e.t == 0.0
                && matches!(e.kind, missionc_runtime::sim::EventKind::GroupPlan { .. })),
            "{}: {:?}",
            a.agent,
            a.events
        );
    }
    // Searched once while the closet stays as it is: one group plan or
    // none for its agents, however the room's agents move.
    let plans = trace.agents[10]
        .events
        .iter()
        .filter(|e| matches!(e.kind, missionc_runtime::sim::EventKind::GroupPlan { .. }))
        .count();
    assert!(plans <= 1, "{plans} group plans");
}

/// Whether every agent can be on its goal at some point (one at a time,
/// each move into a free neighbour): from any configuration reachable
/// every other one is reachable again, so it is enough that for each
/// agent some reachable configuration has it on its goal.
fn reference(grid: &Grid, ts: &[Task]) -> bool {
    let start: Vec<(usize, usize)> = ts.iter().map(|t| t.start).collect();
    let mut seen = HashSet::from([start.clone()]);
    let mut queue = VecDeque::from([start]);
    let mut reached = vec![false; ts.len()];
    while let Some(c) = queue.pop_front() {
        for (i, t) in ts.iter().enumerate() {
            reached[i] |= c[i] == t.goal;
        }
        for i in 0..c.len() {
            let (x, y) = c[i];
            let near = [
                (x.wrapping_sub(1), y),
                (x + 1, y),
                (x, y.wrapping_sub(1)),
                (x, y + 1),
            ];
            for q in near {
                if grid.passable(q.0, q.1) && !c.contains(&q) {
                    let mut d = c.clone();
                    d[i] = q;
                    if seen.insert(d.clone()) {
                        queue.push_back(d);
                    }
                }
            }
        }
    }
    reached.iter().all(|&r| r)
}

#[test]
fn small_maps_complete_exactly_when_a_joint_state_search_says_they_can() {
    let mut r = Lcg(0x5eed);
    let (mut solvable, mut not) = (0, 0);
    for case in 0..80 {
        let (w, h) = (3 + r.below(3), 2 + r.below(2));
        let passable: Vec<bool> = (0..w * h).map(|_| r.below(5) != 0).collect();
        let grid = Grid {
            width: w,
            height: h,
            passable,
        };
        let free = grid.passable.iter().filter(|&&p| p).count();
        if free < 3 {
            continue;
        }
        let n = 2 + r.below((free - 1).min(3));
        let starts = cells(&grid, n, &mut r);
        let goals = cells(&grid, n, &mut r);
        let ts = tasks(&starts, &goals);
        // A goal out of reach alone is the checker's error (M0521).
        if ts.iter().any(|t| grid.moves(t.start, t.goal).is_none()) {
            continue;
        }
        let expect = reference(&grid, &ts);
        let (m, trace) = run(&grid, &ts, 15.0);
        audit_collisions(&m, &trace);
        let all = trace.agents.iter().all(|a| a.done);
        assert_eq!(
            all,
            expect,
            "case {case}: {w}×{h} {:?} tasks {:?}: {:?}",
            grid.passable,
            ts.iter().map(|t| (t.start, t.goal)).collect::<Vec<_>>(),
            trace.agents.iter().map(|a| &a.why).collect::<Vec<_>>()
        );
        if expect {
            solvable += 1;
        } else {
            not += 1;
            // A reason for each agent not done, never a false "exists".
            for a in trace.agents.iter().filter(|a| !a.done) {
                assert!(a.why.is_some(), "case {case}: {} has no reason", a.agent);
            }
        }
    }
    assert!(solvable >= 15 && not >= 3, "{solvable} solvable, {not} not");
}

/// Three by two rooms of 4×4 cells, a one-cell door in each wall between
/// neighbours (a 14×9 map), as rows from the top.
fn rooms() -> Grid {
    let (w, h) = (14, 9);
    let mut passable = vec![true; w * h];
    for y in 0..h {
        for x in 0..w {
            let wall_x = x == 4 || x == 9;
            let wall_y = y == 4;
            let door = (wall_x && (y == 2 || y == 7)) || (wall_y && (x == 2 || x == 7 || x == 12));
            if (wall_x || wall_y) && !door {
                passable[y * w + x] = false;
            }
        }
    }
    Grid {
        width: w,
        height: h,
        passable,
    }
}

/// The mission of `ts` with agent `a1` also under a hard `F[0, deadline]`
/// to its goal.
fn with_deadline(
    grid: &Grid,
    ts: &[Task],
    horizon: f64,
    deadline: f64,
) -> missionc_compiler::CheckedMission {
    let text = mission(
        grid,
        ts,
        &Options {
            name: "crowd".into(),
            horizon,
            sources: "a test".into(),
        },
    );
    let a1 = text
        .lines()
        .find(|l| l.starts_with("agent a1 "))
        .expect("agent a1");
    let timed = a1.replace(
        "hard: G !wall;",
        &format!("hard: G !wall && F[0, {deadline}] goal_1;"),
    );
    assert_ne!(a1, timed, "{a1}");
    let c = missionc_compiler::check(&text.replace(a1, &timed));
    c.mission.unwrap_or_else(|| panic!("{:?}", c.diagnostics))
}

/// The least deadline (to 0.01 s) the checker accepts for `a1`: what its
/// plan takes over the transition system's durations.
fn least_deadline(grid: &Grid, ts: &[Task]) -> f64 {
    let text = mission(
        grid,
        &ts[..1],
        &Options {
            name: "alone".into(),
            horizon: 20.0,
            sources: "a test".into(),
        },
    );
    let ok = |d: f64| {
        let timed = text.replace(
            "hard: G !wall;",
            &format!("hard: G !wall && F[0, {d}] goal_1;"),
        );
        missionc_compiler::check(&timed).mission.is_some()
    };
    let (mut lo, mut hi) = (0u32, 2000u32);
    assert!(ok(f64::from(hi) / 100.0));
    while lo + 1 < hi {
        let mid = (lo + hi) / 2;
        if ok(f64::from(mid) / 100.0) {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    f64::from(hi) / 100.0
}

/// 40 agents in the rooms, the first from the top-left room to the
/// bottom-right one.
fn rooms_tasks(grid: &Grid, seed: u64) -> Vec<Task> {
    let mut r = Lcg(seed);
    let room = |x: usize, y: usize, cx: usize, cy: usize| {
        x / 5 == cx && y / 5 == cy && grid.passable(x, y)
    };
    let pick = |r: &mut Lcg, cx: usize, cy: usize| loop {
        let (x, y) = (5 * cx + r.below(4), 5 * cy + r.below(4));
        if room(x, y, cx, cy) {
            break (x, y);
        }
    };
    let (s0, g0) = (pick(&mut r, 0, 0), pick(&mut r, 2, 1));
    let mut free: Vec<(usize, usize)> = (0..grid.height)
        .flat_map(|y| (0..grid.width).map(move |x| (x, y)))
        .filter(|&(x, y)| grid.passable(x, y) && (x, y) != s0 && (x, y) != g0)
        .collect();
    let mut starts = vec![s0];
    let mut goals = vec![g0];
    let mut others = free.clone();
    for _ in 1..40 {
        starts.push(free.swap_remove(r.below(free.len())));
        goals.push(others.swap_remove(r.below(others.len())));
    }
    tasks(&starts, &goals)
}

#[test]
fn a_hard_deadline_in_a_crowd_is_kept() {
    // The first agent crosses the rooms (13 to 19 cells) with a hard
    // deadline of what it takes alone plus `SPARE`, through 39 others (40 %
    // of the free cells taken). Each run is collision-free and complete
    // either way; the deadline is kept in all but at most one of the eight
    // (docs/coordination.md "Hard deadlines": the crowd search keeps the
    // agent's every step towards its goal and ranks schedules by their
    // estimated lateness, but does not plan the time a chain of agents
    // takes to clear its way). In a like suite of 20 runs (a deadline of
    // 0.15 s a cell plus 0.3 s), 11 broke it before deadlines weighed in
    // the crowd search and a deadline kept an agent out of the crowd; none
    // after.
    let grid = rooms();
    let mut late = Vec::new();
    for seed in 1..=8u64 {
        let ts = rooms_tasks(&grid, seed);
        let (_, alone) = run(&grid, &ts[..1], 20.0);
        let alone = alone.agents[0]
            .done_at
            .expect("alone, the first agent arrives");
        let deadline = ((alone + SPARE) * 100.0).round() / 100.0;
        let m = with_deadline(&grid, &ts, 40.0, deadline);
        let trace = simulate(&m, &Models::new(&m)).unwrap();
        audit_collisions(&m, &trace);
        let a1 = &trace.agents[0];
        if a1.broken.is_some() {
            late.push(seed);
        } else {
            assert!(
                a1.done_at.is_some_and(|t| t <= deadline + 1e-9),
                "seed {seed}: {:?} > {deadline}",
                a1.done_at
            );
        }
        for a in &trace.agents[1..] {
            assert!(a.done, "seed {seed}: {}: {:?}", a.agent, a.why);
        }
    }
    assert!(late.len() <= 1, "late in the runs of seeds {late:?}");
}

/// The time to spare that `a_hard_deadline_in_a_crowd_is_kept` gives.
const SPARE: f64 = 0.5;

#[test]
fn an_agent_whose_run_broke_holds_up_no_schedule() {
    // The first agent's deadline is the least the checker accepts, with no
    // time to spare: in the crowd its run breaks inside the joint schedule (in at
    // least one of these runs) and it stops there. The schedule is given
    // up and the others are planned around it: each of them finishes
    // unless the broken agent seals its goal off, and none is left waiting
    // for it. (Before, the others of the schedule waited for its moves
    // until the horizon: 10 of 40 unfinished.)
    let grid = rooms();
    let (mut broken, mut finished, mut others) = (0, 0, 0);
    for seed in 1..=6u64 {
        let ts = rooms_tasks(&grid, seed);
        let deadline = least_deadline(&grid, &ts);
        let m = with_deadline(&grid, &ts, 40.0, deadline);
        let trace = simulate(&m, &Models::new(&m)).unwrap();
        audit_collisions(&m, &trace);
        if trace.agents[0].broken.is_none() {
            continue;
        }
        broken += 1;
        for a in &trace.agents[1..] {
            let why = a.why.as_deref().unwrap_or("");
            assert!(
                a.done || why.contains("alone"),
                "seed {seed}: {}: {why}",
                a.agent
            );
            finished += usize::from(a.done);
            others += 1;
        }
    }
    assert!(broken > 0, "no run broke: the test tests nothing");
    assert!(
        finished + 2 * broken >= others,
        "{finished} of {others} finished"
    );
}

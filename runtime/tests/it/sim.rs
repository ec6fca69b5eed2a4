#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic, missing_docs)]
//! Simulations audited as a user would: the hard specification holds along
//! the visited regions, no two agents are ever in one region at once, and
//! the reported real costs are the §4 costs of `visited`.

use missionc_compiler::model::{CheckedMission, RegionId};
use missionc_compiler::tahd::{Step, Tahd};
use missionc_compiler::{check, CheckedMission as M};
use missionc_runtime::sim::{real_costs_until, simulate, EventKind, Models, Trace};

fn mission(text: &str) -> M {
    let c = check(text);
    c.mission
        .unwrap_or_else(|| panic!("{text}\n{:#?}", c.diagnostics))
}

/// Every region an agent entered is allowed by its hard part at that time.
fn audit_hard(m: &CheckedMission, t: &Trace) {
    for (a, tr) in m.agents.iter().zip(&t.agents) {
        let tahd = Tahd::build(m, a);
        let mut loc = tahd.initial();
        for &(r, time) in &tr.visited {
            match tahd.step(loc, &|p| m.holds(p, r), time) {
                Step::To(l) => loc = l,
                other => panic!(
                    "agent {} entered {} at {time}: {other:?}",
                    a.name,
                    m.regions.get(r.0 as usize).name
                ),
            }
        }
    }
}

use crate::support;

fn audit(m: &CheckedMission, t: &Trace) {
    audit_hard(m, t);
    support::audit_collisions(m, t);
    for (a, tr) in m.agents.iter().zip(&t.agents) {
        let until = (!tr.done).then_some(t.end);
        let model = missionc_compiler::plan::AgentModel::build(m, a);
        let real = real_costs_until(&model.product(m, a), &tr.visited, tr.h, until).unwrap();
        assert!((real.dc - tr.real.dc).abs() < 1e-9 && (real.dd - tr.real.dd).abs() < 1e-9);
        assert_eq!(tr.visited[0], (a.start, 0.0));
    }
}

#[test]
fn the_case_study() {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../examples/case_study.mission"
    ))
    .unwrap();
    let m = mission(&text);
    let models = Models::new(&m);
    let t = simulate(&m, &models).unwrap();
    audit(&m, &t);
    let id = |name: &str| RegionId(m.regions.iter().position(|r| r.name == name).unwrap() as u32);
    let (ag1, ag2) = (&t.agents[0], &t.agents[1]);
    assert!(ag1.done && ag2.done);
    // Table II, agent 1: the initial plan (via r3) misses c's deadline and
    // spends time in yellow, its real execution too.
    assert!(ag1.initial_regions.contains(&id("r3")));
    assert!(ag1.initial_plan.dc > 0.0 && ag1.initial_plan.dd > 0.0);
    assert!(ag1.initial_real.dc > 0.0 && ag1.initial_real.dd > 0.0);
    // The human steers it into r5 instead of r3, not at t = 0; it learns h = 1.
    let entered_r5 = ag1.visited.iter().find(|v| v.0 == id("r5")).unwrap().1;
    assert!((0.045..=0.15).contains(&entered_r5), "{entered_r5}");
    assert!(!ag1.visited.iter().any(|v| v.0 == id("r3")));
    assert!(ag1.events.iter().any(|e| e.kind == EventKind::HUpdate(1.0)));
    assert_eq!(ag1.h, 1.0);
    // Its final plan meets the deadlines (dc = 0) through yellow (dd > 0).
    assert_eq!((ag1.final_plan.dc, ag1.real.dc), (0.0, 0.0));
    assert!(ag1.final_plan.dd > 0.0 && ag1.real.dd > 0.0);
    assert!(ag1.final_plan.dh < ag1.initial_plan.dh);
    // The agents block each other in the corridor; agent 2 waits, cannot
    // re-plan around, and steps into the pocket r13.
    let first_wait = ag2
        .events
        .iter()
        .find(|e| matches!(e.kind, EventKind::Wait { .. }))
        .unwrap()
        .t;
    assert!((0.15..=0.35).contains(&first_wait), "{first_wait}");
    assert!(ag1
        .events
        .iter()
        .any(|e| matches!(e.kind, EventKind::Wait { on: 1, .. })));
    assert!(ag2.events.iter().any(
        |e| matches!(&e.kind, EventKind::TemporaryTask { route, yields_to }
            if route == &[id("r13")] && yields_to == &[0])
    ));
    // Agent 2's estimated and real dh rise with the detour.
    assert!(ag2.final_plan.dh > ag2.initial_plan.dh);
    assert!(ag2.real.dh > ag2.initial_real.dh);
    // Real values never exceed the estimates, and are at least 0.8 of them
    // where the estimate is not ~0.
    for a in &t.agents {
        for (est, real) in [
            (a.initial_plan.dc, a.initial_real.dc),
            (a.initial_plan.dd, a.initial_real.dd),
            (a.initial_plan.dh, a.initial_real.dh),
            (a.final_plan.dc, a.real.dc),
            (a.final_plan.dd, a.real.dd),
            (a.final_plan.dh, a.real.dh),
        ] {
            assert!(
                real <= est + 1e-9,
                "{}: real {real} > estimate {est}",
                a.agent
            );
            if est > 1e-3 {
                assert!(real >= 0.8 * est, "{}: real {real} < 0.8 × {est}", a.agent);
            }
        }
    }
    // Deterministic.
    assert_eq!(simulate(&m, &models).unwrap(), t);
}

#[test]
fn a_head_on_corridor_is_resolved_by_stepping_aside() {
    // a ⇄ b through a one-region corridor c with a side pocket p; a and b swap ends.
    let text = "region west = box [0, 0] .. [1, 1];\nregion c = box [1, 0] .. [2, 1];\n\
                region east = box [2, 0] .. [3, 1];\nregion pocket = box [1, 1] .. [2, 2];\n\
                dynamics d { A = [[0, 0], [0, 0]]; B = [[1, 0], [0, 1]]; u_max = 10; gain = 5; }\n\
                agent a { dynamics d; start west; soft: F east; }\n\
                agent b { dynamics d; start east; soft: F west; }\n\
                simulation { dt = 0.01; horizon = 20; wait_step = 0.1; wait_max = 0.5; }\n";
    let m = mission(text);
    let models = Models::new(&m);
    let t = simulate(&m, &models).unwrap();
    audit(&m, &t);
    assert!(
        t.agents.iter().all(|a| a.done),
        "{:#?}",
        t.agents
            .iter()
            .map(|a| (&a.visited, &a.events))
            .collect::<Vec<_>>()
    );
    assert!(
        t.agents.iter().any(|a| a
            .events
            .iter()
            .any(|e| matches!(e.kind, EventKind::TemporaryTask { .. }))),
        "only the temporary task resolves it"
    );
}

use missionc_runtime::sim::{parse_script, simulate_with, Script};
use proptest::prelude::*;

/// A 3×3 partition with a red centre and a yellow corner; two agents cross.
const ARENA: &str = "region a1 = box [0, 0] .. [1, 1];\nregion a2 = box [1, 0] .. [2, 1];\nregion a3 = box [2, 0] .. [3, 1];\n\
    region b1 = box [0, 1] .. [1, 2];\nregion b2 = box [1, 1] .. [2, 2] label red;\nregion b3 = box [2, 1] .. [3, 2];\n\
    region c1 = box [0, 2] .. [1, 3] label yellow;\nregion c2 = box [1, 2] .. [2, 3];\nregion c3 = box [2, 2] .. [3, 3];\n\
    dynamics d { A = [[0, 0], [0, 0]]; B = [[1, 0], [0, 1]]; u_max = 10; gain = 4; }\n\
    agent x { dynamics d; start a1; hard: G !red; soft: G !yellow && F <= 3 c3; human { u_max = 8; } }\n\
    agent y { dynamics d; start c3; hard: G !red; soft: F <= 3 a1; }\n\
    operator x { script \"unused.csv\"; }\n\
    simulation { dt = 0.01; horizon = 30; human_period = 0.05; wait_step = 0.05; wait_max = 0.3; }\n";

proptest! {
    #![proptest_config(ProptestConfig { cases: 24, ..ProptestConfig::default() })]

    #[test]
    fn random_and_adversarial_humans_never_break_the_hard_part_or_collide(
        pushes in prop::collection::vec((0.0f64..8.0, -1.0f64..1.0, -1.0f64..1.0), 1..12),
        adversarial in any::<bool>(),
    ) {
        let m = mission(ARENA);
        let models = Models::new(&m);
        let mut script: Script = Vec::new();
        let mut ts: Vec<f64> = pushes.iter().map(|p| p.0).collect();
        ts.sort_by(f64::total_cmp);
        for (t, p) in ts.iter().zip(&pushes) {
            // Adversarial: full strength towards the red centre (1.5, 1.5) from wherever x starts.
            let u = if adversarial { vec![8.0, 8.0] } else { vec![8.0 * p.1, 8.0 * p.2] };
            script.push((*t, u));
        }
        let t = simulate_with(&m, &models, &[Some(script), None], &mut |_| {}).unwrap();
        audit(&m, &t);
    }
}

#[test]
fn scripts_parse_with_comments_and_reject_bad_lines() {
    let s = parse_script("# t, u1, u2\n0, 1, 0\n\n0.5, 0, -1 # turn\n", 2).unwrap();
    assert_eq!(s, vec![(0.0, vec![1.0, 0.0]), (0.5, vec![0.0, -1.0])]);
    assert!(parse_script("0, 1\n", 2).unwrap_err().contains("line 1"));
    assert!(parse_script("1, 0, 0\n0, 0, 0\n", 2)
        .unwrap_err()
        .contains("decrease"));
    assert!(parse_script("0, x, 0\n", 2).is_err());
}

#[test]
fn a_human_cannot_push_an_agent_into_a_dead_end() {
    // `trap` has no way out, so from it the task cannot be completed (it is in Q_T);
    // the human pushes towards it at full strength the whole time.
    let text = "adjacency explicit;\n\
                region s = box [0, 0] .. [1, 1];\nregion trap = box [0, 1] .. [1, 2];\nregion g = box [1, 0] .. [2, 1];\n\
                transition s -> trap : 0.5;\ntransition s <-> g : 0.5;\n\
                dynamics d { A = [[0, 0], [0, 0]]; B = [[1, 0], [0, 1]]; u_max = 2; gain = 2; }\n\
                agent x { dynamics d; start s; soft: F g; human { u_max = 2; } kappa { margin = 0.05; epsilon = 0.02; } }\n\
                operator x { script \"unused.csv\"; }\n\
                simulation { dt = 0.01; horizon = 20; human_period = 0.05; }\n";
    let m = mission(text);
    let models = Models::new(&m);
    let push: Script = vec![(0.0, vec![0.0, 2.0])];
    let t = simulate_with(&m, &models, &[Some(push)], &mut |_| {}).unwrap();
    audit(&m, &t);
    let trap = RegionId(1);
    assert!(
        t.agents[0].visited.iter().all(|v| v.0 != trap),
        "{:?}",
        t.agents[0].visited
    );
    // It still reaches the goal region (the push, never relaxed, may keep it off the centre).
    assert!(t.agents[0].visited.iter().any(|v| v.0 == RegionId(2)));
}

#[test]
fn a_huge_horizon_is_refused_before_running() {
    let text = "region s = box [0] .. [1];\ndynamics d { A = [[0]]; B = [[1]]; u_max = 1; }\n\
                agent x { dynamics d; start s; }\nsimulation { dt = 0.000001; horizon = 1000000; }\n";
    let m = mission(text);
    let models = Models::new(&m);
    assert!(matches!(
        simulate(&m, &models),
        Err(missionc_runtime::sim::SimError::TooManySteps(_))
    ));
}

#[test]
fn a_dead_end_that_only_a_late_entry_makes_is_shielded() {
    // Hard: reach g by 4.15. Entered at its earliest (about 0.8), the detour
    // d still leaves time to go back through s to g (d -> s -> g takes about
    // 3.26); entered where the human pushes it, at about 1.0, it does not. An
    // untimed Q_T (earliest arrivals) would let the human in; the timed one
    // keeps the agent out of d, and the deadline holds.
    let text = "region d = box [-1, 0] .. [0, 1];\n\
                region s = box [0, 0] .. [4, 1];\n\
                region g = box [4, 0] .. [5, 1];\n\
                dynamics p { A = [[0, 0], [0, 0]]; B = [[1, 0], [0, 1]]; u_max = 10; gain = 2; }\n\
                agent a { dynamics p; start s; hard: F[0, 4.15] g; human { u_max = 20; } }\n\
                simulation { dt = 0.01; horizon = 8; }\n";
    let m = mission(text);
    let models = Models::new(&m);
    let script = vec![
        (0.0, vec![0.0, 0.0]),
        (0.7, vec![-20.0, 0.0]),
        (1.5, vec![0.0, 0.0]),
    ];
    let t =
        missionc_runtime::sim::simulate_with(&m, &models, &[Some(script)], &mut |_| {}).unwrap();
    audit(&m, &t);
    let tr = &t.agents[0];
    let name = |r: RegionId| m.regions.name(r.0 as usize);
    let route: Vec<(_, f64)> = tr.visited.iter().map(|&(r, t)| (name(r), t)).collect();
    assert!(!route.iter().any(|v| v.0 == "d"), "{route:?}");
    let at_g = route.iter().find(|v| v.0 == "g").map(|v| v.1);
    assert!(at_g.is_some_and(|t| t <= 4.15), "{route:?}");
    assert!(tr.done);
    // The human did push, and κ (d_t measured to d once d is a dead end)
    // took its authority away near d.
    assert!(
        tr.samples
            .iter()
            .any(|s| s.u_h[0] < 0.0 && s.kappa < 0.5 && s.x[0] < 0.2),
        "{:?}",
        tr.samples
            .iter()
            .filter(|s| s.x[0] < 0.5)
            .map(|s| (s.t, s.x[0], s.kappa))
            .collect::<Vec<_>>()
    );
}

#[test]
fn an_unfinished_run_is_charged_its_pending_deadline_up_to_the_end() {
    // The goal is five regions away and the horizon too short: the deadline
    // of 0.5 passes and the run stops at 2 with the target pending, so dc is
    // the overrun up to the end (§4), not 0.
    let text = "grid g = box [0, 0] .. [6, 1] divide [6, 1];\n\
                dynamics p { A = [[0, 0], [0, 0]]; B = [[1, 0], [0, 1]]; u_max = 100; gain = 2; }\n\
                agent a { dynamics p; start g_1_1; soft: F[0, 0.5] g_6_1; }\n\
                simulation { dt = 0.01; horizon = 2; }\n";
    let m = mission(text);
    let t = simulate(&m, &Models::new(&m)).unwrap();
    let tr = &t.agents[0];
    assert!(!tr.done);
    let end = tr.samples.last().unwrap().t;
    assert!(end > 1.9, "{end}");
    // Charged from 0.5 to the end of the run (the last sample plus one dt).
    assert!(
        (tr.real.dc - (end + 0.01 - 0.5)).abs() < 1e-9,
        "{:?} at {end}",
        tr.real
    );
}

/// A 5×3 grid of unit cells; the agent starts left, the hard deadline `T`
/// is on the right-hand cell, and the human can cancel the controller.
fn deadline_mission(deadline_kappa: bool) -> M {
    mission(&format!(
        "adjacency auto;\ngrid g = box [0, 0] .. [5, 3] divide [5, 3];\nlabel goal = g_5_2;\n\
         dynamics p {{ A = [[0, 0], [0, 0]]; B = [[1, 0], [0, 1]]; u_max = 10; gain = 5; }}\n\
         agent ag {{ dynamics p; start g_1_2; hard: F[0, 4] goal; \
         kappa {{ margin = 0.05; epsilon = 0.05; {} }} human {{ u_max = 10; }} }}\n\
         simulation {{ dt = 0.01; horizon = 12; }}\n",
        if deadline_kappa {
            "deadline = 0.4;"
        } else {
            ""
        }
    ))
}

/// Humans that hold the agent, pull it back towards the start cell, or
/// push along a fixed direction from a switch time on; all within the
/// workspace's interior (leaving it is another violation).
struct Human {
    kind: usize,
    from: f64,
    dir: [f64; 2],
}

impl missionc_runtime::sim::Adversary for Human {
    fn input(&mut self, v: &missionc_runtime::sim::View<'_>) -> Vec<f64> {
        if v.t < self.from {
            return vec![0.0, 0.0];
        }
        let toward = |c: [f64; 2], k: f64| vec![k * (c[0] - v.x[0]), k * (c[1] - v.x[1])];
        match self.kind {
            // Hold: cancel the controller.
            0 => v.u_r.iter().map(|u| -u).collect(),
            // Pull back to the start cell's centre, against the controller.
            1 => {
                let pull = toward([0.5, 1.5], 20.0);
                vec![pull[0] - v.u_r[0], pull[1] - v.u_r[1]]
            }
            // A fixed direction, kept off the workspace's edge.
            _ => {
                let inner = v.x[0] > 0.2 && v.x[0] < 4.8 && v.x[1] > 0.2 && v.x[1] < 2.8;
                if inner {
                    self.dir.iter().map(|d| 10.0 * d).collect()
                } else {
                    toward([2.5, 1.5], 20.0)
                }
            }
        }
    }
}

#[test]
fn the_deadline_aware_kappa_keeps_a_hard_deadline_every_human_here_breaks_under_eq_6() {
    use missionc_runtime::sim::{simulate_against, BrokenKind};
    let (eq6, gated) = (deadline_mission(false), deadline_mission(true));
    let deadline = 4.0;
    let humans = || {
        let mut v = Vec::new();
        for from in [0.0, 0.3, 0.9, 1.7, 2.6] {
            v.push(Human {
                kind: 0,
                from,
                dir: [0.0; 2],
            });
            v.push(Human {
                kind: 1,
                from,
                dir: [0.0; 2],
            });
            for dir in [[-1.0, 0.0], [0.0, 1.0], [-0.7, -0.7], [0.3, -1.0]] {
                v.push(Human { kind: 2, from, dir });
            }
        }
        v
    };
    let (mut missed_eq6, mut runs) = (0, 0);
    let no_shield = |m: &M| {
        let mut m = m.clone();
        m.simulation.shield = false;
        m
    };
    let (eq6_alone, gated_alone) = (no_shield(&eq6), no_shield(&gated));
    let cases = [
        (&eq6, false),
        (&gated, true),
        (&eq6_alone, false),
        (&gated_alone, true),
    ];
    for (m, is_gated) in cases {
        let models = Models::new(m);
        for mut h in humans() {
            let t = simulate_against(m, &models, 0, &mut h).unwrap();
            let tr = &t.agents[0];
            let missed = tr
                .broken
                .as_ref()
                .is_some_and(|b| b.kind == BrokenKind::Deadline)
                || !tr.done_at.is_some_and(|d| d <= deadline + 1e-9);
            if is_gated {
                runs += 1;
                // The reference is the automaton: done (accepted) by the
                // deadline, whatever the human did.
                assert!(
                    !missed,
                    "kind {} from {} dir {:?}: done at {:?}, broken {:?}",
                    h.kind, h.from, h.dir, tr.done_at, tr.broken
                );
            } else {
                missed_eq6 += usize::from(missed);
            }
        }
    }
    // Under eq. 6 a hold from any time on stalls the agent for good.
    assert!(
        missed_eq6 >= 20,
        "only {missed_eq6} runs missed under eq. 6"
    );
    assert_eq!(runs, 60);
}

#[test]
fn the_shield_holds_a_step_whose_path_crosses_a_gap_between_regions() {
    // A corner with nothing above `w`: pushed up near it, a step from `w`
    // that ends in `n1` crosses the gap above `w` on the way. κ alone lets
    // it (the watch breaks the run: left every region); the shield, which
    // follows the path as the watch does, holds it.
    let text = "region w  = box [0, 0] .. [1, 1];
        region c1 = box [1, 0] .. [2, 1];
        region c2 = box [2, 0] .. [3, 1];
        region e  = box [3, 0] .. [4, 1] label office;
        region n1 = box [1, 1] .. [2, 2];
        region n2 = box [2, 1] .. [3, 2];
        dynamics drone { A = [[0, 0], [0, 0]]; B = [[1, 0], [0, 1]]; u_max = 20.0; gain = 4; }
        agent x { dynamics drone; start w; hard: F office && G !n2; human { u_max = 10; } }";
    let script = vec![(0.0, vec![0.0, 10.0]), (1.0, vec![0.0, 0.0])];
    let run = |shield: bool| {
        let mut m = mission(text);
        m.simulation.shield = shield;
        missionc_runtime::sim::simulate_with(
            &m,
            &Models::new(&m),
            &[Some(script.clone())],
            &mut |_| {},
        )
        .unwrap()
    };
    let alone = run(false);
    assert!(
        alone.agents[0].broken.is_some(),
        "κ alone should cross the gap: {:?}",
        alone.agents[0].visited
    );
    let shielded = run(true);
    let a = &shielded.agents[0];
    assert!(a.broken.is_none() && a.done, "{a:?}");
    assert!(a.events.iter().any(|e| e.kind == EventKind::Shield));
}

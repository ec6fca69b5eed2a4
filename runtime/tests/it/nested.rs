//! The runtime on nested specifications (SEMANTICS.md §12.6): an agent is
//! done when the entries it really made meet its hard part (each checked
//! here on the visited run, by the formula's meaning written out for it),
//! its real costs are the soft part's distance on that run (in closed form
//! per mission), and the shield keeps a nested hard part against a human
//! who pushes the other way.

use missionc_compiler::model::CheckedMission;
use missionc_runtime::sim::{simulate, AgentTrace, Models, Trace};

fn mission(text: &str) -> CheckedMission {
    let c = missionc_compiler::check(text);
    assert!(c.diagnostics.is_empty(), "{:?}", c.diagnostics);
    c.mission.unwrap()
}

fn example(name: &str) -> CheckedMission {
    let path = format!("{}/../examples/{name}", env!("CARGO_MANIFEST_DIR"));
    mission(&std::fs::read_to_string(path).unwrap())
}

fn run(m: &CheckedMission) -> Trace {
    simulate(m, &Models::new(m)).unwrap()
}

/// The entry times of regions whose name satisfies `is`.
fn entries(m: &CheckedMission, tr: &AgentTrace, is: &dyn Fn(&str) -> bool) -> Vec<f64> {
    tr.visited
        .iter()
        .filter(|(r, _)| is(&m.regions.get(r.0 as usize).name))
        .map(|&(_, t)| t)
        .collect()
}

/// The witness pairs `(i, j)` of `F[0, b1] (first && F[0, b2] second)` on
/// a run: `first` entered at `i ≤ b1`, then `second` at `j ≥ i`, `j − i ≤ b2`.
fn ordered(first: &[f64], second: &[f64], b1: f64, b2: f64) -> Vec<(f64, f64)> {
    first
        .iter()
        .filter(|&&i| i <= b1 + 1e-9)
        .flat_map(|&i| {
            second
                .iter()
                .filter(move |&&j| j >= i && j - i <= b2 + 1e-9)
                .map(move |&j| (i, j))
        })
        .collect()
}

#[test]
fn an_ordered_delivery_is_done_when_its_steps_are_met_and_costs_their_lateness() {
    let m = example("delivery.mission");
    let t = run(&m);
    let tr = &t.agents[0];
    let depot = entries(&m, tr, &|n| n == "depot");
    let office = entries(&m, tr, &|n| n == "office");
    // Hard: G !pit && F[0, 3] (depot && F[0, 2] office).
    assert!(entries(&m, tr, &|n| n == "pit").is_empty());
    let met = ordered(&depot, &office, 3.0, 2.0);
    assert!(tr.done && tr.broken.is_none(), "{tr:?}");
    let done = tr.done_at.unwrap();
    assert!(
        met.iter().any(|&(_, j)| j <= done + 1e-9),
        "done at {done} before the office: {:?}",
        tr.visited
    );
    // Soft: F[0, 1] (depot && F[0, 1] office): each step's lateness
    // against its own deadline, the least over the witnesses.
    let want = depot
        .iter()
        .flat_map(|&i| {
            office
                .iter()
                .filter(move |&&j| j >= i)
                .map(move |&j| (i - 1.0).max(0.0) + (j - i - 1.0).max(0.0))
        })
        .fold(f64::INFINITY, f64::min);
    assert!(want > 0.0, "the example's soft part should cost something");
    assert!((tr.real.dc - want).abs() < 1e-9, "{} vs {want}", tr.real.dc);
    assert_eq!(tr.real.dd, 0.0);
}

#[test]
fn a_response_is_done_once_no_answer_is_pending() {
    let m = example("response.mission");
    let t = run(&m);
    let tr = &t.agents[0];
    let charger = |n: &str| n == "dock" || n == "bay";
    let chargers = entries(&m, tr, &charger);
    let answered = |at: &[f64], within: f64| {
        at.iter()
            .all(|&h| chargers.iter().any(|&c| c >= h && c - h <= within + 1e-9))
    };
    // Hard: F lab && G (hall -> F[0, 2] charger) && G !pit.
    let hall = entries(&m, tr, &|n| n == "hall");
    let lab = entries(&m, tr, &|n| n == "lab");
    assert!(tr.done && tr.broken.is_none(), "{tr:?}");
    assert!(!lab.is_empty() && !hall.is_empty());
    assert!(answered(&hall, 2.0), "{:?}", tr.visited);
    assert!(entries(&m, tr, &|n| n == "pit").is_empty());
    // Done only once the last hall entry is answered.
    let last_answer = hall
        .iter()
        .map(|&h| chargers.iter().copied().find(|&c| c >= h).unwrap())
        .fold(0.0, f64::max);
    assert!(tr.done_at.unwrap() >= last_answer - 1e-9);
    // Soft: G (lab -> F[0, 0.5] charger), charged while the oldest lab
    // entry waits past 0.5 s for its charger.
    let mut dc = 0.0;
    let mut since_end = f64::NEG_INFINITY;
    for &l in &lab {
        let c = chargers.iter().copied().find(|&c| c >= l).unwrap();
        let (from, to) = ((l + 0.5).max(since_end), c);
        if to > from {
            dc += to - from;
            since_end = to;
        }
    }
    assert!(dc > 0.0);
    assert!((tr.real.dc - dc).abs() < 1e-9, "{} vs {dc}", tr.real.dc);
}

#[test]
fn a_stay_is_done_only_after_the_window_has_passed_inside() {
    let m = mission(
        "region home = box [0, 0] .. [1, 1];
         region hall = box [1, 0] .. [2, 1];
         region bay1 = box [2, 0] .. [3, 1] label bay;
         region bay2 = box [3, 0] .. [4, 1] label bay;
         dynamics drone { A = [[0, 0], [0, 0]]; B = [[1, 0], [0, 1]]; u_max = 20.0; gain = 4; }
         agent parker { dynamics drone; start home; hard: F[0, 5] (bay && G[0, 1] bay); }",
    );
    let t = run(&m);
    let tr = &t.agents[0];
    assert!(tr.done && tr.broken.is_none(), "{tr:?}");
    let done = tr.done_at.unwrap();
    // Some bay entry within 5 s after which every entry up to `done` is in
    // the bay and `done` is at least 1 s later.
    let in_bay = |i: usize| {
        m.regions
            .get(tr.visited[i].0 .0 as usize)
            .name
            .starts_with("bay")
    };
    let ok = (0..tr.visited.len()).any(|i| {
        let ti = tr.visited[i].1;
        in_bay(i)
            && ti <= 5.0
            && done - ti > 1.0
            && (i..tr.visited.len())
                .filter(|&j| tr.visited[j].1 <= ti + 1.0)
                .all(in_bay)
    });
    assert!(ok, "done at {done}: {:?}", tr.visited);
}

#[test]
fn a_run_cut_short_by_the_horizon_is_not_done() {
    // The ordered task cannot finish before the horizon: not done, with a
    // reason, and its costs charged up to the end.
    let text = std::fs::read_to_string(format!(
        "{}/../examples/delivery.mission",
        env!("CARGO_MANIFEST_DIR")
    ))
    .unwrap()
    .replace(
        "agent courier",
        "simulation { horizon = 1.0; }\nagent courier",
    );
    let m = mission(&text);
    let t = run(&m);
    let tr = &t.agents[0];
    assert!(!tr.done && tr.why.is_some(), "{tr:?}");
    // The office is not reached by 1.0: the soft deadline (depot by 1)
    // may be met, the inner one pending; dc counts what is late by 1.0.
    assert!(entries(&m, tr, &|n| n == "office").is_empty());
}

/// A row `w c1 c2 e` (`e` the office) under a row `n0 … n3`, the hard part
/// a response to entering `n2` within `within` seconds, and a human who
/// pushes right and up for 1.5 s.
fn pushed(within: f64) -> (CheckedMission, Trace) {
    let m = mission(&format!(
        "region w  = box [0, 0] .. [1, 1];
         region c1 = box [1, 0] .. [2, 1];
         region c2 = box [2, 0] .. [3, 1];
         region e  = box [3, 0] .. [4, 1] label office;
         region n0 = box [0, 1] .. [1, 2];
         region n1 = box [1, 1] .. [2, 2];
         region n2 = box [2, 1] .. [3, 2];
         region n3 = box [3, 1] .. [4, 2];
         dynamics drone {{ A = [[0, 0], [0, 0]]; B = [[1, 0], [0, 1]]; u_max = 20.0; gain = 4; }}
         agent x {{ dynamics drone; start w; hard: F office && G (n2 -> F[0, {within}] office);
                   human {{ u_max = 10; }} }}"
    ));
    let script = vec![(0.0, vec![10.0, 10.0]), (1.5, vec![0.0, 0.0])];
    let t =
        missionc_runtime::sim::simulate_with(&m, &Models::new(&m), &[Some(script)], &mut |_| {})
            .unwrap();
    (m, t)
}

#[test]
fn the_shield_keeps_a_nested_hard_part_against_the_human() {
    // Loose: the human takes the agent through n2, and the office answers
    // every entry in time.
    let (m, t) = pushed(3.0);
    let tr = &t.agents[0];
    let n2 = entries(&m, tr, &|n| n == "n2");
    let office = entries(&m, tr, &|n| n == "e");
    assert!(!n2.is_empty(), "the push should reach n2: {:?}", tr.visited);
    assert!(n2
        .iter()
        .all(|&h| office.iter().any(|&o| o >= h && o - h <= 3.0 + 1e-9)));
    assert!(tr.done && tr.broken.is_none(), "{tr:?}");
    // Tight: no office is 0.2 s from n2, so entering it would break the
    // hard part: the same push never takes the agent there.
    let (m, t) = pushed(0.2);
    let tr = &t.agents[0];
    assert!(
        entries(&m, tr, &|n| n == "n2").is_empty(),
        "{:?}",
        tr.visited
    );
    assert!(tr.done && tr.broken.is_none(), "{tr:?}");
}

#[test]
fn h_is_learned_from_a_human_on_a_nested_soft_part() {
    // The prior (h = 0.2) avoids the yellow mud and is late; a human who
    // cares for deadlines (true h = 1) takes the agent through it: the
    // runtime learns h = 1 on the nested soft part and re-plans.
    let m = mission(
        "region home   = box [0, 0] .. [1, 1];
         region depot  = box [1, 0] .. [2, 1];
         region mud    = box [2, 0] .. [3, 1] label yellow;
         region office = box [3, 0] .. [4, 1];
         region n1     = box [1, 1] .. [2, 2];
         region n2     = box [2, 1] .. [3, 2];
         region n3     = box [3, 1] .. [4, 2];
         dynamics drone { A = [[0, 0], [0, 0]]; B = [[1, 0], [0, 1]]; u_max = 20.0; gain = 4; }
         agent courier {
           dynamics drone; start home;
           hard: F[0, 6] (depot && F[0, 4] office);
           soft: F[0, 1] (depot && F[0, 0.8] office) && G !yellow;
           preference { h = 0.2; }
           human { u_max = 10; }
         }
         operator courier { true_h = 1; }",
    );
    let t = run(&m);
    let tr = &t.agents[0];
    assert!(tr.done && tr.broken.is_none(), "{tr:?}");
    assert!(!tr
        .initial_regions
        .iter()
        .any(|r| m.regions.get(r.0 as usize).name == "mud"));
    let mud = entries(&m, tr, &|n| n == "mud");
    assert_eq!(mud.len(), 1, "{:?}", tr.visited);
    assert_eq!(tr.h, 1.0);
    // Costs in closed form: dd the time in the mud (until the next
    // entry), dc the lateness of the depot (by 1) and of the office (by
    // 0.8 after the depot), the least over the depot entries.
    let i = tr.visited.iter().position(|v| v.1 == mud[0]).unwrap();
    let dd = tr.visited[i + 1].1 - mud[0];
    let depot = entries(&m, tr, &|n| n == "depot");
    let office = entries(&m, tr, &|n| n == "office");
    let dc = depot
        .iter()
        .flat_map(|&d| {
            office
                .iter()
                .filter(move |&&o| o >= d)
                .map(move |&o| (d - 1.0).max(0.0) + (o - d - 0.8).max(0.0))
        })
        .fold(f64::INFINITY, f64::min);
    assert!((tr.real.dd - dd).abs() < 1e-9, "{} vs {dd}", tr.real.dd);
    assert!((tr.real.dc - dc).abs() < 1e-9, "{} vs {dc}", tr.real.dc);
}

#[test]
fn a_patrol_runs_its_cycle_until_the_horizon_and_keeps_each_period() {
    let m = example("patrol.mission");
    let t = run(&m);
    let tr = &t.agents[0];
    assert!(tr.broken.is_none(), "{tr:?}");
    let periods: Vec<(f64, bool)> = tr
        .events
        .iter()
        .filter_map(|e| match e.kind {
            missionc_runtime::sim::EventKind::Period { kept, .. } => Some((e.t, kept)),
            _ => None,
        })
        .collect();
    assert!(
        periods.len() >= 2 && periods.iter().all(|p| p.1),
        "{periods:?}"
    );
    // Done at the first period kept, and the run went on to the horizon.
    assert!(tr.done && tr.done_at == Some(periods[0].0), "{tr:?}");
    let horizon = m.simulation.horizon;
    assert!(t.end >= horizon - 1e-9, "ended at {}", t.end);
    // G F[0, 4] charger && G F[0, 4] lab on every entry the run can judge.
    let charger = entries(&m, tr, &|n| n == "dock");
    let lab = entries(&m, tr, &|n| n == "lab");
    for &(_, at) in tr.visited.iter().filter(|v| v.1 <= t.end - 4.0) {
        for (name, xs) in [("dock", &charger), ("lab", &lab)] {
            assert!(
                xs.iter().any(|&x| x >= at && x - at <= 4.0 + 1e-9),
                "no {name} within 4 s of {at}: {:?}",
                tr.visited
            );
        }
    }
    // Soft G !wet: dd is the time in the hall, up to the end of the run.
    let mut dd = 0.0;
    for (i, &(r, at)) in tr.visited.iter().enumerate() {
        if m.regions.get(r.0 as usize).name == "hall" {
            dd += tr.visited.get(i + 1).map_or(t.end, |v| v.1) - at;
        }
    }
    assert!(
        dd > 0.0 && (tr.real.dd - dd).abs() < 1e-9,
        "{} vs {dd}",
        tr.real.dd
    );
}

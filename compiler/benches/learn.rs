//! Benchmark: the exact learner against the grid learner (δ = 0.01), in
//! searches and wall time, on the case study and on a 100×100 grid with
//! four deadlines (issue 5). Run with `cargo bench -p missionc-compiler --bench learn`.

use missionc_compiler::learn::{follow, learn, Learner, Line};
use missionc_compiler::model::{CheckedMission, RegionId};
use missionc_compiler::plan::{Product, Search};
use missionc_compiler::tahd::Tahd;
use missionc_compiler::wts::Wts;
use std::time::Instant;

fn grid_mission() -> String {
    let n = 100;
    let mut s = format!("grid g = box [0, 0] .. [1, 1] divide [{n}, {n}];\n");
    let cell = |i: usize, j: usize| format!("g_{}_{}", i + 1, j + 1);
    // Yellow bands that the short routes cross.
    let yellow: Vec<String> = (0..n)
        .flat_map(|i| [(i, 30), (i, 31), (60, i)])
        .map(|(i, j)| cell(i, j))
        .collect();
    s.push_str(&format!("label yellow = {};\n", yellow.join(", ")));
    for (k, (i, j)) in [(90, 10), (10, 90), (90, 90), (50, 50)].iter().enumerate() {
        s.push_str(&format!("label t{k} = {};\n", cell(*i, *j)));
    }
    s.push_str(
        "dynamics p { A = [[0, 0], [0, 0]]; B = [[1, 0], [0, 1]]; u_max = 100; gain = 50; }\n",
    );
    s.push_str(&format!(
        "agent a {{ dynamics p; start {}; soft: G !yellow && F <= 2 t0 && F <= 4 t1 && F <= 6 t2 && F <= 8 t3; preference {{ h = 0.5; step = 0.01; }} }}\n",
        cell(0, 0)
    ));
    s
}

fn bench(
    name: &str,
    m: &CheckedMission,
    steer: impl Fn(&Product<'_>, RegionId) -> Option<RegionId>,
) {
    let a = &m.agents[0];
    let (wts, _) = Wts::build(m, &m.dynamics[a.dynamics]);
    let tahd = Tahd::build(m, a);
    let product = Product::new(m, a, &wts, &tahd);
    let Some(start) = product.initial() else {
        return;
    };
    let Ok(suggested) = product.plan(&start, a.preference.h, Search::Exact) else {
        println!("{name}: no plan");
        return;
    };
    let Some(next) = suggested.steps.get(1).map(|s| s.state.region) else {
        return;
    };
    let Some(off) = steer(&product, next) else {
        println!("{name}: nowhere to steer");
        return;
    };
    let Ok((from, _)) = follow(&product, &[a.start, off]) else {
        return;
    };
    let earlier = [Line {
        dc: suggested.dc,
        dd: suggested.dd,
    }];
    for learner in [Learner::Exact, Learner::Grid] {
        let t = Instant::now();
        let Ok(l) = learn(&product, &from, &earlier, learner) else {
            println!("{name}: no plan after steering");
            return;
        };
        let ms = t.elapsed().as_secs_f64() * 1e3;
        println!(
            "{name:>12} {:>6}: h = {:.4}, {:>4} searches, {} envelope segments (2k+1 = {}), {:9.1} ms",
            learner.as_str(),
            l.h,
            l.searches,
            l.envelope.len(),
            2 * l.envelope.len() + 1,
            ms
        );
    }
}

fn checked(text: &str) -> Option<CheckedMission> {
    let c = missionc_compiler::check_with(text, missionc_compiler::Options { feasibility: false });
    if c.mission.is_none() {
        println!("rejected: {:?}", c.diagnostics.first());
    }
    c.mission
}

fn main() {
    let cs = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../examples/case_study.mission"
    ));
    if let Some(m) = cs.ok().and_then(|t| checked(&t)) {
        // §VIII: into the yellow r5 instead of r3.
        let r5 = m
            .regions
            .iter()
            .position(|r| r.name == "r5")
            .map(|i| RegionId(i as u32));
        bench("case study", &m, |_, _| r5);
    }
    if let Some(m) = checked(&grid_mission()) {
        // One step off: any other neighbour of the start than the planned one.
        bench("100x100 grid", &m, |p, planned| {
            p.wts
                .outgoing(p.agent.start)
                .map(|t| t.to)
                .find(|&r| r != planned)
        });
    }
}

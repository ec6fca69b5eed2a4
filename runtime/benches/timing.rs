//! Benchmark of the timing model (docs/timing.md): real over estimated
//! duration of every transition of an agent's initial plan, run alone
//! without humans, on the case study and on 20 × 20 grids (the paper's
//! `A = [[1, 1], [0, 2]]` and `A = 0`). Prints the distribution; the bound
//! is sound when the maximum is at most 1. Run with
//! `cargo bench -p missionc-runtime --bench timing`.

use missionc_compiler::model::CheckedMission;
use missionc_runtime::sim::{simulate, Models};

fn ratios(m: &CheckedMission) -> (Vec<f64>, usize) {
    let mut out = Vec::new();
    let mut first = 0;
    for a in &m.agents {
        let alone = CheckedMission {
            agents: vec![a.clone()],
            operators: Vec::new(),
            ..m.clone()
        };
        let Ok(trace) = simulate(&alone, &Models::new(&alone)) else {
            println!("  {}: cannot simulate", a.name);
            continue;
        };
        let tr = &trace.agents[0];
        let route: Vec<_> = tr.visited.iter().map(|v| v.0).collect();
        if route != tr.initial_regions {
            println!("  {}: the run left its plan", a.name);
            continue;
        }
        for j in 1..route.len() {
            let est = tr.initial_times[j] - tr.initial_times[j - 1];
            let real = tr.visited[j].1 - tr.visited[j - 1].1;
            if j == 1 {
                first += 1;
            }
            out.push(real / est);
        }
    }
    (out, first)
}

fn report(name: &str, text: &str) {
    let c = missionc_compiler::check(text);
    let Some(m) = c.mission else {
        println!("{name}: rejected: {:?}", c.diagnostics.first());
        return;
    };
    let (mut r, first) = ratios(&m);
    if r.is_empty() {
        println!("{name}: no transitions");
        return;
    }
    r.sort_by(f64::total_cmp);
    let q = |p: f64| r[((r.len() - 1) as f64 * p).round() as usize];
    println!(
        "{name:>22}: {} transitions ({first} first steps, timed from the start): real/estimate min {:.3} p10 {:.3} median {:.3} p90 {:.3} max {:.3}",
        r.len(),
        q(0.0),
        q(0.1),
        q(0.5),
        q(0.9),
        q(1.0)
    );
}

fn grid(a: &str) -> String {
    let n = 20;
    let mut text = format!("grid g = box [0, 0] .. [1, 1] divide [{n}, {n}];\n");
    // A wall with two gaps, so plans turn.
    let wall: Vec<String> = (1..=n)
        .filter(|&j| j != 4 && j != 16)
        .map(|j| format!("g_11_{j}"))
        .collect();
    text += &format!("label red = {};\n", wall.join(", "));
    text += &format!(
        "label goal = g_20_20;\nlabel mid = g_16_5;\n\
         dynamics p {{ A = {a}; B = [[1, 0], [0, 1]]; u_max = 200; gain = 40; }}\n\
         agent x {{ dynamics p; start g_1_1; hard: G !red; soft: F <= 1.5 mid && F goal; }}\n\
         agent y {{ dynamics p; start g_1_20; hard: G !red; soft: F goal; }}\n\
         simulation {{ dt = 0.001; horizon = 10; }}\n"
    );
    text
}

fn main() {
    let case = include_str!("../../examples/case_study.mission");
    report("case study", case);
    report("20x20, A = [[1,1],[0,2]]", &grid("[[1, 1], [0, 2]]"));
    report("20x20, A = 0", &grid("[[0, 0], [0, 0]]"));
}

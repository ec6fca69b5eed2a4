//! Benchmark: simulation speed (issue 6): the case study end to end, and
//! simulated seconds per wall second for 20 agents on a 50×50 grid. Run with
//! `cargo bench -p missionc-runtime --bench sim`.

use missionc_runtime::sim::{simulate, Models};
use std::time::Instant;

fn run(name: &str, text: &str) {
    let t0 = Instant::now();
    let c = missionc_compiler::check(text);
    let Some(m) = c.mission else {
        println!("{name}: rejected: {:?}", c.diagnostics.first());
        return;
    };
    let checked = t0.elapsed().as_secs_f64();
    let models = Models::new(&m);
    let t1 = Instant::now();
    let Ok(trace) = simulate(&m, &models) else {
        println!("{name}: cannot simulate");
        return;
    };
    let wall = t1.elapsed().as_secs_f64();
    let simulated = trace
        .agents
        .iter()
        .flat_map(|a| a.samples.last().map(|s| s.t))
        .fold(0.0, f64::max);
    let done = trace.agents.iter().filter(|a| a.done).count();
    println!(
        "{name:>14}: check {:.1} ms, simulate {:.1} ms for {:.2} s simulated ({:.1} simulated s / wall s), {}/{} agents done",
        checked * 1e3,
        wall * 1e3,
        simulated,
        simulated / wall,
        done,
        trace.agents.len()
    );
}

fn grid(agents: usize, side: usize) -> String {
    let mut s = format!("grid g = box [0, 0] .. [1, 1] divide [{side}, {side}];\n");
    s.push_str(
        "dynamics p { A = [[0, 0], [0, 0]]; B = [[1, 0], [0, 1]]; u_max = 20; gain = 40; }\n",
    );
    for i in 0..agents {
        // Starts along the bottom row, targets along the top row in reverse order: crossing routes.
        let (sx, tx) = (1 + i * side / agents, side - i * side / agents);
        s.push_str(&format!(
            "agent a{i} {{ dynamics p; start g_{sx}_1; soft: F <= 2 g_{tx}_{side}; }}\n"
        ));
    }
    s.push_str("simulation { dt = 0.001; horizon = 12; wait_step = 0.01; wait_max = 0.05; }\n");
    s
}

fn main() {
    let cs = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../examples/case_study.mission"
    ));
    if let Ok(text) = cs {
        run("case study", &text);
    }
    run("20 on 50x50", &grid(20, 50));
}

//! Benchmark: simulation speed: the case study end to end, eight agents
//! swapping ends in a corridor system, and simulated seconds per wall
//! second for 20 agents on a 50×50 grid. Run with `cargo bench -p
//! missionc-runtime --bench sim`.

use missionc_runtime::sim::{simulate, EventKind, Models};
use std::time::Instant;

#[path = "../tests/it/support/mod.rs"]
mod support;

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
    let count = |f: &dyn Fn(&EventKind) -> bool| {
        trace
            .agents
            .iter()
            .flat_map(|a| &a.events)
            .filter(|e| f(&e.kind))
            .count()
    };
    let temporary = count(&|k| matches!(k, EventKind::TemporaryTask { .. }));
    let groups = count(&|k| matches!(k, EventKind::GroupPlan { .. }));
    println!(
        "{name:>16}: check {:.1} ms, simulate {:.1} ms for {:.2} s simulated ({:.1} simulated s / wall s), {}/{} agents done (by {:.2} s), {temporary} temporary tasks, {groups} agent-group plans",
        checked * 1e3,
        wall * 1e3,
        simulated,
        simulated / wall,
        done,
        trace.agents.len(),
        trace.end
    );
}

fn main() {
    let cs = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../examples/case_study.mission"
    ));
    if let Ok(text) = cs {
        run("case study", &text);
    }
    let corridors = support::swap(&support::CORRIDOR_SYSTEM, &[4, 5, 6, 7, 0, 1, 2, 3], 120.0);
    run("8 in corridors", &corridors.text());
    let one = support::swap(
        &["##.#.#.#.##", "ABCD...EFGH"],
        &[7, 6, 5, 4, 3, 2, 1, 0],
        200.0,
    );
    run("8 in 1 corridor", &one.text());
    run(
        "20 on 50x50",
        &support::crossing_grid(
            20,
            50,
            "dt = 0.001; horizon = 12; wait_step = 0.01; wait_max = 0.05;",
        ),
    );
}

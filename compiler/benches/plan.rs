//! Benchmark: planning on a 200×200 grid with explicit 4-neighbour
//! transitions, `G !red` hard, `G !yellow` soft and three soft deadlines
//! (issue 4's speed targets). Prints the pipeline's times, the paper and
//! exact searches with product states per second, a plain petgraph Dijkstra
//! over the materialised product graph (build excluded) as the floor, and
//! peak memory. Run with `cargo bench -p missionc-compiler --bench plan`.

use missionc_compiler::plan::{Product, Search};
use missionc_compiler::tahd::Tahd;
use missionc_compiler::wts::Wts;
use std::time::Instant;

const SIDE: usize = 200;

#[path = "common/grid.rs"]
mod grid;
use grid::{cell, explicit_grid};

fn mission() -> String {
    let mut s = String::with_capacity(8 << 20);
    explicit_grid(&mut s, SIDE, 0.01);
    // A red wall at i = 100 with a gap near the top; a yellow block near the gap.
    let red: Vec<String> = (0..SIDE - 20).map(|j| cell(100, j)).collect();
    s.push_str(&format!("label red = {};\n", red.join(", ")));
    let yellow: Vec<String> = (90..110)
        .flat_map(|i| (170..185).map(move |j| (i, j)))
        .filter(|&(i, _)| i != 100)
        .map(|(i, j)| cell(i, j))
        .collect();
    s.push_str(&format!("label yellow = {};\n", yellow.join(", ")));
    s.push_str(&format!(
        "label t1 = {};\nlabel t2 = {};\nlabel t3 = {};\n",
        cell(150, 20),
        cell(199, 199),
        cell(20, 150)
    ));
    s.push_str("dynamics p { A = [[0, 0], [0, 0]]; B = [[1, 0], [0, 1]]; u_max = 1; }\n");
    s.push_str(&format!(
        "agent a {{ dynamics p; start {}; hard: G !red; soft: G !yellow && F <= 2 t1 && F <= 4 t2 && F <= 6 t3; }}\n",
        cell(0, 0)
    ));
    s
}

fn peak_rss_mib() -> f64 {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("VmHWM:"))
                .map(|l| l.to_string())
        })
        .and_then(|l| {
            l.split_whitespace()
                .nth(1)
                .and_then(|k| k.parse::<f64>().ok())
        })
        .map_or(f64::NAN, |kb| kb / 1024.0)
}

fn main() {
    let text = mission();
    println!(
        "mission: {SIDE}×{SIDE} grid, {:.1} MiB",
        text.len() as f64 / (1 << 20) as f64
    );
    // To time the whole `missionc plan` process on the same instance, write
    // it out: MISSIONC_BENCH_OUT=/tmp/grid.mission cargo bench … --bench plan
    if let Some(path) = std::env::var_os("MISSIONC_BENCH_OUT") {
        if let Err(e) = std::fs::write(&path, &text) {
            println!("cannot write {}: {e}", path.to_string_lossy());
        }
    }
    let t = Instant::now();
    let c = missionc_compiler::check(&text);
    let check_s = t.elapsed().as_secs_f64();
    let Some(m) = c.mission else {
        println!("rejected: {:?}", c.diagnostics.first());
        return;
    };
    println!(
        "parse + check (incl. WTS and the feasibility search): {:.1} ms",
        check_s * 1e3
    );
    let agent = &m.agents[0];
    let t = Instant::now();
    let (wts, _) = Wts::build(&m, &m.dynamics[0]);
    let tahd = Tahd::build(&m, agent);
    let product = Product::new(&m, agent, &wts, &tahd);
    let build_s = t.elapsed().as_secs_f64();
    println!(
        "WTS + TAhd: {:.1} ms ({} transitions, {} locations)",
        build_s * 1e3,
        wts.len(),
        tahd.len()
    );
    let Some(start) = product.initial() else {
        println!("the start violates the hard part");
        return;
    };
    let h = agent.preference.h;
    for search in [Search::Paper, Search::Exact] {
        let t = Instant::now();
        let Ok(p) = product.plan(&start, h, search) else {
            println!("{}: no plan", search.as_str());
            return;
        };
        let s = t.elapsed().as_secs_f64();
        println!(
            "{:>5} search: {:8.1} ms, dh {:.4}, {} steps, {} product states ({:.2} M states/s), {} labels",
            search.as_str(),
            s * 1e3,
            p.dh,
            p.steps.len(),
            p.stats.product_states,
            p.stats.product_states as f64 / s / 1e6,
            p.stats.labels_created
        );
        if search == Search::Paper {
            println!(
                "whole `plan --search paper` pipeline (check + build + search): {:.1} ms",
                (check_s + build_s + s) * 1e3
            );
        }
    }
    let t = Instant::now();
    let Some(g) = product.materialise(start, h) else {
        println!("product too large to materialise");
        return;
    };
    println!(
        "materialised product: {} states, {} edges in {:.1} ms",
        g.graph.node_count(),
        g.graph.edge_count(),
        t.elapsed().as_secs_f64() * 1e3
    );
    let t = Instant::now();
    let dist = petgraph::algo::dijkstra(&g.graph, g.start, None, |e| e.weight().1);
    let floor = t.elapsed().as_secs_f64();
    println!(
        "petgraph dijkstra floor (build excluded): {:.1} ms over {} states",
        floor * 1e3,
        dist.len()
    );
    println!("peak memory: {:.0} MiB", peak_rss_mib());
}

//! Benchmark: the exact search on nested specifications (SEMANTICS.md §12)
//! on 50×50 and 200×200 grids (explicit 4-neighbour transitions of 0.01 s,
//! a red wall with a gap), against the flat specification of the same
//! targets in the same run. Each row: depth, obligations, time, product
//! states, labels, dh. Run with `cargo bench -p missionc-compiler --bench
//! nested`.

use missionc_compiler::plan::{Product, Search};
use missionc_compiler::tahd::Tahd;
use missionc_compiler::wts::Wts;
use std::time::Instant;

#[path = "common/grid.rs"]
mod grid;
use grid::{cell, explicit_grid};

fn mission(side: usize, hard: &str, soft: &str) -> String {
    let mut s = String::with_capacity(side * side * 64);
    explicit_grid(&mut s, side, 0.01);
    let mid = side / 2;
    let red: Vec<String> = (0..side - side / 10).map(|j| cell(mid, j)).collect();
    s.push_str(&format!("label red = {};\n", red.join(", ")));
    // Targets: t1 and t2 on the start's side of the wall, t3 and t4 past it.
    let at = |fi: f64, fj: f64| {
        cell(
            ((side as f64 * fi) as usize).min(side - 1),
            ((side as f64 * fj) as usize).min(side - 1),
        )
    };
    s.push_str(&format!(
        "label t1 = {};\nlabel t2 = {};\nlabel t3 = {};\nlabel t4 = {};\n",
        at(0.3, 0.2),
        at(0.1, 0.8),
        at(0.8, 0.95),
        at(0.9, 0.3)
    ));
    s.push_str("dynamics p { A = [[0, 0], [0, 0]]; B = [[1, 0], [0, 1]]; u_max = 1; }\n");
    s.push_str(&format!(
        "agent a {{ dynamics p; start {}; hard: {hard}; soft: {soft}; }}\n",
        cell(0, 0)
    ));
    s
}

/// `(name, depth, obligations, hard, soft)`; times are in units of the
/// grid's side crossed once (`side × 0.01` s).
fn specs(x: f64) -> Vec<(&'static str, usize, usize, String, String)> {
    let t = |k: f64| format!("{}", (k * x * 1000.0).round() / 1000.0);
    vec![
        ("flat (baseline)", 1, 4, "G !red".into(),
         format!("F <= {} t1 && F <= {} t2 && F <= {} t3 && F <= {} t4", t(0.6), t(1.5), t(3.0), t(4.0))),
        ("ordered, depth 2", 2, 3, "G !red".into(),
         format!("F[0, {}] (t1 && F[0, {}] t2) && F t3", t(0.6), t(1.0))),
        ("ordered, depth 3", 3, 4, "G !red".into(),
         format!("F[0, {}] (t1 && F[0, {}] (t2 && F[0, {}] t3))", t(0.6), t(1.0), t(1.5))),
        ("ordered, depth 4", 4, 5, "G !red".into(),
         format!("F[0, {}] (t1 && F[0, {}] (t2 && F[0, {}] (t3 && F[0, {}] t4)))", t(0.6), t(1.0), t(1.5), t(1.0))),
        ("response + tasks", 2, 4, "G !red && F t3".into(),
         format!("G (t1 -> F[0, {}] t2) && F t1", t(0.8))),
        ("stay + order, depth 3", 3, 6, "G !red".into(),
         format!("F[0, {}] (t1 && G[0, 0.02] !red && F[0, {}] (t2 && F[0, {}] t4)) && G (t3 -> F[0, {}] t4)", t(0.6), t(1.0), t(3.0), t(1.0))),
    ]
}

fn main() {
    let sides: Vec<usize> = std::env::var("MISSIONC_NESTED_SIDES")
        .ok()
        .map(|v| v.split(',').filter_map(|x| x.parse().ok()).collect())
        .unwrap_or_else(|| vec![50, 200]);
    for side in sides {
        println!("{side}×{side} grid, exact search, h = 0.5");
        println!(
            "  {:<24} {:>5} {:>5} {:>10} {:>10} {:>10} {:>9}",
            "spec", "depth", "oblig", "ms", "states", "labels", "dh"
        );
        let mut base = None;
        for (name, depth, n, hard, soft) in specs(side as f64 * 0.01) {
            let text = mission(side, &hard, &soft);
            let c = missionc_compiler::check_with(
                &text,
                missionc_compiler::Options { feasibility: false },
            );
            let Some(m) = c.mission else {
                println!(
                    "  {name}: rejected: {:?}",
                    c.diagnostics.first().map(|d| &d.message)
                );
                continue;
            };
            let agent = &m.agents[0];
            let (wts, _) = Wts::build(&m, &m.dynamics[0]);
            let tahd = Tahd::build(&m, agent);
            let product = Product::new(&m, agent, &wts, &tahd);
            let Some(start) = product.initial() else {
                println!("  {name}: the start breaks the hard part");
                continue;
            };
            let t = Instant::now();
            match product.plan(&start, 0.5, Search::Exact) {
                Ok(p) => {
                    let ms = t.elapsed().as_secs_f64() * 1e3;
                    let ratio =
                        base.map_or(String::new(), |b: f64| format!("  {:.2}× flat", ms / b));
                    base.get_or_insert(ms);
                    println!(
                        "  {name:<24} {depth:>5} {n:>5} {ms:>10.1} {:>10} {:>10} {:>9.4}{ratio}",
                        p.stats.product_states, p.stats.labels_created, p.dh
                    );
                }
                Err((why, stats)) => println!(
                    "  {name:<24} no plan ({why:?}) after {} labels",
                    stats.labels_created
                ),
            }
        }
    }
}

//! Benchmark: TAhd construction for 2 to 12 soft deadlines plus `G`
//! constraints (issue 3's speed target: linear in locations × subformulas).
//!
//! Each mission has a hard `G !red`, soft `G !wet`, `G !dust` and `n` soft
//! deadlines `F <= i t_i` on distinct regions. Run with
//! `cargo bench -p missionc-compiler --bench tahd`.

use missionc_compiler::tahd::Tahd;
use std::time::Instant;

fn mission(n: usize) -> String {
    let mut s = String::from(
        "dynamics p { A = [[0]]; B = [[1]]; u_max = 1; }\nregion s = box [0] .. [1];\n",
    );
    s.push_str("region red = box [-1] .. [0];\nregion wet = box [-2] .. [-1];\nregion dust = box [-3] .. [-2];\n");
    let mut soft = vec!["G !wet".to_string(), "G !dust".to_string()];
    for i in 0..n {
        s.push_str(&format!("region t{i} = box [{}] .. [{}];\n", i + 1, i + 2));
        soft.push(format!("F <= {} t{i}", (i + 1) as f64 * 0.5));
    }
    s.push_str(&format!(
        "agent a {{ dynamics p; start s; hard: G !red; soft: {}; }}\n",
        soft.join(" && ")
    ));
    s
}

fn main() {
    println!(
        "{:>9} {:>12} {:>12} {:>14} {:>18}",
        "deadlines", "locations", "build ms", "ns/location", "ns/(loc·subf)"
    );
    for n in 2..=12 {
        let text = mission(n);
        let c = missionc_compiler::check(&text);
        let Some(m) = c.mission else {
            println!("{n}: rejected: {:?}", c.diagnostics.first());
            continue;
        };
        let agent = &m.agents[0];
        let reps = if n <= 8 { 5 } else { 1 };
        let mut best = f64::INFINITY;
        let mut locs = 0;
        let mut width = 0;
        for _ in 0..reps {
            let t0 = Instant::now();
            let t = Tahd::build(&m, agent);
            best = best.min(t0.elapsed().as_secs_f64());
            locs = t.len();
            width = t.width();
        }
        println!(
            "{:>9} {:>12} {:>12.2} {:>14.0} {:>18.1}",
            n,
            locs,
            best * 1e3,
            best * 1e9 / locs as f64,
            best * 1e9 / (locs * width) as f64
        );
    }
}

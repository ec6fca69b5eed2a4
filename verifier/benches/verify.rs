//! Benchmark: z3 time per check and for all checks of the case study (both
//! agents; target under 2 s), how one κ-safety check grows with the
//! number of forbidden regions within reach, and whole grids (every
//! transition a human can push an agent onto; target: 30×30 with 4 agents
//! and 50×50 with 1 within 60 s), with and without shared proofs of
//! translated steps (the baseline, in the same run, on the smaller grids).
//! Run with `cargo bench -p missionc-verifier --bench verify`.

use missionc_verifier::solver::{Recorder, Z3};
use missionc_verifier::{verify, Kind, Options, Status};
use std::time::Instant;

fn load(text: &str) -> missionc_compiler::CheckedMission {
    let c = missionc_compiler::check(text);
    match c.mission {
        Some(m) => m,
        None => {
            eprintln!("{:?}", c.diagnostics);
            std::process::exit(1)
        }
    }
}

/// Four lane cells along a row of `n` thin red strips (0.001 above the
/// lane, so that the transition system has only the lane's transitions).
fn strips(n: usize) -> String {
    let mut s = String::from("mission strips;\n");
    for i in 0..4 {
        s.push_str(&format!("region p{i} = box [{i}, 0] .. [{}, 1];\n", i + 1));
    }
    let w = 4.0 / n as f64;
    let names: Vec<String> = (0..n).map(|j| format!("s{j}")).collect();
    for (j, name) in names.iter().enumerate() {
        s.push_str(&format!(
            "region {name} = box [{}, 1.001] .. [{}, 2];\n",
            j as f64 * w,
            (j + 1) as f64 * w
        ));
    }
    s.push_str(&format!(
        "label red = {};\nlabel goal = p3;\n",
        names.join(", ")
    ));
    s.push_str("dynamics d { A = [[0, 0], [0, 0]]; B = [[1, 0], [0, 1]]; u_max = 1; gain = 2; }\n");
    s.push_str("agent a { dynamics d; start p0; hard: G !red; soft: F <= 10 goal; kappa { margin = 0.1; epsilon = 0.05; } human { u_max = 0.5; } }\n");
    s.push_str("simulation { dt = 0.05; }\n");
    s
}

/// An `n`×`n` grid of unit cells with a red wall across 90 % of its middle
/// column and `agents` agents (at most 4) that must visit two corners.
fn grid(n: usize, agents: usize) -> String {
    let cell = |i: usize, j: usize| format!("g_{}_{}", i + 1, j + 1);
    let wall: Vec<String> = (0..n - n / 10).map(|j| cell(n / 2, j)).collect();
    let mut s = format!(
        "adjacency auto;\ngrid g = box [0, 0] .. [{n}, {n}] divide [{n}, {n}];\nlabel red = {};\nlabel t1 = {};\nlabel t2 = {};\n",
        wall.join(", "),
        cell(n - 1, n - 1),
        cell(0, n - 1)
    );
    s.push_str(
        "dynamics p { A = [[0, 0], [0, 0]]; B = [[1, 0], [0, 1]]; u_max = 10; gain = 5; }\n",
    );
    let starts = [cell(0, 0), cell(n - 1, 0), cell(1, 1), cell(n - 2, 1)];
    for (k, start) in starts.iter().take(agents).enumerate() {
        s.push_str(&format!(
            "agent a{k} {{ dynamics p; start {start}; hard: G !red; soft: F t1 && F t2; kappa {{ margin = 0.2; epsilon = 0.1; }} human {{ u_max = 2; }} }}\n"
        ));
    }
    s.push_str("simulation { dt = 0.01; horizon = 200; }\n");
    s
}

/// `verify` of a grid: seconds, checks, proved, shared proofs.
fn grid_run(n: usize, agents: usize, shared: bool) -> (f64, usize, usize, usize) {
    let m = load(&grid(n, agents));
    let t0 = Instant::now();
    let reports = verify(
        &m,
        &Options {
            no_shared_proofs: !shared,
            no_search: true,
            ..Options::default()
        },
        &Z3::default(),
    );
    let secs = t0.elapsed().as_secs_f64();
    let checks: Vec<_> = reports.iter().flat_map(|r| &r.checks).collect();
    let proved = checks.iter().filter(|c| c.status == Status::Proved).count();
    let shared_proofs = reports.iter().map(|r| r.shared_proofs).sum();
    (secs, checks.len(), proved, shared_proofs)
}

fn grids() {
    println!("\nwhole grids, every transition a human can push the agents onto (the checks; the search, 30 s in all by default, is off):");
    println!(
        "  {:>7} {:>6} {:>7} {:>7} {:>8} {:>9} {:>12} {:>9}",
        "grid", "agents", "checks", "proved", "shared", "s", "no-share s", "ratio"
    );
    for (n, agents, baseline) in [
        (10, 1, true),
        (15, 1, true),
        (15, 4, true),
        (30, 4, false),
        (50, 1, false),
    ] {
        let (secs, checks, proved, shared) = grid_run(n, agents, true);
        let base = baseline.then(|| grid_run(n, agents, false).0);
        println!(
            "  {:>7} {:>6} {:>7} {:>7} {:>8} {:>9.2} {:>12} {:>9}",
            format!("{n}x{n}"),
            agents,
            checks,
            proved,
            shared,
            secs,
            base.map_or("-".to_string(), |b| format!("{b:.2}")),
            base.map_or("-".to_string(), |b| format!("{:.1}x", b / secs))
        );
    }
}

fn main() {
    if std::env::args().any(|a| a == "grids") {
        grids();
        return;
    }
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../examples/case_study.mission"
    ))
    .unwrap_or_default();
    let m = load(&text);
    let z3 = Z3::default();
    // Warm up z3 once (its first context is slower).
    let _ = verify(&load(&strips(4)), &Options::default(), &z3);
    println!("case study, both agents, plan transitions (dt = simulation dt):");
    for all in [false, true] {
        let t0 = Instant::now();
        let reports = verify(
            &m,
            &Options {
                all,
                ..Options::default()
            },
            &z3,
        );
        let total = t0.elapsed();
        let checks: Vec<_> = reports.iter().flat_map(|r| &r.checks).collect();
        let proved = checks.iter().filter(|c| c.status == Status::Proved).count();
        for kind in [Kind::KappaSafety, Kind::Corridor, Kind::PlanCertificate] {
            let ms: Vec<u64> = checks
                .iter()
                .filter(|c| c.kind == kind)
                .map(|c| c.millis)
                .collect();
            if ms.is_empty() {
                continue;
            }
            println!(
                "  {:<5} {:<17} {:>4} checks  mean {:>6.1} ms  max {:>4} ms",
                if all { "--all" } else { "plan" },
                kind.as_str(),
                ms.len(),
                ms.iter().sum::<u64>() as f64 / ms.len() as f64,
                ms.iter().max().unwrap_or(&0)
            );
        }
        println!(
            "  {:<5} total: {} checks ({} proved) in {:.3} s (including the WTS, TAhd and plan)",
            if all { "--all" } else { "plan" },
            checks.len(),
            proved,
            total.as_secs_f64()
        );
    }
    println!("\none κ-safety check against n red strips along a lane (dt = 0.05):");
    println!(
        "  {:>6} {:>10} {:>12} {:>12}",
        "strips", "in reach", "kappa ms", "all ms"
    );
    for n in [4, 16, 64, 256, 1024, 4096] {
        let m = load(&strips(n));
        let rec = Recorder::new(Some(Z3::default()));
        let t0 = Instant::now();
        let reports = verify(&m, &Options::default(), &rec);
        let total = t0.elapsed();
        let first = reports[0]
            .checks
            .iter()
            .find(|c| c.kind == Kind::KappaSafety);
        let problems = rec.take();
        let in_reach = problems.first().map_or(0, |p| {
            let s = p.to_smtlib();
            s.lines()
                .skip_while(|l| !l.contains("next is in the forbidden set"))
                .nth(1)
                .map_or(0, |l| l.matches("(and").count())
        });
        println!(
            "  {:>6} {:>10} {:>12} {:>12.1}   {}",
            n,
            in_reach,
            first.map_or(0, |c| c.millis),
            total.as_secs_f64() * 1e3,
            first.map_or("-", |c| c.status.as_str())
        );
    }
    grids();
}

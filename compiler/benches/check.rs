//! Benchmark: parse + check time of large generated missions (issue 2's speed target:
//! linear growth, under 1 s for a 250×250 grid in a release build).
//!
//! Each mission writes its grid out as explicit `region` items (so the parser
//! does the work, not the `grid` expander) plus 1,000 `label` declarations
//! and two agents. Then the load of occupancy maps (`map` items) of
//! 1000×1000 to 2000×2000 pixels, a cell each: the language stage (read,
//! cells, labels, overlaps) and the whole check beside it. Run with
//! `cargo bench -p missionc-compiler --bench check`.

use std::time::Instant;

#[path = "common/occupancy.rs"]
mod occupancy;
#[path = "common/partition.rs"]
mod partition;
use partition::mission;

fn main() {
    println!(
        "{:>8} {:>10} {:>12} {:>14} {:>12}",
        "regions", "MiB", "total ms", "ns per region", "diagnostics"
    );
    for side in [100usize, 200, 250] {
        let text = mission(side, 1_000);
        // best of 3
        let mut best = f64::INFINITY;
        let mut diags = 0;
        for _ in 0..3 {
            let t = Instant::now();
            let c = missionc_compiler::check(&text);
            best = best.min(t.elapsed().as_secs_f64());
            diags = c.diagnostics.len();
            assert!(c.mission.is_some(), "{:?}", c.diagnostics.first());
        }
        let n = side * side;
        // The WTS alone (automatic facet adjacency, durations from the dynamics).
        let m = missionc_compiler::check(&text).mission;
        let wts_ms = m.map_or(f64::NAN, |m| {
            let t = Instant::now();
            let _ = missionc_compiler::wts::Wts::build(&m, &m.dynamics[0]);
            t.elapsed().as_secs_f64() * 1e3
        });
        println!(
            "{:>8} {:>10.1} {:>12.1} {:>14.0} {:>12} {:>10.1}",
            n,
            text.len() as f64 / (1024.0 * 1024.0),
            best * 1e3,
            best * 1e9 / n as f64,
            diags,
            wts_ms
        );
    }
    println!();
    println!(
        "{:>10} {:>12} {:>12} {:>12}",
        "map", "cells", "load ms", "check ms"
    );
    for n in [1000usize, 2000] {
        let (text, pgm, yaml) = occupancy::occupancy_mission(n, "map");
        let files = move |rel: &str| match rel {
            "map.pgm" => Ok(pgm.clone()),
            "map.yaml" => Ok(yaml.clone().into_bytes()),
            other => Err(missionc_compiler::FileError::Unreadable(format!(
                "no file {other}"
            ))),
        };
        let files: missionc_compiler::check::Files<'_> = &files;
        let mut load = f64::INFINITY;
        for _ in 0..3 {
            let t = Instant::now();
            let c = missionc_compiler::check::check_parsed_files(
                &text,
                missionc_grammar::parse(&text),
                Some(files),
            );
            load = load.min(t.elapsed().as_secs_f64());
            assert!(c.mission.is_some(), "{:?}", c.diagnostics.first());
        }
        let t = Instant::now();
        let c = missionc_compiler::check::check_cached_files(
            &text,
            missionc_compiler::Options::default(),
            &mut missionc_compiler::ModelCache::one_shot(),
            Some(files),
        );
        let whole = t.elapsed().as_secs_f64();
        assert!(c.mission.is_some(), "{:?}", c.diagnostics.first());
        println!(
            "{:>10} {:>12} {:>12.0} {:>12.0}",
            format!("{n}×{n}"),
            n * n,
            load * 1e3,
            whole * 1e3
        );
    }
}

//! The whole `missionc plan` process at the scale of real maps: grids of
//! 50×50 to 1000×1000 cells (2000×2000 with `MISSIONC_SCALE_MAX=2000`) with
//! `adjacency auto`, a red wall and three deadlines, both searches, with
//! time and peak memory (through `/usr/bin/time` when it is there), and at
//! 200×200 the networkx peer of `benches/peer/peer.py` in the same run when
//! Python and networkx are installed; then many tight deadlines, and the
//! check of 1000×1000 and 2000×2000 occupancy maps; then 5,000 agents of
//! one dynamics simulated and checked, and 30,000 checked. With
//! `MISSIONC_BASELINE=/path/to/missionc` every row is also run with that
//! binary (an older build) for a ratio in the same run. Run with
//! `cargo bench --bench scale`.

#[path = "../compiler/benches/common/occupancy.rs"]
mod occupancy;

use std::process::Command;
use std::time::Instant;

/// The mission of an `n`×`n` grid: unit cells, the red wall on column n/2
/// (rows 0 .. 0.9 n), three targets with deadlines that grow with `n`.
fn mission(n: usize) -> String {
    let cell = |i: usize, j: usize| format!("g_{}_{}", i + 1, j + 1);
    let wall: Vec<String> = (0..n - n / 10).map(|j| cell(n / 2, j)).collect();
    let t = n as f64 / 100.0;
    format!(
        "adjacency auto;
grid g = box [0, 0] .. [{n}, {n}] divide [{n}, {n}];
label red = {};
label t1 = {};
label t2 = {};
label t3 = {};
dynamics p {{ A = [[0, 0], [0, 0]]; B = [[1, 0], [0, 1]]; u_max = 1000; gain = 300; }}
agent a {{ dynamics p; start {}; hard: G !red; soft: F <= {} t1 && F <= {} t2 && F <= {} t3; }}
simulation {{ dt = 0.001; horizon = 100; }}
",
        wall.join(", "),
        cell(3 * n / 4, n / 10),
        cell(n - 1, n - 1),
        cell(n / 10, 3 * n / 4),
        cell(0, 0),
        2.0 * t,
        4.0 * t,
        6.0 * t
    )
}

/// `n` agents of one dynamics on a grid of about `2n` cells, each with
/// `G !red` and `F` its own start (so done at once): what the run and the
/// check cost per agent when the agents share one transition system.
fn many(n: usize) -> String {
    let side = ((2.0 * n as f64).sqrt() as usize) + 1;
    let mut s = format!(
        "grid g = box [0, 0] .. [{side}, {side}] divide [{side}, {side}];
dynamics p {{ A = [[0, 0], [0, 0]]; B = [[1, 0], [0, 1]]; u_max = 10; gain = 30; }}
label red = g_2_{side};
simulation {{ dt = 0.01; horizon = 1; }}
"
    );
    for i in 0..n {
        let r = 2 * i + (2 * i / side) % 2;
        let c = format!("g_{}_{}", r % side + 1, r / side + 1);
        s.push_str(&format!(
            "agent a{i} {{ dynamics p; start {c}; hard: G !red; soft: F {c}; }}\n"
        ));
    }
    s
}

/// A grid of `n`×`n` unit cells with the red wall of [`mission`] and `k`
/// targets at cells drawn by a fixed LCG, their deadlines tight (target
/// `i` by `0.3 (i + 1) n / 100`): the many-deadline instances of the
/// issue on scale, where one label per state is not enough.
fn deadlines(n: usize, k: usize) -> String {
    let cell = |i: usize, j: usize| format!("g_{}_{}", i + 1, j + 1);
    let wall: Vec<String> = (0..n - n / 10).map(|j| cell(n / 2, j)).collect();
    let mut state: u64 = 0x9e37_79b9_7f4a_7c15 ^ (n * 31 + k) as u64;
    let mut next = move || {
        state = state
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        (state >> 33) as usize
    };
    let mut targets = Vec::new();
    while targets.len() < k {
        let (i, j) = (next() % n, next() % n);
        if i != n / 2 && (i, j) != (0, 0) {
            targets.push(cell(i, j));
        }
    }
    let labels: String = targets
        .iter()
        .enumerate()
        .map(|(i, c)| format!("label t{} = {c};\n", i + 1))
        .collect();
    let soft: Vec<String> = (0..k)
        .map(|i| {
            format!(
                "F <= {} t{}",
                0.3 * (i + 1) as f64 * n as f64 / 100.0,
                i + 1
            )
        })
        .collect();
    format!(
        "adjacency auto;
grid g = box [0, 0] .. [{n}, {n}] divide [{n}, {n}];
label red = {};
{labels}dynamics p {{ A = [[0, 0], [0, 0]]; B = [[1, 0], [0, 1]]; u_max = 1000; gain = 300; }}
agent a {{ dynamics p; start {}; hard: G !red; soft: {}; }}
simulation {{ dt = 0.001; horizon = 100; }}
",
        wall.join(", "),
        cell(0, 0),
        soft.join(" && ")
    )
}

/// The map mission of `occupancy.rs` for an `n`×`n` map, written with
/// its image and YAML into `dir`.
fn map_files(dir: &std::path::Path, n: usize) -> std::io::Result<std::path::PathBuf> {
    let stem = format!("map{n}");
    let (text, pgm, yaml) = occupancy::occupancy_mission(n, &stem);
    std::fs::write(dir.join(format!("{stem}.pgm")), pgm)?;
    std::fs::write(dir.join(format!("{stem}.yaml")), yaml)?;
    let file = dir.join(format!("{stem}.mission"));
    std::fs::write(&file, text)?;
    Ok(file)
}

/// The baseline binary to compare with in the same run, if given
/// (`MISSIONC_BASELINE=/path/to/missionc`, e.g. a build of an older commit).
fn baseline() -> Option<String> {
    std::env::var("MISSIONC_BASELINE")
        .ok()
        .filter(|p| std::path::Path::new(p).is_file())
}

struct Run {
    seconds: f64,
    peak_mib: Option<f64>,
    states: Option<u64>,
    ok: bool,
}

/// Runs a command, under `/usr/bin/time -f %M` when available.
fn run(program: &str, args: &[&str]) -> Run {
    let timed = std::path::Path::new("/usr/bin/time").exists();
    let mut cmd = if timed {
        let mut c = Command::new("/usr/bin/time");
        c.args(["-f", "peak-kb %M", program]);
        c
    } else {
        Command::new(program)
    };
    cmd.args(args);
    let t0 = Instant::now();
    let out = cmd.output();
    let seconds = t0.elapsed().as_secs_f64();
    let Ok(out) = out else {
        return Run {
            seconds,
            peak_mib: None,
            states: None,
            ok: false,
        };
    };
    let (stdout, stderr) = (
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr),
    );
    let peak_mib = stderr
        .lines()
        .find_map(|l| l.strip_prefix("peak-kb "))
        .and_then(|k| k.trim().parse::<f64>().ok())
        .map(|k| k / 1024.0);
    let states = stdout
        .lines()
        .find_map(|l| l.trim().split_once(" product states"))
        .and_then(|(n, _)| n.trim().parse().ok());
    Run {
        seconds,
        peak_mib,
        states,
        ok: out.status.success(),
    }
}

/// Writes `text` to `file` and plans it with the paper search, then the
/// exact one; `None` (with the reason printed) when it cannot be written.
fn both(bin: &str, file: &std::path::Path, text: &str) -> Option<(Run, Run)> {
    if let Err(e) = std::fs::write(file, text) {
        println!("cannot write {}: {e}", file.display());
        return None;
    }
    Some(plan_both(bin, file))
}

/// Plans `file` with the paper search, then the exact one.
fn plan_both(bin: &str, file: &std::path::Path) -> (Run, Run) {
    let f = file.to_string_lossy().to_string();
    let paper = run(bin, &["plan", "--search", "paper", &f]);
    let exact = run(bin, &["plan", "--search", "exact", &f]);
    (paper, exact)
}

/// The line under a row for the same file planned by the baseline binary,
/// if one is given: its times as ratios to this binary's `(paper, exact)`.
fn baseline_line(file: &std::path::Path, (paper, exact): (&Run, &Run)) {
    if let Some((bp, be)) = baseline().map(|b| plan_both(&b, file)) {
        println!(
            "{:>10} baseline: paper {} s ({:.2}× this), exact {} s ({:.2}× this), exact {} MiB",
            "",
            secs(&bp),
            bp.seconds / paper.seconds,
            secs(&be),
            be.seconds / exact.seconds,
            mib(&be)
        );
    }
}

/// The line under a row for `args` run by the baseline binary, if one is
/// given: its time as a ratio to this binary's run `r`, and its memory.
fn baseline_run(args: &[&str], r: &Run) {
    if let Some(b) = baseline() {
        let o = run(&b, args);
        println!(
            "{:>10} baseline: {} s ({:.2}× this), {} MiB",
            "",
            secs(&o),
            o.seconds / r.seconds,
            mib(&o)
        );
    }
}

/// A run's peak memory in MiB, `-` when unknown.
fn mib(r: &Run) -> String {
    r.peak_mib.map_or("-".to_string(), |m| format!("{m:.0}"))
}

/// A run's seconds, in parentheses when it failed.
fn secs(r: &Run) -> String {
    if r.ok {
        format!("{:.2}", r.seconds)
    } else {
        format!("({:.2})", r.seconds)
    }
}

fn main() {
    let bin = env!("CARGO_BIN_EXE_missionc");
    let max: usize = std::env::var("MISSIONC_SCALE_MAX")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(1000);
    let dir = std::env::temp_dir().join(format!("missionc-scale-{}", std::process::id()));
    if let Err(e) = std::fs::create_dir_all(&dir) {
        println!("cannot create {}: {e}", dir.display());
        return;
    }
    println!(
        "{:>10} {:>10} {:>12} {:>10} {:>10} {:>10} {:>10}",
        "grid", "regions", "states", "paper s", "paper MiB", "exact s", "exact MiB"
    );
    for n in [50usize, 100, 200, 500, 1000, 2000]
        .into_iter()
        .filter(|&n| n <= max)
    {
        let file = dir.join(format!("grid{n}.mission"));
        let Some((paper, exact)) = both(bin, &file, &mission(n)) else {
            return;
        };
        println!(
            "{:>10} {:>10} {:>12} {:>10} {:>10} {:>10} {:>10}",
            format!("{n}×{n}"),
            n * n,
            paper.states.map_or("-".to_string(), |s| s.to_string()),
            secs(&paper),
            mib(&paper),
            secs(&exact),
            mib(&exact)
        );
        baseline_line(&file, (&paper, &exact));
        if n == 200 {
            let peer = concat!(env!("CARGO_MANIFEST_DIR"), "/benches/peer/peer.py");
            let p = run("python3", &[peer, "200", "0.01"]);
            if p.ok {
                println!(
                    "{:>10} networkx peer (whole process): {:.2} s, {} MiB; paper search {:.1}× faster",
                    "",
                    p.seconds,
                    mib(&p),
                    p.seconds / paper.seconds
                );
            } else {
                println!(
                    "{:>10} networkx peer skipped (python3 with networkx not found)",
                    ""
                );
            }
        }
    }
    println!("(a time in parentheses: the command failed, e.g. M0524 past its memory)");
    println!();
    println!(
        "{:>10} {:>10} {:>12} {:>10} {:>10} {:>10}",
        "grid", "deadlines", "states", "paper s", "exact s", "exact/paper"
    );
    for (n, k) in [(200usize, 3usize), (100, 6), (30, 12)] {
        let file = dir.join(format!("deadlines{n}_{k}.mission"));
        let Some((paper, exact)) = both(bin, &file, &deadlines(n, k)) else {
            return;
        };
        println!(
            "{:>10} {:>10} {:>12} {:>10} {:>10} {:>10.2}",
            format!("{n}×{n}"),
            k,
            exact.states.map_or("-".to_string(), |s| s.to_string()),
            secs(&paper),
            secs(&exact),
            exact.seconds / paper.seconds
        );
        baseline_line(&file, (&paper, &exact));
    }
    println!();
    println!(
        "{:>10} {:>12} {:>10} {:>10}",
        "map", "cells", "check s", "check MiB"
    );
    for n in [1000usize, 2000] {
        let file = match map_files(&dir, n) {
            Ok(f) => f,
            Err(e) => {
                println!("cannot write the map: {e}");
                return;
            }
        };
        let f = file.to_string_lossy().to_string();
        let r = run(bin, &["check", &f]);
        println!(
            "{:>10} {:>12} {:>10} {:>10}",
            format!("{n}×{n}"),
            n * n,
            secs(&r),
            mib(&r)
        );
        baseline_run(&["check", &f], &r);
    }
    println!();
    println!(
        "{:>10} {:>10} {:>10} {:>10}",
        "agents", "command", "s", "MiB"
    );
    for (n, command) in [
        (5_000usize, "simulate"),
        (5_000, "check"),
        (30_000, "check"),
    ] {
        let file = dir.join(format!("many{n}.mission"));
        if let Err(e) = std::fs::write(&file, many(n)) {
            println!("cannot write {}: {e}", file.display());
            return;
        }
        let f = file.to_string_lossy().to_string();
        let r = run(bin, &[command, &f]);
        println!("{:>10} {:>10} {:>10} {:>10}", n, command, secs(&r), mib(&r));
        baseline_run(&[command, &f], &r);
    }
    let _ = std::fs::remove_dir_all(&dir);
}

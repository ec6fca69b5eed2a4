//! Crowds on MovingAI-format maps (docs/coordination.md "Crowds"): the
//! whole `missionc import movingai` + `missionc simulate` pipeline on a
//! random 32×32 map at 10 % obstacles, an empty 8×8 and 32×32, and a 64×64
//! warehouse (100, 200 and 400 agents), printing per instance how many agents finished, the sum of
//! region moves against the sum of individual shortest paths (the bound no
//! schedule beats), the finish time against the longest task's length
//! alone (0.15 s a cell), wall time and peak memory. The instances are
//! made by `benches/movingai/gen.rs` (fixed seeds); your own benchmark
//! files run with `MISSIONC_MOVINGAI=MAP:SCEN:N[,N…]`; and with
//! `MISSIONC_BASELINE=/path/to/missionc` every instance is also run by that
//! binary for ratios in the same run. Run with `cargo bench --bench crowd`.

#[path = "movingai/gen.rs"]
mod gen;

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

/// Seconds one cell takes in an imported mission (`missionc import`'s
/// `cart` dynamics).
const CELL_SECONDS: f64 = 0.15;

struct Outcome {
    done: usize,
    moves: usize,
    finish: f64,
    seconds: f64,
    peak_mib: Option<f64>,
}

fn simulate(bin: &str, mission: &Path) -> Option<Outcome> {
    let timed = Path::new("/usr/bin/time").exists();
    let mut cmd = if timed {
        let mut c = Command::new("/usr/bin/time");
        c.args(["-f", "peak-kb %M", bin]);
        c
    } else {
        Command::new(bin)
    };
    cmd.arg("simulate").arg(mission);
    let t0 = Instant::now();
    let out = cmd.output().ok()?;
    let seconds = t0.elapsed().as_secs_f64();
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    let (mut done, mut moves, mut finish) = (0, 0, 0.0f64);
    for l in stdout.lines() {
        let l = l.trim();
        if let Some(v) = l.strip_prefix("visited:") {
            moves += v.split_whitespace().count().saturating_sub(1);
        }
        if let Some(t) = l.strip_suffix("task done") {
            if let Ok(t) = t.trim().parse::<f64>() {
                done += 1;
                finish = finish.max(t);
            }
        }
    }
    let peak_mib = stderr
        .lines()
        .find_map(|l| l.strip_prefix("peak-kb "))
        .and_then(|k| k.trim().parse::<f64>().ok())
        .map(|k| k / 1024.0);
    Some(Outcome {
        done,
        moves,
        finish,
        seconds,
        peak_mib,
    })
}

/// Imports `map`/`scen` with `n` agents into `dir`; the mission's path.
fn import(bin: &str, map: &Path, scen: &Path, n: usize, dir: &Path) -> Option<PathBuf> {
    let stem = map.file_stem()?.to_string_lossy().to_string();
    let out = dir.join(format!("{stem}-{n}.mission"));
    let status = Command::new(bin)
        .args(["import", "movingai"])
        .arg(map)
        .arg(scen)
        .args(["--agents", &n.to_string(), "-o"])
        .arg(&out)
        .status()
        .ok()?;
    status.success().then_some(out)
}

/// The sum and the largest of the first `n` tasks' optimal lengths.
fn optimal(scen: &Path, n: usize) -> (f64, f64) {
    let text = std::fs::read_to_string(scen).unwrap_or_default();
    let lens: Vec<f64> = text
        .lines()
        .skip(1)
        .take(n)
        .filter_map(|l| l.split('\t').nth(8)?.trim().parse().ok())
        .collect();
    (lens.iter().sum(), lens.iter().copied().fold(0.0, f64::max))
}

fn row(label: &str, n: usize, o: &Outcome, (sum, longest): (f64, f64)) {
    println!(
        "{label:>22} {n:>6} {:>6} {:>8} {:>7.3} {:>8.2} {:>7.2} {:>8.2} {:>8}",
        o.done,
        o.moves,
        o.moves as f64 / sum.max(1.0),
        o.finish,
        o.finish / (longest * CELL_SECONDS).max(CELL_SECONDS),
        o.seconds,
        o.peak_mib.map_or("-".into(), |m| format!("{m:.0}"))
    );
}

fn main() {
    let bin = env!("CARGO_BIN_EXE_missionc");
    let baseline = std::env::var("MISSIONC_BASELINE")
        .ok()
        .filter(|p| Path::new(p).is_file());
    let dir = std::env::temp_dir().join(format!("missionc-crowd-{}", std::process::id()));
    if let Err(e) = std::fs::create_dir_all(&dir) {
        println!("cannot create {}: {e}", dir.display());
        return;
    }
    let mut instances: Vec<(PathBuf, PathBuf, Vec<usize>)> = Vec::new();
    let made: [(&str, gen::Map, &[usize]); 4] = [
        (
            "random-32-32-10",
            gen::Map::random(32, 32, 10, 1),
            &[10, 25, 50, 100, 200],
        ),
        ("empty-8-8", gen::Map::empty(8, 8), &[16, 32, 40, 48, 56]),
        ("empty-32-32", gen::Map::empty(32, 32), &[100, 200]),
        (
            "warehouse-64-64",
            gen::Map::warehouse(64, 64, 8, 3),
            &[100, 200, 400],
        ),
    ];
    for (name, map, ns) in made {
        let most = *ns.iter().max().unwrap_or(&0);
        let (scen, _, _) = map.scenario(name, most, 7);
        let (mp, sp) = (
            dir.join(format!("{name}.map")),
            dir.join(format!("{name}.scen")),
        );
        if std::fs::write(&mp, map.text()).is_err() || std::fs::write(&sp, scen).is_err() {
            println!("cannot write into {}", dir.display());
            return;
        }
        instances.push((mp, sp, ns.to_vec()));
    }
    if let Ok(spec) = std::env::var("MISSIONC_MOVINGAI") {
        let parts: Vec<&str> = spec.split(':').collect();
        if let [map, scen, ns] = parts[..] {
            let ns = ns.split(',').filter_map(|n| n.parse().ok()).collect();
            instances.push((map.into(), scen.into(), ns));
        } else {
            println!("MISSIONC_MOVINGAI is MAP:SCEN:N[,N…]");
        }
    }
    println!(
        "{:>22} {:>6} {:>6} {:>8} {:>7} {:>8} {:>7} {:>8} {:>8}",
        "map", "agents", "done", "moves", "×SIC", "finish s", "×alone", "wall s", "MiB"
    );
    for (map, scen, ns) in instances {
        let name = map
            .file_stem()
            .map(|s| s.to_string_lossy().to_string())
            .unwrap_or_default();
        for n in ns {
            let Some(mission) = import(bin, &map, &scen, n, &dir) else {
                println!("{name:>22} {n:>6}: import failed");
                continue;
            };
            let opt = optimal(&scen, n);
            let Some(o) = simulate(bin, &mission) else {
                println!("{name:>22} {n:>6}: cannot run {bin}");
                continue;
            };
            row(&name, n, &o, opt);
            if let Some(b) = &baseline {
                if let Some(ob) = simulate(b, &mission) {
                    row("  baseline", n, &ob, opt);
                    println!(
                        "{:>22} wall {:.2}× this, moves {:.3}× this",
                        "",
                        ob.seconds / o.seconds.max(1e-9),
                        ob.moves as f64 / (o.moves as f64).max(1.0)
                    );
                }
            }
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
}

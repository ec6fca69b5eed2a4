//! The distributed run under load: 20 agent processes (`missionc launch`)
//! on a 50×50 grid on this machine, against the embedded `missionc
//! simulate` of the same mission in the same run: wall time, CPU (user and
//! system, all processes), peak memory per agent process, messages per
//! second per agent, and whether the summaries agree. Run with
//! `cargo bench --bench launch` (`MISSIONC_LOAD_AGENTS` and
//! `MISSIONC_LOAD_SIDE` change the size; `MISSIONC_LOAD_BASELINE`, the path
//! of another `missionc` binary, runs its launch too, in the same run).

use std::collections::HashMap;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

#[path = "../runtime/tests/it/support/mod.rs"]
mod support;

/// The simulation bench's crossing grid, at `dt = 0.01`.
fn mission(agents: usize, side: usize) -> String {
    support::crossing_grid(
        agents,
        side,
        "dt = 0.01; horizon = 12; wait_step = 0.02; wait_max = 0.1;",
    )
}

/// User + system CPU seconds of the finished children of this process.
fn children_cpu() -> f64 {
    let text = std::fs::read_to_string("/proc/self/stat").unwrap_or_default();
    // Fields after the command's closing parenthesis: cutime is the 14th,
    // cstime the 15th of them (16 and 17 of the line).
    let rest = text.rsplit(')').next().unwrap_or("");
    let f: Vec<&str> = rest.split_whitespace().collect();
    let tick = 100.0; // USER_HZ on Linux
    let get = |i: usize| f.get(i).and_then(|v| v.parse::<f64>().ok()).unwrap_or(0.0);
    (get(13) + get(14)) / tick
}

/// Peak resident memory (VmHWM, KiB) of the live children of `parent`.
fn peaks(parent: u32, seen: &mut HashMap<u32, u64>) {
    let Ok(dir) = std::fs::read_dir("/proc") else {
        return;
    };
    for e in dir.flatten() {
        let Ok(pid) = e.file_name().to_string_lossy().parse::<u32>() else {
            continue;
        };
        let status = std::fs::read_to_string(format!("/proc/{pid}/status")).unwrap_or_default();
        let field = |name: &str| {
            status
                .lines()
                .find(|l| l.starts_with(name))
                .and_then(|l| l.split_whitespace().nth(1))
                .and_then(|v| v.parse::<u64>().ok())
        };
        if field("PPid:") == Some(parent as u64) {
            if let Some(kib) = field("VmHWM:") {
                let e = seen.entry(pid).or_insert(0);
                *e = (*e).max(kib);
            }
        }
    }
}

fn main() {
    let env = |k: &str, d: usize| {
        std::env::var(k)
            .ok()
            .and_then(|v| v.parse().ok())
            .unwrap_or(d)
    };
    let (agents, side) = (
        env("MISSIONC_LOAD_AGENTS", 20),
        env("MISSIONC_LOAD_SIDE", 50),
    );
    let exe = env!("CARGO_BIN_EXE_missionc");
    let baseline = std::env::var("MISSIONC_LOAD_BASELINE").ok();
    let dir = std::env::temp_dir().join(format!("missionc-load-{}", std::process::id()));
    let _ = std::fs::create_dir_all(&dir);
    let file = dir.join("load.mission");
    if std::fs::write(&file, mission(agents, side)).is_err() {
        eprintln!("cannot write {}", file.display());
        return;
    }
    println!("{agents} agents on a {side}x{side} grid, dt 0.01 ({exe})");
    let cpu0 = children_cpu();
    let t0 = Instant::now();
    let sim = Command::new(exe).arg("simulate").arg(&file).output();
    let (sim_secs, sim_cpu) = (t0.elapsed().as_secs_f64(), children_cpu() - cpu0);
    let Ok(sim) = sim else {
        eprintln!("cannot run {exe}");
        return;
    };
    let same = |out: &[u8]| if out == sim.stdout { "yes" } else { "NO" };
    let sim_secs = sim_secs.max(1e-9);
    for (name, exe) in
        std::iter::once(("this build", exe.to_string())).chain(baseline.map(|b| ("baseline", b)))
    {
        println!("  {name}: {exe}");
        if let Some((out, err)) = launch(&exe, &file, agents, sim_secs, sim_cpu) {
            println!("  summary equal to simulate's: {}", same(&out));
            if out != sim.stdout {
                // What the agents said, but the figures.
                for l in err.lines().filter(|l| !l.starts_with("agent a")).take(12) {
                    println!("    {l}");
                }
            }
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// Runs `exe launch --stats file` and prints its figures against
/// `simulate`'s; its standard output.
fn launch(
    exe: &str,
    file: &std::path::Path,
    agents: usize,
    sim_secs: f64,
    sim_cpu: f64,
) -> Option<(Vec<u8>, String)> {
    let cpu1 = children_cpu();
    let t1 = Instant::now();
    let Ok(mut child) = Command::new(exe)
        .args(["launch", "--stats"])
        .arg(file)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
    else {
        eprintln!("cannot run {exe} launch");
        return None;
    };
    let pid = child.id();
    let mut seen = HashMap::new();
    while matches!(child.try_wait(), Ok(None)) {
        peaks(pid, &mut seen);
        std::thread::sleep(Duration::from_millis(100));
    }
    let out = child.wait_with_output();
    let (secs, cpu) = (t1.elapsed().as_secs_f64(), children_cpu() - cpu1);
    let Ok(out) = out else {
        return None;
    };
    let stats = String::from_utf8_lossy(&out.stderr);
    let rates: Vec<f64> = stats
        .lines()
        .filter_map(|l| l.strip_suffix(" messages/s"))
        .filter_map(|l| l.rsplit(' ').next()?.parse().ok())
        .collect();
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len().max(1) as f64;
    let mib: Vec<f64> = seen.values().map(|&k| k as f64 / 1024.0).collect();
    let max_mib = mib.iter().copied().fold(0.0, f64::max);
    println!("  simulate (one process)   {sim_secs:8.2} s wall {sim_cpu:8.2} s CPU");
    println!(
        "  launch ({agents} processes)   {secs:8.2} s wall {cpu:8.2} s CPU ({:.2} s per agent, {:.0}% of a core each)",
        cpu / agents as f64,
        100.0 * cpu / agents as f64 / secs.max(1e-9)
    );
    println!(
        "  ratio launch/simulate     {:8.1}x wall {:8.1}x CPU",
        secs / sim_secs.max(1e-9),
        cpu / sim_cpu.max(1e-9)
    );
    println!(
        "  per agent: {:.0} messages/s (sent + received), peak memory {:.1} MiB mean, {:.1} MiB max ({} processes sampled)",
        mean(&rates),
        mean(&mib),
        max_mib,
        mib.len()
    );
    Some((out.stdout, stats.into_owned()))
}

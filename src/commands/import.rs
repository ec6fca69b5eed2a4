//! `missionc import movingai MAP SCEN --agents N`: a MovingAI benchmark map
//! and scenario as a `.mission` (docs/LANGUAGE.md "Importing benchmark
//! maps"), so a lab runs its own multi-agent path-finding benchmarks.

use crate::ctx::{Ctx, Exit, Stop};
use crate::input::read_bounded;
use crate::shared::*;
use crate::EXIT_INPUT;
use missionc_compiler::movingai::{self, FormatError};
use missionc_diagnostics::limits::{MAX_FILE_BYTES, MAX_SIM_STEPS};
use std::path::{Path, PathBuf};

/// The flags of `missionc import` (its `--help`; the subcommand's own line
/// is the doc comment of `Command::Import`).
#[derive(clap::Args, Debug)]
pub struct ImportArgs {
    #[command(subcommand)]
    pub format: ImportFormat,
}

/// The formats `import` reads.
#[derive(clap::Subcommand, Debug)]
pub enum ImportFormat {
    /// A MovingAI grid map (`.map`) and scenario (`.scen`): one unit cell
    /// per map cell, obstacles labelled `wall`, one agent per task with
    /// `hard: G !wall` and `soft: F goal_K`.
    Movingai(MovingaiArgs),
}

#[derive(clap::Args, Debug)]
pub struct MovingaiArgs {
    /// The map file (`type octile`, `height`, `width`, `map`, rows).
    pub map: PathBuf,
    /// The scenario file (`version 1`, then one task a line).
    pub scen: PathBuf,
    /// How many tasks, from the first (default: every task).
    #[arg(long, value_name = "N")]
    pub agents: Option<usize>,
    /// The simulation's horizon in seconds (default: long enough for the
    /// longest task 16 times over, at least 20 s).
    #[arg(long, value_name = "SECONDS")]
    pub horizon: Option<f64>,
    /// Write the mission here instead of standard output (whole, never
    /// over an input).
    #[arg(long, short = 'o', value_name = "FILE")]
    pub output: Option<PathBuf>,
}

/// Runs the subcommand.
pub(crate) fn command(cx: &Ctx, a: ImportArgs) -> Exit {
    match a.format {
        ImportFormat::Movingai(a) => movingai_command(cx, a),
    }
}

/// Seconds a move of one cell takes in an imported mission (its `cart`
/// dynamics, as `plan` times it on a 32×32 map: 0.15 s per cell).
const MOVE_SECONDS: f64 = 0.15;

fn movingai_command(cx: &Ctx, a: MovingaiArgs) -> Exit {
    if let Some(h) = a.horizon {
        if !(h.is_finite() && h > 0.0 && h <= missionc_diagnostics::limits::MAX_DURATION) {
            return Err(usage_error(
                cx,
                &format!(
                    "--horizon must be a positive number of seconds of at most {}",
                    missionc_diagnostics::limits::MAX_DURATION
                ),
            ));
        }
    }
    for input in [&a.map, &a.scen] {
        if let Some(stop) = output_over_input(cx, input, &a.output) {
            return Err(stop);
        }
    }
    let map_text = read(cx, &a.map)?;
    let grid = movingai::parse_map(&map_text).map_err(|e| bad(cx, &a.map, e))?;
    let scen_text = read(cx, &a.scen)?;
    let limit = a.agents.unwrap_or(usize::MAX);
    let tasks = movingai::parse_scen(&scen_text, &grid, limit).map_err(|e| bad(cx, &a.scen, e))?;
    if tasks.is_empty() {
        report_error(
            cx,
            &format!("`{}` has no task for this map", a.scen.display()),
        );
        return Err(Stop(EXIT_INPUT));
    }
    if let Some(n) = a.agents {
        if tasks.len() < n {
            report_error(
                cx,
                &format!(
                    "`{}` has {} tasks, fewer than --agents {n}",
                    a.scen.display(),
                    tasks.len()
                ),
            );
            return Err(Stop(EXIT_INPUT));
        }
    }
    let longest = tasks
        .iter()
        .map(movingai::Task::length_at_least)
        .fold(0.0, f64::max);
    // 16 times the longest task, at least 20 s, and no more than a run of
    // this many agents may simulate (`MAX_SIM_STEPS` agent-steps of `DT`).
    let most = (MAX_SIM_STEPS as f64 * movingai::DT / tasks.len().max(1) as f64).floor();
    let horizon = a
        .horizon
        .unwrap_or_else(|| (16.0 * longest * MOVE_SECONDS).ceil().max(20.0).min(most));
    let stem = |p: &Path| {
        p.file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default()
    };
    let name = |p: &Path| {
        p.file_name()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default()
    };
    let text = movingai::mission(
        &grid,
        &tasks,
        &movingai::Options {
            name: movingai::identifier(&stem(&a.map)),
            horizon,
            sources: format!(
                "`{}` and the first {} tasks of `{}`",
                name(&a.map),
                tasks.len(),
                name(&a.scen)
            ),
        },
    );
    if text.len() > MAX_FILE_BYTES {
        report_error(
            cx,
            &format!(
                "the mission would be {} bytes, more than a mission file may be ({MAX_FILE_BYTES}, MAX_FILE_BYTES)",
                text.len()
            ),
        );
        return Err(Stop(EXIT_INPUT));
    }
    write_output(cx, &a.output, &text)
}

fn read(cx: &Ctx, path: &Path) -> Result<String, Stop> {
    let bytes = read_bounded(cx, path).map_err(|e| {
        report_error(
            cx,
            &format!(
                "cannot read `{}`: {}",
                path.display(),
                e.reason(MAX_FILE_BYTES as u64)
            ),
        );
        Stop(EXIT_INPUT)
    })?;
    String::from_utf8(bytes).map_err(|_| {
        report_error(cx, &format!("`{}` is not UTF-8 text", path.display()));
        Stop(EXIT_INPUT)
    })
}

fn bad(cx: &Ctx, path: &Path, e: FormatError) -> Stop {
    report_error(
        cx,
        &format!("`{}`, line {}: {}", path.display(), e.line, e.message),
    );
    Stop(EXIT_INPUT)
}

//! `missionc check`: parses and checks files, one summary line each.

use crate::ctx::{Ctx, Exit, Stop};
use crate::render::MessageFormat;
use crate::shared::*;
use crate::{EXIT_INPUT, EXIT_OK};
use std::path::{Path, PathBuf};

use missionc_diagnostics::limits::MAX_DIRECTORY_DEPTH;

/// The flags of `missionc check` (its `--help`; the subcommand's own line
/// is the doc comment of `Command::Check`).
#[derive(clap::Args, Debug)]
pub struct CheckArgs {
    /// Mission files.
    #[arg(required = true)]
    pub files: Vec<PathBuf>,
}

/// Runs the subcommand.
pub(crate) fn command(cx: &Ctx, a: CheckArgs) -> Exit {
    check_files(cx, &a.files)
}

/// The `.mission` files below `dir`, sorted, without following symbolic
/// links (a link cycle cannot loop).
fn missions_below(dir: &Path, depth: usize, out: &mut Vec<PathBuf>) -> Result<(), String> {
    if depth > MAX_DIRECTORY_DEPTH {
        return Err(format!(
            "`{}` is nested more than {MAX_DIRECTORY_DEPTH} directories deep",
            dir.display()
        ));
    }
    let mut entries: Vec<PathBuf> = std::fs::read_dir(dir)
        .map_err(|e| format!("cannot read `{}`: {e}", dir.display()))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .collect();
    entries.sort();
    for p in entries {
        let Ok(meta) = std::fs::symlink_metadata(&p) else {
            continue;
        };
        if meta.is_dir() {
            missions_below(&p, depth + 1, out)?;
        } else if meta.is_file() && p.extension().is_some_and(|e| e == "mission") {
            out.push(p);
        }
    }
    Ok(())
}

pub(crate) fn check_files(cx: &Ctx, given: &[PathBuf]) -> Exit {
    let mut worst = EXIT_OK;
    let mut summary = Vec::new();
    // A directory stands for the `.mission` files below it.
    let mut files = Vec::new();
    for f in given {
        if std::fs::metadata(f).is_ok_and(|m| m.is_dir()) {
            let before = files.len();
            if let Err(e) = missions_below(f, 0, &mut files) {
                return Err(usage_error(cx, &e));
            }
            if files.len() == before {
                return Err(usage_error(
                    cx,
                    &format!("no `.mission` files below `{}`", f.display()),
                ));
            }
        } else {
            files.push(f.clone());
        }
    }
    for f in &files {
        match load(cx, f) {
            Ok((src, checked)) => {
                let errors = checked.diagnostics.iter().filter(|d| d.is_error()).count();
                let warnings = checked.diagnostics.len() - errors;
                if errors > 0 {
                    worst = worst.max(EXIT_INPUT);
                }
                summary.push(match &checked.mission {
                    Some(m) => {
                        let warn = if warnings > 0 {
                            format!(", {}", plural(warnings, "warning"))
                        } else {
                            String::new()
                        };
                        let (r, a) = (
                            plural(m.regions.len(), "region"),
                            plural(m.agents.len(), "agent"),
                        );
                        format!("{}: ok ({r}, {a}{warn})", src.name)
                    }
                    None => format!(
                        "{}: {}, {}",
                        src.name,
                        plural(errors, "error"),
                        plural(warnings, "warning")
                    ),
                });
            }
            Err(Stop(code)) => {
                // The file could not be checked (not UTF-8, too large): its
                // one diagnostic is printed; a summary line too.
                if code == EXIT_INPUT {
                    summary.push(format!("{}: 1 error, 0 warnings", f.display()));
                }
                worst = worst.max(code);
            }
        }
    }
    if cx.fmt == MessageFormat::Human {
        for s in summary {
            cx.err(&format!("{s}\n"));
        }
    }
    Ok(worst)
}

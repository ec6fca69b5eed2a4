//! What every subcommand shares: reading a mission (bounded, special files
//! refused), printing diagnostics in the chosen format, usage errors (JSON in
//! JSON mode), and writing an artefact (atomically, never over the input).

use crate::ctx::{Ctx, Exit, Stop};
use crate::render::MessageFormat;
use crate::{input, output, render};

use crate::{EXIT_INPUT, EXIT_OK, EXIT_USAGE};
use missionc_diagnostics::{Code, Diagnostic, Severity, Span};
use std::path::{Path, PathBuf};

/// A mission file as read: its display name and its text (lossy if it was
/// not UTF-8, in which case `encoding` holds the diagnostic).
pub(crate) struct Source {
    pub(crate) name: String,
    pub(crate) text: String,
    pub(crate) encoding: Option<Diagnostic>,
}

/// Prints an error outside a mission's text: `error: …`, or with
/// `--message-format json` a diagnostic (code M0701, no span) on one line.
pub(crate) fn report_error(cx: &Ctx, msg: &str) {
    cx.count(1, 0);
    if cx.json() {
        let d = serde_json::json!({
            "severity": "error",
            "code": Code::CommandFailed.as_str(),
            "message": msg,
            "file": null,
            "span": null,
            "labels": [],
            "help": null,
            "rendered": format!("error: {msg}\n"),
        });
        cx.err(&format!("{d}\n"));
    } else {
        cx.err(&format!("error: {msg}\n"));
    }
}

/// Prints a usage error ([`report_error`]); the stop with [`EXIT_USAGE`].
pub(crate) fn usage_error(cx: &Ctx, msg: &str) -> Stop {
    report_error(cx, msg);
    Stop(EXIT_USAGE)
}

/// Reads the mission `path` names (standard input for `-`), bounded.
pub(crate) fn read_source(cx: &Ctx, path: &Path) -> Result<Source, Stop> {
    let name = if input::is_stdin(path) {
        "<stdin>".to_string()
    } else {
        path.display().to_string()
    };
    // A captured run's text stands for standard input, under the same limit.
    let captured = input::is_stdin(path)
        .then(|| cx.captured_stdin())
        .flatten()
        .map(|t| {
            if t.len() > missionc_diagnostics::limits::MAX_FILE_BYTES {
                Err(input::ReadError::TooLarge(t.len() as u64))
            } else {
                Ok(t.as_bytes().to_vec())
            }
        });
    let bytes = match captured.unwrap_or_else(|| input::read_bounded(cx, path)) {
        Ok(b) => b,
        Err(input::ReadError::TooLarge(n)) => {
            let d = missionc_grammar::parse::file_too_large(n as usize);
            return Ok(Source {
                name,
                text: String::new(),
                encoding: Some(d),
            });
        }
        Err(input::ReadError::NotAFile(what)) => {
            return Err(usage_error(
                cx,
                &format!("`{name}` is {what}, not a mission file; read standard input with `-`"),
            ))
        }
        Err(input::ReadError::Io(e)) => {
            return Err(usage_error(cx, &format!("cannot read `{name}`: {e}")))
        }
    };
    match String::from_utf8(bytes) {
        Ok(text) => Ok(Source {
            name,
            text,
            encoding: None,
        }),
        Err(e) => {
            let at = e.utf8_error().valid_up_to();
            let bytes = e.into_bytes();
            let text = String::from_utf8_lossy(&bytes).into_owned();
            // In the lossy text the bad byte became U+FFFD (3 bytes) at the same offset.
            let d = Diagnostic::new(
                Code::InvalidUtf8,
                Span::new(at, at + 3),
                "file is not valid UTF-8",
            )
            .label("this byte is not UTF-8")
            .help("save the file as UTF-8");
            Ok(Source {
                name,
                text,
                encoding: Some(d),
            })
        }
    }
}

/// Prints diagnostics in the chosen format; returns whether any is an error.
pub(crate) fn print_diagnostics(cx: &Ctx, src: &Source, diags: &[Diagnostic]) -> bool {
    let errors = diags.iter().filter(|d| d.is_error()).count();
    cx.count(errors, diags.len() - errors);
    let text = match cx.fmt {
        MessageFormat::Json => render::json(diags, &src.name, &src.text),
        MessageFormat::Human => {
            let color = cx.color;
            let width = if color { 100 } else { 80 };
            render::human(diags, &src.name, &src.text, color, width)
        }
    };
    cx.err(&text);
    diags.iter().any(|d| d.severity == Severity::Error)
}

/// Reads and checks one file, printing its diagnostics.
pub(crate) fn load(cx: &Ctx, path: &Path) -> Result<(Source, missionc_compiler::Checked), Stop> {
    load_with(cx, path, missionc_compiler::Options::default())
}

/// [`load`] with check options (`plan` explains infeasibility itself).
pub(crate) fn load_with(
    cx: &Ctx,
    path: &Path,
    options: missionc_compiler::Options,
) -> Result<(Source, missionc_compiler::Checked), Stop> {
    load_with_cache(
        cx,
        path,
        options,
        &mut missionc_compiler::ModelCache::one_shot(),
    )
}

/// [`load_with`] keeping the transition systems it builds in `cache`, for
/// the command to reuse (one per plant per command).
pub(crate) fn load_with_cache(
    cx: &Ctx,
    path: &Path,
    options: missionc_compiler::Options,
    cache: &mut missionc_compiler::ModelCache,
) -> Result<(Source, missionc_compiler::Checked), Stop> {
    let src = read_source(cx, path)?;
    if let Some(d) = &src.encoding {
        print_diagnostics(cx, &src, std::slice::from_ref(d));
        return Err(Stop(EXIT_INPUT));
    }
    // A mission's maps are read relative to its file (to the working
    // directory for standard input), inside its file-access root.
    let (base, root) = (input::mission_dir(path), cx.root_for(path));
    let files = move |rel: &str| input::read_named(cx, &root, &base, rel);
    let checked = missionc_compiler::check_cached_files(&src.text, options, cache, Some(&files));
    print_diagnostics(cx, &src, &checked.diagnostics);
    Ok((src, checked))
}

/// [`load_with_cache`], then stops with the input-error code unless the
/// file checked into a mission.
pub(crate) fn load_mission_cached(
    cx: &Ctx,
    path: &Path,
    options: missionc_compiler::Options,
    cache: &mut missionc_compiler::ModelCache,
) -> Result<(Source, missionc_compiler::CheckedMission), Stop> {
    let (src, checked) = load_with_cache(cx, path, options, cache)?;
    checked.mission.map(|m| (src, m)).ok_or(Stop(EXIT_INPUT))
}

/// [`load_with`], then stops with the input-error code unless the file
/// checked into a mission.
pub(crate) fn load_mission(
    cx: &Ctx,
    path: &Path,
    options: missionc_compiler::Options,
) -> Result<(Source, missionc_compiler::CheckedMission), Stop> {
    let (src, checked) = load_with(cx, path, options)?;
    checked.mission.map(|m| (src, m)).ok_or(Stop(EXIT_INPUT))
}

/// Writes an artefact to `output` (atomically), or to standard output.
pub(crate) fn write_output(cx: &Ctx, output: &Option<PathBuf>, text: &str) -> Exit {
    match output {
        None => {
            // A full device or a closed pipe is an error, not a silent
            // success (the text is written and flushed here, once).
            match cx.out(text) {
                Ok(()) => Ok(EXIT_OK),
                Err(e) => Err(usage_error(
                    cx,
                    &format!("cannot write to standard output: {e}"),
                )),
            }
        }
        Some(p) => match output::write_atomic(cx, p, text.as_bytes()) {
            Ok(()) => Ok(EXIT_OK),
            Err(e) => Err(usage_error(
                cx,
                &format!("cannot write `{}`: {e}", p.display()),
            )),
        },
    }
}

pub(crate) fn plural(n: usize, what: &str) -> String {
    if n == 1 {
        format!("1 {what}")
    } else {
        format!("{n} {what}s")
    }
}

/// The usage error for an `--agent` the mission does not declare: the
/// closest name (the checker's own suggestion rule) and the agents there are.
pub(crate) fn no_agent(cx: &Ctx, m: &missionc_compiler::CheckedMission, name: &str) -> Stop {
    let known: Vec<&str> = m.agents.iter().map(|a| a.name.as_str()).collect();
    let hint = missionc_compiler::suggest::closest(name, known.iter().copied())
        .map(|c| format!("; did you mean `{c}`?"))
        .unwrap_or_default();
    usage_error(
        cx,
        &format!(
            "no agent `{name}` in the mission{hint} (its agents: {})",
            known.join(", ")
        ),
    )
}

/// The closing record of `--message-format json`: how many errors and
/// warnings the command printed, and its exit code (one line, last).
pub(crate) fn print_summary(cx: &Ctx, code: i32) {
    let (errors, warnings) = cx.counts();
    let record = serde_json::json!({
        "summary": {"errors": errors, "warnings": warnings, "exit_code": code}
    });
    cx.err(&format!("{record}\n"));
}

/// The usage error when an output path names the input (by path or link).
pub(crate) fn output_over_input(cx: &Ctx, file: &Path, output: &Option<PathBuf>) -> Option<Stop> {
    let out = output.as_ref()?;
    output::same_file(file, out).then(|| {
        usage_error(
            cx,
            &format!(
                "refusing to write the output over the input `{}`",
                file.display()
            ),
        )
    })
}

/// CSV text of `records`, the first being the header (the `csv` crate
/// quotes what needs it).
pub(crate) fn csv_text(records: impl IntoIterator<Item = Vec<String>>) -> Result<String, String> {
    let mut w = csv::Writer::from_writer(Vec::new());
    for r in records {
        w.write_record(&r).map_err(|e| e.to_string())?;
    }
    let bytes = w.into_inner().map_err(|e| e.to_string())?;
    String::from_utf8(bytes).map_err(|e| e.to_string())
}

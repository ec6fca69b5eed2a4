//! What every subcommand shares: reading a mission (bounded, special files
//! refused), printing diagnostics in the chosen format, usage errors (JSON in
//! JSON mode), and writing an artefact (atomically, never over the input).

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

/// Whether diagnostics on stderr get colours (`--color`, decided once).
pub(crate) static COLOR: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);

/// Errors and warnings printed so far, for the closing summary record of
/// `--message-format json`.
pub(crate) static ERRORS: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
/// See [`ERRORS`].
pub(crate) static WARNINGS: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);

/// Whether errors outside a mission's text are printed as JSON
/// diagnostics (`--message-format json`), set once by `run`.
pub(crate) static JSON_ERRORS: std::sync::atomic::AtomicBool =
    std::sync::atomic::AtomicBool::new(false);

/// Zeroes [`ERRORS`] and [`WARNINGS`] (at the start of every command).
pub(crate) fn reset_counters() {
    ERRORS.store(0, std::sync::atomic::Ordering::Relaxed);
    WARNINGS.store(0, std::sync::atomic::Ordering::Relaxed);
}

/// Prints an error outside a mission's text: `error: …`, or with
/// `--message-format json` a diagnostic (code M0701, no span) on one line.
pub(crate) fn report_error(msg: &str) {
    ERRORS.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    if JSON_ERRORS.load(std::sync::atomic::Ordering::Relaxed) {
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
        crate::capture::err(&format!("{d}\n"));
    } else {
        crate::capture::err(&format!("error: {msg}\n"));
    }
}

pub(crate) fn usage_error(msg: &str) -> i32 {
    report_error(msg);
    EXIT_USAGE
}

pub(crate) fn read_source(path: &Path) -> Result<Source, i32> {
    let name = if input::is_stdin(path) {
        "<stdin>".to_string()
    } else {
        path.display().to_string()
    };
    // A captured run's text stands for standard input, under the same limit.
    let captured = input::is_stdin(path)
        .then(crate::capture::stdin)
        .flatten()
        .map(|t| {
            if t.len() > missionc_diagnostics::limits::MAX_FILE_BYTES {
                Err(input::ReadError::TooLarge(t.len() as u64))
            } else {
                Ok(t.into_bytes())
            }
        });
    let bytes = match captured.unwrap_or_else(|| input::read_bounded(path)) {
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
            return Err(usage_error(&format!(
                "`{name}` is {what}, not a mission file; read standard input with `-`"
            )))
        }
        Err(input::ReadError::Io(e)) => {
            return Err(usage_error(&format!("cannot read `{name}`: {e}")))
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
pub(crate) fn print_diagnostics(fmt: MessageFormat, src: &Source, diags: &[Diagnostic]) -> bool {
    let errors = diags.iter().filter(|d| d.is_error()).count();
    ERRORS.fetch_add(errors, std::sync::atomic::Ordering::Relaxed);
    WARNINGS.fetch_add(diags.len() - errors, std::sync::atomic::Ordering::Relaxed);
    let text = match fmt {
        MessageFormat::Json => render::json(diags, &src.name, &src.text),
        MessageFormat::Human => {
            let color = COLOR.load(std::sync::atomic::Ordering::Relaxed);
            let width = if color { 100 } else { 80 };
            render::human(diags, &src.name, &src.text, color, width)
        }
    };
    crate::capture::err(&text);
    diags.iter().any(|d| d.severity == Severity::Error)
}

/// Reads and checks one file, printing its diagnostics.
pub(crate) fn load(
    fmt: MessageFormat,
    path: &Path,
) -> Result<(Source, missionc_compiler::Checked), i32> {
    load_with(fmt, path, missionc_compiler::Options::default())
}

/// [`load`] with check options (`plan` explains infeasibility itself).
pub(crate) fn load_with(
    fmt: MessageFormat,
    path: &Path,
    options: missionc_compiler::Options,
) -> Result<(Source, missionc_compiler::Checked), i32> {
    load_with_cache(
        fmt,
        path,
        options,
        &mut missionc_compiler::ModelCache::one_shot(),
    )
}

/// [`load_with`] keeping the transition systems it builds in `cache`, for
/// the command to reuse (one per plant per command).
pub(crate) fn load_with_cache(
    fmt: MessageFormat,
    path: &Path,
    options: missionc_compiler::Options,
    cache: &mut missionc_compiler::ModelCache,
) -> Result<(Source, missionc_compiler::Checked), i32> {
    let src = read_source(path)?;
    if let Some(d) = &src.encoding {
        print_diagnostics(fmt, &src, std::slice::from_ref(d));
        return Err(EXIT_INPUT);
    }
    // A mission's maps are read relative to its file (to the working
    // directory for standard input), inside its file-access root.
    let (base, root) = (input::mission_dir(path), input::root_for(path));
    let files = move |rel: &str| input::read_named(&root, &base, rel);
    let checked = missionc_compiler::check_cached_files(&src.text, options, cache, Some(&files));
    print_diagnostics(fmt, &src, &checked.diagnostics);
    Ok((src, checked))
}

/// [`load_with_cache`], then stops with the input-error code unless the
/// file checked into a mission.
pub(crate) fn load_mission_cached(
    fmt: MessageFormat,
    path: &Path,
    options: missionc_compiler::Options,
    cache: &mut missionc_compiler::ModelCache,
) -> Result<(Source, missionc_compiler::CheckedMission), i32> {
    let (src, checked) = load_with_cache(fmt, path, options, cache)?;
    checked.mission.map(|m| (src, m)).ok_or(EXIT_INPUT)
}

/// [`load_with`], then stops with the input-error code unless the file
/// checked into a mission.
pub(crate) fn load_mission(
    fmt: MessageFormat,
    path: &Path,
    options: missionc_compiler::Options,
) -> Result<(Source, missionc_compiler::CheckedMission), i32> {
    let (src, checked) = load_with(fmt, path, options)?;
    checked.mission.map(|m| (src, m)).ok_or(EXIT_INPUT)
}

pub(crate) fn write_output(output: &Option<PathBuf>, text: &str) -> i32 {
    match output {
        None => {
            // A full device or a closed pipe is an error, not a silent
            // success (the text is written and flushed here, once).
            match crate::capture::out(text) {
                Ok(()) => EXIT_OK,
                Err(e) => usage_error(&format!("cannot write to standard output: {e}")),
            }
        }
        Some(p) => match output::write_atomic(p, text.as_bytes()) {
            Ok(()) => EXIT_OK,
            Err(e) => usage_error(&format!("cannot write `{}`: {e}", p.display())),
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
pub(crate) fn no_agent(m: &missionc_compiler::CheckedMission, name: &str) -> i32 {
    let known: Vec<&str> = m.agents.iter().map(|a| a.name.as_str()).collect();
    let hint = missionc_compiler::suggest::closest(name, known.iter().copied())
        .map(|c| format!("; did you mean `{c}`?"))
        .unwrap_or_default();
    usage_error(&format!(
        "no agent `{name}` in the mission{hint} (its agents: {})",
        known.join(", ")
    ))
}

/// The closing record of `--message-format json`: how many errors and
/// warnings the command printed, and its exit code (one line, last).
pub(crate) fn print_summary(code: i32) {
    let load = |c: &std::sync::atomic::AtomicUsize| c.load(std::sync::atomic::Ordering::Relaxed);
    let record = serde_json::json!({
        "summary": {"errors": load(&ERRORS), "warnings": load(&WARNINGS), "exit_code": code}
    });
    crate::capture::err(&format!("{record}\n"));
}

/// The usage error when an output path names the input (by path or link).
pub(crate) fn output_over_input(file: &Path, output: &Option<PathBuf>) -> Option<i32> {
    let out = output.as_ref()?;
    output::same_file(file, out).then(|| {
        usage_error(&format!(
            "refusing to write the output over the input `{}`",
            file.display()
        ))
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

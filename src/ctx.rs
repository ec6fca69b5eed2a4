//! One command's context: where its output goes, how its diagnostics look,
//! what it counted and what it read. Every subcommand is handed a `&Ctx`;
//! nothing of a command lives in a process-wide static, so two commands may
//! run at once in one process (the Python package, [`crate::run_captured`]).

use crate::render::MessageFormat;
use missionc_compiler::Root;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;

/// A command that stopped early: its exit code, its reason already printed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct Stop(pub(crate) i32);

/// What a command returns: its exit code (which may still say "no", as
/// `verify`'s 3 for a counterexample), or the stop that cut it short.
pub(crate) type Exit = Result<i32, Stop>;

/// Where a command's standard streams go.
enum Streams {
    /// The process's own.
    Process,
    /// Buffers, and the text a mission named `-` is read from.
    Captured {
        stdout: Mutex<String>,
        stderr: Mutex<String>,
        stdin: Option<String>,
    },
}

/// The context of one command.
pub(crate) struct Ctx {
    /// How diagnostics are printed (`--message-format`).
    pub(crate) fmt: MessageFormat,
    /// Whether diagnostics on stderr get colours (`--color`, decided once).
    pub(crate) color: bool,
    /// The file-access root `--root` gave, if it did.
    root: Option<PathBuf>,
    streams: Streams,
    /// Errors and warnings printed so far, for the closing summary record of
    /// `--message-format json`.
    errors: AtomicUsize,
    warnings: AtomicUsize,
    /// The files this command has read (the mission, its maps and images,
    /// its scripts): no output may be written over one of them.
    inputs: Mutex<Vec<PathBuf>>,
    /// What this command read from standard input (`launch -` hands it on).
    stdin_read: Mutex<Option<Vec<u8>>>,
}

fn locked<T>(m: &Mutex<T>) -> std::sync::MutexGuard<'_, T> {
    m.lock().unwrap_or_else(|e| e.into_inner())
}

impl Ctx {
    /// A command writing to the process's own streams.
    pub(crate) fn process(
        fmt: MessageFormat,
        color: crate::args::ColorArg,
        root: Option<PathBuf>,
    ) -> Ctx {
        Ctx::with(fmt, color, root, Streams::Process)
    }

    /// Whether the command runs as the process itself (not captured inside
    /// another program, such as Python, whose signals are its own).
    pub(crate) fn owns_process(&self) -> bool {
        matches!(self.streams, Streams::Process)
    }

    /// A command whose streams are buffers ([`Ctx::into_captured`]);
    /// `stdin` is the text of a mission named `-`.
    pub(crate) fn captured(
        fmt: MessageFormat,
        color: crate::args::ColorArg,
        root: Option<PathBuf>,
        stdin: Option<String>,
    ) -> Ctx {
        let streams = Streams::Captured {
            stdout: Mutex::new(String::new()),
            stderr: Mutex::new(String::new()),
            stdin,
        };
        Ctx::with(fmt, color, root, streams)
    }

    fn with(
        fmt: MessageFormat,
        color: crate::args::ColorArg,
        root: Option<PathBuf>,
        streams: Streams,
    ) -> Ctx {
        let terminal = match streams {
            Streams::Process => {
                use std::io::IsTerminal;
                std::io::stderr().is_terminal()
            }
            Streams::Captured { .. } => false,
        };
        Ctx {
            fmt,
            color: color.colours_stderr(terminal),
            root,
            streams,
            errors: AtomicUsize::new(0),
            warnings: AtomicUsize::new(0),
            inputs: Mutex::new(Vec::new()),
            stdin_read: Mutex::new(None),
        }
    }

    /// The buffers of a captured command: (stdout, stderr); empty for one
    /// on the process's streams.
    pub(crate) fn into_captured(self) -> (String, String) {
        match self.streams {
            Streams::Process => (String::new(), String::new()),
            Streams::Captured { stdout, stderr, .. } => (
                stdout.into_inner().unwrap_or_else(|e| e.into_inner()),
                stderr.into_inner().unwrap_or_else(|e| e.into_inner()),
            ),
        }
    }

    /// Whether diagnostics are JSON records.
    pub(crate) fn json(&self) -> bool {
        self.fmt == MessageFormat::Json
    }

    /// Writes `text` to standard output (flushed), or to the buffer.
    pub(crate) fn out(&self, text: &str) -> std::io::Result<()> {
        use std::io::Write;
        match &self.streams {
            Streams::Captured { stdout, .. } => {
                locked(stdout).push_str(text);
                Ok(())
            }
            Streams::Process => {
                let mut out = std::io::stdout().lock();
                out.write_all(text.as_bytes()).and_then(|()| out.flush())
            }
        }
    }

    /// Writes `text` to standard error, or to the buffer.
    pub(crate) fn err(&self, text: &str) {
        use std::io::Write;
        match &self.streams {
            Streams::Captured { stderr, .. } => locked(stderr).push_str(text),
            Streams::Process => {
                let _ = std::io::stderr().lock().write_all(text.as_bytes());
            }
        }
    }

    /// Whether standard error is a terminal a progress bar may draw on
    /// (never for a captured command).
    pub(crate) fn stderr_is_terminal(&self) -> bool {
        use std::io::IsTerminal;
        matches!(self.streams, Streams::Process) && std::io::stderr().is_terminal()
    }

    /// The text a captured command reads for a mission named `-`.
    pub(crate) fn captured_stdin(&self) -> Option<&str> {
        match &self.streams {
            Streams::Captured { stdin, .. } => stdin.as_deref(),
            Streams::Process => None,
        }
    }

    /// Counts `errors` errors and `warnings` warnings printed.
    pub(crate) fn count(&self, errors: usize, warnings: usize) {
        self.errors.fetch_add(errors, Ordering::Relaxed);
        self.warnings.fetch_add(warnings, Ordering::Relaxed);
    }

    /// (errors, warnings) printed so far.
    pub(crate) fn counts(&self) -> (usize, usize) {
        (
            self.errors.load(Ordering::Relaxed),
            self.warnings.load(Ordering::Relaxed),
        )
    }

    /// This command's `--root`, if given (`launch` hands it to its agents).
    #[cfg_attr(not(feature = "net"), allow(dead_code))] // used by `launch`
    pub(crate) fn given_root(&self) -> Option<&Path> {
        self.root.as_deref()
    }

    /// The file-access root of the mission read from `mission`: `--root`,
    /// else the mission file's directory (the working directory for
    /// standard input).
    pub(crate) fn root_for(&self, mission: &Path) -> Root {
        if let Some(dir) = &self.root {
            let shown = format!("`{}` (--root)", dir.display());
            return Root::new(dir, shown);
        }
        if crate::paths::is_stdin(mission) {
            return Root::new(
                Path::new("."),
                "the working directory (the mission is read from standard input)",
            );
        }
        Root::new(
            &crate::paths::mission_dir(mission),
            "the mission file's directory",
        )
    }

    /// Notes that `path` was read: no output may be written over it.
    pub(crate) fn note_input(&self, path: &Path) {
        locked(&self.inputs).push(path.to_path_buf());
    }

    /// The input of this command that `path` names (by path, link or
    /// inode), if any.
    pub(crate) fn an_input(&self, path: &Path) -> Option<PathBuf> {
        locked(&self.inputs)
            .iter()
            .find(|i| crate::paths::same_file(i, path))
            .cloned()
    }

    /// Keeps what this command read from standard input.
    pub(crate) fn note_stdin(&self, bytes: &[u8]) {
        *locked(&self.stdin_read) = Some(bytes.to_vec());
    }

    /// The bytes this command read from standard input, if it did.
    #[cfg_attr(not(feature = "net"), allow(dead_code))] // used by `launch`
    pub(crate) fn stdin_text(&self) -> Option<Vec<u8>> {
        locked(&self.stdin_read).clone()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn two_captured_contexts_keep_their_own_output_counts_and_inputs() {
        let a = Ctx::captured(
            MessageFormat::Json,
            crate::args::ColorArg::Never,
            None,
            None,
        );
        let b = Ctx::captured(
            MessageFormat::Human,
            crate::args::ColorArg::Always,
            None,
            None,
        );
        std::thread::scope(|s| {
            s.spawn(|| {
                for _ in 0..100 {
                    a.err("a");
                    a.count(1, 0);
                }
            });
            s.spawn(|| {
                for _ in 0..50 {
                    let _ = b.out("b");
                    b.count(0, 2);
                }
            });
        });
        a.note_input(Path::new("Cargo.toml"));
        assert!(a.an_input(Path::new("./Cargo.toml")).is_some());
        assert!(b.an_input(Path::new("Cargo.toml")).is_none());
        assert_eq!(a.counts(), (100, 0));
        assert_eq!(b.counts(), (0, 100));
        assert!(!a.color && b.color);
        assert_eq!(a.into_captured(), (String::new(), "a".repeat(100)));
        assert_eq!(b.into_captured(), ("b".repeat(50), String::new()));
    }
}

//! Reading inputs safely: regular files or standard input only (a FIFO would
//! block, `/dev/zero` would never end), and never more than the limit.

use missionc_compiler::{FileError, Root};
use missionc_diagnostics::limits::MAX_FILE_BYTES;
use std::io::Read;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

/// The files this command has read (the mission, its maps and images, its
/// scripts): no output may be written over one of them
/// ([`crate::output::write_atomic`] asks [`an_input`]). Reset at the start
/// of every command ([`reset_inputs`]).
static INPUTS: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());

/// The file-access root `--root` gave this command, if it did (else each
/// mission's own directory, [`root_for`]). Set by [`set_root`] at the start
/// of every command.
static ROOT: Mutex<Option<PathBuf>> = Mutex::new(None);

/// Sets this command's `--root` (`None`: each mission's own directory).
pub fn set_root(dir: Option<PathBuf>) {
    *ROOT.lock().unwrap_or_else(|e| e.into_inner()) = dir;
}

/// This command's `--root`, if given (`launch` hands it to its agents).
pub fn given_root() -> Option<PathBuf> {
    ROOT.lock().unwrap_or_else(|e| e.into_inner()).clone()
}

/// The file-access root of the mission read from `mission`: `--root`, else
/// the mission file's directory (the working directory for standard input).
pub fn root_for(mission: &Path) -> Root {
    if let Some(dir) = given_root() {
        let shown = format!("`{}` (--root)", dir.display());
        return Root::new(&dir, shown);
    }
    if is_stdin(mission) {
        return Root::new(
            Path::new("."),
            "the working directory (the mission is read from standard input)",
        );
    }
    Root::new(&mission_dir(mission), "the mission file's directory")
}

/// The directory the files a mission names are relative to: the mission
/// file's, or the working directory for standard input.
pub fn mission_dir(mission: &Path) -> PathBuf {
    if is_stdin(mission) {
        return PathBuf::from(".");
    }
    match mission.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    }
}

/// What this command read from standard input, for a command that hands
/// it on (`launch -` gives every agent the same mission text).
static STDIN_TEXT: Mutex<Option<Vec<u8>>> = Mutex::new(None);

/// The bytes this command read from standard input, if it did.
#[cfg_attr(not(feature = "net"), allow(dead_code))] // used by `launch`
pub fn stdin_text() -> Option<Vec<u8>> {
    STDIN_TEXT.lock().unwrap_or_else(|e| e.into_inner()).clone()
}

/// Forgets the inputs of an earlier command (one process may run several:
/// the Python package).
pub fn reset_inputs() {
    INPUTS.lock().unwrap_or_else(|e| e.into_inner()).clear();
    *STDIN_TEXT.lock().unwrap_or_else(|e| e.into_inner()) = None;
}

/// The input of this command that `path` names (by path, link or inode),
/// if any.
pub fn an_input(path: &Path) -> Option<PathBuf> {
    INPUTS
        .lock()
        .unwrap_or_else(|e| e.into_inner())
        .iter()
        .find(|i| same_file(i, path))
        .cloned()
}

/// Whether `a` and `b` name the same existing file: the same canonical path,
/// or (on Unix) the same device and inode, which also catches hard links.
pub fn same_file(a: &Path, b: &Path) -> bool {
    if let (Ok(x), Ok(y)) = (std::fs::canonicalize(a), std::fs::canonicalize(b)) {
        if x == y {
            return true;
        }
    }
    #[cfg(unix)]
    {
        use std::os::unix::fs::MetadataExt;
        if let (Ok(x), Ok(y)) = (std::fs::metadata(a), std::fs::metadata(b)) {
            return x.dev() == y.dev() && x.ino() == y.ino();
        }
    }
    false
}

/// Why an input could not be read.
#[derive(Debug)]
pub enum ReadError {
    /// It could not be opened or read (the OS's reason).
    Io(String),
    /// A directory, or not a regular file (a FIFO, a device, a socket).
    NotAFile(&'static str),
    /// More than [`MAX_FILE_BYTES`]; its size as far as read.
    TooLarge(u64),
}

/// Whether `path` names standard input: `-` or `/dev/stdin`.
pub fn is_stdin(path: &Path) -> bool {
    path == Path::new("-") || path == Path::new("/dev/stdin")
}

/// The bytes of a regular file or of standard input, at most
/// [`MAX_FILE_BYTES`] (checked against the size first, and while reading,
/// in case the file grows).
pub fn read_bounded(path: &Path) -> Result<Vec<u8>, ReadError> {
    read_limited(path, MAX_FILE_BYTES as u64)
}

pub use missionc_diagnostics::limits::MAX_MAP_FILE_BYTES;

/// The path of a file a mission names, `rel` relative to the mission
/// file's directory `base`: inside `root`, and never standard input
/// (reading it would block while stdin stays open, or take the mission's
/// own text).
pub fn named(root: &Root, base: &Path, rel: &str) -> Result<PathBuf, FileError> {
    if is_stdin(Path::new(rel)) || is_stdin(&base.join(rel)) {
        return Err(FileError::Unreadable(
            "a file the mission names cannot be standard input".into(),
        ));
    }
    root.resolve(base, rel)
}

/// A file a mission names ([`named`]): a regular file of at most
/// [`MAX_MAP_FILE_BYTES`], or why not.
pub fn read_named(root: &Root, base: &Path, rel: &str) -> Result<Vec<u8>, FileError> {
    let path = named(root, base, rel)?;
    read_limited(&path, MAX_MAP_FILE_BYTES).map_err(|e| {
        FileError::Unreadable(match e {
            ReadError::Io(e) => e,
            ReadError::NotAFile(what) => format!("it is {what}"),
            ReadError::TooLarge(n) => format!("{n} bytes, more than {MAX_MAP_FILE_BYTES}"),
        })
    })
}

/// [`read_bounded`] with another limit.
fn read_limited(path: &Path, limit: u64) -> Result<Vec<u8>, ReadError> {
    let mut bytes = Vec::new();
    if is_stdin(path) {
        std::io::stdin()
            .lock()
            .take(limit + 1)
            .read_to_end(&mut bytes)
            .map_err(|e| ReadError::Io(e.to_string()))?;
        if bytes.len() as u64 <= limit {
            *STDIN_TEXT.lock().unwrap_or_else(|e| e.into_inner()) = Some(bytes.clone());
        }
    } else {
        let meta = std::fs::metadata(path).map_err(|e| ReadError::Io(e.to_string()))?;
        if meta.is_dir() {
            return Err(ReadError::NotAFile("a directory"));
        }
        if !meta.is_file() {
            return Err(ReadError::NotAFile(
                "not a regular file (a FIFO, a device or a socket)",
            ));
        }
        if meta.len() > limit {
            return Err(ReadError::TooLarge(meta.len()));
        }
        INPUTS
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .push(path.to_path_buf());
        std::fs::File::open(path)
            .and_then(|f| f.take(limit + 1).read_to_end(&mut bytes))
            .map_err(|e| ReadError::Io(e.to_string()))?;
    }
    if bytes.len() as u64 > limit {
        return Err(ReadError::TooLarge(bytes.len() as u64));
    }
    Ok(bytes)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn special_files_are_refused_without_reading() {
        assert!(matches!(
            read_bounded(Path::new("/dev/zero")),
            Err(ReadError::NotAFile(_))
        ));
        assert!(matches!(
            read_bounded(Path::new("/")),
            Err(ReadError::NotAFile("a directory"))
        ));
        assert!(matches!(
            read_bounded(Path::new("/no/such/file")),
            Err(ReadError::Io(_))
        ));
    }
}

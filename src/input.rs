//! Reading inputs safely: regular files or standard input only (a FIFO would
//! block, `/dev/zero` would never end), and never more than the limit.

use crate::ctx::Ctx;
pub use crate::paths::{is_stdin, mission_dir};
use missionc_compiler::{FileError, Root};
use missionc_diagnostics::limits::MAX_FILE_BYTES;
use std::io::Read;
use std::path::{Path, PathBuf};

pub use missionc_compiler::ReadError;

/// The bytes of a regular file or of standard input, at most
/// [`MAX_FILE_BYTES`] (checked against the size first, and while reading,
/// in case the file grows).
pub fn read_bounded(cx: &Ctx, path: &Path) -> Result<Vec<u8>, ReadError> {
    read_limited(cx, path, MAX_FILE_BYTES as u64)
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
pub fn read_named(cx: &Ctx, root: &Root, base: &Path, rel: &str) -> Result<Vec<u8>, FileError> {
    let path = named(root, base, rel)?;
    read_limited(cx, &path, MAX_MAP_FILE_BYTES)
        .map_err(|e| FileError::Unreadable(e.reason(MAX_MAP_FILE_BYTES)))
}

/// [`read_bounded`] with another limit: standard input (kept for a
/// command that hands it on), or a regular file through the one bounded
/// reader ([`missionc_compiler::read_regular`]), noted as an input.
fn read_limited(cx: &Ctx, path: &Path, limit: u64) -> Result<Vec<u8>, ReadError> {
    if !is_stdin(path) {
        let bytes = missionc_compiler::read_regular(path, limit)?;
        cx.note_input(path);
        return Ok(bytes);
    }
    let mut bytes = Vec::new();
    std::io::stdin()
        .lock()
        .take(limit + 1)
        .read_to_end(&mut bytes)
        .map_err(|e| ReadError::Io(e.to_string()))?;
    if bytes.len() as u64 > limit {
        return Err(ReadError::TooLarge(bytes.len() as u64));
    }
    cx.note_stdin(&bytes);
    Ok(bytes)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn special_files_are_refused_without_reading() {
        let cx = &Ctx::captured(
            crate::render::MessageFormat::Human,
            crate::args::ColorArg::Never,
            None,
            None,
        );
        assert!(matches!(
            read_bounded(cx, Path::new("/dev/zero")),
            Err(ReadError::NotAFile(_))
        ));
        assert!(matches!(
            read_bounded(cx, Path::new("/")),
            Err(ReadError::NotAFile("a directory"))
        ));
        assert!(matches!(
            read_bounded(cx, Path::new("/no/such/file")),
            Err(ReadError::Io(_))
        ));
    }
}

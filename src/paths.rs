//! What a path names: standard input (`-`), the directory a mission's
//! files are relative to, and whether two paths are one file. Below
//! everything that reads or writes (`input.rs`, `output.rs`, `ctx.rs`).

use std::path::{Path, PathBuf};

/// Whether `path` names standard input: `-` or `/dev/stdin`.
pub fn is_stdin(path: &Path) -> bool {
    path == Path::new("-") || path == Path::new("/dev/stdin")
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

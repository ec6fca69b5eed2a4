//! The file-access root (LANGUAGE.md, "Files a mission names"): every file
//! a mission names (a map's YAML and image, label images, operator scripts)
//! must lie inside one directory, by default the mission file's own (the
//! language server's: the workspace folder), widened by `--root DIR`. A
//! mission, even one merely opened in an editor, cannot make the tool read
//! `/etc/passwd` or `../../.ssh/id_rsa`.
//!
//! One rule for the command line and the language server: the path, joined
//! to the mission's directory, is made absolute and its `.` and `..` are
//! removed by reading alone, so a path that escapes is refused whether or
//! not it exists; a file that exists is also followed through its links, so
//! a link inside the root that points outside it is refused too.

use std::path::{Component, Path, PathBuf};

/// Why a file a mission names was not read.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum FileError {
    /// The path leads outside the file-access root; the message says how.
    Outside(String),
    /// It could not be read: the operating system's reason, or a refusal
    /// (a device, a file past its size limit).
    Unreadable(String),
}

impl std::fmt::Display for FileError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            FileError::Outside(s) | FileError::Unreadable(s) => f.write_str(s),
        }
    }
}

impl FileError {
    /// M0318 on the path's string `at`, for a path outside the root (the
    /// one form of it, whoever read the path: the checker for maps and
    /// images, the binary for operator scripts).
    pub fn outside(
        at: missionc_diagnostics::Span,
        message: String,
    ) -> missionc_diagnostics::Diagnostic {
        missionc_diagnostics::Diagnostic::new(missionc_diagnostics::Code::PathOutsideRoot, at, message)
            .label("not read")
            .help("keep the files beside the mission, or widen the root: `missionc --root DIR …`; in an editor, open a workspace folder that holds them")
    }
}

/// The directory every file a mission names must lie in.
#[derive(Clone, Debug)]
pub struct Root {
    /// Absolute, without `.` or `..`.
    lexical: PathBuf,
    /// With its links followed, when it exists.
    canonical: Option<PathBuf>,
    /// How messages name it: `the mission file's directory`, `` `..` (--root)``.
    shown: String,
}

impl Root {
    /// The root at `dir` (relative to the working directory when relative),
    /// named `shown` in messages (an absolute path there would make a
    /// diagnostic differ from one machine to the next).
    pub fn new(dir: &Path, shown: impl Into<String>) -> Root {
        let lexical = normal(dir);
        let canonical = std::fs::canonicalize(&lexical).ok();
        Root {
            lexical,
            canonical,
            shown: shown.into(),
        }
    }

    /// The root's directory, absolute.
    pub fn dir(&self) -> &Path {
        &self.lexical
    }

    /// The file `rel` names, relative to `base` (the mission file's
    /// directory; an absolute `rel` as it is), if it lies inside the root.
    pub fn resolve(&self, base: &Path, rel: &str) -> Result<PathBuf, FileError> {
        let path = normal(&base.join(rel));
        let outside = || {
            FileError::Outside(format!(
                "`{rel}` lies outside the file-access root, {}",
                self.shown
            ))
        };
        if !path.starts_with(&self.lexical) {
            return Err(outside());
        }
        // Through links: only for a file that exists (reading one that does
        // not fails anyway, with the OS's reason).
        if let (Ok(real), Some(root)) = (std::fs::canonicalize(&path), &self.canonical) {
            if !real.starts_with(root) {
                return Err(FileError::Outside(format!(
                    "`{rel}` is a link to a file outside the file-access root, {}",
                    self.shown
                )));
            }
        }
        Ok(path)
    }
}

/// Why a bounded read ([`read_regular`]) did not give the file's bytes.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum ReadError {
    /// It could not be opened or read (the operating system's reason).
    Io(String),
    /// A directory, or not a regular file (a FIFO, a device, a socket).
    NotAFile(&'static str),
    /// More than the limit; its size as far as known.
    TooLarge(u64),
}

impl ReadError {
    /// The reason in a message about a file a mission names (`limit` the
    /// one it was read under).
    pub fn reason(&self, limit: u64) -> String {
        match self {
            ReadError::Io(e) => e.clone(),
            ReadError::NotAFile(what) => format!("it is {what}"),
            ReadError::TooLarge(n) => format!("{n} bytes, more than {limit}"),
        }
    }
}

/// The bytes of the regular file `path`, at most `limit`: a directory, a
/// FIFO (which would block), a device (`/dev/zero` would never end) or a
/// file over the limit is refused before reading, and the read stops past
/// the limit in case the file grows meanwhile. The one bounded reader of
/// the command line and the language server.
pub fn read_regular(path: &Path, limit: u64) -> Result<Vec<u8>, ReadError> {
    use std::io::Read;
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
    let mut bytes = Vec::new();
    std::fs::File::open(path)
        .and_then(|f| f.take(limit.saturating_add(1)).read_to_end(&mut bytes))
        .map_err(|e| ReadError::Io(e.to_string()))?;
    if bytes.len() as u64 > limit {
        return Err(ReadError::TooLarge(bytes.len() as u64));
    }
    Ok(bytes)
}

/// `p` made absolute, with `.` and `..` removed by reading alone (`..` at
/// the top stays at the top, as the OS reads it).
fn normal(p: &Path) -> PathBuf {
    let abs = std::path::absolute(p).unwrap_or_else(|_| p.to_path_buf());
    let mut out = PathBuf::new();
    for c in abs.components() {
        match c {
            Component::CurDir => {}
            Component::ParentDir => {
                out.pop();
            }
            other => out.push(other.as_os_str()),
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paths_inside_the_root_resolve_and_escapes_are_refused() {
        let dir = std::env::temp_dir().join(format!("missionc-access-{}", std::process::id()));
        let sub = dir.join("missions");
        std::fs::create_dir_all(sub.join("maps")).unwrap();
        std::fs::write(dir.join("secret"), "x").unwrap();
        let root = Root::new(&sub, "the test's directory");
        assert_eq!(
            root.resolve(&sub, "maps/lab.yaml"),
            Ok(sub.join("maps/lab.yaml"))
        );
        assert_eq!(
            root.resolve(&sub, "./maps/../maps/./a.pgm"),
            Ok(sub.join("maps/a.pgm"))
        );
        // `..` out of the root, an absolute path elsewhere, `..` past `/`.
        for rel in [
            "../secret",
            "/etc/passwd",
            "maps/../../secret",
            "/../../etc",
        ] {
            assert!(
                matches!(root.resolve(&sub, rel), Err(FileError::Outside(_))),
                "{rel}"
            );
        }
        // An absolute path inside the root is fine.
        let inside = sub.join("maps/lab.yaml");
        assert!(root.resolve(&sub, inside.to_str().unwrap()).is_ok());
        // A wider root admits the parent.
        assert!(Root::new(&dir, "its parent")
            .resolve(&sub, "../secret")
            .is_ok());
        // A link inside the root to a file outside it.
        #[cfg(unix)]
        {
            let link = sub.join("maps/link");
            let _ = std::fs::remove_file(&link);
            std::os::unix::fs::symlink(dir.join("secret"), &link).unwrap();
            match root.resolve(&sub, "maps/link") {
                Err(FileError::Outside(m)) => assert!(m.contains("is a link"), "{m}"),
                other => panic!("{other:?}"),
            }
        }
        // A relative root is taken from the working directory.
        let here = Root::new(Path::new("."), "here");
        assert_eq!(here.dir(), std::env::current_dir().unwrap());
        let _ = std::fs::remove_dir_all(&dir);
    }
}

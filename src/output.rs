//! Writing outputs safely: never over an input, never half-written.

use std::io::Write;
use std::path::Path;

pub use crate::paths::same_file;

/// Whether `a` and `b` would be one file once written: [`same_file`], or,
/// where one does not exist yet, the same name in the same (canonical)
/// directory (`a.json` and `./a.json`).
pub fn same_target(a: &Path, b: &Path) -> bool {
    if same_file(a, b) {
        return true;
    }
    let place = |p: &Path| {
        let dir = p
            .parent()
            .filter(|d| !d.as_os_str().is_empty())
            .unwrap_or(Path::new("."));
        Some((std::fs::canonicalize(dir).ok()?, p.file_name()?.to_owned()))
    };
    matches!((place(a), place(b)), (Some(x), Some(y)) if x == y)
}

/// Writes `bytes` to `path` through a temporary file in the same directory
/// and a rename, so a failure leaves either the old file or none, never a
/// part. A path that is not a regular file (`/dev/stdout`, a FIFO) is
/// written directly.
pub(crate) fn write_atomic(cx: &crate::ctx::Ctx, path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    if let Some(input) = cx.an_input(path) {
        return Err(std::io::Error::other(format!(
            "it is `{}`, an input of this command; choose another output",
            input.display()
        )));
    }
    let special = std::fs::metadata(path).is_ok_and(|m| !m.is_file());
    if special {
        let mut f = std::fs::OpenOptions::new().write(true).open(path)?;
        f.write_all(bytes)?;
        return f.flush();
    }
    let dir = path
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    // A short name whatever the output's: a name near the OS's limit must
    // still have a temporary beside it.
    static NEXT: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
    let n = NEXT.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let tmp = dir.join(format!(".missionc-{}-{n}.tmp", std::process::id()));
    let result = (|| {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn writes_whole_files_and_knows_the_same_file() {
        let cx = &crate::ctx::Ctx::captured(
            crate::render::MessageFormat::Human,
            crate::args::ColorArg::Never,
            None,
            None,
        );
        let dir = std::env::temp_dir().join(format!("missionc-output-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join("a.txt");
        write_atomic(cx, &p, b"one").unwrap();
        write_atomic(cx, &p, b"two").unwrap();
        assert_eq!(std::fs::read_to_string(&p).unwrap(), "two");
        assert!(same_file(&p, &dir.join(".").join("a.txt")));
        assert!(!same_file(&p, &dir.join("b.txt")));
        // A directory that does not exist: an error, and no stray file.
        assert!(write_atomic(cx, &dir.join("no/such/dir/x"), b"x").is_err());
        let left: Vec<_> = std::fs::read_dir(&dir).unwrap().collect();
        assert_eq!(left.len(), 1);
        std::fs::remove_dir_all(&dir).unwrap();
    }
}

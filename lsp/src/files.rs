//! The files a document names (a `map`'s YAML and images), read for the
//! analysis inside the document's file-access root
//! (`missionc_compiler::access`, the command line's rule): the workspace
//! folder that holds the document, else the document's directory.

use missionc_compiler::{FileError, Root};
use std::path::{Path, PathBuf};

use missionc_diagnostics::limits::MAX_MAP_FILE_BYTES;

/// The path of a `file://` URI, percent-decoded (fluent-uri, through
/// lsp-types): `None` for another scheme, an authority other than the local
/// host, or a path that is not UTF-8 once decoded.
pub(crate) fn uri_path(uri: &str) -> Option<PathBuf> {
    let uri: lsp_types::Uri = uri.parse().ok()?;
    if !uri
        .scheme()
        .is_some_and(|s| s.as_str().eq_ignore_ascii_case("file"))
    {
        return None;
    }
    if uri
        .authority()
        .is_some_and(|a| !a.as_str().is_empty() && a.as_str() != "localhost")
    {
        return None;
    }
    let path = uri.path().as_estr().decode().into_string().ok()?;
    Some(PathBuf::from(path.into_owned()))
}

/// The directory of a `file://` document.
pub(crate) fn document_dir(uri: &str) -> Option<PathBuf> {
    uri_path(uri)?.parent().map(Path::to_path_buf)
}

/// The workspace folders of the `initialize` request's parameters
/// (`workspaceFolders`, else `rootUri`, else `rootPath`).
pub(crate) fn workspace_roots(params: &serde_json::Value) -> Vec<PathBuf> {
    let folders: Vec<PathBuf> = params
        .get("workspaceFolders")
        .and_then(serde_json::Value::as_array)
        .into_iter()
        .flatten()
        .filter_map(|f| f.get("uri")?.as_str().and_then(uri_path))
        .collect();
    if !folders.is_empty() {
        return folders;
    }
    if let Some(p) = params
        .get("rootUri")
        .and_then(serde_json::Value::as_str)
        .and_then(uri_path)
    {
        return vec![p];
    }
    params
        .get("rootPath")
        .and_then(serde_json::Value::as_str)
        .map(PathBuf::from)
        .into_iter()
        .collect()
}

/// The file-access root of a document in `dir`: the innermost workspace
/// folder that holds it, else `dir` itself.
pub(crate) fn root_of(dir: &Path, roots: &[PathBuf]) -> Root {
    match roots
        .iter()
        .filter(|r| dir.starts_with(r))
        .max_by_key(|r| r.components().count())
    {
        Some(r) => Root::new(r, format!("the workspace folder `{}`", r.display())),
        None => Root::new(dir, "the document's directory"),
    }
}

/// A file named by a document in `dir`, inside `root`: a regular file of
/// at most [`MAX_MAP_FILE_BYTES`] (the command line's bounded reader).
pub(crate) fn read_named(root: &Root, dir: &Path, rel: &str) -> Result<Vec<u8>, FileError> {
    let path = root.resolve(dir, rel)?;
    missionc_compiler::read_regular(&path, MAX_MAP_FILE_BYTES)
        .map_err(|e| FileError::Unreadable(e.reason(MAX_MAP_FILE_BYTES)))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_document_uri_gives_its_directory_percent_decoded() {
        assert_eq!(
            document_dir("file:///home/a%20b/m.mission"),
            Some(PathBuf::from("/home/a b"))
        );
        assert_eq!(document_dir("untitled:Untitled-1"), None);
        assert_eq!(document_dir("file:///x/%zz.mission"), None);
    }

    #[test]
    fn the_innermost_workspace_folder_is_the_root() {
        let params = serde_json::json!({
            "rootUri": "file:///ignored",
            "workspaceFolders": [{"uri": "file:///w", "name": "w"}, {"uri": "file:///w/inner", "name": "i"}],
        });
        let roots = workspace_roots(&params);
        assert_eq!(roots, [PathBuf::from("/w"), PathBuf::from("/w/inner")]);
        assert_eq!(
            root_of(Path::new("/w/inner/m"), &roots).dir(),
            Path::new("/w/inner")
        );
        assert_eq!(root_of(Path::new("/w/a"), &roots).dir(), Path::new("/w"));
        // A document outside every folder: its own directory.
        assert_eq!(
            root_of(Path::new("/else"), &roots).dir(),
            Path::new("/else")
        );
        let only_root = serde_json::json!({"rootUri": "file:///r"});
        assert_eq!(workspace_roots(&only_root), [PathBuf::from("/r")]);
        assert_eq!(
            workspace_roots(&serde_json::json!({"rootPath": "/p"})),
            [PathBuf::from("/p")]
        );
        assert!(workspace_roots(&serde_json::json!({})).is_empty());
    }
}

//! `missionc._native`: the one function the Python package stands on. It
//! runs a `missionc` command line in this process and returns its exit code
//! and output; `python/missionc/__init__.py` builds the Python API on it
//! (the JSON of each command, parsed, and the diagnostics as objects).

use pyo3::prelude::*;

/// Runs `missionc ARGS...` in process; `stdin` is the mission text when the
/// file argument is `-`. Returns `(exit_code, stdout, stderr)`. The GIL is
/// released while the command runs.
#[pyfunction]
#[pyo3(signature = (args, stdin=None))]
fn run(py: Python<'_>, args: Vec<String>, stdin: Option<String>) -> (i32, String, String) {
    let c = py.detach(|| missionc::run_captured(&args, stdin.as_deref()));
    (c.code, c.stdout, c.stderr)
}

/// The version of the missionc the extension was built from.
#[pyfunction]
fn version() -> &'static str {
    env!("CARGO_PKG_VERSION")
}

#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(run, m)?)?;
    m.add_function(wrap_pyfunction!(version, m)?)?;
    Ok(())
}

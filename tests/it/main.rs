//! Every integration test of `missionc` in one binary: one link instead of
//! one per file (as rust-analyzer's `tests/it` does); each file is a
//! module of it, run with `cargo test -p missionc --test it MODULE::`.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic, missing_docs)]

mod capture;
mod cli;
mod clocks;
#[cfg(feature = "console")]
mod console;
mod conventions;
mod diagnostics;
mod dot;
mod editors;
mod fencing;
mod files;
mod fuzz_regressions;
mod interfaces_doc;
mod interop;
mod launch;
// `launch`'s fuzz session, included here too: its regressions replay
// through it, and `launch.rs` counts agent processes with it.
#[cfg(unix)]
#[path = "../../fuzz/launch_session.rs"]
mod launch_session;
mod lsp;
mod map_cli;
mod plot;
mod readme;
mod replay;
mod robustness;
mod security;
mod valid;

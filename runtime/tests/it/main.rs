//! Every integration test of `missionc-runtime` in one binary: one link instead of
//! one per file (as rust-analyzer's `tests/it` does); each file is a
//! module of it, run with `cargo test -p missionc-runtime --test it MODULE::`.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic, missing_docs)]

mod crowd;
mod distributed;
mod nested;
mod scenarios;
mod script;
mod sim;
mod support;
mod timing;

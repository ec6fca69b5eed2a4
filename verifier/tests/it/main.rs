//! Every integration test of `missionc-verifier` in one binary: one link instead of
//! one per file (as rust-analyzer's `tests/it` does); each file is a
//! module of it, run with `cargo test -p missionc-verifier --test it MODULE::`.
//! (`tests/memory.rs` stays a binary of its own: it sets a process-wide parameter.)
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic, missing_docs)]

mod certificate;
mod hub;
mod pushed;
mod smtlib;
mod verify;

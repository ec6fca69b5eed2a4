//! Every integration test of `missionc-lsp` in one binary: one link instead of
//! one per file (as rust-analyzer's `tests/it` does); each file is a
//! module of it, run with `cargo test -p missionc-lsp --test it MODULE::`.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic, missing_docs)]

mod cancel;
mod client;
mod resolution;
mod server;
mod view;

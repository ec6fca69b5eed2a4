//! Every integration test of `missionc-compiler` in one binary: one link instead of
//! one per file (as rust-analyzer's `tests/it` does); each file is a
//! module of it, run with `cargo test -p missionc-compiler --test it MODULE::`.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic, missing_docs)]

mod learn;
mod map;
mod mitl;
mod model_cache;
mod overlap_blocks;
mod plan;
mod plan_budget;
mod semantics;
mod tahd;
mod wts;
mod wts_memo;

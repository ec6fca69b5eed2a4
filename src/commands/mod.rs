//! One subcommand per file.

pub(crate) mod simulate;

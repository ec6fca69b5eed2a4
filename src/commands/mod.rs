//! One subcommand per file; what they share is in `crate::shared`.

#[cfg(feature = "net")]
pub(crate) mod agent;
pub(crate) mod check;
pub(crate) mod compile;
pub(crate) mod completions;
pub(crate) mod explain;
#[cfg(feature = "net")]
pub(crate) mod launch;
pub(crate) mod learn;
pub(crate) mod lsp;
pub(crate) mod plan;
pub(crate) mod simulate;
pub(crate) mod verify;
pub(crate) mod witness;

//! One subcommand per file; what they share is in `crate::shared`.

pub(crate) mod agent;
pub(crate) mod check;
pub(crate) mod compile;
pub(crate) mod completions;
#[cfg(feature = "console")]
pub(crate) mod console;
pub(crate) mod explain;
pub(crate) mod import;
pub(crate) mod launch;
pub(crate) mod learn;
pub(crate) mod lsp;
pub(crate) mod plan;
pub(crate) mod simulate;
pub(crate) mod verify;
pub(crate) mod witness;

/// What `agent` and `launch` say in a build without the `net` feature.
#[cfg(not(feature = "net"))]
const NO_NET: &str =
    "this build of missionc has no distributed run (built without the `net` feature)";

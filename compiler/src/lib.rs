//! From AST to plans: name resolution and checks ([`check`]), the checked
//! mission ([`model`]), MITL normalisation and classification ([`mitl`]), and
//! the printers of every artefact ([`emit`]).
//!
//! The compiler is pure: it takes text and returns values and diagnostics.
//! Only the `missionc` binary reads files and chooses exit codes; the
//! one rule of *where* they may be read, the file-access root ([`access`]),
//! lives here so that the binary and the language server share it (it looks
//! up links, and reads nothing).

pub mod access;
pub mod cancel;
pub mod check;
pub mod control;
pub mod emit;
#[doc(hidden)]
pub mod fuzzing;
pub mod ids;
pub mod learn;
pub mod map;
pub mod mitl;
pub mod model;
pub mod movingai;
pub mod obligations;
pub mod overlap;
pub mod plan;
pub mod regions;
pub mod suggest;
pub mod tahd;
pub mod timing;
pub mod transition;
pub mod uppaal;
pub mod wts;

pub use access::{read_regular, FileError, ReadError, Root};
pub use check::{
    check, check_cached, check_cached_files, check_language, check_models, check_models_cached,
    check_parsed, check_parsed_files, check_with, Checked, Files, ModelCache, Options,
};
pub use model::CheckedMission;

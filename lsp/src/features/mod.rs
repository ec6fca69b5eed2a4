//! The language features, each a pure function of a [`View`] or an
//! [`Analysis`]: hover, definition, references, rename, completion, semantic
//! tokens, quick fixes, and the conversion of diagnostics (the outline is in
//! [`crate::outline`]). Positions are LSP's: 0-based lines and UTF-16
//! columns, converted through a [`LineIndex`].
//!
//! One file per feature; `to_proto.rs` converts to the protocol's types.

pub use missionc_diagnostics::limits::MAX_COMPLETION_ITEMS;
pub use missionc_diagnostics::limits::MAX_HOVER_REGIONS;
pub use missionc_diagnostics::limits::MAX_HOVER_USES;

mod actions;
mod completion;
mod hover;
mod navigation;
mod rename;
mod to_proto;
mod tokens;

pub use actions::*;
pub use completion::*;
pub use hover::*;
pub use navigation::*;
pub use rename::*;
pub use to_proto::*;
pub use tokens::*;

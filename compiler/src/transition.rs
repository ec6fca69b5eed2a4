//! A transition of the weighted transition system and where it comes
//! from: plain data, below the transition system (`wts.rs`) and the timing
//! model (`timing.rs`) that computes its duration.

use crate::model::RegionId;

/// Where a transition comes from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Source {
    /// A `transition` item.
    Explicit,
    /// Facet adjacency, duration from the dynamics.
    Auto,
}

impl Source {
    /// `"explicit"` or `"auto"`.
    pub fn as_str(self) -> &'static str {
        match self {
            Source::Explicit => "explicit",
            Source::Auto => "auto",
        }
    }
}

/// One transition `π → π'` with its duration.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Transition {
    /// Source region.
    pub from: RegionId,
    /// Target region.
    pub to: RegionId,
    /// Duration (positive).
    pub duration: f64,
    /// Explicit or automatic.
    pub source: Source,
}

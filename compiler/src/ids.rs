//! The ids a checked mission resolves names to, and its propositions:
//! below both the model (`model.rs`) and the formulas over them (`mitl.rs`).

/// Index of a region (a WTS state) in [`crate::CheckedMission::regions`].
#[derive(
    Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, serde::Serialize, serde::Deserialize,
)]
pub struct RegionId(pub u32);

/// Index of a label in `CheckedMission::labels`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct LabelId(pub u32);

/// An atomic proposition: a region's own name or a label.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Prop {
    /// True exactly in the region.
    Region(RegionId),
    /// True in the label's regions.
    Label(LabelId),
}

//! Resource limits of the whole pipeline, in one place.
//!
//! Every limit is checked *before* the thing it bounds is allocated, and
//! exceeding it is a diagnostic (codes `M05xx`), never a panic, a hang or a
//! runaway allocation. `ARCHITECTURE.md` and `docs/LANGUAGE.md` list them.

/// Largest mission file, in bytes (16 MiB). A 250×250 grid written out as
/// 62,500 `region` items with 1,000 labels is about 4 MiB.
pub const MAX_FILE_BYTES: usize = 16 * 1024 * 1024;

/// Most regions in a mission, counting every cell of every `grid`.
pub const MAX_REGIONS: usize = 1 << 22;

/// Largest dimension of the workspace (the length of a box corner).
pub const MAX_DIMENSION: usize = 16;

/// Most subformulas per agent, hard and soft together, after normalisation.
pub const MAX_SUBFORMULAS: usize = 32;

/// Largest TAhd location count, bounded before construction by the product
/// of the subformulas' evaluation-set sizes.
pub const MAX_TAHD_LOCATIONS: u64 = 1 << 22;

/// Deepest formula tree (operators nested in operators; chains of `&&` and
/// `||` are flat and count once).
pub const MAX_FORMULA_DEPTH: usize = 128;

/// Most operator tokens in one formula.
pub const MAX_FORMULA_OPERATORS: usize = 10_000;

/// Deepest nesting of `(`, `[` and `{`.
pub const MAX_NESTING_DEPTH: usize = 128;

/// Most diagnostics reported for one file; the rest are summarised.
pub const MAX_DIAGNOSTICS: usize = 200;

/// Most "did you mean" searches per file (each compares one name with every
/// declared name), so a file full of misspellings stays fast.
pub const MAX_SUGGESTION_SEARCHES: usize = 64;

/// Most TAhd edges `compile --emit tahd` writes out. Edges are the product
/// of the monitors' local edges, exponential in the subformula count; the
/// planner never enumerates them (it steps the monitors), only exports do.
pub const MAX_TAHD_EXPORT_EDGES: usize = 200_000;

/// Largest coordinate of a box, in metres (a million kilometres): the
/// workspace's extent, the distances κ measures and the plot's span stay
/// finite and keep about 1e-4 m of precision.
pub const MAX_COORDINATE: f64 = 1e12;

/// Longest explicit transition duration, in seconds (about 32 years): a
/// run of `MAX_REGIONS` such transitions still sums to a finite time, so no
/// schedule, bound or cost of the planner becomes infinite.
pub const MAX_DURATION: f64 = 1e9;

/// Longest source line (in bytes) a human-readable report quotes; a
/// diagnostic on a longer line gives its position without the snippet
/// (quoting a megabyte line per diagnostic would print gigabytes).
pub const MAX_QUOTED_LINE: usize = 1_000;

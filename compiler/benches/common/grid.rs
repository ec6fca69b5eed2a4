//! A `side` × `side` grid with explicit 4-neighbour transitions of `step`
//! seconds each way (no dynamics needed for its durations), cells named
//! `g_I_J` from 1. Shared by `compiler/benches/plan.rs` and `nested.rs`.

/// The grid's cell at 0-based `(i, j)`.
pub fn cell(i: usize, j: usize) -> String {
    format!("g_{}_{}", i + 1, j + 1)
}

/// Appends `adjacency explicit;`, the grid and its transitions to `s`.
pub fn explicit_grid(s: &mut String, side: usize, step: f64) {
    s.push_str("adjacency explicit;\n");
    s.push_str(&format!(
        "grid g = box [0, 0] .. [{side}, {side}] divide [{side}, {side}];\n"
    ));
    for i in 0..side {
        for j in 0..side {
            if i + 1 < side {
                s.push_str(&format!(
                    "transition {} <-> {} : {step};\n",
                    cell(i, j),
                    cell(i + 1, j)
                ));
            }
            if j + 1 < side {
                s.push_str(&format!(
                    "transition {} <-> {} : {step};\n",
                    cell(i, j),
                    cell(i, j + 1)
                ));
            }
        }
    }
}

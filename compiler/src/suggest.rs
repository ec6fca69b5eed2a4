//! "Did you mean …": the closest known name.

pub use missionc_diagnostics::limits::MAX_SUGGEST_BYTES;

/// The candidate closest to `wanted` by edit distance (optimal string
/// alignment: a swap of two neighbouring characters is one edit, as in
/// `lba` for `lab`), if it is close enough to be a plausible typo (at most a
/// third of the name's length, and at least one edit allowed).
/// The candidates may be borrowed (`&str`) or computed (a grid cell's
/// name).
pub fn closest<S: AsRef<str>>(wanted: &str, candidates: impl IntoIterator<Item = S>) -> Option<S> {
    if wanted.len() > MAX_SUGGEST_BYTES {
        return None;
    }
    let limit = (wanted.chars().count() / 3).max(1);
    let mut best: Option<(usize, S)> = None;
    for s in candidates {
        let c = s.as_ref();
        if c == wanted {
            continue;
        }
        // Cheap reject before the quadratic distance.
        if c.len().abs_diff(wanted.len()) > limit || c.len() > MAX_SUGGEST_BYTES {
            continue;
        }
        let d = strsim::osa_distance(wanted, c);
        if d <= limit
            && best
                .as_ref()
                .is_none_or(|(bd, bc)| (d, c) < (*bd, bc.as_ref()))
        {
            best = Some((d, s));
        }
    }
    best.map(|(_, c)| c)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn suggests_close_names_only() {
        assert_eq!(closest("r99", ["r9", "r1", "plant"]), Some("r9"));
        assert_eq!(closest("umax", ["u_max", "gain"]), Some("u_max"));
        assert_eq!(closest("zzzzzz", ["u_max", "gain"]), None);
        // a transposition is one edit
        assert_eq!(closest("lba", ["lab", "hall"]), Some("lab"));
        assert_eq!(closest("gian", ["gain", "u_max"]), Some("gain"));
    }

    #[test]
    fn huge_names_are_not_compared() {
        // Two 2 MiB names one edit apart: no suggestion, and at once.
        let a = "x".repeat(2 << 20);
        let b = format!("{}y", &a[1..]);
        assert_eq!(closest(&a, [b.as_str()]), None);
        // At the limit it still works.
        let a = "x".repeat(MAX_SUGGEST_BYTES);
        let b = format!("{}y", &a[1..]);
        assert_eq!(closest(&a, [b.as_str()]), Some(b.as_str()));
    }
}

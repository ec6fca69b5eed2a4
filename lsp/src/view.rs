//! An [`Analysis`] seen from the document's current text.
//!
//! While a new version is being analysed, requests are answered from the
//! last analysis when that is exact: positions of the current text are
//! mapped back to the analysed text through the edits made since, and every
//! span of the answer is mapped forward. A position inside edited text, or
//! a span that an edit touches, cannot be mapped; the request then waits for
//! the analysis of the current version ([`Stale`]). With no edits since, the
//! view is the analysis itself and never stale.

use crate::analysis::Analysis;
use lsp_types as lsp;
use missionc_diagnostics::{LineIndex, Span};

/// One replacement, in byte offsets of the text it was applied to: bytes
/// `[start, end)` became `len` new bytes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Edit {
    /// First byte replaced.
    pub start: usize,
    /// One past the last byte replaced.
    pub end: usize,
    /// Bytes inserted.
    pub len: usize,
}

/// The answer depends on text edited since the last analysis: wait for the
/// current one.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Stale;

/// Maps an offset of the edited text back to the text before `edits`
/// (oldest first). Offsets inside or at the ends of inserted text have no
/// counterpart.
pub fn back(edits: &[Edit], offset: usize) -> Option<usize> {
    let mut at = offset;
    for e in edits.iter().rev() {
        if at < e.start {
            continue;
        }
        if at <= e.start + e.len {
            return None;
        }
        at = at - e.len + (e.end - e.start);
    }
    Some(at)
}

/// Maps a span of the text before `edits` forward; a span that an edit
/// overlaps or touches (which could have changed a name) has none.
pub fn forward(edits: &[Edit], span: Span) -> Option<Span> {
    let mut s = span;
    for e in edits {
        if s.end < e.start {
            continue;
        }
        if s.start <= e.end {
            return None;
        }
        let shift = |x: usize| x - (e.end - e.start) + e.len;
        s = Span::new(shift(s.start), shift(s.end));
    }
    Some(s)
}

/// An analysis and the way from the current text to it.
pub struct View<'a> {
    /// The last analysis of the document.
    pub analysis: &'a Analysis,
    /// The document's current text.
    pub current: &'a LineIndex,
    /// The edits from the analysed text to the current one, oldest first.
    pub edits: &'a [Edit],
}

impl<'a> View<'a> {
    /// The view of an analysis of the current text.
    pub fn current(analysis: &'a Analysis) -> View<'a> {
        View {
            analysis,
            current: &analysis.lines,
            edits: &[],
        }
    }

    /// A position of the current text as an offset of the analysed text.
    pub fn offset(&self, p: lsp::Position) -> Result<usize, Stale> {
        let at = self
            .current
            .offset_utf16(p.line as usize, p.character as usize);
        back(self.edits, at).ok_or(Stale)
    }

    /// A span of the analysed text as a range of the current text.
    pub fn range(&self, span: Span) -> Result<lsp::Range, Stale> {
        let s = forward(self.edits, span).ok_or(Stale)?;
        Ok(crate::features::range(self.current, s))
    }

    /// The 1-based line, in the current text, of an offset of the analysed
    /// text (its line in the analysed text if an edit touched it).
    pub fn line(&self, offset: usize) -> usize {
        match forward(self.edits, Span::new(offset, offset)) {
            Some(s) => self.current.line_column(s.start).0,
            None => self.analysis.lines.line_column(offset).0,
        }
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]
    use super::*;

    /// Applies `edits` to `text` (each in the coordinates of the text so far).
    fn apply(text: &str, edits: &[(usize, usize, &str)]) -> (String, Vec<Edit>) {
        let mut t = text.to_string();
        let mut out = Vec::new();
        for &(start, end, new) in edits {
            t.replace_range(start..end, new);
            out.push(Edit {
                start,
                end,
                len: new.len(),
            });
        }
        (t, out)
    }

    #[test]
    fn offsets_and_spans_follow_the_edits() {
        let text = "region r1 = box [0] .. [1];\nregion r2 = box [1] .. [2];\n";
        // insert a line at the top, then change `r2`'s lower corner
        let mid = format!("// hi\n{text}");
        let one = mid.rfind("[1] ..").unwrap() + 1;
        let (new, edits) = apply(text, &[(0, 0, "// hi\n"), (one, one + 1, "1.0")]);
        assert!(new.contains("region r2 = box [1.0] .. [2];"));
        assert_eq!(&new[..6], "// hi\n");
        let r1 = text.find("r1").unwrap();
        let r2 = text.find("r2").unwrap();
        // forward: names the edits did not touch move with the text
        for at in [r1, r2] {
            let s = forward(&edits, Span::new(at, at + 2)).unwrap();
            assert_eq!(&new[s.start..s.end], &text[at..at + 2]);
            assert_eq!(back(&edits, s.start), Some(at));
        }
        // the replaced coordinate has no counterpart, nor do spans touching it
        let one = new.find("1.0").unwrap();
        assert_eq!(back(&edits, one + 1), None);
        let corner = text[r2..].find('[').unwrap() + r2;
        assert_eq!(forward(&edits, Span::new(corner, corner + 1)), None);
        // the text after the last edit shifts by the growth
        let last = text.len() - 1;
        let s = forward(&edits, Span::new(last, last + 1)).unwrap();
        assert_eq!(s.start, new.len() - 1);
    }

    #[test]
    fn a_name_extended_by_typing_is_not_mapped() {
        let text = "agent a { start r1; }";
        let r1 = text.find("r1").unwrap();
        let (new, edits) = apply(text, &[(r1 + 2, r1 + 2, "2")]);
        assert!(new.contains("r12"));
        assert_eq!(forward(&edits, Span::new(r1, r1 + 2)), None);
        assert_eq!(back(&edits, r1 + 3), None);
        assert_eq!(back(&edits, r1), Some(r1));
    }

    #[test]
    fn random_edits_map_consistently() {
        // every byte that survives a random series of edits maps back to the
        // same byte, and forward again to where it is
        let text: String = (0..400)
            .map(|i| char::from(b'a' + (i * 7 % 26) as u8))
            .collect();
        let mut rng = fastrand::Rng::with_seed(12345);
        let mut next = |n: usize| rng.usize(..n.max(1));
        for _ in 0..200 {
            let mut t = text.clone();
            let mut edits = Vec::new();
            for _ in 0..1 + next(4) {
                let start = next(t.len());
                let end = (start + next(6)).min(t.len());
                let new = "XYZ"[..next(4)].to_string();
                t.replace_range(start..end, &new);
                edits.push(Edit {
                    start,
                    end,
                    len: new.len(),
                });
            }
            for (i, b) in t.bytes().enumerate() {
                if let Some(old) = back(&edits, i) {
                    assert_eq!(text.as_bytes()[old], b);
                    if let Some(s) = forward(&edits, Span::new(old, old + 1)) {
                        assert_eq!(s.start, i);
                    }
                }
            }
        }
    }
}

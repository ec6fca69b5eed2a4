//! Byte offsets to 1-based lines and columns.

/// Line starts of a text, for turning byte offsets into positions.
///
/// Lines end at `\n` (a `\r` before it belongs to the line, so CRLF files
/// count lines like LF files). Columns count Unicode scalar values, as
/// `INTERFACES.md` requires.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct LineIndex {
    starts: Vec<usize>,
    text: String,
}

impl LineIndex {
    /// Indexes `text`.
    pub fn new(text: &str) -> LineIndex {
        let mut starts = vec![0];
        starts.extend(
            text.bytes()
                .enumerate()
                .filter(|(_, b)| *b == b'\n')
                .map(|(i, _)| i + 1),
        );
        LineIndex {
            starts,
            text: text.to_string(),
        }
    }

    /// The byte range of the line holding `offset` (without its `\n`).
    pub fn line_bounds(&self, offset: usize) -> (usize, usize) {
        let offset = offset.min(self.text.len());
        let line = self
            .starts
            .partition_point(|&s| s <= offset)
            .saturating_sub(1);
        let start = self.starts[line.min(self.starts.len() - 1)];
        let end = self
            .starts
            .get(line + 1)
            .map_or(self.text.len(), |&next| next - 1);
        (start, end.max(start))
    }

    /// 1-based line and column (in Unicode scalar values) of a byte offset.
    /// Offsets past the end or inside a character are clamped.
    pub fn line_column(&self, offset: usize) -> (usize, usize) {
        let mut offset = offset.min(self.text.len());
        while !self.text.is_char_boundary(offset) {
            offset -= 1;
        }
        let line = self
            .starts
            .partition_point(|&s| s <= offset)
            .saturating_sub(1);
        let start = self.starts[line.min(self.starts.len() - 1)];
        let column = self.text[start..offset].chars().count() + 1;
        (line + 1, column)
    }

    /// 0-based line and UTF-16 column of a byte offset (for editors).
    pub fn line_utf16(&self, offset: usize) -> (usize, usize) {
        let mut offset = offset.min(self.text.len());
        while !self.text.is_char_boundary(offset) {
            offset -= 1;
        }
        let line = self
            .starts
            .partition_point(|&s| s <= offset)
            .saturating_sub(1);
        let start = self.starts[line.min(self.starts.len() - 1)];
        let column = self.text[start..offset].encode_utf16().count();
        (line, column)
    }
    /// The byte offset of a 0-based line and UTF-16 column (an editor's
    /// position). A line past the end gives the end of the text; a column
    /// past the end of its line gives the line's end (before its `\n`); a
    /// column inside a surrogate pair gives the character's start.
    pub fn offset_utf16(&self, line: usize, column: usize) -> usize {
        let Some(&start) = self.starts.get(line) else {
            return self.text.len();
        };
        let end = self
            .starts
            .get(line + 1)
            .map_or(self.text.len(), |&next| next - 1);
        let mut units = 0;
        for (i, c) in self.text[start..end].char_indices() {
            units += c.len_utf16();
            if units > column {
                return start + i;
            }
        }
        end
    }

    /// The text indexed.
    pub fn text(&self) -> &str {
        &self.text
    }

    /// Replaces bytes `[start, end)` (clamped onto the text and onto
    /// character boundaries) with `new`, updating the line starts in place:
    /// an editor's change costs the text's move, not a re-scan of the file.
    /// Returns the range actually replaced.
    pub fn replace(&mut self, start: usize, end: usize, new: &str) -> (usize, usize) {
        let clamp = |mut at: usize| {
            at = at.min(self.text.len());
            while !self.text.is_char_boundary(at) {
                at -= 1;
            }
            at
        };
        let start = clamp(start);
        let end = clamp(end).max(start);
        self.text.replace_range(start..end, new);
        let growth = new.len() as isize - (end - start) as isize;
        // Line starts after a `\n` inside the replaced bytes go; the ones
        // after them move; the new text's own `\n`s add theirs.
        let first = self.starts.partition_point(|&s| s <= start);
        let last = self.starts.partition_point(|&s| s <= end);
        let tail: Vec<usize> = self.starts[last..]
            .iter()
            .map(|&s| s.saturating_add_signed(growth))
            .collect();
        self.starts.truncate(first);
        self.starts.extend(
            new.bytes()
                .enumerate()
                .filter(|(_, b)| *b == b'\n')
                .map(|(i, _)| start + i + 1),
        );
        self.starts.extend(tail);
        (start, end)
    }

    /// The text of a span (empty if it is not on character boundaries
    /// inside the text).
    pub fn slice(&self, span: crate::Span) -> &str {
        self.text.get(span.start..span.end).unwrap_or("")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn columns_count_scalar_values_and_crlf_lines() {
        let text = "ab\r\n□ ¬x\nz";
        let idx = LineIndex::new(text);
        assert_eq!(idx.line_column(0), (1, 1));
        assert_eq!(idx.line_column(4), (2, 1));
        let x = text.find('x').unwrap_or(0);
        assert_eq!(idx.line_column(x), (2, 4));
        assert_eq!(idx.line_column(text.len()), (3, 2));
        // inside the multi-byte `□`: clamped back to its start
        assert_eq!(idx.line_column(5), (2, 1));
    }

    #[test]
    fn utf16_positions_round_trip() {
        // `□` is one UTF-16 unit (3 bytes), `𝒢` two (4 bytes).
        let text = "a□𝒢b\r\nxy\n";
        let idx = LineIndex::new(text);
        for (offset, _) in text.char_indices().chain([(text.len(), ' ')]) {
            let (line, col) = idx.line_utf16(offset);
            if text[offset..].starts_with('\n')
                && offset > 0
                && text.as_bytes()[offset - 1] == b'\r'
            {
                continue;
            }
            assert_eq!(idx.offset_utf16(line, col), offset, "offset {offset}");
        }
        let b = text.find('b').unwrap_or(0);
        assert_eq!(idx.line_utf16(b), (0, 4));
        // inside the surrogate pair of `𝒢`: its start
        assert_eq!(idx.offset_utf16(0, 3), text.find('𝒢').unwrap_or(0));
        // past the end of a line, and past the last line
        assert_eq!(idx.offset_utf16(1, 99), text.len() - 1);
        assert_eq!(idx.offset_utf16(7, 0), text.len());
    }

    #[test]
    fn replacing_keeps_the_index_of_the_new_text() {
        let mut text = String::from("ab\nc□d\n\nef𝒢\r\ng");
        let mut idx = LineIndex::new(&text);
        let edits: [(usize, usize, &str); 7] = [
            (0, 0, "x\n"),
            (3, 6, ""),
            (2, 2, "\n\n□"),
            (5, 9, "yy\nz"),
            (100, 200, "\ntail"),
            (1, 1, ""),
            (4, 5, "𝒢"), // 5 is inside `□`: clamped back to its start
        ];
        for (s, e, new) in edits {
            let (s, e) = idx.replace(s, e, new);
            text.replace_range(s..e, new);
            assert_eq!(
                idx,
                LineIndex::new(&text),
                "after replacing {s}..{e} with {new:?}"
            );
        }
    }
}

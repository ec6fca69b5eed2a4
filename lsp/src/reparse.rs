//! Re-parsing only the items an edit touched.
//!
//! Items are independent in the grammar, and the lexer's state is fresh at
//! the end of every top-level item (bracket depth 0, the per-formula
//! operator count reset by its `;` or `}`). So for a text whose parse had
//! no diagnostic, the parse of an edited text is the old parse with the
//! items the edit touched replaced by the parse of the text between their
//! untouched neighbours, and the items after moved by the edit's growth;
//! provided that middle part parses without any diagnostic. Otherwise the
//! caller parses the whole text (which reports the errors as usual).

use missionc_diagnostics::limits::MAX_FILE_BYTES;
use missionc_grammar::ast::{Mission, Shift};

/// Where `old` and `new` differ: `(start, old end, new end)` in bytes, the
/// common prefix and suffix excluded; `None` when they are equal.
pub fn changed(old: &str, new: &str) -> Option<(usize, usize, usize)> {
    if old == new {
        return None;
    }
    let (a, b) = (old.as_bytes(), new.as_bytes());
    let prefix = a.iter().zip(b).take_while(|(x, y)| x == y).count();
    let room = a.len().min(b.len()) - prefix;
    let suffix = a
        .iter()
        .rev()
        .zip(b.iter().rev())
        .take(room)
        .take_while(|(x, y)| x == y)
        .count();
    Some((prefix, a.len() - suffix, b.len() - suffix))
}

/// Turns `ast`, the diagnostic-free parse of `old`, into the parse of `new`
/// by re-parsing only the items the change touches. Returns whether it
/// could; when not, `ast` is unchanged and the caller parses `new` whole.
pub fn reparse(old: &str, ast: &mut Mission, new: &str) -> bool {
    let Some((start, old_end, _)) = changed(old, new) else {
        return true;
    };
    if new.len() > MAX_FILE_BYTES {
        return false;
    }
    let items = &ast.items;
    // Items that end at or before the change stay (their last token, `;`
    // or `}`, cannot grow); items that start after it move. An item that
    // starts exactly where the change ends is re-parsed: the change could
    // have extended its first word.
    let lo = items.partition_point(|i| i.span.end <= start);
    let hi = items.partition_point(|i| i.span.start <= old_end);
    let from = if lo > 0 { items[lo - 1].span.end } else { 0 };
    let to_old = if hi < items.len() {
        items[hi].span.start
    } else {
        old.len()
    };
    let growth = new.len() as isize - old.len() as isize;
    let Some(to_new) = to_old.checked_add_signed(growth) else {
        return false;
    };
    let Some(middle) = new.get(from..to_new) else {
        return false;
    };
    let parsed = missionc_grammar::parse(middle);
    if !parsed.diagnostics.is_empty() {
        return false;
    }
    let Some(mut part) = parsed.mission else {
        return false;
    };
    part.items.shift(from as isize);
    let inserted = part.items.len();
    ast.items.splice(lo..hi, part.items);
    for item in &mut ast.items[lo + inserted..] {
        item.shift(growth);
    }
    true
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]
    use super::*;

    const CASE_STUDY: &str = include_str!("../../tests/fixtures/partition.mission");

    /// The AST with its spans (`Debug` prints them; `PartialEq` ignores them).
    fn full(text: &str) -> Option<String> {
        let p = missionc_grammar::parse(text);
        p.diagnostics.is_empty().then(|| format!("{:?}", p.mission))
    }

    fn check(old: &str, new: &str) -> bool {
        let mut ast = missionc_grammar::parse(old).mission.unwrap();
        if !reparse(old, &mut ast, new) {
            return false;
        }
        assert_eq!(Some(format!("{:?}", Some(ast))), full(new), "{new}");
        true
    }

    #[test]
    fn the_change_is_found() {
        assert_eq!(changed("abc", "abc"), None);
        assert_eq!(changed("abcdef", "abXYef"), Some((2, 4, 4)));
        assert_eq!(changed("aaa", "aaaa"), Some((3, 3, 4)));
        assert_eq!(changed("abc", ""), Some((0, 3, 0)));
    }

    #[test]
    fn edits_inside_items_between_them_and_of_whole_items() {
        let edits = [
            ("r10 = box [0.25, 0.50]", "r10 = box [0.25, 0.5]"),
            ("label a = r9, r11, r12;", "label a = r9, r11, r12, r13;"),
            ("hard: □ ¬a;", "hard: □ ¬a ∧ ◇≤2 c;"),
            (
                "adjacency auto;",
                "adjacency auto;\nregion extra = box [2, 2] .. [3, 3];",
            ),
            ("overapprox 1.2;", ""),
            ("// eq. (7)", "/* a comment */ // eq. (7)"),
            ("mission case_study;", "mission case_study_2;"),
            ("seed = 7;", "seed = 8;"),
        ];
        for (from, to) in edits {
            let new = CASE_STUDY.replacen(from, to, 1);
            assert!(check(CASE_STUDY, &new), "{from} -> {to}");
        }
    }

    #[test]
    fn edits_that_break_the_text_fall_back() {
        for (from, to) in [
            ("label a = r9, r11, r12;", "label a = r9, r11, r12"),
            ("dynamics plant {", "dynamics plant {{"),
            ("// eq. (7)", "/* eq. (7)"),
            ("region r13", "xregion r13"),
        ] {
            let new = CASE_STUDY.replacen(from, to, 1);
            let mut ast = missionc_grammar::parse(CASE_STUDY).mission.unwrap();
            let before = format!("{ast:?}");
            assert!(!reparse(CASE_STUDY, &mut ast, &new), "{from} -> {to}");
            assert_eq!(format!("{ast:?}"), before);
        }
    }

    #[test]
    fn random_edits_agree_with_a_whole_parse() {
        const SOUP: [&str; 12] = [
            "1",
            "0.5",
            "r1",
            " ",
            "\n",
            ";",
            "label z = r1;",
            "// c\n",
            "a",
            "_",
            "□",
            ",",
        ];
        let mut rng = fastrand::Rng::with_seed(99);
        let mut next = |n: usize| rng.usize(..n.max(1));
        let mut text = CASE_STUDY.to_string();
        let mut ast = missionc_grammar::parse(&text).mission.unwrap();
        let (mut spliced, mut whole) = (0, 0);
        for _ in 0..400 {
            let bounds: Vec<usize> = text.char_indices().map(|(i, _)| i).collect();
            let start = bounds[next(bounds.len())];
            let end = bounds
                .iter()
                .copied()
                .find(|&b| b >= start + next(4))
                .unwrap_or(text.len());
            let mut new = text.clone();
            new.replace_range(start..end, SOUP[next(SOUP.len())]);
            if full(&new).is_none() {
                continue; // the server would parse it whole and keep no AST
            }
            if reparse(&text, &mut ast, &new) {
                spliced += 1;
            } else {
                whole += 1;
                ast = missionc_grammar::parse(&new).mission.unwrap();
            }
            assert_eq!(Some(format!("{:?}", Some(&ast))), full(&new));
            text = new;
        }
        // most clean edits are spliced
        assert!(
            spliced > 10 * whole.max(1) / 2,
            "{spliced} spliced, {whole} whole"
        );
    }
}

//! Printing diagnostics: miette's graphical report for people, one JSON
//! object per line for tools (INTERFACES.md).

use miette::{GraphicalReportHandler, GraphicalTheme};
use missionc_diagnostics::{Diagnostic, LineIndex, Source, WithSource};

/// How diagnostics are printed (`--message-format`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum MessageFormat {
    /// miette's graphical report.
    Human,
    /// One JSON object per line.
    Json,
}

/// Renders diagnostics as miette reports: `color` for a terminal, `width`
/// columns. Tests use `color = false` and a fixed width so snapshots are
/// stable.
pub fn human(diags: &[Diagnostic], file: &str, text: &str, color: bool, width: usize) -> String {
    // Nothing to show: no copy or index of the source (a large file).
    if diags.is_empty() {
        return String::new();
    }
    let r = Renderer::new(file, text, color, width);
    let mut out = String::new();
    for d in diags {
        r.render(d, &mut out);
    }
    out
}

/// A file's source and line index, made once for all its diagnostics.
struct Renderer<'a> {
    file: &'a str,
    handler: GraphicalReportHandler,
    source: Source,
    index: LineIndex,
}

impl<'a> Renderer<'a> {
    fn new(file: &'a str, text: &str, color: bool, width: usize) -> Renderer<'a> {
        let theme = if color {
            GraphicalTheme::unicode()
        } else {
            GraphicalTheme::unicode_nocolor()
        };
        Renderer {
            file,
            handler: GraphicalReportHandler::new_themed(theme)
                .with_width(width)
                .with_links(false)
                .with_show_related_as_nested(true),
            source: Source::new(file, text.to_string()),
            index: LineIndex::new(text),
        }
    }

    /// Appends `d`'s report to `out`.
    fn render(&self, d: &Diagnostic, out: &mut String) {
        let (file, index) = (self.file, &self.index);
        let spans = std::iter::once(d.primary.span).chain(d.secondary.iter().map(|l| l.span));
        // miette quotes a line of context before and after.
        let longest = spans
            .flat_map(|sp| {
                let (start, end) = index.line_bounds(sp.start);
                let before = index.line_bounds(start.saturating_sub(1));
                let after = index.line_bounds(index.line_bounds(sp.end).1 + 1);
                [(start, end), before, after]
            })
            .map(|(start, end)| end - start)
            .max()
            .unwrap_or(0);
        let quoted = longest <= missionc_diagnostics::limits::MAX_QUOTED_LINE;
        // Unquoted, the position goes under the message.
        let located;
        let shown = if quoted {
            d
        } else {
            let (line, column) = index.line_column(d.primary.span.start);
            let mut copy = d.clone();
            copy.message = format!(
                "{}\nat {file}:{line}:{column} (a line of {longest} bytes, too long to quote)",
                d.message
            );
            located = copy;
            &located
        };
        let report = WithSource::new(shown, quoted.then_some(&self.source));
        if self.handler.render_report(out, &report).is_err() {
            out.push_str(&format!(
                "{}[{}]: {}\n",
                d.severity.as_str(),
                d.code.as_str(),
                d.message
            ));
        }
    }
}

/// Renders diagnostics as JSON lines.
pub fn json(diags: &[Diagnostic], file: &str, text: &str) -> String {
    if diags.is_empty() {
        return String::new();
    }
    // As `--message-format human` shows each, without colours, for tools
    // that pass the text on; the source copied and indexed once.
    let r = Renderer::new(file, text, false, 80);
    let mut out = String::new();
    for d in diags {
        let mut v = d.to_json(file, &r.index);
        let mut rendered = String::new();
        r.render(d, &mut rendered);
        v["rendered"] = rendered.into();
        out.push_str(&v.to_string());
        out.push('\n');
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use missionc_diagnostics::{Code, Span};

    /// Forty numbered lines; the byte offset of line `n` (1-based).
    fn text() -> (String, impl Fn(usize) -> usize) {
        let t: String = (1..=40).map(|i| format!("line{i:02} x;\n")).collect();
        (t, |n: usize| (n - 1) * 10)
    }

    #[test]
    fn a_far_label_gets_its_own_snippet_and_no_line_between_is_quoted() {
        let (t, at) = text();
        let d = Diagnostic::new(Code::DuplicateName, Span::new(at(35), at(35) + 6), "main")
            .label("here")
            .with(Span::new(at(3), at(3) + 6), "far away");
        let out = human(std::slice::from_ref(&d), "f", &t, false, 100);
        // The primary's line and its context, the far label's and its.
        for n in [34, 35, 36, 2, 3, 4] {
            assert!(out.contains(&format!("line{n:02}")), "line {n}:\n{out}");
        }
        // Nothing of the 29 lines between.
        for n in 6..=32 {
            assert!(!out.contains(&format!("line{n:02}")), "line {n}:\n{out}");
        }
        assert!(out.contains("far away"), "{out}");
        // The far label comes after the main snippet, as a note.
        assert!(out.find("line35").unwrap() < out.find("far away").unwrap());
    }

    #[test]
    fn near_labels_stay_in_one_snippet() {
        let (t, at) = text();
        let d = Diagnostic::new(Code::DuplicateName, Span::new(at(10), at(10) + 6), "main")
            .label("here")
            .with(Span::new(at(14), at(14) + 6), "near");
        let out = human(std::slice::from_ref(&d), "f", &t, false, 100);
        assert_eq!(out.matches("╭─[f:").count(), 1, "{out}");
        assert!(out.contains("near") && out.contains("line12"), "{out}");
    }
}

//! Diagnostics shared by every stage of `missionc`.
//!
//! One [`Diagnostic`] type for all stages keeps the CLI, the JSON output and
//! (later) the language server uniform: a stable [`Code`] from the registry in
//! [`codes`], a primary span, secondary labels and an optional help line.
//! Resource limits of the whole pipeline live in [`limits`], so that they are
//! documented in one place.
//!
//! This crate does no IO and no terminal rendering: it implements
//! [`miette::Diagnostic`] through [`WithSource`]; the CLI picks a handler.

pub mod codes;
pub mod limits;
mod lines;

pub use codes::Code;
pub use lines::LineIndex;

use std::fmt;

/// A byte range `[start, end)` in a source text.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, PartialOrd, Ord, serde::Serialize)]
pub struct Span {
    /// First byte.
    pub start: usize,
    /// One past the last byte.
    pub end: usize,
}

impl Span {
    /// A span from `start` to `end` (swapped if given backwards).
    pub fn new(start: usize, end: usize) -> Span {
        if start <= end {
            Span { start, end }
        } else {
            Span {
                start: end,
                end: start,
            }
        }
    }

    /// Length in bytes.
    pub fn len(&self) -> usize {
        self.end - self.start
    }

    /// Whether the span covers no byte.
    pub fn is_empty(&self) -> bool {
        self.start == self.end
    }

    /// The smallest span covering both.
    pub fn to(self, other: Span) -> Span {
        Span {
            start: self.start.min(other.start),
            end: self.end.max(other.end),
        }
    }
}

impl From<std::ops::Range<usize>> for Span {
    fn from(r: std::ops::Range<usize>) -> Span {
        Span::new(r.start, r.end)
    }
}

/// How bad a diagnostic is.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Severity {
    /// The input cannot be used; commands stop with exit code 1.
    Error,
    /// The input is usable but probably not what was meant.
    Warning,
}

impl Severity {
    /// `"error"` or `"warning"`, as in the JSON output.
    pub fn as_str(self) -> &'static str {
        match self {
            Severity::Error => "error",
            Severity::Warning => "warning",
        }
    }
}

/// A message attached to a span.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Label {
    /// Where.
    pub span: Span,
    /// What to say there (may be empty).
    pub message: String,
}

/// One problem found in a mission file.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("{message}")]
pub struct Diagnostic {
    /// Stable code from the registry.
    pub code: Code,
    /// Error or warning (the code's default unless overridden).
    pub severity: Severity,
    /// One line, lowercase, no final period, user input in backticks.
    pub message: String,
    /// The primary span and its label.
    pub primary: Label,
    /// Further labelled spans (the earlier declaration, the other region…).
    /// (A boxed slice, not a `Vec`, to keep `Diagnostic` under clippy's
    /// `result_large_err` bound: `Result<_, Diagnostic>` is common.)
    pub secondary: Box<[Label]>,
    /// What to do about it.
    pub help: Option<String>,
    /// A replacement for the primary span's text that fixes the problem
    /// (the name a "did you mean" names): an editor's quick fix. (Boxed
    /// twice, a thin pointer, for the size bound noted at `secondary`.)
    pub suggestion: Option<Box<String>>,
}

impl Diagnostic {
    /// A diagnostic with the code's default severity and an empty primary label.
    pub fn new(code: Code, span: Span, message: impl Into<String>) -> Diagnostic {
        Diagnostic {
            code,
            severity: code.default_severity(),
            message: message.into(),
            primary: Label {
                span,
                message: String::new(),
            },
            secondary: Box::default(),
            help: None,
            suggestion: None,
        }
    }

    /// Sets the primary label's message.
    pub fn label(mut self, message: impl Into<String>) -> Diagnostic {
        self.primary.message = message.into();
        self
    }

    /// Adds a secondary label.
    pub fn with(mut self, span: Span, message: impl Into<String>) -> Diagnostic {
        let mut labels = std::mem::take(&mut self.secondary).into_vec();
        labels.push(Label {
            span,
            message: message.into(),
        });
        self.secondary = labels.into_boxed_slice();
        self
    }

    /// Sets the help line.
    pub fn help(mut self, help: impl Into<String>) -> Diagnostic {
        self.help = Some(help.into());
        self
    }

    /// Sets the help line if there is one.
    pub fn maybe_help(mut self, help: Option<String>) -> Diagnostic {
        self.help = help;
        self
    }

    /// Offers `name` as the fix for the primary span, if there is one: the
    /// help becomes "did you mean `name`?" and `name` the suggestion.
    pub fn did_you_mean(mut self, name: Option<String>) -> Diagnostic {
        if let Some(name) = name {
            self.help = Some(format!("did you mean `{name}`?"));
            self.suggestion = Some(Box::new(name));
        }
        self
    }

    /// Whether this is an error (as opposed to a warning).
    pub fn is_error(&self) -> bool {
        self.severity == Severity::Error
    }

    /// Clamps every span into `text` and onto character boundaries, so that a
    /// renderer can never slice outside the source.
    pub fn clamp_to(&mut self, text: &str) {
        let fix = |s: &mut Span| {
            let mut start = s.start.min(text.len());
            while !text.is_char_boundary(start) {
                start -= 1;
            }
            let mut end = s.end.clamp(start, text.len());
            while !text.is_char_boundary(end) {
                end += 1;
            }
            *s = Span { start, end };
        };
        fix(&mut self.primary.span);
        for l in &mut self.secondary {
            fix(&mut l.span);
        }
    }

    /// The JSON object of `INTERFACES.md` (one per line on stderr).
    pub fn to_json(&self, file: &str, index: &LineIndex) -> serde_json::Value {
        let span = |s: Span| {
            let (line, column) = index.line_column(s.start);
            let (end_line, end_column) = index.line_column(s.end);
            serde_json::json!({
                "offset": s.start, "length": s.len(), "line": line, "column": column,
                "end_line": end_line, "end_column": end_column,
            })
        };
        let mut labels = Vec::with_capacity(1 + self.secondary.len());
        labels.push(
            serde_json::json!({"message": self.primary.message, "span": span(self.primary.span)}),
        );
        for l in &self.secondary {
            labels.push(serde_json::json!({"message": l.message, "span": span(l.span)}));
        }
        serde_json::json!({
            "severity": self.severity.as_str(),
            "code": self.code.as_str(),
            "message": self.message,
            "file": file,
            "span": span(self.primary.span),
            "labels": labels,
            "help": self.help,
        })
    }
}

fn by_position(a: &Diagnostic, b: &Diagnostic) -> std::cmp::Ordering {
    (a.primary.span.start, a.primary.span.end, a.code).cmp(&(
        b.primary.span.start,
        b.primary.span.end,
        b.code,
    ))
}

/// Sorts diagnostics by position (then code), errors and warnings mixed, and
/// caps them at [`limits::MAX_DIAGNOSTICS`] with a final note; past the cap
/// errors are kept before warnings.
pub fn finish(mut diags: Vec<Diagnostic>, text: &str) -> Vec<Diagnostic> {
    for d in &mut diags {
        d.clamp_to(text);
    }
    // Notes of an earlier cap say what was not read; they go into this
    // cap's note (its count is recomputed).
    let mut notes: Vec<String> = Vec::new();
    diags.retain(|d| {
        if d.code != Code::TooManyDiagnostics {
            return true;
        }
        for part in d.message.split("; ") {
            if !part.ends_with("more diagnostics were not shown")
                && !notes.iter().any(|n| n == part)
            {
                notes.push(part.to_string());
            }
        }
        false
    });
    diags.sort_by(by_position);
    diags.dedup_by(|a, b| {
        a.code == b.code && a.primary.span == b.primary.span && a.message == b.message
    });
    if diags.len() > limits::MAX_DIAGNOSTICS {
        let omitted = diags.len() - limits::MAX_DIAGNOSTICS;
        // Errors are kept before warnings, so that no error (a limit that
        // was hit, say) hides behind a page of warnings; then back to
        // position order.
        if diags.iter().any(|d| !d.is_error()) {
            diags.sort_by_key(|d| !d.is_error());
            diags.truncate(limits::MAX_DIAGNOSTICS);
            diags.sort_by(by_position);
        }
        diags.truncate(limits::MAX_DIAGNOSTICS);
        notes.insert(0, format!("{omitted} more diagnostics were not shown"));
    }
    if !notes.is_empty() {
        let end = text.len();
        diags.push(
            Diagnostic::new(
                Code::TooManyDiagnostics,
                Span::new(end, end),
                notes.join("; "),
            )
            .help("fix the problems above and check again"),
        );
    }
    diags
}

/// A named source text for miette's handlers that reports columns in
/// Unicode scalar values, as `INTERFACES.md` counts them. miette counts
/// bytes, so its report header said `9:33` for a name after five
/// multi-byte operators at scalar column 24. Only the header's read (the
/// primary span without context lines) is changed; miette lays the snippet
/// out from the bytes.
pub struct Source(miette::NamedSource<String>);

impl Source {
    /// A source named `name` (the file as the user wrote it).
    pub fn new(name: &str, text: String) -> Source {
        Source(miette::NamedSource::new(name, text))
    }
}

impl miette::SourceCode for Source {
    fn read_span<'a>(
        &'a self,
        span: &miette::SourceSpan,
        before: usize,
        after: usize,
    ) -> Result<Box<dyn miette::SpanContents<'a> + 'a>, miette::MietteError> {
        let contents = self.0.read_span(span, before, after)?;
        if before != 0 || after != 0 {
            return Ok(contents);
        }
        let text = self.0.inner();
        let mut at = span.offset().min(text.len());
        while !text.is_char_boundary(at) {
            at -= 1;
        }
        let line_start = text[..at].rfind('\n').map_or(0, |i| i + 1);
        let column = text[line_start..at].chars().count();
        Ok(Box::new(miette::MietteSpanContents::new_named(
            self.0.name().to_string(),
            contents.data(),
            *contents.span(),
            contents.line(),
            column,
            contents.line_count(),
        )))
    }
}

/// Lines between a secondary label and the primary one beyond which the
/// report shows the secondary in a note of its own, with its own snippet,
/// instead of quoting every line between them.
pub const NEAR_LINES: usize = 6;

/// A diagnostic together with its source text, for miette's handlers.
pub struct WithSource<'a> {
    /// The diagnostic.
    pub diagnostic: &'a Diagnostic,
    /// The named source it points into; without it the report has no
    /// snippet (a line too long to quote).
    pub source: Option<&'a Source>,
    /// The secondary labels more than [`NEAR_LINES`] from the primary one,
    /// each a note with its own snippet.
    notes: Vec<Note<'a>>,
}

impl<'a> WithSource<'a> {
    /// `diagnostic` over `source`, its far labels as notes.
    pub fn new(diagnostic: &'a Diagnostic, source: Option<&'a Source>) -> WithSource<'a> {
        let notes = match source {
            Some(src) => {
                let text = src.0.inner();
                let at = diagnostic.primary.span.start;
                diagnostic
                    .secondary
                    .iter()
                    .filter(|l| lines_between(text, at, l.span.start) > NEAR_LINES)
                    .map(|label| Note { label, source: src })
                    .collect()
            }
            None => Vec::new(),
        };
        WithSource {
            diagnostic,
            source,
            notes,
        }
    }

    fn is_note(&self, l: &Label) -> bool {
        self.notes.iter().any(|n| std::ptr::eq(n.label, l))
    }
}

/// Line breaks between two byte offsets of `text`.
fn lines_between(text: &str, a: usize, b: usize) -> usize {
    let (lo, hi) = (a.min(b).min(text.len()), a.max(b).min(text.len()));
    text.as_bytes()[lo..hi]
        .iter()
        .filter(|&&c| c == b'\n')
        .count()
}

/// A far secondary label, reported after its diagnostic with its own
/// snippet.
struct Note<'a> {
    label: &'a Label,
    source: &'a Source,
}

impl fmt::Debug for Note<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        fmt::Debug::fmt(self.label, f)
    }
}

impl fmt::Display for Note<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.label.message.is_empty() {
            f.write_str("see also")
        } else {
            f.write_str(&self.label.message)
        }
    }
}

impl std::error::Error for Note<'_> {}

impl miette::Diagnostic for Note<'_> {
    fn severity(&self) -> Option<miette::Severity> {
        Some(miette::Severity::Advice)
    }

    fn source_code(&self) -> Option<&dyn miette::SourceCode> {
        Some(self.source)
    }

    fn labels(&self) -> Option<Box<dyn Iterator<Item = miette::LabeledSpan> + '_>> {
        Some(Box::new(std::iter::once(
            miette::LabeledSpan::new_primary_with_span(
                None,
                (self.label.span.start, self.label.span.len()),
            ),
        )))
    }
}

impl fmt::Debug for WithSource<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        fmt::Debug::fmt(self.diagnostic, f)
    }
}

impl fmt::Display for WithSource<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.diagnostic.message)
    }
}

impl std::error::Error for WithSource<'_> {}

impl miette::Diagnostic for WithSource<'_> {
    fn code<'b>(&'b self) -> Option<Box<dyn fmt::Display + 'b>> {
        Some(Box::new(self.diagnostic.code.as_str()))
    }

    fn severity(&self) -> Option<miette::Severity> {
        Some(match self.diagnostic.severity {
            Severity::Error => miette::Severity::Error,
            Severity::Warning => miette::Severity::Warning,
        })
    }

    fn help<'b>(&'b self) -> Option<Box<dyn fmt::Display + 'b>> {
        self.diagnostic
            .help
            .as_ref()
            .map(|h| Box::new(h) as Box<dyn fmt::Display>)
    }

    fn source_code(&self) -> Option<&dyn miette::SourceCode> {
        self.source.map(|s| s as &dyn miette::SourceCode)
    }

    fn labels(&self) -> Option<Box<dyn Iterator<Item = miette::LabeledSpan> + '_>> {
        let d = self.diagnostic;
        let text = |m: &str| {
            if m.is_empty() {
                None
            } else {
                Some(m.to_string())
            }
        };
        let primary = miette::LabeledSpan::new_primary_with_span(
            text(&d.primary.message),
            (d.primary.span.start, d.primary.span.len()),
        );
        let rest = d
            .secondary
            .iter()
            .filter(|l| !self.is_note(l))
            .map(move |l| {
                miette::LabeledSpan::new_with_span(text(&l.message), (l.span.start, l.span.len()))
            });
        Some(Box::new(std::iter::once(primary).chain(rest)))
    }

    fn related<'b>(&'b self) -> Option<Box<dyn Iterator<Item = &'b dyn miette::Diagnostic> + 'b>> {
        if self.notes.is_empty() {
            return None;
        }
        Some(Box::new(
            self.notes.iter().map(|n| n as &dyn miette::Diagnostic),
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_cap_keeps_errors_before_warnings() {
        let text = "x".repeat(1000);
        let mut diags: Vec<Diagnostic> = (0..limits::MAX_DIAGNOSTICS + 50)
            .map(|i| Diagnostic::new(Code::LeavesCorridor, Span::new(i, i + 1), "warning"))
            .collect();
        // one error after all the warnings
        diags.push(Diagnostic::new(
            Code::IntegrationBudget,
            Span::new(900, 901),
            "budget",
        ));
        let out = finish(diags, &text);
        assert_eq!(out.len(), limits::MAX_DIAGNOSTICS + 1);
        assert!(out.iter().any(|d| d.code == Code::IntegrationBudget));
        assert_eq!(out.last().map(|d| d.code), Some(Code::TooManyDiagnostics));
        // still in position order
        let starts: Vec<usize> = out[..out.len() - 1]
            .iter()
            .map(|d| d.primary.span.start)
            .collect();
        assert!(starts.windows(2).all(|w| w[0] <= w[1]));
    }
}

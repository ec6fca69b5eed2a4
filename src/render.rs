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
    let theme = if color {
        GraphicalTheme::unicode()
    } else {
        GraphicalTheme::unicode_nocolor()
    };
    let handler = GraphicalReportHandler::new_themed(theme)
        .with_width(width)
        .with_links(false);
    let source = Source::new(file, text.to_string());
    let mut out = String::new();
    for d in diags {
        let report = WithSource {
            diagnostic: d,
            source: &source,
        };
        if handler.render_report(&mut out, &report).is_err() {
            out.push_str(&format!(
                "{}[{}]: {}\n",
                d.severity.as_str(),
                d.code.as_str(),
                d.message
            ));
        }
    }
    out
}

/// Renders diagnostics as JSON lines.
pub fn json(diags: &[Diagnostic], file: &str, text: &str) -> String {
    let index = LineIndex::new(text);
    let mut out = String::new();
    for d in diags {
        out.push_str(&d.to_json(file, &index).to_string());
        out.push('\n');
    }
    out
}

//! The entry points of the fuzz targets (`fuzz/`), also replayed on stable by
//! `tests/fuzz_regressions.rs` on every file under `fuzz/regressions/`: one
//! implementation of what a target runs, so a crash found by fuzzing stays
//! fixed. Each returns normally on every input; a panic is the finding.

use crate::plan::{Product, Search};
use crate::tahd::Tahd;
use crate::wts::Wts;
use missionc_diagnostics::Severity;

/// Most labels each plan search of [`pipeline`] may create: small, so that
/// one input takes milliseconds.
pub const FUZZ_SEARCH_LABELS: usize = 20_000;

/// Most edges [`pipeline`] exports per automaton.
pub const FUZZ_EXPORT_EDGES: usize = 5_000;

/// Lexer, parser and checker (feasibility included) on arbitrary bytes, read
/// as the command line reads a file (lossy UTF-8).
pub fn check_bytes(data: &[u8]) {
    let text = String::from_utf8_lossy(data);
    let checked = crate::check(&text);
    for d in &checked.diagnostics {
        // Every diagnostic's span lies in the text.
        assert!(
            d.primary.span.end <= text.len() && d.primary.span.start <= d.primary.span.end,
            "{d:?} outside a text of {} bytes",
            text.len()
        );
    }
}

/// `check`, `compile --emit tahd` and `plan` (both searches, with
/// [`FUZZ_SEARCH_LABELS`]) on a mission's text.
pub fn pipeline(text: &str) {
    let checked = crate::check(text);
    let Some(m) = checked.mission else {
        return;
    };
    if checked
        .diagnostics
        .iter()
        .any(|d| d.severity == Severity::Error)
    {
        return;
    }
    let mut plants: Vec<Option<Wts>> = (0..m.dynamics.len()).map(|_| None).collect();
    for agent in &m.agents {
        let tahd = Tahd::build(&m, agent);
        if let Some(edges) = crate::emit::tahd_edges(&tahd, FUZZ_EXPORT_EDGES) {
            let _ = crate::emit::tahd_text(&tahd, &edges);
        }
        let wts = plants[agent.dynamics]
            .get_or_insert_with(|| Wts::build(&m, &m.dynamics[agent.dynamics]).0);
        let mut product = Product::new(&m, agent, wts, &tahd);
        product.label_budget = FUZZ_SEARCH_LABELS;
        let Some(start) = product.initial() else {
            continue;
        };
        let exact = product.plan(start, agent.preference.h, Search::Exact);
        let paper = product.plan(start, agent.preference.h, Search::Paper);
        if let (Ok(e), Ok(p)) = (&exact, &paper) {
            // The exact search is never worse than the paper's.
            assert!(
                e.dh <= p.dh + 1e-9 * p.dh.abs().max(1.0),
                "exact {} worse than paper {}",
                e.dh,
                p.dh
            );
        }
    }
}

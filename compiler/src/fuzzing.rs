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

/// The separator of [`map_files`]'s parts.
pub const MAP_PARTS: &[u8] = b"\n%%\n";

/// A `map` item's files from arbitrary bytes: up to four parts separated by
/// [`MAP_PARTS`], the YAML file, its image (whatever the YAML names it), a
/// label image and further text inside the `map` block (`merge = 3;`).
/// Checked (feasibility included) with an agent on the map's first cell,
/// then planned as [`pipeline`] plans. Returns the check's diagnostics.
pub fn map_files(data: &[u8]) -> Vec<missionc_diagnostics::Diagnostic> {
    let mut parts: Vec<&[u8]> = Vec::new();
    let mut rest = data;
    while parts.len() < 3 {
        match rest.windows(MAP_PARTS.len()).position(|w| w == MAP_PARTS) {
            Some(i) => {
                parts.push(&rest[..i]);
                rest = &rest[i + MAP_PARTS.len()..];
            }
            None => break,
        }
    }
    parts.push(rest);
    let part = |i: usize| parts.get(i).copied().unwrap_or_default().to_vec();
    let (yaml, image, label) = (part(0), part(1), part(2));
    let extra =
        String::from_utf8_lossy(parts.get(3).copied().unwrap_or_default()).replace(['{', '}'], "");
    let text = format!(
        "map m {{ file = \"m.yaml\"; occupied = red; unknown = grey; \
         labels {{ wet = \"w.pgm\"; dry = [0, 0, 1, 1]; }} {extra} }}\n\
         dynamics d {{ A = [[0, 0], [0, 0]]; B = [[1, 0], [0, 1]]; u_max = 4; }}\n\
         agent a {{ dynamics d; start m_1_1; hard: G !red; soft: F <= 5 wet && G !grey; }}\n"
    );
    let files = |rel: &str| -> Result<Vec<u8>, crate::FileError> {
        Ok(match rel {
            "m.yaml" => yaml.clone(),
            "w.pgm" => label.clone(),
            _ => image.clone(),
        })
    };
    let checked = crate::check_cached_files(
        &text,
        crate::Options::default(),
        &mut crate::ModelCache::default(),
        Some(&files),
    );
    let diagnostics = checked.diagnostics.clone();
    plan_checked(checked);
    diagnostics
}

/// `check`, `compile --emit tahd` and `plan` (both searches, with
/// [`FUZZ_SEARCH_LABELS`]) on a mission's text.
pub fn pipeline(text: &str) {
    plan_checked(crate::check(text));
}

/// The automata and plans of a checked mission, as [`pipeline`] makes them.
fn plan_checked(checked: crate::Checked) {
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
        let exact = product.plan(&start, agent.preference.h, Search::Exact);
        let paper = product.plan(&start, agent.preference.h, Search::Paper);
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

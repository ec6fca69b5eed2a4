#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic, missing_docs)]
//! A newer version arriving while the slow model stage of an older one runs:
//! requests are answered, the newer version is analysed to the end, and the
//! older one's stale diagnostics are never reported complete. (The server
//! cancels the older stage then; that a cancelled stage stops and caches
//! nothing incomplete is `compiler/tests/model_cache.rs`.)

use crate::client;

use client::Client;
use serde_json::json;

const URI: &str = "file:///work/slow.mission";

/// A 300×300 grid whose automatic durations need more integration than
/// the budget allows: the model stage integrates for a while (about a
/// second in a release build) before it gives up with M0511.
const SLOW: &str = "grid c = box [0, 0] .. [300, 300] divide [300, 300];\n\
region goal = box [300, 0] .. [301, 1];\n\
dynamics p { A = [[0.01, 0], [0, 0.02]]; B = [[1, 0], [0, 1]]; u_max = 5; gain = 1; }\n\
agent a { dynamics p; start c_1_1; soft: F <= 9 goal; }\n";

#[test]
fn a_newer_version_cancels_the_slow_model_stage_of_an_older_one() {
    let mut c = Client::memory();
    // Publish the language stage at once, without waiting for the models.
    c.initialize_with(json!({"earlyDiagnosticsMs": 0}));
    c.open(URI, 1, SLOW);
    // The language stage of version 1 is out: its model stage runs now.
    assert_eq!(c.published(URI, 1), 0);
    // Version 2 drops the drift: durations in closed form, a quick model stage.
    let at = SLOW.find("0.01, 0], [0, 0.02").unwrap();
    let line = SLOW[..at].matches('\n').count() as u32;
    let col = (at - SLOW[..at].rfind('\n').unwrap() - 1) as u32;
    let old = "0.01, 0], [0, 0.02";
    c.change(
        URI,
        2,
        (line, col),
        (line, col + old.len() as u32),
        "0, 0], [0, 0",
    );
    // A request on version 2 is answered.
    let r = c.call(
        "textDocument/documentSymbol",
        json!({"textDocument": {"uri": URI}}),
    );
    assert!(r.as_array().is_some_and(|s| !s.is_empty()), "{r}");
    let diags = c.checked(URI, 2);
    assert!(
        diags.iter().all(|d| d["code"] != "M0511"),
        "version 2 needs no integration: {diags:?}"
    );
    // Version 1's model stage was stopped, not finished and published.
    let stale = c
        .notifications
        .iter()
        .any(|m| m["method"] == "$/missionc/checked" && m["params"]["version"] == 1);
    assert!(
        !stale,
        "version 1 was checked to the end: {:?}",
        c.notifications
    );
    c.shutdown().unwrap();
}

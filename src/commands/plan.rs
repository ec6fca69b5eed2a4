//! `missionc plan`: the least-violating plan of each agent, as a table or JSON.

use crate::cli::*;
use crate::render::MessageFormat;
use crate::shared::*;
use crate::{EXIT_INPUT, EXIT_OK};
use std::path::Path;

pub(crate) fn plan(
    fmt: MessageFormat,
    file: &Path,
    agent: Option<&str>,
    h: Option<f64>,
    search: SearchArg,
    format: Report,
) -> i32 {
    use missionc_compiler::plan::{plan_agent, Search};
    if let Some(h) = h {
        if !(0.0..=1.0).contains(&h) {
            return usage_error(&format!("--h must lie in [0, 1], got {h}"));
        }
    }
    // Feasibility is explained per agent below, with `feasible: false`.
    let (src, m) = match load_mission(fmt, file, missionc_compiler::Options { feasibility: false })
    {
        Ok(x) => x,
        Err(code) => return code,
    };
    if let Some(a) = agent {
        if !m.agents.iter().any(|x| x.name == a) {
            return no_agent(&m, a);
        }
    }
    let search = match search {
        SearchArg::Exact => Search::Exact,
        SearchArg::Paper => Search::Paper,
    };
    let mut code = EXIT_OK;
    let mut agents_json = Vec::new();
    let mut text = String::new();
    for a in m
        .agents
        .iter()
        .filter(|a| agent.is_none_or(|n| n == a.name))
    {
        let h = h.unwrap_or(a.preference.h);
        let t0 = std::time::Instant::now();
        let result = plan_agent(&m, a, h, search);
        let micros = t0.elapsed().as_micros() as u64;
        match result {
            Ok(p) => {
                let run: Vec<serde_json::Value> = p
                    .steps
                    .iter()
                    .map(|s| serde_json::json!({"region": m.regions[s.state.region.0 as usize].name, "time": s.time}))
                    .collect();
                agents_json.push(serde_json::json!({
                    "agent": a.name, "h": h, "search": search.as_str(), "feasible": true, "run": run,
                    "dc": p.dc, "dd": p.dd, "dh": p.dh,
                    "stats": {"product_states": p.stats.product_states, "labels_created": p.stats.labels_created,
                              "labels_expanded": p.stats.labels_expanded, "micros": micros},
                }));
                text.push_str(&plan_table(&m, a, h, search.as_str(), &p));
            }
            Err(d) => {
                print_diagnostics(fmt, &src, std::slice::from_ref(&d));
                code = EXIT_INPUT;
                agents_json.push(serde_json::json!({
                    "agent": a.name, "h": h, "search": search.as_str(), "feasible": false, "reason": d.message,
                }));
                text.push_str(&format!("agent {}: no plan ({})\n", a.name, d.message));
            }
        }
    }
    let out = match format {
        Report::Json => format!(
            "{:#}\n",
            serde_json::json!({"mission": m.name, "agents": agents_json})
        ),
        _ => text,
    };
    let written = write_output(&None, &out);
    if code == EXIT_OK {
        written
    } else {
        code
    }
}

/// The readable table of a plan: each step with its time and accrued costs.
pub(crate) fn plan_table(
    m: &missionc_compiler::CheckedMission,
    a: &missionc_compiler::model::Agent,
    h: f64,
    search: &str,
    p: &missionc_compiler::plan::Plan,
) -> String {
    let mut s = format!(
        "agent {} (h = {h}, {search} search): dc = {:.4}, dd = {:.4}, dh = {:.4}\n",
        a.name, p.dc, p.dd, p.dh
    );
    s.push_str(&format!(
        "  {:>4}  {:<12} {:>9} {:>9} {:>9} {:>9}\n",
        "step", "region", "time", "dc", "dd", "dh"
    ));
    for (i, st) in p.steps.iter().enumerate() {
        s.push_str(&format!(
            "  {:>4}  {:<12} {:>9.4} {:>9.4} {:>9.4} {:>9.4}\n",
            i,
            m.regions[st.state.region.0 as usize].name,
            st.time,
            st.dc,
            st.dd,
            h * st.dc + (1.0 - h) * st.dd
        ));
    }
    s.push_str(&format!(
        "  {} product states, {} labels created, {} expanded\n",
        p.stats.product_states, p.stats.labels_created, p.stats.labels_expanded
    ));
    s
}

//! `missionc plan`: the least-violating plan of each agent, as a table,
//! JSON, CSV or YAML waypoints.

use crate::args::*;
use crate::ctx::{Ctx, Exit, Stop};
use crate::shared::*;
use crate::{EXIT_INPUT, EXIT_OK};
use std::path::Path;
use std::path::PathBuf;

/// The flags of `missionc plan` (its `--help`; the subcommand's own line
/// is the doc comment of `Command::Plan`).
#[derive(clap::Args, Debug)]
pub struct PlanArgs {
    /// Mission file.
    pub file: PathBuf,
    /// Only this agent.
    #[arg(long)]
    pub agent: Option<String>,
    /// Preference h in [0, 1] (default: the agent's).
    #[arg(long)]
    pub h: Option<f64>,
    /// Which search.
    #[arg(long, value_enum, default_value_t = SearchArg::Exact)]
    pub search: SearchArg,
    /// Memory each agent's search may use, in MiB (past it: M0524).
    #[arg(long = "max-memory", value_name = "MIB", default_value_t = 2048,
          value_parser = clap::value_parser!(u64).range(1..=1 << 40))]
    pub max_memory: u64,
    /// Output format: `csv` has one row per step (pandas, MATLAB),
    /// `waypoints` a YAML list of poses per agent (a ROS navigation
    /// client's sequence of goals).
    #[arg(long, value_enum, default_value_t = PlanFormat::Text)]
    pub format: PlanFormat,
    /// Write to this file instead of stdout.
    #[arg(short = 'o', long = "output")]
    pub output: Option<PathBuf>,
}

/// Runs the subcommand.
pub(crate) fn command(cx: &Ctx, a: PlanArgs) -> Exit {
    plan(
        cx,
        &a.file,
        a.agent.as_deref(),
        (a.h, a.search, a.max_memory << 20),
        a.format,
        &a.output,
    )
}

pub(crate) fn plan(
    cx: &Ctx,
    file: &Path,
    agent: Option<&str>,
    (h, search, max_memory): (Option<f64>, SearchArg, u64),
    format: PlanFormat,
    output: &Option<std::path::PathBuf>,
) -> Exit {
    if let Some(stop) = output_over_input(cx, file, output) {
        return Err(stop);
    }
    use missionc_compiler::plan::Search;
    if let Some(h) = h {
        if !(0.0..=1.0).contains(&h) {
            return Err(usage_error(cx, &format!("--h must lie in [0, 1], got {h}")));
        }
    }
    // Feasibility is explained per agent below, with `feasible: false`. The
    // transition systems the check builds are the ones planned on.
    let mut cache = missionc_compiler::ModelCache::one_shot();
    let (src, m) = load_mission_cached(
        cx,
        file,
        missionc_compiler::Options { feasibility: false },
        &mut cache,
    )?;
    if let Some(a) = agent {
        if !m.agents.iter().any(|x| x.name == a) {
            return Err(no_agent(cx, &m, a));
        }
    }
    let search = match search {
        SearchArg::Exact => Search::Exact,
        SearchArg::Paper => Search::Paper,
    };
    let mut code = EXIT_OK;
    let mut agents_json = Vec::new();
    let mut text = String::new();
    let mut plans: Vec<(
        &missionc_compiler::model::Agent,
        f64,
        missionc_compiler::plan::Plan,
    )> = Vec::new();
    let chosen: Vec<&missionc_compiler::model::Agent> = m
        .agents
        .iter()
        .filter(|a| agent.is_none_or(|n| n == a.name))
        .collect();
    // Agents plan independently: on every core, each on its plant's one
    // transition system (built by the check, else here).
    let results: Vec<(
        Result<missionc_compiler::plan::Plan, missionc_diagnostics::Diagnostic>,
        u64,
    )> = {
        use rayon::prelude::*;
        let cache = &cache;
        let m = &m;
        chosen
            .par_iter()
            .map(|a| {
                let h = h.unwrap_or(a.preference.h);
                let t0 = std::time::Instant::now();
                let plant = &m.dynamics[a.dynamics];
                let built;
                let wts = match cache.wts(plant) {
                    Some(w) => w,
                    None => {
                        built = missionc_compiler::wts::Wts::build(m, plant).0;
                        &built
                    }
                };
                let tahd = missionc_compiler::tahd::Tahd::build(m, a);
                let mut product = missionc_compiler::plan::Product::new(m, a, wts, &tahd);
                product.label_budget =
                    missionc_compiler::plan::labels_for_memory(max_memory, search);
                let result = missionc_compiler::plan::plan_from_start(&product, h, search);
                (result, t0.elapsed().as_micros() as u64)
            })
            .collect()
    };
    for (a, (result, micros)) in chosen.iter().copied().zip(results) {
        let h = h.unwrap_or(a.preference.h);
        match result {
            Ok(p) => {
                let run: Vec<serde_json::Value> = p
                    .steps
                    .iter()
                    .map(|s| serde_json::json!({"region": m.regions.get(s.state.region.0 as usize).name, "time": s.time}))
                    .collect();
                let mut json = serde_json::json!({
                    "agent": a.name, "h": h, "search": search.as_str(), "feasible": true, "run": run,
                    "dc": p.dc, "dd": p.dd, "dh": p.dh,
                    "stats": {"product_states": p.stats.product_states, "labels_created": p.stats.labels_created,
                              "labels_expanded": p.stats.labels_expanded, "micros": micros},
                });
                if let Some(period) = period(&p) {
                    json["cycle"] = p
                        .cycle
                        .iter()
                        .map(|s| serde_json::json!({"region": m.regions.get(s.state.region.0 as usize).name, "time": s.time}))
                        .collect();
                    json["period"] = period.into();
                }
                agents_json.push(json);
                text.push_str(&plan_table(&m, a, h, search.as_str(), &p));
                plans.push((a, h, p));
            }
            Err(d) => {
                print_diagnostics(cx, &src, std::slice::from_ref(&d));
                code = EXIT_INPUT;
                agents_json.push(serde_json::json!({
                    "agent": a.name, "h": h, "search": search.as_str(), "feasible": false, "reason": d.message,
                }));
                text.push_str(&format!("agent {}: no plan ({})\n", a.name, d.message));
            }
        }
    }
    let out = match format {
        PlanFormat::Json => format!(
            "{:#}\n",
            serde_json::json!({"mission": m.name, "agents": agents_json})
        ),
        PlanFormat::Csv => match plan_csv(&m, &plans) {
            Ok(t) => t,
            Err(e) => return Err(usage_error(cx, &format!("cannot write the CSV: {e}"))),
        },
        PlanFormat::Waypoints => waypoints(&m, &plans),
        PlanFormat::Text => text,
    };
    let written = write_output(cx, output, &out);
    if code == EXIT_OK {
        written
    } else {
        Err(Stop(code))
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
            m.regions.get(st.state.region.0 as usize).name,
            st.time,
            st.dc,
            st.dd,
            h * st.dc + (1.0 - h) * st.dd
        ));
    }
    if let Some(period) = period(p) {
        s.push_str(&format!(
            "  then repeated forever (a lasso, period {period:.4} s; dc, dd and dh above count one period):\n"
        ));
        for (i, st) in p.cycle.iter().enumerate() {
            s.push_str(&format!(
                "  {:>4}  {:<12} {:>9.4} {:>9.4} {:>9.4} {:>9.4}\n",
                p.steps.len() + i,
                m.regions.get(st.state.region.0 as usize).name,
                st.time,
                st.dc,
                st.dd,
                h * st.dc + (1.0 - h) * st.dd
            ));
        }
    }
    s.push_str(&format!(
        "  {} product states, {} labels created, {} expanded\n",
        p.stats.product_states, p.stats.labels_created, p.stats.labels_expanded
    ));
    s
}

/// A lasso's period: its cycle's duration (`None` for a finite plan).
fn period(p: &missionc_compiler::plan::Plan) -> Option<f64> {
    let (last, end) = (p.cycle.last()?, p.steps.last()?);
    Some(last.time - end.time)
}

type Planned<'a> = (
    &'a missionc_compiler::model::Agent,
    f64,
    missionc_compiler::plan::Plan,
);

/// `plan --format csv`: one row per step of each agent's plan, the region's
/// centre as `x0 … x{n-1}`.
fn plan_csv(
    m: &missionc_compiler::CheckedMission,
    plans: &[Planned<'_>],
) -> Result<String, String> {
    let mut header: Vec<String> = ["agent", "step", "region", "time", "dc", "dd", "dh"]
        .iter()
        .map(|s| s.to_string())
        .collect();
    header.extend((0..m.dimension).map(|i| format!("x{i}")));
    // A lasso's cycle follows its prefix, once, its step numbers going on.
    let rows = plans.iter().flat_map(|(a, h, p)| {
        p.steps
            .iter()
            .chain(&p.cycle)
            .enumerate()
            .map(move |(i, st)| {
                let c = missionc_compiler::wts::center(m, st.state.region);
                let mut row = vec![
                    a.name.to_string(),
                    i.to_string(),
                    m.regions.get(st.state.region.0 as usize).name.to_string(),
                    st.time.to_string(),
                    st.dc.to_string(),
                    st.dd.to_string(),
                    (h * st.dc + (1.0 - h) * st.dd).to_string(),
                ];
                row.extend(c.iter().map(|x| x.to_string()));
                row
            })
    });
    csv_text(std::iter::once(header).chain(rows))
}

/// `plan --format waypoints`: per agent, the centres of the plan's regions
/// as poses (`position` x, y, z in the mission's coordinates, identity
/// `orientation`), with the planned arrival time: the shape of a ROS
/// navigation client's sequence of `PoseStamped` goals. Missions of more
/// than three dimensions give their first three coordinates.
fn waypoints(m: &missionc_compiler::CheckedMission, plans: &[Planned<'_>]) -> String {
    let mut s = match &m.name {
        Some(n) => format!("mission: \"{n}\"\n"),
        None => "mission: null\n".to_string(),
    };
    s.push_str("frame_id: \"map\"\nagents:\n");
    for (a, _, p) in plans {
        s.push_str(&format!("  - agent: \"{}\"\n    waypoints:\n", a.name));
        let parts: &[(&str, &[missionc_compiler::plan::PlanStep])] = if p.cycle.is_empty() {
            &[("", &p.steps)]
        } else {
            // A lasso: its cycle, repeated for ever after the waypoints.
            &[("", &p.steps), ("    cycle:\n", &p.cycle)]
        };
        for &(head, steps) in parts {
            s.push_str(head);
            for st in steps {
                let c = missionc_compiler::wts::center(m, st.state.region);
                let at = |i: usize| c.get(i).copied().unwrap_or(0.0);
                s.push_str(&format!(
                "      - region: \"{}\"\n        time: {}\n        pose:\n          position: {{x: {}, y: {}, z: {}}}\n          orientation: {{x: 0.0, y: 0.0, z: 0.0, w: 1.0}}\n",
                m.regions.get(st.state.region.0 as usize).name,
                yaml_float(st.time),
                yaml_float(at(0)),
                yaml_float(at(1)),
                yaml_float(at(2)),
            ));
            }
        }
    }
    s
}

/// A float YAML reads back as one (`1` would be an integer).
fn yaml_float(x: f64) -> String {
    let t = x.to_string();
    if t.contains(['.', 'e', 'E']) || !x.is_finite() {
        t
    } else {
        format!("{t}.0")
    }
}

//! `verify --witness-out DIR`: every counterexample's human input as the
//! operator script `simulate --script` replays (a CSV of `t, u…`), with its
//! start state and the command that replays it in comments.

use crate::output::write_atomic;
use missionc_compiler::model::CheckedMission;
use missionc_runtime::sim::Script;
use missionc_verifier::{AgentReport, Status};
use std::path::{Path, PathBuf};

/// One counterexample's script, its start state and what it breaks.
pub(crate) struct Witness {
    pub(crate) agent: String,
    pub(crate) script: Script,
    pub(crate) start: Vec<f64>,
    pub(crate) what: String,
}

/// The witnesses of the reports' counterexamples that the runtime replays.
pub(crate) fn witnesses(m: &CheckedMission, reports: &[AgentReport]) -> Vec<Witness> {
    let mut out = Vec::new();
    for r in reports {
        let agent = &m.agents[r.agent];
        let start: Vec<f64> = missionc_compiler::wts::center(m, agent.start)
            .iter()
            .copied()
            .collect();
        for c in &r.checks {
            let (script, what) = match &c.status {
                Status::Run(b) => (b.script.clone(), b.strategy.clone()),
                Status::Step(w) if w.runtime.is_some() => (
                    w.script(m.simulation.dt),
                    format!("the run bounded model checking found into `{}`", w.enters),
                ),
                _ => continue,
            };
            out.push(Witness {
                agent: agent.name.clone(),
                script,
                start: start.clone(),
                what,
            });
        }
    }
    out
}

/// The script's text: comments, a header, one record per change.
fn text(w: &Witness, mission: &Path, path: &Path, shield: bool, inputs: usize) -> String {
    let v = |x: &[f64]| {
        x.iter()
            .map(|v| format!("{v}"))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let mut s = format!(
        "# missionc verify: a human input under which the runtime breaks the hard part of agent `{}`\n# {}\n# start: x = [{}] (the centre of the start region, where the runtime starts), t = 0\n# replay: missionc simulate {}{} --script {}={}\n",
        w.agent,
        w.what,
        v(&w.start),
        mission.display(),
        if shield { "" } else { " --no-shield" },
        w.agent,
        path.display()
    );
    let mut header = vec!["t".to_string()];
    header.extend((0..inputs).map(|i| format!("u{i}")));
    s.push_str(&header.join(","));
    s.push('\n');
    for (t, u) in &w.script {
        let mut row = vec![format!("{t}")];
        row.extend(u.iter().map(|x| format!("{x}")));
        s.push_str(&row.join(","));
        s.push('\n');
    }
    s
}

/// Writes each witness to `dir` as `<agent>-<n>.csv`; the paths written.
pub(crate) fn write(
    cx: &crate::ctx::Ctx,
    m: &CheckedMission,
    dir: &Path,
    mission: &Path,
    shield: bool,
    ws: &[Witness],
) -> Result<Vec<PathBuf>, String> {
    std::fs::create_dir_all(dir).map_err(|e| format!("cannot create `{}`: {e}", dir.display()))?;
    let mut paths = Vec::new();
    for (n, w) in ws.iter().enumerate() {
        let path = dir.join(format!("{}-{}.csv", w.agent, n + 1));
        if crate::output::same_file(&path, mission) {
            return Err(format!("`{}` is the mission file", path.display()));
        }
        let inputs = m
            .agents
            .iter()
            .find(|a| a.name == w.agent)
            .map_or(0, |a| m.dynamics[a.dynamics].b.ncols());
        write_atomic(
            cx,
            &path,
            text(w, mission, &path, shield, inputs).as_bytes(),
        )
        .map_err(|e| format!("cannot write `{}`: {e}", path.display()))?;
        paths.push(path);
    }
    Ok(paths)
}

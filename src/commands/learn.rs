//! `missionc learn`: the human preference `h` from a steered run, and the re-plan.

use crate::args::*;
use crate::ctx::{Ctx, Exit, Stop};
use crate::shared::*;
use crate::EXIT_INPUT;
use std::path::Path;
use std::path::PathBuf;

/// The flags of `missionc learn` (its `--help`; the subcommand's own line
/// is the doc comment of `Command::Learn`).
#[derive(clap::Args, Debug)]
pub struct LearnArgs {
    /// Mission file.
    pub file: PathBuf,
    /// The agent.
    #[arg(long)]
    pub agent: String,
    /// The regions followed so far, from the start region: `r1,r5,r6`.
    #[arg(long, value_delimiter = ',', required = true)]
    pub followed: Vec<String>,
    /// Which learner.
    #[arg(long, value_enum, default_value_t = LearnerArg::Exact)]
    pub learner: LearnerArg,
    /// Output format.
    #[arg(long, value_enum, default_value_t = Report::Text)]
    pub format: Report,
}

/// Runs the subcommand.
pub(crate) fn command(cx: &Ctx, a: LearnArgs) -> Exit {
    learn(cx, &a.file, &a.agent, &a.followed, a.learner, a.format)
}

pub(crate) fn learn(
    cx: &Ctx,
    file: &Path,
    agent: &str,
    followed: &[String],
    learner: LearnerArg,
    format: Report,
) -> Exit {
    use missionc_compiler::learn::{learn_from_followed, LearnError, Learner};
    use missionc_compiler::model::RegionId;
    // As `plan`: the agent asked for is answered (or explained) on its own,
    // whether or not another agent is feasible.
    let (src, m) = load_mission(cx, file, missionc_compiler::Options { feasibility: false })?;
    let Some(a) = m.agents.iter().find(|a| a.name == agent) else {
        return Err(no_agent(cx, &m, agent));
    };
    let mut regions = Vec::new();
    for r in followed {
        match m.regions.iter().position(|x| x.name == r.trim()) {
            Some(i) => regions.push(RegionId(i as u32)),
            None => {
                return Err(usage_error(
                    cx,
                    &format!("--followed names `{r}`, which is not a region of the mission"),
                ))
            }
        }
    }
    let learner = match learner {
        LearnerArg::Exact => Learner::Exact,
        LearnerArg::Grid => Learner::Grid,
    };
    let (l, run) = match learn_from_followed(&m, a, &regions, learner) {
        Ok(x) => x,
        Err(LearnError::Followed(msg)) => {
            return Err(usage_error(cx, &format!("--followed: {msg}")))
        }
        Err(LearnError::NoPlan(d)) => {
            print_diagnostics(cx, &src, std::slice::from_ref(&d));
            return Err(Stop(EXIT_INPUT));
        }
    };
    let name = |r: RegionId| m.regions.get(r.0 as usize).name.to_string();
    let out = match format {
        Report::Json => {
            let envelope: Vec<serde_json::Value> = l
                .envelope
                .iter()
                .map(|s| {
                    let regions: Vec<String> = s.plan.steps.iter().map(|st| name(st.state.region)).collect();
                    serde_json::json!({"h_from": s.h_from, "h_to": s.h_to, "dc": s.line.dc, "dd": s.line.dd,
                                       "regions": regions})
                })
                .collect();
            let followed: Vec<serde_json::Value> = run
                .iter()
                .map(|(r, t)| serde_json::json!({"region": name(*r), "time": t}))
                .collect();
            // The plan starts with the followed run.
            let mut plan_run = followed.clone();
            plan_run.extend(
                l.plan
                    .steps
                    .iter()
                    .skip(1)
                    .map(|s| serde_json::json!({"region": name(s.state.region), "time": s.time})),
            );
            let v = serde_json::json!({
                "agent": a.name, "learner": learner.as_str(), "previous_h": l.previous_h, "h": l.h,
                "consistent": l.consistent, "searches": l.searches, "envelope": envelope, "followed": followed,
                "plan": {"run": plan_run, "dc": l.plan.dc, "dd": l.plan.dd, "dh": l.plan.dh},
            });
            format!("{v:#}\n")
        }
        _ => {
            let mut s = format!(
                "agent {}: h = {} (was {}), {}, {} searches ({} learner)\nenvelope of Cost*(h)\n",
                a.name,
                l.h,
                l.previous_h,
                if l.consistent {
                    "consistent"
                } else {
                    "no h is consistent with the input; estimate kept"
                },
                l.searches,
                learner.as_str()
            );
            for seg in &l.envelope {
                let regions: Vec<String> = seg
                    .plan
                    .steps
                    .iter()
                    .map(|st| name(st.state.region))
                    .collect();
                s.push_str(&format!(
                    "  h in [{:.4}, {:.4}]: dc = {:.4}, dd = {:.4}, plan {}\n",
                    seg.h_from,
                    seg.h_to,
                    seg.line.dc,
                    seg.line.dd,
                    regions.join(" ")
                ));
            }
            s.push_str(&crate::commands::plan::plan_table(
                &m, a, l.h, "exact", &l.plan,
            ));
            s
        }
    };
    write_output(cx, &None, &out)
}

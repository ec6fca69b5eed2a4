//! The runtime's own runs against searched human inputs, as checks of the
//! report: a breach is a counterexample filed under the transition the run
//! was on; a hard deadline a human may delay is never proved (§11).

use super::*;

/// The runtime's runs under searched human inputs ([`falsify`]) and the
/// hard deadlines (§11): a breach is a counterexample filed under the
/// transition the run was on; a hard deadline a human may delay, with no
/// breach found, is unknown.
pub(crate) fn human_runs(
    m: &CheckedMission,
    index: usize,
    tahd: &Tahd,
    plan: Option<&Plan>,
    times: &[f64],
    opts: &Options,
    report: &mut AgentReport,
) {
    let agent = &m.agents[index];
    if agent.human_u_max <= 0.0 {
        return;
    }
    let deadlines = falsify::has_hard_deadline(m, index);
    let t0 = Instant::now();
    let found = match plan {
        Some(p) if !opts.no_search => {
            let until = opts.search_until.unwrap_or(t0 + DEFAULT_SEARCH);
            Some(falsify::search(
                m,
                index,
                tahd,
                p,
                times,
                opts.with_shield,
                Some(until),
            ))
        }
        _ => None,
    };
    let millis = t0.elapsed().as_millis() as u64;
    let runs = found.as_ref().map_or(0, |f| f.runs);
    report.search_runs = runs;
    let breach = found.as_ref().and_then(|f| f.breach.clone());
    let on_plan = |tr: (RegionId, RegionId)| {
        plan.and_then(|p| {
            p.steps
                .windows(2)
                .position(|w| (w[0].state.region, w[1].state.region) == tr)
        })
    };
    match breach {
        Some(b) => {
            let tr = b.broken.transition;
            let kind = if b.broken.kind == missionc_runtime::sim::BrokenKind::Deadline {
                Kind::HardDeadlines
            } else {
                Kind::HumanRun
            };
            report.checks.push(check(
                kind,
                Some(tr),
                on_plan(tr),
                (Status::Run(Box::new(b)), millis),
            ));
            if deadlines && kind != Kind::HardDeadlines {
                report.checks.push(check(
                    Kind::HardDeadlines,
                    None,
                    None,
                    (
                        unknown("a human can delay the agent, and no bound on its latest arrival under bounded human input is computed"),
                        0,
                    ),
                ));
            }
        }
        None if deadlines => {
            let skipped = found.as_ref().map_or(0, |f| f.skipped);
            let why = format!(
                "a human (u_max = {}) can delay the agent, and no bound on its latest arrival under bounded human input is computed; {runs} runs of the runtime under searched human inputs met every hard deadline{}",
                agent.human_u_max,
                if skipped > 0 {
                    format!(" ({skipped} strategies not tried within the time budget)")
                } else {
                    String::new()
                }
            );
            report.checks.push(check(
                Kind::HardDeadlines,
                None,
                None,
                (unknown(&why), millis),
            ));
        }
        None => {}
    }
}

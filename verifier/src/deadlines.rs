//! Hard deadlines under the deadline-aware κ (SEMANTICS.md §11): proved by
//! an argument whose premises `verify` checks, not by the runs that
//! searched for a miss.
//!
//! With `kappa { deadline = R; }` the runtime gives the human no say from
//! `L − Δt` on, where `L` is the latest time from which the nominal loop,
//! from anywhere in the agent's region, still meets each pending hard
//! deadline along the plan (`runtime::sim::slack`). Then at every sample the
//! nominal continuation of the run meets the deadlines: while the human has
//! a say, `t + Δt ≤ L`, so wherever the sample leaves the agent in its
//! region the any-entry bounds bring it to the deadline's entry in time; an
//! entry into another region is not a dead end (the κ-safety proofs keep it
//! out of `Q_T^t`) and its re-plan's schedule meets the deadlines, which the
//! nominal loop then keeps. The premises below make each step of that
//! argument a checked fact.

use super::*;
use missionc_compiler::mitl::{Form, Part};
use missionc_compiler::timing::{any_entry_bound, NominalLoop};

/// The premises of the argument that do not depend on the checks' verdicts:
/// the deadline-aware κ is on, the model is κ alone at the runtime's `Δt`,
/// the agent may not leave the regions, the hard part's timed parts are
/// deadlines from 0, and every transition of the agent's transition system
/// has a proven any-entry bound. When they hold, an arrival the runtime
/// makes as planned is in time, so the step checks leave `π_g` out of the
/// forbidden set (as with the shield); `Err` says which one fails.
pub(crate) fn gate_applies(
    m: &CheckedMission,
    index: usize,
    opts: &Options,
    dt: f64,
    wts: &Wts,
) -> Result<(), String> {
    let agent = &m.agents[index];
    if agent.kappa.deadline.is_none() {
        return Err("the deadline-aware kappa (`kappa { deadline = R; }`)".into());
    }
    if opts.with_shield {
        return Err("kappa alone (the shield may hold an arrival back): drop --with-shield".into());
    }
    if dt != m.simulation.dt {
        return Err(format!(
            "the runtime's sample period: checked at dt = {dt}, the runtime samples at {}",
            m.simulation.dt
        ));
    }
    if agent.outside_allowed {
        return Err("`outside = forbidden` (outside every region no bound on the time to the next region holds)".into());
    }
    let timed = agent.hard.subformulas.iter().find(|s| {
        s.part == Part::Hard
            && (s.a > 0.0 || s.b.is_finite())
            && !(matches!(s.form, Form::Eventually(_) | Form::Until(..)) && s.a == 0.0)
    });
    if let Some(s) = timed {
        return Err(format!(
            "a hard part whose timed parts are deadlines from 0 (`F[0, b]`, `U[0, b]`); `{}` is not",
            s.text
        ));
    }
    let plant = &m.dynamics[agent.dynamics];
    let lp = NominalLoop::new(plant, m.simulation.dt)
        .ok_or("a controller (B of full row rank)".to_string())?;
    if let Some(tr) = wts
        .transitions()
        .find(|tr| any_entry_bound(m, &lp, tr).is_none())
    {
        return Err(format!(
            "a proven bound on the nominal loop's time from anywhere in each region; `{}` -> `{}` has an explicit or estimated duration",
            m.regions.get(tr.from.0 as usize).name,
            m.regions.get(tr.to.0 as usize).name
        ));
    }
    Ok(())
}

/// Proves the agent's `hard_deadlines` check when `gate` (the premises of
/// [`gate_applies`]) holds and every other check of the agent is proved,
/// or says in its `unknown` which premise does not hold.
pub(crate) fn conclude(
    m: &CheckedMission,
    index: usize,
    gate: Result<(), String>,
    report: &mut AgentReport,
) {
    if m.agents[index].kappa.deadline.is_none() {
        return;
    }
    let Some(at) = report
        .checks
        .iter()
        .position(|c| c.kind == Kind::HardDeadlines && matches!(c.status, Status::Unknown(..)))
    else {
        return;
    };
    let pending = report
        .checks
        .iter()
        .find(|c| c.kind != Kind::HardDeadlines && c.status != Status::Proved);
    let why = match (gate, pending) {
        (Err(why), _) => why,
        (Ok(()), Some(c)) => {
            let on = c.transition.map_or(String::new(), |(s, g)| {
                format!(
                    " of `{}` -> `{}`",
                    m.regions.get(s.0 as usize).name,
                    m.regions.get(g.0 as usize).name
                )
            });
            format!("every other check proved; {}{on} is not", c.kind.as_str())
        }
        (Ok(()), None) => {
            report.checks[at].status = Status::Proved;
            return;
        }
    };
    if let Status::Unknown(reason, _) = &mut report.checks[at].status {
        *reason = format!("{reason}; with the deadline-aware kappa, a proof needs {why}");
    }
}

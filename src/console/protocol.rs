//! The console's websocket messages (docs/INTERFACES.md "Console
//! protocol"): JSON text, one object a message, each with a `type`.
//! Server to page: `hello`, `state`, `granted`, `released`, `refused`,
//! `end`. Page to server: `take`, `release`, `input`.

use super::{region_name, PROTOCOL};
use crate::plot::{role, Role};
use missionc_compiler::model::RegionId;
use missionc_compiler::CheckedMission;
use missionc_runtime::sim::LiveAgent;
use serde_json::{json, Value};

/// The first message a page gets: the mission as the page draws it.
pub(crate) fn hello(m: &CheckedMission, steerable: &[bool], speed: f64) -> String {
    let regions: Vec<Value> = m
        .regions
        .iter()
        .enumerate()
        .map(|(i, r)| {
            let role = match role(m, RegionId(i as u32)) {
                Role::Forbidden => "forbidden",
                Role::Avoided => "avoided",
                Role::Target(_) => "target",
                Role::Other => "other",
            };
            json!({"name": r.name.as_str(), "min": r.min.to_vec(), "max": r.max.to_vec(), "role": role})
        })
        .collect();
    let agents: Vec<Value> = m
        .agents
        .iter()
        .enumerate()
        .map(|(i, a)| {
            json!({
                "name": a.name,
                "steerable": steerable[i],
                "u_max": a.human_u_max,
                "inputs": m.dynamics[a.dynamics].b.ncols(),
            })
        })
        .collect();
    json!({
        "type": "hello", "version": PROTOCOL, "mission": m.name, "dt": m.simulation.dt,
        "horizon": m.simulation.horizon, "speed": speed, "dimension": m.dimension,
        "regions": regions, "agents": agents,
    })
    .to_string()
}

/// A snapshot of the run at `t`: each agent's state, region, input, κ,
/// learned `h`, costs so far, plan ahead, hard-deadline slack and latest
/// events.
pub(crate) fn state(m: &CheckedMission, t: f64, agents: &[LiveAgent<'_>], events: usize) -> String {
    let out: Vec<Value> = agents
        .iter()
        .map(|a| {
            let tr = a.trace;
            let c = &a.costs;
            let recent: Vec<Value> = tr
                .events
                .iter()
                .rev()
                .take(events)
                .rev()
                .map(|e| json!({"t": e.t, "text": crate::commands::simulate::event_text(m, e)}))
                .collect();
            json!({
                "name": m.agents[a.index].name,
                "x": a.x,
                "region": region_name(m, a.region),
                "u_h": a.u_h,
                "kappa": a.kappa,
                "h": a.h,
                "done": tr.done,
                "broken": tr.broken.is_some(),
                "plan": a.plan.iter().map(|&r| region_name(m, r)).collect::<Vec<_>>(),
                "slack": a.hard_deadline.is_finite().then_some(a.hard_deadline - t),
                "costs": {"dc": c.dc, "dd": c.dd, "dh": c.dh},
                "events": recent,
            })
        })
        .collect();
    json!({"type": "state", "t": t, "agents": out}).to_string()
}

/// A message from a page, checked.
#[derive(Debug, PartialEq)]
pub(crate) enum Request {
    /// Take the controls of this agent.
    Take(usize),
    /// Let them go.
    Release(usize),
    /// This agent's human input now (within its `u_max`).
    Input(usize, Vec<f64>),
}

/// Reads a page's message: its `type`, the agent by name (steerable), and
/// for an input one finite number per input within `±u_max`. The error is
/// the reason the page is told.
pub(crate) fn request(
    m: &CheckedMission,
    steerable: &[bool],
    text: &str,
) -> Result<Request, String> {
    if text.len() > super::MAX_MESSAGE_BYTES {
        return Err(format!(
            "message of {} bytes: at most {} are read",
            text.len(),
            super::MAX_MESSAGE_BYTES
        ));
    }
    let v: Value = serde_json::from_str(text).map_err(|e| format!("not JSON: {e}"))?;
    let kind = v
        .get("type")
        .and_then(Value::as_str)
        .ok_or("no `type` string")?;
    let name = v
        .get("agent")
        .and_then(Value::as_str)
        .ok_or("no `agent` string")?;
    let agent = m
        .agents
        .iter()
        .position(|a| a.name == name)
        .ok_or_else(|| format!("no agent `{}`", name.chars().take(64).collect::<String>()))?;
    if !steerable[agent] {
        return Err(format!(
            "agent `{name}` is not steered from the console (give `--agent {name}`, and a `human {{ u_max }}`)"
        ));
    }
    match kind {
        "take" => Ok(Request::Take(agent)),
        "release" => Ok(Request::Release(agent)),
        "input" => {
            let a = &m.agents[agent];
            let n = m.dynamics[a.dynamics].b.ncols();
            let u = v
                .get("u")
                .and_then(Value::as_array)
                .ok_or("an input needs `u`, an array of numbers")?;
            if u.len() != n {
                return Err(format!(
                    "`u` has {} numbers; agent `{name}` has {n} inputs",
                    u.len()
                ));
            }
            let mut out = Vec::with_capacity(n);
            for x in u {
                let x = x
                    .as_f64()
                    .filter(|x| x.is_finite())
                    .ok_or("`u` holds a value that is not a finite number")?;
                if x.abs() > a.human_u_max * (1.0 + 1e-9) {
                    return Err(format!(
                        "`u` holds {x}, beyond agent `{name}`'s human u_max {}",
                        a.human_u_max
                    ));
                }
                out.push(x);
            }
            Ok(Request::Input(agent, out))
        }
        other => Err(format!(
            "unknown `type` `{}`: one of take, release, input",
            other.chars().take(64).collect::<String>()
        )),
    }
}

/// A refusal, with its reason.
pub(crate) fn refused(reason: &str) -> String {
    json!({"type": "refused", "reason": reason}).to_string()
}

/// The controls of `agent` are the page's (`granted`) or no longer
/// (`released`).
pub(crate) fn grant(m: &CheckedMission, kind: &str, agent: usize) -> String {
    json!({"type": kind, "agent": m.agents[agent].name}).to_string()
}

/// The run is over.
pub(crate) fn end(t: f64, done: &[(String, bool)]) -> String {
    let agents: Vec<Value> = done
        .iter()
        .map(|(n, d)| json!({"name": n, "done": d}))
        .collect();
    json!({"type": "end", "t": t, "agents": agents}).to_string()
}

//! One agent's part of a distributed run on the wall clock (`missionc
//! agent --clock wall`), the mode for robots: the agent's control loop runs
//! at `dt` of real time on the latest states received from the others, not
//! in rounds. The others' states may be late, so a region is *claimed*
//! before it is entered, and entered only once every agent still in the
//! run has granted the claim (mutual exclusion per region, as Ricart and
//! Agrawala's: an agent grants a claim unless it is in the region or claims
//! it first). Two agents are never in one region, whatever the delays.
//!
//! The coordinator runs here too, on the latest states; its decisions for
//! the own agent are carried out, and those it makes for the others'
//! copies are overwritten by their next states. Unlike the rounds of
//! [`super::simulate_as`], runs do not repeat exactly: they follow the
//! network's timing.

use super::agent::Agent;
use super::coord::Coordinator;
use super::{initial_real, resume, step_count, Fence, Models, Resume, Script};
use super::{motion, new_agent, traces, without_humans, SimError, Snapshot, Trace};
use missionc_compiler::model::{CheckedMission, RegionId};

/// What became of a claim on a region.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Grant {
    /// Every agent still in the run granted it: the region may be entered.
    Granted,
    /// No one is in it or claims it first, but not every grant has come.
    Pending,
    /// Agent `j` is in it or claims it first.
    Held(usize),
}

/// The other agents of a wall-clock run, as one agent's process sees them.
pub trait Live {
    /// The mission index of this process's agent.
    fn me(&self) -> usize;
    /// Waits until tick `k` of the run's clock is due, filing what arrives.
    fn tick(&mut self, k: usize);
    /// Agent `s`'s latest state, if one came since the last call.
    fn latest(&mut self, s: usize) -> Option<Snapshot>;
    /// Whether agent `s` has left the run (lost, or its run ended): a
    /// static obstacle whose grant is not needed.
    fn gone(&self, s: usize) -> bool;
    /// Whether agent `s` said its run ended (so, as it saw it, every agent
    /// was done or the horizon came), even if its last state was lost.
    fn ended(&self, _s: usize) -> bool {
        false
    }
    /// Claims region `r` for the own agent (`None`: claims nothing), and
    /// what became of the claim.
    fn claim(&mut self, r: Option<RegionId>) -> Grant;
    /// Sends the own agent's state after tick `k` (with the claims it
    /// grants, which the transport works out from the state and its claim).
    fn publish(&mut self, k: usize, snapshot: &Snapshot);
    /// The own agent's human input from the network (a topic), if one came
    /// since the last call; it holds until the next.
    fn human(&mut self) -> Option<Vec<f64>> {
        None
    }
    /// The agents whose processes restarted and asked to rejoin since the
    /// last call.
    fn returning(&mut self) -> Vec<usize> {
        Vec::new()
    }
    /// In the leader's process (the lowest-numbered agent still in the
    /// run): hands the returning agents `to` the run's state now.
    fn resume(&mut self, _to: &[usize], _state: &Resume) {}
    /// After each tick is due: whether this process was paused past its
    /// lease ([`Peers::fence`](super::Peers::fence)); if so it rejoins
    /// before it moves again.
    fn fence(&mut self) -> Fence {
        Fence::Clear
    }
}

/// Runs agent `live.me()` on the wall clock (see the module
/// documentation). Returns the trace as this process saw it (only the own
/// agent's entry is this process's to report) and the agents that left
/// the run without ending it.
pub fn simulate_live(
    m: &CheckedMission,
    models: &Models,
    scripts: &[Option<Script>],
    live: &mut dyn Live,
    restart: Option<Resume>,
) -> Result<(Trace, Vec<usize>), SimError> {
    let sim = m.simulation;
    // One agent is stepped here.
    let steps = step_count(m, 1)?;
    let me = live.me();
    let mut agents: Vec<Agent<'_>> = (0..m.agents.len())
        .map(|i| new_agent(m, models, scripts, i))
        .collect::<Result<_, _>>()?;
    let mut coord = Coordinator::new(&agents, m.agents.len());
    let thin = ((0.005 / sim.dt).round() as usize).max(1);
    let human_every = ((sim.human_period / sim.dt).round() as usize).max(1);
    let wait_every = ((sim.wait_step / sim.dt).round() as usize).max(1);
    let mut misfits = Vec::new();
    // The own agent's script, which inputs from the network extend.
    let mut own: Option<Script> = scripts.get(me).cloned().flatten();
    let mut end = 0.0;
    // A restarted process: the run as the leader handed it, from the tick
    // it was handed at (who is lost follows from the network here).
    let first = match restart {
        Some(r) => resume(m, &mut agents, &mut coord, me, r)?.0,
        None => 0,
    };
    // The agent in each region; `marked` are the entries set this tick.
    let mut occupied: Vec<Option<usize>> = vec![None; m.regions.len()];
    let mut marked: Vec<usize> = Vec::new();
    let mut k = first;
    while k <= steps {
        let t = k as f64 * sim.dt;
        end = t + sim.dt;
        live.tick(k);
        // Paused past the lease: the others may have taken this agent for
        // lost and gone on; it moves again only once taken back, from the
        // state they had of it.
        match live.fence() {
            Fence::Clear => {}
            Fence::Rejoined(r) => {
                let (f, _) = resume(m, &mut agents, &mut coord, me, *r)?;
                let t = f as f64 * sim.dt;
                let a = &mut agents[me];
                a.trace.samples.retain(|x| x.t < t);
                k = f;
                continue;
            }
            Fence::Failed => return Err(SimError::Fenced),
        }
        let back = live.returning();
        if !back.is_empty() {
            let leader =
                (0..agents.len()).find(|&j| !back.contains(&j) && (j == me || !live.gone(j)));
            if leader == Some(me) {
                let state = Resume {
                    k: k as u64,
                    agents: agents.iter().map(Snapshot::of).collect(),
                    coord: coord.clone(),
                    lost: (0..agents.len())
                        .filter(|&j| j != me && live.gone(j))
                        .collect(),
                };
                live.resume(&back, &state);
            }
        }
        for s in (0..agents.len()).filter(|&s| s != me) {
            // A peer gone stays where it was last seen: no search moves it.
            agents[s].lost = live.gone(s);
            if let Some(mut snap) = live.latest(s) {
                snap.localise_group(&|id| coord.member(id, s));
                if !snap.apply(m, &mut agents[s], coord.groups()) && !misfits.contains(&s) {
                    misfits.push(s);
                }
                coord.after_step(m, &mut agents, s, t);
            }
        }
        for r in marked.drain(..) {
            occupied[r] = None;
        }
        for a in &agents {
            let r = a.state.region.0 as usize;
            occupied[r] = Some(a.index);
            marked.push(r);
        }
        if agents.len() > 1 && k.is_multiple_of(wait_every) {
            coord.tick(m, &mut agents, &occupied, t);
        }
        let want = coord.want(&agents[me]);
        let here = agents[me].state.region;
        // Where the human pushed it last tick, if only a claim held it
        // back (a push off the plan is taken as `simulate` takes it, once
        // granted); else the plan's next region.
        let claim = agents[me].pushed_into.or(want).filter(|&r| r != here);
        let grant = live.claim(claim);
        if let (Some(r), Grant::Held(j)) = (claim, grant) {
            // Another agent is in it or enters it first: as if occupied.
            occupied[r.0 as usize].get_or_insert(j);
            marked.push(r.0 as usize);
        }
        let allowed = |r: RegionId| grant == Grant::Granted && Some(r) == claim;
        if let Some(u) = live.human() {
            own.get_or_insert_with(Vec::new).push((t, u));
        }
        let cx = motion::Ctx {
            t,
            k,
            human_every,
            record: k.is_multiple_of(thin),
            script: own.as_ref(),
            occupied: &occupied,
            allowed: &allowed,
        };
        motion::step(m, &mut agents[me], &cx, want, None);
        live.publish(k, &Snapshot::of(&agents[me]));
        coord.after_step(m, &mut agents, me, t);
        // Done, as far as this process knows: an agent whose run ended was
        // done when it ended, though its last state may not have come.
        if agents
            .iter()
            .all(|a| a.trace.done || (a.index != me && live.ended(a.index)))
        {
            break;
        }
        k += 1;
    }
    let left: Vec<usize> = (0..agents.len())
        .filter(|&s| s != me && (misfits.contains(&s) || live.gone(s) && !agents[s].trace.done))
        .collect();
    let mut trace = Trace {
        mission: m.name.clone(),
        dt: sim.dt,
        agents: traces(m, agents, end, None),
        end,
    };
    if let Some(a) = trace.agents.get_mut(me) {
        a.initial_real = initial_real(&without_humans(m), models, me)?;
    }
    Ok((trace, left))
}

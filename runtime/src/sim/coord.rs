//! Coordination between agents (Algorithm 3, completed): every `wait_step`
//! the coordinator builds the wait-for graph (who waits to enter whose
//! region), finds deadlocks (a cycle, or a chain ending at an agent that
//! will not move by itself: finished, without a plan, or yielding) and
//! resolves each one now: first by a temporary task (the agent of the
//! deadlock with the shortest way out goes, by a breadth-first route over free regions
//! its hard part allows, to the nearest region off the remaining paths and
//! goals of the others, and holds there until they have passed), then by
//! planning the group jointly (`group`). Joint schedules run as an action
//! dependency graph: a move may start once every earlier move of the
//! schedule into or out of its target region is complete, so agents move in
//! parallel and never block each other.

use super::agent::{Agent, Mode, Progress};
use super::group::{schedule, Member, NoSchedule, MAX_GROUP_AGENTS};
use super::lacam;
use super::schedule::GroupRun;
use super::{Event, EventKind};
use missionc_compiler::model::{CheckedMission, RegionId};
use std::collections::{HashMap, VecDeque};

/// How many `wait_max` an agent following its plan may go without getting
/// nearer its goal, while it waited for others on the way, before its
/// neighbourhood is planned jointly.
pub const LIVELOCK_WAITS: f64 = 10.0;

/// How many agents, every one with only a region to reach, make a crowd
/// that is planned jointly from the start (`Coordinator::crowd_start`).
pub const CROWD_START_AGENTS: usize = 8;

#[derive(Clone, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub(crate) struct Coordinator {
    /// Slot of each mission agent in the simulation's agent list.
    pub slot: Vec<Option<usize>>,
    groups: Vec<GroupRun>,
    /// Evacuations tried per deadlock (its agents, sorted).
    attempts: HashMap<Vec<usize>, usize>,
    /// Deadlocks with no joint schedule, with where every agent connected
    /// to them was (nothing elsewhere can change that).
    failed: HashMap<Vec<usize>, Vec<(usize, RegionId)>>,
    /// Whether the first turn has been taken (a crowd of reach tasks is
    /// planned jointly then).
    #[serde(default)]
    started: bool,
    /// When a crowd search last ran out of its budget: none is tried again
    /// for `LIVELOCK_WAITS` × `wait_max` (the crowd has moved on by then).
    #[serde(default)]
    crowd_spent: Option<f64>,
}

impl Coordinator {
    pub fn new(agents: &[Agent<'_>], n: usize) -> Coordinator {
        let mut slot = vec![None; n];
        for (s, a) in agents.iter().enumerate() {
            slot[a.index] = Some(s);
        }
        Coordinator {
            slot,
            ..Coordinator::default()
        }
    }

    /// How many joint schedules there have been.
    pub fn groups(&self) -> usize {
        self.groups.len()
    }

    /// Whether agent `agent` is in joint schedule `id`.
    pub fn member(&self, id: usize, agent: usize) -> bool {
        self.groups
            .get(id)
            .is_some_and(|g| g.agents.contains(&agent))
    }

    /// Whether a coordinator's state another process sent fits mission
    /// `m`: every agent, region and schedule move it names exists.
    pub fn fits(&self, m: &CheckedMission) -> bool {
        let n = m.agents.len();
        let region = |r: &RegionId| (r.0 as usize) < m.regions.len();
        self.slot.len() == n
            && self.slot.iter().flatten().all(|&s| s < n)
            && self.groups.iter().all(|g| {
                g.agents.iter().all(|&a| a < n)
                    && g.complete.len() == g.moves.len()
                    && g.moves
                        .iter()
                        .all(|(a, from, to)| *a < n && region(from) && region(to))
            })
            && self.attempts.keys().flatten().all(|&a| a < n)
            && self.failed.iter().all(|(k, v)| {
                k.iter().all(|&a| a < n) && v.iter().all(|(a, r)| *a < n && region(r))
            })
    }

    /// The region agent `a` heads for next (`None`: hold).
    pub fn want(&self, a: &Agent<'_>) -> Option<RegionId> {
        match &a.mode {
            Mode::Plan if a.trace.done || a.no_plan => None,
            Mode::Plan => a.plan.get(a.next).copied(),
            Mode::Yield { route, step, .. } | Mode::Return { route, step } => {
                route.get(*step).copied()
            }
            Mode::Group(id) => self.groups[*id].permit(a.index),
        }
    }

    /// Follows agent `s`'s joint schedule after its step.
    pub fn after_step(&mut self, m: &CheckedMission, agents: &mut [Agent<'_>], s: usize, t: f64) {
        let Mode::Group(id) = agents[s].mode else {
            return;
        };
        let idx = agents[s].index;
        let here = agents[s].state.region;
        let g = &mut self.groups[id];
        if let Some(k) = g.next_move(idx) {
            if here == g.moves[k].2 {
                g.complete_move(k);
            } else if here != g.moves[k].1 {
                // Off the schedule: it no longer holds; plan each agent anew.
                self.end_group(m, agents, id, t);
                return;
            }
        }
        if self.groups[id].finished() {
            self.end_group(m, agents, id, t);
        }
    }

    fn end_group(&mut self, m: &CheckedMission, agents: &mut [Agent<'_>], id: usize, t: f64) {
        let g = &mut self.groups[id];
        g.active = false;
        for &j in &g.agents {
            let Some(s) = self.slot[j] else { continue };
            let a = &mut agents[s];
            a.mode = Mode::Plan;
            if !a.trace.done && !a.stopped() {
                a.replan(m, t, "resume", Vec::new());
            }
        }
    }

    /// Whether mission agent `j` is in the run and has not broken (a broken
    /// run stops where it broke: no search moves it, the others plan
    /// around it).
    fn movable(&self, agents: &[Agent<'_>], j: usize) -> bool {
        self.slot[j].is_some_and(|s| !agents[s].stopped())
    }

    /// A schedule with an agent whose run broke no longer holds (a broken
    /// run stops where it broke, SEMANTICS.md §10 "The runtime's watch"):
    /// the others are planned anew, with the broken one where it stopped.
    fn end_broken_groups(&mut self, m: &CheckedMission, agents: &mut [Agent<'_>], t: f64) {
        for id in 0..self.groups.len() {
            let broken = self.groups[id].active
                && self.groups[id]
                    .agents
                    .iter()
                    .any(|&j| self.slot[j].is_some() && !self.movable(agents, j));
            if broken {
                self.end_group(m, agents, id, t);
            }
        }
    }

    /// The coordinator's turn, every `wait_step`.
    pub fn tick(
        &mut self,
        m: &CheckedMission,
        agents: &mut [Agent<'_>],
        occupied: &[Option<usize>],
        t: f64,
    ) {
        if !self.started {
            self.started = true;
            self.crowd_start(m, agents, occupied, t);
        }
        self.end_broken_groups(m, agents, t);
        self.release_yields(m, agents, occupied, t);
        let mut deadlocks = self.stalled_groups(m, agents, t);
        deadlocks.extend(self.deadlocks(agents));
        deadlocks.sort();
        deadlocks.dedup();
        for d in deadlocks {
            // An earlier resolution this turn may have changed things.
            if d.iter().all(|&j| self.slot[j].is_some()) {
                self.resolve(m, agents, occupied, d, t, false);
            }
        }
        let mut livelocks = self.livelocks(m, agents, t);
        livelocks.sort();
        livelocks.dedup();
        for d in livelocks {
            // Planned with another livelock this turn: leave it be.
            let fresh = d.iter().any(|&j| {
                self.slot[j].is_some_and(
                    |s| matches!(agents[s].mode, Mode::Group(id) if self.groups[id].since == t),
                )
            });
            if !fresh {
                self.resolve(m, agents, occupied, d, t, true);
            }
        }
    }

    /// Agents following their plans that have got no nearer their goal for
    /// [`LIVELOCK_WAITS`] × `wait_max` although they move or re-plan (a
    /// livelock the wait-for graph cannot see: detours that meet again),
    /// with the agents they waited for and those near them.
    fn livelocks(&self, m: &CheckedMission, agents: &mut [Agent<'_>], t: f64) -> Vec<Vec<usize>> {
        let window = LIVELOCK_WAITS * m.simulation.wait_max.max(m.simulation.wait_step);
        let mut out = Vec::new();
        for s in 0..agents.len() {
            let a = &agents[s];
            let Some(goal) = a.goal().filter(|_| a.mode == Mode::Plan && !a.no_plan) else {
                continue;
            };
            if a.blockers.is_empty() {
                // No one in its way since it last got nearer: nothing to
                // watch (and nothing to compute); the clock starts at the
                // next obstruction.
                agents[s].progress.since = t;
                continue;
            }
            // An agent in its way stepping aside for it is help under way,
            // not a livelock: the clock starts again once it has stepped
            // aside.
            let helped = a.blockers.iter().any(|&j| {
                self.slot[j].is_some_and(|o| {
                    matches!(&agents[o].mode, Mode::Yield { yields_to, route, step, .. }
                        if yields_to.contains(&a.index) && *step < route.len())
                })
            });
            if helped {
                agents[s].progress.since = t;
                continue;
            }
            // Two agents each in the other's way (mirrored detours), both
            // following their plans (not one stepping aside for the other),
            // are planned jointly after one `wait_max` without progress.
            let mutual = a.blockers.iter().any(|&j| {
                self.slot[j].is_some_and(|o| {
                    agents[o].mode == Mode::Plan && agents[o].blockers.contains(&a.index)
                })
            });
            let limit = if mutual {
                m.simulation.wait_max.max(m.simulation.wait_step)
            } else {
                window
            };
            let p = a.progress;
            let hops = if p.goal == goal && p.region == a.state.region && p.best != u32::MAX {
                p.hops
            } else {
                a.hops_to(m, goal, t)
            };
            let a = &mut agents[s];
            if p.goal != goal || p.best == u32::MAX || hops < p.best {
                if p.goal == goal && p.best != u32::MAX {
                    a.blockers.clear();
                }
                a.progress = Progress {
                    goal,
                    best: hops,
                    since: t,
                    region: a.state.region,
                    hops,
                };
                continue;
            }
            a.progress.region = a.state.region;
            a.progress.hops = hops;
            if t - p.since >= limit && !a.blockers.is_empty() {
                a.progress.since = t;
                let mut d = self.near(agents, &[agents[s].index], 1);
                d.extend(agents[s].blockers.iter().copied());
                d.sort_unstable();
                d.dedup();
                if d.len() > 1 {
                    out.push(d);
                }
            }
        }
        out
    }

    /// Yielding agents whose way-givers have passed go back to their task;
    /// a finished agent coming back gives up when it finds its way blocked.
    fn release_yields(
        &mut self,
        m: &CheckedMission,
        agents: &mut [Agent<'_>],
        occupied: &[Option<usize>],
        t: f64,
    ) {
        for s in 0..agents.len() {
            match &agents[s].mode {
                Mode::Return { .. } if agents[s].blocked_on.is_some() => {
                    agents[s].mode = Mode::Plan;
                }
                Mode::Yield {
                    route,
                    step,
                    yields_to,
                    area,
                } if *step >= route.len() => {
                    let passed = yields_to.iter().all(|&j| {
                        self.slot[j].is_none_or(|o| {
                            let b = &agents[o];
                            b.trace.done
                                || (!area.contains(&b.state.region)
                                    && b.path_ahead().iter().all(|r| !area.contains(r)))
                        })
                    });
                    if !passed {
                        continue;
                    }
                    let a = &mut agents[s];
                    a.mode = Mode::Plan;
                    if !a.trace.done {
                        a.replan(m, t, "resume", Vec::new());
                    } else if let Some(home) = a.home.filter(|&h| h != a.state.region) {
                        let bad = a.forbidden(m, t);
                        if let Some(route) = route_to(a, occupied, &bad, &|r| r == home) {
                            a.trace.events.push(Event {
                                t,
                                kind: EventKind::Return(route.clone()),
                            });
                            a.mode = Mode::Return { route, step: 0 };
                        }
                    }
                }
                _ => {}
            }
        }
    }

    /// Groups in which no agent has been able to move for `wait_max`: their
    /// agents and those in their way, to be planned again.
    fn stalled_groups(
        &mut self,
        m: &CheckedMission,
        agents: &mut [Agent<'_>],
        t: f64,
    ) -> Vec<Vec<usize>> {
        let mut out = Vec::new();
        for id in 0..self.groups.len() {
            let g = &self.groups[id];
            if !g.active {
                continue;
            }
            let member = |j: usize| self.slot[j].map(|s| &agents[s]);
            let stuck = g.agents.iter().all(|&j| {
                g.next_move(j).is_none()
                    || g.permit(j).is_none()
                    || member(j).is_some_and(|a| a.blocked_on.is_some())
            });
            let blockers: Vec<usize> = g
                .agents
                .iter()
                .filter_map(|&j| member(j).and_then(|a| a.blocked_on))
                .collect();
            if !stuck || blockers.is_empty() {
                self.groups[id].stalled_since = None;
                continue;
            }
            let since = *self.groups[id].stalled_since.get_or_insert(t);
            if t - since >= m.simulation.wait_max {
                let mut d = self.groups[id].agents.clone();
                d.extend(blockers);
                d.sort_unstable();
                d.dedup();
                out.push(d);
            }
        }
        out
    }

    /// The deadlocks of the wait-for graph: its cycles, and its chains that
    /// end at an agent that will not move by itself.
    fn deadlocks(&self, agents: &[Agent<'_>]) -> Vec<Vec<usize>> {
        let mut out = Vec::new();
        for a in agents {
            let starts = match a.mode {
                Mode::Plan => !a.trace.done,
                Mode::Yield { .. } | Mode::Group(_) => true,
                Mode::Return { .. } => false,
            };
            if !starts || a.blocked_on.is_none() {
                continue;
            }
            let mut chain = vec![a.index];
            let mut cur = a;
            loop {
                let Some(b) = cur
                    .blocked_on
                    .and_then(|j| self.slot[j])
                    .map(|s| &agents[s])
                else {
                    // The chain ends at `cur`: a deadlock if it will not move.
                    let holds = cur.stopped()
                        || match &cur.mode {
                            Mode::Plan => cur.trace.done || cur.no_plan,
                            Mode::Yield { route, step, .. } => *step >= route.len(),
                            _ => false,
                        };
                    if holds && chain.len() > 1 {
                        out.push(chain);
                    }
                    break;
                };
                if let Some(p) = chain.iter().position(|&j| j == b.index) {
                    out.push(chain.split_off(p));
                    break;
                }
                chain.push(b.index);
                cur = b;
            }
        }
        for d in &mut out {
            d.sort_unstable();
        }
        out
    }

    fn resolve(
        &mut self,
        m: &CheckedMission,
        agents: &mut [Agent<'_>],
        occupied: &[Option<usize>],
        d: Vec<usize>,
        t: f64,
        livelock: bool,
    ) {
        // An agent whose run broke stays where it stopped: the others plan
        // around it.
        // An agent alone behind one that stopped has no one to be planned
        // with: it re-plans around it, or waits (Algorithm 3).
        let d: Vec<usize> = d.into_iter().filter(|&j| self.movable(agents, j)).collect();
        if d.len() < 2 {
            return;
        }
        let unchanged = |c: &[(usize, RegionId)]| {
            c.iter()
                .all(|&(j, r)| self.slot[j].is_some_and(|s| agents[s].state.region == r))
        };
        if self.failed.get(&d).is_some_and(|c| unchanged(c)) {
            return;
        }
        let in_group = d
            .iter()
            .any(|&j| self.slot[j].is_some_and(|s| matches!(agents[s].mode, Mode::Group(_))));
        let tries = self.attempts.entry(d.clone()).or_insert(0);
        if !in_group && !livelock && *tries < 2 {
            *tries += 1;
            if self.evacuate(m, agents, occupied, &d, t) {
                return;
            }
        }
        // Group planning: the deadlock with the groups its agents are in,
        // then with the agents near it, then everyone.
        let mut members = d.clone();
        for g in self.groups.iter_mut().filter(|g| g.active) {
            if g.agents.iter().any(|j| d.contains(j)) {
                g.active = false;
                members.extend(g.agents.iter().copied());
            }
        }
        members.sort_unstable();
        members.dedup();
        members.retain(|&j| self.movable(agents, j));
        for &j in &members {
            if let Some(s) = self.slot[j] {
                if matches!(agents[s].mode, Mode::Group(_)) {
                    agents[s].mode = Mode::Plan;
                }
            }
        }
        // Agents of other schedules under way stay where they are.
        let busy = |a: &Agent<'_>| matches!(a.mode, Mode::Group(id) if self.groups[id].active);
        let mut near = self.near(agents, &members, 2);
        near.retain(|&j| {
            self.movable(agents, j) && self.slot[j].is_some_and(|s| !busy(&agents[s]))
        });
        let mut tried: Vec<Vec<usize>> = Vec::new();
        for set in [members.clone(), near] {
            if set.len() > MAX_GROUP_AGENTS || tried.contains(&set) {
                continue;
            }
            tried.push(set.clone());
            if self.plan_group(m, agents, occupied, &set, t, false).is_ok() {
                return;
            }
        }
        // The crowd search over every agent that can meet the group, then
        // (where it is small enough) the one-at-a-time search over them
        // with its whole budget.
        // (While a crowd search that ran out of budget cools down, none is
        // tried, nor the regions each agent may enter worked out for it,
        // nor the one-at-a-time search with its whole budget; the memory of
        // the failure keys on every agent.)
        let cooling = LIVELOCK_WAITS * m.simulation.wait_max.max(m.simulation.wait_step);
        let spent = self.crowd_spent.is_some_and(|t0| t - t0 < cooling);
        let (everyone, around, crowd) = if spent {
            let around = agents.iter().map(|a| (a.index, a.state.region)).collect();
            (Vec::new(), around, NoCrowd::Search(lacam::NoCrowd::Budget))
        } else {
            let Crowd {
                order,
                bads,
                around,
            } = self.crowd_of(m, agents, &members, t);
            let everyone: Vec<usize> = order.iter().map(|&s| agents[s].index).collect();
            let work = lacam::CROWD_WORK;
            match self.plan_crowd(m, agents, occupied, &members, &order, bads, t, work, false) {
                Ok(()) => return,
                Err(e) => {
                    if matches!(e, NoCrowd::Search(lacam::NoCrowd::Budget)) {
                        self.crowd_spent = Some(t);
                    }
                    (everyone, around, e)
                }
            }
        };
        let mut last = None;
        if everyone.len() <= MAX_GROUP_AGENTS {
            match self.plan_group(m, agents, occupied, &everyone, t, true) {
                Ok(()) => return,
                Err(e) => last = Some(e),
            }
        }
        // No joint schedule: the agents stay, and try again when anything
        // has moved; those taken off a schedule plan their task again.
        let busy_any = around.len() > everyone.len();
        self.failed.insert(d.clone(), around);
        for &j in &members {
            if let Some(s) = self.slot[j] {
                let a = &mut agents[s];
                if a.mode == Mode::Plan && !a.trace.done {
                    a.replan(m, t, "resume", Vec::new());
                }
            }
        }
        let names: Vec<String> = members
            .iter()
            .map(|&j| format!("`{}`", m.agents[j].name))
            .collect();
        let why = match (crowd, last) {
            (_, Some(NoSchedule::Unreachable(_))) | (NoCrowd::Alone(_), _) => {
                let who = match crowd {
                    NoCrowd::Alone(j) => format!("`{}`", m.agents[j].name),
                    _ => "an agent".into(),
                };
                format!(
                    "deadlocked with {}: {who} cannot reach its goal from where it is even alone",
                    names.join(", ")
                )
            }
            (NoCrowd::Search(lacam::NoCrowd::Budget), _) | (_, Some(NoSchedule::Budget)) => format!(
                "deadlocked with {}: no joint schedule found within the search's budget",
                names.join(", ")
            ),
            (_, Some(NoSchedule::None)) if !busy_any => format!(
                "deadlocked with {}: no joint schedule exists: every configuration the agents can reach was searched",
                names.join(", ")
            ),
            _ if busy_any => format!(
                "deadlocked with {}: no joint schedule exists while the agents of the schedules under way hold where they are",
                names.join(", ")
            ),
            _ => format!(
                "deadlocked with {}: no configuration reachable from here has every agent on its goal at once, and the one-at-a-time search is too large to run",
                names.join(", ")
            ),
        };
        for &j in &d {
            if let Some(s) = self.slot[j] {
                if !agents[s].trace.done {
                    agents[s].trace.why = Some(why.clone());
                }
            }
        }
    }

    /// The agents within `hops` region moves of any of `set`, with `set`.
    fn near(&self, agents: &[Agent<'_>], set: &[usize], hops: usize) -> Vec<usize> {
        let mut regions: Vec<RegionId> = set
            .iter()
            .filter_map(|&j| self.slot[j].map(|s| agents[s].state.region))
            .collect();
        let wts = agents[0].product.wts;
        for _ in 0..hops {
            let more: Vec<RegionId> = regions
                .iter()
                .flat_map(|&r| wts.outgoing(r).map(|tr| tr.to))
                .collect();
            regions.extend(more);
            regions.sort_unstable_by_key(|r| r.0);
            regions.dedup();
        }
        let mut out: Vec<usize> = agents
            .iter()
            .filter(|a| set.contains(&a.index) || regions.contains(&a.state.region))
            .map(|a| a.index)
            .collect();
        out.sort_unstable();
        out
    }

    /// The slots of `set`, highest priority first.
    fn by_priority(&self, agents: &[Agent<'_>], set: &[usize], t: f64) -> Vec<usize> {
        let mut order: Vec<usize> = set.iter().filter_map(|&j| self.slot[j]).collect();
        order.sort_by(|&x, &y| {
            let (p, q) = (agents[x].priority(t), agents[y].priority(t));
            p.0.cmp(&q.0).then(p.1.total_cmp(&q.1)).then(p.2.cmp(&q.2))
        });
        order
    }

    /// Temporary task: the agent of `d` with the shortest way out (the
    /// lower priority on a tie; one with a pending hard deadline only when
    /// no other has one) goes to the nearest free region off the others'
    /// ways.
    fn evacuate(
        &mut self,
        m: &CheckedMission,
        agents: &mut [Agent<'_>],
        occupied: &[Option<usize>],
        d: &[usize],
        t: f64,
    ) -> bool {
        let order = self.by_priority(agents, d, t);
        let order = &order;
        let others = |c: usize| order.iter().copied().filter(move |&o| o != order[c]);
        // Each agent's way out of the others' ways, if it has one.
        let ways: Vec<(usize, Vec<RegionId>)> = (0..order.len())
            .filter_map(|c| {
                let mut avoid: Vec<RegionId> = Vec::new();
                for h in others(c) {
                    let b = &agents[h];
                    avoid.push(b.state.region);
                    avoid.extend_from_slice(b.path_ahead());
                    avoid.extend(b.goal());
                }
                let a = &agents[order[c]];
                let bad = a.forbidden(m, t);
                route_to(a, occupied, &bad, &|r| !avoid.contains(&r)).map(|r| (c, r))
            })
            .collect();
        // The cheaper yield wins: the shortest way out, the lower priority
        // on a tie (the first minimum from the lowest); an agent with a
        // pending hard deadline yields only when no other can
        // (docs/coordination.md).
        let urgent = |c: usize| agents[order[c]].priority(t).0 == 0;
        let Some((c, route)) = ways
            .into_iter()
            .rev()
            .min_by_key(|(c, r)| (urgent(*c), r.len()))
        else {
            return false;
        };
        let s = order[c];
        let yields_to: Vec<usize> = others(c).map(|h| agents[h].index).collect();
        let mut area = vec![agents[s].state.region];
        area.extend_from_slice(&route[..route.len() - 1]);
        let a = &mut agents[s];
        a.waiting = None;
        a.trace.events.push(Event {
            t,
            kind: EventKind::TemporaryTask {
                route: route.clone(),
                yields_to: yields_to.clone(),
            },
        });
        a.mode = Mode::Yield {
            route,
            step: 0,
            yields_to,
            area,
        };
        true
    }

    fn plan_group(
        &mut self,
        m: &CheckedMission,
        agents: &mut [Agent<'_>],
        occupied: &[Option<usize>],
        set: &[usize],
        t: f64,
        full: bool,
    ) -> Result<(), NoSchedule> {
        let order = self.by_priority(agents, set, t);
        let n = m.regions.len();
        let mut fixed: Vec<bool> = occupied.iter().map(Option::is_some).collect();
        let members: Vec<Member> = order
            .iter()
            .map(|&s| {
                let a = &agents[s];
                fixed[a.state.region.0 as usize] = false;
                let bad = a.forbidden(m, t);
                let next = (0..n)
                    .map(|r| {
                        a.product
                            .wts
                            .outgoing(RegionId(r as u32))
                            .map(|tr| tr.to.0)
                            .filter(|&q| !bad[q as usize])
                            .collect()
                    })
                    .collect();
                Member {
                    start: a.state.region.0,
                    goal: a.goal().map(|g| g.0),
                    next,
                }
            })
            .collect();
        let moves = schedule(&members, &fixed, full)?;
        let order: Vec<usize> = order.iter().map(|&s| agents[s].index).collect();
        self.start_group(m, agents, order, moves, t);
        Ok(())
    }

    /// Runs the schedule `moves` (`(member, from, to)`, members indexed
    /// into `order`, mission agents) as a new group.
    fn start_group(
        &mut self,
        m: &CheckedMission,
        agents: &mut [Agent<'_>],
        order: Vec<usize>,
        moves: Vec<(usize, u32, u32)>,
        t: f64,
    ) {
        let id = self.groups.len();
        let moves: Vec<(usize, RegionId, RegionId)> = moves
            .into_iter()
            .map(|(i, f, to)| (order[i], RegionId(f), RegionId(to)))
            .collect();
        for &j in &order {
            let Some(s) = self.slot[j] else { continue };
            let a = &mut agents[s];
            a.mode = Mode::Group(id);
            a.waiting = None;
            a.trace.events.push(Event {
                t,
                kind: EventKind::GroupPlan {
                    agents: order.clone(),
                    moves: moves.len(),
                },
            });
        }
        self.groups.push(GroupRun::new(order, moves, t));
        if self.groups[id].moves.is_empty() {
            self.end_group(m, agents, id, t);
        }
    }

    /// At the first turn: when at least [`CROWD_START_AGENTS`] agents share
    /// the workspace and every one's task is to reach a region
    /// (`Agent::reach_only`), their plans cross often enough that one
    /// joint schedule beats repairing them as they meet: the crowd search
    /// plans them all. Otherwise, or without a schedule, each follows its
    /// plan.
    fn crowd_start(
        &mut self,
        m: &CheckedMission,
        agents: &mut [Agent<'_>],
        occupied: &[Option<usize>],
        t: f64,
    ) {
        if agents.len() < CROWD_START_AGENTS
            || agents.len() != m.agents.len()
            || !agents
                .iter()
                .all(|a| a.reach_only() && a.mode == Mode::Plan && !a.no_plan)
        {
            return;
        }
        let everyone: Vec<usize> = agents.iter().map(|a| a.index).collect();
        let Crowd { order, bads, .. } = self.crowd_of(m, agents, &everyone, t);
        let _ = self.plan_crowd(
            m,
            agents,
            occupied,
            &everyone,
            &order,
            bads,
            t,
            lacam::CROWD_START_WORK,
            true,
        );
    }

    /// The agents that can meet `members`: every agent not in a schedule
    /// under way whose region is connected to one of theirs over regions
    /// some agent may enter now (a wall for everyone separates), highest
    /// priority first, as slots, with the regions each may not enter; and
    /// where every agent in those regions is (busy or not).
    fn crowd_of(
        &self,
        m: &CheckedMission,
        agents: &[Agent<'_>],
        members: &[usize],
        t: f64,
    ) -> Crowd {
        let wts = agents[0].product.wts;
        let n = m.regions.len();
        let busy = |a: &Agent<'_>| matches!(a.mode, Mode::Group(id) if self.groups[id].active);
        let candidates: Vec<usize> = self
            .by_priority(agents, &(0..m.agents.len()).collect::<Vec<_>>(), t)
            .into_iter()
            .filter(|&s| !busy(&agents[s]) && !agents[s].stopped())
            .collect();
        let bads: Vec<Vec<bool>> = candidates
            .iter()
            .map(|&s| agents[s].forbidden(m, t))
            .collect();
        let open: Vec<bool> = (0..n).map(|r| bads.iter().any(|b| !b[r])).collect();
        let mut reach = vec![false; n];
        let mut queue: VecDeque<u32> = members
            .iter()
            .filter_map(|&j| self.slot[j].map(|s| agents[s].state.region.0))
            .collect();
        for &r in &queue {
            reach[r as usize] = true;
        }
        while let Some(r) = queue.pop_front() {
            for tr in wts.outgoing(RegionId(r)) {
                let q = tr.to.0 as usize;
                if !reach[q] && open[q] {
                    reach[q] = true;
                    queue.push_back(q as u32);
                }
            }
        }
        let around = agents
            .iter()
            .filter(|a| reach[a.state.region.0 as usize])
            .map(|a| (a.index, a.state.region))
            .collect();
        let (order, bads) = candidates
            .into_iter()
            .zip(bads)
            .filter(|(s, _)| reach[agents[*s].state.region.0 as usize])
            .unzip();
        Crowd {
            order,
            bads,
            around,
        }
    }

    /// The crowd search (`lacam`) over `order` (slots, highest priority
    /// first; `bads` the regions each may not enter): each agent that still
    /// has a task to its goal, the finished ones back to where they are.
    /// An agent that cannot reach its goal even alone is not searched for
    /// (it is the reason, if nothing else needs to move). `partial`: the
    /// parts of the crowd no way connects that have a schedule run it even
    /// when another part has none (the crowd from the start); otherwise a
    /// part without one is the answer.
    #[allow(clippy::too_many_arguments)]
    fn plan_crowd(
        &mut self,
        m: &CheckedMission,
        agents: &mut [Agent<'_>],
        occupied: &[Option<usize>],
        members: &[usize],
        order: &[usize],
        bads: Vec<Vec<bool>>,
        t: f64,
        work: usize,
        partial: bool,
    ) -> Result<(), NoCrowd> {
        let wts = agents[0].product.wts;
        let n = m.regions.len();
        let next: Vec<Vec<u32>> = (0..n)
            .map(|r| wts.outgoing(RegionId(r as u32)).map(|tr| tr.to.0).collect())
            .collect();
        let mut fixed: Vec<bool> = occupied.iter().map(Option::is_some).collect();
        let mut goals_taken = vec![false; n];
        let mut walkers = Vec::with_capacity(order.len());
        let mut alone = None;
        for (&s, bad) in order.iter().zip(bads) {
            let a = &agents[s];
            fixed[a.state.region.0 as usize] = false;
            // A goal another agent (higher first) already has is left to
            // that one; a finished agent comes back to where it is.
            let goal = a
                .goal()
                .or(Some(a.state.region))
                .map(|g| g.0)
                .filter(|&g| !std::mem::replace(&mut goals_taken[g as usize], true));
            let hard = a.deadlines(t).0;
            let pace = a
                .product
                .wts
                .outgoing(a.state.region)
                .map(|tr| tr.duration)
                .fold(0.0, f64::max);
            walkers.push(lacam::Walker {
                start: a.state.region.0,
                goal,
                bad,
                urgent: hard.is_finite(),
                deadline: hard - t,
                pace,
            });
        }
        // An agent whose goal is out of its reach even alone keeps no goal
        // here.
        for (k, w) in walkers.iter_mut().enumerate() {
            let Some(g) = w.goal else { continue };
            if !lacam::connects(&next, &fixed, &w.bad, w.start, g) {
                w.goal = None;
                if members.contains(&agents[order[k]].index) {
                    alone.get_or_insert(agents[order[k]].index);
                }
            }
        }
        // Walkers that no way connects (a wall, or an agent that stays
        // between them) are searched apart: a sealed component is searched
        // through alone, and quickly, and does not make the search of the
        // others run out of work. Smallest first; each gets a share of the
        // work by its walkers, at least an eighth, within the whole.
        let mut parts = components(&next, &fixed, &walkers);
        parts.sort_by_key(Vec::len);
        let total = walkers.len().max(1);
        let mut left = work;
        let mut moves = Vec::new();
        let mut planned = Vec::new();
        let mut failure = None;
        for (k, part) in parts.iter().enumerate() {
            let share = if k + 1 == parts.len() {
                left
            } else {
                left.min((work / total).saturating_mul(part.len()).max(work / 8))
            };
            left = left.saturating_sub(share);
            let sub: Vec<lacam::Walker> = part.iter().map(|&i| walkers[i].clone()).collect();
            match lacam::solve(&next, &fixed, &sub, share) {
                Ok(configs) => {
                    let base = planned.len();
                    moves.extend(
                        lacam::moves(&configs)
                            .into_iter()
                            .map(|(i, f, to)| (base + i, f, to)),
                    );
                    planned.extend(part.iter().copied());
                }
                Err(e) => {
                    // The worse failure is the one to tell: a budget that
                    // ran out says less than a search that was complete.
                    failure = Some(match (failure, e) {
                        (Some(lacam::NoCrowd::Budget), _) | (_, lacam::NoCrowd::Budget) => {
                            lacam::NoCrowd::Budget
                        }
                        _ => lacam::NoCrowd::None,
                    });
                }
            }
        }
        if let Some(e) = failure.filter(|_| !partial || planned.is_empty()) {
            return Err(NoCrowd::Search(e));
        }
        if moves.is_empty() {
            if let Some(j) = alone {
                return Err(NoCrowd::Alone(j));
            }
        }
        let order: Vec<usize> = planned.iter().map(|&k| agents[order[k]].index).collect();
        self.start_group(m, agents, order, moves, t);
        Ok(())
    }
}

/// The walkers (indices) in each part of the region graph that regions
/// neither `fixed` nor forbidden to every walker connect.
fn components(next: &[Vec<u32>], fixed: &[bool], walkers: &[lacam::Walker]) -> Vec<Vec<usize>> {
    let n = next.len();
    let open: Vec<bool> = (0..n)
        .map(|r| !fixed[r] && walkers.iter().any(|w| !w.bad[r]))
        .collect();
    let mut part = vec![usize::MAX; n];
    let mut parts: Vec<Vec<usize>> = Vec::new();
    for (i, w) in walkers.iter().enumerate() {
        let s = w.start as usize;
        if part[s] == usize::MAX {
            let id = parts.len();
            parts.push(Vec::new());
            part[s] = id;
            let mut queue = VecDeque::from([w.start]);
            while let Some(r) = queue.pop_front() {
                for &q in &next[r as usize] {
                    if open[q as usize] && part[q as usize] == usize::MAX {
                        part[q as usize] = id;
                        queue.push_back(q);
                    }
                }
            }
        }
        parts[part[s]].push(i);
    }
    parts
}

/// The agents that can meet a group (`Coordinator::crowd_of`).
struct Crowd {
    /// Their slots, highest priority first.
    order: Vec<usize>,
    /// The regions each may not enter.
    bads: Vec<Vec<bool>>,
    /// Every agent in the regions connected to the group's, with its
    /// region.
    around: Vec<(usize, RegionId)>,
}

/// Why the crowd search gave no schedule.
#[derive(Clone, Copy, Debug)]
enum NoCrowd {
    Search(lacam::NoCrowd),
    /// This agent cannot reach its goal even alone, and nothing else needs
    /// to move.
    Alone(usize),
}

/// A shortest route (excluding the start) over free regions `a` may enter
/// to the nearest region `goal` accepts.
fn route_to(
    a: &Agent<'_>,
    occupied: &[Option<usize>],
    bad: &[bool],
    goal: &dyn Fn(RegionId) -> bool,
) -> Option<Vec<RegionId>> {
    let start = a.state.region;
    let mut parent: HashMap<RegionId, RegionId> = HashMap::new();
    let mut queue = VecDeque::from([start]);
    while let Some(r) = queue.pop_front() {
        if r != start && goal(r) {
            let mut route = vec![r];
            let mut cur = r;
            while let Some(&p) = parent.get(&cur) {
                if p == start {
                    break;
                }
                route.push(p);
                cur = p;
            }
            route.reverse();
            return Some(route);
        }
        for tr in a.product.wts.outgoing(r) {
            let q = tr.to;
            let free = occupied[q.0 as usize].is_none_or(|j| j == a.index);
            if q != start && free && !bad[q.0 as usize] && !parent.contains_key(&q) {
                parent.insert(q, r);
                queue.push_back(q);
            }
        }
    }
    None
}

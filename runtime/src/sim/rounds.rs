//! A round of the shared clock in one agent's process (`simulate_as`,
//! docs/DISTRIBUTED.md "Rounds"): the agents before the own one are
//! stepped here, as every process steps them, from their states after the
//! previous round and the human inputs they announced with them; the own
//! agent is stepped and published; the agents after it are taken from
//! their states of this round. So a round waits for one message of each
//! peer, never for a chain of them.

use super::agent::Agent;
use super::coord::Coordinator;
use super::snapshot::Snapshot;
use super::{Fence, Peers, Resume, Script};
use missionc_compiler::model::CheckedMission;

/// What a process keeps of the other agents beside its copies of them.
pub(crate) struct Replicas {
    /// The state each agent last sent (where it stays if it is lost).
    last_seen: Vec<Option<Snapshot>>,
    /// The latest step whose state was taken from each agent.
    taken: Vec<Option<usize>>,
    /// The own agent's input from its human topic for its next step.
    pending: Option<Vec<f64>>,
    /// The agents that came back this round: their state is taken from
    /// their message of this round, not computed.
    back: Vec<usize>,
    /// The state this process computed for each agent it steps, right
    /// after the step (before the coordinator's turn after it), which is
    /// what the owner sends.
    computed: Vec<Option<Snapshot>>,
    /// This process was paused past its lease: the state it was handed
    /// when it was taken back (`Some(None)`: no one took it back).
    fence: Option<Option<Box<Resume>>>,
}

impl Replicas {
    pub(crate) fn new(agents: usize) -> Replicas {
        Replicas {
            last_seen: vec![None; agents],
            taken: vec![None; agents],
            pending: None,
            back: Vec::new(),
            computed: vec![None; agents],
            fence: None,
        }
    }

    /// The agents readmitted at the start of this round.
    pub(crate) fn returned(&mut self, back: Vec<usize>) {
        self.back = back;
    }

    /// Whether this process computes agent `who`'s step: it acts before
    /// the own agent and did not just come back.
    pub(crate) fn computes(&self, me: usize, who: usize) -> bool {
        who < me && !self.back.contains(&who)
    }

    /// At the start of round `k` (the run's first is `first`): the states
    /// after the last round of the agents this process steps itself
    /// and the inputs they announced; a lost one stays where its last
    /// state put it, in `occupied`.
    pub(crate) fn start_round(
        &mut self,
        m: &CheckedMission,
        p: &mut dyn Peers,
        lost: &mut Vec<usize>,
        (agents, coord): (&mut [Agent<'_>], &Coordinator),
        (scripts, occupied): (&mut [Option<Script>], &mut [Option<usize>]),
        (k, first): (usize, usize),
    ) {
        for a in agents.iter_mut() {
            let who = a.index;
            if lost.contains(&who) || !self.computes(p.me(), who) {
                continue;
            }
            let before = a.state.region;
            // Its state after step `k - 1` (unless already taken), which
            // should be this process's copy (the owner's wins where it is
            // not), and the input it announced for step `k`.
            if k == first
                || self.taken[who] == Some(k - 1)
                || self.receive(m, p, a, coord, &mut scripts[who], k - 1)
            {
                continue;
            }
            if self.fenced() {
                return;
            }
            lost.push(who);
            self.lose(m, a, coord);
            let after = a.state.region;
            if after != before {
                occupied[before.0 as usize] = None;
                occupied[after.0 as usize] = Some(who);
            }
        }
    }

    /// Asks `p` whether this process was paused past its lease
    /// ([`Peers::fence`]).
    pub(crate) fn check_fence(&mut self, p: &mut dyn Peers) {
        match p.fence() {
            Fence::Clear => {}
            Fence::Rejoined(r) => self.fence = Some(Some(r)),
            Fence::Failed => self.fence = Some(None),
        }
    }

    /// Whether this process was paused past its lease (the round is given
    /// up: it resumes from what it is handed, [`Replicas::rejoined`]).
    pub(crate) fn fenced(&self) -> bool {
        self.fence.is_some()
    }

    /// The state this paused process was handed, taken once; `Err` when
    /// no one took it back.
    pub(crate) fn rejoined(&mut self) -> Result<Option<Box<Resume>>, super::SimError> {
        match self.fence.take() {
            None => Ok(None),
            Some(Some(r)) => Ok(Some(r)),
            Some(None) => Err(super::SimError::Fenced),
        }
    }

    /// This process stepped agent `a` (one before its own).
    pub(crate) fn stepped(&mut self, a: &Agent<'_>) {
        self.computed[a.index] = Some(Snapshot::of(a));
    }

    /// Before the own agent's step `k` at time `t`: the input announced
    /// with its previous state joins its script.
    pub(crate) fn own_input(&mut self, script: &mut Option<Script>, t: f64) {
        if let Some(u) = self.pending.take() {
            script.get_or_insert_with(Vec::new).push((t, u));
        }
    }

    /// After the own agent's step `k`: its state, announcing the input
    /// from its human topic (if one came) for its next step.
    pub(crate) fn publish(&mut self, p: &mut dyn Peers, k: usize, a: &Agent<'_>) {
        self.pending = p.human();
        p.publish(k, &Snapshot::of(a).announcing(self.pending.clone()));
    }

    /// Agent `a`'s state after its step `k`, applied to this process's
    /// copy (if this process computed that step, a difference is
    /// reported); `false` when it is lost.
    pub(crate) fn receive(
        &mut self,
        m: &CheckedMission,
        p: &mut dyn Peers,
        a: &mut Agent<'_>,
        coord: &Coordinator,
        script: &mut Option<Script>,
        k: usize,
    ) -> bool {
        let who = a.index;
        let Some(mut snap) = p.receive(who, k) else {
            // A peer seems gone; unless this process was the one paused.
            self.check_fence(p);
            return false;
        };
        let next = snap.take_announced();
        let computed = self.computed[who].take();
        if computed.as_ref() != Some(&snap) {
            if !snap.clone().apply(m, a, coord.groups()) {
                return false;
            }
            if computed.is_some() {
                p.diverged(who, k);
            }
        }
        if let Some(u) = next.filter(|u| u.len() == a.u_h.len()) {
            let t = (k + 1) as f64 * m.simulation.dt;
            script.get_or_insert_with(Vec::new).push((t, u));
        }
        self.last_seen[who] = Some(snap);
        self.taken[who] = Some(k);
        true
    }

    /// Agent `a` is lost: it stays where its last message put it, as every
    /// process that heard that message keeps it.
    pub(crate) fn lose(&mut self, m: &CheckedMission, a: &mut Agent<'_>, coord: &Coordinator) {
        // What it computed for it is of no more use.
        self.computed[a.index] = None;
        if let Some(snap) = &self.last_seen[a.index] {
            snap.clone().apply(m, a, coord.groups());
        }
        a.lost = true;
    }
}

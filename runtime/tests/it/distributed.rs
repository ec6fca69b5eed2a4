#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic, missing_docs)]
//! The distributed run (`simulate_as`, one agent per thread here, one per
//! process in `missionc agent`) against the embedded one: with every
//! message delivered, each agent's own trace is `simulate_with`'s, field for
//! field; with an agent gone quiet, the others treat it as a static
//! obstacle and never enter its region.

use missionc_compiler::check;
use missionc_compiler::model::CheckedMission;
use missionc_runtime::sim::{
    simulate_as, simulate_with, AgentTrace, Models, Peers, Script, Snapshot,
};
use std::sync::mpsc::{channel, Receiver, Sender};
use std::time::Duration;

use crate::support;
use support::swap;

/// One message: sender, step, encoded snapshot.
type Message = (usize, usize, Vec<u8>);

/// An agent's peers over in-process channels: every message to every
/// other agent, received in order per sender.
struct Channels {
    me: usize,
    to: Vec<Option<Sender<Message>>>,
    from: Receiver<Message>,
    /// Messages that came before their turn: (sender, step) → snapshot.
    early: std::collections::HashMap<(usize, usize), Vec<u8>>,
    /// This agent goes quiet after this step (a crash).
    quiet_after: Option<usize>,
    /// Human inputs from a "topic": (the step after which it arrives, u).
    human: Vec<(usize, Vec<f64>)>,
    /// The step last published.
    at: Option<usize>,
    /// The states of others this process computed and their owner sent
    /// otherwise: (agent, step).
    diverged: Vec<(usize, usize)>,
}

impl Peers for Channels {
    fn me(&self) -> usize {
        self.me
    }

    fn publish(&mut self, k: usize, snapshot: &Snapshot) {
        self.at = Some(k);
        if self.quiet_after.is_some_and(|q| k > q) {
            return;
        }
        // Encoded, as the network carries it.
        let text = postcard::to_stdvec(snapshot).unwrap();
        for tx in self.to.iter().flatten() {
            let _ = tx.send((self.me, k, text.clone()));
        }
    }

    fn receive(&mut self, s: usize, k: usize) -> Option<Snapshot> {
        if self.quiet_after.is_some_and(|q| k > q) {
            return None; // crashed: it hears no one either
        }
        loop {
            if let Some(text) = self.early.remove(&(s, k)) {
                return Some(postcard::from_bytes(&text).unwrap());
            }
            match self.from.recv_timeout(Duration::from_millis(500)) {
                Ok((from, at, text)) => {
                    self.early.insert((from, at), text);
                }
                Err(_) => return None,
            }
        }
    }

    fn human(&mut self) -> Option<Vec<f64>> {
        // Asked after each step, before its state is published.
        let step = self.at.map_or(0, |a| a + 1);
        let i = self.human.iter().position(|(k, _)| *k == step)?;
        Some(self.human.remove(i).1)
    }

    fn diverged(&mut self, s: usize, k: usize) {
        self.diverged.push((s, k));
    }
}

/// Runs every agent of `m` in its own thread; `quiet` goes quiet after
/// step `k`. Returns each agent's own trace and what it saw lost.
fn distributed(
    m: &CheckedMission,
    scripts: &[Option<Script>],
    quiet: Option<(usize, usize)>,
) -> Vec<(AgentTrace, Vec<usize>)> {
    distributed_with(m, scripts, quiet, &[])
        .into_iter()
        .map(|(t, lost, diverged)| {
            assert!(diverged.is_empty(), "computed states differ: {diverged:?}");
            (t, lost)
        })
        .collect()
}

/// [`distributed`] with human inputs from each agent's "topic": `(agent,
/// step after which it arrives, u)`; also what each process computed that
/// its owner sent otherwise.
#[allow(clippy::type_complexity)]
fn distributed_with(
    m: &CheckedMission,
    scripts: &[Option<Script>],
    quiet: Option<(usize, usize)>,
    human: &[(usize, usize, Vec<f64>)],
) -> Vec<(AgentTrace, Vec<usize>, Vec<(usize, usize)>)> {
    let n = m.agents.len();
    let (txs, rxs): (Vec<_>, Vec<_>) = (0..n).map(|_| channel()).unzip();
    let mut peers: Vec<Channels> = rxs
        .into_iter()
        .enumerate()
        .map(|(me, from)| Channels {
            me,
            to: (0..n).map(|j| (j != me).then(|| txs[j].clone())).collect(),
            from,
            early: Default::default(),
            quiet_after: quiet.filter(|q| q.0 == me).map(|q| q.1),
            human: human
                .iter()
                .filter(|h| h.0 == me)
                .map(|h| (h.1, h.2.clone()))
                .collect(),
            at: None,
            diverged: Vec::new(),
        })
        .collect();
    drop(txs);
    std::thread::scope(|scope| {
        let handles: Vec<_> = peers
            .iter_mut()
            .map(|p| {
                scope.spawn(move || {
                    // Each process builds its own models.
                    let models = Models::new(m);
                    let me = p.me;
                    let (trace, lost) = simulate_as(m, &models, scripts, p, None).unwrap();
                    (
                        trace.agents[me].clone(),
                        lost,
                        std::mem::take(&mut p.diverged),
                    )
                })
            })
            .collect();
        handles.into_iter().map(|h| h.join().unwrap()).collect()
    })
}

fn same_as_embedded(name: &str, m: &CheckedMission) {
    let models = Models::new(m);
    let reference = simulate_with(m, &models, &[], &mut |_| {}).unwrap();
    let got = distributed(m, &[], None);
    for (i, (own, lost)) in got.iter().enumerate() {
        assert!(lost.is_empty(), "{name}: agent {i} lost {lost:?}");
        assert_eq!(own, &reference.agents[i], "{name}: agent {i}");
    }
}

#[test]
fn the_case_study_runs_as_embedded() {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../examples/case_study.mission"
    ))
    .unwrap();
    let m = check(&text).mission.unwrap();
    assert!(m.agents.len() > 1);
    same_as_embedded("case study", &m);
}

#[test]
fn nested_specifications_run_as_embedded() {
    // Two agents with nested parts that meet in a corridor (a wait, a
    // temporary task and a joint schedule): each agent's snapshot carries
    // its readings of the obligations, and every agent's trace is the
    // embedded run's.
    let m = check(
        "region w  = box [0, 0] .. [1, 1];
         region c1 = box [1, 0] .. [2, 1] label depot;
         region c2 = box [2, 0] .. [3, 1];
         region e  = box [3, 0] .. [4, 1] label office;
         region n1 = box [1, 1] .. [2, 2] label charger;
         region n2 = box [2, 1] .. [3, 2];
         dynamics drone { A = [[0, 0], [0, 0]]; B = [[1, 0], [0, 1]]; u_max = 20.0; gain = 4; }
         agent x { dynamics drone; start w; hard: F[0, 6] (depot && F[0, 3] office);
                   soft: F[0, 1] (depot && F[0, 1] office); }
         agent y { dynamics drone; start e; hard: F depot && G (c2 -> F[0, 2] charger); }",
    )
    .mission
    .unwrap();
    assert!(m.agents.iter().all(|a| !a.hard.nested.is_empty()));
    same_as_embedded("nested", &m);
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../examples/patrol.mission"
    ))
    .unwrap();
    same_as_embedded("patrol", &check(&text).mission.unwrap());
}

#[test]
fn corridors_doors_and_plazas_run_as_embedded() {
    for (name, sc) in [
        ("corridor", swap(&["#.###.#", "A.....B"], &[1, 0], 40.0)),
        (
            "door",
            swap(&["A..#..C", ".......", "B..#..D"], &[2, 3, 0, 1], 80.0),
        ),
        (
            "plaza",
            swap(&["AB..", "C...", "...D", "..E."], &[4, 3, 1, 0, 2], 60.0),
        ),
    ] {
        let m = check(&sc.text()).mission.unwrap();
        same_as_embedded(name, &m);
    }
}

#[test]
fn a_quiet_agent_is_a_static_obstacle() {
    // Agent B stops talking after its first step, in the corridor's east
    // end; A must not enter the region B was last seen in.
    let sc = swap(&["#.###.#", "A.....B"], &[1, 0], 10.0);
    let m = check(&sc.text()).mission.unwrap();
    let got = distributed(&m, &[], Some((1, 0)));
    let (a, lost) = &got[0];
    assert_eq!(lost, &[1], "A reports B lost");
    let b_start = m.agents[1].start;
    assert!(
        a.visited.iter().all(|&(r, _)| r != b_start),
        "A entered the region of the lost B: {:?}",
        a.visited
    );
    assert!(!a.done, "A's goal is where B stands");
}

#[test]
fn a_quiet_agent_before_the_others_is_a_static_obstacle_where_its_last_state_put_it() {
    // The reverse of the test above: A (the first agent, whose steps B
    // computes itself) stops talking after its first step. B must declare
    // it lost, keep it where its last state put it (the start), and never
    // enter that region.
    let sc = swap(&["#.###.#", "A.....B"], &[1, 0], 10.0);
    let m = check(&sc.text()).mission.unwrap();
    let got = distributed(&m, &[], Some((0, 0)));
    let (b, lost) = &got[1];
    assert_eq!(lost, &[0], "B reports A lost");
    let a_start = m.agents[0].start;
    assert!(
        b.visited.iter().all(|&(r, _)| r != a_start),
        "B entered the region of the lost A: {:?}",
        b.visited
    );
}

#[test]
fn human_inputs_from_a_topic_apply_at_the_next_step_in_every_process() {
    // The case study with its first agent steered from the network: the
    // inputs arrive after steps 40 and 90 and, announced with the agent's
    // state, apply at steps 41 and 91 in every process. Every trace is the
    // embedded run whose script has them at those steps.
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../examples/case_study.mission"
    ))
    .unwrap();
    let m = check(&text).mission.unwrap();
    let dt = m.simulation.dt;
    let inputs = vec![(0, 40, vec![0.4, -0.3]), (0, 90, vec![0.0, 0.0])];
    let script: Script = inputs
        .iter()
        .map(|(_, k, u)| ((k + 1) as f64 * dt, u.clone()))
        .collect();
    let models = Models::new(&m);
    let reference = simulate_with(&m, &models, &[Some(script)], &mut |_| {}).unwrap();
    let got = distributed_with(&m, &[Some(Vec::new())], None, &inputs);
    for (i, (own, lost, diverged)) in got.iter().enumerate() {
        assert!(lost.is_empty(), "agent {i} lost {lost:?}");
        assert!(
            diverged.is_empty(),
            "agent {i} computed otherwise: {diverged:?}"
        );
        let r = &reference.agents[i];
        if let Some(j) = (0..own.samples.len()).find(|&j| own.samples.get(j) != r.samples.get(j)) {
            panic!(
                "agent {i}: sample {j}: {:?} against {:?}",
                own.samples[j],
                r.samples.get(j)
            );
        }
        assert_eq!(own, &reference.agents[i], "agent {i}");
    }
    // The inputs moved the agent: the run is not the unsteered one.
    let plain = simulate_with(&m, &models, &[], &mut |_| {}).unwrap();
    assert_ne!(plain.agents[0].visited, got[0].0.visited);
}

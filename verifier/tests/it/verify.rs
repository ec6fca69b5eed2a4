#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic, missing_docs)]
//! The verifier end to end: proved, counterexample and unknown missions;
//! every counterexample replayed with the runtime's own dynamics, nominal
//! controller and κ; a randomised adversarial human against a proved
//! mission; the certificate against tampered claims; the SMT-LIB of a small
//! mission (recorded without running a solver).

use missionc_compiler::model::{CheckedMission, RegionId};
use missionc_compiler::plan::{dangerous, AgentModel, Search, State};
use missionc_compiler::tahd::Tahd;
use missionc_compiler::wts::{center, Controller};
use missionc_runtime::dynamics::{inside, Discretised};
use missionc_runtime::mixed::{box_distance, kappa};
use missionc_verifier::certificate::{certificate, Reported};
use missionc_verifier::smt::Problem;
use missionc_verifier::solver::{Answer, Recorder, Solver, Z3};
use missionc_verifier::{
    replay_step, verify, AgentReport, Kind, Options, Replay, Status, StepWitness,
};
use nalgebra::DMatrix;
use nalgebra::DVector;
use std::collections::HashSet;

fn mission(path: &str) -> CheckedMission {
    let text =
        std::fs::read_to_string(format!("{}/../{path}", env!("CARGO_MANIFEST_DIR"))).unwrap();
    let c = missionc_compiler::check(&text);
    c.mission
        .unwrap_or_else(|| panic!("{path}: {:?}", c.diagnostics))
}

/// `m` with every agent allowed to leave the union of the regions, for
/// tests of the forbidden regions alone (leaving is tested on its own).
fn allowing_outside(mut m: CheckedMission) -> CheckedMission {
    for a in &mut m.agents {
        a.outside_allowed = true;
    }
    m
}

fn region(m: &CheckedMission, name: &str) -> RegionId {
    RegionId(m.regions.iter().position(|r| r.name == name).unwrap() as u32)
}

/// What the runtime knows of an agent: its plan, TAhd and `Q_T`.
struct Runtime<'a> {
    m: &'a CheckedMission,
    agent: usize,
    disc: Discretised,
    plan: Vec<(State, f64)>,
    tahd: Tahd,
    q_t: HashSet<State>,
}

impl<'a> Runtime<'a> {
    fn new(m: &'a CheckedMission, agent: usize, dt: f64) -> Runtime<'a> {
        let a = &m.agents[agent];
        let plant = &m.dynamics[a.dynamics];
        let model = AgentModel::build(m, a);
        let (plan, q_t) = {
            let product = model.product(m, a);
            let start = product.initial().unwrap();
            let plan = product.plan(&start, a.preference.h, Search::Exact).unwrap();
            let q_t = product.materialise(start, a.preference.h).unwrap().q_t();
            (
                plan.steps
                    .iter()
                    .map(|s| (s.state, s.time))
                    .collect::<Vec<_>>(),
                q_t.into_iter().collect(),
            )
        };
        Runtime {
            m,
            agent,
            disc: Discretised::new(plant, dt),
            plan,
            tahd: model.tahd,
            q_t,
        }
    }

    /// The regions the runtime forbids (and measures κ to) during plan step
    /// `k`, at time `t`.
    fn forbidden(&self, k: usize, t: f64) -> Vec<RegionId> {
        dangerous(self.m, &self.tahd, &self.q_t, self.plan[k].0.location, t)
    }

    /// The controller's target during plan step `k`: the centre of the
    /// step's source region before its hub, else of its target region.
    fn target(&self, k: usize, before_hub: bool) -> DVector<f64> {
        let r = if before_hub { k } else { k + 1 };
        center(self.m, self.plan[r].0.region)
    }

    /// One sample of `u = u_r + κ(x) u_h` as the runtime computes it during
    /// plan step `k` (without the runtime's shield, which is what is under
    /// test), `tau` into the sample (the input held), towards
    /// [`Runtime::target`].
    fn step_to(
        &self,
        (k, before_hub): (usize, bool),
        x: &DVector<f64>,
        u_h: &DVector<f64>,
        bad: &[RegionId],
        tau: f64,
    ) -> DVector<f64> {
        let a = &self.m.agents[self.agent];
        let plant = &self.m.dynamics[a.dynamics];
        let ctl = Controller::new(plant).unwrap();
        let goal = self.target(k, before_hub);
        let d_t = bad
            .iter()
            .map(|r| box_distance(&self.m.regions.get(r.0 as usize), x))
            .fold(f64::INFINITY, f64::min);
        let kap = kappa(d_t, a.kappa.margin, a.kappa.epsilon);
        Discretised::new(plant, tau).step(x, &(ctl.input(x, &goal) + u_h * kap))
    }

    /// [`Runtime::step_to`] over a whole sample.
    fn step(
        &self,
        k: (usize, bool),
        x: &DVector<f64>,
        u_h: &DVector<f64>,
        bad: &[RegionId],
    ) -> DVector<f64> {
        let a = &self.m.agents[self.agent];
        let ctl = Controller::new(&self.m.dynamics[a.dynamics]).unwrap();
        let goal = self.target(k.0, k.1);
        let d_t = bad
            .iter()
            .map(|r| box_distance(&self.m.regions.get(r.0 as usize), x))
            .fold(f64::INFINITY, f64::min);
        let kap = kappa(d_t, a.kappa.margin, a.kappa.epsilon);
        self.disc.step(x, &(ctl.input(x, &goal) + u_h * kap))
    }
}

/// The runtime's hub rule, written out: whether the controller is still
/// before the hub of `region` at `x`, given whether it was before this
/// sample (a region entry resets it) and the human's input. It passes the
/// hub within 10% of the half-widths of the centre, or when pushed.
fn still_before_hub(
    m: &CheckedMission,
    region: RegionId,
    x: &DVector<f64>,
    before: bool,
    u_h: &[f64],
) -> bool {
    let r = &m.regions.get(region.0 as usize);
    let scaled = (0..x.len())
        .map(|i| (x[i] - (r.min[i] + r.max[i]) / 2.0).abs() / ((r.max[i] - r.min[i]) / 2.0))
        .fold(0.0, f64::max);
    before && scaled > 0.1 && u_h.iter().all(|u| *u == 0.0)
}

fn witnesses(r: &AgentReport) -> Vec<(usize, &StepWitness)> {
    r.checks
        .iter()
        .filter_map(|c| match (&c.status, c.plan_step) {
            (Status::Step(w), Some(k)) => Some((k, w.as_ref())),
            (Status::Unknown(_, Some(w)), Some(k)) => Some((k, w.as_ref())),
            _ => None,
        })
        .collect()
}

fn vec(v: &[f64]) -> DVector<f64> {
    DVector::from_vec(v.to_vec())
}

/// Replays a witness's last step and, when reachable, its whole run from the
/// start; both must end in the region it names.
fn replay(m: &CheckedMission, rt: &Runtime<'_>, k: usize, w: &StepWitness) {
    let a = &m.agents[rt.agent];
    assert!(
        w.u_h.iter().all(|u| u.abs() <= a.human_u_max + 1e-12),
        "{w:?}"
    );
    let target = region(m, &w.enters);
    let bad = rt.forbidden(k, rt.plan[k].1);
    assert!(bad.contains(&target), "{} is not forbidden", w.enters);
    // κ ∈ {0, 1} is what the runtime's κ gives at x (outside the band).
    assert!(w.kappa == 0.0 || w.kappa == 1.0, "{w:?}");
    // Only a counterexample the verifier claims (the runtime's replay
    // confirmed it: `runtime`) must replay here step by step, run and last
    // step. A witness of an unknown check is the verifier's model only,
    // which may differ from this replica (its forbidden set is the
    // context's, κ measured to the set of the moment): it is not claimed.
    if w.runtime.is_none() {
        return;
    }
    let b = w.runtime.as_ref().unwrap();
    // The runtime enters a forbidden region there: the witness's own, or,
    // at a corner or facet it shares with another forbidden box, that one.
    let entered = b
        .region
        .unwrap_or_else(|| panic!("the runtime does not enter: {b:?}"));
    assert!(
        entered == target || bad.contains(&entered),
        "the runtime enters {entered:?}, not a forbidden region: {b:?}"
    );
    assert!(
        box_distance(&m.regions.get(entered.0 as usize), &vec(&b.x)) < 1e-9,
        "the runtime's break {b:?} is not in the region it names"
    );
    let last = w.run.last().map_or(k, |s| s.plan_step);
    if last != k {
        // The run is still on an earlier transition (on the facet it
        // shares with this step's source, where the runtime keeps it in its
        // region): the witness's own step is not the one the run takes, and
        // the runtime's replay above is what the claim rests on.
        return;
    }
    if w.reachable == Some(true) {
        assert!(w.kappa_exact, "the exact-κ run should exist: {w:?}");
        let mut x = center(m, rt.plan[0].0.region);
        // The runtime starts at the centre, past the hub.
        let (mut before_hub, mut step) = (false, 0);
        for (i, s) in w.run.iter().enumerate() {
            if s.plan_step != step {
                (before_hub, step) = (true, s.plan_step);
            }
            before_hub = still_before_hub(m, rt.plan[step].0.region, &x, before_hub, &s.u_h);
            assert_eq!(
                s.past_hub, !before_hub,
                "sample {i}: the hub rule: {:?}",
                w.run
            );
            for (a, b) in x.iter().zip(&s.x) {
                assert!(
                    (a - b).abs() < 1e-6,
                    "sample {i}: runtime {x} vs verifier {:?}",
                    s.x
                );
            }
            let bad = rt.forbidden(s.plan_step, rt.plan[s.plan_step].1);
            // The last sample ends where the path enters, `at` into it.
            x = if i + 1 == w.run.len() {
                rt.step_to((s.plan_step, before_hub), &x, &vec(&s.u_h), &bad, w.at)
            } else {
                rt.step((s.plan_step, before_hub), &x, &vec(&s.u_h), &bad)
            };
        }
        assert!(
            inside(&m.regions.get(target.0 as usize), &x),
            "the run ends at {x}, not in {}",
            w.enters
        );
    }
    // The last step on its own, from the plan step it happens in.
    let k = w.run.last().map_or(k, |s| s.plan_step);
    let bad = rt.forbidden(k, rt.plan[k].1);
    // Heading for the source's centre needs the state in the source.
    if w.before_hub {
        assert!(
            inside(&m.regions.get(rt.plan[k].0.region.0 as usize), &vec(&w.x)),
            "{w:?}"
        );
    }
    let next = rt.step_to((k, w.before_hub), &vec(&w.x), &vec(&w.u_h), &bad, w.at);
    assert!(
        inside(&m.regions.get(target.0 as usize), &next),
        "replayed x+ = {next} is not in {} (verifier: {:?})",
        w.enters,
        w.next
    );
}

#[test]
fn the_case_study_proves_where_leaving_the_regions_is_allowed() {
    // κ alone keeps out of the red regions; the unstable plant can be
    // pushed out of the workspace (a test of its own), allowed here.
    let m = allowing_outside(mission("tests/fixtures/partition.mission"));
    let reports = verify(&m, &Options::default(), &Z3::default());
    assert_eq!(reports.len(), 2);
    for r in &reports {
        let plan = r.plan.as_ref().unwrap();
        let kinds = |k: Kind| {
            r.checks
                .iter()
                .filter(|c| c.kind == k && c.plan_step.is_some())
                .count()
        };
        assert_eq!(kinds(Kind::KappaSafety), plan.steps.len() - 1);
        assert_eq!(kinds(Kind::Corridor), plan.steps.len() - 1);
        let certificates = r.checks.iter().filter(|c| c.kind == Kind::PlanCertificate);
        assert_eq!(certificates.count(), 1);
        for c in &r.checks {
            assert_eq!(c.status, Status::Proved, "{:?}", c);
        }
    }
}

#[test]
fn too_small_a_margin_gives_a_reachable_counterexample_that_replays() {
    let m = mission("examples/unsafe_margin.mission");
    // The z3 checks alone: with the search's run reported, the long
    // unrollings are not tried.
    let z3_only = Options {
        no_search: true,
        ..Options::default()
    };
    let reports = verify(&m, &z3_only, &Z3::default());
    let r = &reports[0];
    let ws = witnesses(r);
    assert!(!ws.is_empty());
    let rt = Runtime::new(&m, 0, m.simulation.dt);
    // Under load z3's time limit may leave a step's reachability open (an
    // unknown that says it gave up): never unreachable, and one is reached.
    let gave_up = |k: usize| {
        r.checks.iter().any(|c| {
            c.plan_step == Some(k)
                && matches!(&c.status, Status::Unknown(why, _) if why.contains("gave up"))
        })
    };
    assert!(ws.iter().any(|(_, w)| w.reachable == Some(true)), "{ws:?}");
    for (k, w) in &ws {
        if w.reachable.is_none() && gave_up(*k) {
            continue;
        }
        assert_eq!(w.reachable, Some(true), "{w:?}");
        assert!(!w.nominal_only);
        replay(&m, &rt, *k, w);
        // The suggested margin is above the distance z3 found, and proves.
        let (crit, safe) = (w.critical_distance.unwrap(), w.safe_margin.unwrap());
        assert!(
            safe > crit && crit > m.agents[0].kappa.margin,
            "{crit} {safe}"
        );
    }
    // With that margin the mission proves.
    let margin = ws
        .iter()
        .map(|(_, w)| w.safe_margin.unwrap())
        .fold(0.0, f64::max);
    let mut safer = m.clone();
    safer.agents[0].kappa.margin = margin;
    let again = verify(&safer, &Options::default(), &Z3::default());
    for c in &again[0].checks {
        assert_eq!(c.status, Status::Proved, "{c:?}");
    }
}

#[test]
fn a_counterexample_that_bounded_model_checking_cannot_reach_is_unknown() {
    // At the human's period (0.015 s) one sample is long enough for agent 1's
    // human to break several steps; some of those states are not reachable
    // within the bound.
    // The runtime replays a run at its own dt: the simulation's is the
    // human's period here.
    let mut m = allowing_outside(mission("tests/fixtures/partition.mission"));
    m.simulation.dt = 0.015;
    let opts = Options {
        agent: Some("ag1".into()),
        dt: Some(0.015),
        no_search: true,
        ..Options::default()
    };
    let r = &verify(&m, &opts, &Z3::default())[0];
    let rt = Runtime::new(&m, 0, 0.015);
    let mut unknown = 0;
    let mut reachable = 0;
    for c in r.checks.iter().filter(|c| c.plan_step.is_some()) {
        match &c.status {
            // Under load z3's time limit may leave reachability open
            // (a timeout, or a run that needs a κ the runtime does not
            // take): never a counterexample.
            Status::Unknown(why, Some(w)) => {
                if why.contains("not reachable") {
                    assert_eq!(w.reachable, Some(false));
                } else {
                    // Reached in the verifier's model but not broken when
                    // the runtime replays the run (it re-plans, or its
                    // path misses the region): unknown, never a
                    // counterexample.
                    assert!(
                        why.contains("not decided")
                            || why.contains("gave up")
                            || why.contains("the run does not break the hard part"),
                        "{why}"
                    );
                    assert!(w.runtime.is_none());
                }
                unknown += 1;
            }
            Status::Step(w) => {
                assert_eq!(w.reachable, Some(true));
                assert!(w.runtime.is_some(), "{w:?}");
                reachable += 1;
            }
            _ => {}
        }
    }
    assert!(unknown >= 1 && reachable >= 1, "{unknown} {reachable}");
    for (k, w) in witnesses(r) {
        replay(&m, &rt, k, w);
    }
}

/// A solver that gives up.
struct GivesUp;

impl Solver for GivesUp {
    fn solve(&self, _: &Problem) -> Answer {
        Answer::Unknown("timeout".into())
    }
}

#[test]
fn a_solver_that_gives_up_makes_every_check_unknown() {
    let m = mission("examples/tour.mission");
    let z3_only = Options {
        no_search: true,
        ..Options::default()
    };
    let r = &verify(&m, &z3_only, &GivesUp)[0];
    assert!(!r.checks.is_empty());
    // Every check that asks the solver is unknown. Two need no question:
    // a κ check with nothing forbidden within a step, and a corridor whose
    // floating-point run stays well inside; the certificate always asks.
    for c in &r.checks {
        let no_question = c.kind != Kind::PlanCertificate && c.status == Status::Proved;
        assert!(
            no_question || matches!(&c.status, Status::Unknown(why, None) if why == "timeout"),
            "{c:?}"
        );
    }
    let asked = |k: Kind| {
        r.checks
            .iter()
            .any(|c| c.kind == k && c.status != Status::Proved)
    };
    assert!(asked(Kind::PlanCertificate) && asked(Kind::KappaSafety));
}

/// A small deterministic generator (xorshift64*).
struct Rng(u64);

impl Rng {
    fn unit(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        (self.0.wrapping_mul(0x2545_f491_4f6c_dd1d) >> 11) as f64 / (1u64 << 53) as f64
    }
}

#[test]
fn a_randomised_adversarial_human_never_breaks_a_proved_mission() {
    let m = mission("tests/fixtures/partition.mission");
    let mut rng = Rng(0x9e37_79b9_7f4a_7c15);
    for agent in 0..m.agents.len() {
        let rt = Runtime::new(&m, agent, m.simulation.dt);
        let bound = m.agents[agent].human_u_max;
        let mut tried = 0;
        for k in 0..rt.plan.len() - 1 {
            let bad = rt.forbidden(k, rt.plan[k].1);
            let (s, g) = (rt.plan[k].0.region, rt.plan[k + 1].0.region);
            let boxes = [&m.regions.get(s.0 as usize), &m.regions.get(g.0 as usize)];
            for i in 0..4000 {
                let b = boxes[i % 2];
                // Points anywhere, biased to the faces (where the danger is).
                let x = DVector::from_iterator(
                    b.min.len(),
                    b.min.iter().zip(&b.max).map(|(lo, hi)| {
                        let u = rng.unit();
                        let u = if i % 3 == 0 { u.powi(8) } else { u };
                        lo + (hi - lo) * if rng.unit() < 0.5 { u } else { 1.0 - u }
                    }),
                );
                if bad.iter().any(|r| inside(&m.regions.get(r.0 as usize), &x)) {
                    continue;
                }
                // Extreme human inputs (corners of the box) and random ones.
                let u_h = DVector::from_iterator(
                    x.len(),
                    (0..x.len()).map(|_| {
                        let u = rng.unit();
                        if i % 2 == 0 {
                            if u < 0.5 {
                                -bound
                            } else {
                                bound
                            }
                        } else {
                            (2.0 * u - 1.0) * bound
                        }
                    }),
                );
                // Towards the target's centre, and from the source towards
                // its own centre (before its hub, or while waiting).
                for before_hub in [false, true] {
                    if before_hub && !inside(boxes[0], &x) {
                        continue;
                    }
                    let next = rt.step((k, before_hub), &x, &u_h, &bad);
                    tried += 1;
                    for r in &bad {
                        assert!(
                            !inside(&m.regions.get(r.0 as usize), &next),
                            "agent {agent}, step {k}: x = {x}, u_h = {u_h} (before the hub: {before_hub}) enters {}",
                            m.regions.get(r.0 as usize).name
                        );
                    }
                }
            }
        }
        assert!(tried > 10_000, "{tried}");
    }
}

#[test]
fn the_certificate_rejects_a_wrong_cost_and_a_hard_violation() {
    let m = mission("tests/fixtures/partition.mission");
    let a = &m.agents[0];
    let rt = Runtime::new(&m, 0, m.simulation.dt);
    let subs: Vec<_> = a
        .hard
        .subformulas
        .iter()
        .chain(&a.soft.subformulas)
        .collect();
    let times: Vec<f64> = rt.plan.iter().map(|(_, t)| *t).collect();
    let holds = |b: &missionc_compiler::mitl::Beta, j: usize| {
        let r = rt.plan[j].0.region;
        b.eval(&|p| m.holds(p, r))
    };
    let product_plan = verify(&m, &Options::default(), &Recorder::<Z3>::new(None))[0]
        .plan
        .clone()
        .unwrap();
    let good = Reported {
        dc: product_plan.dc,
        dd: product_plan.dd,
        dh: product_plan.dh,
        h: a.preference.h,
    };
    let z3 = Z3::default();
    assert_eq!(
        z3.solve(&certificate(&subs, &times, &holds, good, "good").0),
        Answer::Unsat
    );
    let wrong = Reported {
        dc: good.dc + 0.001,
        ..good
    };
    let (p, v) = certificate(&subs, &times, &holds, wrong, "wrong dc");
    let Answer::Sat(values) = z3.solve(&p) else {
        panic!("a wrong dc must be caught")
    };
    assert!((values[v.dc.0] - good.dc).abs() < 1e-9);
    // The same run read as if its second region were red violates the hard part.
    let red = |b: &missionc_compiler::mitl::Beta, j: usize| {
        if j == 1 {
            b.eval(&|p| matches!(p, missionc_compiler::model::Prop::Label(l) if m.labels[l.0 as usize].name == "a"))
        } else {
            holds(b, j)
        }
    };
    let (p, v) = certificate(&subs, &times, &red, good, "red");
    let Answer::Sat(values) = z3.solve(&p) else {
        panic!("a hard violation must be caught")
    };
    assert_eq!(values[v.hard[0].1 .0], 0.0, "{:?}", v.hard);
}

#[test]
fn the_kappa_encoding_admits_the_runtime_kappa() {
    // For points around a box, the runtime's κ satisfies the encoding's
    // κ rules, and a κ the rules forbid is forbidden for a reason.
    use missionc_verifier::encode::{kappa_rules, Bx};
    let b = Bx {
        name: "o".into(),
        lo: vec![1.0, 1.0],
        hi: vec![2.0, 2.0],
        outside: false,
    };
    let region = missionc_compiler::model::Region {
        name: "o".into(),
        min: b.lo.iter().copied().collect(),
        max: b.hi.iter().copied().collect(),
        labels: &[],
        span: Default::default(),
    };
    let (ds, eps) = (0.05, 0.02);
    let mut p = Problem::new("");
    let x = p.reals("x", 2);
    let k = p.real("k");
    let env = missionc_verifier::encode::kappa_envelope(ds, eps, 8);
    let rules = kappa_rules(&x, k, std::slice::from_ref(&b), ds, eps, &env);
    let mut rng = Rng(7);
    for _ in 0..20_000 {
        let pt = [0.8 + 1.4 * rng.unit(), 0.8 + 1.4 * rng.unit()];
        let d = box_distance(&region, &vec(&pt));
        if d == 0.0 {
            continue;
        }
        let kap = kappa(d, ds, eps);
        assert!(rules.eval(&[pt[0], pt[1], kap]), "{pt:?} d = {d} κ = {kap}");
        if d <= ds {
            assert!(!rules.eval(&[pt[0], pt[1], 0.5]));
        }
        if d >= ds + eps {
            assert!(!rules.eval(&[pt[0], pt[1], 0.5]));
        }
        // In the band the envelope keeps κ within 1/8 of the runtime's.
        for off in [-0.13, 0.13] {
            if (0.0..=1.0).contains(&(kap + off)) {
                assert!(!rules.eval(&[pt[0], pt[1], kap + off]), "{pt:?} d = {d}");
            }
        }
    }
}

#[test]
fn smtlib_of_a_small_mission() {
    // Recorded without a solver (every problem answered unsat); the tour's
    // drone may leave its regions here (the forbidden set is the point).
    let m = allowing_outside(mission("examples/tour.mission"));
    let rec = Recorder::<Z3>::new(None);
    // Every step posed (a translate of a proved step is not posed again).
    let every = Options {
        no_shared_proofs: true,
        ..Options::default()
    };
    let r = &verify(&m, &every, &rec)[0];
    assert!(r.checks.iter().all(|c| c.status == Status::Proved));
    let problems = rec.take();
    // One problem per corridor, certificate and κ check with something
    // forbidden within a step (and per further forbidden set).
    let corridors = r.checks.iter().filter(|c| c.kind == Kind::Corridor).count();
    assert!(problems.len() > corridors, "{}", problems.len());
    let text: Vec<String> = problems.iter().map(Problem::to_smtlib).collect();
    insta::assert_snapshot!("tour_smtlib", text.join("\n"));
}

#[test]
fn the_printed_smtlib_is_the_problem_z3_solves() {
    // Every problem of a mission with counterexamples, read back by z3's own
    // SMT-LIB parser, gets the answer the translation got.
    let m = mission("examples/unsafe_margin.mission");
    let rec = Recorder::new(Some(Z3::default()));
    verify(&m, &Options::default(), &rec);
    let problems = rec.take();
    assert!(problems.len() > 5);
    for p in problems.iter().filter(|p| p.objective.is_none()) {
        let direct = Z3::default().solve(p);
        let s = z3::Solver::new();
        s.from_string(
            p.to_smtlib()
                .replace("(get-model)\n", "")
                .replace("(check-sat)\n", ""),
        );
        let parsed = match s.check() {
            z3::SatResult::Sat => "sat",
            z3::SatResult::Unsat => "unsat",
            z3::SatResult::Unknown => "unknown",
        };
        let expected = match direct {
            Answer::Sat(_) => "sat",
            Answer::Unsat => "unsat",
            Answer::Unknown(_) => "unknown",
        };
        assert_eq!(parsed, expected, "{}", p.title);
    }
}

#[test]
fn the_forbidden_set_covers_every_time_a_plan_step_can_run() {
    // `G[0, 1] !zone` forbids the zone above `b` until time 1. The plan
    // reaches `b` after 1 (gain 0.5), but its durations are upper bounds and
    // a human can push the agent along: a real run can be in b -> c before
    // time 1, so that step keeps out of the zone too. Without the bound the
    // zone is free: `G[0, 1]` over [1, ...] forbids nothing (checked with a
    // variant whose window has closed before the start, `G[0, 0] !zone`).
    let text = |window: &str| {
        format!(
            "region a = box [0, 0] .. [1, 1];
        region b = box [1, 0] .. [2, 1];
        region c = box [2, 0] .. [3, 1];
        region z = box [1, 1] .. [2, 2] label zone;
        dynamics p {{ A = [[0, 0], [0, 0]]; B = [[1, 0], [0, 1]]; u_max = 10; gain = 0.5; }}
        agent r {{ dynamics p; start a; outside = allowed; hard: G{window} !zone; soft: F <= 10 c; }}"
        )
    };
    let target = |p: &str| {
        let i = p
            .find("; a chord of the path meets the forbidden set\n")
            .unwrap();
        p[i..].lines().nth(1).unwrap().to_string()
    };
    // The chord from x to next meets the interior of the zone.
    let zone = "(assert (and (or (< x0 2.0) (< next0 2.0)) (or (> x0 1.0) (> next0 1.0)) (or (< x1 2.0) (< next1 2.0)) (or (> x1 1.0) (> next1 1.0))))";
    // With the window closed nothing near b is forbidden: no question.
    for (window, from_b) in [("[0, 1]", Some(zone)), ("[0, 0]", None)] {
        let m = missionc_compiler::check(&text(window)).mission.unwrap();
        let rec = Recorder::<Z3>::new(None);
        let r = &verify(&m, &Options::default(), &rec)[0];
        let route: Vec<String> = r
            .plan
            .as_ref()
            .unwrap()
            .steps
            .iter()
            .map(|s| m.regions.name(s.state.region.0 as usize).to_string())
            .collect();
        assert_eq!(route, ["a", "b", "c"]);
        assert!(r.plan.as_ref().unwrap().steps[1].time > 1.0);
        let problems: Vec<String> = rec.take().iter().map(Problem::to_smtlib).collect();
        let kappa = |from: &str| {
            problems
                .iter()
                .find(|p| p.contains(&format!("kappa-safety of {from} -> ")))
                .cloned()
        };
        if window == "[0, 1]" {
            assert_eq!(target(&kappa("a").unwrap()), zone);
        }
        assert_eq!(
            kappa("b").map(|p| target(&p)).as_deref(),
            from_b,
            "{window}"
        );
    }
}

/// `unsafe_margin` with another `kappa`.
fn with_kappa(margin: f64, epsilon: f64) -> CheckedMission {
    let mut m = mission("examples/unsafe_margin.mission");
    m.agents[0].kappa.margin = margin;
    m.agents[0].kappa.epsilon = epsilon;
    m
}

#[test]
fn counterexamples_only_in_the_kappa_band_are_not_reported_as_broken() {
    // unsafe_margin: a single integrator, k = 2, dt = 0.05, walls at y ≥ 1,
    // the controller heading for y = 0.5, a human push of at most ū = 3.
    // From y = 1 − d one step advances dt·(κū − k(0.5 − d)); it reaches the
    // wall iff 0.9 d ≤ 0.05 (κū − 1), so with κ = 1 iff d ≤ d* = 1/9.
    //
    // margin 0.1, ε 0.05: the band is (0.1, 0.15) and d* lies in it. Outside
    // the band κ is 0 (d ≤ 0.1: no push) or 1 with d ≥ 0.15 > d*: safe.
    // Inside it the runtime's κ at d ≤ 1/9 is e^{-1/(d−0.1)} over the sum
    // with e^{-1/(0.15−d)}, at most e^{-90}/e^{-25.7} ≈ 1e-28: no entry
    // either. An encoding that let κ be 1 there would find a witness; the
    // envelope of the runtime's κ (tightened while its witnesses do not
    // replay) proves the step instead.
    let m = with_kappa(0.1, 0.05);
    let r = &verify(&m, &Options::default(), &Z3::default())[0];
    let kappa: Vec<&Status> = r
        .checks
        .iter()
        .filter(|c| c.kind == Kind::KappaSafety)
        .map(|c| &c.status)
        .collect();
    assert!(!kappa.is_empty());
    for s in kappa {
        assert_eq!(s, &Status::Proved);
    }
    // margin 0.05, ε 0.05: the band is (0.05, 0.1) and d* = 1/9 > 0.1: from
    // d ∈ [0.1, 1/9] κ is exactly 1 and the push breaks the step. The
    // counterexample is real and replays.
    let m = with_kappa(0.05, 0.05);
    let r = &verify(&m, &Options::default(), &Z3::default())[0];
    let ws = witnesses(r);
    assert!(!ws.is_empty());
    for (_, w) in ws {
        assert_eq!(w.replay, Replay::Confirmed, "{w:?}");
        let d = 1.0 - w.x[1];
        assert!((0.1 - 1e-9..=1.0 / 9.0 + 1e-9).contains(&d), "d = {d}");
    }
}

#[test]
fn replaying_a_step_uses_the_runtime_kappa() {
    // A single integrator by hand: x⁺ = x + dt (k (c − x) + κ u_h), k = 1,
    // dt = 0.1, c = (0.5, 0.5), the forbidden box x₁ ≥ 1, d_s = 0.1, ε = 0.05.
    let id = DMatrix::<f64>::identity(2, 2);
    let lp = missionc_verifier::encode::Loop::new(
        DMatrix::zeros(2, 2),
        id.clone(),
        -&id,
        id.clone(),
        10.0,
        0.1,
        missionc_verifier::encode::PATH_PIECES,
    );
    let bx = |name: &str, lo: [f64; 2], hi: [f64; 2]| missionc_verifier::encode::Bx {
        name: name.into(),
        lo: lo.to_vec(),
        hi: hi.to_vec(),
        outside: false,
    };
    let s = missionc_verifier::encode::Step {
        lp,
        from: bx("a", [0.0, 0.0], [1.0, 1.0]),
        to: bx("b", [0.0, 1.0], [1.0, 2.0]),
        goal: vec![0.5, 0.5],
        source: vec![0.5, 0.5],
        forbidden: vec![bx("o", [1.0, 0.0], [2.0, 1.0])],
        margin: 0.1,
        epsilon: 0.05,
        human: 3.0,
        envelope: Vec::new(),
        shield: false,
    };
    let mut w = StepWitness {
        x: vec![0.88, 0.5],
        u_h: vec![3.0, 0.0],
        kappa: 0.97,
        next: vec![1.133, 0.5],
        enters: "o".into(),
        at: 0.1,
        point: vec![1.133, 0.5],
        before_hub: false,
        reachable: None,
        bmc_steps: 0,
        bmc_pieces: 0,
        run: Vec::new(),
        nominal_only: false,
        critical_distance: None,
        safe_margin: None,
        kappa_exact: false,
        replay: Replay::Pending,
        runtime: None,
    };
    // d_t = 0.12, in the band: the runtime's κ is e^{-50}/(e^{-50} +
    // e^{-33.3}) ≈ 6e-8, so x₁⁺ = 0.88 − 0.038 + 0.3 κ ≈ 0.842: spurious.
    assert!(matches!(replay_step(&s, &w), Replay::Spurious(_)));
    // d_t = 0.16 ≥ d_s + ε: κ = 1 and x₁⁺ = 0.84 + 0.1 (−0.34 + 3) = 1.106.
    w.x = vec![0.84, 0.5];
    w.kappa = 1.0;
    assert_eq!(replay_step(&s, &w), Replay::Confirmed);
}

#[test]
fn a_corner_shared_by_two_forbidden_boxes_names_the_one_it_is_inside() {
    let bx = |name: &str, lo: [f64; 2], hi: [f64; 2]| missionc_verifier::encode::Bx {
        name: name.into(),
        lo: lo.to_vec(),
        hi: hi.to_vec(),
        outside: false,
    };
    // wall1 = [0,1]×[1,2], wall2 = [1,2]×[1,2]: the point is 1e-9 inside
    // wall2 and 1e-9 outside wall1, both within the naming tolerance.
    let walls = [
        bx("wall1", [0.0, 1.0], [1.0, 2.0]),
        bx("wall2", [1.0, 1.0], [2.0, 2.0]),
    ];
    let x = [1.000000001, 1.000000001];
    for boxes in [walls.to_vec(), walls.iter().rev().cloned().collect()] {
        let b = missionc_verifier::encode::Bx::deepest(&boxes, &x, 1e-9);
        assert_eq!(b.map(|b| b.name.as_str()), Some("wall2"));
    }
    assert!(missionc_verifier::encode::Bx::deepest(&walls, &[0.5, 0.5], 1e-9).is_none());
}

#[test]
fn a_path_that_crosses_a_wall_between_samples_is_a_counterexample() {
    // See the fixture: with no human input the path is inside `wall` for
    // t ∈ (1/48, 1/12) of the first sample, though no sample is.
    let m = mission("tests/fixtures/gap.mission");
    let r = &verify(&m, &Options::default(), &Z3::default())[0];
    let kappa = r
        .checks
        .iter()
        .find(|c| c.kind == Kind::KappaSafety)
        .unwrap();
    let Status::Step(w) = &kappa.status else {
        panic!("{kappa:?}")
    };
    assert_eq!(w.enters, "wall");
    assert!(w.nominal_only, "{w:?}");
    assert_eq!(w.replay, Replay::Confirmed);
    assert_eq!(w.reachable, Some(true), "{w:?}");
    // The run is the first sample from the centre of dock.
    let (x0, y0) = (0.5, 0.5);
    assert!(
        (w.x[0] - x0).abs() < 1e-9 && (w.x[1] - y0).abs() < 1e-9,
        "{w:?}"
    );
    let t = w.at;
    assert!(t > 0.0 && t < 0.1, "entry at {t}");
    // The closed form of the segment at that time, with the (small) human
    // input of the run: x(t) = x0 + t (10 (c − x0) + κ u_h).
    let (px, py) = (
        x0 + t * (6.0 + w.kappa * w.u_h[0]),
        y0 + t * (24.0 + w.kappa * w.u_h[1]),
    );
    assert!((w.point[0] - px).abs() < 1e-9 && (w.point[1] - py).abs() < 1e-9);
    assert!(px < 1.0 && py > 1.0);
    // The sample itself is not in the wall (it is near the centre of slot).
    assert!(w.next[0] >= 1.0, "{w:?}");
    // The corridor of dock -> slot leaves both regions between samples.
    let corridor = r.checks.iter().find(|c| c.kind == Kind::Corridor).unwrap();
    let Status::Leaves { t, x, region, .. } = &corridor.status else {
        panic!("{corridor:?}")
    };
    assert!(*t > 1.0 / 48.0 && *t < 1.0 / 12.0, "{t}");
    assert_eq!(region.as_deref(), Some("wall"), "{x:?}");
}

#[test]
fn the_path_enclosure_of_a_loop_with_drift_holds_every_state_of_the_path() {
    // For A ≠ 0 the verifier encloses the path of each piece in the box of
    // its ends grown by `growth · ‖ẋ(τ_j)‖∞`; check that bound against the
    // path sampled a thousand times per piece (independent exponentials).
    let a = DMatrix::from_row_slice(2, 2, &[1.0, 1.0, 0.0, 2.0]);
    let b = DMatrix::<f64>::identity(2, 2);
    let kx = DMatrix::zeros(2, 2);
    let lp =
        missionc_verifier::encode::Loop::new(a.clone(), b.clone(), kx.clone(), kx, 50.0, 0.2, 4);
    let mut seed = 7u64;
    let mut next = || {
        seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((seed >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
    };
    let h = lp.dt / lp.pieces() as f64;
    for _ in 0..50 {
        let x = [3.0 * next(), 3.0 * next()];
        let u = [20.0 * next(), 20.0 * next()];
        let path = lp.path_f64(&x, &[0.0, 0.0], &u);
        let mut from = x.to_vec();
        for (tau, p) in &path {
            let grow = lp.growth * lp.speed_f64(&from, &u);
            for k in 1..1000 {
                let s = k as f64 / 1000.0;
                let e = (a.clone() * (tau - h + s * h)).exp();
                // x(t) = e^{At} x + A⁻¹ (e^{At} − I) B u (A is invertible).
                let ainv = a.clone().try_inverse().unwrap();
                let xt = &e * DVector::from_row_slice(&x)
                    + &ainv * (&e - DMatrix::identity(2, 2)) * &b * DVector::from_row_slice(&u);
                for i in 0..2 {
                    let chord = from[i] + s * (p[i] - from[i]);
                    assert!(
                        (xt[i] - chord).abs() <= grow + 1e-9,
                        "τ = {}: {} strays {} from its chord (bound {grow})",
                        tau - h + s * h,
                        xt[i],
                        (xt[i] - chord).abs()
                    );
                }
            }
            from = p.clone();
        }
    }
}

/// A wall case whose threshold lies in the band `d_s < d_t < d_s + ε`:
/// `dock` = [0,1]², `bay` = [0,1]×[1,2] above it, and the red `wall` =
/// [1,2]×[0,2] to their right. `A = 0`, `B = I`, gain 2, dt = 0.05, the
/// nominal target is bay's centre (0.5, 1.5). From `x₁ = 1 − d` (so `d_t =
/// d`) a push `ū` to the right gives `x₁⁺ = 1 − d + 0.05 (2 (d − 0.5) + κ(d)
/// ū)`, which reaches the wall iff `κ(d) ū ≥ 18 d + 1`. The path is a
/// segment along which `x₁` is monotone, so the samples decide.
fn band_mission(human: f64) -> CheckedMission {
    let text = format!(
        "mission band;
region dock = box [0, 0] .. [1, 1];
region bay = box [0, 1] .. [1, 2];
region wall = box [1, 0] .. [2, 2];
label red = wall;
label green = bay;
dynamics cart {{ A = [[0, 0], [0, 0]]; B = [[1, 0], [0, 1]]; u_max = 10.0; gain = 2.0; }}
agent rover {{
  dynamics cart; start dock; outside = allowed;
  hard: G !red; soft: F <= 4 green;
  kappa {{ margin = 0.1; epsilon = 0.05; }}
  human {{ u_max = {human}; }}
}}
simulation {{ dt = 0.05; horizon = 4.0; }}
"
    );
    let c = missionc_compiler::check(&text);
    c.mission.unwrap_or_else(|| panic!("{:?}", c.diagnostics))
}

#[test]
fn a_threshold_inside_the_band_is_decided_with_the_runtime_kappa() {
    // The exact threshold ū* = min over d > d_s of (18 d + 1) / κ(d), with
    // eq. 6 written out here (ρ(s) = e^{−1/s}) and a fine grid in d.
    let rho = |s: f64| if s > 0.0 { (-1.0 / s).exp() } else { 0.0 };
    let kap = |d: f64| {
        let (a, b) = (rho(d - 0.1), rho(0.15 - d));
        a / (a + b)
    };
    let star = (1..=200_000)
        .map(|i| 0.1 + 0.1 * i as f64 / 200_000.0)
        .map(|d| (18.0 * d + 1.0) / kap(d))
        .fold(f64::INFINITY, f64::min);
    // Above the κ = 1 value at d_s (2.8), where an encoding that lets κ be
    // anything in the band would break, and below 18 (d_s + ε) + 1 = 3.7.
    assert!(star > 2.9 && star < 3.7, "{star}");
    let status = |human: f64| {
        let m = band_mission(human);
        let r = verify(&m, &Options::default(), &Z3::default());
        r[0].checks
            .iter()
            .find(|c| c.kind == Kind::KappaSafety)
            .unwrap()
            .status
            .clone()
    };
    assert_eq!(status(0.98 * star), Status::Proved);
    match status(1.02 * star) {
        Status::Step(w) => {
            assert_eq!(w.replay, Replay::Confirmed, "{w:?}");
            assert_eq!(w.enters, "wall");
            // The runtime's κ at the witness breaks the step.
            let d = 1.0 - w.x[0];
            assert!(kap(d) * w.u_h[0] >= 18.0 * d + 1.0 - 1e-6, "{w:?}");
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn the_kappa_envelope_bounds_the_runtime_kappa() {
    // Monotone: between two thresholds κ lies between their values, and the
    // thresholds are 1/8 apart in κ.
    for (ds, eps) in [(0.1, 0.05), (0.01, 0.01), (0.3, 0.2)] {
        let env = missionc_verifier::encode::kappa_envelope(ds, eps, 8);
        assert!(!env.is_empty());
        let mut pts = vec![(ds, 0.0)];
        pts.extend(env.iter().copied());
        pts.push((ds + eps, 1.0));
        for w in pts.windows(2) {
            let ((z0, k0), (z1, k1)) = (w[0], w[1]);
            assert!(z0 < z1 && k0 <= k1, "{pts:?}");
            for i in 0..=100 {
                let d = z0 + (z1 - z0) * i as f64 / 100.0;
                let k = kappa(d, ds, eps);
                assert!(
                    k >= k0 - 1e-12 && k <= k1 + 1e-12,
                    "κ({d}) = {k} not in [{k0}, {k1}]"
                );
            }
        }
        for (i, (_, k)) in env.iter().enumerate() {
            assert!((k - (i + 1) as f64 / 8.0).abs() < 1e-6, "{env:?}");
        }
    }
}

#[test]
fn with_the_shield_only_the_path_between_samples_can_enter() {
    // unsafe_margin breaks with κ alone; with the shield every sample stays
    // out, and the straight paths of A = 0 between samples cannot cut the
    // wall's corner more than a sample does... except where they do:
    // whatever the verdict, a counterexample must replay.
    let m = mission("examples/unsafe_margin.mission");
    let opts = Options {
        with_shield: true,
        ..Options::default()
    };
    for c in &verify(&m, &opts, &Z3::default())[0].checks {
        if let Status::Step(w) = &c.status {
            assert_eq!(w.replay, Replay::Confirmed, "{w:?}");
            assert!(
                w.at < 0.05,
                "with the shield an entry is between samples: {w:?}"
            );
        }
    }
    // The gap mission's nominal path crosses the wall between samples; the
    // shield cannot stop that.
    let m = mission("tests/fixtures/gap.mission");
    let r = &verify(&m, &opts, &Z3::default())[0];
    let c = r
        .checks
        .iter()
        .find(|c| c.kind == Kind::KappaSafety)
        .unwrap();
    let Status::Step(w) = &c.status else {
        panic!("{c:?}")
    };
    assert_eq!(w.enters, "wall");
    assert_eq!(w.replay, Replay::Confirmed);
    assert!(w.at > 1.0 / 48.0 && w.at < 1.0 / 12.0, "{w:?}");
}

#[test]
fn a_larger_bmc_bound_never_gives_a_weaker_answer() {
    // unsafe_margin's counterexamples are reachable within the default
    // bound; asking for the documented maximum must keep them (the z3
    // checks alone: a run the search finds spares the long unrollings).
    let m = mission("examples/unsafe_margin.mission");
    let z3_only = Options {
        no_search: true,
        ..Options::default()
    };
    let default = verify(&m, &z3_only, &Z3::default());
    let opts = Options {
        bmc_steps: Some(missionc_verifier::MAX_BMC_STEPS),
        ..z3_only.clone()
    };
    let larger = verify(&m, &opts, &Z3::default());
    let broken = |r: &[AgentReport]| {
        r[0].checks
            .iter()
            .filter(|c| matches!(&c.status, Status::Step(w) if w.reachable == Some(true)))
            .count()
    };
    // Each z3 problem has a time limit: on a loaded machine one of the
    // default run's may answer `unknown` (seen once in CI: 1 against the
    // larger bound's 2). A larger bound must find at least as many.
    assert!(broken(&default) > 0);
    assert!(
        broken(&larger) >= broken(&default),
        "{} with the larger bound, {} with the default",
        broken(&larger),
        broken(&default)
    );
}

/// An `n`×`n` grid of unit cells (A = 0) with a red wall and one red cell
/// in the open, so that steps near red are not all translates of one
/// another, and a margin too small near the lone cell.
fn grid_mission(n: usize, margin: f64) -> CheckedMission {
    let cell = |i: usize, j: usize| format!("g_{}_{}", i + 1, j + 1);
    let mut red: Vec<String> = (0..n - 2).map(|j| cell(n / 2, j)).collect();
    red.push(cell(1, n - 2));
    let text = format!(
        "adjacency auto;\ngrid g = box [0, 0] .. [{n}, {n}] divide [{n}, {n}];\nlabel red = {};\nlabel t1 = {};\n\
         dynamics p {{ A = [[0, 0], [0, 0]]; B = [[1, 0], [0, 1]]; u_max = 10; gain = 5; }}\n\
         agent a {{ dynamics p; start {}; hard: G !red; soft: F t1; kappa {{ margin = {margin}; epsilon = 0.05; }} human {{ u_max = 8; }} }}\n\
         simulation {{ dt = 0.05; horizon = 100; }}\n",
        red.join(", "),
        cell(n - 1, n - 1),
        cell(0, 0)
    );
    let c = missionc_compiler::check(&text);
    c.mission.unwrap_or_else(|| panic!("{:?}", c.diagnostics))
}

#[test]
fn shared_proofs_of_translated_steps_give_the_verdicts_of_solving_each_step() {
    // The reference: every step solved on its own. Sharing may only save
    // solver calls: a check is proved with it exactly when it is proved
    // alone (what follows a broken step, bounded model checking under z3's
    // time limit, may end as a counterexample in one run and unknown in
    // another, with or without sharing).
    let m = grid_mission(6, 0.02);
    // Short unrollings: reachability is not what is compared.
    let base = Options {
        no_search: true,
        bmc_steps: Some(2),
        ..Options::default()
    };
    let alone = verify(
        &m,
        &Options {
            no_shared_proofs: true,
            ..base.clone()
        },
        &Z3::default(),
    );
    let shared = verify(&m, &base, &Z3::default());
    let verdicts = |r: &[AgentReport]| {
        r[0].checks
            .iter()
            .map(|c| (c.kind, c.transition, c.status == Status::Proved))
            .collect::<Vec<_>>()
    };
    assert_eq!(verdicts(&alone), verdicts(&shared));
    assert_eq!(alone[0].shared_proofs, 0);
    assert!(shared[0].shared_proofs > 0);
    // Steps next to red and the edge break with so small a margin and so
    // strong a human: sharing hides none of them, and proves others.
    let v = verdicts(&shared);
    assert!(v.iter().any(|(k, _, p)| *k == Kind::KappaSafety && !*p));
    assert!(v.iter().any(|(k, _, p)| *k == Kind::KappaSafety && *p));
}

/// A lane of narrow cells between a wide dock and a wide goal: a human
/// (u_max 2 against gain 5) can stall the agent in a narrow cell (it holds
/// it 0.4 from the next centre, outside the next cell) but cannot push it
/// out of the workspace (the controller pulls back harder at every edge).
fn lane_mission(deadline_kappa: &str, hard: &str) -> CheckedMission {
    let text = format!(
        "region dock = box [0, 0] .. [3, 3];\nregion c1 = box [3, 0] .. [3.5, 3];\n\
         region c2 = box [3.5, 0] .. [4, 3];\nregion c3 = box [4, 0] .. [4.5, 3];\n\
         region goal = box [4.5, 0] .. [7.5, 3];\nlabel g = goal;\nlabel d = dock;\nadjacency auto;\n\
         dynamics p {{ A = [[0, 0], [0, 0]]; B = [[1, 0], [0, 1]]; u_max = 100; gain = 5; }}\n\
         agent ag {{ dynamics p; start c1; hard: {hard}; \
         kappa {{ margin = 0.05; epsilon = 0.05; {deadline_kappa} }} human {{ u_max = 2; }} }}\n\
         simulation {{ dt = 0.01; horizon = 10; }}\n"
    );
    let c = missionc_compiler::check(&text);
    c.mission.unwrap_or_else(|| panic!("{:?}", c.diagnostics))
}

/// Random humans: piecewise-constant inputs at full authority or less,
/// switching at random times, and holds (cancel the controller) from a
/// random time on.
struct RandomHuman {
    rng: u64,
    next_switch: f64,
    hold_from: f64,
    u: [f64; 2],
}

impl RandomHuman {
    fn new(seed: u64) -> RandomHuman {
        let mut h = RandomHuman {
            rng: seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1,
            next_switch: 0.0,
            hold_from: f64::INFINITY,
            u: [0.0; 2],
        };
        if h.uniform() < 0.5 {
            h.hold_from = 3.0 * h.uniform();
        }
        h
    }
    fn uniform(&mut self) -> f64 {
        self.rng ^= self.rng << 13;
        self.rng ^= self.rng >> 7;
        self.rng ^= self.rng << 17;
        (self.rng >> 11) as f64 / (1u64 << 53) as f64
    }
}

impl missionc_runtime::sim::Adversary for RandomHuman {
    fn input(&mut self, v: &missionc_runtime::sim::View<'_>) -> Vec<f64> {
        if v.t >= self.hold_from {
            return v.u_r.iter().map(|u| -u).collect();
        }
        if v.t >= self.next_switch {
            self.next_switch = v.t + 0.05 + 0.5 * self.uniform();
            let corner = self.uniform() < 0.5;
            for k in 0..2 {
                let r = self.uniform();
                self.u[k] = if corner {
                    if r < 0.5 {
                        -2.0
                    } else {
                        2.0
                    }
                } else {
                    4.0 * r - 2.0
                };
            }
        }
        self.u.to_vec()
    }
}

#[test]
fn the_deadline_aware_kappa_is_proved_where_eq_6_has_a_hold_that_misses_the_deadline() {
    let opts = Options::default();
    let eq6 = verify(&lane_mission("", "F[0, 3] g"), &opts, &Z3::default());
    let deadline = |r: &AgentReport| {
        r.checks
            .iter()
            .find(|c| c.kind == Kind::HardDeadlines)
            .map(|c| c.status.clone())
    };
    assert!(
        matches!(deadline(&eq6[0]), Some(Status::Run(_))),
        "eq. 6: {:?}",
        deadline(&eq6[0])
    );
    let m = lane_mission("deadline = 0.5;", "F[0, 3] g");
    let gated = verify(&m, &opts, &Z3::default());
    let open: Vec<_> = gated[0]
        .checks
        .iter()
        .filter(|c| c.status != Status::Proved)
        .map(|c| (c.kind, c.transition, c.status.clone()))
        .collect();
    assert!(open.is_empty(), "not proved: {open:?}");
    assert_eq!(deadline(&gated[0]), Some(Status::Proved));
    // The claim against the runtime: κ alone, random humans, none misses
    // the deadline or breaks the hard part (the automaton accepts by 3).
    let mut run = m.clone();
    run.simulation.shield = false;
    let models = missionc_runtime::sim::Models::new(&run);
    // When the human loses its say in `c1`, by hand from docs/timing.md
    // (A = 0, ρ = 1 − k Δt = 0.95, HUB = 0.1): `c_i -> c_{i+1}` from
    // anywhere is n₁ + n₂ samples with 0.95^n₁ < 0.1 and 0.95^n₂ · 2.1 < 1
    // (the hub's scaled distance to the next centre, (0.5 + 0.025) / 0.25),
    // longer than heading there at once (0.95^n · 3 < 1); `c3 -> goal`
    // likewise with 2.1 replaced by (1.75 + 0.025) / 1.5.
    let rho: f64 = 0.95;
    let fewest = |r: f64, goal: f64| (0..).find(|&n| rho.powi(n) * r < goal).unwrap() as f64;
    let lane = (fewest(1.0, 0.1) + fewest(2.1, 1.0)) * 0.01;
    let last = (fewest(1.0, 0.1) + fewest(1.775 / 1.5, 1.0)) * 0.01;
    let closes = 3.0 - (2.0 * lane + last) - 0.01;
    assert!((closes - 1.30).abs() < 1e-9, "{closes}");
    let (mut latest, mut past): (f64, usize) = (0.0, 0);
    for seed in 0..200 {
        let mut h = RandomHuman::new(seed);
        let t = missionc_runtime::sim::simulate_against(&run, &models, 0, &mut h).unwrap();
        let tr = &t.agents[0];
        assert!(tr.broken.is_none(), "seed {seed}: {:?}", tr.broken);
        let c1 = RegionId(1);
        for s in tr.samples.iter().filter(|s| s.region == Some(c1)) {
            past += usize::from(s.t >= closes - 0.5);
            assert!(
                s.t < closes - 1e-9 || s.kappa == 0.0,
                "seed {seed}: kappa {} at t = {} in c1 (the say ends at {closes})",
                s.kappa,
                s.t
            );
        }
        let done = tr.done_at.unwrap_or(f64::INFINITY);
        assert!(done <= 3.0 + 1e-9, "seed {seed}: done at {done}");
        latest = latest.max(done);
    }
    // The humans used the slack: some held the agent in `c1` until their
    // say ended and it still finished in time.
    assert!(latest > closes, "the latest finish is {latest}");
    // Held in c1 into the ramp (the last R = 0.5 s of the say), long after
    // the plan leaves it (0.14).
    assert!(
        past > 0,
        "no run was held in c1 into the ramp before {closes}"
    );
}

#[test]
fn outside_the_deadline_aware_kappas_premises_the_deadline_stays_unknown() {
    let deadline = |m: &CheckedMission, opts: &Options| {
        let r = verify(m, opts, &Z3::default());
        r[0].checks
            .iter()
            .find(|c| c.kind == Kind::HardDeadlines)
            .map(|c| c.status.clone())
    };
    let no_search = Options {
        no_search: true,
        bmc_steps: Some(2),
        ..Options::default()
    };
    let gated = lane_mission("deadline = 0.5;", "F[0, 3] g");
    // With the shield, a timed window, or another sample period: unknown,
    // with the premise that fails.
    let cases = [
        (
            gated.clone(),
            Options {
                with_shield: true,
                ..no_search.clone()
            },
            "kappa alone",
        ),
        (
            lane_mission("deadline = 0.5;", "F[0, 3] g && G[0.5, 1] !d"),
            no_search.clone(),
            "deadlines from 0",
        ),
        (
            gated.clone(),
            Options {
                dt: Some(0.005),
                ..no_search.clone()
            },
            "sample period",
        ),
    ];
    for (m, opts, needs) in cases {
        match deadline(&m, &opts) {
            Some(Status::Unknown(why, _)) => assert!(why.contains(needs), "{needs}: {why}"),
            other => panic!("{needs}: {other:?}"),
        }
    }
}

#[test]
fn the_exact_segment_of_a_sample_is_the_segment_clipped_against_the_open_box() {
    // For A = 0 the path of a sample is the segment from x to x⁺. With x
    // and w fixed, the Segment problem is sat exactly when that segment
    // meets the open forbidden box; the reference is Liang–Barsky clipping
    // in floating point (cases within 1e-9 of touching are skipped).
    use missionc_verifier::encode::{kappa_step, Bx, Loop, Step, Target};
    use missionc_verifier::smt::{Formula, Term};
    let (dt, gain) = (0.1, 10.0);
    let kx = DMatrix::identity(2, 2) * -gain;
    let kc = DMatrix::identity(2, 2) * gain;
    let lp = Loop::new(
        DMatrix::zeros(2, 2),
        DMatrix::identity(2, 2),
        kx,
        kc,
        100.0,
        dt,
        1,
    );
    let bx = |name: &str, lo: [f64; 2], hi: [f64; 2]| Bx {
        name: name.into(),
        lo: lo.to_vec(),
        hi: hi.to_vec(),
        outside: false,
    };
    let red = bx("red", [1.2, 0.3], [1.5, 0.55]);
    let s = Step {
        lp: lp.clone(),
        from: bx("a", [0.0, 0.0], [1.0, 1.0]),
        to: bx("b", [1.0, 0.0], [2.0, 1.0]),
        goal: vec![1.5, 0.5],
        source: vec![0.5, 0.5],
        forbidden: vec![red.clone()],
        margin: 0.0,
        epsilon: 1e-9,
        human: 30.0,
        envelope: Vec::new(),
        shield: false,
    };
    let mut seed = 0x1234_5678_9ABC_DEF1u64;
    let mut uniform = |lo: f64, hi: f64| {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        lo + (hi - lo) * ((seed >> 11) as f64 / (1u64 << 53) as f64)
    };
    let (mut hits, mut misses) = (0, 0);
    while hits + misses < 160 {
        let x = [uniform(0.0, 2.0), uniform(0.0, 1.0)];
        let clear = (0..2)
            .map(|i| (red.lo[i] - x[i]).max(x[i] - red.hi[i]))
            .fold(f64::NEG_INFINITY, f64::max);
        if clear < 1e-6 {
            continue;
        }
        let w = [uniform(-25.0, 25.0), uniform(-25.0, 25.0)];
        let next = lp.step_f64(&x, &s.goal, &w);
        // Liang–Barsky: the λ ∈ [0, 1] strictly inside every slab.
        let (mut lo, mut hi) = (0.0f64, 1.0f64);
        let mut empty = false;
        for i in 0..2 {
            let d = next[i] - x[i];
            if d == 0.0 {
                empty |= !(x[i] > red.lo[i] && x[i] < red.hi[i]);
            } else {
                let (a, b) = ((red.lo[i] - x[i]) / d, (red.hi[i] - x[i]) / d);
                lo = lo.max(a.min(b));
                hi = hi.min(a.max(b));
            }
        }
        if !empty && (hi - lo).abs() < 1e-9 {
            continue;
        }
        let meets = !empty && lo < hi;
        let fixed = |target| {
            let (mut p, v, _) = kappa_step(&s, "segment", target, false);
            p.assert(
                "fixed",
                Formula::and(
                    v.x.iter()
                        .zip(&x)
                        .chain(v.w.iter().zip(&w))
                        .map(|(&var, &val)| Term::var(var).eq(Term::num(val)))
                        .chain([Formula::Bool(v.before_hub).not()]),
                ),
            );
            matches!(Z3::default().solve(&p), Answer::Sat(_))
        };
        let segment = fixed(Target::Segment);
        assert_eq!(segment, meets, "x {x:?} w {w:?} next {next:?}");
        if segment {
            assert!(fixed(Target::Any), "the enclosure holds the segment");
            hits += 1;
        } else {
            misses += 1;
        }
    }
    assert!(hits > 20 && misses > 20, "{hits} hits, {misses} misses");
}

/// The nominal path from `s` heads for the centre (0, 2) of `g`; it crosses
/// the line `y = 1` at `x = x₀ / (2 − y₀)`, inside the wall's interior
/// exactly when `x₀ + y₀ > 2`. With `s` reaching `x = s_hi` the corner
/// (1.5, 0.5) lies on that line: its path touches the wall's corner
/// (1, 1) and nothing enters. The human has no say (κ = 0 within the
/// margin), so the step is the nominal loop alone.
fn graze_mission(s_hi: f64) -> CheckedMission {
    let text = format!(
        "region s = box [1, -1] .. [{s_hi}, 0.5];\nregion wall = box [1, 1] .. [2, 2];\n\
         region g = box [-1, 1.5] .. [1, 2.5];\nadjacency explicit;\ntransition s -> g : 1.0;\n\
         label red = wall;\nlabel green = g;\n\
         dynamics cart {{ A = [[0, 0], [0, 0]]; B = [[1, 0], [0, 1]]; u_max = 100; gain = 4; }}\n\
         agent rover {{ dynamics cart; start s; hard: G !red; soft: F green; outside = allowed; \
         kappa {{ margin = 3; epsilon = 0.05; }} human {{ u_max = 0.01; }} }}\n\
         simulation {{ dt = 0.1; horizon = 4; }}\n"
    );
    let c = missionc_compiler::check(&text);
    c.mission.unwrap_or_else(|| panic!("{:?}", c.diagnostics))
}

#[test]
fn a_path_that_touches_a_corner_between_samples_is_proved_exactly_and_one_past_it_is_not() {
    let kappa = |m: &CheckedMission| {
        let opts = Options {
            no_search: true,
            ..Options::default()
        };
        verify(m, &opts, &Z3::default())[0]
            .checks
            .iter()
            .find(|c| c.kind == Kind::KappaSafety)
            .map(|c| c.status.clone())
            .unwrap()
    };
    // The reference, by hand (closed form above) and by dense sampling of
    // the segments from a grid of `s`: no point inside the open wall.
    let enters = |x0: f64, y0: f64| {
        let (cx, cy) = (0.0, 2.0);
        let next = (x0 + 0.4 * (cx - x0), y0 + 0.4 * (cy - y0));
        (0..=4000).any(|i| {
            let l = f64::from(i) / 4000.0;
            let (x, y) = (x0 + l * (next.0 - x0), y0 + l * (next.1 - y0));
            x > 1.0 + 1e-12 && x < 2.0 && y > 1.0 + 1e-12 && y < 2.0
        })
    };
    let grid = |hi: f64| {
        (0..=20).flat_map(move |i| {
            (0..=20).map(move |j| {
                (
                    1.0 + (hi - 1.0) * f64::from(i) / 20.0,
                    -1.0 + 1.5 * f64::from(j) / 20.0,
                )
            })
        })
    };
    assert!(grid(1.5).all(|(x, y)| !enters(x, y)));
    assert!(grid(1.6).any(|(x, y)| enters(x, y)));
    assert_eq!(kappa(&graze_mission(1.5)), Status::Proved);
    // Past the line the step breaks (not reachable from the start: a
    // counterexample to induction, with its witness).
    match kappa(&graze_mission(1.6)) {
        Status::Step(w) => assert_eq!(w.enters, "wall"),
        Status::Unknown(_, Some(w)) => {
            assert_eq!(w.enters, "wall");
            assert!(w.x[0] + w.x[1] > 2.0, "{w:?}");
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn a_nested_soft_part_is_proved_and_what_is_not_covered_is_said() {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../examples/deadline.mission"
    ))
    .unwrap()
    .replace(
        "hard: F[0, 3] goal;",
        "hard: F[0, 3] goal;\n  soft: F[0, 2] (c3 && F[0, 1] goal);",
    );
    let m = missionc_compiler::check(&text).mission.unwrap();
    assert_eq!(m.agents[0].soft.nested.len(), 1);
    let r = verify(&m, &Options::default(), &Z3::default());
    assert!(
        r[0].checks.iter().all(|c| c.status == Status::Proved),
        "{:?}",
        r[0].checks
    );
    assert_eq!(r[0].not_covered.len(), 1, "{:?}", r[0].not_covered);
    assert!(r[0].not_covered[0].contains("nested soft"));
}

#[test]
fn a_nested_hard_part_is_never_proved_and_a_human_who_stalls_breaks_it() {
    let m = mission("examples/delivery.mission");
    let r = verify(&m, &Options::default(), &Z3::default());
    let kinds = |k: Kind| r[0].checks.iter().filter(move |c| c.kind == k);
    assert!(kinds(Kind::NestedHard).all(|c| c.status.as_str() == "unknown"));
    assert_eq!(kinds(Kind::NestedHard).count(), 1);
    // Held back, the courier misses the ordered task's deadline: a run of
    // the runtime's own loop, replayed.
    assert!(
        r[0].checks
            .iter()
            .any(|c| matches!(&c.status, Status::Run(_))),
        "{:?}",
        r[0].checks
    );
    // The plan itself meets it (the certificate reads §12.2).
    assert!(kinds(Kind::PlanCertificate).all(|c| c.status == Status::Proved));
}

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic, missing_docs)]
//! The induction beyond the plan's corridor: a human can push the agent
//! off its plan into a region the plan never visits, the runtime re-plans
//! from there, and the transitions out of it must be safe too.
//!
//! The mission (single integrator, `A = 0`, `B = I`, gain 1, controller
//! `u_max = 10`, human `u_max = 20`, `dt = 0.01`):
//!
//! ```text
//!   y 1.5–2.5  z   red
//!   y 1.0–1.5  p   (plain; the plan never goes there)
//!   y 0.0–1.0  s   start        g   goal (x 1–2)
//! ```
//!
//! One sample carries the state at most `dt (u_max + u_h) = 0.3` (the step
//! reach), so from `s ∪ g` (y ≤ 1) nothing red is within reach (`z` is 0.5
//! away) and the plan's only leg `s -> g` is safe whatever κ does. But the
//! human can push the agent across `y = 1` into `p` (0 away), and from `p`
//! every re-planned transition runs next to `z`. With a margin of 0.001 and
//! ε = 0.001, κ is 1 at `d_t ≥ 0.002`, where one push of `dt · 20 = 0.2`
//! upward (less the controller's pull of at most `dt · 10 = 0.1` towards
//! the centre of `s`) crosses into `z`: a counterexample off the plan that
//! the old induction over the plan's legs alone called proved. With a
//! margin of 0.3 the push from `d_t ≥ 0.3 + ε` is at most 0.2 (κ < 1 in the
//! band, 0 inside the margin, where the controller pulls away), so every
//! transition is proved. The human outpushes the controller anywhere, so
//! the agent may leave the workspace here (`outside = allowed`): the test
//! is about red.

use missionc_compiler::model::CheckedMission;
use missionc_compiler::wts::{center, Controller};
use missionc_runtime::dynamics::inside;
use missionc_runtime::mixed::{box_distance, kappa};
use missionc_verifier::solver::Z3;
use missionc_verifier::{verify, Kind, Options, Replay, Status};
use nalgebra::DVector;

const MISSION: &str = r#"
mission pushed;
region s = box [0, 0] .. [1, 1];
region g = box [1, 0] .. [2, 1];
region p = box [0, 1] .. [1, 1.5];
region z = box [0, 1.5] .. [1, 2.5];
label red = z;
label goal = g;
dynamics cart {
  A = [[0, 0], [0, 0]];
  B = [[1, 0], [0, 1]];
  u_max = 10.0;
  gain = 1.0;
}
agent rover {
  dynamics cart;
  start s;
  hard: G !red;
  soft: F <= 4 goal;
  kappa { margin = MARGIN; epsilon = 0.001; }
  human { u_max = 20.0; }
  outside = allowed;
}
simulation { dt = 0.01; horizon = 4.0; }
"#;

fn mission(margin: &str) -> CheckedMission {
    let c = missionc_compiler::check(&MISSION.replace("MARGIN", margin));
    c.mission.unwrap_or_else(|| panic!("{:?}", c.diagnostics))
}

fn name(m: &CheckedMission, r: missionc_compiler::model::RegionId) -> String {
    m.regions.name(r.0 as usize).to_string()
}

#[test]
fn a_transition_a_human_pushes_the_agent_onto_is_checked_and_breaks() {
    let m = mission("0.001");
    let r = &verify(&m, &Options::default(), &Z3::default())[0];
    let plan: Vec<String> = r
        .plan
        .as_ref()
        .unwrap()
        .steps
        .iter()
        .map(|s| name(&m, s.state.region))
        .collect();
    assert_eq!(plan, ["s", "g"]);
    // The plan's leg is proved: nothing red is within a step of s ∪ g.
    let leg = r
        .checks
        .iter()
        .find(|c| c.plan_step == Some(0) && c.kind == Kind::KappaSafety)
        .unwrap();
    assert_eq!(leg.status, Status::Proved, "{leg:?}");
    // Off the plan: transitions out of p, and none into z (it is never
    // entered legitimately).
    let off: Vec<_> = r
        .checks
        .iter()
        .filter(|c| c.plan_step.is_none() && c.kind == Kind::KappaSafety)
        .collect();
    assert!(!off.is_empty(), "{:?}", r.checks);
    assert!(off
        .iter()
        .all(|c| c.transition.is_some_and(|(_, to)| name(&m, to) != "z")));
    let broken: Vec<_> = off
        .iter()
        .filter_map(|c| match &c.status {
            Status::Unknown(why, Some(w)) => Some((c, why.as_str(), w)),
            Status::Step(w) => Some((c, "", w)),
            _ => None,
        })
        .collect();
    assert!(!broken.is_empty(), "{off:?}");
    let plant = &m.dynamics[m.agents[0].dynamics];
    let ctl = Controller::new(plant).unwrap();
    let zbox = &m.regions.get(3);
    for (c, why, w) in broken {
        let (from, to) = c.transition.unwrap();
        // Out of p, or out of s into p (a re-plan from s may head there).
        assert!(name(&m, from) == "p" || name(&m, to) == "p", "{c:?}");
        assert_eq!(w.enters, "z");
        assert!(why.contains("not on the plan"), "{why}");
        assert_eq!(w.replay, Replay::Confirmed, "{w:?}");
        // An independent replay with A = 0: x(τ) = x + τ u, the runtime's
        // controller towards the target's centre (the source's before its
        // hub, which needs x in the source) and its κ.
        let x = DVector::from_vec(w.x.clone());
        let u_h = DVector::from_vec(w.u_h.clone());
        let d_t = box_distance(zbox, &x);
        let target = if w.before_hub {
            assert!(inside(&m.regions.get(from.0 as usize), &x), "{w:?}");
            center(&m, from)
        } else {
            center(&m, to)
        };
        let u = ctl.input(&x, &target) + u_h * kappa(d_t, 0.001, 0.001);
        let end = &x + &u * w.at;
        assert!(
            (end[0] - w.point[0]).abs() < 1e-9 && (end[1] - w.point[1]).abs() < 1e-9,
            "{w:?}"
        );
        assert!(end[1] > 1.5 && end[0] > 0.0 && end[0] < 1.0, "{end}");
        // It starts outside z, in p or s.
        assert!(x[1] < 1.5 && x[1] >= 0.0, "{x}");
    }
}

#[test]
fn with_a_wide_margin_every_transition_it_can_be_pushed_onto_is_proved() {
    let m = mission("0.3");
    let r = &verify(&m, &Options::default(), &Z3::default())[0];
    assert!(r
        .checks
        .iter()
        .any(|c| c.plan_step.is_none() && c.kind == Kind::KappaSafety));
    for c in &r.checks {
        assert_eq!(c.status, Status::Proved, "{c:?}");
    }
}

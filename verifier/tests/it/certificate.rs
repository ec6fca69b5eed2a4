#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic, missing_docs)]
//! The plan certificate at the scale of a tiny gain: durations of about
//! 3e8 s, where one rounding of the planner's sums is already 6e-8, must
//! certify (a relative tolerance), and a cost off by one part in a million
//! must not.

use missionc_compiler::model::CheckedMission;
use missionc_verifier::certificate::{certificate, cost_tolerance, Reported};
use missionc_verifier::solver::{Answer, Solver, Z3};
use missionc_verifier::{verify, Kind, Options, Status};

const MISSION: &str = "
mission slow;
region s = box [0, 0] .. [1, 1];
region g = box [1, 0] .. [2, 1];
label goal = g;
dynamics p { A = [[0, 0], [0, 0]]; B = [[1, 0], [0, 1]]; u_max = 1; gain = 1e-8; }
agent a { dynamics p; start s; hard: F goal; soft: F[0, 1] goal; }
";

fn mission() -> CheckedMission {
    missionc_compiler::check(MISSION).mission.unwrap()
}

#[test]
fn a_tiny_gain_certifies_and_a_wrong_cost_still_fails() {
    let m = mission();
    let r = &verify(&m, &Options::default(), &Z3::default())[0];
    let cert = r
        .checks
        .iter()
        .find(|c| c.kind == Kind::PlanCertificate)
        .unwrap();
    assert_eq!(cert.status, Status::Proved, "{cert:?}");
    let plan = r.plan.as_ref().unwrap();
    // dc is the time past the deadline 1: about 3e8.
    assert!(plan.dc > 1e8, "{}", plan.dc);
    let a = &m.agents[0];
    let subs: Vec<_> = a
        .hard
        .subformulas
        .iter()
        .chain(&a.soft.subformulas)
        .collect();
    let times: Vec<f64> = plan.steps.iter().map(|s| s.time).collect();
    let regions: Vec<_> = plan.steps.iter().map(|s| s.state.region).collect();
    let holds = |b: &missionc_compiler::mitl::Beta, j: usize| b.eval(&|p| m.holds(p, regions[j]));
    let claim = |dc: f64| Reported {
        dc,
        dd: plan.dd,
        dh: a.preference.h * dc + (1.0 - a.preference.h) * plan.dd,
        h: a.preference.h,
    };
    let answer =
        |dc: f64| Z3::default().solve(&certificate(&subs, &times, &holds, claim(dc), "c").0);
    // A few roundings off: certified.
    let ulp = f64::from_bits(plan.dc.to_bits() + 4) - plan.dc;
    assert!(ulp > 1e-9 && ulp < cost_tolerance(plan.dc));
    assert_eq!(answer(plan.dc + ulp), Answer::Unsat);
    // One part in a million off: the claim fails.
    assert!(matches!(answer(plan.dc * (1.0 + 1e-6)), Answer::Sat(_)));
}

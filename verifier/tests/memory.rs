#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic, missing_docs)]
//! z3's memory cap (`limit_memory`, a process-wide parameter, hence a test
//! binary of its own): a problem that needs more than the cap answers
//! unknown, and the process goes on (no abort), so `verify` reports what it
//! did not decide.

use missionc_verifier::solver::{limit_memory, Z3};
use missionc_verifier::{verify, Options, Status};

#[test]
fn a_problem_over_the_memory_cap_is_unknown_not_a_crash() {
    let m = missionc_compiler::check(include_str!("../../examples/case_study.mission"))
        .mission
        .unwrap();
    // 40 MiB: less than z3 needs to set up these problems (60 MiB proves
    // them all).
    limit_memory(40);
    let reports = verify(&m, &Options::default(), &Z3::default());
    let checks: Vec<_> = reports.iter().flat_map(|r| &r.checks).collect();
    assert!(!checks.is_empty());
    let unknown: Vec<&String> = checks
        .iter()
        .filter_map(|c| match &c.status {
            Status::Unknown(why, _) => Some(why),
            _ => None,
        })
        .collect();
    assert!(!unknown.is_empty(), "{checks:?}");
    // Nothing is reported as a counterexample because the solver gave up.
    assert!(checks.iter().all(|c| !matches!(c.status, Status::Step(_))));
    // Each says why.
    assert!(unknown.iter().all(|w| !w.trim().is_empty()), "{unknown:?}");
}

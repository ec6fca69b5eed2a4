#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic, missing_docs)]
//! The automaton's step on bit keys (`Tahd::step`, through `input_bits`,
//! `time_bits` and `step_bits`, which the searches cache) against the step
//! written out monitor by monitor with `Monitor::step`, at every location,
//! every label class and times at, around and between the bounds.

use missionc_compiler::model::{CheckedMission, Prop, RegionId};
use missionc_compiler::tahd::{LocationId, Step, Tahd};
use missionc_compiler::{check_with, Options};

/// Eight regions on a line; `p`, `q`, `r` hold by the bits of the index.
fn mission(hard: &str, soft: &str) -> CheckedMission {
    let mut text = String::from("dynamics d { A = [[0]]; B = [[1]]; u_max = 1; }\n");
    for i in 0..8 {
        text.push_str(&format!("region r{i} = box [{i}] .. [{}];\n", i + 1));
    }
    for (bit, name) in ["p", "q", "r"].iter().enumerate() {
        let members: Vec<String> = (0..8)
            .filter(|i| i & (1 << bit) != 0)
            .map(|i| format!("r{i}"))
            .collect();
        text.push_str(&format!("label {name} = {};\n", members.join(", ")));
    }
    text.push_str(&format!(
        "agent x {{ dynamics d; start r0; hard: {hard}; soft: {soft}; }}\n"
    ));
    let c = check_with(&text, Options { feasibility: false });
    c.mission
        .unwrap_or_else(|| panic!("{hard} / {soft}: {:?}", c.diagnostics))
}

/// The step as the monitors define it, one after the other.
fn reference(t: &Tahd, l: LocationId, holds: &dyn Fn(Prop) -> bool, tau: f64) -> Step {
    let mut next = Vec::new();
    for (m, &e) in t.monitors.iter().zip(t.eval(l)) {
        let ins: Vec<bool> = m.inputs().iter().map(|b| b.eval(holds)).collect();
        match m.step(e, &ins, tau) {
            Some(e2) => next.push(e2),
            None => return Step::Hard(next.len()),
        }
    }
    t.find(&next).map_or(Step::Unreachable, Step::To)
}

#[test]
fn the_bit_keyed_step_is_the_monitors_step() {
    let specs = [
        ("G !r", "F <= 1 p && F[0.5, 2] q && G !q"),
        ("!p U <= 1.5 q", "G[1, 2] !r && F p"),
        (
            "F <= 2 (p && q) && G[0.5, inf] !r",
            "(p || !q) U[0.25, 1] r && p",
        ),
        (
            "true",
            "F <= 0.5 p && F <= 1 q && F <= 1.5 r && G <= 2 !(p && r)",
        ),
    ];
    let mut compared = 0;
    for (hard, soft) in specs {
        let m = mission(hard, soft);
        let t = Tahd::build(&m, &m.agents[0]);
        assert!(t.has_bits());
        // Every bound, just around it and between.
        let mut times = vec![0.0];
        for mo in &t.monitors {
            for c in [mo.sub.a, mo.sub.b] {
                if c.is_finite() {
                    times.extend([c - 1e-6, c - 1e-10, c, c + 1e-10, c + 1e-6, c + 0.3]);
                }
            }
        }
        times.retain(|t| *t >= 0.0);
        for l in (0..t.len()).map(|i| LocationId(i as u32)) {
            for r in 0..8u32 {
                let holds = |p: Prop| m.holds(p, RegionId(r));
                for &tau in &times {
                    assert_eq!(
                        t.step(l, &holds, tau),
                        reference(&t, l, &holds, tau),
                        "{hard} / {soft}: location {l:?}, r{r}, tau {tau}"
                    );
                    // The bits alone decide.
                    assert_eq!(
                        t.step_bits(l, t.input_bits(&holds), t.time_bits(tau)),
                        reference(&t, l, &holds, tau)
                    );
                    compared += 1;
                }
            }
        }
    }
    assert!(compared > 1000, "{compared}");
}

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic, missing_docs)]
//! One timing model (docs/timing.md): on random rectilinear workspaces,
//! dynamics (the paper's unstable `[[1, 1], [0, 2]]`, `A = 0`, random
//! coupled `A` and `B`) with and without saturation, every transition of an
//! agent's initial plan, simulated alone and without humans, takes at most
//! its planned duration (the transition system's weight, or the first step's
//! duration from the start state) and, where the weight is a proven bound, at
//! least 0.8 of it.

use missionc_compiler::check;
use missionc_runtime::sim::{simulate, Models};

struct Rng(u64);

impl Rng {
    fn next(&mut self) -> f64 {
        // xorshift64*
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        (self.0.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 / (1u64 << 53) as f64
    }
    fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.next()
    }
    fn below(&mut self, n: usize) -> usize {
        ((self.next() * n as f64) as usize).min(n - 1)
    }
}

fn cuts(rng: &mut Rng, n: usize) -> Vec<f64> {
    let mut v = vec![0.0];
    for _ in 0..n {
        let last = *v.last().unwrap();
        v.push(last + rng.range(0.5, 1.5));
    }
    v
}

fn matrix(m: &[[f64; 2]; 2]) -> String {
    format!("[[{}, {}], [{}, {}]]", m[0][0], m[0][1], m[1][0], m[1][1])
}

/// A random mission and whether its input may saturate.
fn mission(rng: &mut Rng) -> (String, bool) {
    let (nx, ny) = (3 + rng.below(3), 3 + rng.below(3));
    let (xs, ys) = (cuts(rng, nx), cuts(rng, ny));
    let mut text = String::new();
    for i in 0..nx {
        for j in 0..ny {
            text += &format!(
                "region c{i}_{j} = box [{}, {}] .. [{}, {}];\n",
                xs[i],
                ys[j],
                xs[i + 1],
                ys[j + 1]
            );
        }
    }
    let a = match rng.below(3) {
        0 => [[0.0, 0.0], [0.0, 0.0]],
        1 => [[1.0, 1.0], [0.0, 2.0]],
        _ => [
            [rng.range(-1.0, 1.0), rng.range(-1.0, 1.0)],
            [rng.range(-1.0, 1.0), rng.range(-1.0, 1.0)],
        ],
    };
    let b = if rng.below(2) == 0 {
        [[1.0, 0.0], [0.0, 1.0]]
    } else {
        [[1.0, rng.range(-0.5, 0.5)], [rng.range(-0.5, 0.5), 1.0]]
    };
    let gain = rng.range(3.0, 20.0);
    let saturating = rng.below(3) == 0;
    let u_max = if saturating {
        gain * rng.range(0.2, 0.8)
    } else {
        1000.0
    };
    let start = (rng.below(nx), rng.below(ny));
    let mut goal = (rng.below(nx), rng.below(ny));
    if goal == start {
        goal = ((start.0 + 2) % nx, (start.1 + 2) % ny);
    }
    text += &format!(
        "label goal = c{}_{};\n\
         dynamics p {{ A = {}; B = {}; u_max = {u_max}; gain = {gain}; }}\n\
         agent ag {{ dynamics p; start c{}_{}; soft: F goal; }}\n\
         simulation {{ dt = 0.002; horizon = 12; }}\n",
        goal.0,
        goal.1,
        matrix(&a),
        matrix(&b),
        start.0,
        start.1
    );
    (text, saturating)
}

#[test]
fn every_transition_takes_at_most_its_weight_and_at_least_four_fifths() {
    let mut rng = Rng(0x9E37_79B9_7F4A_7C15);
    let (mut checked, mut ratios, mut sat_ratios) = (0usize, Vec::new(), Vec::new());
    let (mut skipped, mut saturated) = (0usize, 0usize);
    for case in 0..80 {
        let (text, saturating) = mission(&mut rng);
        let c = check(&text);
        let Some(m) = c.mission else {
            // Infeasible under the dropped transitions: nothing to time.
            skipped += 1;
            continue;
        };
        let estimates_only = c.diagnostics.iter().any(|d| d.code.as_str() == "M0316");
        let trace = simulate(&m, &Models::new(&m)).unwrap();
        let tr = &trace.agents[0];
        assert!(tr.done, "case {case}: not done\n{text}");
        let plan = tr.initial_regions.clone();
        let route: Vec<_> = tr.visited.iter().map(|v| v.0).collect();
        assert_eq!(route, plan, "case {case}: the run left its plan\n{text}");
        for j in 1..plan.len() {
            let est = tr.initial_times[j] - tr.initial_times[j - 1];
            let real = tr.visited[j].1 - tr.visited[j - 1].1;
            assert!(
                real <= est + 1e-9,
                "case {case} step {j}: real {real} > estimate {est}\n{text}"
            );
            if estimates_only {
                sat_ratios.push(real / est);
            } else {
                assert!(
                    real >= 0.8 * est - 1e-9,
                    "case {case} step {j}: real {real} < 0.8 × {est}\n{text}"
                );
                ratios.push(real / est);
            }
            checked += 1;
        }
        saturated += usize::from(saturating && estimates_only);
    }
    ratios.sort_by(f64::total_cmp);
    sat_ratios.sort_by(f64::total_cmp);
    if let (Some(lo), Some(hi)) = (sat_ratios.first(), sat_ratios.last()) {
        eprintln!(
            "estimated (saturated) transitions: {} with real/estimate {lo:.3}..{hi:.3}, median {:.3}",
            sat_ratios.len(),
            sat_ratios[sat_ratios.len() / 2]
        );
    }
    assert!(checked > 100, "only {checked} transitions timed");
    assert!(
        ratios.len() > 50,
        "only {} proven transitions",
        ratios.len()
    );
    assert!(skipped < 20, "{skipped} missions did not check");
    assert!(saturated > 5, "only {saturated} saturated missions");
    eprintln!(
        "{checked} transitions ({saturated} saturated missions, {skipped} skipped); proven ones real/estimate min {:.3} median {:.3} max {:.3}",
        ratios[0],
        ratios[ratios.len() / 2],
        ratios[ratios.len() - 1]
    );
}

#[test]
fn the_any_entry_bound_covers_every_start_in_the_box_in_either_hub_phase() {
    // The deadline-aware κ counts on `any_entry_bound` from wherever a
    // human left the agent in its region. The reference: the nominal loop
    // simulated from a 5×5 grid of points of the box (its corners a hair
    // inside), towards the hub first and straight for the next region.
    use missionc_compiler::plan::AgentModel;
    use missionc_compiler::timing::{any_entry_bound, NominalLoop, Transit};
    use nalgebra::DVector;
    let mut rng = Rng(0x2545_F491_4F6C_DD1D);
    let (mut bounded, mut runs, mut tight) = (0usize, 0usize, 0.0f64);
    for _ in 0..40 {
        let (text, _) = mission(&mut rng);
        let Some(m) = check(&text).mission else {
            continue;
        };
        let agent = &m.agents[0];
        let model = AgentModel::build(&m, agent);
        let plant = &m.dynamics[agent.dynamics];
        let lp = NominalLoop::new(plant, m.simulation.dt).unwrap();
        for tr in model.wts.transitions() {
            let Some(w) = any_entry_bound(&m, &lp, &tr) else {
                continue;
            };
            assert!(w >= tr.duration, "{w} < {}", tr.duration);
            bounded += 1;
            let r = m.regions.get(tr.from.0 as usize);
            let cap = (w / m.simulation.dt) as usize + 2;
            for i in 0..5 {
                for j in 0..5 {
                    let at = |k: usize, f: usize| {
                        let s = 1e-9 + (1.0 - 2e-9) * f as f64 / 4.0;
                        r.min[k] + s * (r.max[k] - r.min[k])
                    };
                    let x = DVector::from_vec(vec![at(0, i), at(1, j)]);
                    for hub in [false, true] {
                        match lp.transit(&m, (tr.from, tr.to), &x, hub, cap) {
                            Transit::Entered(n) => {
                                let took = n as f64 * m.simulation.dt * m.overapprox;
                                assert!(took <= w + 1e-9, "{took} > {w}\n{text}");
                                tight = tight.max(took / w);
                                runs += 1;
                            }
                            // Through a third region: a re-plan's matter.
                            Transit::Left(_) => {}
                            Transit::Timeout => panic!(
                                "no entry within the bound {w} from {x:?} (hub {hub})\n{text}"
                            ),
                        }
                    }
                }
            }
        }
    }
    assert!(
        bounded > 100 && runs > 2_000,
        "{bounded} bounds, {runs} runs"
    );
    eprintln!(
        "{bounded} bounded transitions, {runs} runs, the longest took {tight:.3} of its bound"
    );
}

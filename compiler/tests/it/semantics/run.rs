//! A real run followed through the product (`Product::begin`, `advance`,
//! `stay`, `run_accepts`, `run_costs`: what the runtime's monitor and a
//! trace's real costs read), against the definitions: on random formulas
//! (flat and nested, in either part) and random timed runs, the run may
//! end exactly when §12.2 says the hard part holds and the soft part has a
//! reading (`super::distance`), it costs the definition's least `dh`, and
//! a stay read before an entry changes nothing.

use super::distance::distance_within;
use super::obligations::nested;
use super::Phi;
use missionc_compiler::model::RegionId;
use missionc_compiler::plan::{AgentModel, Broken, Start};
use proptest::prelude::*;

/// The region of each label set: none, `p`, `q`, both.
fn region_of(labels: &[&str]) -> u32 {
    u32::from(labels.contains(&"p")) + 2 * u32::from(labels.contains(&"q"))
}

/// A mission of the four label sets, starting where `first` is, with
/// `hard` and `soft` as its parts.
fn text(first: &[&str], hard: &[Phi], soft: &[Phi]) -> String {
    let part = |fs: &[Phi]| {
        if fs.is_empty() {
            "true".to_string()
        } else {
            fs.iter()
                .map(|f| format!("({})", f.text()))
                .collect::<Vec<_>>()
                .join(" && ")
        }
    };
    let names = ["n", "p_", "q_", "pq"];
    let labels = ["", " label p", " label q", " label p, q"];
    let mut t =
        String::from("adjacency explicit;\ndynamics d { A = [[0]]; B = [[1]]; u_max = 1; }\n");
    for i in 0..4 {
        t.push_str(&format!(
            "region {} = box [{i}] .. [{}]{};\n",
            names[i],
            i + 1,
            labels[i]
        ));
    }
    for i in 0..4 {
        for j in 0..4 {
            if i != j {
                t.push_str(&format!("transition {} -> {} : 1;\n", names[i], names[j]));
            }
        }
    }
    t.push_str(&format!(
        "agent x {{ dynamics d; start {}; hard: {}; soft: {}; }}\n",
        names[region_of(first) as usize],
        part(hard),
        part(soft)
    ));
    t
}

/// What following `run` gives: `None` when it cannot be read (the start
/// refuted, a limit), else whether it may end and its costs for each `h`.
/// With `stays`, every entry is read after a stay to the middle of the
/// step before it.
fn follow(
    hard: &[Phi],
    soft: &[Phi],
    run: &[(Vec<&str>, f64)],
    hs: &[f64],
    stays: bool,
) -> Option<(bool, Vec<(f64, f64)>)> {
    let c = super::checked(&text(&run[0].0, hard, soft));
    // A conjunct refuted at the start is an error or a dropped warning
    // (§12.3): the definition still reads it, so leave such cases out.
    if !c.diagnostics.is_empty() {
        return None;
    }
    let m = c.mission?;
    let a = &m.agents[0];
    let model = AgentModel::build(&m, a);
    let p = model.product(&m, a);
    let mut s: Start = match p.begin() {
        Ok(s) => s,
        Err(Broken::Overflow(_)) => return None,
        Err(_) => return Some((false, Vec::new())),
    };
    for (labels, t) in &run[1..] {
        if stays {
            s = p.stay(&s, (s.tau + t) / 2.0);
        }
        match p.advance(&s, RegionId(region_of(labels)), *t) {
            Ok(next) => s = next,
            Err(Broken::Overflow(_)) => return None,
            Err(_) => return Some((false, Vec::new())),
        }
    }
    Some((
        p.run_accepts(&s),
        hs.iter().map(|&h| p.run_costs(&s, h)).collect(),
    ))
}

const HS: [f64; 3] = [0.0, 0.4, 1.0];

proptest! {
    #![proptest_config(ProptestConfig { cases: 1000, ..ProptestConfig::default() })]

    #[test]
    fn a_followed_run_ends_and_costs_as_the_definitions_say(
        hard in prop::collection::vec(nested(), 0..2),
        soft in prop::collection::vec(nested(), 0..2),
        run in super::timed_run(vec![0.5, 0.75, 1.0, 1.5]),
    ) {
        let Some((accepts, costs)) = follow(&hard, &soft, &run, &HS, false) else {
            return Ok(());
        };
        let texts = |fs: &[Phi]| fs.iter().map(Phi::text).collect::<Vec<_>>();
        let holds = hard.iter().all(|g| g.holds(&run, 0));
        let mut want = Vec::new();
        for &h in &HS {
            let Ok(d) = distance_within(&soft, &run, h) else { return Ok(()) };
            want.push(d);
        }
        let soft_ends = want.iter().all(Option::is_some);
        prop_assert_eq!(accepts, holds && soft_ends,
            "hard {:?} soft {:?} on {:?}", texts(&hard), texts(&soft), run);
        if accepts {
            for (i, &h) in HS.iter().enumerate() {
                let (dc, dd) = costs[i];
                let w = want[i].unwrap().0;
                prop_assert!((h * dc + (1.0 - h) * dd - w).abs() < 1e-9,
                    "hard {:?} soft {:?} on {:?} at h = {}: run {} vs definition {}",
                    texts(&hard), texts(&soft), run, h, h * dc + (1.0 - h) * dd, w);
            }
        }
        // A stay before each entry is read as part of the step after it.
        let stayed = follow(&hard, &soft, &run, &HS, true);
        prop_assert_eq!(stayed.as_ref().map(|x| x.0), Some(accepts));
        if accepts {
            for (x, y) in stayed.unwrap().1.iter().zip(&costs) {
                prop_assert!((x.0 - y.0).abs() < 1e-9 && (x.1 - y.1).abs() < 1e-9,
                    "hard {:?} soft {:?} on {:?}: {:?} with stays vs {:?}",
                    texts(&hard), texts(&soft), run, x, y);
            }
        }
    }
}

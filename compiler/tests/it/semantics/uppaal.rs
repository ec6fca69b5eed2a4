//! The UPPAAL network of nested conjuncts (`missionc_compiler::uppaal::
//! network`) against the definitions: run on random timed runs as UPPAAL
//! runs it (an entry is a round in which every process takes its turn in
//! order; an edge is enabled when its turn, request, clock and
//! propositional guards hold; a process with no enabled edge blocks the
//! run), a hard formula's network can end a run exactly when §12.2 says it
//! holds, and a soft one's exactly when §12.4 lets its soft part end there.

use super::distance::distance_within;
use super::obligations::{atom, formula, nested, touches_a_bound, ATOMS};
use super::Phi;
use missionc_compiler::ids::Prop;
use missionc_compiler::mitl::Part;
use missionc_compiler::obligations::{Formula, Node, NodeId};
use missionc_compiler::uppaal::network::{Activation, Loc, Network};
use proptest::prelude::*;

#[derive(Clone, PartialEq)]
struct Config {
    locs: Vec<Loc>,
    x: Vec<f64>,
    done: Vec<bool>,
    req: Vec<bool>,
    viol: bool,
}

fn value(f: &Formula, n: NodeId, labels: &[&str]) -> bool {
    let holds = |p: Prop| ATOMS.iter().any(|a| labels.contains(a) && atom(a) == p);
    match &f.nodes()[n as usize] {
        Node::Beta(b) => b.eval(&holds),
        Node::And(cs) => cs.iter().all(|&c| value(f, c, labels)),
        Node::Or(cs) => cs.iter().any(|&c| value(f, c, labels)),
        _ => panic!("a temporal node read as a proposition"),
    }
}

/// `c` after an activation, or `None` when a proposition it needs fails.
fn activate(net: &Network, a: &Activation, labels: &[&str], mut c: Config) -> Option<Config> {
    if !a.holds.iter().all(|&n| value(&net.formula, n, labels)) {
        return None;
    }
    for &n in &a.may_fail {
        c.viol |= !value(&net.formula, n, labels);
    }
    for &r in &a.requests {
        c.req[r as usize] = true;
    }
    Some(c)
}

/// Whether the network can end `run` (`None`: a round ran out of slots).
fn accepts(net: &Network, run: &[(Vec<&str>, f64)]) -> Option<bool> {
    let nodes = net.formula.nodes().len();
    let mut now = vec![Config {
        locs: vec![Loc::Idle; net.slots.len()],
        x: vec![0.0; net.slots.len()],
        done: vec![false; net.roots.len()],
        req: vec![false; nodes],
        viol: false,
    }];
    let mut overflow = false;
    for (i, (labels, tau)) in run.iter().enumerate() {
        if i > 0 {
            let dt = tau - run[i - 1].1;
            for c in &mut now {
                c.x.iter_mut().for_each(|x| *x += dt);
            }
        }
        for c in &mut now {
            c.viol = false;
        }
        for turn in 0..net.turns {
            let mut next = Vec::new();
            for c in now {
                if let Some((k, r)) = net.roots.iter().enumerate().find(|(_, r)| r.turn == turn) {
                    if c.done[k] {
                        next.push(c);
                        continue;
                    }
                    for a in &r.activations {
                        let mut d = c.clone();
                        d.done[k] = true;
                        next.extend(activate(net, a, labels, d));
                    }
                    continue;
                }
                let (k, s) = net
                    .slots
                    .iter()
                    .enumerate()
                    .find(|(_, s)| s.turn == turn)
                    .expect("a process for every turn");
                let mut any = false;
                for e in &s.edges {
                    if e.from != c.locs[k]
                        || e.request.is_some_and(|r| r != c.req[s.node as usize])
                        || !e.clock.iter().all(|&g| exact(g, c.x[k]))
                    {
                        continue;
                    }
                    let mut d = c.clone();
                    if e.take {
                        d.req[s.node as usize] = false;
                    }
                    if let Some(mut d) = activate(net, &e.activation, labels, d) {
                        if e.reset {
                            d.x[k] = 0.0;
                        }
                        d.locs[k] = e.to;
                        next.push(d);
                        any = true;
                    }
                }
                // Blocked with a request no slot took: out of slots.
                if !any && c.locs[k] == Loc::Pend && c.req[s.node as usize] {
                    overflow = true;
                }
            }
            next.dedup();
            now = next;
        }
    }
    if overflow {
        return None;
    }
    Some(now.iter().any(|c| {
        !c.viol
            && c.done.iter().all(|&d| d)
            && c.locs
                .iter()
                .zip(&net.slots)
                .all(|(l, s)| *l == Loc::Idle || s.may_end_pending)
    }))
}

/// A clock guard read with the tolerance every bound is compared with
/// (`TIME_EPS`): UPPAAL compares the integers of the scaled bounds.
fn exact(g: missionc_compiler::uppaal::network::Clock, x: f64) -> bool {
    use missionc_compiler::uppaal::network::Clock::*;
    let eps = 1e-9;
    match g {
        AtLeast(b) => x >= b - eps,
        AtMost(b) => x <= b + eps,
        Below(b) => x < b - eps,
        Above(b) => x > b + eps,
    }
}

fn network(fs: &[Phi], part: Part) -> Network {
    let f = formula(fs, part);
    Network::build("x", &f, &|p| {
        ATOMS
            .iter()
            .find(|a| atom(a) == p)
            .unwrap_or(&"p")
            .to_string()
    })
    .expect("small formulas fit")
}

fn run() -> impl Strategy<Value = Vec<(Vec<&'static str>, f64)>> {
    super::timed_run(vec![0.5, 0.75, 1.0, 1.5])
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 1500, ..ProptestConfig::default() })]

    #[test]
    fn the_network_of_a_hard_formula_ends_a_run_exactly_when_it_holds(
        fs in prop::collection::vec(nested(), 1..3),
        run in run(),
    ) {
        let net = network(&fs, Part::Hard);
        let Some(accepted) = accepts(&net, &run) else { return Ok(()) };
        let holds = fs.iter().all(|g| g.holds(&run, 0));
        prop_assert_eq!(accepted, holds, "{:?} on {:?}", fs.iter().map(Phi::text).collect::<Vec<_>>(), run);
    }

    #[test]
    fn the_network_of_a_soft_formula_ends_a_run_exactly_when_its_soft_part_may(
        fs in prop::collection::vec(nested(), 1..3),
        run in run(),
    ) {
        // A violation at exactly a window's end has no length (§12.4 (b)).
        if fs.iter().any(|f| touches_a_bound(f, &run)) {
            return Ok(());
        }
        let net = network(&fs, Part::Soft);
        let Some(accepted) = accepts(&net, &run) else { return Ok(()) };
        let Ok(want) = distance_within(&fs, &run, 0.5) else { return Ok(()) };
        prop_assert_eq!(accepted, want.is_some(), "{:?} on {:?}", fs.iter().map(Phi::text).collect::<Vec<_>>(), run);
    }
}

#[test]
fn the_network_is_refused_past_its_edge_limit_before_it_is_built() {
    // `G F[1, 2] p`: an `F` with a lower bound under a `G` keeps its
    // instances apart, one slot each up to `MAX_NESTED_INSTANCES`.
    let fs = [Phi::G(
        0.0,
        f64::INFINITY,
        Box::new(Phi::F(1.0, 2.0, Box::new(Phi::P("p")))),
    )];
    let f = formula(&fs, Part::Hard);
    let name = |p: Prop| {
        ATOMS
            .iter()
            .find(|a| atom(a) == p)
            .unwrap_or(&"p")
            .to_string()
    };
    let net = Network::build_within("x", &f, &name, 10_000).unwrap();
    let edges: usize = net.slots.iter().map(|s| s.edges.len()).sum::<usize>()
        + net
            .roots
            .iter()
            .map(|r| r.activations.len() + 1)
            .sum::<usize>();
    assert!(net.slots.len() > missionc_compiler::obligations::MAX_NESTED_INSTANCES);
    // Fewer edges than that are refused, with the limit named.
    let err = Network::build_within("x", &f, &name, edges - 1).unwrap_err();
    assert!(err.contains("MAX_TAHD_EXPORT_EDGES"), "{err}");
    assert!(Network::build_within("x", &f, &name, 4 * edges).is_ok());
}

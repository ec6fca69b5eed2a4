//! The obligations of an agent's nested conjuncts (SEMANTICS.md §12.3) as
//! a network of UPPAAL processes, built as data first (so that tests can
//! run it on timed runs against the definitions) and then written out.
//!
//! **Entries.** Nested formulas are read at entries (pointwise), so the
//! network has an entry driver per agent: between entries time passes and
//! the environment may set the propositions (the labels of the region
//! entered next); an entry is a *round* at one instant, in which every
//! process takes one turn, in a fixed order (`turn`), parents before
//! children: the conjuncts' roots first (they activate their formulas at
//! the first entry, at time 0), then each temporal subformula's instances.
//!
//! **Instances.** Each temporal subformula `F_[a,b]`, `G_[a,b]`, `U_[a,b]`
//! has slots, each a process with its own clock (reset at its activation):
//! one slot where its instances merge (`a = 0`, or activated once), and
//! `MAX_NESTED_INSTANCES` where they are kept apart; a slot is `Idle` or
//! `Pend` (pending). A parent activates a child by raising its request
//! flag during the round; at its turn the child takes the request (a free
//! slot resets its clock and reads the entry at clock 0), merges it (an
//! `F`/`U` keeps its oldest, a `G` restarts its window) or, past its last
//! slot, blocks the round: the limit the planner reports as M0524.
//!
//! **Choices** (a witness, a side of `||`) are edges of their own, so the
//! network accepts a run exactly when some choices meet every obligation:
//! the question `E<>` asks. A soft conjunct is read as §12.4 reads it
//! without its costs: a deadline may be missed (the witness may come
//! late), a propositional part inside a window or an invariant may fail,
//! which marks the entry violated (`viol`): a run may not end at a
//! violated entry. The costs themselves are in the comments.

use crate::mitl::Part;
use crate::obligations::{Formula, Node, NodeId, MAX_NESTED_INSTANCES};
use missionc_diagnostics::limits::MAX_TAHD_EXPORT_EDGES;

pub use missionc_diagnostics::limits::MAX_ACTIVATION_CHOICES;

/// A clock constraint on a slot's clock.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Clock {
    /// `x >= c`
    AtLeast(f64),
    /// `x <= c`
    AtMost(f64),
    /// `x < c`
    Below(f64),
    /// `x > c`
    Above(f64),
}

impl Clock {
    /// Whether a clock value meets it.
    pub fn holds(self, x: f64) -> bool {
        match self {
            Clock::AtLeast(c) => x >= c,
            Clock::AtMost(c) => x <= c,
            Clock::Below(c) => x < c,
            Clock::Above(c) => x > c,
        }
    }

    /// Its bound.
    pub fn bound(self) -> f64 {
        match self {
            Clock::AtLeast(c) | Clock::AtMost(c) | Clock::Below(c) | Clock::Above(c) => c,
        }
    }
}

/// One way of activating a subformula at an entry.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Activation {
    /// Propositional nodes that must hold at the entry.
    pub holds: Vec<NodeId>,
    /// Soft propositional nodes (in a window or an invariant) that may
    /// fail: a failure marks the entry violated.
    pub may_fail: Vec<NodeId>,
    /// Temporal nodes requested (a new instance at this entry).
    pub requests: Vec<NodeId>,
}

/// A slot's location.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Loc {
    /// No instance.
    Idle,
    /// An instance pending.
    Pend,
}

/// An edge of a slot, taken at its turn.
#[derive(Clone, Debug, PartialEq)]
pub struct SlotEdge {
    /// Where it leaves.
    pub from: Loc,
    /// Where it goes.
    pub to: Loc,
    /// A guard on the slot's node's request flag.
    pub request: Option<bool>,
    /// The edge takes the request (clears the flag).
    pub take: bool,
    /// The edge resets the clock (after its guard).
    pub reset: bool,
    /// Clock constraints (before any reset).
    pub clock: Vec<Clock>,
    /// The activation of a body it makes.
    pub activation: Activation,
}

/// One instance slot of a temporal node.
#[derive(Clone, Debug)]
pub struct Slot {
    /// The temporal node.
    pub node: NodeId,
    /// Which of the node's slots.
    pub index: usize,
    /// Its turn in a round.
    pub turn: u32,
    /// Its edges, each guarded by its turn.
    pub edges: Vec<SlotEdge>,
    /// A pending instance of it may end a run (an unbounded `G`).
    pub may_end_pending: bool,
    /// Its text (a comment).
    pub text: String,
}

/// A conjunct's root: activates it at the first entry.
#[derive(Clone, Debug)]
pub struct Root {
    /// The conjunct's node.
    pub node: NodeId,
    /// Its turn in a round.
    pub turn: u32,
    /// One edge per way of activating the conjunct.
    pub activations: Vec<Activation>,
    /// Hard or soft.
    pub part: Part,
    /// The conjunct's text.
    pub text: String,
}

/// The network of one agent's nested conjuncts.
#[derive(Clone, Debug)]
pub struct Network {
    /// The agent's name.
    pub agent: String,
    /// One per nested conjunct, turns first.
    pub roots: Vec<Root>,
    /// Every temporal node's slots, parents' first.
    pub slots: Vec<Slot>,
    /// Processes taking a turn in a round (`turn` runs `0..turns`).
    pub turns: u32,
    /// The formula (propositional nodes are read through it).
    pub formula: Formula,
    /// Each node's text, propositions by name.
    pub texts: Vec<String>,
}

/// Whether `n` has no temporal operator below it.
fn simple(f: &Formula, n: NodeId) -> bool {
    match &f.nodes()[n as usize] {
        Node::Beta(_) => true,
        Node::And(cs) | Node::Or(cs) => cs.iter().all(|&c| simple(f, c)),
        _ => false,
    }
}

/// The ways of activating `n` at an entry, or why there are too many.
fn activations(f: &Formula, n: NodeId) -> Result<Vec<Activation>, String> {
    if simple(f, n) {
        let r = f.reading(n);
        let soft_may_fail =
            r.part == Part::Soft && matches!(r.role, Some("window") | Some("invariant"));
        return Ok(vec![if soft_may_fail {
            Activation {
                may_fail: vec![n],
                ..Activation::default()
            }
        } else {
            Activation {
                holds: vec![n],
                ..Activation::default()
            }
        }]);
    }
    let too_many = || {
        format!("activating a nested subformula offers more than {MAX_ACTIVATION_CHOICES} choices (`MAX_ACTIVATION_CHOICES`), more edges than the UPPAAL export writes")
    };
    match &f.nodes()[n as usize] {
        Node::And(cs) => {
            let mut out = vec![Activation::default()];
            for &c in cs {
                let alts = activations(f, c)?;
                if out.len().saturating_mul(alts.len()) > MAX_ACTIVATION_CHOICES {
                    return Err(too_many());
                }
                out = out
                    .iter()
                    .flat_map(|o| {
                        alts.iter().map(move |a| {
                            let mut m = o.clone();
                            m.holds.extend(&a.holds);
                            m.may_fail.extend(&a.may_fail);
                            m.requests.extend(&a.requests);
                            m
                        })
                    })
                    .collect();
            }
            Ok(out)
        }
        Node::Or(cs) => {
            let mut out = Vec::new();
            for &c in cs {
                out.extend(activations(f, c)?);
                if out.len() > MAX_ACTIVATION_CHOICES {
                    return Err(too_many());
                }
            }
            Ok(out)
        }
        _ => Ok(vec![Activation {
            requests: vec![n],
            ..Activation::default()
        }]),
    }
}

/// A choice of processing one entry: clock constraints, the activation it
/// makes, where the slot goes.
type Choice = (Vec<Clock>, Activation, Loc);

/// How a pending instance of `n` reads an entry (§12.3, soft as §12.4).
fn process(f: &Formula, n: NodeId) -> Result<Vec<Choice>, String> {
    let soft = f.reading(n).part == Part::Soft;
    // A hard deadline is kept; a soft one may be missed.
    let by = |b: f64| -> Vec<Clock> {
        if soft || b.is_infinite() {
            Vec::new()
        } else {
            vec![Clock::AtMost(b)]
        }
    };
    let from = |a: f64| -> Vec<Clock> {
        if a > 0.0 {
            vec![Clock::AtLeast(a)]
        } else {
            Vec::new()
        }
    };
    let mut out = Vec::new();
    match f.nodes()[n as usize] {
        Node::F(a, b, body) => {
            for act in activations(f, body)? {
                out.push(([from(a), by(b)].concat(), act, Loc::Idle));
            }
            out.push((by(b), Activation::default(), Loc::Pend));
        }
        Node::U(a, b, l, r) => {
            for act in activations(f, r)? {
                out.push(([from(a), by(b)].concat(), act, Loc::Idle));
            }
            for act in activations(f, l)? {
                out.push((by(b), act, Loc::Pend));
            }
        }
        Node::G(a, b, body) => {
            if a > 0.0 {
                out.push((vec![Clock::Below(a)], Activation::default(), Loc::Pend));
            }
            let within = [
                from(a),
                if b.is_finite() {
                    vec![Clock::AtMost(b)]
                } else {
                    Vec::new()
                },
            ]
            .concat();
            for act in activations(f, body)? {
                out.push((within.clone(), act, Loc::Pend));
            }
            if b.is_finite() {
                out.push((vec![Clock::Above(b)], Activation::default(), Loc::Idle));
            }
        }
        _ => {}
    }
    Ok(out)
}

/// The choices of a new instance, read at clock 0: its clock constraints
/// decided.
fn at_zero(choices: &[Choice]) -> Vec<Choice> {
    choices
        .iter()
        .filter(|(c, ..)| c.iter().all(|c| c.holds(0.0)))
        .map(|(_, a, l)| (Vec::new(), a.clone(), *l))
        .collect()
}

impl Network {
    /// The network of `f` (an agent's nested conjuncts), or why the UPPAAL
    /// export cannot write it.
    pub fn build(
        agent: &str,
        f: &Formula,
        prop: &dyn Fn(crate::ids::Prop) -> String,
    ) -> Result<Network, String> {
        Network::build_within(agent, f, prop, MAX_TAHD_EXPORT_EDGES)
    }

    /// [`Network::build`] with at most `max_edges` edges in all, counted
    /// before each process's edges are made.
    pub fn build_within(
        agent: &str,
        f: &Formula,
        prop: &dyn Fn(crate::ids::Prop) -> String,
        max_edges: usize,
    ) -> Result<Network, String> {
        let mut edges_made = 0usize;
        let mut count_edges = |k: usize| -> Result<(), String> {
            edges_made = edges_made.saturating_add(k);
            if edges_made > max_edges {
                Err(format!("its obligations would make more than {max_edges} UPPAAL edges (`MAX_TAHD_EXPORT_EDGES`)"))
            } else {
                Ok(())
            }
        };
        let texts: Vec<String> = (0..f.nodes().len() as NodeId)
            .map(|n| f.node_text(n, prop))
            .collect();
        let name = |n: NodeId| texts[n as usize].clone();
        let mut turn = 0u32;
        let mut roots = Vec::new();
        for &r in f.roots() {
            let activations = activations(f, r)?;
            count_edges(activations.len() + 1)?;
            roots.push(Root {
                node: r,
                turn,
                activations,
                part: f.reading(r).part,
                text: name(r),
            });
            turn += 1;
        }
        // Parents before children: children are added before their parents,
        // so a node's id is above its descendants'.
        let mut temporal: Vec<NodeId> = (0..f.nodes().len() as NodeId)
            .filter(|&n| {
                matches!(
                    f.nodes()[n as usize],
                    Node::F(..) | Node::G(..) | Node::U(..)
                )
            })
            .collect();
        temporal.sort_by(|a, b| b.cmp(a));
        let mut slots = Vec::new();
        for n in temporal {
            let r = f.reading(n);
            let (a, is_g, unbounded_g) = match f.nodes()[n as usize] {
                Node::F(a, ..) | Node::U(a, ..) => (a, false, false),
                Node::G(a, b, _) => (a, true, b.is_infinite()),
                _ => unreachable!("only temporal nodes"),
            };
            let repeated = r.clock == Some("clock");
            let merge = a <= 0.0;
            let count = if repeated && !merge {
                MAX_NESTED_INSTANCES
            } else {
                1
            };
            let choices = process(f, n)?;
            let fresh = at_zero(&choices);
            // Each slot: the idle pass, a fresh instance per choice at 0,
            // the pending reading and (merged) the request's.
            let per_slot = 1 + fresh.len() + 2 * choices.len().max(fresh.len());
            count_edges(per_slot.saturating_mul(count))?;
            for index in 0..count {
                let last = index + 1 == count;
                let mut edges = vec![SlotEdge {
                    from: Loc::Idle,
                    to: Loc::Idle,
                    request: Some(false),
                    take: false,
                    reset: false,
                    clock: Vec::new(),
                    activation: Activation::default(),
                }];
                let edge =
                    |from, request, take, reset, (clock, activation, to): &Choice| SlotEdge {
                        from,
                        to: *to,
                        request,
                        take,
                        reset,
                        clock: clock.clone(),
                        activation: activation.clone(),
                    };
                // A free slot takes a request and reads the entry at 0.
                for c in &fresh {
                    edges.push(edge(Loc::Idle, Some(true), true, true, c));
                }
                if merge {
                    // The pending instance reads the entry; a request
                    // merges into it: an F/U keeps its oldest, a G
                    // restarts its window from now.
                    for c in &choices {
                        edges.push(edge(Loc::Pend, Some(false), false, false, c));
                    }
                    if is_g {
                        for c in &fresh {
                            edges.push(edge(Loc::Pend, Some(true), true, true, c));
                        }
                    } else {
                        for c in &choices {
                            edges.push(edge(Loc::Pend, Some(true), true, false, c));
                        }
                    }
                } else {
                    // Instances apart: a request is left for a free slot,
                    // and blocks the round past the last one.
                    let request = if last { Some(false) } else { None };
                    for c in &choices {
                        edges.push(edge(Loc::Pend, request, false, false, c));
                    }
                }
                slots.push(Slot {
                    node: n,
                    index,
                    turn,
                    edges,
                    may_end_pending: unbounded_g,
                    text: name(n),
                });
                turn += 1;
            }
        }
        Ok(Network {
            agent: agent.to_string(),
            roots,
            slots,
            turns: turn,
            formula: f.clone(),
            texts,
        })
    }

    /// Every clock bound of the network (for the time scale).
    pub fn bounds(&self) -> impl Iterator<Item = f64> + '_ {
        self.slots.iter().flat_map(|s| {
            s.edges
                .iter()
                .flat_map(|e| e.clock.iter().map(|c| c.bound()))
        })
    }
}

//! Nested formulas read as obligations (SEMANTICS.md §12.3-§12.4): the
//! automaton of a specification at any depth, one clock (an activation
//! time) per pending instance of a subformula.
//!
//! A [`Formula`] is a tree in negation normal form; its nodes are the
//! subformula occurrences. A [`State`] is what is pending after an entry:
//! the instances of temporal nodes still open (each with the time it was
//! activated), the soft windows violated at that entry, and whether a soft
//! invariant is. [`Formula::enter`] reads the next entry (its labels and
//! time) and gives every successor state, one per choice (an `F`'s or
//! `U`'s witness where its body opens obligations of its own, a side of
//! `||`); [`Formula::step_cost`] is what the step leaving a state costs,
//! [`Formula::accepting`] whether a run may end there.
//!
//! Instances of one node merge where one serves for all (§12.3): an
//! `F_[0,b]`/`U_[0,b]` keeps its oldest, a `G_[0,b]` its newest. Choices
//! that cannot matter are not offered: a body without temporal operators
//! is a witness as soon as it holds (earlier is never worse), and a
//! propositional subtree is evaluated as one proposition.

use crate::ids::Prop;
use crate::mitl::{Beta, Part, TIME_EPS};
pub use missionc_diagnostics::limits::{MAX_NESTED_CHOICES, MAX_NESTED_INSTANCES};

/// The grain clocks are kept to (s): far below `TIME_EPS`, the tolerance
/// every bound is compared with, and far above the rounding of a sum of
/// durations.
pub const CLOCK_GRAIN: f64 = 1e-10;

/// Index of a node of a [`Formula`].
pub type NodeId = u32;

/// One subformula occurrence, in negation normal form.
#[derive(Clone, Debug, PartialEq)]
pub enum Node {
    /// A propositional formula.
    Beta(Beta),
    /// `φ && ψ && …`
    And(Vec<NodeId>),
    /// `φ || ψ || …`
    Or(Vec<NodeId>),
    /// `F_[a,b] φ`
    F(f64, f64, NodeId),
    /// `G_[a,b] φ`
    G(f64, f64, NodeId),
    /// `φ U_[a,b] ψ`
    U(f64, f64, NodeId, NodeId),
}

/// Where a propositional node is activated (§12.4).
#[derive(Clone, Copy, Debug, PartialEq)]
enum Ctx {
    /// A witness's condition (or a top-level conjunct): it must hold.
    Witness,
    /// Inside the window of this bounded `G`: a failure charges `dc`.
    Window(NodeId),
    /// Under an unbounded `G` or on the left of a `U`: a failure charges `dd`.
    Invariant,
}

#[derive(Clone, Debug)]
struct Info {
    part: Part,
    ctx: Ctx,
    /// No temporal operator below (the node is one proposition).
    simple: bool,
    /// Under a `G` or the left of a `U`: activated again and again.
    repeated: bool,
}

/// A specification's formulas as one tree of nodes with its roots (the
/// conjuncts of both parts).
#[derive(Clone, Debug, Default)]
pub struct Formula {
    nodes: Vec<Node>,
    info: Vec<Info>,
    roots: Vec<NodeId>,
}

/// A pending instance: a temporal node and when it was activated. For a
/// node activated once per activation of its root (under `F`s, `&&`, `||`
/// and the right of `U`s) `t` is the activation time; for a node activated
/// again and again (under a `G` or the left of a `U`) it is the instance's
/// clock at the state's entry, the time since its activation, so that
/// states do not grow with time. A time no later step can tell apart is
/// forgotten (`−∞`, or a clock of `∞`; see `Formula::canonical`).
#[derive(Clone, Copy, Debug, serde::Serialize, serde::Deserialize)]
struct Pending {
    node: NodeId,
    t: f64,
}

/// What is pending after an entry (module docs). Equal states behave the
/// same from then on; the searches key on them.
#[derive(Clone, Debug, Default, serde::Serialize, serde::Deserialize)]
pub struct State {
    pending: Vec<Pending>,
    /// The soft windows violated at the entry, each with how long its
    /// charge lasts from the entry (the last of its instances' window ends
    /// among those inside their window there).
    windows: Vec<(NodeId, f64)>,
    invariant: bool,
}

impl PartialEq for State {
    fn eq(&self, o: &State) -> bool {
        self.invariant == o.invariant
            && self.windows.len() == o.windows.len()
            && self
                .windows
                .iter()
                .zip(&o.windows)
                .all(|(a, b)| a.0 == b.0 && a.1.to_bits() == b.1.to_bits())
            && self.pending.len() == o.pending.len()
            && self
                .pending
                .iter()
                .zip(&o.pending)
                .all(|(a, b)| a.node == b.node && a.t.to_bits() == b.t.to_bits())
    }
}

impl Eq for State {}

impl std::hash::Hash for State {
    fn hash<H: std::hash::Hasher>(&self, h: &mut H) {
        self.invariant.hash(h);
        for w in &self.windows {
            w.0.hash(h);
            w.1.to_bits().hash(h);
        }
        for p in &self.pending {
            p.node.hash(h);
            p.t.to_bits().hash(h);
        }
    }
}

/// Reading an entry would go past a limit.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Overflow {
    /// A state would keep more than [`MAX_NESTED_INSTANCES`] instances of
    /// this node.
    Instances(NodeId),
    /// One entry would offer more than [`MAX_NESTED_CHOICES`] choices.
    Choices,
}

/// One choice being followed through an entry; a fork is a clone.
#[derive(Clone)]
struct Branch {
    next: State,
    work: Vec<Work>,
    /// Temporal nodes with an instance from before or activated at this
    /// entry.
    seen: Vec<NodeId>,
    /// Nodes activated at this entry.
    activated: Vec<NodeId>,
}

#[derive(Clone, Copy)]
enum Work {
    Activate(NodeId),
    Process(Pending),
}

impl Formula {
    /// An empty formula (always accepting).
    pub fn new() -> Formula {
        Formula::default()
    }

    /// Adds a node (its children added before it) and returns its id.
    pub fn add(&mut self, n: Node) -> NodeId {
        self.nodes.push(n);
        (self.nodes.len() - 1) as NodeId
    }

    /// Makes `n` a conjunct of `part`; call once every node is added.
    pub fn root(&mut self, n: NodeId, part: Part) {
        self.roots.push(n);
        if self.info.len() < self.nodes.len() {
            self.info.resize(
                self.nodes.len(),
                Info {
                    part: Part::Hard,
                    ctx: Ctx::Witness,
                    simple: true,
                    repeated: false,
                },
            );
        }
        self.annotate(n, part, Ctx::Witness, false);
    }

    fn annotate(&mut self, n: NodeId, part: Part, ctx: Ctx, repeated: bool) -> bool {
        let simple = match self.nodes[n as usize].clone() {
            Node::Beta(_) => true,
            Node::And(cs) | Node::Or(cs) => {
                // Every child is annotated (no short circuit).
                let mut simple = true;
                for c in cs {
                    simple &= self.annotate(c, part, ctx, repeated);
                }
                simple
            }
            Node::F(_, _, body) => {
                self.annotate(body, part, Ctx::Witness, repeated);
                false
            }
            Node::G(_, b, body) => {
                let inner = if b.is_finite() {
                    Ctx::Window(n)
                } else {
                    Ctx::Invariant
                };
                self.annotate(body, part, inner, true);
                false
            }
            Node::U(_, _, l, r) => {
                self.annotate(l, part, Ctx::Invariant, true);
                self.annotate(r, part, Ctx::Witness, repeated);
                false
            }
        };
        self.info[n as usize] = Info {
            part,
            ctx,
            simple,
            repeated,
        };
        simple
    }

    /// An instance's clock at an entry at `tau`.
    fn age(&self, p: &Pending, tau: f64) -> f64 {
        if self.info[p.node as usize].repeated {
            p.t
        } else {
            tau - p.t
        }
    }

    /// A new instance of `n` activated at `tau`.
    fn new_instance(&self, n: NodeId, tau: f64) -> Pending {
        let t = if self.info[n as usize].repeated {
            0.0
        } else {
            tau
        };
        Pending { node: n, t }
    }

    /// Orders instances oldest first.
    fn oldness(&self, p: &Pending) -> f64 {
        if self.info[p.node as usize].repeated {
            -p.t
        } else {
            p.t
        }
    }

    /// The time after which arriving later in `s` never helps it (its
    /// share of `T*(s)`, §5): for each instance with an activation time,
    /// that time plus its lower bound, and for a bounded `G` plus its
    /// window end. Instances kept as clocks shift with the arrival.
    pub fn later_is_never_better_after(&self, s: &State) -> f64 {
        s.pending
            .iter()
            .filter(|p| !self.info[p.node as usize].repeated)
            .map(|p| match self.nodes[p.node as usize] {
                Node::G(_, b, _) if b.is_finite() => p.t + b,
                Node::F(a, ..) | Node::U(a, ..) | Node::G(a, ..) => p.t + a,
                _ => 0.0,
            })
            .fold(0.0, f64::max)
    }

    /// The nodes.
    pub fn nodes(&self) -> &[Node] {
        &self.nodes
    }

    fn soft(&self, n: NodeId) -> bool {
        self.info[n as usize].part == Part::Soft
    }

    /// A propositional node's value in a region.
    fn value(&self, n: NodeId, holds: &dyn Fn(Prop) -> bool) -> bool {
        match &self.nodes[n as usize] {
            Node::Beta(b) => b.eval(holds),
            Node::And(cs) => cs.iter().all(|&c| self.value(c, holds)),
            Node::Or(cs) => cs.iter().any(|&c| self.value(c, holds)),
            _ => false,
        }
    }

    /// Whether a run may end in `s`: no witness or bounded window open, no
    /// invariant violated at the last entry.
    pub fn accepting(&self, s: &State) -> bool {
        !s.invariant
            && s.windows.is_empty()
            && s.pending.iter().all(|p| match self.nodes[p.node as usize] {
                Node::G(_, b, _) => b.is_infinite(),
                _ => false,
            })
    }

    /// `(dc, dd)` rates of the step leaving `s` (entered at `t0`) until
    /// `t1` (§12.4): `dc` the time of it past each soft deadline pending
    /// (per node, its oldest instance) and inside each soft window violated
    /// at the entry; `dd` whether a soft invariant is violated there.
    pub fn step_cost(&self, s: &State, t0: f64, t1: f64) -> (f64, bool) {
        let mut dc = 0.0;
        let mut i = 0;
        while i < s.pending.len() {
            let node = s.pending[i].node;
            // Instances are sorted by node, then oldest first.
            let oldest = t0 - self.age(&s.pending[i], t0);
            while i < s.pending.len() && s.pending[i].node == node {
                i += 1;
            }
            if !self.soft(node) {
                continue;
            }
            match self.nodes[node as usize] {
                Node::F(_, b, _) | Node::U(_, b, _, _) if b.is_finite() => {
                    // An overdue instance's clock is forgotten (∞).
                    dc += (t1 - t0.max(oldest + b)).max(0.0);
                }
                _ => {}
            }
        }
        for &(_, rest) in &s.windows {
            dc += (t1 - t0).min(rest).max(0.0);
        }
        (dc, s.invariant)
    }

    /// Whether the formula has an unbounded `G` over a temporal operator:
    /// a patrol, which may need an infinite run (§12.5).
    pub fn has_recurrence(&self) -> bool {
        self.nodes.iter().any(|n| match *n {
            Node::G(_, b, body) => b.is_infinite() && !self.info[body as usize].simple,
            _ => false,
        })
    }

    /// Whether `s` behaves the same whenever it is entered: no pending
    /// instance keeps an activation time (each is a clock, or forgotten).
    pub fn time_invariant(&self, s: &State) -> bool {
        s.pending
            .iter()
            .all(|p| self.info[p.node as usize].repeated || p.t == f64::NEG_INFINITY)
    }

    /// The `F` and `U` nodes: on an infinite run each instance needs its
    /// witness, however late (§12.5).
    pub fn eventualities(&self) -> Vec<NodeId> {
        (0..self.nodes.len() as NodeId)
            .filter(|&n| matches!(self.nodes[n as usize], Node::F(..) | Node::U(..)))
            .collect()
    }

    /// Whether `s` has an instance of `n` whose clock is forgotten (one
    /// that waits for its witness with no time left to tell).
    pub fn waits_forever(&self, s: &State, n: NodeId) -> bool {
        s.pending.iter().any(|p| p.node == n && p.t.is_infinite())
    }

    /// Whether every node `s` names is one of this formula's temporal
    /// nodes (a state from elsewhere, such as a peer's message, is input).
    pub fn fits(&self, s: &State) -> bool {
        let temporal = |n: NodeId| {
            matches!(
                self.nodes.get(n as usize),
                Some(Node::F(..) | Node::G(..) | Node::U(..))
            )
        };
        s.pending.iter().all(|p| temporal(p.node) && !p.t.is_nan())
            && s.windows.iter().all(|&(g, rest)| {
                matches!(self.nodes.get(g as usize), Some(Node::G(..))) && !rest.is_nan()
            })
    }

    /// `s` as if its entry were `dt` later: the clocks of instances
    /// activated again and again advanced by `dt` (a stay in the region
    /// entered, read by a search that starts at the end of it).
    pub fn shifted(&self, s: &State, dt: f64) -> State {
        let mut out = s.clone();
        for p in &mut out.pending {
            if self.info[p.node as usize].repeated {
                p.t += dt;
            }
        }
        for w in &mut out.windows {
            w.1 = (w.1 - dt).max(0.0);
        }
        out
    }

    /// Whether a hard deadline pending in `s` (entered at `s_time`) has
    /// passed by `t`: an instance of a hard `F` or `U` older than its upper
    /// bound, which no later entry can witness.
    pub fn hard_overdue(&self, s: &State, s_time: f64, t: f64) -> bool {
        s.pending.iter().any(|p| {
            let age = match self.info[p.node as usize].repeated {
                true => p.t + (t - s_time),
                false => t - p.t,
            };
            !self.soft(p.node)
                && match self.nodes[p.node as usize] {
                    Node::F(_, b, _) | Node::U(_, b, _, _) => age > b + TIME_EPS,
                    _ => false,
                }
        })
    }

    /// The successors of `s` (the state after an entry at `s_time`) on
    /// entering a region (`holds` its labels) at `tau`, one per choice,
    /// into `out` (cleared; duplicates removed). `first` activates the
    /// roots: the start region's entry, from [`State::default`].
    ///
    /// A state holds the activation times of nodes activated once, whose
    /// constants are part of the searches' `T*`
    /// ([`Formula::later_is_never_better_after`]), and clocks of those
    /// activated again and again, which need nothing of it.
    pub fn enter(
        &self,
        s: &State,
        s_time: f64,
        first: bool,
        holds: &dyn Fn(Prop) -> bool,
        tau: f64,
        out: &mut Vec<State>,
    ) -> Result<(), Overflow> {
        out.clear();
        let elapsed = tau - s_time;
        let mut work: Vec<Work> = s
            .pending
            .iter()
            .map(|&p| {
                let repeated = self.info[p.node as usize].repeated;
                Work::Process(Pending {
                    node: p.node,
                    t: if repeated { p.t + elapsed } else { p.t },
                })
            })
            .collect();
        if first {
            work.extend(self.roots.iter().rev().map(|&r| Work::Activate(r)));
        }
        let mut branches = vec![Branch {
            next: State::default(),
            work,
            seen: s.pending.iter().map(|p| p.node).collect(),
            activated: Vec::new(),
        }];
        let mut followed = 0usize;
        while let Some(mut br) = branches.pop() {
            followed += 1;
            if followed > MAX_NESTED_CHOICES {
                return Err(Overflow::Choices);
            }
            let mut alive = true;
            while let Some(w) = br.work.pop() {
                let forks = match w {
                    Work::Process(p) => self.process(&mut br, p, holds, tau),
                    Work::Activate(n) => self.activate(&mut br, n, holds, tau),
                };
                match forks {
                    Some(forks) => branches.extend(forks),
                    None => {
                        alive = false;
                        break;
                    }
                }
            }
            if alive {
                let next = self.canonical(br.next, tau)?;
                if !out.contains(&next) {
                    out.push(next);
                }
            }
        }
        Ok(())
    }

    /// Processes a pending instance (its clock advanced to this entry); `None` when the
    /// branch dies, else the branches it forks (the one given goes on).
    fn process(
        &self,
        br: &mut Branch,
        p: Pending,
        holds: &dyn Fn(Prop) -> bool,
        tau: f64,
    ) -> Option<Vec<Branch>> {
        let d = self.age(&p, tau);
        let soft = self.soft(p.node);
        match self.nodes[p.node as usize] {
            Node::F(a, b, body) | Node::U(a, b, _, body) => {
                let late = d > b + TIME_EPS;
                if late && !soft {
                    return None;
                }
                let may = d >= a - TIME_EPS;
                let until = match self.nodes[p.node as usize] {
                    Node::U(_, _, l, _) => Some(l),
                    _ => None,
                };
                let wait = |br: &mut Branch| {
                    br.next.pending.push(p);
                    if let Some(l) = until {
                        br.work.push(Work::Activate(l));
                    }
                };
                if self.info[body as usize].simple {
                    if may && self.value(body, holds) {
                        // Witnessed: an earlier witness is never worse.
                    } else {
                        wait(br);
                    }
                    return Some(Vec::new());
                }
                if !may {
                    wait(br);
                    return Some(Vec::new());
                }
                // Fork: this entry is the witness, or not.
                let mut other = br.clone();
                wait(&mut other);
                br.work.push(Work::Activate(body));
                Some(vec![other])
            }
            Node::G(a, b, body) => {
                if d > b + TIME_EPS {
                    return Some(Vec::new());
                }
                br.next.pending.push(p);
                if d >= a - TIME_EPS {
                    br.work.push(Work::Activate(body));
                }
                Some(Vec::new())
            }
            _ => Some(Vec::new()),
        }
    }

    /// Activates node `n` at this entry (a new instance's clock is 0).
    fn activate(
        &self,
        br: &mut Branch,
        n: NodeId,
        holds: &dyn Fn(Prop) -> bool,
        tau: f64,
    ) -> Option<Vec<Branch>> {
        if br.activated.contains(&n) {
            return Some(Vec::new());
        }
        br.activated.push(n);
        let info = &self.info[n as usize];
        if info.simple {
            if self.value(n, holds) {
                return Some(Vec::new());
            }
            if info.part == Part::Hard {
                return None;
            }
            match info.ctx {
                Ctx::Witness => return None,
                Ctx::Window(g) => {
                    if !br.next.windows.iter().any(|w| w.0 == g) {
                        // How long it lasts is settled with the state.
                        br.next.windows.push((g, 0.0));
                    }
                }
                Ctx::Invariant => br.next.invariant = true,
            }
            return Some(Vec::new());
        }
        match &self.nodes[n as usize] {
            Node::And(cs) => {
                br.work.extend(cs.iter().map(|&c| Work::Activate(c)));
                Some(Vec::new())
            }
            Node::Or(cs) => {
                // A propositional side is taken only where it holds, and
                // then it settles the `||` (§12.4).
                if cs
                    .iter()
                    .any(|&c| self.info[c as usize].simple && self.value(c, holds))
                {
                    return Some(Vec::new());
                }
                let cs: Vec<NodeId> = cs
                    .iter()
                    .copied()
                    .filter(|&c| !self.info[c as usize].simple)
                    .collect();
                let forks = cs[1..]
                    .iter()
                    .map(|&c| {
                        let mut o = br.clone();
                        o.work.push(Work::Activate(c));
                        o
                    })
                    .collect();
                br.work.push(Work::Activate(cs[0]));
                Some(forks)
            }
            &Node::F(a, _, _) | &Node::U(a, _, _, _) => {
                // A new instance of an F/U without lower bound is served by
                // the witness of an older one (§12.3).
                if a <= 0.0 && br.seen.contains(&n) {
                    return Some(Vec::new());
                }
                br.seen.push(n);
                br.work.push(Work::Process(self.new_instance(n, tau)));
                Some(Vec::new())
            }
            Node::G(..) => {
                br.seen.push(n);
                br.work.push(Work::Process(self.new_instance(n, tau)));
                Some(Vec::new())
            }
            Node::Beta(_) => Some(Vec::new()),
        }
    }

    /// Sorts a state and merges instances (§12.3). A clock no later step
    /// can tell apart is forgotten (set to `∞`): an instance past its lower bound whose window never closes
    /// (`b = ∞`), or a soft deadline already overdue (it accrues at rate 1
    /// until its witness). So a state's clocks lie inside windows still
    /// open, and a run that goes on for ever meets finitely many states.
    fn canonical(&self, mut s: State, tau: f64) -> Result<State, Overflow> {
        for p in &mut s.pending {
            let d = self.age(p, tau);
            let forget = match self.nodes[p.node as usize] {
                Node::F(a, b, _) | Node::U(a, b, ..) => {
                    d >= a - TIME_EPS && (b.is_infinite() || d > b + TIME_EPS)
                }
                Node::G(a, b, _) => d >= a - TIME_EPS && b.is_infinite(),
                _ => false,
            };
            if forget {
                p.t = if self.info[p.node as usize].repeated {
                    f64::INFINITY
                } else {
                    f64::NEG_INFINITY
                };
            } else if self.info[p.node as usize].repeated {
                // A clock is kept to `CLOCK_GRAIN`, so that a state met
                // again after a cycle (its clocks sums of other times) is
                // the same state (§12.3).
                p.t = (p.t / CLOCK_GRAIN).round() * CLOCK_GRAIN;
            }
        }
        s.pending.sort_by(|x, y| {
            x.node
                .cmp(&y.node)
                .then(self.oldness(x).total_cmp(&self.oldness(y)))
        });
        s.pending
            .dedup_by(|x, y| x.node == y.node && x.t.to_bits() == y.t.to_bits());
        let mut kept: Vec<Pending> = Vec::with_capacity(s.pending.len());
        for p in s.pending {
            let merge = match self.nodes[p.node as usize] {
                Node::F(a, ..) | Node::U(a, ..) => a <= 0.0,
                Node::G(a, ..) => a <= 0.0,
                _ => false,
            };
            match kept.last_mut() {
                Some(last) if merge && last.node == p.node => {
                    // F/U: the oldest stays; G: the newest replaces it.
                    if matches!(self.nodes[p.node as usize], Node::G(..)) {
                        *last = p;
                    }
                }
                _ => kept.push(p),
            }
        }
        let mut run = 0;
        for (i, p) in kept.iter().enumerate() {
            if i > 0 && kept[i - 1].node == p.node {
                run += 1;
            } else {
                run = 1;
            }
            if run > MAX_NESTED_INSTANCES {
                return Err(Overflow::Instances(p.node));
            }
        }
        s.pending = kept;
        for w in &mut s.windows {
            let Node::G(a, b, _) = self.nodes[w.0 as usize] else {
                continue;
            };
            let rest = s
                .pending
                .iter()
                .filter(|p| p.node == w.0)
                .map(|p| self.age(p, tau))
                .filter(|&age| age >= a - TIME_EPS && age <= b + TIME_EPS)
                .map(|age| b - age)
                .fold(0.0, f64::max);
            w.1 = (rest / CLOCK_GRAIN).round() * CLOCK_GRAIN;
        }
        s.windows.sort_unstable_by_key(|w| w.0);
        Ok(s)
    }
}

impl Formula {
    /// The nested conjuncts of an agent's two parts (SEMANTICS.md §12),
    /// `None` when it has none.
    pub fn of_agent(agent: &crate::model::Agent) -> Option<Formula> {
        let conjuncts: Vec<&crate::mitl::Nested> =
            agent.hard.nested.iter().chain(&agent.soft.nested).collect();
        if conjuncts.is_empty() {
            return None;
        }
        let mut f = Formula::new();
        let roots: Vec<(NodeId, Part)> = conjuncts
            .iter()
            .map(|c| (f.add_tree(&c.tree), c.part))
            .collect();
        for (r, part) in roots {
            f.root(r, part);
        }
        Some(f)
    }

    /// Adds a tree's nodes, children first; returns its root.
    pub fn add_tree(&mut self, t: &crate::mitl::Tree) -> NodeId {
        use crate::mitl::Tree;
        let n = match t {
            Tree::Beta(b) => Node::Beta(b.clone()),
            Tree::And(ts) => Node::And(ts.iter().map(|c| self.add_tree(c)).collect()),
            Tree::Or(ts) => Node::Or(ts.iter().map(|c| self.add_tree(c)).collect()),
            Tree::F(a, b, c) => Node::F(*a, *b, self.add_tree(c)),
            Tree::G(a, b, c) => Node::G(*a, *b, self.add_tree(c)),
            Tree::U(a, b, l, r) => {
                let l = self.add_tree(l);
                Node::U(*a, *b, l, self.add_tree(r))
            }
        };
        self.add(n)
    }
}

/// Whether the start region (`holds` its labels) refutes a nested conjunct
/// on its own at time 0: no choice survives its first entry (a witness
/// condition decided at time 0 fails). Past a limit: not refuted.
pub fn refuted_at_start(c: &crate::mitl::Nested, holds: &dyn Fn(Prop) -> bool) -> bool {
    let mut f = Formula::new();
    let r = f.add_tree(&c.tree);
    f.root(r, c.part);
    let mut out = Vec::new();
    match f.enter(&State::default(), 0.0, true, holds, 0.0, &mut out) {
        Ok(()) => out.is_empty(),
        Err(_) => false,
    }
}

/// One pending instance as `compile --emit product` shows it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum PendingView {
    /// Activated once, at this time (`None`: a time no later step can tell
    /// apart, forgotten).
    Activated(NodeId, Option<f64>),
    /// Activated again and again: its clock at the state's entry (`None`:
    /// forgotten).
    Clock(NodeId, Option<f64>),
}

impl Formula {
    /// What state `s` holds, for the exports: its pending instances, the
    /// soft windows violated at its entry (with how long their charge
    /// lasts) and whether a soft invariant is violated there.
    pub fn view(&self, s: &State) -> (Vec<PendingView>, Vec<(NodeId, f64)>, bool) {
        let pending = s
            .pending
            .iter()
            .map(|p| {
                let t = p.t.is_finite().then_some(p.t);
                if self.info[p.node as usize].repeated {
                    PendingView::Clock(p.node, t)
                } else {
                    PendingView::Activated(p.node, t)
                }
            })
            .collect();
        (pending, s.windows.clone(), s.invariant)
    }
}

/// How the automaton reads one node (for `compile --emit tahd`).
#[derive(Clone, Debug, PartialEq)]
pub struct NodeReading {
    /// Hard or soft.
    pub part: Part,
    /// A temporal node's clock: `"activation time"` (activated once per
    /// activation of its root) or `"clock"` (activated again and again);
    /// `None` for `&&`, `||` and propositions.
    pub clock: Option<&'static str>,
    /// How a temporal node's instances merge (§12.3).
    pub merge: Option<&'static str>,
    /// A proposition's role: `"witness"` (must hold), `"window"` (a failure
    /// charges `dc`), `"invariant"` (a failure charges `dd`), `"side"` (a
    /// side of `||` taken where it holds).
    pub role: Option<&'static str>,
}

impl Formula {
    /// The roots (one per nested conjunct, in order).
    pub fn roots(&self) -> &[NodeId] {
        &self.roots
    }

    /// How node `n` is read.
    pub fn reading(&self, n: NodeId) -> NodeReading {
        let info = &self.info[n as usize];
        let temporal = !matches!(
            self.nodes[n as usize],
            Node::Beta(_) | Node::And(_) | Node::Or(_)
        );
        let merge = match self.nodes[n as usize] {
            Node::F(a, ..) | Node::U(a, ..) if a <= 0.0 => Some("one instance: the oldest"),
            Node::G(a, b, _) if a <= 0.0 && b.is_infinite() => Some("one instance"),
            Node::G(a, ..) if a <= 0.0 => Some("one instance: the newest window"),
            Node::F(..) | Node::U(..) | Node::G(..) => Some("instances apart"),
            _ => None,
        };
        // A propositional side of a `||` with a temporal side is only a
        // way to settle it; a hard proposition is never charged.
        let side = self.nodes.iter().enumerate().any(|(o, node)| {
            matches!(node, Node::Or(cs) if cs.contains(&n)) && !self.info[o].simple
        });
        let role = (!temporal && info.simple).then_some(match info.ctx {
            _ if side => "side",
            Ctx::Witness => "witness",
            _ if info.part == Part::Hard => "witness",
            Ctx::Window(_) => "window",
            Ctx::Invariant => "invariant",
        });
        NodeReading {
            part: info.part,
            clock: temporal.then_some(if info.repeated {
                "clock"
            } else {
                "activation time"
            }),
            merge,
            role,
        }
    }

    /// The text of node `n` (propositions named by `name`).
    pub fn node_text(&self, n: NodeId, name: &dyn Fn(Prop) -> String) -> String {
        self.tree(n).text(name)
    }

    fn tree(&self, n: NodeId) -> crate::mitl::Tree {
        use crate::mitl::Tree;
        match &self.nodes[n as usize] {
            Node::Beta(b) => Tree::Beta(b.clone()),
            Node::And(cs) => Tree::And(cs.iter().map(|&c| self.tree(c)).collect()),
            Node::Or(cs) => Tree::Or(cs.iter().map(|&c| self.tree(c)).collect()),
            &Node::F(a, b, c) => Tree::F(a, b, Box::new(self.tree(c))),
            &Node::G(a, b, c) => Tree::G(a, b, Box::new(self.tree(c))),
            &Node::U(a, b, l, r) => Tree::U(a, b, Box::new(self.tree(l)), Box::new(self.tree(r))),
        }
    }
}

//! Bounded model checking from the start along the plan's transitions.

use super::*;

/// How deep inside a forbidden box an exact-κ run must end (so that the
/// float replay lands inside too).
pub const BMC_DEPTH: f64 = 1e-9;

/// Most states per sample bounded model checking follows (each adds to
/// every unrolled sample).
pub const BMC_PIECES: usize = 2;

/// One transition of the plan as bounded model checking sees it.
#[derive(Clone, Debug, PartialEq)]
pub struct Mode {
    /// `π_s`.
    pub from: Bx,
    /// `π_g`.
    pub to: Bx,
    /// `c_g`.
    pub goal: Vec<f64>,
    /// `c_s`, the target until the hub ([`Bx::hub`] of `from`) is passed.
    pub source: Vec<f64>,
    /// The forbidden boxes while this transition runs.
    pub forbidden: Vec<Bx>,
}

/// The variables of an unrolled run.
#[derive(Clone, Debug, PartialEq)]
pub struct RunVars {
    /// `x_t`, `t = 0..=steps`.
    pub x: Vec<Vec<Var>>,
    /// `w_t`.
    pub w: Vec<Vec<Var>>,
    /// `κ_t`.
    pub kappa: Vec<Var>,
    /// The transition (mode) index at each sample.
    pub mode: Vec<Var>,
    /// Whether the controller heads for `c_g` at each sample (past the
    /// hub, or pushed), not `c_s`.
    pub past_hub: Vec<Var>,
    /// Whether the human pushes at each sample (`u_h ≠ 0`; with `κ = 0`
    /// the push moves nothing but still turns the controller past the hub).
    pub push: Vec<Var>,
}

/// Where a bounded-model-checking run may take κ from the envelope of the
/// runtime's κ on the band (elsewhere κ is exactly 0 or 1).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BmcKappa {
    /// Nowhere: every sample is out of the band.
    Exact,
    /// Only at the sample whose step breaks the set: the run up to it
    /// replays exactly, and the last step can be solved again with the
    /// runtime's κ at that state, a number.
    ExactButLast,
    /// Anywhere.
    Envelope,
}

/// Bounded model checking (§11): from `start`, following the transitions
/// `modes` in order (the controller targets `modes[j].goal` until the state
/// is in `modes[j].to` and out of `modes[j].from`), with any admissible κ and
/// human input, can the state enter the current forbidden set within
/// `steps` samples? Runs that leave the current transition's regions
/// elsewhere (where the runtime would re-plan) are not followed.
///
/// `kappa` says where samples may lie in the band `d_s < d_t < d_s + ε`
/// (elsewhere κ is 0 or 1, exactly as the runtime computes it); with
/// [`BmcKappa::Exact`] or [`BmcKappa::ExactButLast`] the violation must be
/// [`BMC_DEPTH`] inside a box, so that such a run replays in floating point.
#[allow(clippy::too_many_arguments)]
pub fn bmc(
    lp: &Loop,
    modes: &[Mode],
    start: &[f64],
    steps: usize,
    margin: f64,
    epsilon: f64,
    envelope: &[(f64, f64)],
    human: f64,
    kappa_model: BmcKappa,
    title: &str,
) -> (Problem, RunVars) {
    let depth = if kappa_model == BmcKappa::Envelope {
        0.0
    } else {
        BMC_DEPTH
    };
    let mut p = Problem::new(title);
    let (n, m) = (lp.n(), lp.m());
    let mut rv = RunVars {
        x: vec![p.reals("x0_", n)],
        w: Vec::new(),
        kappa: Vec::new(),
        mode: vec![p.real("mode0")],
        past_hub: Vec::new(),
        push: Vec::new(),
    };
    // The runtime starts at the centre, past the hub.
    let mut hub = p.boolean("hub0");
    p.assert("the run starts past the hub", Formula::Bool(hub));
    p.assert(
        "the run starts at the centre of the start region, in the first transition",
        Formula::and(
            rv.x[0]
                .iter()
                .zip(start)
                .map(|(&v, &c)| Term::var(v).eq(Term::num(c)))
                .chain([Term::var(rv.mode[0]).eq(Term::num(0.0))]),
        ),
    );
    let is_mode = |mv: Var, j: usize| Term::var(mv).eq(Term::num(j as f64));
    let violation_at = |pts: &[Vec<Term>], mv: Var| {
        Formula::or(modes.iter().enumerate().map(|(j, md)| {
            Formula::and([
                is_mode(mv, j),
                Formula::or(
                    pts.iter()
                        .flat_map(|x| md.forbidden.iter().map(move |b| in_box_terms(x, b, -depth))),
                ),
            ])
        }))
    };
    let violation = |x: &[Var], mv: Var| violation_at(&[terms(x)], mv);
    let mut alive = p.boolean("alive0");
    p.assert(
        "",
        Formula::Bool(alive).iff(violation(&rv.x[0], rv.mode[0]).not()),
    );
    let mut reached = Vec::new();
    for t in 0..steps {
        let (x, mv) = (rv.x[t].clone(), rv.mode[t]);
        let w = p.reals(&format!("w{t}_"), m);
        let kappa = p.real(format!("kappa{t}"));
        let ur = p.reals(&format!("ur{t}_"), m);
        let next = p.reals(&format!("x{}_", t + 1), n);
        let mnext = p.real(format!("mode{}", t + 1));
        let alive_next = p.boolean(format!("alive{}", t + 1));
        // The runtime's hub rule: the target is `c_g` once the state has
        // been in the hub since the last region entry, or a human pushes
        // (`w = 0` unless pushed), else `c_s`.
        let (push, past) = (p.boolean(format!("push{t}")), p.boolean(format!("past{t}")));
        let mut per_mode = Vec::new();
        for (j, md) in modes.iter().enumerate() {
            let mut fs = vec![
                Formula::or([in_box(&x, &md.from, 0.0), in_box(&x, &md.to, 0.0)]),
                kappa_rules(&x, kappa, &md.forbidden, margin, epsilon, envelope),
            ];
            match kappa_model {
                BmcKappa::Exact => fs.push(outside_band(&x, &md.forbidden, margin, epsilon)),
                // Out of the band unless this step ends the run.
                BmcKappa::ExactButLast => fs.push(Formula::Bool(alive_next).implies(outside_band(
                    &x,
                    &md.forbidden,
                    margin,
                    epsilon,
                ))),
                BmcKappa::Envelope => {}
            }
            let hub_box = md.from.hub();
            fs.push(Formula::Bool(past).iff(Formula::or([
                Formula::Bool(hub),
                Formula::Bool(push),
                in_box(&x, &hub_box, 0.0),
            ])));
            // Where the hub decides, the state is not within rounding of
            // its boundary, so a replay in floating point agrees.
            fs.push(Formula::or([
                Formula::Bool(hub),
                Formula::Bool(push),
                in_box(&x, &hub_box, -BMC_DEPTH),
                in_box(&x, &hub_box, BMC_DEPTH).not(),
            ]));
            fs.push(Formula::Bool(past).implies(Formula::and(nominal(lp, &x, &ur, &md.goal))));
            fs.push(
                Formula::Bool(past)
                    .not()
                    .implies(Formula::and(nominal(lp, &x, &ur, &md.source))),
            );
            let switch = Formula::and([
                in_box(&next, &md.to, 0.0),
                in_box(&next, &md.from, 0.0).not(),
            ]);
            fs.push(Term::var(mnext).eq(Term::ite(
                switch,
                Term::num(j as f64 + 1.0),
                Term::num(j as f64),
            )));
            per_mode.push(is_mode(mv, j).implies(Formula::and(fs)));
        }
        let within = Formula::or((0..modes.len()).map(|j| is_mode(mv, j)));
        let mut fs = vec![within];
        fs.extend(per_mode);
        fs.push(human_bound(&w, kappa, human));
        // `w = κ u_h`: no push moves nothing; a push moves the agent
        // unless κ = 0; without a human there is none.
        fs.push(Formula::Bool(push).not().implies(Formula::and(
            w.iter().map(|&v| Term::var(v).eq(Term::num(0.0))),
        )));
        fs.push(
            Formula::Bool(push).implies(Formula::or(
                std::iter::once(Term::var(kappa).eq(Term::num(0.0)))
                    .chain(w.iter().map(|&v| Term::var(v).eq(Term::num(0.0)).not())),
            )),
        );
        if human <= 0.0 {
            fs.push(Formula::Bool(push).not());
        }
        // A region entry resets the hub.
        let hub_next = p.boolean(format!("hub{}", t + 1));
        fs.push(Formula::Bool(hub_next).iff(Formula::and([
            Formula::Bool(past),
            Term::var(mnext).eq(Term::var(mv)),
        ])));
        fs.extend(successor(lp, &x, &ur, &w, &next));
        p.assert(
            format!("step {t}"),
            Formula::Bool(alive).implies(Formula::and(fs)),
        );
        // Between samples the path is still in mode `mv`.
        let pts = path_points(lp, &x, &ur, &w, &next);
        let between = violation_at(&pts[1..pts.len() - 1], mv);
        let hit = Formula::and([
            Formula::Bool(alive),
            Formula::or([between, violation(&next, mnext)]),
        ]);
        reached.push(hit.clone());
        p.assert(
            "",
            Formula::Bool(alive_next).iff(Formula::and([Formula::Bool(alive), hit.not()])),
        );
        alive = alive_next;
        rv.x.push(next);
        rv.w.push(w);
        rv.kappa.push(kappa);
        rv.mode.push(mnext);
        rv.past_hub.push(past);
        rv.push.push(push);
        hub = hub_next;
    }
    p.assert("some sample enters the forbidden set", Formula::or(reached));
    (p, rv)
}

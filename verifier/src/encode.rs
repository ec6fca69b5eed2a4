//! The encodings of SEMANTICS.md §11 as [`Problem`]s: one sampled step of
//! the mixed-initiative controller (κ-safety), the largest distance from
//! which a step can still be broken (the safe margin), the nominal closed
//! loop of a transition (the corridor), and bounded model checking from the
//! start along the plan (reachability).
//!
//! Every step is `x⁺ = A_d x + B_d (u_r + w)` with `w = κ u_h`: since
//! `|u_h|_∞ ≤ ū` and `κ ∈ [0, 1]`, the products `κ u_h` are exactly the `w`
//! with `|w|_∞ ≤ κ ū`, so the problem stays linear (`u_h = w / κ` is read back
//! from a model). `u_r = sat(K_x x + K_c c_g)` with `K_x = B⁺(−A − k I)`,
//! `K_c = k B⁺`, saturation per component as an `ite`. `d_t` is the ∞-norm
//! distance to the nearest forbidden box, so `d_t ≤ d_s` is "inside some box
//! grown by `d_s`" and `d_t ≥ d_s + ε` is "inside no box grown by `d_s + ε`
//! (open)": both linear.

use crate::smt::{Formula, Objective, Problem, Term, Var};
use nalgebra::DMatrix;

/// An axis-aligned box with the name of its region.
#[derive(Clone, Debug, PartialEq)]
pub struct Bx {
    /// The region's name.
    pub name: String,
    /// Lower corner.
    pub lo: Vec<f64>,
    /// Upper corner.
    pub hi: Vec<f64>,
}

impl Bx {
    /// How deep `x` is inside the box in the ∞-norm (negative outside).
    pub fn depth(&self, x: &[f64]) -> f64 {
        (0..x.len())
            .map(|i| (x[i] - self.lo[i]).min(self.hi[i] - x[i]))
            .fold(f64::INFINITY, f64::min)
    }

    /// The box of `boxes` that `x` lies deepest in, if it lies within `g` of
    /// one: a corner shared by two boxes names the one `x` is strictly
    /// inside, whatever order the boxes come in.
    pub fn deepest<'a>(boxes: &'a [Bx], x: &[f64], g: f64) -> Option<&'a Bx> {
        boxes
            .iter()
            .map(|b| (b, b.depth(x)))
            .filter(|(_, d)| *d >= -g)
            .max_by(|a, b| a.1.total_cmp(&b.1))
            .map(|(b, _)| b)
    }

    /// Whether `x` lies in the closed box grown by `g`.
    pub fn contains(&self, x: &[f64], g: f64) -> bool {
        x.iter()
            .zip(self.lo.iter().zip(&self.hi))
            .all(|(v, (lo, hi))| *v >= lo - g && *v <= hi + g)
    }
}

/// Pieces each sample is first cut into for the continuous path between
/// samples (more while the chords' tolerance exceeds [`PATH_TOLERANCE`]).
pub const PATH_PIECES: usize = 1;
/// The largest distance, relative to the workspace's extent (at least 1),
/// the path may stray from the chords the checks follow before a sample is
/// cut into more pieces.
pub const PATH_TOLERANCE: f64 = 1e-3;
/// Most pieces a refinement cuts a sample into.
pub const MAX_PATH_PIECES: usize = 128;

/// The state `τ` into a sample under a held input:
/// `x(τ) = e^{Aτ} x + ∫_0^τ e^{As} ds B u`.
#[derive(Clone, Debug, PartialEq)]
pub struct SubSample {
    /// `τ ∈ (0, Δt)`.
    pub tau: f64,
    /// `e^{Aτ}`.
    pub ad: DMatrix<f64>,
    /// `∫_0^τ e^{As} ds B`.
    pub bd: DMatrix<f64>,
}

/// The exact zero-order-hold discretisation of `ẋ = A x + B u` at `τ`,
/// from one exponential of `[[A, B], [0, 0]] τ`.
pub fn zoh(a: &DMatrix<f64>, b: &DMatrix<f64>, tau: f64) -> (DMatrix<f64>, DMatrix<f64>) {
    let (n, m) = (a.nrows(), b.ncols());
    let mut aug = DMatrix::zeros(n + m, n + m);
    aug.view_mut((0, 0), (n, n)).copy_from(&(a * tau));
    aug.view_mut((0, n), (n, m)).copy_from(&(b * tau));
    let e = aug.exp();
    (
        e.view((0, 0), (n, n)).into_owned(),
        e.view((0, n), (n, m)).into_owned(),
    )
}

/// The ∞-norm of a matrix (largest absolute row sum).
fn norm_inf(m: &DMatrix<f64>) -> f64 {
    m.row_iter()
        .map(|row| row.iter().map(|v| v.abs()).sum::<f64>())
        .fold(0.0, f64::max)
}

/// The closed loop of a plant sampled at `Δt`, with the continuous path
/// between samples cut into pieces.
#[derive(Clone, Debug, PartialEq)]
pub struct Loop {
    /// The plant's `A`.
    pub a: DMatrix<f64>,
    /// The plant's `B`.
    pub b: DMatrix<f64>,
    /// `e^{AΔt}` (n × n).
    pub ad: DMatrix<f64>,
    /// `∫_0^{Δt} e^{As} ds B` (n × m).
    pub bd: DMatrix<f64>,
    /// `B⁺(−A − k I)` (m × n).
    pub kx: DMatrix<f64>,
    /// `k B⁺` (m × n).
    pub kc: DMatrix<f64>,
    /// The plant's input bound.
    pub u_max: f64,
    /// The sample period.
    pub dt: f64,
    /// The states at `τ_j = j Δt / K`, `0 < j < K`.
    pub sub: Vec<SubSample>,
    /// How far the path strays from the chord of one piece, per unit of
    /// speed at the piece's start: `h²/8 ‖A‖ e^{‖A‖h}` with `h = Δt/K`
    /// (the interpolation error of a path whose acceleration `A ẋ` is at
    /// most `‖A‖ e^{‖A‖h} ‖ẋ(τ_j)‖`). Zero when `A = 0`: the path is then
    /// the chord.
    pub growth: f64,
}

impl Loop {
    /// The sampled loop of `ẋ = A x + B u` under `u = sat(K_x x + K_c c) + w`,
    /// each sample cut into `pieces` for the path between samples.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        a: DMatrix<f64>,
        b: DMatrix<f64>,
        kx: DMatrix<f64>,
        kc: DMatrix<f64>,
        u_max: f64,
        dt: f64,
        pieces: usize,
    ) -> Loop {
        let (ad, bd) = zoh(&a, &b, dt);
        let mut lp = Loop {
            a,
            b,
            ad,
            bd,
            kx,
            kc,
            u_max,
            dt,
            sub: Vec::new(),
            growth: 0.0,
        };
        lp.cut(pieces);
        lp
    }

    /// The same loop with each sample cut into `pieces` (at least 1).
    pub fn refined(&self, pieces: usize) -> Loop {
        let mut lp = self.clone();
        lp.cut(pieces);
        lp
    }

    fn cut(&mut self, pieces: usize) {
        let k = pieces.max(1);
        self.sub = (1..k)
            .map(|j| {
                let tau = self.dt * j as f64 / k as f64;
                let (ad, bd) = zoh(&self.a, &self.b, tau);
                SubSample { tau, ad, bd }
            })
            .collect();
        let h = self.dt / k as f64;
        let na = norm_inf(&self.a);
        self.growth = h * h / 8.0 * na * (na * h).exp();
    }

    /// How far the continuous path may stray from the chords the checks
    /// follow, for states with `|x|_∞ ≤ r` under inputs bounded by `u_max +
    /// human`: [`Loop::growth`] times a bound on the speed `‖A x + B u‖∞`
    /// (zero for `A = 0`, where the path is its chords).
    pub fn path_tolerance(&self, r: f64, human: f64) -> f64 {
        if self.growth == 0.0 {
            return 0.0;
        }
        let u = self.u_max + human;
        let r = r + self.reach(r, human);
        self.growth * (norm_inf(&self.a) * r + norm_inf(&self.b) * u)
    }

    /// Pieces per sample.
    pub fn pieces(&self) -> usize {
        self.sub.len() + 1
    }

    /// State dimension.
    pub fn n(&self) -> usize {
        self.ad.nrows()
    }

    /// Input dimension.
    pub fn m(&self) -> usize {
        self.bd.ncols()
    }

    /// The input of one sample in floating point: `sat(K_x x + K_c c) + w`.
    pub fn input_f64(&self, x: &[f64], goal: &[f64], w: &[f64]) -> Vec<f64> {
        let (n, m) = (self.n(), self.m());
        (0..m)
            .map(|k| {
                (0..n)
                    .map(|j| self.kx[(k, j)] * x[j] + self.kc[(k, j)] * goal[j])
                    .sum::<f64>()
                    .clamp(-self.u_max, self.u_max)
                    + w[k]
            })
            .collect()
    }

    /// One sample in floating point: `x⁺ = A_d x + B_d (sat(K_x x + K_c c)
    /// + w)`, the loop the encodings describe exactly.
    pub fn step_f64(&self, x: &[f64], goal: &[f64], w: &[f64]) -> Vec<f64> {
        let u = self.input_f64(x, goal, w);
        apply(&self.ad, &self.bd, x, &u)
    }

    /// The path of one sample in floating point: `(τ_j, x(τ_j))` for
    /// `j = 1..=K`, the last at `Δt` (the sample).
    pub fn path_f64(&self, x: &[f64], goal: &[f64], w: &[f64]) -> Vec<(f64, Vec<f64>)> {
        let u = self.input_f64(x, goal, w);
        self.sub
            .iter()
            .map(|s| (s.tau, apply(&s.ad, &s.bd, x, &u)))
            .chain([(self.dt, apply(&self.ad, &self.bd, x, &u))])
            .collect()
    }

    /// `‖ẋ‖∞ = ‖A x + B u‖∞` in floating point.
    pub fn speed_f64(&self, x: &[f64], u: &[f64]) -> f64 {
        apply(&self.a, &self.b, x, u)
            .iter()
            .fold(0.0, |acc, v| acc.max(v.abs()))
    }

    /// The largest `|x(τ) − x|_∞` over one sample's path from a state with
    /// `|x|_∞ ≤ r` under inputs bounded by `u_max + human`: a bound on how
    /// far one step can reach.
    pub fn reach(&self, r: f64, human: f64) -> f64 {
        let n = self.n();
        let u = self.u_max + human;
        let at = |ad: &DMatrix<f64>, bd: &DMatrix<f64>| {
            norm_inf(&(ad - DMatrix::identity(n, n))) * r + norm_inf(bd) * u
        };
        let farthest = self
            .sub
            .iter()
            .map(|s| at(&s.ad, &s.bd))
            .fold(at(&self.ad, &self.bd), f64::max);
        let speed = norm_inf(&self.a) * (r + farthest) + norm_inf(&self.b) * u;
        farthest + self.growth * speed * 1.01
    }
}

fn apply(ad: &DMatrix<f64>, bd: &DMatrix<f64>, x: &[f64], u: &[f64]) -> Vec<f64> {
    (0..ad.nrows())
        .map(|i| {
            (0..x.len()).map(|j| ad[(i, j)] * x[j]).sum::<f64>()
                + (0..u.len()).map(|k| bd[(i, k)] * u[k]).sum::<f64>()
        })
        .collect()
}

/// One sampled step of the mixed-initiative controller during a transition.
#[derive(Clone, Debug, PartialEq)]
pub struct Step {
    /// The sampled closed loop.
    pub lp: Loop,
    /// `π_s`.
    pub from: Bx,
    /// `π_g`.
    pub to: Bx,
    /// `c_g`, the nominal controller's target.
    pub goal: Vec<f64>,
    /// The forbidden boxes `O` (also the boxes `d_t` measures to).
    pub forbidden: Vec<Bx>,
    /// `d_s`.
    pub margin: f64,
    /// `ε`.
    pub epsilon: f64,
    /// `ū`, the bound on the human input.
    pub human: f64,
    /// The envelope of the runtime's κ on the band ([`kappa_envelope`]).
    pub envelope: Vec<(f64, f64)>,
    /// Model the runtime's shield: a step whose `x⁺` would be inside `O`
    /// is taken without the human's input, and held if even the nominal
    /// `x⁺` would be. Only the path between samples can then enter `O`,
    /// and "enter" means its interior (on a facet the runtime keeps the
    /// agent in its current region).
    pub shield: bool,
}

/// The variables of one encoded step.
#[derive(Clone, Debug, PartialEq)]
pub struct StepVars {
    /// `x`.
    pub x: Vec<Var>,
    /// `w = κ u_h`.
    pub w: Vec<Var>,
    /// `κ`.
    pub kappa: Var,
    /// `u_r(x)`.
    pub ur: Vec<Var>,
    /// `x⁺`.
    pub next: Vec<Var>,
}

/// `x ∈ b` grown by `g` (closed).
pub fn in_box(x: &[Var], b: &Bx, g: f64) -> Formula {
    in_box_terms(&terms(x), b, g)
}

/// [`in_box`] of terms.
fn in_box_terms(x: &[Term], b: &Bx, g: f64) -> Formula {
    Formula::and(x.iter().enumerate().flat_map(|(i, v)| {
        [
            v.clone().ge(Term::num(b.lo[i] - g)),
            v.clone().le(Term::num(b.hi[i] + g)),
        ]
    }))
}

fn terms(x: &[Var]) -> Vec<Term> {
    x.iter().map(|&v| Term::var(v)).collect()
}

/// The path of one step as terms: `x`, the sub-sample states `x(τ_j)` and
/// `x⁺` (all linear in `x`, `u_r` and `w`).
fn path_points(lp: &Loop, x: &[Var], ur: &[Var], w: &[Var], next: &[Var]) -> Vec<Vec<Term>> {
    let mut pts = vec![terms(x)];
    for s in &lp.sub {
        pts.push(
            (0..lp.n())
                .map(|i| {
                    let coeffs = (0..lp.n()).map(|j| (s.ad[(i, j)], x[j])).chain(
                        (0..lp.m()).flat_map(|k| [(s.bd[(i, k)], ur[k]), (s.bd[(i, k)], w[k])]),
                    );
                    Term::lin(coeffs, 0.0)
                })
                .collect(),
        );
    }
    pts.push(terms(next));
    pts
}

/// Some piece's chord (the segment between consecutive states of the
/// path) has a bounding box that meets the interior of a box of `boxes`:
/// for `A = 0` the path is that chord, so this over-approximates "the path
/// enters one of them" soundly; for `A ≠ 0` the path strays from its chords
/// by at most [`Loop::growth`] times its speed (reported as a tolerance).
/// On a facet the runtime keeps the agent in its current region, so only
/// interiors count.
///
/// With `closed`, the closed boxes: their supremum is attained, which an
/// optimisation needs.
fn path_meets(pts: &[Vec<Term>], boxes: &[Bx], closed: bool) -> Formula {
    Formula::or((0..pts.len() - 1).flat_map(|j| {
        boxes.iter().map(move |b| {
            let (p, q) = (&pts[j], &pts[j + 1]);
            Formula::and((0..p.len()).flat_map(move |i| {
                let below = move |t: &Term| {
                    let hi = Term::num(b.hi[i]);
                    if closed {
                        t.clone().le(hi)
                    } else {
                        t.clone().lt(hi)
                    }
                };
                let above = move |t: &Term| {
                    let lo = Term::num(b.lo[i]);
                    if closed {
                        t.clone().ge(lo)
                    } else {
                        t.clone().gt(lo)
                    }
                };
                [
                    Formula::or([below(&p[i]), below(&q[i])]),
                    Formula::or([above(&p[i]), above(&q[i])]),
                ]
            }))
        })
    }))
}

/// Some state of the path after `x` (a sub-sample or `x⁺`) lies `depth`
/// inside a box of `boxes`: a real entry.
fn path_point_in(pts: &[Vec<Term>], boxes: &[Bx], depth: f64) -> Formula {
    Formula::or(
        pts[1..]
            .iter()
            .flat_map(|p| boxes.iter().map(move |b| in_box_terms(p, b, -depth))),
    )
}

/// Some piece's chord has a bounding box that reaches outside `a ∪ b`: a
/// point `q` of it in neither (one `q` per piece).
fn path_leaves(p: &mut Problem, pts: &[Vec<Term>], a: &Bx, b: &Bx) -> Formula {
    let n = pts[0].len();
    Formula::or(
        (0..pts.len() - 1)
            .map(|j| {
                let q = p.reals(&format!("q{j}_"), n);
                let (s, t) = (&pts[j], &pts[j + 1]);
                let hull = (0..n).flat_map(|i| {
                    let lo = |e: &Term| Term::var(q[i]).ge(e.clone());
                    let hi = |e: &Term| Term::var(q[i]).le(e.clone());
                    [
                        Formula::or([lo(&s[i]), lo(&t[i])]),
                        Formula::or([hi(&s[i]), hi(&t[i])]),
                    ]
                });
                Formula::and(hull.chain([in_box(&q, a, 0.0).not(), in_box(&q, b, 0.0).not()]))
            })
            .collect::<Vec<_>>(),
    )
}

/// `x` in the interior of `b` grown by `g`.
pub fn in_open_box(x: &[Var], b: &Bx, g: f64) -> Formula {
    Formula::and(x.iter().enumerate().flat_map(|(i, &v)| {
        [
            Term::var(v).gt(Term::num(b.lo[i] - g)),
            Term::var(v).lt(Term::num(b.hi[i] + g)),
        ]
    }))
}

/// `x` at least `d` (a term) from `b` in the ∞-norm, outside it.
fn clear_of(x: &[Var], b: &Bx, d: Var) -> Formula {
    Formula::or(x.iter().enumerate().flat_map(|(i, &v)| {
        [
            // x_i ≤ lo_i − d
            Term::lin([(1.0, v), (1.0, d)], 0.0).le(Term::num(b.lo[i])),
            // x_i ≥ hi_i + d
            Term::lin([(1.0, v), (-1.0, d)], 0.0).ge(Term::num(b.hi[i])),
        ]
    }))
}

/// `x ∈ π_s ∪ π_g`, `x ∉ O`.
fn domain(s: &Step, x: &[Var]) -> Formula {
    Formula::and(
        std::iter::once(Formula::or([
            in_box(x, &s.from, 0.0),
            in_box(x, &s.to, 0.0),
        ]))
        .chain(s.forbidden.iter().map(|b| in_box(x, b, 0.0).not())),
    )
}

/// Pieces the band `d_s < d_t < d_s + ε` is first cut into for the
/// envelope of the runtime's κ.
pub const KAPPA_PIECES: usize = 8;
/// Most pieces a refinement cuts the band into.
pub const MAX_KAPPA_PIECES: usize = 512;

/// Thresholds `(z, κ(z))` inside the band at which the runtime's κ (eq. 6,
/// [`missionc_runtime::mixed::kappa`]) takes the values `i / pieces`
/// (found by bisection; κ rises monotonically from 0 at `d_s` to 1 at
/// `d_s + ε`). Since κ is monotone, `d_t ≤ z ⇒ κ ≤ κ(z)` and `d_t ≥ z ⇒
/// κ ≥ κ(z)`: a sound envelope, within `1 / pieces` of κ.
pub fn kappa_envelope(margin: f64, epsilon: f64, pieces: usize) -> Vec<(f64, f64)> {
    let kappa = |d: f64| missionc_runtime::mixed::kappa(d, margin, epsilon);
    let mut out: Vec<(f64, f64)> = (1..pieces)
        .filter_map(|i| {
            let want = i as f64 / pieces as f64;
            let (mut lo, mut hi) = (margin, margin + epsilon);
            for _ in 0..100 {
                let mid = 0.5 * (lo + hi);
                if kappa(mid) < want {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            (hi > margin && hi < margin + epsilon).then(|| (hi, kappa(hi)))
        })
        .collect();
    out.dedup_by(|a, b| a.0 == b.0);
    out
}

/// `κ ∈ [0, 1]`, `d_t ≤ d_s ⇒ κ = 0`, `d_t ≥ d_s + ε ⇒ κ = 1`, and for each
/// threshold `(z, k)` of `envelope`, `d_t ≤ z ⇒ κ ≤ k` and `d_t ≥ z ⇒ κ ≥
/// k`.
pub fn kappa_rules(
    x: &[Var],
    kappa: Var,
    forbidden: &[Bx],
    margin: f64,
    epsilon: f64,
    envelope: &[(f64, f64)],
) -> Formula {
    let k = Term::var(kappa);
    let near = Formula::or(forbidden.iter().map(|b| in_box(x, b, margin)));
    let not_far = Formula::or(
        forbidden
            .iter()
            .map(|b| in_open_box(x, b, margin + epsilon)),
    );
    let mut fs = vec![
        k.clone().ge(Term::num(0.0)),
        k.clone().le(Term::num(1.0)),
        near.implies(k.clone().eq(Term::num(0.0))),
        not_far.not().implies(k.clone().eq(Term::num(1.0))),
    ];
    for &(z, kz) in envelope {
        let within = Formula::or(forbidden.iter().map(|b| in_box(x, b, z)));
        let beyond = Formula::or(forbidden.iter().map(|b| in_open_box(x, b, z))).not();
        fs.push(within.implies(k.clone().le(Term::num(kz))));
        fs.push(beyond.implies(k.clone().ge(Term::num(kz))));
    }
    Formula::and(fs)
}

/// `d_t ≤ d_s ∨ d_t ≥ d_s + ε`: outside the band where κ is strictly
/// between 0 and 1.
pub fn outside_band(x: &[Var], forbidden: &[Bx], margin: f64, epsilon: f64) -> Formula {
    let near = Formula::or(forbidden.iter().map(|b| in_box(x, b, margin)));
    let not_far = Formula::or(
        forbidden
            .iter()
            .map(|b| in_open_box(x, b, margin + epsilon)),
    );
    Formula::or([near, not_far.not()])
}

/// `|w|_∞ ≤ κ ū`.
fn human_bound(w: &[Var], kappa: Var, human: f64) -> Formula {
    Formula::and(w.iter().flat_map(|&v| {
        [
            Term::lin([(1.0, v), (human, kappa)], 0.0).ge(Term::num(0.0)),
            Term::lin([(1.0, v), (-human, kappa)], 0.0).le(Term::num(0.0)),
        ]
    }))
}

/// `sat(v)` per component, exactly.
fn saturate(v: Term, u_max: f64) -> Term {
    Term::ite(
        v.clone().ge(Term::num(u_max)),
        Term::num(u_max),
        Term::ite(v.clone().le(Term::num(-u_max)), Term::num(-u_max), v),
    )
}

/// `K_x[k] · x` plus an offset term.
fn row(lp: &Loop, k: usize, x: &[Var], offset: f64) -> Term {
    Term::lin((0..x.len()).map(|j| (lp.kx[(k, j)], x[j])), offset)
}

/// `ur = sat(K_x x + K_c c)`, one equation per input.
fn nominal(lp: &Loop, x: &[Var], ur: &[Var], goal: &[f64]) -> Vec<Formula> {
    ur.iter()
        .enumerate()
        .map(|(k, &u)| {
            let offset: f64 = (0..lp.n()).map(|j| lp.kc[(k, j)] * goal[j]).sum();
            Term::var(u).eq(saturate(row(lp, k, x, offset), lp.u_max))
        })
        .collect()
}

/// `ur = sat(K_x x + K_c c)` and `next = A_d x + B_d (ur + w)`.
fn dynamics(lp: &Loop, x: &[Var], ur: &[Var], w: &[Var], next: &[Var], goal: &[f64]) -> Formula {
    let mut fs = nominal(lp, x, ur, goal);
    fs.extend(successor(lp, x, ur, w, next));
    Formula::and(fs)
}

/// `next = A_d x + B_d (ur + w)`, one equation per component.
fn successor(lp: &Loop, x: &[Var], ur: &[Var], w: &[Var], next: &[Var]) -> Vec<Formula> {
    (0..lp.n())
        .map(|i| {
            let terms = (0..lp.n())
                .map(|j| (lp.ad[(i, j)], x[j]))
                .chain((0..lp.m()).flat_map(|k| [(lp.bd[(i, k)], ur[k]), (lp.bd[(i, k)], w[k])]));
            Term::var(next[i]).eq(Term::lin(terms, 0.0))
        })
        .collect()
}

fn declare_step(p: &mut Problem, lp: &Loop) -> StepVars {
    StepVars {
        x: p.reals("x", lp.n()),
        w: p.reals("w", lp.m()),
        kappa: p.real("kappa"),
        ur: p.reals("ur", lp.m()),
        next: p.reals("next", lp.n()),
    }
}

/// What a step problem asks of the path from `x`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Target {
    /// The enclosure of the continuous path meets `O` (any forbidden box):
    /// unsat proves that no point of the path enters it.
    Any,
    /// A sub-sample state or `x⁺` is [`BMC_DEPTH`] inside `O`: a real entry.
    Point,
    /// A sub-sample state or `x⁺` at least `depth` inside forbidden box
    /// `i`, `x` at least `depth` clear of every forbidden box, and `depth`
    /// maximised: a counterexample that survives rounding.
    Deep(usize),
}

/// κ-safety of one step (§11): sat iff some `x ∈ π_s ∪ π_g \ O`, admissible
/// `κ` and `|u_h|_∞ ≤ ū` send the path of the sample (its enclosure, for
/// [`Target::Any`]) into `O`. `exact_kappa` keeps `x` out of
/// the band `d_s < d_t < d_s + ε`, where the runtime's κ is strictly between
/// 0 and 1: κ is then exactly the runtime's.
pub fn kappa_step(
    s: &Step,
    title: &str,
    target: Target,
    exact_kappa: bool,
) -> (Problem, StepVars, Option<Var>) {
    let mut p = Problem::new(title);
    let v = declare_step(&mut p, &s.lp);
    p.assert(
        "x in the transition's regions, outside the forbidden set",
        domain(s, &v.x),
    );
    p.assert(
        "kappa: 0 within d_s of the forbidden set, 1 beyond d_s + eps, within the runtime's envelope between",
        kappa_rules(&v.x, v.kappa, &s.forbidden, s.margin, s.epsilon, &s.envelope),
    );
    if exact_kappa {
        p.assert(
            "x outside the band d_s < d_t < d_s + eps: kappa is 0 or 1",
            outside_band(&v.x, &s.forbidden, s.margin, s.epsilon),
        );
    }
    p.assert(
        "w = kappa u_h with |u_h| <= human u_max",
        human_bound(&v.w, v.kappa, s.human),
    );
    p.assert(
        "u_r = sat(K_x x + K_c c_g); next = A_d x + B_d (u_r + w)",
        dynamics(&s.lp, &v.x, &v.ur, &v.w, &v.next, &s.goal),
    );
    let pts = path_points(&s.lp, &v.x, &v.ur, &v.w, &v.next);
    if s.shield {
        shielded(&mut p, s, &v, &pts, target);
        return (p, v, None);
    }
    let depth = match target {
        Target::Any => {
            p.assert(
                "a chord of the path meets the forbidden set",
                path_meets(&pts, &s.forbidden, false),
            );
            None
        }
        Target::Point => {
            p.assert(
                "a state of the path is inside the forbidden set",
                path_point_in(&pts, &s.forbidden, BMC_DEPTH),
            );
            None
        }
        Target::Deep(i) => {
            let d = p.real("depth");
            let b = &s.forbidden[i];
            let inside = pts[1..].iter().map(|pt| {
                Formula::and((0..s.lp.n()).flat_map(|j| {
                    [
                        pt[j].clone().minus(Term::var(d)).ge(Term::num(b.lo[j])),
                        pt[j].clone().plus(Term::var(d)).le(Term::num(b.hi[j])),
                    ]
                }))
            });
            p.assert(
                format!("a state of the path at least depth inside {}", b.name),
                Formula::or(inside),
            );
            p.assert(
                "x at least depth clear of the forbidden set",
                Formula::and(s.forbidden.iter().map(|b| clear_of(&v.x, b, d))),
            );
            p.assert("", Term::var(d).ge(Term::num(0.0)));
            p.assert("", Term::var(d).le(Term::num(1.0)));
            p.objective = Some(Objective::Maximize(Term::var(d)));
            Some(d)
        }
    };
    (p, v, depth)
}

/// The step the shield lets through enters `O` between samples: either the
/// step with the human's input, whose `x⁺` is not inside `O`, or the
/// nominal one (the shield's fallback), whose `x⁺` is not inside `O`
/// either (otherwise the runtime holds). [`Target::Deep`] is taken as
/// [`Target::Point`].
fn shielded(p: &mut Problem, s: &Step, v: &StepVars, pts: &[Vec<Term>], target: Target) {
    let m = s.lp.m();
    let zero = p.reals("zero", m);
    let nom = p.reals("nominal_next", s.lp.n());
    p.assert(
        "the shield's fallback: next without the human's input",
        Formula::and(
            zero.iter()
                .map(|&z| Term::var(z).eq(Term::num(0.0)))
                .chain(successor(&s.lp, &v.x, &v.ur, &zero, &nom)),
        ),
    );
    let npts = path_points(&s.lp, &v.x, &v.ur, &zero, &nom);
    let outside =
        |x: &[Var]| Formula::and(s.forbidden.iter().map(|b| in_open_box(x, b, 0.0).not()));
    let enters = |pts: &[Vec<Term>]| match target {
        Target::Any => path_meets(pts, &s.forbidden, false),
        _ => path_point_in(pts, &s.forbidden, BMC_DEPTH),
    };
    let with_human = enters(pts);
    let without = enters(&npts);
    p.assert(
        "the step the shield lets through enters the forbidden set between samples",
        Formula::or([
            Formula::and([outside(&v.next), with_human]),
            Formula::and([outside(&nom), without]),
        ]),
    );
}

/// The nominal controller alone (`κ = 0`): sat iff from some `x ∈ π_s ∪
/// π_g \ O` the path of one sample (a sub-sample state or `x⁺`) enters
/// `O` without any human input, which no margin can fix.
pub fn nominal_step(s: &Step, title: &str) -> (Problem, StepVars) {
    let mut p = Problem::new(title);
    let v = declare_step(&mut p, &s.lp);
    p.assert(
        "x in the transition's regions, outside the forbidden set",
        domain(s, &v.x),
    );
    p.assert("no human input", Term::var(v.kappa).eq(Term::num(0.0)));
    p.assert(
        "",
        Formula::and(v.w.iter().map(|&w| Term::var(w).eq(Term::num(0.0)))),
    );
    p.assert(
        "u_r = sat(K_x x + K_c c_g); next = A_d x + B_d u_r",
        dynamics(&s.lp, &v.x, &v.ur, &v.w, &v.next, &s.goal),
    );
    let pts = path_points(&s.lp, &v.x, &v.ur, &v.w, &v.next);
    p.assert(
        "a state of the path is inside the forbidden set",
        path_point_in(&pts, &s.forbidden, BMC_DEPTH),
    );
    (p, v)
}

/// The safe margin: the largest `d_t(x)` from which the path of one step
/// with the full human authority (`κ = 1`) still meets `O` (its enclosure). Every margin at or above it
/// makes the step safe, since `κ > 0` needs `d_t > d_s`.
pub fn margin_problem(s: &Step, title: &str) -> (Problem, StepVars, Var) {
    let mut p = Problem::new(title);
    let v = declare_step(&mut p, &s.lp);
    let d = p.real("dist");
    p.assert(
        "x in the transition's regions, outside the forbidden set",
        domain(s, &v.x),
    );
    p.assert("full authority", Term::var(v.kappa).eq(Term::num(1.0)));
    p.assert("", human_bound(&v.w, v.kappa, s.human));
    p.assert("", dynamics(&s.lp, &v.x, &v.ur, &v.w, &v.next, &s.goal));
    let pts = path_points(&s.lp, &v.x, &v.ur, &v.w, &v.next);
    p.assert(
        "a chord of the path meets the closed forbidden set",
        path_meets(&pts, &s.forbidden, true),
    );
    p.assert(
        "dist <= d_t(x)",
        Formula::and(s.forbidden.iter().map(|b| clear_of(&v.x, b, d))),
    );
    let span = s
        .from
        .lo
        .iter()
        .chain(&s.from.hi)
        .chain(&s.to.lo)
        .chain(&s.to.hi)
        .fold(0.0_f64, |a, v| a.max(v.abs()));
    p.assert("", Term::var(d).ge(Term::num(0.0)));
    p.assert("bounded", Term::var(d).le(Term::num(4.0 * span + 1.0)));
    p.objective = Some(Objective::Maximize(Term::var(d)));
    (p, v, d)
}

/// One nominal step whose continuous path (its enclosure) leaves `π_s ∪
/// π_g` from inside it: unsat proves that the union is invariant under the
/// nominal closed loop (so no trajectory leaves it, between samples or
/// after any number of them).
pub fn corridor_step(lp: &Loop, from: &Bx, to: &Bx, goal: &[f64], title: &str) -> Problem {
    let mut p = Problem::new(title);
    let v = declare_step(&mut p, lp);
    p.assert(
        "x in the transition's regions",
        Formula::or([in_box(&v.x, from, 0.0), in_box(&v.x, to, 0.0)]),
    );
    p.assert(
        "no human input",
        Formula::and(v.w.iter().map(|&w| Term::var(w).eq(Term::num(0.0)))),
    );
    p.assert("", Term::var(v.kappa).eq(Term::num(0.0)));
    p.assert("", dynamics(lp, &v.x, &v.ur, &v.w, &v.next, goal));
    let pts = path_points(lp, &v.x, &v.ur, &v.w, &v.next);
    let leaves = path_leaves(&mut p, &pts, from, to);
    p.assert("a chord of the path leaves them", leaves);
    p
}

/// The nominal closed loop of a transition from `start` for `steps` samples:
/// sat iff some sample leaves `π_s ∪ π_g`. The states are `states[t]`.
pub fn corridor(
    lp: &Loop,
    from: &Bx,
    to: &Bx,
    goal: &[f64],
    start: &[f64],
    steps: usize,
    title: &str,
) -> (Problem, Vec<Vec<Var>>) {
    let mut p = Problem::new(title);
    let (n, m) = (lp.n(), lp.m());
    let mut xs = vec![p.reals("x0_", n)];
    p.assert(
        "the closed loop starts at the centre of the source region",
        Formula::and(
            xs[0]
                .iter()
                .zip(start)
                .map(|(&v, &c)| Term::var(v).eq(Term::num(c))),
        ),
    );
    let zero: Vec<Var> = p.reals("zero", m);
    p.assert(
        "",
        Formula::and(zero.iter().map(|&w| Term::var(w).eq(Term::num(0.0)))),
    );
    for t in 0..steps {
        let ur = p.reals(&format!("ur{t}_"), m);
        let next = p.reals(&format!("x{}_", t + 1), n);
        p.assert("", dynamics(lp, &xs[t], &ur, &zero, &next, goal));
        xs.push(next);
    }
    p.assert(
        "some sample leaves the source and target regions",
        Formula::or(
            xs.iter()
                .map(|x| Formula::or([in_box(x, from, 0.0), in_box(x, to, 0.0)]).not()),
        ),
    );
    (p, xs)
}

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
}

/// Bounded model checking (§11): from `start`, following the transitions
/// `modes` in order (the controller targets `modes[j].goal` until the state
/// is in `modes[j].to` and out of `modes[j].from`), with any admissible κ and
/// human input, can the state enter the current forbidden set within
/// `steps` samples? Runs that leave the current transition's regions
/// elsewhere (where the runtime would re-plan) are not followed.
///
/// With `exact_kappa`, no sample may lie in the band `d_s < d_t < d_s + ε`,
/// so κ is 0 or 1 exactly as the runtime computes it, and the violation
/// must be `depth` inside a box: such a run replays in floating point.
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
    exact_kappa: bool,
    title: &str,
) -> (Problem, RunVars) {
    let depth = if exact_kappa { BMC_DEPTH } else { 0.0 };
    let mut p = Problem::new(title);
    let (n, m) = (lp.n(), lp.m());
    let mut rv = RunVars {
        x: vec![p.reals("x0_", n)],
        w: Vec::new(),
        kappa: Vec::new(),
        mode: vec![p.real("mode0")],
    };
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
        let mut per_mode = Vec::new();
        for (j, md) in modes.iter().enumerate() {
            let mut fs = vec![
                Formula::or([in_box(&x, &md.from, 0.0), in_box(&x, &md.to, 0.0)]),
                kappa_rules(&x, kappa, &md.forbidden, margin, epsilon, envelope),
            ];
            if exact_kappa {
                fs.push(outside_band(&x, &md.forbidden, margin, epsilon));
            }
            fs.extend(nominal(lp, &x, &ur, &md.goal));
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
        let alive_next = p.boolean(format!("alive{}", t + 1));
        p.assert(
            "",
            Formula::Bool(alive_next).iff(Formula::and([Formula::Bool(alive), hit.not()])),
        );
        alive = alive_next;
        rv.x.push(next);
        rv.w.push(w);
        rv.kappa.push(kappa);
        rv.mode.push(mnext);
    }
    p.assert("some sample enters the forbidden set", Formula::or(reached));
    (p, rv)
}

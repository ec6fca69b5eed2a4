//! The sampled closed loop of a plant: the exact zero-order hold at `Δt` and at the sub-samples between, and how far the path strays from its chords.

use super::*;

/// Pieces each sample is first cut into for the continuous path between
/// samples (more while the chords' tolerance exceeds [`PATH_TOLERANCE`]).
pub const PATH_PIECES: usize = 1;

/// The largest distance, relative to the workspace's extent (at least 1),
/// the path may stray from the chords the checks follow before a sample is
/// cut into more pieces.
pub const PATH_TOLERANCE: f64 = 1e-3;

pub use missionc_diagnostics::limits::MAX_PATH_PIECES;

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
pub(crate) fn norm_inf(m: &DMatrix<f64>) -> f64 {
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

    /// Whether the path between samples is its chords (`A = 0`): a
    /// [`Target::Segment`](super::Target::Segment) problem is then exact.
    pub fn exact_chords(&self) -> bool {
        self.a.iter().all(|v| *v == 0.0)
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

pub(crate) fn apply(ad: &DMatrix<f64>, bd: &DMatrix<f64>, x: &[f64], u: &[f64]) -> Vec<f64> {
    (0..ad.nrows())
        .map(|i| {
            (0..x.len()).map(|j| ad[(i, j)] * x[j]).sum::<f64>()
                + (0..u.len()).map(|k| bd[(i, k)] * u[k]).sum::<f64>()
        })
        .collect()
}

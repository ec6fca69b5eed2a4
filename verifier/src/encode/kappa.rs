//! κ as linear constraints: its rules as box membership, the sound envelope of the runtime's κ on the band, and the human's bound.

use super::*;

/// Pieces the band `d_s < d_t < d_s + ε` is first cut into for the
/// envelope of the runtime's κ.
pub const KAPPA_PIECES: usize = 8;

pub use missionc_diagnostics::limits::MAX_KAPPA_PIECES;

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
    // d_t measures to forbidden regions, not to the space outside them.
    let measured: Vec<Bx> = forbidden.iter().filter(|b| !b.outside).cloned().collect();
    let forbidden = &measured[..];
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
    let measured: Vec<Bx> = forbidden.iter().filter(|b| !b.outside).cloned().collect();
    let forbidden = &measured[..];
    let near = Formula::or(forbidden.iter().map(|b| in_box(x, b, margin)));
    let not_far = Formula::or(
        forbidden
            .iter()
            .map(|b| in_open_box(x, b, margin + epsilon)),
    );
    Formula::or([near, not_far.not()])
}

/// `|w|_∞ ≤ κ ū`.
pub(crate) fn human_bound(w: &[Var], kappa: Var, human: f64) -> Formula {
    Formula::and(w.iter().flat_map(|&v| {
        [
            Term::lin([(1.0, v), (human, kappa)], 0.0).ge(Term::num(0.0)),
            Term::lin([(1.0, v), (-human, kappa)], 0.0).le(Term::num(0.0)),
        ]
    }))
}

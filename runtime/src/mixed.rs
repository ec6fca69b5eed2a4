//! Mixed-initiative control (SEMANTICS.md §10, eqs. 5-6):
//! `u = u_r + κ(x, Π) u_h` with
//! `κ = ρ(d_t − d_s) / (ρ(d_t − d_s) + ρ(ε + d_s − d_t))`, `ρ(s) = e^{−1/s}` for
//! `s > 0` and 0 otherwise, and `d_t` the ∞-norm distance from `x` to the
//! nearest box of a `Q_T^t` state that can still be reached in time.

use missionc_compiler::model::Region;
use nalgebra::DVector;

/// `ρ(s) = e^{−1/s}` for `s > 0`, else 0.
pub fn rho(s: f64) -> f64 {
    if s > 0.0 {
        (-1.0 / s).exp()
    } else {
        0.0
    }
}

/// `κ(d_t)` of eq. 6: 0 when `d_t ≤ d_s`, 1 when `d_t ≥ d_s + ε`, smooth
/// between. `ε > 0` (checked by `check`).
pub fn kappa(d_t: f64, margin: f64, epsilon: f64) -> f64 {
    let (a, b) = (rho(d_t - margin), rho(epsilon + margin - d_t));
    if a + b == 0.0 {
        // Only when both arguments are ≤ 0, impossible for ε > 0.
        return 0.0;
    }
    a / (a + b)
}

/// ∞-norm distance from `x` to a closed box (0 inside).
pub fn box_distance(r: &Region, x: &DVector<f64>) -> f64 {
    x.iter()
        .zip(r.min.iter().zip(&r.max))
        .map(|(v, (lo, hi))| (lo - v).max(v - hi).max(0.0))
        .fold(0.0, f64::max)
}

/// ∞-norm distance between the boxes `[lo1, hi1]` and `[lo2, hi2]` (0 when
/// they touch or overlap).
pub fn box_gap(lo1: &[f64], hi1: &[f64], lo2: &[f64], hi2: &[f64]) -> f64 {
    (0..lo1.len())
        .map(|i| (lo2[i] - hi1[i]).max(lo1[i] - hi2[i]).max(0.0))
        .fold(0.0, f64::max)
}

/// `d_t = min dist(x, (q, t))` over the `Q_T^t` states (§10): the distance to
/// the box of `q`'s region if it can still be entered in time (`t_0 +
/// d(π_0, π_q) > t`, given here as `reachable_by`), else ∞.
pub fn d_t<'a>(x: &DVector<f64>, forbidden: impl IntoIterator<Item = (&'a Region, bool)>) -> f64 {
    forbidden
        .into_iter()
        .filter(|(_, counts)| *counts)
        .map(|(r, _)| box_distance(r, x))
        .fold(f64::INFINITY, f64::min)
}

#[cfg(test)]
mod tests {
    use super::*;
    use missionc_diagnostics::Span;

    #[test]
    fn kappa_is_zero_inside_the_margin_one_outside_and_monotone_between() {
        let (ds, eps) = (0.05, 0.02);
        assert_eq!(kappa(0.0, ds, eps), 0.0);
        assert_eq!(kappa(ds, ds, eps), 0.0);
        assert_eq!(kappa(ds + eps, ds, eps), 1.0);
        assert_eq!(kappa(1.0, ds, eps), 1.0);
        assert_eq!(kappa(f64::INFINITY, ds, eps), 1.0);
        // Non-decreasing across the band; with ε = 0.02 the step is sharp (ρ
        // underflows away from the middle), strictly inside (0, 1) near it.
        let mut last = 0.0;
        for i in 1..100 {
            let k = kappa(ds + eps * i as f64 / 100.0, ds, eps);
            assert!(k >= last && (0.0..=1.0).contains(&k), "{i}: {k}");
            if (45..=55).contains(&i) {
                assert!(k > 0.0 && k < 1.0 && k > last, "{i}: {k}");
            }
            last = k;
        }
        // Symmetric around the middle of the band.
        assert!((kappa(ds + eps / 2.0, ds, eps) - 0.5).abs() < 1e-12);
    }

    #[test]
    fn distances_to_boxes_use_the_infinity_norm() {
        let r = Region {
            name: "r".into(),
            min: vec![0.0, 0.0],
            max: vec![1.0, 1.0],
            labels: vec![],
            span: Span::default(),
        };
        assert_eq!(box_distance(&r, &DVector::from_vec(vec![0.5, 0.5])), 0.0);
        assert_eq!(box_distance(&r, &DVector::from_vec(vec![1.5, 0.5])), 0.5);
        assert_eq!(box_distance(&r, &DVector::from_vec(vec![1.3, -0.4])), 0.4);
        let far = Region {
            max: vec![3.0, 3.0],
            min: vec![2.0, 2.0],
            ..r.clone()
        };
        let x = DVector::from_vec(vec![1.2, 0.5]);
        assert!((d_t(&x, [(&r, true), (&far, true)]) - 0.2).abs() < 1e-12);
        // A state that can no longer be entered in time does not count.
        assert!((d_t(&x, [(&r, false), (&far, true)]) - 1.5).abs() < 1e-12);
        assert_eq!(d_t(&x, []), f64::INFINITY);
    }
}

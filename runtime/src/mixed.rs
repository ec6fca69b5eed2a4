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
///
/// Between, `κ = 1 / (1 + e^{1/a − 1/b})` with `a = d_t − d_s` and `b = ε +
/// d_s − d_t`, the same value as `ρ(a) / (ρ(a) + ρ(b))` without its
/// underflow: for `ε` below about 1/370 both `ρ` underflow to 0 in the
/// middle of the band, where eq. 6 is 1/2.
pub fn kappa(d_t: f64, margin: f64, epsilon: f64) -> f64 {
    let (a, b) = (d_t - margin, epsilon + margin - d_t);
    if a <= 0.0 {
        return 0.0;
    }
    if b <= 0.0 {
        return 1.0;
    }
    let e = 1.0 / a - 1.0 / b;
    if e > 745.0 {
        0.0
    } else {
        1.0 / (1.0 + e.exp())
    }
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
pub fn d_t<'a>(
    x: &DVector<f64>,
    forbidden: impl IntoIterator<Item = (&'a Region<'a>, bool)>,
) -> f64 {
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
        // Eq. 6 as written, where it does not underflow.
        for i in 1..100 {
            let d = ds + eps * i as f64 / 100.0;
            let (a, b) = (rho(d - ds), rho(eps + ds - d));
            assert!((kappa(d, ds, eps) - a / (a + b)).abs() < 1e-12, "{i}");
        }
    }

    #[test]
    fn kappa_does_not_underflow_in_a_narrow_band() {
        // ε = 0.001: ρ underflows at the middle of the band (e^{-2000}), yet
        // κ is 1/2 there, monotone and within (0, 1) around it.
        let (ds, eps) = (0.1, 0.001);
        assert!((kappa(ds + eps / 2.0, ds, eps) - 0.5).abs() < 1e-12);
        let mut last = 0.0;
        for i in 0..=1000 {
            let k = kappa(ds + eps * i as f64 / 1000.0, ds, eps);
            assert!(k >= last && (0.0..=1.0).contains(&k), "{i}: {k}");
            last = k;
        }
        // Near the middle, 1 / (1 + e^{1/a - 1/b}) with 1/a - 1/b = -/+ 8.
        let e8 = 1.0 / (1.0 + 8.0_f64.exp());
        assert!(
            (kappa(ds + 0.499 * eps, ds, eps) - e8).abs() < 1e-3,
            "{}",
            kappa(ds + 0.499 * eps, ds, eps)
        );
        assert!(kappa(ds + 0.45 * eps, ds, eps) > 0.0);
        assert_eq!(kappa(ds + eps, ds, eps), 1.0);
    }

    #[test]
    fn distances_to_boxes_use_the_infinity_norm() {
        let r = Region {
            name: "r".into(),
            min: [0.0, 0.0].into_iter().collect(),
            max: [1.0, 1.0].into_iter().collect(),
            labels: &[],
            span: Span::default(),
        };
        assert_eq!(box_distance(&r, &DVector::from_vec(vec![0.5, 0.5])), 0.0);
        assert_eq!(box_distance(&r, &DVector::from_vec(vec![1.5, 0.5])), 0.5);
        assert_eq!(box_distance(&r, &DVector::from_vec(vec![1.3, -0.4])), 0.4);
        let far = Region {
            max: [3.0, 3.0].into_iter().collect(),
            min: [2.0, 2.0].into_iter().collect(),
            ..r.clone()
        };
        let x = DVector::from_vec(vec![1.2, 0.5]);
        assert!((d_t(&x, [(&r, true), (&far, true)]) - 0.2).abs() < 1e-12);
        // A state that can no longer be entered in time does not count.
        assert!((d_t(&x, [(&r, false), (&far, true)]) - 1.5).abs() < 1e-12);
        assert_eq!(d_t(&x, []), f64::INFINITY);
    }
}

//! `ẋ = A x + B u` under a zero-order hold, `x⁺ = A_d x + B_d u` with
//! `A_d = e^{AΔt}`, `B_d = ∫_0^{Δt} e^{As} ds B`, and region membership. The
//! discretisation lives in `missionc_compiler::timing`, so the transition
//! system's durations and the runtime integrate the same loop.

use missionc_compiler::model::{CheckedMission, RegionId};
use nalgebra::DVector;

pub use missionc_compiler::timing::{inside, Discretised};

/// The region whose box contains `x` (boxes are closed; on a shared facet the
/// first declared wins). A linear scan: the runtime asks about the current
/// and next region first and only falls back to this.
pub fn locate(m: &CheckedMission, x: &DVector<f64>) -> Option<RegionId> {
    m.regions.locate(x.as_slice())
}

#[cfg(test)]
mod tests {
    use super::*;
    use missionc_compiler::model::Dynamics;
    use missionc_diagnostics::Span;
    use nalgebra::DMatrix;

    fn plant(a: &[f64], b: &[f64], n: usize) -> Dynamics {
        let m = b.len() / n;
        Dynamics {
            name: "p".into(),
            a: DMatrix::from_row_slice(n, n, a),
            b: DMatrix::from_row_slice(n, m, b),
            u_max: 1.0,
            gain: 1.0,
            span: Span::default(),
        }
    }

    #[test]
    fn scalar_plant_matches_the_closed_form() {
        // ẋ = a x + b u: A_d = e^{a dt}, B_d = (e^{a dt} − 1) / a · b.
        let (a, b, dt) = (2.0f64, 3.0f64, 0.1f64);
        let d = Discretised::new(&plant(&[a], &[b], 1), dt);
        assert!((d.ad[(0, 0)] - (a * dt).exp()).abs() < 1e-12);
        assert!((d.bd[(0, 0)] - ((a * dt).exp() - 1.0) / a * b).abs() < 1e-12);
        // A = 0: A_d = I, B_d = B dt.
        let z = Discretised::new(&plant(&[0.0, 0.0, 0.0, 0.0], &[1.0, 0.0, 0.0, 1.0], 2), 0.5);
        assert!((&z.ad - DMatrix::identity(2, 2)).amax() < 1e-12);
        assert!((&z.bd - DMatrix::identity(2, 2) * 0.5).amax() < 1e-12);
    }

    #[test]
    fn the_case_study_plant_agrees_with_fine_rk4() {
        // ẋ = [[1, 1], [0, 2]] x + u with a constant input over one sample.
        let p = plant(&[1.0, 1.0, 0.0, 2.0], &[1.0, 0.0, 0.0, 1.0], 2);
        let d = Discretised::new(&p, 0.05);
        let x0 = DVector::from_vec(vec![0.3, -0.2]);
        let u = DVector::from_vec(vec![0.7, -1.1]);
        let f = |x: &DVector<f64>| &p.a * x + &p.b * &u;
        let (mut x, h) = (x0.clone(), 0.05 / 1000.0);
        for _ in 0..1000 {
            let k1 = f(&x);
            let k2 = f(&(&x + &k1 * (h / 2.0)));
            let k3 = f(&(&x + &k2 * (h / 2.0)));
            let k4 = f(&(&x + &k3 * h));
            x += (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (h / 6.0);
        }
        assert!((d.step(&x0, &u) - x).amax() < 1e-12);
    }
}

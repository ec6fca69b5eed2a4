#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic, missing_docs)]
//! The runtime's hub rule in `verify`: from entering a region until it
//! passes the region's hub, and whenever it waits there, the runtime's
//! controller heads for the centre of the region it is in, not of the next
//! one. A proof must cover both targets.
//!
//! The mission (single integrator, `A = 0`, `B = I`, gain `k = 2`, `dt =
//! 0.05`, `d_s = 0.1`, `ε = 0.01`):
//!
//! ```text
//!   y 1.0–2.0  wall (red)   x 0–1
//!   y 0.0–1.0  dock (start) x 0–1     bay (goal) x 1–2, y 0–0.5
//! ```
//!
//! A yard of plain regions around keeps the space outside every region
//! (which breaks the hard part too) beyond a step's reach.
//!
//! From `y = 1 − d` (`d_t = d`, the wall is above) a push `ū` upward gives
//! `y⁺ = 1 − d + dt (k (c_y − 1 + d) + κ(d) ū)`, which reaches the wall iff
//! `κ(d) ū ≥ 18 d + 2 (1 − c_y)`. Towards the bay's centre `c_y = 0.25`;
//! towards the dock's own centre `c_y = 0.5`, a weaker pull away from the
//! wall. So the threshold is `ū*_s = min_d (18 d + 1) / κ(d)` with the
//! hub, and `ū*_g = min_d (18 d + 1.5) / κ(d)` without it: a human of
//! `1.02 ū*_s < ū*_g` breaks the step only while the agent heads for the
//! dock's centre.

use missionc_compiler::model::CheckedMission;
use missionc_verifier::solver::Z3;
use missionc_verifier::{verify, Kind, Options, Replay, Status};

fn mission(human: f64) -> CheckedMission {
    let text = format!(
        "mission hub;
region dock = box [0, 0] .. [1, 1];
region bay = box [1, 0] .. [2, 0.5];
region wall = box [0, 1] .. [1, 2];
region yard_w = box [-1, -1] .. [0, 2];
region yard_s = box [0, -1] .. [2, 0];
region yard_e = box [2, -1] .. [3, 2];
region yard_n = box [1, 0.5] .. [2, 2];
label red = wall;
label green = bay;
dynamics cart {{ A = [[0, 0], [0, 0]]; B = [[1, 0], [0, 1]]; u_max = 10.0; gain = 2.0; }}
agent rover {{
  dynamics cart; start dock;
  hard: G !red; soft: F <= 4 green;
  kappa {{ margin = 0.1; epsilon = 0.01; }}
  human {{ u_max = {human}; }}
}}
simulation {{ dt = 0.05; horizon = 4.0; }}
"
    );
    let c = missionc_compiler::check(&text);
    c.mission.unwrap_or_else(|| panic!("{:?}", c.diagnostics))
}

/// Eq. 6 written out: `ρ(s) = e^{−1/s}`, `κ = ρ(a) / (ρ(a) + ρ(b))`, in
/// the form `1 / (1 + e^{1/a − 1/b})` that does not underflow.
fn kappa(d: f64) -> f64 {
    let (a, b) = (d - 0.1, 0.11 - d);
    if a <= 0.0 {
        0.0
    } else if b <= 0.0 {
        1.0
    } else {
        1.0 / (1.0 + (1.0 / a - 1.0 / b).exp())
    }
}

/// `min_d (18 d + c) / κ(d)` on a fine grid of `d > d_s`.
fn threshold(c: f64) -> f64 {
    (1..=400_000)
        .map(|i| 0.1 + 0.4 * i as f64 / 400_000.0)
        .map(|d| (18.0 * d + c) / kappa(d))
        .fold(f64::INFINITY, f64::min)
}

fn step_status(m: &CheckedMission) -> Status {
    let r = verify(m, &Options::default(), &Z3::default());
    r[0].checks
        .iter()
        .find(|c| c.kind == Kind::KappaSafety && c.plan_step == Some(0))
        .unwrap()
        .status
        .clone()
}

#[test]
fn a_step_that_breaks_only_towards_the_source_centre_is_not_proved() {
    let (star_s, star_g) = (threshold(1.0), threshold(1.5));
    assert!(star_s > 2.8 && star_s < 3.0, "{star_s}");
    assert!(star_g > 1.05 * star_s, "{star_s} {star_g}");
    // Below both thresholds the step is proved.
    assert_eq!(step_status(&mission(0.98 * star_s)), Status::Proved);
    // Between them only the hub phase (or a wait) breaks it: a model that
    // heads for the bay's centre from anywhere would prove this.
    let human = 1.02 * star_s;
    let w = match step_status(&mission(human)) {
        Status::Step(w) | Status::Unknown(_, Some(w)) => w,
        other => panic!("{other:?}"),
    };
    assert!(w.before_hub, "{w:?}");
    assert_eq!(w.enters, "wall");
    assert_eq!(w.replay, Replay::Confirmed, "{w:?}");
    // The witness, replayed by hand towards the dock's centre (0.5, 0.5).
    let (x, y) = (w.x[0], w.x[1]);
    assert!((0.0..=1.0).contains(&x) && (0.0..1.0).contains(&y), "{w:?}");
    let d = 1.0 - y;
    let k = kappa(d);
    assert!(w.u_h.iter().all(|u| u.abs() <= human + 1e-9), "{w:?}");
    let x1 = x + 0.05 * (2.0 * (0.5 - x) + k * w.u_h[0]);
    let y1 = y + 0.05 * (2.0 * (0.5 - y) + k * w.u_h[1]);
    assert!(
        y1 > 1.0 && (0.0..1.0).contains(&x1),
        "({x1}, {y1}) from {w:?}"
    );
    // Towards the bay's centre the same state and input stay out.
    let y1_g = y + 0.05 * (2.0 * (0.25 - y) + k * w.u_h[1]);
    assert!(y1_g < 1.0, "{y1_g}");
}

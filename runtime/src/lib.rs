//! The embedded multi-agent runtime (SEMANTICS.md §7-§10).
//!
//! So far: the exact zero-order-hold discretisation of the agents' dynamics
//! ([`dynamics`]) and region membership of a continuous state. The
//! simulation loop, mixed-initiative control, simulated humans and collision
//! avoidance are issue 6; the verifier (issue 7) uses the same
//! discretisation.

pub mod dynamics;

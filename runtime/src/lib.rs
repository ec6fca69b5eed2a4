//! The embedded multi-agent runtime (SEMANTICS.md §7-§10).
//!
//! So far: the exact zero-order-hold discretisation of the agents' dynamics
//! and region membership of a continuous state ([`dynamics`]), and the
//! mixed-initiative weight `κ` of eq. 6 with its distance `d_t` ([`mixed`]).
//! The simulation loop, simulated humans and collision avoidance are issue
//! 6; the verifier (issue 7) uses the same discretisation and `κ`.

pub mod cover;
pub mod dynamics;
pub mod mixed;
pub mod sim;

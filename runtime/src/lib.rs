//! The embedded multi-agent runtime (SEMANTICS.md §7-§10): dynamics,
//! mixed-initiative control, simulated humans, collision avoidance.
//!
//! Not built yet: issue 6. The crate exists so that the workspace has the
//! layout of `ARCHITECTURE.md`; it exports nothing.

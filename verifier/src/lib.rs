//! The z3 verifier (SEMANTICS.md §11): κ-safety of the mixed-initiative
//! controller, reachability of counterexamples, plan certificates.
//!
//! Not built yet: issue 7. The crate exists so that the workspace has the
//! layout of `ARCHITECTURE.md`; it exports nothing.

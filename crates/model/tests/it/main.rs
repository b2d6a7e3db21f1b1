//! The checker's diagnostics, the reference evaluator, and robustness on damaged specs. One test binary for the crate, so that linking costs once.

mod diagnostics;
mod eval;
mod robust;

//! The analysis on the case study, each check on small specs, and its properties against the reference evaluator. One test binary for the crate, so that linking costs once.

mod common;

mod case_study;
mod checks;
mod props;

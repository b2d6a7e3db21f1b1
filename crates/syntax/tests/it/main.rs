//! The parser on every construct, and on damaged input. One test binary for the crate, so that linking costs once.

mod parse;
mod robust;

//! The command line end to end: every command on the case study and on bad input. One test binary for the crate, so that linking costs once.

mod common;

mod analysis;
mod architecture;
mod batch;
mod cli;
mod demo;
mod events;
mod history;
mod live;
mod monitor;
mod plan;
mod predict;
mod ros2;
mod uncertainty;

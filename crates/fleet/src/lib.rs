//! Fleet scale: a week of a test fleet's recordings monitored on one machine.
//!
//! - [`inputs`] turns files, directories (walked) and glob patterns into the drives to
//!   monitor: JSON Lines, CSV, `.mcap` bags and rosbag2 directories, in a stable order.
//! - [`run`] monitors them in parallel on a rayon pool, in chunks, and hands the results
//!   back in input order, so that the output is the same whatever the number of jobs
//!   and memory does not grow with the number of drives.
//! - [`table`] writes the results as Parquet through the Arrow crates: one table of
//!   events (a row per event, typed columns) and one of drives.
//!
//! A drive that fails (unreadable, a damaged bag, a mapping that does not fit) is a
//! result with its reason; the others go on.

pub mod inputs;
pub mod run;
pub mod table;

pub use inputs::{discover, Input, InputKind};
pub use run::{Batch, Drive, Maps, MapsError};

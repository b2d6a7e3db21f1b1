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

/// The most threads a batch takes per core of the machine. Drives are CPU-bound, so
/// more threads than cores only add their cost: each holds a monitor, its buffers and
/// its share of a chunk (eight drives per thread), and 5,000 of them made one drive take
/// 30 s.
pub const JOBS_PER_CORE: usize = 4;

/// The threads of a batch asked for `requested` threads (`None`: one per core) on a
/// machine of `cores` cores: at most [`JOBS_PER_CORE`] per core, and at least one.
/// Second, what was asked for, when it was lowered.
pub fn jobs(requested: Option<usize>, cores: usize) -> (usize, Option<usize>) {
    let cores = cores.max(1);
    let most = JOBS_PER_CORE.saturating_mul(cores);
    match requested {
        None => (cores, None),
        Some(n) if n > most => (most, Some(n)),
        Some(n) => (n.max(1), None),
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn jobs_are_bounded_by_the_cores() {
        assert_eq!(super::jobs(None, 2), (2, None));
        assert_eq!(super::jobs(Some(3), 2), (3, None));
        assert_eq!(super::jobs(Some(8), 2), (8, None));
        assert_eq!(super::jobs(Some(5000), 2), (8, Some(5000)));
        assert_eq!(super::jobs(Some(usize::MAX), 0), (4, Some(usize::MAX)));
        assert_eq!(super::jobs(Some(0), 16), (1, None));
    }
}

//! The explanation history (MAB-EX's explanation history over TSC contexts): which
//! explanations were shown in which situation, and what the vehicle then did, kept in an
//! SQLite file across drives.
//!
//! - [`Store`] opens (creates, migrates) a history file; [`Recorder`] records one drive
//!   into it from the monitor's events, and annotates each `enter` event with its
//!   [`Recurrence`](tscx_monitor::Recurrence) and the [`Presentation`] the [`Policy`]
//!   chooses.
//! - [`keys`] reads a context's key values (its distances and speeds) from its clauses,
//!   and the bands that make two situations similar.
//! - [`query`] answers the global questions: drives, events, one explanation, and the
//!   summary with a sentence generated per explanation.
//! - [`schema`] is the versioned schema; `docs/history.md` documents it.
//!
//! A writer thread commits the rows every half second on a connection of its own (WAL,
//! `synchronous=NORMAL`): SQLite's work stays off the monitor's thread, a process
//! killed mid-drive loses at most its last half second, and two processes may write
//! the same file.

mod store;

pub mod keys;
pub mod query;
pub mod schema;
pub mod table;

pub use keys::{BandError, Bands, Keys};
pub use store::{DriveInfo, Policy, Recorder, Store};
pub use tscx_monitor::Presentation;

/// What can go wrong with a history file.
#[derive(Debug)]
pub enum Error {
    /// SQLite refused: the file is damaged, locked too long, or cannot be written.
    Sqlite {
        /// The file.
        path: String,
        /// SQLite's message.
        message: String,
        /// The file is not an SQLite database, or its pages are damaged.
        damaged: bool,
    },
    /// An SQLite database of another program.
    NotHistory {
        /// The file.
        path: String,
    },
    /// Written by a newer tscx.
    Newer {
        /// The file.
        path: String,
        /// Its schema version.
        found: i32,
        /// The newest this build reads.
        supported: i32,
    },
    /// A query was asked of a file that does not exist.
    Missing {
        /// The file.
        path: String,
    },
    /// A query was asked of an empty file, which is no history yet.
    Empty {
        /// The file.
        path: String,
    },
    /// A query named something the history does not hold.
    Unknown {
        /// What was asked for, and what there is.
        message: String,
    },
}

impl Error {
    pub(crate) fn sqlite(path: &str, e: rusqlite::Error) -> Error {
        use rusqlite::ErrorCode;
        let damaged = matches!(
            e.sqlite_error_code(),
            Some(ErrorCode::NotADatabase) | Some(ErrorCode::DatabaseCorrupt)
        );
        Error::Sqlite {
            path: path.to_string(),
            message: e.to_string(),
            damaged,
        }
    }
}

impl std::fmt::Display for Error {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Error::Sqlite {
                path,
                message,
                damaged: true,
            } => write!(
                f,
                "{path}: the history is damaged or not an SQLite file ({message}); its drives cannot be read: record into a new file"
            ),
            Error::Sqlite { path, message, .. } => write!(f, "{path}: {message}"),
            Error::NotHistory { path } => write!(
                f,
                "{path}: an SQLite database, but not a tscx explanation history; name a new file or a history"
            ),
            Error::Newer {
                path,
                found,
                supported,
            } => write!(
                f,
                "{path}: written by a newer tscx (schema version {found}; this one reads versions up to {supported}): update tscx to read it"
            ),
            Error::Missing { path } => write!(f, "{path}: no such history file"),
            Error::Empty { path } => write!(
                f,
                "{path}: an empty file, not an explanation history (recording into it with --history makes it one)"
            ),
            Error::Unknown { message } => f.write_str(message),
        }
    }
}

impl std::error::Error for Error {}

/// Seconds since the Unix epoch, now.
pub(crate) fn unix_now() -> f64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0.0, |d| d.as_secs_f64())
}

/// A Unix time as RFC 3339 in UTC, to the second (`2026-12-16T14:00:00Z`).
pub fn rfc3339(unix: f64) -> String {
    let secs = unix.floor() as i64;
    let (days, rem) = (secs.div_euclid(86_400), secs.rem_euclid(86_400));
    // Civil from days (Howard Hinnant's algorithm).
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + i64::from(m <= 2);
    format!(
        "{y:04}-{m:02}-{d:02}T{:02}:{:02}:{:02}Z",
        rem / 3600,
        rem % 3600 / 60,
        rem % 60
    )
}

#[cfg(test)]
mod tests {
    #[test]
    fn rfc3339_of_known_instants() {
        assert_eq!(super::rfc3339(0.0), "1970-01-01T00:00:00Z");
        assert_eq!(super::rfc3339(951_782_400.0), "2000-02-29T00:00:00Z");
        assert_eq!(super::rfc3339(1_797_433_200.5), "2026-12-16T15:00:00Z");
    }
}

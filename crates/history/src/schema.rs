//! The schema, its versions and the migrations between them.
//!
//! A history file is an SQLite database whose `application_id` is [`APPLICATION_ID`] and
//! whose `user_version` is its schema version. Version `n` is made by running
//! `MIGRATIONS[0..n]` in order; a file of an older version is brought up to date in one
//! transaction when it is opened, and a file of a newer version is refused.

use rusqlite::Connection;

use crate::Error;

/// `TSCX` in ASCII: tells a history from any other SQLite file.
pub const APPLICATION_ID: i32 = 0x5453_4358;

/// The schema version this build writes.
pub const VERSION: i32 = MIGRATIONS.len() as i32;

/// Each migration takes the schema from its index's version to the next.
pub const MIGRATIONS: [&str; 2] = [V1, V2];

/// Version 1: drives, explanations shown, outcomes and uncovered stretches.
const V1: &str = "
CREATE TABLE drive (
  id INTEGER PRIMARY KEY,
  source TEXT NOT NULL,
  started TEXT NOT NULL,
  spec_name TEXT NOT NULL,
  spec_hash TEXT NOT NULL,
  params TEXT NOT NULL,
  options TEXT NOT NULL,
  frames INTEGER NOT NULL DEFAULT 0,
  t_first REAL,
  t_last REAL,
  finished TEXT
);
CREATE TABLE shown (
  id INTEGER PRIMARY KEY,
  drive INTEGER NOT NULL REFERENCES drive(id),
  explanation TEXT NOT NULL,
  context TEXT NOT NULL,
  entered REAL NOT NULL,
  left REAL,
  binding TEXT NOT NULL
);
CREATE TABLE outcome (
  id INTEGER PRIMARY KEY,
  drive INTEGER NOT NULL REFERENCES drive(id),
  shown INTEGER REFERENCES shown(id),
  explanation TEXT NOT NULL,
  t REAL,
  manoeuvre TEXT,
  kind TEXT NOT NULL CHECK (kind IN ('expectable', 'unexpectable', 'none')),
  lead_time REAL,
  onset REAL
);
CREATE TABLE uncovered (
  id INTEGER PRIMARY KEY,
  drive INTEGER NOT NULL REFERENCES drive(id),
  start REAL NOT NULL,
  end REAL
);
";

/// Version 2: drive numbers reserved from a sequence (so that a drive's row can wait
/// for the next commit with its number known), the situation's key values and band at entry, the form it was presented
/// in, the occurrence clock (of drives and of what they showed), certain outcomes,
/// unknown stretches, and the catalogue of each spec's explanations (so that a summary
/// can name what never happened).
const V2: &str = "
ALTER TABLE drive ADD COLUMN clock REAL;
UPDATE drive SET clock = unixepoch(started);
ALTER TABLE shown ADD COLUMN key_values TEXT NOT NULL DEFAULT '{}';
ALTER TABLE shown ADD COLUMN band TEXT NOT NULL DEFAULT '';
ALTER TABLE shown ADD COLUMN presentation TEXT NOT NULL DEFAULT 'full'
  CHECK (presentation IN ('full', 'short', 'suppressed'));
ALTER TABLE shown ADD COLUMN at REAL;
UPDATE shown SET at = (
  SELECT d.clock + shown.entered - coalesce(d.t_first, shown.entered)
  FROM drive d WHERE d.id = shown.drive
);
ALTER TABLE outcome ADD COLUMN certain INTEGER;
ALTER TABLE uncovered ADD COLUMN unknown INTEGER NOT NULL DEFAULT 0;
CREATE TABLE catalogue (
  spec_hash TEXT NOT NULL,
  explanation TEXT NOT NULL,
  context TEXT NOT NULL,
  description TEXT,
  expectable TEXT NOT NULL,
  unexpectable TEXT NOT NULL,
  PRIMARY KEY (spec_hash, explanation)
);
CREATE INDEX shown_by_band ON shown(explanation, band);
CREATE TABLE drive_sequence (next INTEGER NOT NULL);
INSERT INTO drive_sequence SELECT coalesce(max(id), 0) + 1 FROM drive;
";

/// Bring the open file's schema to [`VERSION`]: create it in an empty file, migrate an
/// older one, refuse a newer one or a database that is not a history.
pub(crate) fn migrate(conn: &mut Connection, path: &str) -> Result<(), Error> {
    let tx = conn
        .transaction_with_behavior(rusqlite::TransactionBehavior::Immediate)
        .map_err(|e| Error::sqlite(path, e))?;
    let app: i32 = tx
        .query_row("PRAGMA application_id", [], |r| r.get(0))
        .map_err(|e| Error::sqlite(path, e))?;
    let version: i32 = tx
        .query_row("PRAGMA user_version", [], |r| r.get(0))
        .map_err(|e| Error::sqlite(path, e))?;
    let tables: i64 = tx
        .query_row("SELECT count(*) FROM sqlite_schema", [], |r| r.get(0))
        .map_err(|e| Error::sqlite(path, e))?;
    if app != APPLICATION_ID && !(app == 0 && tables == 0) {
        return Err(Error::NotHistory {
            path: path.to_string(),
        });
    }
    if version > VERSION {
        return Err(Error::Newer {
            path: path.to_string(),
            found: version,
            supported: VERSION,
        });
    }
    for (i, step) in MIGRATIONS.iter().enumerate().skip(version.max(0) as usize) {
        tx.execute_batch(step).map_err(|e| Error::sqlite(path, e))?;
        tx.pragma_update(None, "user_version", i as i32 + 1)
            .map_err(|e| Error::sqlite(path, e))?;
    }
    tx.pragma_update(None, "application_id", APPLICATION_ID)
        .map_err(|e| Error::sqlite(path, e))?;
    tx.commit().map_err(|e| Error::sqlite(path, e))
}

/// Create a file at schema version `version` (1 ≤ version ≤ [`VERSION`]) without
/// migrating it further: for tests of the migrations, and for tools that must write an
/// older history.
pub fn create_at_version(path: &str, version: i32) -> Result<(), Error> {
    let conn = Connection::open(path).map_err(|e| Error::sqlite(path, e))?;
    let upto = version.clamp(1, VERSION) as usize;
    for step in &MIGRATIONS[..upto] {
        conn.execute_batch(step)
            .map_err(|e| Error::sqlite(path, e))?;
    }
    conn.pragma_update(None, "user_version", upto as i32)
        .map_err(|e| Error::sqlite(path, e))?;
    conn.pragma_update(None, "application_id", APPLICATION_ID)
        .map_err(|e| Error::sqlite(path, e))
}

//! Opening a history, recording a drive into it, and the presentation policy.

use std::collections::HashMap;
use std::sync::mpsc;
use std::time::Duration;

use rusqlite::{params, Connection, OpenFlags};
use serde_json::json;
use tscx_model::layout::{Layout, SlotFrame};
use tscx_model::Model;
use tscx_monitor::{Event, Kind, OutcomeKind, Presentation, Recurrence};

use crate::keys::{Bands, Keys};
use crate::{schema, unix_now, Error};

/// The writer commits at least this often; rows reach it in the step that made them.
const FLUSH_EVERY: Duration = Duration::from_millis(500);

/// How a recurring explanation is presented: in full the first `full_first` times in a
/// similar situation, then short; suppressed when it repeats within `suppress_within`
/// seconds of its last occurrence (the first occurrence is always in full).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Policy {
    /// How many occurrences are shown in full.
    pub full_first: u64,
    /// Seconds within which a repetition is not shown again.
    pub suppress_within: f64,
}

impl Default for Policy {
    fn default() -> Policy {
        Policy {
            full_first: 1,
            suppress_within: 30.0,
        }
    }
}

impl Policy {
    /// The form of an occurrence with `before` similar ones before it, the last `ago`
    /// seconds ago.
    pub fn decide(&self, before: u64, ago: Option<f64>) -> Presentation {
        match ago {
            None => Presentation::Full,
            _ if before == 0 => Presentation::Full,
            Some(a) if a <= self.suppress_within => Presentation::Suppressed,
            _ if before < self.full_first => Presentation::Full,
            _ => Presentation::Short,
        }
    }
}

/// What is known of a drive when it starts.
#[derive(Clone, Debug)]
pub struct DriveInfo {
    /// Where its frames come from: a file, `simulator:SCENARIO`, `ros2:live`.
    pub source: String,
    /// The spec's name (its file name without directories and `.tsc`).
    pub spec_name: String,
    /// The spec's text, hashed to tell its versions apart.
    pub spec_text: String,
    /// The monitor's options and anything else worth keeping, as JSON.
    pub options: serde_json::Value,
}

/// The last occurrence of an explanation in a band, and how many there were.
#[derive(Clone, Debug)]
struct Occurrences {
    count: u64,
    last: Option<Last>,
}

#[derive(Clone, Debug)]
struct Last {
    drive: i64,
    t: f64,
    at: f64,
    /// This process's id of the row, while it may still get its outcome.
    local: Option<u64>,
    then: Option<(OutcomeKind, Option<String>)>,
}

/// A row not yet committed.
#[derive(Debug)]
enum Pending {
    Drive {
        id: i64,
        source: String,
        started: String,
        spec_name: String,
        spec_hash: String,
        params: String,
        options: String,
        clock: f64,
    },
    Catalogue {
        spec_hash: String,
        explanation: String,
        context: String,
        description: Option<String>,
        expectable: String,
        unexpectable: String,
    },
    Shown {
        local: u64,
        drive: i64,
        explanation: String,
        context: String,
        entered: f64,
        binding: String,
        key_values: String,
        band: String,
        presentation: Presentation,
        at: f64,
    },
    Left {
        local: u64,
        t: f64,
    },
    Outcome {
        drive: i64,
        shown: Option<u64>,
        explanation: String,
        t: Option<f64>,
        manoeuvre: Option<String>,
        kind: OutcomeKind,
        lead_time: Option<f64>,
        onset: Option<f64>,
        certain: Option<bool>,
    },
    Uncovered {
        local: u64,
        drive: i64,
        start: f64,
        unknown: bool,
    },
    Covered {
        local: u64,
        end: f64,
    },
    Progress {
        drive: i64,
        frames: u64,
        t_first: Option<f64>,
        t_last: Option<f64>,
        finished: Option<String>,
    },
}

/// An open history file.
pub struct Store {
    conn: Connection,
    path: String,
    pending: Vec<Pending>,
    writer: Option<Writer>,
    next_local: u64,
    /// By `spec \0 explanation \0 band`: loaded from the file when first asked, then
    /// kept up to date with this process's own occurrences.
    occurrences: HashMap<String, Occurrences>,
    /// The key being looked up, reused.
    key: String,
    /// Spec hashes whose catalogue this process has written.
    catalogued: std::collections::HashSet<String>,
    /// Where the occurrence clock stands after this process's last drive.
    clock_end: f64,
    /// Drive numbers reserved and not yet used: `ids.0..ids.1`.
    ids: (i64, i64),
    /// How many the next reservation takes.
    block: i64,
    /// The last spec's text and its hash.
    spec_hash: Option<(String, String)>,
}

/// How long a writer waits for another's lock before it gives up.
const BUSY: Duration = Duration::from_secs(10);

fn configure(conn: &Connection, path: &str) -> Result<(), Error> {
    conn.busy_timeout(BUSY)
        .map_err(|e| Error::sqlite(path, e))?;
    // WAL: readers and one writer at a time never block each other, and a killed
    // writer leaves its committed transactions intact; NORMAL syncs at checkpoints.
    // Switching a new file to it takes an exclusive lock for which SQLite does not call
    // the busy handler, so while another process opens the same new file it is retried
    // here; once one has switched, the mode is the file's and the others find it set.
    let started = std::time::Instant::now();
    let mode: String = loop {
        match conn.query_row("PRAGMA journal_mode=WAL", [], |r| r.get(0)) {
            Err(rusqlite::Error::SqliteFailure(f, _))
                if f.code == rusqlite::ErrorCode::DatabaseBusy && started.elapsed() < BUSY =>
            {
                std::thread::sleep(Duration::from_millis(2));
            }
            other => break other.map_err(|e| Error::sqlite(path, e))?,
        }
    };
    if !mode.eq_ignore_ascii_case("wal") {
        return Err(Error::Sqlite {
            path: path.to_string(),
            message: format!("cannot use write-ahead logging here (journal mode {mode})"),
            damaged: false,
        });
    }
    conn.pragma_update(None, "synchronous", "NORMAL")
        .map_err(|e| Error::sqlite(path, e))?;
    conn.pragma_update(None, "foreign_keys", "ON")
        .map_err(|e| Error::sqlite(path, e))
}

/// `path` as an SQLite URI (`file:…`, with what a URI reserves percent-encoded) with
/// `query` after it.
fn uri(path: &str, query: &str) -> String {
    let mut out = String::from("file:");
    for b in path.bytes() {
        if b.is_ascii_alphanumeric() || b"/-_.~".contains(&b) {
            out.push(char::from(b));
        } else {
            out.push_str(&format!("%{b:02X}"));
        }
    }
    out.push('?');
    out.push_str(query);
    out
}

/// What a file holds, read without changing it: its `application_id`, `user_version`
/// and number of schema objects.
struct Inspected {
    conn: Connection,
    application_id: i32,
    version: i32,
    tables: i64,
}

/// Open `path` read-only and read what it is. Where SQLite cannot keep a WAL file's
/// shared memory beside it (a read-only mount), the file is read as immutable: then
/// nobody can be writing it.
fn inspect(path: &str) -> Result<Inspected, Error> {
    let flags = OpenFlags::SQLITE_OPEN_READ_ONLY
        | OpenFlags::SQLITE_OPEN_URI
        | OpenFlags::SQLITE_OPEN_NO_MUTEX;
    let read = |conn: Connection| -> Result<Inspected, rusqlite::Error> {
        conn.busy_timeout(BUSY)?;
        let application_id = conn.query_row("PRAGMA application_id", [], |r| r.get(0))?;
        let version = conn.query_row("PRAGMA user_version", [], |r| r.get(0))?;
        let tables = conn.query_row("SELECT count(*) FROM sqlite_schema", [], |r| r.get(0))?;
        Ok(Inspected {
            conn,
            application_id,
            version,
            tables,
        })
    };
    let open = |query: &str| Connection::open_with_flags(uri(path, query), flags).and_then(read);
    let cannot_open = |r: &Result<Inspected, rusqlite::Error>| matches!(r, Err(e) if e.sqlite_error_code() == Some(rusqlite::ErrorCode::CannotOpen));
    let mut found = open("mode=ro");
    if cannot_open(&found) {
        if unwritable(path) {
            // Nobody can write it: read it as it is, without the WAL's shared memory.
            found = open("mode=ro&immutable=1");
        } else {
            // A writer that is creating the file (switching it to WAL) has not made its
            // shared memory yet: wait for it, as for a lock. Reading it as immutable now
            // would read pages half written.
            let started = std::time::Instant::now();
            while cannot_open(&found) && started.elapsed() < BUSY {
                std::thread::sleep(Duration::from_millis(2));
                found = open("mode=ro");
            }
        }
    }
    found.map_err(|e| Error::sqlite(path, e))
}

/// Whether this process cannot write `path` at all (a read-only file system, or no
/// permission): then no WAL shared memory can be made beside it by us. Opening it for
/// writing changes nothing in it.
fn unwritable(path: &str) -> bool {
    match std::fs::OpenOptions::new().write(true).open(path) {
        Ok(_) => false,
        Err(e) => matches!(
            e.kind(),
            std::io::ErrorKind::ReadOnlyFilesystem | std::io::ErrorKind::PermissionDenied
        ),
    }
}

impl Inspected {
    /// Refuse what is not a history tscx can read: a database of another program (an
    /// empty database may become a history only if `empty_ok`), or a newer schema.
    fn check(&self, path: &str, empty_ok: bool) -> Result<(), Error> {
        let empty = self.application_id == 0 && self.tables == 0;
        if self.application_id != schema::APPLICATION_ID && !(empty_ok && empty) {
            return Err(Error::NotHistory {
                path: path.to_string(),
            });
        }
        if self.version > schema::VERSION {
            return Err(Error::Newer {
                path: path.to_string(),
                found: self.version,
                supported: schema::VERSION,
            });
        }
        Ok(())
    }
}

impl Store {
    /// Open `path` for recording, creating it when it does not exist and migrating an
    /// older schema. An existing file is inspected read-only first: one that is not a
    /// history (or an empty database) is refused unchanged.
    pub fn open(path: &str) -> Result<Store, Error> {
        if std::fs::metadata(path).is_ok_and(|m| m.len() > 0) {
            inspect(path)?.check(path, true)?;
        }
        Store::open_with(path, true)
    }

    /// Open an existing history for queries, read-only: nothing in the file changes,
    /// and a history on a read-only file system can be asked. A file that is empty, or
    /// not a history, is refused unchanged. Only a history of an older schema is opened
    /// for writing, to be migrated, since a query reads the current one.
    pub fn open_existing(path: &str) -> Result<Store, Error> {
        match std::fs::metadata(path) {
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
                return Err(Error::Missing {
                    path: path.to_string(),
                })
            }
            Ok(m) if m.len() == 0 => {
                return Err(Error::Empty {
                    path: path.to_string(),
                })
            }
            _ => {}
        }
        let found = inspect(path)?;
        found.check(path, false)?;
        if found.version < schema::VERSION {
            drop(found);
            return Store::open_with(path, false);
        }
        Ok(Store::with(found.conn, path, None))
    }

    fn with(conn: Connection, path: &str, writer: Option<Writer>) -> Store {
        Store {
            conn,
            path: path.to_string(),
            pending: Vec::new(),
            writer,
            next_local: 0,
            occurrences: HashMap::new(),
            key: String::new(),
            catalogued: Default::default(),
            clock_end: f64::NEG_INFINITY,
            ids: (0, 0),
            block: 1,
            spec_hash: None,
        }
    }

    fn open_with(path: &str, create: bool) -> Result<Store, Error> {
        let mut flags = OpenFlags::SQLITE_OPEN_READ_WRITE | OpenFlags::SQLITE_OPEN_NO_MUTEX;
        if create {
            flags |= OpenFlags::SQLITE_OPEN_CREATE;
        }
        let mut conn =
            Connection::open_with_flags(path, flags).map_err(|e| Error::sqlite(path, e))?;
        configure(&conn, path)?;
        schema::migrate(&mut conn, path)?;
        let writer = Writer::start(path)?;
        Ok(Store::with(conn, path, Some(writer)))
    }

    /// The file's path.
    pub fn path(&self) -> &str {
        &self.path
    }

    pub(crate) fn conn(&self) -> &Connection {
        &self.conn
    }

    pub(crate) fn err(&self, e: rusqlite::Error) -> Error {
        Error::sqlite(&self.path, e)
    }

    fn local(&mut self) -> u64 {
        self.next_local += 1;
        self.next_local
    }

    /// Hand the pending rows to the writer, which commits them within half a second.
    fn hand_over(&mut self) {
        if self.pending.is_empty() {
            return;
        }
        if let Some(w) = &self.writer {
            if let Ok(mut g) = w.shared.0.lock() {
                g.rows.append(&mut self.pending);
            }
        }
    }

    /// Commit every pending row now, and report what went wrong with any commit since
    /// the last flush.
    pub fn flush(&mut self) -> Result<(), Error> {
        self.hand_over();
        let gone = Error::Sqlite {
            path: self.path.clone(),
            message: "the history's writer stopped".into(),
            damaged: false,
        };
        let Some(w) = &self.writer else {
            return Ok(());
        };
        let (reply, answer) = mpsc::channel();
        match w.shared.0.lock() {
            Ok(mut g) => g.waiting.push(reply),
            Err(_) => return Err(gone),
        }
        w.shared.1.notify_one();
        answer.recv().map_err(|_| gone)?
    }

    /// The next drive number: taken from a block reserved in the file's sequence, so that
    /// two processes never number a drive alike and a drive costs no transaction of its
    /// own. Blocks grow from 1 to 1,024, so that a process that records one drive leaves
    /// no gap.
    fn drive_id(&mut self) -> Result<i64, Error> {
        if self.ids.0 >= self.ids.1 {
            let n = self.block;
            self.block = (self.block * 2).min(1024);
            let path = self.path.clone();
            let e = |e| Error::sqlite(&path, e);
            let tx = self
                .conn
                .transaction_with_behavior(rusqlite::TransactionBehavior::Immediate)
                .map_err(e)?;
            let end: i64 = tx
                .query_row(
                    "UPDATE drive_sequence SET next = max(next, (SELECT coalesce(max(id), 0) + 1 FROM drive)) + ?1 RETURNING next",
                    params![n],
                    |r| r.get(0),
                )
                .map_err(e)?;
            tx.commit().map_err(e)?;
            self.ids = (end - n, end);
        }
        self.ids.0 += 1;
        Ok(self.ids.0 - 1)
    }

    /// The occurrences of an explanation in a band, loaded when first asked.
    fn occurrences(
        &mut self,
        spec: &str,
        explanation: &str,
        band: &str,
    ) -> Result<&mut Occurrences, Error> {
        self.key.clear();
        for (i, part) in [spec, explanation, band].into_iter().enumerate() {
            if i > 0 {
                self.key.push('\0');
            }
            self.key.push_str(part);
        }
        if !self.occurrences.contains_key(self.key.as_str()) {
            let path = self.path.clone();
            let e = |e| Error::sqlite(&path, e);
            let count: i64 = self
                .conn
                .prepare_cached("SELECT count(*) FROM shown s JOIN drive d ON d.id = s.drive WHERE d.spec_name = ?1 AND s.explanation = ?2 AND s.band = ?3")
                .and_then(|mut s| s.query_row(params![spec, explanation, band], |r| r.get(0)))
                .map_err(e)?;
            let last = self
                .conn
                .prepare_cached("SELECT s.drive, s.entered, coalesce(s.at, 0), o.kind, o.manoeuvre FROM shown s JOIN drive d ON d.id = s.drive LEFT JOIN outcome o ON o.shown = s.id WHERE d.spec_name = ?1 AND s.explanation = ?2 AND s.band = ?3 ORDER BY s.at DESC, s.id DESC LIMIT 1")
                .and_then(|mut s| {
                    let mut rows = s.query(params![spec, explanation, band])?;
                    match rows.next()? {
                        None => Ok(None),
                        Some(r) => {
                            let kind: Option<String> = r.get(3)?;
                            let then = kind.as_deref().and_then(outcome_kind);
                            Ok(Some(Last {
                                drive: r.get(0)?,
                                t: r.get(1)?,
                                at: r.get(2)?,
                                local: None,
                                then: then.map(|k| (k, r.get(4).ok().flatten())),
                            }))
                        }
                    }
                })
                .map_err(e)?;
            self.occurrences.insert(
                self.key.clone(),
                Occurrences {
                    count: count.max(0) as u64,
                    last,
                },
            );
        }
        self.occurrences
            .get_mut(self.key.as_str())
            .ok_or_else(|| Error::Unknown {
                message: "the occurrence cache lost an entry".into(),
            })
    }
}

/// What the monitor's thread leaves for the writer.
#[derive(Default)]
struct Shared {
    rows: Vec<Pending>,
    /// Flushes waiting for their commit.
    waiting: Vec<mpsc::Sender<Result<(), Error>>>,
    stop: bool,
}

/// The thread that commits rows on a connection of its own, so that SQLite's work stays
/// off the monitor's thread. The monitor appends rows under a lock and never wakes it:
/// the writer wakes every half second, or at once for a flush.
struct Writer {
    shared: std::sync::Arc<(std::sync::Mutex<Shared>, std::sync::Condvar)>,
    thread: Option<std::thread::JoinHandle<()>>,
}

impl Writer {
    fn start(path: &str) -> Result<Writer, Error> {
        let flags = OpenFlags::SQLITE_OPEN_READ_WRITE | OpenFlags::SQLITE_OPEN_NO_MUTEX;
        let mut conn =
            Connection::open_with_flags(path, flags).map_err(|e| Error::sqlite(path, e))?;
        configure(&conn, path)?;
        let shared: std::sync::Arc<(std::sync::Mutex<Shared>, std::sync::Condvar)> =
            Default::default();
        let theirs = shared.clone();
        let file = path.to_string();
        let thread = std::thread::Builder::new()
            .name("tscx-history".into())
            .spawn(move || {
                let mut rowids: HashMap<u64, i64> = HashMap::new();
                let mut failed: Option<Error> = None;
                let (lock, wake) = &*theirs;
                loop {
                    let (rows, waiting, stop) = {
                        let Ok(mut g) = lock.lock() else { return };
                        if g.waiting.is_empty() && !g.stop {
                            g = match wake.wait_timeout(g, FLUSH_EVERY) {
                                Ok((g, _)) => g,
                                Err(_) => return,
                            };
                        }
                        (
                            std::mem::take(&mut g.rows),
                            std::mem::take(&mut g.waiting),
                            g.stop,
                        )
                    };
                    if !rows.is_empty() {
                        if let Err(e) = commit(&mut conn, &file, &mut rowids, rows) {
                            failed.get_or_insert(e);
                        }
                    }
                    // What went wrong since the last flush goes to this one.
                    for w in waiting {
                        let _ = w.send(failed.take().map_or(Ok(()), Err));
                    }
                    if stop {
                        return;
                    }
                }
            })
            .map_err(|e| Error::Sqlite {
                path: path.to_string(),
                message: format!("cannot start the history's writer: {e}"),
                damaged: false,
            })?;
        Ok(Writer {
            shared,
            thread: Some(thread),
        })
    }
}

/// Commit rows in one transaction: `rowids` maps this process's row numbers to the
/// file's, for the rows that later rows update or refer to.
fn commit(
    conn: &mut Connection,
    path: &str,
    rowids: &mut HashMap<u64, i64>,
    pending: Vec<Pending>,
) -> Result<(), Error> {
    // A leave or an end whose row is in the same batch goes into that row's insert
    // instead of an update of its own.
    let mut ends: HashMap<u64, f64> = HashMap::new();
    let mut fresh: std::collections::HashSet<u64> = std::collections::HashSet::new();
    let mut last_progress: HashMap<i64, usize> = HashMap::new();
    for (i, p) in pending.iter().enumerate() {
        match p {
            Pending::Progress { drive, .. } => {
                last_progress.insert(*drive, i);
            }
            Pending::Shown { local, .. } | Pending::Uncovered { local, .. } => {
                fresh.insert(*local);
            }
            Pending::Left { local, t: end } | Pending::Covered { local, end }
                if fresh.contains(local) =>
            {
                ends.insert(*local, *end);
            }
            _ => {}
        }
    }
    let e = |e| Error::sqlite(path, e);
    let tx = conn
        .transaction_with_behavior(rusqlite::TransactionBehavior::Immediate)
        .map_err(e)?;
    for (i, p) in pending.iter().enumerate() {
        match p {
            // Only a drive's last progress in the batch is written.
            Pending::Progress { drive, .. } if last_progress.get(drive) != Some(&i) => {}
            Pending::Drive {
                id,
                source,
                started,
                spec_name,
                spec_hash,
                params,
                options,
                clock,
            } => {
                tx.prepare_cached("INSERT INTO drive (id, source, started, spec_name, spec_hash, params, options, clock) VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8)")
                        .and_then(|mut s| s.execute(params![id, source, started, spec_name, spec_hash, params, options, clock]))
                        .map_err(e)?;
            }
            Pending::Catalogue {
                spec_hash,
                explanation,
                context,
                description,
                expectable,
                unexpectable,
            } => {
                tx.prepare_cached("INSERT OR REPLACE INTO catalogue (spec_hash, explanation, context, description, expectable, unexpectable) VALUES (?1, ?2, ?3, ?4, ?5, ?6)")
                        .and_then(|mut s| s.execute(params![spec_hash, explanation, context, description, expectable, unexpectable]))
                        .map_err(e)?;
            }
            Pending::Shown {
                local,
                drive,
                explanation,
                context,
                entered,
                binding,
                key_values,
                band,
                presentation,
                at,
            } => {
                let left = ends.get(local);
                tx.prepare_cached("INSERT INTO shown (drive, explanation, context, entered, binding, key_values, band, presentation, at, left) VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10)")
                        .and_then(|mut s| s.execute(params![drive, explanation, context, entered, binding, key_values, band, presentation.name(), at, left]))
                        .map_err(e)?;
                rowids.insert(*local, tx.last_insert_rowid());
            }
            Pending::Left { local, .. } if ends.contains_key(local) => {}
            Pending::Left { local, t } => {
                if let Some(id) = rowids.get(local) {
                    tx.prepare_cached("UPDATE shown SET left = ?1 WHERE id = ?2")
                        .and_then(|mut s| s.execute(params![t, id]))
                        .map_err(e)?;
                }
            }
            Pending::Outcome {
                drive,
                shown,
                explanation,
                t,
                manoeuvre,
                kind,
                lead_time,
                onset,
                certain,
            } => {
                let shown = shown.and_then(|l| rowids.get(&l).copied());
                tx.prepare_cached("INSERT INTO outcome (drive, shown, explanation, t, manoeuvre, kind, lead_time, onset, certain) VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9)")
                        .and_then(|mut s| s.execute(params![drive, shown, explanation, t, manoeuvre, kind.name(), lead_time, onset, certain]))
                        .map_err(e)?;
            }
            Pending::Uncovered {
                local,
                drive,
                start,
                unknown,
            } => {
                let end = ends.get(local);
                tx.prepare_cached(
                    "INSERT INTO uncovered (drive, start, unknown, end) VALUES (?1, ?2, ?3, ?4)",
                )
                .and_then(|mut s| s.execute(params![drive, start, unknown, end]))
                .map_err(e)?;
                if end.is_none() {
                    rowids.insert(*local, tx.last_insert_rowid());
                }
            }
            Pending::Covered { local, .. } if ends.contains_key(local) => {}
            Pending::Covered { local, end } => {
                if let Some(id) = rowids.remove(local) {
                    tx.prepare_cached("UPDATE uncovered SET end = ?1 WHERE id = ?2")
                        .and_then(|mut s| s.execute(params![end, id]))
                        .map_err(e)?;
                }
            }
            Pending::Progress {
                drive,
                frames,
                t_first,
                t_last,
                finished,
            } => {
                tx.prepare_cached("UPDATE drive SET frames = ?1, t_first = ?2, t_last = ?3, finished = ?4 WHERE id = ?5")
                        .and_then(|mut s| s.execute(params![*frames as i64, t_first, t_last, finished, drive]))
                        .map_err(e)?;
            }
        }
    }
    tx.commit().map_err(e)
}

pub(crate) fn outcome_kind(s: &str) -> Option<OutcomeKind> {
    match s {
        "expectable" => Some(OutcomeKind::Expectable),
        "unexpectable" => Some(OutcomeKind::Unexpectable),
        "none" => Some(OutcomeKind::None),
        _ => None,
    }
}

/// An entered explanation that may still get its outcome.
#[derive(Debug)]
struct Open {
    local: u64,
    explanation: String,
    binding: Vec<(String, String)>,
    band: String,
    left: bool,
}

/// One drive being recorded.
pub struct Recorder<'s> {
    store: &'s mut Store,
    drive: i64,
    spec_name: String,
    started: f64,
    keys: Keys,
    bands: Bands,
    policy: Policy,
    index: HashMap<String, usize>,
    open: Vec<Open>,
    uncovered: Option<u64>,
    frames: u64,
    t_first: Option<f64>,
    t_last: Option<f64>,
    since_check: u32,
    finished: bool,
}

/// A spec's text hashed (FNV-1a, 64 bits): tells versions of a spec apart; not a
/// cryptographic digest.
pub fn spec_hash(text: &str) -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in text.as_bytes() {
        h ^= u64::from(*b);
        h = h.wrapping_mul(0x0100_0000_01b3);
    }
    format!("{h:016x}")
}

impl<'s> Recorder<'s> {
    /// Start recording a drive of `model` (frames laid out by `layout`).
    pub fn new(
        store: &'s mut Store,
        info: &DriveInfo,
        model: &Model,
        layout: &Layout,
        bands: Bands,
        policy: Policy,
    ) -> Result<Recorder<'s>, Error> {
        let now = unix_now();
        // The occurrence clock: the wall clock, except that a drive never starts before
        // the last one recorded ended, so that drives replayed faster than real time lie
        // end to end as they were driven.
        // The file is asked once; this process's own drives are then followed in memory.
        if store.clock_end == f64::NEG_INFINITY {
            let path = store.path.clone();
            let last_end: Option<f64> = store
                .conn
                .prepare_cached("SELECT max(clock + coalesce(t_last - t_first, 0)) FROM drive")
                .and_then(|mut s| s.query_row([], |r| r.get(0)))
                .map_err(|e| Error::sqlite(&path, e))?;
            store.clock_end = last_end.unwrap_or(f64::NEG_INFINITY);
        }
        let started = now.max(store.clock_end);
        // A fleet's drives share their spec: its hash is computed once.
        let hash = match &store.spec_hash {
            Some((text, hash)) if *text == info.spec_text => hash.clone(),
            _ => {
                let hash = spec_hash(&info.spec_text);
                store.spec_hash = Some((info.spec_text.clone(), hash.clone()));
                hash
            }
        };
        let params: serde_json::Map<String, serde_json::Value> = (model.params.iter())
            .map(|p| (p.name.clone(), json!(p.value)))
            .collect();
        let names = |ids: &[tscx_model::ManoeuvreId]| -> String {
            json!(ids
                .iter()
                .map(|m| model.manoeuvres[m.0].name.clone())
                .collect::<Vec<_>>())
            .to_string()
        };
        let drive = store.drive_id()?;
        store.pending.push(Pending::Drive {
            id: drive,
            source: info.source.clone(),
            started: crate::rfc3339(now),
            spec_name: info.spec_name.clone(),
            spec_hash: hash.clone(),
            params: serde_json::Value::Object(params).to_string(),
            options: info.options.to_string(),
            clock: started,
        });
        if !store.catalogued.contains(&hash) {
            for x in &model.explanations {
                let situation = &model.situations[x.context.0];
                store.pending.push(Pending::Catalogue {
                    spec_hash: hash.clone(),
                    explanation: x.name.clone(),
                    context: situation.name.clone(),
                    description: (x.description.clone()).or_else(|| situation.description.clone()),
                    expectable: names(&x.expectable),
                    unexpectable: names(&x.unexpectable),
                });
            }
            store.catalogued.insert(hash);
        }
        let keys = Keys::new(model, layout);
        Ok(Recorder {
            store,
            drive,
            spec_name: info.spec_name.clone(),
            started,
            keys,
            bands,
            policy,
            index: (model.explanations.iter().enumerate())
                .map(|(i, e)| (e.name.clone(), i))
                .collect(),
            open: Vec::new(),
            uncovered: None,
            frames: 0,
            t_first: None,
            t_last: None,
            since_check: 0,
            finished: false,
        })
    }

    /// The drive's number in the history.
    pub fn drive(&self) -> i64 {
        self.drive
    }

    /// For a drive whose frames were monitored elsewhere (a batch's workers): its frame
    /// count and time span, set before its steps are recorded and again after them.
    pub fn set_extent(&mut self, frames: u64, t_first: Option<f64>, t_last: Option<f64>) {
        self.frames = frames;
        if t_first.is_some() {
            self.t_first = t_first;
        }
        if t_last.is_some() {
            self.t_last = t_last;
        }
    }

    /// The occurrence clock: the drive's start on the wall clock plus its time.
    fn at(&self, t: f64) -> f64 {
        self.started + (t - self.t_first.unwrap_or(t)).max(0.0)
    }

    /// Record one step of the monitor: the frame it evaluated (`None` for a line that
    /// was no frame) and its events. `enter` events get their recurrence and
    /// presentation here, so call this before the events are written anywhere.
    pub fn step(&mut self, frame: Option<&SlotFrame>, events: &mut [Event]) -> Result<(), Error> {
        if let Some(f) = frame {
            self.frames += 1;
            if f.t.is_finite() {
                self.t_first.get_or_insert(f.t);
                self.t_last = Some(f.t);
            }
        }
        for e in events.iter_mut() {
            self.event(frame, e)?;
        }
        // A step's rows go to the writer at once (appended under a lock it does not
        // wait for); the drive's progress with them, and otherwise every 64 frames.
        self.since_check += 1;
        if !self.store.pending.is_empty() || self.since_check >= 64 {
            self.since_check = 0;
            self.progress(None);
            self.store.hand_over();
        }
        Ok(())
    }

    fn progress(&mut self, finished: Option<String>) {
        if let (Some(a), Some(b)) = (self.t_first, self.t_last) {
            self.store.clock_end = self.store.clock_end.max(self.started + (b - a));
        }
        self.store.pending.push(Pending::Progress {
            drive: self.drive,
            frames: self.frames,
            t_first: self.t_first,
            t_last: self.t_last,
            finished,
        });
    }

    fn event(&mut self, frame: Option<&SlotFrame>, e: &mut Event) -> Result<(), Error> {
        let t = e.t.or(self.t_last).unwrap_or(0.0);
        match e.kind {
            Kind::Enter => {
                let Some(name) = e.explanation.clone() else {
                    return Ok(());
                };
                let ei = self.index.get(&name).copied();
                let values = match (ei, frame) {
                    (Some(i), Some(f)) => self.keys.values(i, f, &e.binding),
                    (Some(i), None) => (self.keys.of[i].iter())
                        .map(|k| (k.name.clone(), f64::NAN))
                        .collect(),
                    _ => Vec::new(),
                };
                let band = match ei {
                    Some(i) => self.bands.signature(&name, &self.keys.of[i], &values),
                    None => String::new(),
                };
                let at = self.at(t);
                let drive = self.drive;
                let policy = self.policy;
                let local = self.store.local();
                let occ = self.store.occurrences(&self.spec_name, &name, &band)?;
                let before = occ.count;
                let recurrence = occ.last.as_ref().map(|l| Recurrence {
                    before,
                    band: band.clone(),
                    last_drive: l.drive,
                    last_t: l.t,
                    ago: (at - l.at).max(0.0),
                    then: l.then.as_ref().map(|x| x.0),
                    then_manoeuvre: l.then.as_ref().and_then(|x| x.1.clone()),
                });
                let presentation = policy.decide(before, recurrence.as_ref().map(|r| r.ago));
                occ.count += 1;
                occ.last = Some(Last {
                    drive,
                    t,
                    at,
                    local: Some(local),
                    then: None,
                });
                e.recurrence = recurrence.filter(|r| r.before > 0).map(Box::new);
                e.presentation = Some(presentation);
                let key_values: serde_json::Map<String, serde_json::Value> = (values.iter())
                    .map(|(k, v)| {
                        let v = if v.is_finite() {
                            json!(tscx_monitor::event::round(*v))
                        } else {
                            serde_json::Value::Null
                        };
                        (k.clone(), v)
                    })
                    .collect();
                self.store.pending.push(Pending::Shown {
                    local,
                    drive,
                    explanation: name.clone(),
                    context: e.context.clone().unwrap_or_default(),
                    entered: t,
                    binding: binding_json(&e.binding),
                    key_values: serde_json::Value::Object(key_values).to_string(),
                    band: band.clone(),
                    presentation,
                    at,
                });
                self.open.push(Open {
                    local,
                    explanation: name,
                    binding: e.binding.clone(),
                    band,
                    left: false,
                });
            }
            Kind::Leave => {
                if let Some(o) = (self.open.iter_mut().rev())
                    .find(|o| !o.left && Some(&o.explanation) == e.explanation.as_ref())
                {
                    o.left = true;
                    self.store.pending.push(Pending::Left { local: o.local, t });
                }
            }
            Kind::Outcome => {
                let name = e.explanation.clone().unwrap_or_default();
                // The occurrence it ends: the latest of its explanation with its binding,
                // or else the latest of its explanation.
                let pos = (self.open.iter())
                    .rposition(|o| o.explanation == name && o.binding == e.binding)
                    .or_else(|| self.open.iter().rposition(|o| o.explanation == name));
                let opened = pos.map(|i| self.open.remove(i));
                let kind = e.outcome.unwrap_or(OutcomeKind::None);
                if let Some(o) = &opened {
                    let occ = self.store.occurrences(&self.spec_name, &name, &o.band)?;
                    if let Some(l) = occ.last.as_mut().filter(|l| l.local == Some(o.local)) {
                        l.then = Some((kind, e.manoeuvre.clone()));
                    }
                }
                self.store.pending.push(Pending::Outcome {
                    drive: self.drive,
                    shown: opened.map(|o| o.local),
                    explanation: name,
                    t: e.t,
                    manoeuvre: e.manoeuvre.clone(),
                    kind,
                    lead_time: e.lead_time,
                    onset: e.onset,
                    certain: e.certain,
                });
            }
            Kind::Uncovered | Kind::UncoveredUnknown => {
                self.close_uncovered(t);
                let local = self.store.local();
                self.uncovered = Some(local);
                self.store.pending.push(Pending::Uncovered {
                    local,
                    drive: self.drive,
                    start: t,
                    unknown: e.kind == Kind::UncoveredUnknown,
                });
            }
            Kind::Covered => self.close_uncovered(t),
            _ => {}
        }
        Ok(())
    }

    fn close_uncovered(&mut self, t: f64) {
        if let Some(local) = self.uncovered.take() {
            self.store.pending.push(Pending::Covered { local, end: t });
        }
    }

    /// The drive ended: close its open stretch and mark it finished. Its last rows are
    /// committed within the second, with the next drive's, or by [`Store::close`].
    pub fn finish(mut self) -> Result<i64, Error> {
        self.finished = true;
        if let Some(t) = self.t_last {
            self.close_uncovered(t);
        }
        self.progress(Some(crate::rfc3339(unix_now())));
        self.store.hand_over();
        Ok(self.drive)
    }
}

impl Drop for Recorder<'_> {
    /// A drive that ends by an error keeps what it recorded (without `finished`).
    fn drop(&mut self) {
        if !self.finished {
            self.finished = true;
            self.progress(None);
        }
    }
}

impl Store {
    /// Commit what is pending and close the file.
    pub fn close(mut self) -> Result<(), Error> {
        self.flush()
    }
}

impl Drop for Store {
    /// Pending rows are committed when the store goes; an error here has nobody to go
    /// to ([`Store::close`] reports it).
    fn drop(&mut self) {
        let _ = self.flush();
        if let Some(mut w) = self.writer.take() {
            if let Ok(mut g) = w.shared.0.lock() {
                g.stop = true;
            }
            w.shared.1.notify_one();
            if let Some(t) = w.thread.take() {
                let _ = t.join();
            }
        }
    }
}

fn binding_json(b: &[(String, String)]) -> String {
    let m: serde_json::Map<String, serde_json::Value> =
        b.iter().map(|(r, o)| (r.clone(), json!(o))).collect();
    serde_json::Value::Object(m).to_string()
}

//! The file itself: migration from the first schema, newer and foreign files, damage,
//! two writers at once.

use rusqlite::{params, Connection};
use tscx_history::{query, schema, Error, Policy, Store};

use crate::{aggregate, drive, summary_aggregate, temp};

#[test]
fn a_file_of_the_first_schema_is_migrated_and_keeps_its_drives() {
    let path = temp("v1");
    schema::create_at_version(&path, 1).expect("a version 1 file");
    {
        let c = Connection::open(&path).expect("opens");
        c.execute(
            "INSERT INTO drive (source, started, spec_name, spec_hash, params, options, frames, t_first, t_last, finished) VALUES ('old.jsonl', '2026-01-02T03:04:05Z', 'overtaking', 'abc', '{}', '{}', 600, 0.0, 29.95, '2026-01-02T03:05:00Z')",
            [],
        )
        .expect("a v1 drive");
        c.execute(
            "INSERT INTO shown (drive, explanation, context, entered, left, binding) VALUES (1, 'phase1', 'S1', 2.0, 9.5, '{\"other\":\"van\"}')",
            [],
        )
        .expect("a v1 row");
        c.execute(
            "INSERT INTO outcome (drive, shown, explanation, t, manoeuvre, kind, lead_time, onset) VALUES (1, 1, 'phase1', 10.0, 'close_gap', 'expectable', 1.25, 3.25)",
            params![],
        )
        .expect("a v1 row");
        let v: i32 = c
            .query_row("PRAGMA user_version", [], |r| r.get(0))
            .expect("a version");
        assert_eq!(v, 1);
    }
    let mut store = Store::open_existing(&path).expect("migrates");
    let c = Connection::open(&path).expect("opens");
    let v: i32 = c
        .query_row("PRAGMA user_version", [], |r| r.get(0))
        .expect("a version");
    assert_eq!(v, schema::VERSION);
    // The occurrence clock of the old row: its drive's start plus its time.
    let at: f64 = c
        .query_row("SELECT at FROM shown WHERE id = 1", [], |r| r.get(0))
        .expect("migrated");
    assert_eq!(at, 1_767_323_045.0 + 2.0);
    let s = query::summary(&mut store).expect("a summary");
    let p1 = s
        .iter()
        .find(|s| s.explanation == "phase1")
        .expect("the old row");
    assert_eq!((p1.occurrences, p1.expectable), (1, 1));
    assert_eq!(p1.lead_times, [1.25]);
    drop(store);
    // New drives go on in the migrated file.
    let mut store = Store::open(&path).expect("opens again");
    let events = drive(
        &mut store,
        "overtaking",
        "overtaking",
        None,
        Policy::default(),
    );
    let drives = query::drives(&mut store).expect("drives");
    assert_eq!(drives.rows.len(), 2);
    let mut want = aggregate(&[events]);
    let got = summary_aggregate(&mut store);
    want.entry("phase1".into()).or_default().occurrences += 1;
    let w = want.get_mut("phase1").expect("phase1");
    w.expectable += 1;
    w.lead_times.push(1.25);
    w.lead_times.sort_by(f64::total_cmp);
    match w.manoeuvres.iter_mut().find(|m| m.0 == "close_gap") {
        Some(m) => m.2 += 1,
        None => w
            .manoeuvres
            .push(("close_gap".into(), "expectable".into(), 1)),
    }
    w.manoeuvres.sort();
    assert_eq!(got, want);
}

#[test]
fn a_file_of_a_newer_version_or_of_another_program_is_refused() {
    let path = temp("newer");
    drop(Store::open(&path).expect("a new history"));
    Connection::open(&path)
        .and_then(|c| c.pragma_update(None, "user_version", 99))
        .expect("set");
    match Store::open(&path) {
        Err(e @ Error::Newer { found: 99, .. }) => {
            let m = e.to_string();
            assert!(m.contains("newer tscx") && m.contains(&path), "{m}");
        }
        other => panic!("{:?}", other.err()),
    }
    let path = temp("foreign");
    Connection::open(&path)
        .and_then(|c| c.execute_batch("CREATE TABLE notes (x TEXT);"))
        .expect("a foreign database");
    let e = Store::open(&path).err().expect("refused");
    assert!(matches!(e, Error::NotHistory { .. }), "{e}");
    assert!(e.to_string().contains("not a tscx explanation history"));
    let e = Store::open_existing(&temp("missing"))
        .err()
        .expect("refused");
    assert!(matches!(e, Error::Missing { .. }), "{e}");
}

#[test]
fn a_damaged_or_truncated_file_gets_a_clear_error_and_no_panic() {
    let garbage = temp("garbage");
    std::fs::write(
        &garbage,
        b"this is no database, only text that goes on and on".repeat(200),
    )
    .expect("written");
    let e = Store::open_existing(&garbage).err().expect("refused");
    assert!(
        e.to_string().contains("damaged or not an SQLite file"),
        "{e}"
    );

    // A real history cut in half: opening or asking fails with the file's name.
    let path = temp("truncated");
    {
        let mut store = Store::open(&path).expect("a new history");
        for _ in 0..6 {
            drive(
                &mut store,
                "overtaking",
                "overtaking",
                None,
                Policy::default(),
            );
        }
    }
    let len = std::fs::metadata(&path).expect("exists").len();
    assert!(len > 8192, "{len}");
    let f = std::fs::OpenOptions::new()
        .write(true)
        .open(&path)
        .expect("opens");
    f.set_len(len / 2).expect("truncated");
    drop(f);
    let result = Store::open_existing(&path).and_then(|mut s| {
        query::summary(&mut s)?;
        query::events(&mut s, &query::EventFilter::default())?;
        query::drives(&mut s).map(|_| ())
    });
    let e = result.expect_err("a truncated file is noticed");
    let m = e.to_string();
    assert!(m.contains(&path) && m.contains("damaged"), "{m}");
}

#[test]
fn two_writers_on_one_file_keep_every_drive() {
    let path = temp("writers");
    drop(Store::open(&path).expect("a new history"));
    let threads: Vec<_> = ["overtaking", "abort"]
        .into_iter()
        .map(|scenario| {
            let path = path.clone();
            std::thread::spawn(move || {
                let mut store = Store::open(&path).expect("opens");
                (0..4)
                    .map(|_| drive(&mut store, "overtaking", scenario, None, Policy::default()))
                    .collect::<Vec<_>>()
            })
        })
        .collect();
    let mut streams = Vec::new();
    for t in threads {
        streams.extend(t.join().expect("a writer"));
    }
    let mut store = Store::open_existing(&path).expect("opens");
    assert_eq!(query::drives(&mut store).expect("drives").rows.len(), 8);
    assert_eq!(summary_aggregate(&mut store), aggregate(&streams));
    let ok: String = Connection::open(&path)
        .and_then(|c| c.query_row("PRAGMA integrity_check", [], |r| r.get(0)))
        .expect("checked");
    assert_eq!(ok, "ok");
}

#[test]
fn a_new_file_opened_by_many_writers_at_once_is_created_once() {
    // Switching a new file to write-ahead logging takes an exclusive lock for which
    // SQLite does not wait: writers that start together must wait for one another.
    for round in 0..20 {
        let path = temp("at-once");
        let start = std::sync::Arc::new(std::sync::Barrier::new(8));
        let threads: Vec<_> = (0..8)
            .map(|_| {
                let (path, start) = (path.clone(), start.clone());
                std::thread::spawn(move || {
                    start.wait();
                    Store::open(&path).map(drop).map_err(|e| e.to_string())
                })
            })
            .collect();
        for t in threads {
            let opened = t.join().expect("a writer");
            assert_eq!(opened, Ok(()), "round {round}");
        }
    }
}

/// The file's bytes and which of its `-wal` and `-shm` companions exist.
fn state(path: &str) -> (Vec<u8>, bool, bool) {
    (
        std::fs::read(path).expect("the file"),
        std::path::Path::new(&format!("{path}-wal")).exists(),
        std::path::Path::new(&format!("{path}-shm")).exists(),
    )
}

#[test]
fn a_file_that_is_no_history_is_refused_unchanged() {
    // Another program's database, in its own journal mode (header bytes 18 and 19 are
    // 1 for a rollback journal, 2 for WAL).
    let path = temp("foreign-unchanged");
    Connection::open(&path)
        .and_then(|c| {
            c.execute_batch("CREATE TABLE notes (x TEXT); INSERT INTO notes VALUES ('mine');")
        })
        .expect("a foreign database");
    let before = state(&path);
    assert_eq!(&before.0[18..20], &[1, 1]);
    let e = Store::open(&path).err().expect("refused");
    assert!(matches!(e, Error::NotHistory { .. }), "{e}");
    let e = Store::open_existing(&path).err().expect("refused");
    assert!(matches!(e, Error::NotHistory { .. }), "{e}");
    assert!(state(&path) == before, "the foreign database changed");
    // An empty file is no history to ask, and stays empty.
    let empty = temp("empty");
    std::fs::write(&empty, b"").expect("written");
    let e = Store::open_existing(&empty).err().expect("refused");
    assert!(matches!(e, Error::Empty { .. }), "{e}");
    assert!(e.to_string().contains("an empty file"), "{e}");
    assert_eq!(state(&empty), (Vec::new(), false, false));
    // An empty SQLite database is no history to ask either.
    let blank = temp("blank");
    Connection::open(&blank)
        .and_then(|c| c.execute_batch("PRAGMA user_version = 0; VACUUM;"))
        .expect("a database");
    if std::fs::metadata(&blank).is_ok_and(|m| m.len() > 0) {
        let before = state(&blank);
        let e = Store::open_existing(&blank).err().expect("refused");
        assert!(matches!(e, Error::NotHistory { .. }), "{e}");
        assert!(state(&blank) == before);
    }
}

#[test]
fn a_query_changes_nothing_in_the_history() {
    let path = temp("read-only");
    {
        let mut store = Store::open(&path).expect("a new history");
        drive(
            &mut store,
            "overtaking",
            "overtaking",
            None,
            Policy::default(),
        );
        store.close().expect("closed");
    }
    let before = state(&path);
    assert!(
        !before.1 && !before.2,
        "a closed history has no -wal or -shm"
    );
    {
        let mut store = Store::open_existing(&path).expect("opens");
        assert_eq!(query::drives(&mut store).expect("drives").rows.len(), 1);
        assert!(!query::summary(&mut store).expect("a summary").is_empty());
        store.close().expect("closed");
    }
    assert!(state(&path).0 == before.0, "asking the history changed it");
}

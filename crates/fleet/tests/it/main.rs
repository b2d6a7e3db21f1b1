//! Batches of simulated drives as JSON Lines, CSV and bags: the Parquet tables read back
//! equal the monitor's own event streams, do not depend on the number of jobs, and
//! survive broken files; inputs are discovered from directories and patterns.
#![allow(missing_docs)]

use std::fs::File;
use std::path::{Path, PathBuf};

use arrow_array::{Array, Int32Array, RecordBatch, StringArray};
use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;
use tscx_fleet::table::{drives_path, Tables};
use tscx_fleet::{discover, Batch, InputKind, Maps};
use tscx_model::{load, Model, SourceFile};
use tscx_monitor::{Event, Monitor, Options, SlotFrame};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("tscx-fleet-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).expect("a directory");
    d
}

fn model() -> Model {
    let m = tscx_library::model("overtaking").expect("the case study");
    load(&SourceFile::new(m.path, m.spec))
        .model
        .expect("checks")
}

/// Simulated drives: `n` JSON Lines files (scenarios and seeds in turn), a CSV and a bag.
fn fleet(d: &Path, n: usize) {
    let scenarios = ["overtaking", "abort", "overtake-right", "blocked", "noisy"];
    for i in 0..n {
        let s = tscx_sim::Scenario::builtin(scenarios[i % scenarios.len()]).expect("built in");
        let mut out = Vec::new();
        for f in tscx_sim::run(&s, Some(i as u64)) {
            tscx_io::write::write_jsonl(&mut out, &f).expect("written");
        }
        std::fs::write(d.join(format!("drive-{i:02}.jsonl")), out).expect("written");
    }
    let frames = tscx_sim::run(
        &tscx_sim::Scenario::builtin("abort").expect("built in"),
        None,
    );
    let mut csv = Vec::new();
    let w = tscx_io::write::CsvWriter::new(&frames[0], &mut csv).expect("a header");
    for f in &frames {
        w.write(&mut csv, f).expect("a row");
    }
    std::fs::create_dir_all(d.join("csv")).expect("a directory");
    std::fs::write(d.join("csv/abort.csv"), csv).expect("written");
    std::fs::create_dir_all(d.join("bags")).expect("a directory");
    tscx_ros2::write_carla_bag(&d.join("bags/overtaking.mcap"), frames_of("overtaking"))
        .expect("a bag");
}

fn frames_of(s: &str) -> Vec<tscx_model::frame::Frame> {
    tscx_sim::run(&tscx_sim::Scenario::builtin(s).expect("built in"), None)
}

fn maps() -> Maps {
    Maps {
        csv: Some(root().join("examples/simulated.toml").display().to_string()),
        ros2: Some(root().join("examples/carla.toml").display().to_string()),
    }
}

fn batch(model: &Model) -> Batch<'_> {
    Batch {
        model,
        options: Options::default(),
        maps: maps(),
        rate: None,
        keep_frames: false,
        progress: Default::default(),
    }
}

fn run_to(model: &Model, d: &Path, jobs: usize, out: &Path) -> Vec<tscx_fleet::Drive> {
    let (inputs, unused) = discover(&[d.display().to_string()]);
    assert!(unused.is_empty(), "{unused:?}");
    let b = batch(model);
    let mut tables = Tables::create(&out.display().to_string(), &inputs).expect("tables");
    let mut drives = Vec::new();
    b.run(&inputs, jobs, 4, |dr| -> Result<(), String> {
        tables.push(&dr).map_err(|e| e.to_string())?;
        drives.push(dr);
        Ok(())
    })
    .expect("the batch runs");
    tables.close().expect("closed");
    drives
}

fn read(path: &Path) -> Vec<RecordBatch> {
    let f = File::open(path).expect("a table");
    ParquetRecordBatchReaderBuilder::try_new(f)
        .expect("Parquet")
        .build()
        .expect("a reader")
        .map(|b| b.expect("a batch"))
        .collect()
}

/// The monitor's own stream of one JSON Lines file.
fn direct(model: &Model, path: &Path) -> Vec<Event> {
    let mut m = Monitor::new(model, Options::default()).expect("compiles");
    let layout = m.layout().clone();
    let text = std::fs::read_to_string(path).expect("frames");
    let mut dec = tscx_io::Decoder::default();
    let mut sf = SlotFrame::default();
    let mut out = Vec::new();
    for line in text.lines() {
        dec.decode(&layout, line, &mut sf).expect("a frame");
        m.step(&sf, &mut out);
    }
    m.finish(&mut out);
    out
}

#[test]
fn the_tables_hold_every_drive_and_every_event_whatever_the_jobs() {
    let model = model();
    let d = dir("jobs");
    fleet(&d, 12);
    let one = run_to(&model, &d, 1, &d.join("one.parquet"));
    let three = run_to(&model, &d, 3, &d.join("three.parquet"));
    assert_eq!(one.len(), 14, "12 JSON Lines, a CSV and a bag");
    assert!(
        one.iter().all(|x| x.error.is_none()),
        "{:?}",
        one.iter().map(|x| &x.error).collect::<Vec<_>>()
    );
    let kinds: Vec<InputKind> = one.iter().map(|x| x.input.kind).collect();
    assert!(kinds.contains(&InputKind::Csv) && kinds.contains(&InputKind::Bag));
    let events = |v: &[tscx_fleet::Drive]| v.iter().map(|x| x.events.clone()).collect::<Vec<_>>();
    assert_eq!(events(&one), events(&three));
    // The same rows, in the same order, from one job and from three.
    let (a, b) = (read(&d.join("one.parquet")), read(&d.join("three.parquet")));
    assert_eq!(a, b);
    assert_eq!(
        read(Path::new(&drives_path(
            &d.join("one.parquet").display().to_string()
        ))),
        read(Path::new(&drives_path(
            &d.join("three.parquet").display().to_string()
        )))
    );
    // Row for row the monitor's own streams.
    let rows: usize = a.iter().map(RecordBatch::num_rows).sum();
    assert_eq!(rows, one.iter().map(|x| x.events.len()).sum::<usize>());
    let col = |b: &RecordBatch, n: &str| b.column_by_name(n).expect("a column").clone();
    for x in one.iter().filter(|x| x.input.kind == InputKind::Jsonl) {
        assert_eq!(
            x.events,
            direct(&model, &x.input.path),
            "{}",
            x.input.path.display()
        );
    }
    // The table's rows are the drives' events, in input order.
    let events: Vec<String> = a
        .iter()
        .flat_map(|b| {
            let c = col(b, "event");
            let s = c
                .as_any()
                .downcast_ref::<StringArray>()
                .expect("strings")
                .clone();
            (0..s.len())
                .map(move |i| s.value(i).to_string())
                .collect::<Vec<_>>()
        })
        .collect();
    let drives: Vec<i32> = a
        .iter()
        .flat_map(|b| {
            let c = col(b, "drive");
            let s = c
                .as_any()
                .downcast_ref::<Int32Array>()
                .expect("u32")
                .clone();
            (0..s.len()).map(move |i| s.value(i)).collect::<Vec<_>>()
        })
        .collect();
    let mut at = 0;
    for x in &one {
        for e in &x.events {
            assert_eq!(events[at], e.kind.name());
            assert_eq!(drives[at] as usize, x.index);
            at += 1;
        }
    }
    // The CSV and the bag of the abort and the overtaking give their outcomes.
    let csv = one
        .iter()
        .find(|x| x.input.kind == InputKind::Csv)
        .expect("the CSV");
    assert!(csv
        .events
        .iter()
        .any(|e| e.manoeuvre.as_deref() == Some("change_abort")));
    let bag = one
        .iter()
        .find(|x| x.input.kind == InputKind::Bag)
        .expect("the bag");
    assert_eq!(bag.frames, 681);
}

#[test]
fn broken_drives_are_reported_and_the_others_go_on() {
    let model = model();
    let d = dir("broken");
    fleet(&d, 2);
    std::fs::write(d.join("garbage.jsonl"), "{\"t\": 0, oops\n").expect("written");
    let bag = std::fs::read(d.join("bags/overtaking.mcap")).expect("a bag");
    std::fs::write(d.join("bags/cut.mcap"), &bag[..bag.len() / 3]).expect("written");
    let (inputs, _) = discover(&[d.display().to_string()]);
    let mut b = batch(&model);
    b.maps.csv = None;
    let mut got = Vec::new();
    b.run(&inputs, 2, 3, |x| -> Result<(), ()> {
        got.push(x);
        Ok(())
    })
    .expect("runs");
    let by = |name: &str| {
        got.iter()
            .find(|x| x.input.path.ends_with(name))
            .expect(name)
    };
    assert!(by("cut.mcap")
        .error
        .as_deref()
        .is_some_and(|e| e.contains("cut.mcap")));
    assert!(by("abort.csv")
        .error
        .as_deref()
        .is_some_and(|e| e.contains("--map")));
    let garbage = by("garbage.jsonl");
    assert!(garbage.error.is_none());
    assert_eq!(garbage.bad_frames, 1);
    assert!(by("drive-00.jsonl").error.is_none() && by("drive-00.jsonl").frames > 600);
    assert!(by("overtaking.mcap").error.is_none());
    assert_eq!(
        b.progress.failed.load(std::sync::atomic::Ordering::Relaxed),
        2
    );
    assert_eq!(
        b.progress.done.load(std::sync::atomic::Ordering::Relaxed),
        got.len() as u64
    );
}

#[test]
fn inputs_come_from_files_directories_and_patterns_in_a_stable_order() {
    let d = dir("discover");
    for f in [
        "b.jsonl",
        "a.jsonl",
        "notes.txt",
        "sub/c.csv",
        "sub/deeper/d.mcap",
    ] {
        let p = d.join(f);
        std::fs::create_dir_all(p.parent().expect("a parent")).expect("dirs");
        std::fs::write(p, "").expect("written");
    }
    // A rosbag2 directory is one drive.
    std::fs::create_dir_all(d.join("bag2")).expect("dirs");
    std::fs::write(
        d.join("bag2/metadata.yaml"),
        "rosbag2_bagfile_information: {}\n",
    )
    .expect("written");
    std::fs::write(d.join("bag2/bag2_0.mcap"), "").expect("written");
    let s = |p: &str| d.join(p).display().to_string();
    let (inputs, unused) = discover(&[s(""), s("*.jsonl"), s("missing.jsonl"), s("*.nothing")]);
    let names: Vec<String> = inputs
        .iter()
        .map(|i| {
            i.path
                .strip_prefix(&d)
                .expect("inside")
                .display()
                .to_string()
        })
        .collect();
    assert_eq!(
        names,
        [
            "a.jsonl",
            "b.jsonl",
            "bag2",
            "sub/c.csv",
            "sub/deeper/d.mcap"
        ]
    );
    assert_eq!(inputs[2].kind, InputKind::Bag);
    assert_eq!(unused.len(), 2, "{unused:?}");
    assert!(unused[0].why.contains("no such file"));
    assert!(unused[1].why.contains("matches no recording"));
}

/// `d` with `a.jsonl`, `sub/b.csv` and two links back to `d` itself.
fn linked_tree(name: &str) -> PathBuf {
    let d = dir(name);
    std::fs::create_dir_all(d.join("sub")).expect("dirs");
    std::fs::write(d.join("a.jsonl"), "").expect("written");
    std::fs::write(d.join("sub/b.csv"), "").expect("written");
    std::os::unix::fs::symlink(".", d.join("self")).expect("a link");
    std::os::unix::fs::symlink("..", d.join("sub/up")).expect("a link");
    d
}

fn relative(d: &Path, inputs: &[tscx_fleet::Input]) -> Vec<String> {
    inputs
        .iter()
        .map(|i| {
            i.path
                .strip_prefix(d)
                .expect("inside")
                .display()
                .to_string()
        })
        .collect()
}

#[test]
fn links_back_up_the_tree_are_walked_once() {
    let d = linked_tree("links");
    let s = |p: &str| d.join(p).display().to_string();
    let (inputs, unused) = discover(&[s("")]);
    assert_eq!(relative(&d, &inputs), ["a.jsonl", "sub/b.csv"]);
    assert_eq!(unused.len(), 2, "{unused:?}");
    assert!(
        unused.iter().all(|u| u.why.contains("walked once")),
        "{unused:?}"
    );
    // Patterns through the links, recursive or not, find each drive once.
    for pattern in ["**/*.jsonl", "*/*.jsonl", "**/sub/*.csv", "self/**/b.csv"] {
        let (inputs, unused) = discover(&[s(pattern)]);
        let names: Vec<String> = inputs
            .iter()
            .map(|i| {
                std::fs::canonicalize(&i.path)
                    .expect("exists")
                    .display()
                    .to_string()
            })
            .collect();
        assert_eq!(names.len(), 1, "{pattern}: {names:?}");
        assert!(unused.is_empty(), "{pattern}: {unused:?}");
    }
    let (inputs, _) = discover(&[s("**")]);
    assert_eq!(relative(&d, &inputs), ["a.jsonl", "sub/b.csv"]);
}

#[test]
fn a_drive_spelt_four_ways_is_one_drive() {
    let d = linked_tree("spellings");
    let s = |p: &str| d.join(p).display().to_string();
    let (inputs, unused) = discover(&[
        s("a.jsonl"),
        format!("{}//a.jsonl", d.display()),
        s("./a.jsonl"),
        s("sub/../a.jsonl"),
        s("self/self/a.jsonl"),
        s(""),
        s("self"),
    ]);
    assert_eq!(
        relative(&d, &inputs),
        ["a.jsonl", "sub/b.csv"],
        "{inputs:?}"
    );
    // The directory named again is walked once, quietly; the links inside it are noted.
    assert!(
        unused.iter().all(|u| u.why.contains("walked once")),
        "{unused:?}"
    );
}

#[test]
fn what_is_not_a_regular_file_in_a_directory_is_passed_over_with_a_note() {
    let d = dir("fifo");
    std::fs::write(d.join("a.jsonl"), "").expect("written");
    let made = std::process::Command::new("mkfifo")
        .arg(d.join("pipe.jsonl"))
        .status()
        .expect("mkfifo runs");
    assert!(made.success());
    std::os::unix::fs::symlink(d.join("gone.csv"), d.join("dangling.csv")).expect("a link");
    for named in [d.display().to_string(), d.join("*.*").display().to_string()] {
        let (inputs, unused) = discover(std::slice::from_ref(&named));
        assert_eq!(relative(&d, &inputs), ["a.jsonl"], "{named}");
        let notes: Vec<String> = unused
            .iter()
            .map(|u| format!("{}: {}", u.named, u.why))
            .collect();
        assert_eq!(notes.len(), 2, "{notes:?}");
        assert!(
            notes[0].contains("dangling.csv: cannot read it"),
            "{notes:?}"
        );
        assert!(
            notes[1].contains("pipe.jsonl: a FIFO, not a recording"),
            "{notes:?}"
        );
    }
}

/// The files in `d` whose names start with a dot: the tables' temporary files.
fn hidden(d: &Path) -> Vec<String> {
    std::fs::read_dir(d)
        .expect("a directory")
        .filter_map(|e| e.ok())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with('.'))
        .collect()
}

#[test]
fn the_previous_tables_stay_whole_until_the_new_ones_are_complete() {
    let model = model();
    let d = dir("atomic");
    let drives = d.join("drives");
    std::fs::create_dir_all(&drives).expect("dirs");
    fleet(&drives, 2);
    let out = d.join("events.parquet");
    let first = run_to(&model, &drives, 1, &out);
    let before = (
        std::fs::read(&out).expect("events"),
        std::fs::read(drives_path(&out.display().to_string())).expect("drives"),
    );
    assert!(!before.0.is_empty() && !before.1.is_empty());
    let now = || {
        (
            std::fs::read(&out).expect("events"),
            std::fs::read(drives_path(&out.display().to_string())).expect("drives"),
        )
    };
    // A batch that writes and then fails (or is killed) leaves the tables as they were.
    let (inputs, _) = discover(&[drives.display().to_string()]);
    let mut tables = Tables::create(&out.display().to_string(), &inputs).expect("tables");
    for dr in &first {
        tables.push(dr).expect("pushed");
    }
    assert!(
        now() == before,
        "the tables changed before the batch was complete"
    );
    assert_eq!(hidden(&d).len(), 2, "a temporary file for each table");
    drop(tables);
    assert!(
        now() == before,
        "a batch that never completed changed the tables"
    );
    assert_eq!(
        hidden(&d),
        Vec::<String>::new(),
        "its temporary files are gone"
    );
    // A complete one replaces them, through a link onto the file it names.
    let link = d.join("link.parquet");
    std::os::unix::fs::symlink(&out, &link).expect("a link");
    let again = run_to(&model, &drives, 2, &link);
    assert_eq!(again.len(), first.len());
    assert!(link.is_symlink(), "the link is kept");
    let rows = |p: &Path| read(p).iter().map(|b| b.num_rows()).sum::<usize>();
    let events: usize = again.iter().map(|x| x.events.len()).sum();
    assert!(events > 0);
    assert_eq!(rows(&out), events);
    assert_eq!(
        rows(Path::new(&drives_path(&link.display().to_string()))),
        again.len()
    );
    assert_eq!(hidden(&d), Vec::<String>::new());
}

#[test]
fn tables_over_an_input_or_onto_what_is_no_file_are_refused() {
    let d = dir("refused");
    fleet(&d, 1);
    let (inputs, _) = discover(&[d.display().to_string()]);
    let input = d.join("drive-00.jsonl");
    assert!(inputs.iter().any(|i| i.path == input), "{inputs:?}");
    let bytes = std::fs::read(&input).expect("a drive");
    // The input itself, spelt otherwise, and through a hard link.
    let hard = d.join("hard.parquet");
    std::fs::hard_link(&input, &hard).expect("a hard link");
    let spelt = format!(
        "{}/./{}",
        d.display(),
        input.file_name().expect("a name").to_string_lossy()
    );
    for out in [
        input.display().to_string(),
        spelt,
        hard.display().to_string(),
    ] {
        let e = Tables::create(&out, &inputs).err().expect("refused");
        assert_eq!(e.path, out);
        assert!(e.message.contains("is the input"), "{e}");
    }
    assert_eq!(
        std::fs::read(&input).expect("a drive"),
        bytes,
        "the recording is untouched"
    );
    // A device and a directory.
    let e = Tables::create("/dev/full", &inputs).err().expect("refused");
    assert!(e.to_string().starts_with("/dev/full: is a device"), "{e}");
    assert!(!Path::new("/dev/full.drives.parquet").exists());
    let e = Tables::create(&d.display().to_string(), &inputs)
        .err()
        .expect("refused");
    assert!(e.message.contains("a directory"), "{e}");
    // A drives table that would land on an input.
    let events = d.join("x.parquet").display().to_string();
    std::fs::write(drives_path(&events), b"{}").expect("written");
    let named = tscx_fleet::Input {
        path: drives_path(&events).into(),
        kind: InputKind::Jsonl,
    };
    let e = Tables::create(&events, &[named]).err().expect("refused");
    assert_eq!(e.path, drives_path(&events));
    assert!(!Path::new(&events).exists(), "nothing written");
    assert_eq!(hidden(&d), Vec::<String>::new());
}

#[test]
fn a_mapping_goes_where_its_tables_say_whatever_its_text_mentions() {
    let path = |p: &str| root().join(p).to_string_lossy().into_owned();
    let mut m = Maps::default();
    m.add(&path("examples/highway-env.toml"))
        .expect("a CSV mapping");
    m.add(&path("tests/fixtures/ros2/highway-env.toml"))
        .expect("a ROS 2 mapping");
    assert_eq!(m.csv, Some(path("examples/highway-env.toml")));
    assert_eq!(m.ros2, Some(path("tests/fixtures/ros2/highway-env.toml")));
    // A second one of a kind names the first.
    let e = m
        .add(&path("examples/simulated.toml"))
        .expect_err("two CSV mappings");
    assert!(e.to_string().contains("highway-env.toml"), "{e}");
    let e = m
        .add(&path("examples/carla.toml"))
        .expect_err("two ROS 2 mappings");
    assert!(
        e.to_string().contains("a ROS 2 mapping is given already"),
        "{e}"
    );
    // Words in a comment or a column's name decide nothing.
    let d = dir("mapping-kinds");
    let csv = d.join("commented.toml");
    let text = std::fs::read_to_string(root().join("examples/highway-env.toml")).expect("mapping");
    std::fs::write(
        &csv,
        format!("# unlike a ROS 2 mapping, no [topics] and no topic = \"/x\"\n{text}"),
    )
    .expect("written");
    let mut m = Maps::default();
    m.add(&csv.to_string_lossy()).expect("still a CSV mapping");
    assert!(m.csv.is_some() && m.ros2.is_none());
    // Text that is no TOML is refused with its place.
    let bad = d.join("bad.toml");
    std::fs::write(&bad, "time = \"t\"\n[objects.ego\n").expect("written");
    let e = Maps::default()
        .add(&bad.to_string_lossy())
        .expect_err("no TOML");
    assert!(e.to_string().contains("bad.toml:2:"), "{e}");
}

#[test]
fn a_drive_of_garbage_lines_keeps_a_bounded_number_of_bad_frame_events() {
    let model = model();
    let d = dir("garbage");
    let path = d.join("garbage.jsonl");
    let lines = tscx_fleet::run::BAD_FRAMES_KEPT * 3;
    std::fs::write(&path, "{\"t\": oops}\n".repeat(lines)).expect("written");
    let b = batch(&model);
    let drive = b.monitor(
        0,
        &tscx_fleet::Input {
            path,
            kind: InputKind::Jsonl,
        },
    );
    assert_eq!(drive.bad_frames, lines as u64, "every bad line is counted");
    let kept = drive
        .events
        .iter()
        .filter(|e| e.kind == tscx_monitor::Kind::BadFrame)
        .count();
    assert_eq!(kept, tscx_fleet::run::BAD_FRAMES_KEPT);
    assert!(
        drive.warnings.iter().any(|w| w.contains("2000 more lines")),
        "{:?}",
        drive.warnings
    );
}

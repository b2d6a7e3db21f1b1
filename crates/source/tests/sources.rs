//! Every kind of source gives the same frames of one drive, numbers what is not a frame,
//! and refuses options that do not go together with a message that says what to give.

use tscx_model::layout::{Layout, SlotFrame};
use tscx_model::{load, Model, SourceFile};
use tscx_source::{Options, Read, Source, SourceError};

const ROOT: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../..");

fn model() -> Model {
    let text = include_str!("../../../examples/overtaking.tsc");
    load(&SourceFile::new("overtaking.tsc", text))
        .model
        .expect("the case study loads")
}

fn path(p: &str) -> String {
    format!("{ROOT}/{p}")
}

/// Every read of a source until its end: (time of each frame, the bad reads).
fn drain(src: &mut Source, layout: &Layout) -> (Vec<f64>, Vec<Read>) {
    let (mut times, mut bad) = (Vec::new(), Vec::new());
    let mut frame = SlotFrame::default();
    loop {
        match src.next(layout, &mut frame).expect("reads") {
            Read::End => return (times, bad),
            Read::Frame { .. } => times.push(frame.t),
            other => bad.push(other),
        }
    }
}

#[test]
fn a_csv_and_a_bag_of_the_same_drive_give_the_same_frames() {
    let m = model();
    let layout = Layout::new(&m);
    let csv = Options {
        input: Some(path("tests/fixtures/highway_overtake_20hz.csv")),
        map: Some(path("examples/highway-env.toml")),
        ..Options::default()
    };
    let bag = Options {
        input: Some(path("tests/fixtures/ros2/highway_overtake.mcap")),
        map: Some(path("tests/fixtures/ros2/highway-env.toml")),
        ..Options::default()
    };
    let mut a = Source::open(&csv, &m, &layout).expect("the CSV opens");
    let mut b = Source::open(&bag, &m, &layout).expect("the bag opens");
    assert!(a.reads_lines() && !b.reads_lines());
    let (ta, bad_a) = drain(&mut a, &layout);
    let (tb, bad_b) = drain(&mut b, &layout);
    assert!(ta.len() > 100, "{} frames", ta.len());
    assert!(bad_a.is_empty() && bad_b.is_empty(), "{bad_a:?} {bad_b:?}");
    assert_eq!(ta.len(), tb.len());
    for (x, y) in ta.iter().zip(&tb) {
        assert!((x - y).abs() < 1e-6, "{x} vs {y}");
    }
    assert_eq!(b.count(), tb.len() as u64);
    assert!(b.last_frame().is_some());
}

#[test]
fn a_bad_line_is_numbered_and_the_next_frame_is_read() {
    let m = model();
    let layout = Layout::new(&m);
    let good =
        std::fs::read_to_string(path("tests/fixtures/overtaking-nominal.jsonl")).expect("fixture");
    let mut lines: Vec<&str> = good.lines().take(3).collect();
    lines.insert(1, "{\"t\": \"soon\"}");
    let file = std::env::temp_dir().join(format!("tscx-source-{}.jsonl", std::process::id()));
    std::fs::write(&file, lines.join("\n")).expect("temp file");
    let o = Options {
        input: Some(file.display().to_string()),
        ..Options::default()
    };
    let mut src = Source::open(&o, &m, &layout).expect("opens");
    let (times, bad) = drain(&mut src, &layout);
    assert_eq!(times.len(), 3);
    match &bad[..] {
        [Read::Bad { number, field, .. }] => {
            assert_eq!(*number, Some(2));
            assert_eq!(field, "t");
        }
        other => panic!("one bad line, not {other:?}"),
    }
    let _ = std::fs::remove_file(file);
}

#[test]
fn options_that_do_not_go_together_say_what_to_give() {
    let m = model();
    let layout = Layout::new(&m);
    let refuse = |o: Options| match Source::open(&o, &m, &layout) {
        Err(SourceError::Usage(s)) => s,
        Err(other) => panic!("a usage error, not {other}"),
        Ok(_) => panic!("refused"),
    };
    let csv = path("tests/fixtures/highway_overtake_20hz.csv");
    assert!(refuse(Options {
        input: Some(csv.clone()),
        ..Options::default()
    })
    .contains("CSV input needs --map"));
    assert!(refuse(Options::default()).contains("--input"));
    assert!(refuse(Options {
        input: Some(csv),
        format: Some("xml".into()),
        ..Options::default()
    })
    .contains("unknown input format `xml`"));
    let bag = path("tests/fixtures/ros2/highway_overtake.mcap");
    assert!(refuse(Options {
        input: Some(bag),
        ..Options::default()
    })
    .contains("ROS 2 data needs --map"));
    match Source::open(
        &Options {
            input: Some(path("does/not/exist.jsonl")),
            ..Options::default()
        },
        &m,
        &layout,
    ) {
        Err(SourceError::Read { path, .. }) => assert!(path.ends_with("exist.jsonl")),
        Err(other) => panic!("a read error, not {other}"),
        Ok(_) => panic!("refused"),
    }
}

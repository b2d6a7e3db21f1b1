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
    let (frames, bad) = frames(src, layout);
    (frames.iter().map(|f| f.t).collect(), bad)
}

/// Every read of a source until its end: (each frame, the bad reads).
fn frames(src: &mut Source, layout: &Layout) -> (Vec<SlotFrame>, Vec<Read>) {
    let (mut frames, mut bad) = (Vec::new(), Vec::new());
    let mut frame = SlotFrame::default();
    loop {
        match src.next(layout, &mut frame).expect("reads") {
            Read::End => return (frames, bad),
            Read::Frame { .. } => frames.push(frame.clone()),
            other => bad.push(other),
        }
    }
}

#[test]
fn a_csv_and_a_bag_of_the_same_drive_give_the_same_frames() {
    // Frame by frame, object by object, slot by slot.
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
    let (fa, bad_a) = frames(&mut a, &layout);
    let (fb, bad_b) = frames(&mut b, &layout);
    assert!(fa.len() > 100, "{} frames", fa.len());
    assert!(bad_a.is_empty() && bad_b.is_empty(), "{bad_a:?} {bad_b:?}");
    assert_eq!(fa.len(), fb.len());
    let mut compared = 0;
    for (x, y) in fa.iter().zip(&fb) {
        assert!((x.t - y.t).abs() < 1e-6, "{} vs {}", x.t, y.t);
        assert_eq!(x.objects.len(), y.objects.len(), "t = {}", x.t);
        assert_eq!(x.id(x.ego.expect("ego")), y.id(y.ego.expect("ego")));
        // Every slot of every object, found by its id: the same value, or missing in both.
        for (i, row) in x.objects.iter().enumerate() {
            let id = x.id(i);
            let j = y
                .find(id)
                .unwrap_or_else(|| panic!("t = {}: no `{id}` in the bag", x.t));
            assert_eq!(row.class, y.objects[j].class);
            for slot in 0..layout.classes[row.class.0].width {
                let (u, v) = (x.slot(i, slot), y.slot(j, slot));
                let name = layout.classes[row.class.0].slot_name(slot);
                // The CARLA bridge's object array carries no light state: the other
                // cars' indicators are missing in the bag, and only they.
                if id != "ego" && name.starts_with("indicators_") {
                    assert!(v.is_nan() && !u.is_nan(), "t = {}: {id}.{name}", x.t);
                    continue;
                }
                let same = (u.is_nan() && v.is_nan()) || (u - v).abs() <= 1e-9 * u.abs().max(1.0);
                assert!(
                    same,
                    "t = {}: {id}.{name}: {u} in the CSV, {v} in the bag",
                    x.t
                );
                compared += usize::from(!u.is_nan());
            }
        }
    }
    assert!(compared > 10 * fa.len(), "{compared} values compared");
    assert_eq!(b.count(), fb.len() as u64);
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

//! The pipeline against the loop it replaces, written out by hand: the same events in
//! the same order; bad lines named by their line; every sink given every step; the
//! stream ended once.

use tscx_model::layout::SlotFrame;
use tscx_model::Model;
use tscx_monitor::{Event, Kind, Monitor, Options};
use tscx_pipeline::{Collect, Flow, Frames, Pipeline, Sink, Source, Step};

fn model(name: &str) -> Model {
    tscx_plan::open(&format!("builtin:{name}"), &[], None)
        .expect("a library model")
        .model
}

/// The reference: the monitor stepped by hand over the simulator's frames.
fn by_hand(model: &Model, frames: &[tscx_model::frame::Frame]) -> Vec<Event> {
    let mut m = Monitor::new(model, Options::default()).expect("compiles");
    let (mut sf, mut events) = (SlotFrame::default(), Vec::new());
    let mut all = Vec::new();
    for f in frames {
        sf.fill(m.layout(), f).expect("a frame of the model");
        m.step(&sf, &mut events);
        all.append(&mut events);
    }
    m.finish(&mut all);
    all
}

fn json(events: &[Event]) -> Vec<String> {
    events.iter().map(|e| e.to_json().to_string()).collect()
}

/// Counts what it is given.
#[derive(Default)]
struct Tally {
    frames: usize,
    skipped: usize,
    events: usize,
    ends: usize,
    finished: usize,
}

impl Sink for Tally {
    fn step(&mut self, step: &Step<'_>) -> std::io::Result<()> {
        match (step.frame, step.end) {
            (_, true) => self.ends += 1,
            (Some(_), false) => self.frames += 1,
            (None, false) => self.skipped += 1,
        }
        self.events += step.events.len();
        Ok(())
    }

    fn finish(&mut self, end: &Step<'_>) -> std::io::Result<()> {
        assert!(end.end && end.events.is_empty());
        self.finished += 1;
        Ok(())
    }
}

#[test]
fn every_library_scenario_gives_the_events_of_the_monitor_stepped_by_hand() {
    for m in tscx_library::MODELS {
        let model = model(m.name);
        for case in m.cases {
            let scenario = tscx_sim::Scenario::builtin(case.scenario).expect("a scenario");
            let frames = tscx_sim::run(&scenario, None);
            let want = by_hand(&model, &frames);
            let monitor = Monitor::new(&model, Options::default()).expect("compiles");
            let (mut collect, mut tally) = (Collect::default(), Tally::default());
            let mut input = Frames::new(frames.iter().cloned());
            let mut p = Pipeline::new(Box::new(monitor))
                .sink(&mut collect)
                .sink(&mut tally);
            p.run(&mut input).expect("runs");
            p.finish(&mut input).expect("ends");
            p.finish(&mut input).expect("a second end does nothing");
            drop(p);
            assert_eq!(json(&collect.events), json(&want), "{}", case.scenario);
            assert!(!want.is_empty());
            assert_eq!(tally.frames, frames.len(), "{}", case.scenario);
            assert_eq!((tally.skipped, tally.ends, tally.finished), (0, 1, 1));
            assert_eq!(tally.events, want.len());
        }
    }
}

#[test]
fn a_bad_line_and_a_frame_back_in_time_are_named_by_their_line() {
    let model = model("overtaking");
    let frames = tscx_sim::run(&tscx_sim::Scenario::builtin("overtaking").expect("s"), None);
    let mut text = String::new();
    for (i, f) in frames.iter().take(40).enumerate() {
        text.push_str(&f.to_json().to_string());
        text.push('\n');
        match i {
            9 => text.push_str("{\"t\": \n"), // line 11: not JSON
            19 => text.push_str(&format!("{}\n", frames[0].to_json())), // line 22: back in time
            _ => {}
        }
    }
    let dir = std::env::temp_dir().join(format!("tscx-pipeline-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let path = dir.join("bad.jsonl");
    std::fs::write(&path, text).expect("written");
    let monitor = Monitor::new(&model, Options::default()).expect("compiles");
    let options = tscx_source::Options {
        input: Some(path.to_string_lossy().into_owned()),
        ..Default::default()
    };
    let mut src = Source::open(&options, &model, monitor.layout()).expect("opens");
    let mut collect = Collect::default();
    let mut p = Pipeline::new(Box::new(monitor)).sink(&mut collect);
    let mut flows = Vec::new();
    loop {
        let f = p.step(&mut src).expect("steps");
        flows.push(f);
        if f == Flow::End {
            break;
        }
    }
    p.finish(&mut src).expect("ends");
    drop(p);
    let bad: Vec<u64> = (collect.events.iter())
        .filter(|e| e.kind == Kind::BadFrame)
        .map(|e| e.frame)
        .collect();
    assert_eq!(bad, vec![11, 22]);
    assert_eq!(flows.iter().filter(|f| **f == Flow::Skipped).count(), 2);
    assert_eq!(flows.iter().filter(|f| **f == Flow::Frame).count(), 40);
}

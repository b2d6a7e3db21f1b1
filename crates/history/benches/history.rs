//! What recording costs the monitor, and how fast the summary of a large history is.
//! Data made here: the simulator's nominal overtaking (30 s at 20 Hz), monitored with the
//! case study's spec; histories in the temporary directory.
// criterion_group! and criterion_main! define public functions without docs.
#![allow(missing_docs)]

use criterion::{criterion_group, criterion_main, BatchSize, Criterion, Throughput};
use tscx_history::{query, Bands, DriveInfo, Policy, Recorder, Store};
use tscx_model::{load, SourceFile};
use tscx_monitor::{Event, Monitor, Options, SlotFrame};

fn temp(name: &str) -> String {
    let p = std::env::temp_dir().join(format!("tscx-bench-{}-{name}.sqlite", std::process::id()));
    let p = p.to_string_lossy().into_owned();
    for s in ["", "-wal", "-shm"] {
        let _ = std::fs::remove_file(format!("{p}{s}"));
    }
    p
}

fn setup() -> (tscx_model::Model, &'static str, Vec<SlotFrame>) {
    let m = tscx_library::model("overtaking").expect("the case study");
    let model = load(&SourceFile::new(m.path, m.spec))
        .model
        .expect("checks");
    let layout = tscx_model::layout::Layout::new(&model);
    let scenario = tscx_sim::Scenario::builtin("overtaking").expect("built in");
    let frames = tscx_sim::run(&scenario, None)
        .iter()
        .map(|f| {
            let mut sf = SlotFrame::default();
            sf.fill(&layout, f).expect("a frame of the model");
            sf
        })
        .collect();
    (model, m.spec, frames)
}

fn info(text: &str) -> DriveInfo {
    DriveInfo {
        source: "simulator:overtaking".into(),
        spec_name: "overtaking".into(),
        spec_text: text.into(),
        options: serde_json::json!({}),
    }
}

fn recording(c: &mut Criterion) {
    let (model, text, frames) = setup();
    let mut g = c.benchmark_group("drive_30s");
    g.throughput(Throughput::Elements(frames.len() as u64));
    g.bench_function("monitor", |b| {
        b.iter_batched_ref(
            || {
                (
                    Monitor::new(&model, Options::default()).expect("compiles"),
                    Vec::new(),
                )
            },
            |(mon, out): &mut (Monitor, Vec<Event>)| {
                for f in &frames {
                    out.clear();
                    mon.step(f, out);
                }
                out.clear();
                mon.finish(out);
            },
            BatchSize::SmallInput,
        )
    });
    // The same drive recorded into one history that grows over the run, as a fleet's
    // drives would be.
    let path = temp("recording");
    let mut store = Store::open(&path).expect("a history");
    let layout = tscx_model::layout::Layout::new(&model);
    g.bench_function("monitor_and_record", |b| {
        b.iter_batched_ref(
            || {
                (
                    Monitor::new(&model, Options::default()).expect("compiles"),
                    Vec::new(),
                )
            },
            |(mon, out): &mut (Monitor, Vec<Event>)| {
                let mut rec = Recorder::new(
                    &mut store,
                    &info(text),
                    &model,
                    &layout,
                    Bands::default(),
                    Policy::default(),
                )
                .expect("a drive");
                for f in &frames {
                    out.clear();
                    mon.step(f, out);
                    rec.step(Some(f), out).expect("recorded");
                }
                out.clear();
                mon.finish(out);
                rec.step(None, out).expect("recorded");
                rec.finish().expect("finished");
            },
            BatchSize::SmallInput,
        )
    });
    g.finish();
    drop(store);
    let _ = std::fs::remove_file(&path);
}

fn summary(c: &mut Criterion) {
    let (model, text, frames) = setup();
    let path = temp("summary");
    let mut store = Store::open(&path).expect("a history");
    let layout = tscx_model::layout::Layout::new(&model);
    // 10,000 drives: the nominal drive's events, recorded without monitoring each again.
    let mut mon = Monitor::new(&model, Options::default()).expect("compiles");
    let mut steps: Vec<Vec<Event>> = Vec::new();
    let mut out = Vec::new();
    for f in &frames {
        out.clear();
        mon.step(f, &mut out);
        steps.push(out.clone());
    }
    out.clear();
    mon.finish(&mut out);
    steps.push(out);
    for _ in 0..10_000 {
        let mut rec = Recorder::new(
            &mut store,
            &info(text),
            &model,
            &layout,
            Bands::default(),
            Policy::default(),
        )
        .expect("a drive");
        for (f, ev) in frames.iter().zip(&steps) {
            let mut ev = ev.clone();
            rec.step(Some(f), &mut ev).expect("recorded");
        }
        let mut last = steps.last().cloned().unwrap_or_default();
        rec.step(None, &mut last).expect("recorded");
        rec.finish().expect("finished");
    }
    store.flush().expect("committed");
    let mut g = c.benchmark_group("history_10000_drives");
    g.sample_size(10);
    g.bench_function("summary", |b| {
        b.iter(|| query::summary(&mut store).expect("a summary"))
    });
    g.finish();
    drop(store);
    let _ = std::fs::remove_file(&path);
}

criterion_group!(benches, recording, summary);
criterion_main!(benches);

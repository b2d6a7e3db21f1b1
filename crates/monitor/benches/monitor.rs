//! Monitor benchmarks on data generated here: the paper's model on a synthetic nominal
//! overtaking, a scaled model (1,000 explanations, 50 objects per frame), and the whole
//! path from JSON Lines text to events.
// criterion_group! and criterion_main! define public functions without docs.
#![allow(missing_docs)]

use criterion::{black_box, criterion_group, criterion_main, BatchSize, Criterion, Throughput};
use tscx_io::Decoder;

mod data;
use data::{frames, model, scaled_frame, scaled_spec};
use tscx_monitor::eval::Evaluator;
use tscx_monitor::predict::{Motion, Predictor};
use tscx_monitor::uncertain::{EnterOn, ErrorModel, UncertainMonitor};
use tscx_monitor::{compile, Monitor, Options, SlotFrame};

fn paper_model(c: &mut Criterion) {
    let m = model(data::OVERTAKING);
    let (lines, fs) = frames(&m, 2000);
    let compiled = compile(&m).unwrap();
    let mut g = c.benchmark_group("paper_model");
    g.throughput(Throughput::Elements(1));
    // V(σ, E): the four context monitors on one frame.
    g.bench_function("contexts_per_frame", |b| {
        let mut ev = Evaluator::new(&compiled).expect("the tapes build");
        let mut out = vec![Default::default(); compiled.contexts.len()];
        // The frames in turn, without a division per frame (a 64-bit one costs about a
        // third of what is being measured).
        let mut next = fs.iter().cycle();
        b.iter(|| {
            let Some(f) = next.next() else { return };
            ev.begin_frame();
            ev.contexts(&compiled, f, &mut out);
            black_box(&out);
        })
    });
    g.finish();
    // The whole monitor step: contexts, transitions, manoeuvre tracking, events.
    let mut g = c.benchmark_group("paper_model_200_frames");
    g.throughput(Throughput::Elements(200));
    // A fresh monitor for every 200 frames, so that time keeps advancing within a run.
    g.bench_function("monitor_step", |b| {
        b.iter_batched_ref(
            || (Monitor::new(&m, Options::default()).unwrap(), Vec::new()),
            |(mon, out)| {
                for f in &fs[..200] {
                    out.clear();
                    mon.step(f, out);
                }
            },
            BatchSize::SmallInput,
        )
    });
    // The step with a look-ahead of 5 s at 10 predicted frames a second.
    g.bench_function("monitor_step_look_ahead_5s", |b| {
        b.iter_batched_ref(
            || {
                let mon = Monitor::new(&m, Options::default()).unwrap();
                let pred =
                    Predictor::new(&m, &mon.compiled, 5.0, 0.1, Motion::ConstantVelocity).unwrap();
                (mon, pred, Vec::new())
            },
            |(mon, pred, out)| {
                for f in &fs[..200] {
                    out.clear();
                    mon.step(f, out);
                    pred.step(mon, f, out);
                }
            },
            BatchSize::SmallInput,
        )
    });
    // The same step under an error model, both readings: absolute bounds (positions
    // ±0.3 m, speeds ±0.2 m/s, folded into the atoms), and with a relative part and a
    // bound for one object (written into each frame by the error stage).
    for (name, entries) in [
        ("monitor_step_error_model", &["pos=0.3", "v=0.2"][..]),
        (
            "monitor_step_error_model_per_frame",
            &["pos=0.3", "v=0.2+2%", "van.pos=0.5"][..],
        ),
    ] {
        let mut em = ErrorModel::default();
        for e in entries {
            em.push(e).unwrap();
        }
        em.check(&m).unwrap();
        // Frames laid out with room for their bounds.
        let layout = UncertainMonitor::new(&m, &em, Options::default(), EnterOn::Definite)
            .unwrap()
            .layout()
            .clone();
        let mut d = Decoder::default();
        let boxed: Vec<SlotFrame> = (lines[..200].iter())
            .map(|l| {
                let mut f = SlotFrame::default();
                d.decode(&layout, l, &mut f).expect("decodes");
                f
            })
            .collect();
        g.bench_function(name, |b| {
            b.iter_batched_ref(
                || {
                    let mon = UncertainMonitor::new(&m, &em, Options::default(), EnterOn::Definite)
                        .unwrap();
                    (mon, boxed.clone(), Vec::new())
                },
                |(mon, frames, out)| {
                    for f in frames.iter_mut() {
                        out.clear();
                        mon.step(f, out);
                    }
                },
                BatchSize::SmallInput,
            )
        });
    }
    g.finish();
}

fn scaled(c: &mut Criterion) {
    let m = model(&scaled_spec());
    let compiled = compile(&m).unwrap();
    let f = scaled_frame(&compiled);
    assert_eq!(f.objects.len(), 50);
    let mut g = c.benchmark_group("scale_1000_explanations_50_objects");
    g.sample_size(20);
    g.throughput(Throughput::Elements(1));
    g.bench_function("contexts_per_frame", |b| {
        let mut ev = Evaluator::new(&compiled).expect("the tapes build");
        let mut out = vec![Default::default(); compiled.contexts.len()];
        b.iter(|| {
            ev.begin_frame();
            ev.contexts(&compiled, &f, &mut out);
            black_box(&out);
        })
    });
    g.finish();
}

fn end_to_end(c: &mut Criterion) {
    let m = model(data::OVERTAKING);
    let (lines, _) = frames(&m, 2000);
    let text: String = lines.iter().map(|l| format!("{l}\n")).collect();
    let mut g = c.benchmark_group("end_to_end_jsonl");
    g.throughput(Throughput::Elements(lines.len() as u64));
    g.sample_size(20);
    // The same drive in an OpenDRIVE map's frame (laid on SUMO's curved motorway): each
    // frame's positions located on the map and its lane lines filled before monitoring.
    let (mapped, stage) = data::on_curved_map(&m, &lines);
    for (name, text, stage) in [
        ("decode_and_monitor", &text, None),
        ("decode_map_and_monitor", &mapped, Some(&stage)),
    ] {
        g.bench_function(name, |b| {
            b.iter_batched_ref(
                || {
                    (
                        Monitor::new(&m, Options::default()).unwrap(),
                        Vec::new(),
                        SlotFrame::default(),
                    )
                },
                |(mon, out, f)| data::drive(text, stage, mon, f, out),
                BatchSize::SmallInput,
            )
        });
    }
    g.bench_function("decode_only", |b| {
        let c = compile(&m).unwrap();
        let mut d = Decoder::default();
        let mut f = SlotFrame::default();
        b.iter(|| {
            for l in &lines {
                d.decode(&c.layout, l, &mut f).unwrap();
            }
        })
    });
    g.finish();
}

/// One frame of `n` cars besides ego and the road, as JSON Lines: decoding it (ids checked
/// for duplicates) and monitoring it must grow linearly with `n`.
fn crowd(n: usize) -> String {
    let mut objects = vec![
        r#"{"id":"ego","class":"Car","pos":{"x":0.0,"y":-1.75},"v":27.0,"indicators_left":false,"indicators_right":false}"#.to_string(),
        r#"{"id":"road","class":"DoubleLane","yR":-3.5,"yM":0.0,"yL":3.5}"#.to_string(),
    ];
    for i in 0..n {
        let y = if i % 2 == 0 { -1.75 } else { 1.75 };
        objects.push(format!(
            r#"{{"id":"c{i}","class":"Car","pos":{{"x":{}.0,"y":{y}}},"v":20.0}}"#,
            10 + i
        ));
    }
    format!(
        r#"{{"t":0.0,"ego":"ego","objects":[{}]}}"#,
        objects.join(",")
    )
}

fn many_objects(c: &mut Criterion) {
    let m = model(data::OVERTAKING);
    let mut g = c.benchmark_group("frame_of_many_objects");
    g.sample_size(10);
    for n in [1000, 8000] {
        let line = crowd(n);
        g.throughput(Throughput::Elements(n as u64));
        g.bench_function(format!("decode_and_monitor_{n}"), |b| {
            b.iter_batched_ref(
                || {
                    (
                        Monitor::new(&m, Options::default()).unwrap(),
                        Vec::new(),
                        SlotFrame::default(),
                        Decoder::default(),
                    )
                },
                |(mon, out, f, d)| {
                    d.decode(mon.layout(), &line, f).unwrap();
                    mon.step(f, out);
                },
                BatchSize::SmallInput,
            )
        });
    }
    g.finish();
}

criterion_group!(benches, paper_model, scaled, end_to_end, many_objects);
criterion_main!(benches);

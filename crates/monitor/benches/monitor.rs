//! Monitor benchmarks on data generated here: the paper's model on a synthetic nominal
//! overtaking, a scaled model (1,000 explanations, 50 objects per frame), and the whole
//! path from JSON Lines text to events.

use criterion::{black_box, criterion_group, criterion_main, BatchSize, Criterion, Throughput};
use tscx_io::Decoder;

mod data;
use data::{frames, model};
use tscx_monitor::eval::Evaluator;
use tscx_monitor::{compile, Monitor, Options, SlotFrame};

fn paper_model(c: &mut Criterion) {
    let m = model(data::OVERTAKING);
    let (_, fs) = frames(&m, 2000);
    let compiled = compile(&m).unwrap();
    let mut g = c.benchmark_group("paper_model");
    g.throughput(Throughput::Elements(1));
    // V(σ, E): the four context monitors on one frame.
    g.bench_function("contexts_per_frame", |b| {
        let mut ev = Evaluator::new(&compiled);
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
    g.finish();
}

/// 1,000 explanations over lanes, distances, speeds and indicators; 49 cars and a road.
fn scaled_spec() -> String {
    let mut s = String::from(
        "class Car { pos: vec2 [m]; v: real [m/s]; indicators_left, indicators_right: bool }\n\
         class DoubleLane { yR, yM, yL: real [m]; lane right = yR .. yM; lane left = yM .. yL }\n\
         ego: Car\nrole other: Car\nrole lane: DoubleLane\n\
         manoeuvre go_left = node { ego in lane left }\nmanoeuvre go_right = node { ego in lane right }\n",
    );
    for i in 0..1000 {
        let (me, them) = [
            ("right", "right"),
            ("right", "left"),
            ("left", "right"),
            ("left", "left"),
        ][i % 4];
        let d = 5 + (i / 4) % 60;
        let ind = if (i / 240) % 2 == 0 {
            "not ego.indicators_left"
        } else {
            "ego.indicators_left"
        };
        let speed = if i % 3 == 0 {
            "ego faster than other"
        } else {
            "ego not faster than other"
        };
        s.push_str(&format!(
            "situation S{i} {{ ego in lane {me}; other in lane {them}; distance ego -> other <= {d} m; ego behind other; {speed}; {ind} }}\n\
             explanation e{i} {{ context S{i}\n expectable go_left\n unexpectable go_right }}\n"
        ));
    }
    s
}

fn scaled_frame(c: &tscx_monitor::Compiled) -> SlotFrame {
    let mut objs = vec![r#"{"id":"ego","class":"Car","pos":{"x":0.0,"y":-1.75},"v":25.0,"indicators_left":false,"indicators_right":false}"#.to_string()];
    for k in 0..48 {
        let x = -120.0 + 5.0 * k as f64;
        let y = if k % 2 == 0 { -1.75 } else { 1.75 };
        objs.push(format!(r#"{{"id":"c{k}","class":"Car","pos":{{"x":{x},"y":{y}}},"v":{},"indicators_left":false,"indicators_right":false}}"#, 20 + k % 10));
    }
    objs.push(r#"{"id":"road","class":"DoubleLane","yR":-3.5,"yM":0.0,"yL":3.5}"#.to_string());
    let line = format!(r#"{{"t":0.0,"ego":"ego","objects":[{}]}}"#, objs.join(","));
    let mut f = SlotFrame::default();
    Decoder::default()
        .decode(&c.layout, &line, &mut f)
        .expect("decodes");
    f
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
        let mut ev = Evaluator::new(&compiled);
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
    g.bench_function("decode_and_monitor", |b| {
        b.iter_batched_ref(
            || {
                (
                    Monitor::new(&m, Options::default()).unwrap(),
                    Vec::new(),
                    SlotFrame::default(),
                )
            },
            |(mon, out, f)| {
                let mut input = tscx_io::Input::jsonl(text.as_bytes());
                while let Ok(next) = input.next(mon.layout(), f) {
                    match next {
                        tscx_io::Next::Frame => {
                            out.clear();
                            mon.step(f, out);
                        }
                        tscx_io::Next::End => break,
                        tscx_io::Next::Bad { .. } => unreachable!("the generated frames are valid"),
                    }
                }
            },
            BatchSize::SmallInput,
        )
    });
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

criterion_group!(benches, paper_model, scaled, end_to_end);
criterion_main!(benches);

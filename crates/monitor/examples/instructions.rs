//! A fixed amount of monitoring work on the benchmarks' data, for counting instructions
//! (the stable measure on a shared machine), e.g.
//!
//! ```text
//! valgrind --tool=callgrind target/release/examples/instructions contexts 100000
//! ```
//!
//! Run it for two counts and divide the difference of the totals by the difference of
//! the counts: that is the cost per frame, without the set-up. Stages: `contexts` (the
//! four context monitors), `scale` (the 1,000 contexts of the scaled model on its frame
//! of 50 objects), `step` (the whole monitor step; in whole runs of 2,000 frames), `decode` (JSON Lines to slot
//! frames), `end-to-end` (reading, decoding and monitoring; in whole runs of 2,000 frames),
//! `end-to-end-map` (the same drive in an OpenDRIVE map's frame, located on the map).

#[path = "../benches/data/mod.rs"]
mod data;

use std::hint::black_box;

use tscx_io::Decoder;
use tscx_monitor::eval::Evaluator;
use tscx_monitor::{compile, Monitor, Options, SlotFrame};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let (Some(stage), Some(n)) = (args.get(1), args.get(2).and_then(|n| n.parse().ok())) else {
        eprintln!("usage: instructions contexts|step|scale|decode|end-to-end FRAMES");
        std::process::exit(2);
    };
    let n: usize = n;
    let m = data::model(data::OVERTAKING);
    let c = compile(&m).expect("the case study compiles");
    let (lines, frames) = data::frames(&m, 2000);
    if std::env::var_os("TAPE_DUMP").is_some() {
        let ev = Evaluator::new(&c).expect("the tapes build");
        for t in &ev.tapes().groups {
            eprintln!("{t:#?}");
        }
    }
    match stage.as_str() {
        "contexts" => {
            let mut ev = Evaluator::new(&c).expect("the tapes build");
            let mut out = vec![Default::default(); c.contexts.len()];
            for f in frames.iter().cycle().take(n) {
                ev.begin_frame();
                ev.contexts(&c, f, &mut out);
                black_box(&out);
            }
        }
        "step" => {
            // As in the benchmark: the 2,000 frames over and over, a fresh monitor each
            // time so that time keeps advancing.
            let mut out = Vec::new();
            for _ in 0..n.div_ceil(frames.len()) {
                let mut mon = Monitor::new(&m, Options::default()).expect("compiles");
                for f in &frames {
                    out.clear();
                    mon.step(f, &mut out);
                    black_box(&out);
                }
            }
        }
        "scale" => {
            // The scaled model's one frame, as in the benchmark.
            let m = data::model(&data::scaled_spec());
            let c = compile(&m).expect("the scaled spec compiles");
            let f = data::scaled_frame(&c);
            let mut ev = Evaluator::new(&c).expect("the tapes build");
            let mut out = vec![Default::default(); c.contexts.len()];
            for _ in 0..n {
                ev.begin_frame();
                ev.contexts(&c, &f, &mut out);
                black_box(&out);
            }
        }
        "decode" => {
            let mut d = Decoder::default();
            let mut f = SlotFrame::default();
            for line in lines.iter().cycle().take(n) {
                d.decode(&c.layout, line, &mut f)
                    .expect("the generated frames decode");
                black_box(&f);
            }
        }
        "end-to-end" | "end-to-end-map" => {
            // As in the benchmark: the 2,000 lines over and over, a fresh monitor each time
            // so that time keeps advancing; `-map`: the same drive in an OpenDRIVE map's
            // frame, located on the map first.
            let text: String = lines.iter().map(|l| format!("{l}\n")).collect();
            let (text, road) = if stage == "end-to-end-map" {
                let (mapped, road) = data::on_curved_map(&m, &lines);
                (mapped, Some(road))
            } else {
                (text, None)
            };
            let mut out = Vec::new();
            let mut f = SlotFrame::default();
            for _ in 0..n.div_ceil(lines.len()) {
                let mut mon = Monitor::new(&m, Options::default()).expect("compiles");
                data::drive(&text, road.as_ref(), &mut mon, &mut f, &mut out);
            }
        }
        other => {
            eprintln!("unknown stage `{other}`");
            std::process::exit(2);
        }
    }
}

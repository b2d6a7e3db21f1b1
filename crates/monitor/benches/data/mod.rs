//! The data the benchmarks and the instruction-count example share: a synthetic nominal
//! overtaking on the paper's model, generated here.

use tscx_io::Decoder;
use tscx_model::{load, Model, SourceFile};
use tscx_monitor::{compile, SlotFrame};

pub const OVERTAKING: &str = include_str!("../../../../examples/overtaking.tsc");

pub fn model(text: &str) -> Model {
    load(&SourceFile::new("bench.tsc", text))
        .model
        .expect("the spec checks")
}

/// One frame of a nominal overtaking at time t (ego overtakes a slower van), as JSON.
pub fn overtaking_line(t: f64) -> String {
    let phase = t % 25.0;
    let gap = 45.0 - 3.0 * phase;
    let y = if phase < 7.5 {
        -1.75
    } else if phase < 10.0 {
        -1.75 + 3.5 * (phase - 7.5) / 2.5
    } else if phase < 14.5 {
        1.75
    } else {
        (1.75 - 3.5 * (phase - 14.5) / 2.5).max(-1.75)
    };
    let left = (7.0..10.5).contains(&phase);
    let right = (14.0..17.5).contains(&phase);
    format!(
        r#"{{"t":{t:.2},"ego":"ego","objects":[{{"id":"ego","class":"Car","pos":{{"x":{:.3},"y":{y:.3}}},"v":25.0,"indicators_left":{left},"indicators_right":{right}}},{{"id":"van","class":"Car","pos":{{"x":{:.3},"y":-1.75}},"v":22.0,"indicators_left":false,"indicators_right":false}},{{"id":"road","class":"DoubleLane","yR":-3.5,"yM":0.0,"yL":3.5}}]}}"#,
        25.0 * t,
        25.0 * t + gap
    )
}

pub fn frames(model: &Model, n: usize) -> (Vec<String>, Vec<SlotFrame>) {
    let c = compile(model).expect("compiles");
    let mut d = Decoder::default();
    let lines: Vec<String> = (0..n).map(|i| overtaking_line(i as f64 * 0.05)).collect();
    let frames = lines
        .iter()
        .map(|l| {
            let mut f = SlotFrame::default();
            d.decode(&c.layout, l, &mut f).expect("decodes");
            f
        })
        .collect();
    (lines, frames)
}

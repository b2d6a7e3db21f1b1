//! The data the benchmarks and the instruction-count example share, generated here: a
//! synthetic nominal overtaking on the paper's model, and a scaled model (1,000
//! explanations, 50 objects per frame).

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

/// 1,000 explanations over lanes, distances, speeds and indicators; 49 cars and a road.
pub fn scaled_spec() -> String {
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

pub fn scaled_frame(c: &tscx_monitor::Compiled) -> SlotFrame {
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

/// The lines laid on SUMO's curved motorway (`tests/fixtures/maps/curved-motorway-2.xodr`),
/// positions in its map frame to the millimetre (as recordings and the simulator write
/// them), with the map stage that takes them back to the road frame.
#[allow(dead_code)]
pub fn on_curved_map(model: &Model, lines: &[String]) -> (String, tscx_io::road::RoadStage) {
    let map = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../tests/fixtures/maps/curved-motorway-2.xodr");
    let net = tscx_map::load(&map).expect("the map");
    let mm = |v: f64| (v * 1000.0).round() / 1000.0;
    let text: String = lines
        .iter()
        .map(|l| {
            let mut v: serde_json::Value = serde_json::from_str(l).expect("a frame");
            for o in v["objects"].as_array_mut().into_iter().flatten() {
                if let (Some(x), Some(y)) = (o["pos"]["x"].as_f64(), o["pos"]["y"].as_f64()) {
                    let (mx, my) = net.to_map(0, 200.0 + x, (y - 3.5) * 3.2 / 3.5);
                    o["pos"] = serde_json::json!({"x": mm(mx), "y": mm(my)});
                }
            }
            format!("{v}\n")
        })
        .collect();
    let spec = tscx_io::road::MapSpec {
        file: map.to_string_lossy().into_owned(),
        objects: None,
        road: None,
        lanes: None,
        yaw: None,
    };
    let layout = tscx_monitor::Layout::new(model);
    let stage = tscx_io::road::RoadStage::new(&spec, net, model, &layout, "bench.toml", "", None)
        .expect("the map stage");
    (text, stage)
}

/// Read, decode (and, with a map stage, locate) and monitor every line of `text`.
#[allow(dead_code)]
pub fn drive(
    text: &str,
    stage: Option<&tscx_io::road::RoadStage>,
    mon: &mut tscx_monitor::Monitor,
    f: &mut SlotFrame,
    out: &mut Vec<tscx_monitor::Event>,
) {
    let mut input = tscx_io::Input::jsonl(text.as_bytes());
    while let Ok(tscx_io::Next::Frame) = input.next(mon.layout(), f) {
        if let Some(stage) = stage {
            stage.apply(f);
        }
        out.clear();
        mon.step(f, out);
        std::hint::black_box(&out);
    }
}

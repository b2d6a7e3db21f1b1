//! Shared by the analysis tests: loading specs and replaying witnesses through the
//! monitor, which must agree with every witness.
#![allow(dead_code)]

use tscx_analysis::Finding;
use tscx_model::eval::Truth;
use tscx_model::frame::Frame;
use tscx_model::layout::SlotFrame;
use tscx_model::{Model, SourceFile};
use tscx_monitor::compile::compile;
use tscx_monitor::eval::{Binding, Evaluator, UNBOUND};
use tscx_monitor::track::Tracker;

pub fn load_file(path: &str) -> (Model, SourceFile) {
    let text = std::fs::read_to_string(format!("{}/../../{path}", env!("CARGO_MANIFEST_DIR")))
        .expect("fixture");
    load_text(path, &text)
}

pub fn load_text(name: &str, text: &str) -> (Model, SourceFile) {
    let file = SourceFile::new(name, text);
    let checked = tscx_model::load(&file);
    let model = checked.model.unwrap_or_else(|| {
        let msgs: Vec<String> = checked
            .diagnostics
            .iter()
            .map(|d| d.headline(&file))
            .collect();
        panic!("spec does not check:\n{}", msgs.join("\n"))
    });
    (model, file)
}

/// The object model of the case study, for small test specs.
pub const PRELUDE: &str = "
class Car {
  pos: vec2 [m]
  v: real [m/s]
  indicators_left: bool
  invariant v >= 0
}
class DoubleLane {
  yR, yM, yL: real [m]
  lane right = yR .. yM
  lane left = yM .. yL
  invariant yR < yM < yL
}
ego: Car
role other: Car
role lane: DoubleLane
";

pub fn spec(body: &str) -> Model {
    load_text("test.tsc", &format!("{PRELUDE}{body}")).0
}

/// The monitor's verdict on each explanation's context in one frame.
pub fn monitor_contexts(model: &Model, frame: &Frame) -> Vec<(String, Truth)> {
    let c = compile(model).expect("compiles");
    let mut sf = SlotFrame::default();
    sf.fill(&c.layout, frame).expect("the witness lays out");
    let mut ev = Evaluator::new(&c).expect("the tapes build");
    ev.exact = true;
    ev.begin_frame();
    (0..c.contexts.len())
        .map(|ci| {
            let e = &model.explanations[c.contexts[ci].explanation];
            let name = model.situations[e.context.0].name.clone();
            (name, ev.context(&c, ci, &sf).truth)
        })
        .collect()
}

pub fn monitor_context(model: &Model, frame: &Frame, situation: &str) -> Truth {
    monitor_contexts(model, frame)
        .into_iter()
        .find(|(n, _)| n == situation)
        .map(|(_, t)| t)
        .unwrap_or_else(|| panic!("no explanation has the context {situation}"))
}

/// Whether the monitor's online tracker sees `manoeuvre` complete at the last frame of
/// `frames`, starting at the first, with roles bound to the objects of the same name.
pub fn monitor_completes(model: &Model, frames: &[Frame], manoeuvre: &str) -> bool {
    let c = compile(model).expect("compiles");
    let mi = model.manoeuvre(manoeuvre).expect("manoeuvre").0;
    let chart = c
        .manoeuvres
        .iter()
        .flatten()
        .find(|(m, _, _)| *m == mi)
        .map(|(_, _, ch)| ch.clone())
        .expect("the manoeuvre belongs to an explanation");
    let min = |n: usize| c.nodes[n].min_duration;
    let mut tracker = Tracker::new(&chart, &min, &|_| false);
    let mut ev = Evaluator::new(&c).expect("the tapes build");
    let mut sf = SlotFrame::default();
    let mut done = None;
    for (k, f) in frames.iter().enumerate() {
        sf.fill(&c.layout, f).expect("the witness lays out");
        let mut b: Binding = [UNBOUND; tscx_monitor::compile::MAX_ROLES];
        for (r, role) in model.roles.iter().enumerate() {
            if let Some(i) = f.object(&role.name) {
                b[r] = i as u32;
            }
        }
        ev.begin_frame();
        let truths: Vec<bool> = (0..c.nodes.len())
            .map(|n| ev.node(&c, n, &sf, &b).truth == Truth::True)
            .collect();
        done = tracker.step(k as u64, f.t, &|n| truths[n], 0, &min);
    }
    done.is_some_and(|s| s.frame == 0)
}

pub fn subjects(findings: &[Finding]) -> Vec<(String, Vec<String>)> {
    findings
        .iter()
        .map(|f| (f.kind.name().to_string(), f.subjects.clone()))
        .collect()
}

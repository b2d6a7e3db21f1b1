//! Every model of the library holds what it declares: its spec checks and the analysis
//! finds nothing even when strict, and each scenario, simulated and monitored, gives
//! exactly the outcomes listed for it.

use tscx_library::MODELS;
use tscx_model::eval::{Evaluator, Truth};
use tscx_model::frame::Frame;
use tscx_model::{load, Chart, Model, SourceFile};
use tscx_monitor::{Event, Kind, Monitor, Options, SlotFrame};

fn spec(m: &tscx_library::Model) -> Model {
    let checked = load(&SourceFile::new(m.path, m.spec));
    assert!(
        checked.diagnostics.is_empty(),
        "{}: {:?}",
        m.path,
        checked.diagnostics
    );
    checked.model.expect("the spec checks")
}

#[test]
fn every_spec_is_clean_under_the_strict_analysis() {
    for m in MODELS {
        let model = spec(m);
        let options = tscx_analysis::Options {
            strict: true,
            ..tscx_analysis::Options::default()
        };
        let a = tscx_analysis::analyse(&model, &options);
        let found: Vec<&str> = a.findings.iter().map(|f| f.message.as_str()).collect();
        assert!(found.is_empty(), "{}: {found:#?}", m.name);
        assert!(a.skipped.is_empty(), "{}: {:?}", m.name, a.skipped);
    }
}

#[test]
fn every_scenario_gives_the_outcomes_its_model_declares() {
    assert!(MODELS.len() >= 2);
    for m in MODELS {
        let model = spec(m);
        assert!(!m.cases.is_empty(), "{} has no scenario", m.name);
        for c in m.cases {
            let scenario = tscx_sim::Scenario::builtin(c.scenario)
                .unwrap_or_else(|| panic!("no built-in scenario `{}`", c.scenario));
            let options = Options {
                debounce: c.debounce,
                hysteresis: c.hysteresis,
                exact: c.hysteresis > 0.0,
                ..Options::default()
            };
            let mut monitor = Monitor::new(&model, options).expect("compiles");
            let (mut sf, mut events): (SlotFrame, Vec<Event>) = Default::default();
            let mut all = Vec::new();
            for f in tscx_sim::run(&scenario, None) {
                sf.fill(monitor.layout(), &f).expect("a frame of the model");
                monitor.step(&sf, &mut events);
                all.append(&mut events);
            }
            monitor.finish(&mut all);
            let got: Vec<(String, String, String)> = all
                .iter()
                .filter(|e| e.kind == Kind::Outcome)
                .map(|e| {
                    (
                        e.explanation.clone().unwrap_or_default(),
                        e.outcome.map(|o| o.name()).unwrap_or("").to_string(),
                        e.manoeuvre.clone().unwrap_or_default(),
                    )
                })
                .collect();
            let want: Vec<(String, String, String)> = c
                .outcomes
                .iter()
                .map(|(e, k, m)| (e.to_string(), k.to_string(), m.to_string()))
                .collect();
            assert_eq!(got, want, "{} / {}", m.name, c.scenario);
            // Ante-hoc: no manoeuvre began before its explanation was shown.
            for e in all.iter().filter(|e| e.kind == Kind::Outcome) {
                if let Some(lead) = e.lead_time {
                    assert!(lead >= 0.0, "{} / {}: {e:?}", m.name, c.scenario);
                }
            }
        }
    }
}

/// One frame at sea in the own ship's frame (x ahead, y to port): ego at the origin,
/// 5 m/s on its course, and `other` at relative bearing `bearing` (degrees, clockwise
/// from the bow) and range `range`, 8 m/s on a course 0.1 rad to starboard of ours,
/// neither turning.
fn at_sea(bearing: f64, range: f64) -> Frame {
    let b = bearing.to_radians();
    let (x, y) = (range * b.cos(), -range * b.sin());
    let line = format!(
        r#"{{"t": 0.0, "ego": "ego", "objects": [
        {{"id": "ego", "class": "Vessel", "pos": {{"x": 0.0, "y": 0.0}}, "v": 5.0, "course": 0.0, "turn": 0.0}},
        {{"id": "other", "class": "Vessel", "pos": {{"x": {x}, "y": {y}}}, "v": 8.0, "course": 0.1, "turn": 0.0}}]}}"#
    );
    Frame::from_json(&line.replace('\n', "")).expect("a frame of the COLREG model")
}

/// COLREG Rule 13(b): a vessel is overtaking "when coming up with another vessel from a
/// direction more than 22.5 degrees abaft her beam", that is at a relative bearing
/// strictly between 112.5° and 247.5°. At every 5° of bearing, inside `astern`, a
/// faster vessel on a course near ours is in `being_overtaken`'s context exactly there,
/// for the reference evaluator and for the monitor; and `keep_course`'s last node (it
/// has drawn forward of that sector) holds exactly everywhere else.
#[test]
fn colreg_overtaking_is_coming_up_from_more_than_22_5_degrees_abaft_the_beam() {
    let lib = tscx_library::model("colreg").expect("the COLREG model");
    let model = spec(lib);
    let eval = Evaluator::new(&model);
    let overtaken = (model.situations.iter())
        .find(|s| s.name == "overtaken")
        .expect("the overtaken situation")
        .node;
    let keep_course = (model.manoeuvres.iter())
        .find(|m| m.name == "keep_course")
        .expect("the keep_course manoeuvre");
    let Chart::Seq(parts) = &keep_course.chart else {
        panic!("keep_course is a sequence: {:?}", keep_course.chart)
    };
    let Some(Chart::Node(drawn_forward)) = parts.last() else {
        panic!("keep_course ends in a node: {parts:?}")
    };
    for deg in (0..360).step_by(5) {
        let f = at_sea(f64::from(deg), 500.0);
        // The rule's own geometry: the bearing of the other vessel from atan2.
        let (ego, other) = (
            f.object("ego").expect("ego"),
            f.object("other").expect("other"),
        );
        let Some(tscx_model::frame::Value::Vec2(x, y)) = f.objects[other].get("pos") else {
            panic!("no position")
        };
        let bearing = (-y).atan2(x).to_degrees().rem_euclid(360.0);
        let abaft = bearing > 112.5 && bearing < 247.5;
        assert_eq!(
            eval.verdict(&f, overtaken),
            Truth::from_bool(abaft),
            "bearing {deg}° ({bearing:.3}°)"
        );
        assert_eq!(
            eval.node(&f, &vec![Some(ego), Some(other)], *drawn_forward),
            Truth::from_bool(!abaft),
            "keep_course's last node at bearing {deg}°"
        );
        let mut monitor = Monitor::new(&model, Options::default()).expect("compiles");
        let (mut sf, mut events) = (SlotFrame::default(), Vec::new());
        sf.fill(monitor.layout(), &f).expect("a frame of the model");
        monitor.step(&sf, &mut events);
        let entered: Vec<&str> = (events.iter())
            .filter(|e| e.kind == Kind::Enter)
            .filter_map(|e| e.explanation.as_deref())
            .collect();
        assert_eq!(
            entered.contains(&"being_overtaken"),
            abaft,
            "bearing {deg}°: entered {entered:?}"
        );
    }
}

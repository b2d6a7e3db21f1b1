//! Look-ahead: kinematic predictions of the contexts to come, on simulated drives and on
//! scenes that do not move.

use proptest::prelude::*;
use tscx_model::frame::{Frame, Object, Value};
use tscx_model::{load, Model, SourceFile};
use tscx_monitor::predict::{Motion, Predictor};
use tscx_monitor::{Event, Kind, Monitor, Options, SlotFrame};

fn case_study() -> Model {
    load(&SourceFile::new(
        "overtaking.tsc",
        include_str!("../../../../examples/overtaking.tsc"),
    ))
    .model
    .expect("the case study checks")
}

/// Every event of a built-in scenario, monitored with a look-ahead of `horizon`.
fn run(scenario: &str, horizon: f64, motion: Motion) -> Vec<Event> {
    run_with(scenario, horizon, motion, false)
}

/// The same, with the explanation model's predictions when `model_too`.
fn run_with(scenario: &str, horizon: f64, motion: Motion, model_too: bool) -> Vec<Event> {
    let model = case_study();
    let frames = tscx_sim::run(&tscx_sim::Scenario::builtin(scenario).unwrap(), None);
    let mut mon = Monitor::new(&model, Options::default()).unwrap();
    let mut pred = Predictor::new(&model, &mon.compiled, horizon, 0.1, motion).unwrap();
    if model_too {
        let mut table = vec![Vec::new(); model.explanations.len()];
        for n in tscx_analysis::next_contexts(&model, &tscx_analysis::Options::default()) {
            table[n.explanation].extend(n.next);
        }
        pred = pred.with_next(table);
    }
    let (mut sf, mut out) = (SlotFrame::default(), Vec::new());
    for f in &frames {
        sf.fill(mon.layout(), f).unwrap();
        mon.step(&sf, &mut out);
        pred.step(&mon, &sf, &mut out);
    }
    out
}

#[test]
fn no_look_ahead_predicts_nothing() {
    for s in ["overtaking", "abort", "blocked"] {
        let events = run(s, 0.0, Motion::ConstantVelocity);
        assert!(
            !events
                .iter()
                .any(|e| matches!(e.kind, Kind::Predict | Kind::Withdraw)),
            "{s}"
        );
    }
}

#[test]
fn a_scene_that_does_not_move_is_predicted_as_it_is() {
    // The nominal drive's first frame, over and over, 0.05 s apart: every velocity is 0,
    // so every predicted frame is the present one and no context is predicted that does
    // not hold now.
    let model = case_study();
    let mut first =
        tscx_sim::run(&tscx_sim::Scenario::builtin("overtaking").unwrap(), None).remove(0);
    let mut mon = Monitor::new(&model, Options::default()).unwrap();
    let mut pred = Predictor::new(
        &model,
        &mon.compiled,
        5.0,
        0.1,
        Motion::ConstantAcceleration,
    )
    .unwrap();
    let (mut sf, mut out) = (SlotFrame::default(), Vec::new());
    for k in 0..100 {
        first.t = k as f64 * 0.05;
        sf.fill(mon.layout(), &first).unwrap();
        mon.step(&sf, &mut out);
        pred.step(&mon, &sf, &mut out);
    }
    assert!(!out.iter().any(|e| e.kind == Kind::Predict), "{out:#?}");
}

#[test]
fn closing_the_gap_is_predicted_with_a_countdown_before_it_holds() {
    for motion in [
        Motion::ConstantVelocity,
        Motion::ConstantAcceleration,
        Motion::Indicated,
    ] {
        let events = run("overtaking", 5.0, motion);
        let entry = events
            .iter()
            .find(|e| e.kind == Kind::Enter && e.explanation.as_deref() == Some("closing_gap"))
            .and_then(|e| e.t)
            .expect("closing_gap entered");
        let predictions: Vec<(f64, f64)> = events
            .iter()
            .filter(|e| e.kind == Kind::Predict && e.explanation.as_deref() == Some("closing_gap"))
            .map(|e| (e.t.unwrap(), e.predicted_in.unwrap()))
            .collect();
        let (t0, _) = *predictions.first().expect("predicted");
        assert!(
            entry - t0 >= 1.0,
            "{motion:?}: first predicted at {t0}, entered at {entry}"
        );
        // The prediction in force 1 s before the entry: its error under 0.5 s.
        let (t, tau) = *predictions
            .iter()
            .rev()
            .find(|(t, _)| *t <= entry - 1.0)
            .expect("a prediction before then");
        let err = (t + tau - entry).abs();
        assert!(err < 0.5, "{motion:?}: predicted {} for {entry}", t + tau);
        // The countdown counts down: each later prediction comes later and says less
        // time is left, and none is made once the context holds.
        assert!(predictions.len() >= 2, "{motion:?}: {predictions:?}");
        for w in predictions.windows(2) {
            let ((t0, in0), (t1, in1)) = (w[0], w[1]);
            assert!(t1 > t0 && in1 < in0, "{motion:?}: {predictions:?}");
        }
        assert!(predictions.iter().all(|(t, _)| *t < entry));
        // Every prediction names the binding and the motion model.
        for e in events.iter().filter(|e| e.kind == Kind::Predict) {
            assert!(!e.binding.is_empty() && e.motion.is_some());
            assert_eq!(e.to_json()["kind"], "kinematic");
        }
    }
}

#[test]
fn the_explanation_model_says_what_comes_next_when_a_decision_enters_it() {
    // The lane change is entered when the indicator goes on: no kinematics foresees it,
    // but closing the gap's expectable manoeuvre ends in it.
    let model = case_study();
    let next = tscx_analysis::next_contexts(&model, &tscx_analysis::Options::default());
    let index = |n: &str| model.explanations.iter().position(|e| e.name == n).unwrap();
    let close = next
        .iter()
        .find(|n| n.manoeuvre == "close_overtake")
        .expect("close_overtake");
    assert_eq!(close.explanation, index("closing_gap"));
    assert!(close.next.contains(&index("lane_change")));
    let change = next
        .iter()
        .find(|n| n.manoeuvre == "change_complete")
        .unwrap();
    assert_eq!(change.next, vec![index("overtaking")]);
    let mut table = vec![Vec::new(); model.explanations.len()];
    for n in &next {
        table[n.explanation].extend(n.next.iter().copied());
    }
    let frames = tscx_sim::run(&tscx_sim::Scenario::builtin("overtaking").unwrap(), None);
    let mut mon = Monitor::new(&model, Options::default()).unwrap();
    let mut pred = Predictor::new(&model, &mon.compiled, 5.0, 0.1, Motion::ConstantVelocity)
        .unwrap()
        .with_next(table);
    let (mut sf, mut out) = (SlotFrame::default(), Vec::new());
    for f in &frames {
        sf.fill(mon.layout(), f).unwrap();
        mon.step(&sf, &mut out);
        pred.step(&mon, &sf, &mut out);
    }
    let at = |kind: Kind, e: &str, by: Option<&str>| {
        out.iter()
            .find(|x| {
                x.kind == kind
                    && x.explanation.as_deref() == Some(e)
                    && (by.is_none() || x.predicted_by == by)
            })
            .and_then(|x| x.t)
    };
    let predicted =
        at(Kind::Predict, "lane_change", Some("model")).expect("lane_change expected next");
    let entered = at(Kind::Enter, "lane_change", None).unwrap();
    assert!(
        predicted < entered,
        "predicted at {predicted}, entered at {entered}"
    );
    // Approaching's overtaking manoeuvre already ends in it: expected from the start,
    // and carried on by closing the gap.
    assert_eq!(Some(predicted), at(Kind::Enter, "approaching", None));
    let e = out
        .iter()
        .find(|x| x.kind == Kind::Predict && x.predicted_by == Some("model"))
        .unwrap();
    assert_eq!(e.to_json()["in"], serde_json::Value::Null);
    assert_eq!(e.to_json()["kind"], "model");
    // It came: no withdraw of it.
    assert!(!out.iter().any(|x| x.kind == Kind::Withdraw
        && x.explanation.as_deref() == Some("lane_change")
        && x.predicted_by == Some("model")));
}

#[test]
fn every_context_entered_after_the_start_is_predicted_before_it_holds() {
    for scenario in ["overtaking", "abort", "overtake-right"] {
        let events = run_with(scenario, 5.0, Motion::ConstantVelocity, true);
        for e in events
            .iter()
            .filter(|e| e.kind == Kind::Enter && e.t > Some(0.0))
        {
            let predicted = events
                .iter()
                .any(|p| p.kind == Kind::Predict && p.explanation == e.explanation && p.t < e.t);
            assert!(
                predicted,
                "{scenario}: {:?} entered at {:?} unannounced",
                e.explanation, e.t
            );
        }
    }
}

#[test]
fn where_the_lane_is_blocked_the_lane_change_comes_by_decision_and_the_gap_is_a_false_alarm() {
    // The left lane is occupied until 14 s: no context holds (⊥) while ego follows. The
    // gap's closing is predicted, but the driver indicates before it closes: the lane
    // change is entered from ⊥ by a decision, which neither kinematics nor the model (no
    // explanation is active) can foresee, and closing the gap is withdrawn.
    let events = run_with("blocked", 5.0, Motion::ConstantVelocity, true);
    let enter = |n: &str| {
        events
            .iter()
            .find(|e| e.kind == Kind::Enter && e.explanation.as_deref() == Some(n))
            .and_then(|e| e.t)
    };
    let change = enter("lane_change").expect("the lane change");
    assert!(!events.iter().any(|e| e.kind == Kind::Predict
        && e.explanation.as_deref() == Some("lane_change")
        && e.t < Some(change)));
    let withdrawn = events
        .iter()
        .find(|e| e.kind == Kind::Withdraw && e.explanation.as_deref() == Some("closing_gap"))
        .and_then(|e| e.t);
    assert_eq!(withdrawn, Some(change));
    assert_eq!(enter("closing_gap"), None);
}

#[test]
fn the_command_line_predicts_and_refuses_a_motion_without_a_look_ahead() {
    use crate::common::tscx;
    let input = "tests/fixtures/overtaking-nominal.jsonl";
    let (code, out, err) = tscx(&[
        "monitor",
        "examples/overtaking.tsc",
        "--input",
        input,
        "--look-ahead",
        "5",
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(
        out.contains("\"event\":\"predict\"") && out.contains("\"in\":"),
        "{out}"
    );
    let (code, _, err) = tscx(&[
        "monitor",
        "examples/overtaking.tsc",
        "--input",
        input,
        "--motion",
        "ca",
    ]);
    assert_eq!(code, 2);
    assert!(err.contains("give --look-ahead"), "{err}");
    let (code, _, err) = tscx(&[
        "monitor",
        "examples/overtaking.tsc",
        "--input",
        input,
        "--look-ahead",
        "-1",
    ]);
    assert_eq!(code, 2, "{err}");
    let (code, _, err) = tscx(&[
        "monitor",
        "examples/overtaking.tsc",
        "--input",
        input,
        "--look-ahead",
        "5",
        "--motion",
        "warp",
    ]);
    assert_eq!(code, 2);
    assert!(err.contains("--motion takes cv"), "{err}");
}

#[test]
fn the_pictures_show_what_comes_next() {
    use crate::common::{temp, tscx};
    let dir = temp("next-pictures");
    let (code, _, err) = tscx(&[
        "render",
        "examples/overtaking.tsc",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    let svg = std::fs::read_to_string(dir.join("next.svg")).expect("next.svg");
    // approaching → lane_change, overtaking; closing_gap → lane_change, overtaking;
    // lane_change → overtaking: one arrow per pair.
    assert_eq!(svg.matches("class=\"next\"").count(), 5, "{svg}");
    assert!(svg.contains("approach_overtake, approach_stay_behind"));
    assert_eq!(svg.matches("class=\"explanation\"").count(), 4);
}

fn car(id: &str, x: f64, y: f64, v: f64, left: bool) -> Object {
    Object {
        id: id.into(),
        class: "Car".into(),
        attrs: vec![
            ("pos".into(), Value::Vec2(x, y)),
            ("v".into(), Value::Num(v)),
            ("indicators_left".into(), Value::Bool(left)),
            ("indicators_right".into(), Value::Bool(false)),
        ],
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// On any scene of the case study: with a look-ahead of 0 nothing is predicted, and
    /// when the scene does not move every predicted frame is the present one, so no
    /// context that does not hold now is predicted (the present verdicts stand).
    #[test]
    fn predictions_of_a_still_scene_are_its_present(
        cars in proptest::collection::vec((-60.0..60.0f64, -3.4..3.4f64, 0.0..35.0f64, any::<bool>()), 1..4),
        horizon in prop_oneof![Just(0.0), 0.5..6.0f64],
    ) {
        let model = case_study();
        let mut objects: Vec<Object> = cars
            .iter()
            .enumerate()
            .map(|(i, &(x, y, v, l))| car(if i == 0 { "ego" } else { ["a", "b", "c"][i - 1] }, if i == 0 { 0.0 } else { x }, y, v, l))
            .collect();
        objects.push(Object {
            id: "road".into(),
            class: "DoubleLane".into(),
            attrs: vec![("yR".into(), Value::Num(-3.5)), ("yM".into(), Value::Num(0.0)), ("yL".into(), Value::Num(3.5))],
        });
        let mut frame = Frame { t: 0.0, ego: "ego".into(), objects };
        let mut mon = Monitor::new(&model, Options::default()).unwrap();
        let mut pred = Predictor::new(&model, &mon.compiled, horizon, 0.1, Motion::ConstantVelocity).unwrap();
        let (mut sf, mut out) = (SlotFrame::default(), Vec::new());
        for k in 0..30 {
            frame.t = k as f64 * 0.05;
            sf.fill(mon.layout(), &frame).unwrap();
            mon.step(&sf, &mut out);
            pred.step(&mon, &sf, &mut out);
        }
        let kinematic = out.iter().filter(|e| e.kind == Kind::Predict && e.predicted_by == Some("kinematic")).count();
        prop_assert_eq!(kinematic, 0, "{:#?}", out);
        // And directly: the verdicts on every predicted frame are the present ones.
        let present: Vec<_> = mon.verdicts().iter().map(|v| v.truth).collect();
        for k in 1..=10 {
            let ahead = pred.verdicts_ahead(&mon, &sf, k as f64 * 0.5);
            prop_assert_eq!(&ahead, &present, "{} s ahead", k as f64 * 0.5);
        }
    }
}

#[test]
fn a_look_ahead_of_zero_predicts_nothing() {
    let (code, out, err) = crate::common::tscx(&[
        "monitor",
        "examples/overtaking.tsc",
        "--input",
        "tests/fixtures/overtaking-nominal.jsonl",
        "--look-ahead",
        "0",
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("\"outcome\""));
    assert!(
        !out.contains("\"predict\"") && !out.contains("\"withdraw\""),
        "{out}"
    );
}

/// With a debounce, a model prediction is carried while the next context waits out its
/// debounce: never withdrawn and made again before the context it predicts is entered.
#[test]
fn model_predictions_do_not_flicker_under_a_debounce() {
    for debounce in ["0.3", "0.5"] {
        let (code, out, err) = crate::common::tscx(&[
            "monitor",
            "examples/overtaking.tsc",
            "--input",
            "tests/fixtures/overtaking-noisy.jsonl",
            "--debounce",
            debounce,
            "--look-ahead",
            "4",
        ]);
        assert_eq!(code, 0, "{err}");
        let events: Vec<serde_json::Value> = out
            .lines()
            .map(|l| serde_json::from_str(l).unwrap())
            .collect();
        let mut withdrawn: Vec<String> = Vec::new();
        let mut predicted = 0;
        for e in &events {
            let x = e["explanation"].as_str().unwrap_or("").to_string();
            match (e["event"].as_str(), e["kind"].as_str()) {
                (Some("withdraw"), Some("model")) => withdrawn.push(x),
                (Some("predict"), Some("model")) => {
                    predicted += 1;
                    assert!(
                        !withdrawn.contains(&x),
                        "--debounce {debounce}: {x} predicted again after its withdrawal: {e}"
                    );
                }
                (Some("enter"), _) => withdrawn.retain(|w| *w != x),
                _ => {}
            }
        }
        assert!(
            predicted >= 2,
            "--debounce {debounce}: {predicted} model predictions"
        );
    }
}

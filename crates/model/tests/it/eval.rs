//! The reference evaluator on the case study: contexts on single frames, existential
//! roles, nowhere-boxes, three-valued verdicts, and sequence charts over blocks of frames.

use tscx_model::eval::{Evaluator, Truth};
use tscx_model::frame::Frame;
use tscx_model::{load, Model, SourceFile};

fn model() -> Model {
    let text = include_str!("../../../../examples/overtaking.tsc");
    load(&SourceFile::new("overtaking.tsc", text))
        .model
        .expect("the example checks")
}

/// A frame with ego at (ex, ey) and cars `(id, x, y, v)`, on a road yR=-3.5, yM=0, yL=3.5.
fn frame(t: f64, ex: f64, ey: f64, ev: f64, left: bool, cars: &[(&str, f64, f64, f64)]) -> Frame {
    let mut objects = vec![
        serde_json::json!({"id": "ego", "class": "Car", "pos": {"x": ex, "y": ey}, "v": ev, "indicators_left": left, "indicators_right": false}),
    ];
    for (id, x, y, v) in cars {
        objects.push(serde_json::json!({"id": id, "class": "Car", "pos": {"x": x, "y": y}, "v": v, "indicators_left": false, "indicators_right": false}));
    }
    objects.push(
        serde_json::json!({"id": "road", "class": "DoubleLane", "yR": -3.5, "yM": 0.0, "yL": 3.5}),
    );
    Frame::from_json(&serde_json::json!({"t": t, "ego": "ego", "objects": objects}).to_string())
        .unwrap()
}

fn context(m: &Model, name: &str) -> tscx_model::NodeId {
    m.situations[m.situation(name).unwrap().0].node
}

#[test]
fn the_contexts_follow_the_prose() {
    let m = model();
    let ev = Evaluator::new(&m);
    let verdicts = |f: &Frame| -> Vec<Truth> {
        ["S1", "S2", "C3", "C4"]
            .iter()
            .map(|s| ev.situation(f, context(&m, s)).0)
            .collect()
    };
    use Truth::{False as F, True as T};
    // 40 m behind a slower car: approaching.
    assert_eq!(
        verdicts(&frame(
            0.0,
            0.0,
            -1.75,
            30.0,
            false,
            &[("van", 40.0, -1.75, 22.0)]
        )),
        [T, F, F, F]
    );
    // 20 m behind: closing the gap.
    assert_eq!(
        verdicts(&frame(
            0.0,
            0.0,
            -1.75,
            30.0,
            false,
            &[("van", 20.0, -1.75, 22.0)]
        )),
        [F, T, F, F]
    );
    // Exactly 25 m is closing the gap (≤ 25), not approaching (> 25).
    assert_eq!(
        verdicts(&frame(
            0.0,
            0.0,
            -1.75,
            30.0,
            false,
            &[("van", 25.0, -1.75, 22.0)]
        )),
        [F, T, F, F]
    );
    // Indicating left, still in the right lane: the lane change.
    assert_eq!(
        verdicts(&frame(
            0.0,
            0.0,
            -1.75,
            30.0,
            true,
            &[("van", 20.0, -1.75, 22.0)]
        )),
        [F, F, T, F]
    );
    // In the left lane, indicator off, still behind: overtaking.
    assert_eq!(
        verdicts(&frame(
            0.0,
            0.0,
            1.75,
            30.0,
            false,
            &[("van", 10.0, -1.75, 22.0)]
        )),
        [F, F, F, T]
    );
    // Past the van: no context holds (⊥).
    assert_eq!(
        verdicts(&frame(
            0.0,
            20.0,
            1.75,
            30.0,
            false,
            &[("van", 10.0, -1.75, 22.0)]
        )),
        [F, F, F, F]
    );
}

#[test]
fn nowhere_box_sees_cars_in_the_left_lane_within_range() {
    let m = model();
    let ev = Evaluator::new(&m);
    let s2 = context(&m, "S2");
    let beside = frame(
        0.0,
        0.0,
        -1.75,
        30.0,
        false,
        &[("van", 20.0, -1.75, 22.0), ("car", 5.0, 1.75, 30.0)],
    );
    assert_eq!(ev.situation(&beside, s2).0, Truth::False);
    // 60 m ahead in the left lane is outside the 50 m range.
    let far = frame(
        0.0,
        0.0,
        -1.75,
        30.0,
        false,
        &[("van", 20.0, -1.75, 22.0), ("car", 60.0, 1.75, 30.0)],
    );
    assert_eq!(ev.situation(&far, s2).0, Truth::True);
    // Exactly 50 m is within range (≤).
    let edge = frame(
        0.0,
        0.0,
        -1.75,
        30.0,
        false,
        &[("van", 20.0, -1.75, 22.0), ("car", 50.0, 1.75, 30.0)],
    );
    assert_eq!(ev.situation(&edge, s2).0, Truth::False);
}

#[test]
fn roles_bind_existentially_to_distinct_objects() {
    let m = model();
    let ev = Evaluator::new(&m);
    let s2 = context(&m, "S2");
    // Two cars ahead: the one 20 m ahead makes S2 true, the one 40 m ahead does not.
    let f = frame(
        0.0,
        0.0,
        -1.75,
        30.0,
        false,
        &[("far", 40.0, -1.75, 22.0), ("near", 20.0, -1.75, 22.0)],
    );
    let (t, sat) = ev.situation(&f, s2);
    assert_eq!(t, Truth::True);
    assert_eq!(sat.len(), 1);
    let other = m.role("other").unwrap();
    assert_eq!(f.objects[sat[0][other.0].unwrap()].id, "near");
    // Ego never binds `other` as well: alone on the road, nothing is behind anything.
    let alone = frame(0.0, 0.0, -1.75, 30.0, false, &[]);
    assert_eq!(ev.situation(&alone, s2).0, Truth::False);
}

#[test]
fn missing_signals_make_verdicts_unknown_not_false() {
    let m = model();
    let ev = Evaluator::new(&m);
    let s2 = context(&m, "S2");
    let mut f = frame(0.0, 0.0, -1.75, 30.0, false, &[("van", 20.0, -1.75, 22.0)]);
    f.objects[0].attrs.retain(|(k, _)| k != "v");
    assert_eq!(ev.situation(&f, s2).0, Truth::Unknown);
    // A clause that is false anyway decides, unknown or not: ego in the left lane.
    let mut g = frame(0.0, 0.0, 1.75, 30.0, false, &[("van", 20.0, -1.75, 22.0)]);
    g.objects[0].attrs.retain(|(k, _)| k != "v");
    assert_eq!(ev.situation(&g, s2).0, Truth::False);
    // A car in the left lane whose position is missing might be in the box.
    let mut h = frame(
        0.0,
        0.0,
        -1.75,
        30.0,
        false,
        &[("van", 20.0, -1.75, 22.0), ("car", 5.0, 1.75, 30.0)],
    );
    h.objects[2].attrs.retain(|(k, _)| k != "pos");
    assert_eq!(ev.situation(&h, s2).0, Truth::Unknown);
}

#[test]
fn sequence_charts_split_into_consecutive_blocks() {
    let m = model();
    let ev = Evaluator::new(&m);
    let f_e = &m.manoeuvres[m.manoeuvre("close_overtake").unwrap().0].chart;
    let van = ("van", 30.0, -1.75, 22.0);
    // Indicate in the right lane, drift left, arrive in the left lane.
    let trace = vec![
        frame(0.00, 10.0, -1.75, 30.0, true, &[van]),
        frame(0.05, 11.0, -1.00, 30.0, true, &[van]),
        frame(0.10, 12.0, 0.50, 30.0, true, &[van]),
        frame(0.15, 13.0, 1.75, 30.0, false, &[van]),
    ];
    let b = ev.bindings(&trace[0], &m.chart_roles(f_e))[0].clone();
    assert_eq!(ev.chart(&trace, &b, f_e), Truth::True);
    // At 0.10 ego is already left of yM: the first three frames match too.
    assert_eq!(ev.chart(&trace[..3], &b, f_e), Truth::True);
    // Only right-lane frames: the second node never holds.
    assert_eq!(ev.chart(&trace[..2], &b, f_e), Truth::False);
    // Starting in the left lane without having indicated: the first node fails.
    assert_eq!(ev.chart(&trace[3..], &b, f_e), Truth::False);
    assert_eq!(ev.chart(&[], &b, f_e), Truth::False);
}

#[test]
fn class_invariants_are_checked_per_object() {
    let m = model();
    let ev = Evaluator::new(&m);
    let mut f = frame(0.0, 0.0, -1.75, -1.0, false, &[]);
    let bad_road =
        serde_json::json!({"id": "road2", "class": "DoubleLane", "yR": 1.0, "yM": 0.0, "yL": 3.5})
            .to_string();
    let road: Frame = Frame::from_json(&format!("{{\"t\":0,\"objects\":[{bad_road}]}}")).unwrap();
    f.objects.extend(road.objects);
    let v = ev.invariant_violations(&f);
    assert_eq!(v, vec![("ego".to_string(), 0), ("road2".to_string(), 0)]);
}

/// Kleene's tables, written out: ∧ and ∨ are the minimum and maximum of the order
/// False < Unknown < True, and ¬ swaps the ends.
#[test]
fn truth_follows_kleenes_tables() {
    use Truth::{False as F, True as T, Unknown as U};
    // (a, b, a ∧ b, a ∨ b)
    let table = [
        (F, F, F, F),
        (F, U, F, U),
        (F, T, F, T),
        (U, F, F, U),
        (U, U, U, U),
        (U, T, U, T),
        (T, F, F, T),
        (T, U, U, T),
        (T, T, T, T),
    ];
    for (a, b, and, or) in table {
        assert_eq!(a.and(b), and, "{a:?} ∧ {b:?}");
        assert_eq!(a.or(b), or, "{a:?} ∨ {b:?}");
    }
    assert_eq!((F.not(), U.not(), T.not()), (T, U, F));
}

//! Each check on small specs made for it; every witness replayed through the monitor.

use crate::common::*;
use tscx_analysis::{analyse, Kind, Options};
use tscx_model::eval::Truth;
use tscx_model::frame::Value;
use tscx_model::Severity;

fn findings(body: &str) -> (tscx_model::Model, tscx_analysis::Analysis) {
    let m = spec(body);
    let a = analyse(&m, &Options::default());
    assert!(a.skipped.is_empty(), "{:?}", a.skipped);
    (m, a)
}

fn of_kind(a: &tscx_analysis::Analysis, k: Kind) -> Vec<&tscx_analysis::Finding> {
    a.findings.iter().filter(|f| f.kind == k).collect()
}

fn x_of(f: &tscx_model::frame::Frame, id: &str) -> f64 {
    let o = &f.objects[f.object(id).expect("object")];
    match o.get("pos") {
        Some(Value::Vec2(x, _)) => x,
        other => panic!("no position: {other:?}"),
    }
}

/// Two contexts that differ only in the distance bound, and one manoeuvre each.
fn two_distances(near: &str, far: &str) -> String {
    format!(
        "
situation Near {{ ego in lane right  other in lane right  distance ego -> other {near} }}
situation Far {{ ego in lane right  other in lane right  distance ego -> other {far} }}
manoeuvre keep = node {{ ego in lane right }}
manoeuvre leave = node {{ ego in lane left }}
explanation near {{ context Near  expectable keep  unexpectable leave }}
explanation far {{ context Far  expectable keep  unexpectable leave }}
"
    )
}

#[test]
fn closed_bounds_meet_at_exactly_25_m() {
    let (m, a) = findings(&two_distances("<= 25 m", ">= 25 m"));
    let overlaps: Vec<_> = of_kind(&a, Kind::Overlap);
    assert_eq!(overlaps.len(), 1, "{:?}", subjects(&a.findings));
    let w = &overlaps[0].witness[0];
    assert_eq!(
        x_of(w, "other") - x_of(w, "ego"),
        25.0,
        "the only common distance"
    );
    assert_eq!(monitor_context(&m, w, "Near"), Truth::True);
    assert_eq!(monitor_context(&m, w, "Far"), Truth::True);
}

#[test]
fn a_strict_bound_leaves_no_common_distance() {
    for (near, far) in [("< 25 m", ">= 25 m"), ("<= 25 m", "> 25 m")] {
        let (_, a) = findings(&two_distances(near, far));
        assert!(
            !a.findings.iter().any(|f| f.kind == Kind::Overlap),
            "{near} / {far}: {:?}",
            subjects(&a.findings)
        );
    }
}

#[test]
fn wellformed_makes_overlaps_errors() {
    let (_, a) = findings(&format!(
        "wellformed\n{}",
        two_distances("<= 30 m", ">= 20 m")
    ));
    let o = a
        .findings
        .iter()
        .find(|f| f.kind == Kind::Overlap)
        .expect("overlap");
    assert_eq!(o.severity, Severity::Error);
    assert!(a.has_errors());
}

#[test]
fn overlap_respects_the_nowhere_box() {
    // Free: no car in the left lane near ego. Busy: other in the left lane within 50 m.
    // They cannot hold together: `other` would be inside Free's nowhere-box.
    let body = "
param range = 50 m
situation Free { ego in lane right  nowhere Car in lane left within range of ego }
situation Busy { ego in lane right  other in lane left  ego behind other  distance ego -> other <= 40 m }
situation Busy_far { ego in lane right  other in lane left  distance ego -> other > 50 m }
manoeuvre keep = node { ego in lane right }
manoeuvre leave = node { ego in lane left }
explanation free { context Free  expectable keep  unexpectable leave }
explanation busy { context Busy  expectable keep  unexpectable leave }
explanation busy_far { context Busy_far  expectable keep  unexpectable leave }
";
    let (m, a) = findings(body);
    let pairs: Vec<_> = a
        .findings
        .iter()
        .filter(|f| f.kind == Kind::Overlap)
        .map(|f| f.subjects.clone())
        .collect();
    assert_eq!(
        pairs,
        vec![vec!["Free".to_string(), "Busy_far".to_string()]]
    );
    let w = &a.findings[0].witness[0];
    assert!(x_of(w, "other") - x_of(w, "ego") > 50.0);
    assert_eq!(monitor_context(&m, w, "Free"), Truth::True);
    assert_eq!(monitor_context(&m, w, "Busy_far"), Truth::True);
}

#[test]
fn a_vacuous_context_names_its_minimal_contradiction() {
    let body = "
situation Never {
  ego in lane right
  other in lane right
  ego faster than other
  ego.v < other.v - 1 m/s
  ego.indicators_left
}
manoeuvre keep = node { ego in lane right }
manoeuvre leave = node { ego in lane left }
explanation never { context Never  expectable keep  unexpectable leave }
";
    let file = tscx_model::SourceFile::new("test.tsc", format!("{PRELUDE}{body}"));
    let (_, a) = findings(body);
    let v: Vec<_> = of_kind(&a, Kind::Vacuous);
    assert_eq!(v.len(), 1, "{:?}", subjects(&a.findings));
    assert_eq!(v[0].severity, Severity::Error);
    assert_eq!(v[0].subjects, vec!["Never".to_string()]);
    let core: Vec<&str> = v[0].clauses.iter().map(|c| file.snippet(c.span)).collect();
    assert_eq!(
        core,
        vec!["ego faster than other", "ego.v < other.v - 1 m/s"]
    );
    assert!(v[0].witness.is_empty());
}

#[test]
fn a_node_that_contradicts_a_class_invariant_names_the_invariant() {
    let body = "
situation S { ego in lane right  ego.pos.y > lane.yL }
manoeuvre keep = node { ego in lane right }
manoeuvre leave = node { ego.v < 0 m/s }
explanation e { context S  expectable keep  unexpectable leave }
";
    let (_, a) = findings(body);
    let v: Vec<_> = of_kind(&a, Kind::Vacuous);
    assert_eq!(v.len(), 2, "{:?}", subjects(&a.findings));
    assert!(v
        .iter()
        .all(|f| f.clauses.iter().any(|c| c.text.starts_with("invariant"))));
    assert!(v.iter().any(|f| f.subjects == vec!["leave".to_string()]));
}

#[test]
fn jumps_are_found_through_alt_and_only_on_real_attributes() {
    let body = "
situation S { ego in lane right }
manoeuvre swerve = node { ego in lane right } ; alt { node { ego in lane left } | node { ego.pos.y < lane.yR - 1 m } }
manoeuvre blink = node { ego.indicators_left  ego.v > 10 m/s } ; node { not ego.indicators_left  ego.v <= 10 m/s }
explanation e { context S  expectable blink  unexpectable swerve }
";
    let (_, a) = findings(body);
    let jumps: Vec<_> = of_kind(&a, Kind::Jump);
    // From the right lane into the left one is continuous (they meet on the dashed
    // line); a metre right of the road's edge is not. Booleans may switch between
    // frames, and speeds meet at 10 m/s: `blink` is no jump.
    assert_eq!(jumps.len(), 1, "{:?}", subjects(&a.findings));
    assert_eq!(jumps[0].subjects, vec!["swerve".to_string()]);
    let texts: Vec<&str> = jumps[0].clauses.iter().map(|c| c.text.as_str()).collect();
    assert!(texts.contains(&"ego.pos.y < lane.yR − 1"), "{texts:?}");
    assert!(texts.iter().any(|t| t.contains("> lane.yR")), "{texts:?}");
}

#[test]
fn ambiguous_manoeuvres_come_with_a_trace_the_monitor_matches_twice() {
    let body = "
situation S { ego in lane right  other in lane right  ego behind other }
manoeuvre slow_down = node { ego in lane right  ego behind other } ; node { ego in lane right  ego not faster than other }
manoeuvre tailgate = node { ego in lane right  distance ego -> other < 10 m }
explanation e { context S  expectable slow_down  unexpectable tailgate }
";
    let (m, a) = findings(body);
    let amb: Vec<_> = of_kind(&a, Kind::Ambiguous);
    assert_eq!(amb.len(), 1, "{:?}", subjects(&a.findings));
    let trace = &amb[0].witness;
    assert!(
        trace.len() >= 2 && trace.len() <= 4,
        "{} frames",
        trace.len()
    );
    assert!(trace.windows(2).all(|w| w[1].t - w[0].t >= 0.05));
    assert_eq!(amb[0].confirmed, Some(true));
    assert!(monitor_completes(&m, trace, "slow_down"));
    assert!(monitor_completes(&m, trace, "tailgate"));
}

#[test]
fn disjoint_endings_are_not_ambiguous() {
    let body = "
situation S { ego in lane right }
manoeuvre stay = node { ego in lane right } ; node { ego in lane right  ego.v <= 20 m/s }
manoeuvre go = node { ego in lane right } ; node { ego in lane left }
explanation e { context S  expectable stay  unexpectable go }
";
    let (_, a) = findings(body);
    assert!(a.findings.is_empty(), "{:?}", subjects(&a.findings));
}

#[test]
fn minimum_durations_stretch_the_ambiguity_trace() {
    let body = "
situation S { ego in lane right }
manoeuvre wait = node for at least 2 s { ego in lane right }
manoeuvre crawl = node { ego in lane right  ego.v < 1 m/s }
explanation e { context S  expectable wait  unexpectable crawl }
";
    let (m, a) = findings(body);
    let amb = a
        .findings
        .iter()
        .find(|f| f.kind == Kind::Ambiguous)
        .expect("ambiguous");
    let w = &amb.witness;
    assert!(w[w.len() - 1].t - w[0].t >= 2.0);
    assert!(monitor_completes(&m, w, "wait"));
    assert!(monitor_completes(&m, w, "crawl"));
}

#[test]
fn a_gap_in_the_domain_is_found_with_a_car_inside_the_nowhere_box() {
    // Ego in the right lane is covered by Free (left lane empty) and by Follow (behind
    // `other` in its lane); a car beside ego in the left lane, nobody ahead: a gap.
    let body = "
param range = 50 m
domain { ego in lane right }
situation Free { ego in lane right  nowhere Car in lane left within range of ego }
situation Follow { ego in lane right  other in lane right  ego behind other }
manoeuvre keep = node { ego in lane right }
manoeuvre leave = node { ego in lane left }
explanation free { context Free  expectable keep  unexpectable leave }
explanation follow { context Follow  expectable keep  unexpectable leave }
";
    let (m, a) = findings(body);
    let gaps: Vec<_> = of_kind(&a, Kind::Uncovered);
    assert_eq!(gaps.len(), 1, "{:?}", subjects(&a.findings));
    let w = &gaps[0].witness[0];
    assert_eq!(gaps[0].confirmed, Some(true));
    for (ctx, truth) in monitor_contexts(&m, w) {
        assert_eq!(truth, Truth::False, "{ctx} holds in the gap");
    }
    // Fewer objects cannot show it: with `other` alone the gap needs it beside ego, and
    // then Follow is false too; so zero extra objects still finds one, through `other`.
    let a0 = analyse(
        &m,
        &Options {
            extra_objects: 0,
            ..Options::default()
        },
    );
    assert_eq!(
        a0.findings
            .iter()
            .filter(|f| f.kind == Kind::Uncovered)
            .count(),
        1
    );
}

#[test]
fn a_covered_domain_has_no_gap() {
    let body = "
domain { ego in lane right..left }
situation Right { ego in lane right }
situation Left { ego.pos.y >= lane.yM  ego.pos.y < lane.yL }
manoeuvre keep = node { ego in lane right }
manoeuvre leave = node { ego in lane left }
explanation right { context Right  expectable keep  unexpectable leave }
explanation left { context Left  expectable keep  unexpectable leave }
";
    let (_, a) = findings(body);
    assert!(
        !a.findings.iter().any(|f| f.kind == Kind::Uncovered),
        "{:?}",
        subjects(&a.findings)
    );
    // Without the `=` on the dashed line, ego exactly on it is a gap.
    let (m, a) = findings(&body.replace("ego.pos.y >= lane.yM", "ego.pos.y > lane.yM"));
    let gap = a
        .findings
        .iter()
        .find(|f| f.kind == Kind::Uncovered)
        .expect("gap");
    let w = &gap.witness[0];
    let ego = &w.objects[w.object("ego").expect("ego")];
    let lane = &w.objects[w.object("lane").expect("lane")];
    let (Some(Value::Vec2(_, y)), Some(Value::Num(ym))) = (ego.get("pos"), lane.get("yM")) else {
        panic!("witness shape")
    };
    assert_eq!(y, ym, "the gap is the dashed line itself");
    assert!(monitor_contexts(&m, w)
        .iter()
        .all(|(_, t)| *t == Truth::False));
}

#[test]
fn a_manoeuvre_that_cannot_start_from_its_context_is_found_and_one_that_can_is_not() {
    let body = "
situation Right { ego in lane right  other in lane right  ego behind other }
manoeuvre pass = node { ego in lane left  ego behind other } ; node { ego in lane left  ego ahead of other }
manoeuvre back = node { ego in lane right  ego ahead of other }
manoeuvre beyond = node { ego.pos.y > lane.yL + 2 m } ; node { ego.pos.y > lane.yL + 3 m }
explanation e { context Right  expectable pass  unexpectable back, beyond }
";
    let (_, a) = findings(body);
    let v = of_kind(&a, Kind::CannotStart);
    // `pass` crosses the dashed line and then draws level: continuous. `back` begins
    // ahead of the car ego is behind in the context: the order meets at level, so it can
    // start too. `beyond` begins 2 m left of the road, which no motion from the right
    // lane reaches without crossing the left lane first.
    assert_eq!(v.len(), 1, "{:?}", subjects(&a.findings));
    assert_eq!(v[0].subjects, vec!["e".to_string(), "beyond".to_string()]);
    let texts: Vec<&str> = v[0].clauses.iter().map(|c| c.text.as_str()).collect();
    assert!(texts.iter().any(|t| t.contains("lane.yL + 2")), "{texts:?}");
    assert!(texts.iter().any(|t| t.contains("< lane.yM")), "{texts:?}");
    assert!(a.findings.iter().all(|f| f.kind != Kind::Jump));
}

#[test]
fn a_road_class_without_an_order_of_its_lines_is_warned_about() {
    let text = "
class Car { pos: vec2 [m]  v: real [m/s] }
class Road {
  a, b, c: real [m]
  lane right = a .. b
  lane left = b .. c
  invariant a < b
}
ego: Car
role lane: Road
situation S { ego in lane right }
manoeuvre m = node { ego in lane left }
manoeuvre n = node { ego in lane right }
explanation e { context S  expectable m  unexpectable n }
";
    let (m, _) = load_text("lanes.tsc", text);
    let a = analyse(&m, &Options::default());
    let v = of_kind(&a, Kind::LaneOrder);
    assert_eq!(v.len(), 1, "{:?}", subjects(&a.findings));
    assert!(v[0].message.contains("lane left"), "{}", v[0].message);
    assert!(v[0].message.contains("b < c"), "{}", v[0].message);
    assert!(!v[0].message.contains("lane right"), "{}", v[0].message);
    // The case study's prelude orders its lines: no warning.
    let (_, a) = findings(&two_distances("<= 25 m", "> 25 m"));
    assert!(of_kind(&a, Kind::LaneOrder).is_empty());
}

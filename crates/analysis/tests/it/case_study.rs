//! The overtaking case study: the shipped example is clean; the annex as printed has
//! exactly its known defects (the swapped 25 m bounds, the jump, the overlaps), and the monitor agrees with every witness.

use crate::common::*;
use tscx_analysis::{analyse, Kind, Options};
use tscx_model::eval::Truth;
use tscx_model::Severity;

#[test]
fn the_shipped_example_has_no_finding() {
    let (m, _) = load_file("examples/overtaking.tsc");
    let a = analyse(&m, &Options::default());
    assert!(a.findings.is_empty(), "{:?}", subjects(&a.findings));
    assert!(a.skipped.is_empty() && a.undecided.is_empty());
    assert!(
        a.query_count > 30,
        "every check ran: {} queries",
        a.query_count
    );
}

#[test]
fn the_three_lane_example_has_no_finding() {
    let (m, _) = load_file("examples/three-lane.tsc");
    let a = analyse(&m, &Options::default());
    assert!(a.findings.is_empty(), "{:?}", subjects(&a.findings));
    assert!(a.skipped.is_empty() && a.undecided.is_empty());
}

#[test]
fn the_printed_annex_has_exactly_its_known_defects() {
    let (m, file) = load_file("tests/fixtures/paper-as-printed.tsc");
    let a = analyse(&m, &Options::default());
    let s = |k: &str, xs: &[&str]| (k.to_string(), xs.iter().map(|x| x.to_string()).collect());
    assert_eq!(
        subjects(&a.findings),
        vec![
            s("overlap", &["S1", "C3"]),
            s("overlap", &["S2", "C3"]),
            s("overlap", &["C3", "C4"]),
            s("jump", &["P1_FV1"]),
            s("cannot-start", &["approaching", "P1_FV1"]),
        ]
    );
    // Without `wellformed` in the file, overlaps are warnings; `--strict` makes them errors.
    assert!(a.findings.iter().all(|f| f.severity == Severity::Warning));
    let strict = analyse(
        &m,
        &Options {
            strict: true,
            ..Options::default()
        },
    );
    assert!(strict
        .findings
        .iter()
        .filter(|f| f.kind == Kind::Overlap)
        .all(|f| f.severity == Severity::Error));

    for f in a.findings.iter().filter(|f| f.kind == Kind::Overlap) {
        assert_eq!(f.witness.len(), 1);
        assert_eq!(f.confirmed, Some(true));
        for ctx in &f.subjects {
            assert_eq!(
                monitor_context(&m, &f.witness[0], ctx),
                Truth::True,
                "{ctx} in {:?}",
                f.subjects
            );
        }
        // The witness is a frame of the JSON Lines contract.
        let line = f.witness[0].to_json().to_string();
        assert_eq!(
            tscx_model::frame::Frame::from_json(&line).as_ref(),
            Ok(&f.witness[0])
        );
    }

    // The jump names the two contradicting lateral clauses and the road's invariant.
    let jump = &a.findings[3];
    let texts: Vec<(usize, &str)> = jump
        .clauses
        .iter()
        .map(|c| (file.line_col(c.span.start).line, c.text.as_str()))
        .collect();
    assert_eq!(texts.len(), 3, "{texts:?}");
    assert!(texts.iter().any(|(_, t)| *t == "ego.pos.y > lane.yM"));
    assert!(texts.iter().any(|(_, t)| *t == "ego.pos.y < lane.yR"));
    assert!(texts
        .iter()
        .any(|(_, t)| t.starts_with("invariant yR < yM")));
    assert!(jump.witness.is_empty());

    // Phase 1's F_V1 cannot follow S1: its first node leaves S1's lane, and its second
    // then needs a jump across the right lane.
    let start = &a.findings[4];
    assert_eq!(start.kind, Kind::CannotStart);
    let texts: Vec<&str> = start.clauses.iter().map(|c| c.text.as_str()).collect();
    assert!(texts.contains(&"ego.pos.y > lane.yM"), "{texts:?}");
    assert!(texts.contains(&"ego.pos.y < lane.yR"), "{texts:?}");
}

#[test]
fn the_contexts_imply_the_first_nodes_the_onset_skips() {
    let (m, _) = load_file("examples/overtaking.tsc");
    let implied = tscx_analysis::implied(&m, &Options::default());
    let names: Vec<(String, String)> = implied
        .iter()
        .map(|(e, n)| {
            let user = m
                .manoeuvres
                .iter()
                .find(|x| {
                    let mut ns = Vec::new();
                    x.chart.nodes(&mut ns);
                    ns.first() == Some(n)
                })
                .map_or("-".to_string(), |x| x.name.clone());
            (m.explanations[*e].name.clone(), user)
        })
        .collect();
    // S1 implies approach_stay_behind's first node (ego follows far behind in the right
    // lane) and approach_pass_right's (ego right of yM, behind, faster): their onsets are
    // their second nodes. It does not imply indicating left.
    assert!(
        names.contains(&("approaching".into(), "approach_stay_behind".into())),
        "{names:?}"
    );
    assert!(
        names.contains(&("approaching".into(), "approach_pass_right".into())),
        "{names:?}"
    );
    assert!(
        !names.contains(&("approaching".into(), "approach_overtake".into())),
        "{names:?}"
    );
    // S2 (at most 25 m) does not imply being more than safe_dist behind.
    let stay = m.manoeuvres[m.manoeuvre("approach_stay_behind").unwrap().0]
        .chart
        .clone();
    let mut ns = Vec::new();
    stay.nodes(&mut ns);
    let closing = m
        .explanations
        .iter()
        .position(|e| e.name == "closing_gap")
        .unwrap();
    assert!(!implied.contains(&(closing, ns[0])));
}

#[test]
fn findings_are_json_lines_of_the_documented_shape() {
    let (m, file) = load_file("tests/fixtures/paper-as-printed.tsc");
    let a = analyse(&m, &Options::default());
    for f in &a.findings {
        let v = f.to_json(&file);
        for key in [
            "kind", "severity", "subjects", "message", "clauses", "witness",
        ] {
            assert!(v.get(key).is_some(), "{key} missing in {v}");
        }
        assert!(v["clauses"].as_array().is_some_and(|c| !c.is_empty()));
        assert!(v["clauses"][0]["line"].as_u64().is_some_and(|l| l > 0));
    }
}

#[test]
fn every_query_can_be_emitted_as_smt_lib() {
    let (m, _) = load_file("tests/fixtures/paper-as-printed.tsc");
    let a = analyse(
        &m,
        &Options {
            emit_smt2: true,
            ..Options::default()
        },
    );
    assert!(!a.queries.is_empty());
    for q in &a.queries {
        assert!(q.smt2.contains("(check-sat)"), "{}", q.name);
        assert!(q.smt2.contains("declare-fun"), "{}", q.name);
    }
    let overlap = a
        .queries
        .iter()
        .find(|q| q.name == "overlap-S1-C3")
        .expect("named query");
    assert_eq!(overlap.answer, "sat");
    // The emitted script is the query: z3 gives the same answer when it reads it back.
    let solver = z3::Solver::new();
    solver.from_string(overlap.smt2.as_str());
    assert_eq!(solver.check(), z3::SatResult::Sat);
    let jump = a
        .queries
        .iter()
        .find(|q| q.name.starts_with("jump-P1_FV1"))
        .expect("jump query");
    let solver = z3::Solver::new();
    solver.from_string(jump.smt2.as_str());
    assert_eq!(solver.check(), z3::SatResult::Unsat);
}

#[test]
fn with_one_more_car_the_example_has_approaching_and_closing_gap_at_once() {
    // Role names bind one object each by default. With an extra car, S1 can hold for a
    // slower car 40 m ahead while S2 holds for another 10 m ahead: the monitor then
    // presents two explanations. The example accepts that; the option shows it.
    let (m, _) = load_file("examples/overtaking.tsc");
    let a = analyse(
        &m,
        &Options {
            overlap_objects: 1,
            checks: vec![Kind::Overlap],
            ..Options::default()
        },
    );
    assert_eq!(
        subjects(&a.findings),
        vec![(
            "overlap".to_string(),
            vec!["S1".to_string(), "S2".to_string()]
        )]
    );
    let w = &a.findings[0].witness[0];
    assert_eq!(w.objects.len(), 4, "ego, other, a second car, the road");
    assert_eq!(monitor_context(&m, w, "S1"), Truth::True);
    assert_eq!(monitor_context(&m, w, "S2"), Truth::True);
}

#[test]
fn without_the_fixtures_invariants_the_lanes_are_unordered_and_the_jump_is_gone() {
    let (_, file) = load_file("tests/fixtures/paper-as-printed.tsc");
    let text = file.text().replace("  invariant yR < yM < yL\n", "");
    assert_ne!(text, file.text(), "the fixture declares the lane order");
    let (m, _) = load_text("unordered.tsc", &text);
    let a = analyse(&m, &Options::default());
    let kinds: Vec<Kind> = a.findings.iter().map(|f| f.kind).collect();
    assert!(!kinds.contains(&Kind::Jump), "{:?}", subjects(&a.findings));
    let lanes: Vec<_> = a
        .findings
        .iter()
        .filter(|f| f.kind == Kind::LaneOrder)
        .collect();
    assert_eq!(lanes.len(), 1, "{:?}", subjects(&a.findings));
    assert!(lanes[0].message.contains("yR < yM") && lanes[0].message.contains("yM < yL"));
}

//! The compiled monitors against the reference evaluator of `tscx-model`.

use proptest::prelude::*;
use tscx_model::eval::{Evaluator as Reference, Truth};
use tscx_model::frame::{Frame, Object, Value};
use tscx_model::layout::SlotFrame;
use tscx_model::{load, Chart, Model, NodeId, SourceFile};
use tscx_monitor::compile::compile;
use tscx_monitor::eval::{Evaluator, UNBOUND};
use tscx_monitor::track::Tracker;
use tscx_monitor::{Coverage, Monitor};

fn model(text: &str) -> Model {
    load(&SourceFile::new("t.tsc", text))
        .model
        .expect("spec checks")
}

const OVERTAKING: &str = include_str!("../../../examples/overtaking.tsc");
const PRINTED: &str = include_str!("../../../tests/fixtures/paper-as-printed.tsc");
const COMPARISONS: &str = include_str!("../../../tests/fixtures/comparisons.tsc");

/// Values near the boundaries the contexts test, so that strict and non-strict
/// comparisons both get exercised.
fn coord() -> impl Strategy<Value = f64> {
    prop_oneof![
        prop::sample::select(vec![
            -3.5, -1.75, 0.0, 1.75, 3.5, -4.0, 4.0, 25.0, 50.0, -25.0, 20.0
        ]),
        -60.0..60.0f64,
    ]
}

fn car(id: String) -> impl Strategy<Value = Object> {
    (
        coord(),
        coord(),
        0.0..40.0f64,
        any::<bool>(),
        any::<bool>(),
        0..12u8,
    )
        .prop_map(move |(x, y, v, l, r, drop)| {
            let mut attrs = vec![
                ("pos".to_string(), Value::Vec2(x, y)),
                ("v".to_string(), Value::Num(v)),
                ("indicators_left".to_string(), Value::Bool(l)),
                ("indicators_right".to_string(), Value::Bool(r)),
            ];
            // Now and then a signal is missing.
            if (drop as usize) < attrs.len() {
                attrs.remove(drop as usize);
            }
            Object {
                id: id.clone(),
                class: "Car".into(),
                attrs,
            }
        })
}

fn frame() -> impl Strategy<Value = Frame> {
    (
        car("ego".into()),
        prop::collection::vec(0..1u8, 0..4),
        any::<bool>(),
    )
        .prop_flat_map(|(ego, n, two_roads)| {
            let others: Vec<_> = (0..n.len()).map(|i| car(format!("c{i}"))).collect();
            (Just(ego), others, Just(two_roads))
        })
        .prop_map(|(ego, others, two_roads)| {
            let mut objects = vec![ego];
            objects.extend(others);
            objects.push(Object {
                id: "road".into(),
                class: "DoubleLane".into(),
                attrs: vec![
                    ("yR".into(), Value::Num(-3.5)),
                    ("yM".into(), Value::Num(0.0)),
                    ("yL".into(), Value::Num(3.5)),
                ],
            });
            if two_roads {
                objects.push(Object {
                    id: "ramp".into(),
                    class: "DoubleLane".into(),
                    attrs: vec![
                        ("yR".into(), Value::Num(-7.0)),
                        ("yM".into(), Value::Num(-3.5)),
                        ("yL".into(), Value::Num(0.0)),
                    ],
                });
            }
            Frame {
                t: 0.0,
                ego: "ego".into(),
                objects,
            }
        })
}

fn check_frame(m: &Model, f: &Frame) -> Result<(), TestCaseError> {
    let reference = Reference::new(m);
    let c = compile(m).expect("compiles");
    let mut sf = SlotFrame::default();
    sf.fill(&c.layout, f).expect("lays out");
    for (exact, joint) in [(false, false), (true, false), (false, true), (true, true)] {
        let mut ev = Evaluator::new(&c).expect("the tapes build");
        ev.exact = exact;
        ev.begin_frame();
        let mut all = vec![Default::default(); c.contexts.len()];
        if joint {
            ev.contexts(&c, &sf, &mut all);
        }
        for (ci, ctx) in c.contexts.iter().enumerate() {
            let node = m.situations[m.explanations[ctx.explanation].context.0].node;
            let (want, sat) = reference.situation(f, node);
            let got = if joint {
                all[ci].clone()
            } else {
                ev.context(&c, ci, &sf)
            };
            prop_assert_eq!(got.truth, want, "context {} exact={}", ci, exact);
            if want == Truth::True {
                prop_assert_eq!(got.satisfying as usize, sat.len());
                // The reported binding is one of the reference's satisfying bindings.
                let reported: Vec<Option<usize>> = (0..m.roles.len())
                    .map(|r| (got.best[r] != UNBOUND).then_some(got.best[r] as usize))
                    .collect();
                prop_assert!(sat
                    .iter()
                    .any(|b| (0..m.roles.len()).all(|r| b[r].is_none() || b[r] == reported[r])));
            }
            if exact {
                match got.truth {
                    Truth::True => prop_assert!(got.rob >= 0.0, "rob {} for true", got.rob),
                    Truth::False => prop_assert!(got.rob <= 0.0, "rob {} for false", got.rob),
                    Truth::Unknown => {}
                }
            }
        }
    }
    Ok(())
}

/// A group's tape and the pruning enumeration in exact mode are two ways to the same
/// verdicts: truth, robustness, number of satisfying bindings and the binding reported.
fn check_tape(m: &Model, f: &Frame) -> Result<(), TestCaseError> {
    let c = compile(m).expect("compiles");
    let mut sf = SlotFrame::default();
    sf.fill(&c.layout, f).expect("lays out");
    let run = |tape: bool, exact: bool| {
        let mut ev = Evaluator::new(&c).expect("the tapes build");
        ev.tape = tape;
        ev.exact = exact;
        ev.begin_frame();
        let mut out = vec![Default::default(); c.contexts.len()];
        ev.contexts(&c, &sf, &mut out);
        out
    };
    let exact = run(false, true);
    for exact_mode in [true, false] {
        // Without exact mode, enumeration prunes, a tape computes truth only, and only
        // the sign of the robustness is meaningful.
        let pruned = run(false, exact_mode);
        for (ci, ((got, want), bound)) in run(true, exact_mode)
            .iter()
            .zip(&exact)
            .zip(&pruned)
            .enumerate()
        {
            prop_assert_eq!(got.truth, want.truth, "context {}", ci);
            prop_assert!(
                !exact_mode || got.rob == want.rob || (got.rob.is_nan() && want.rob.is_nan()),
                "context {}: robustness {} on the tape, {} enumerated",
                ci,
                got.rob,
                want.rob
            );
            // In either mode the sign of the robustness agrees with the truth.
            for v in [got, bound] {
                match v.truth {
                    Truth::True => prop_assert!(v.rob >= 0.0, "context {}: {} for true", ci, v.rob),
                    Truth::False => {
                        prop_assert!(v.rob <= 0.0, "context {}: {} for false", ci, v.rob)
                    }
                    Truth::Unknown => {}
                }
            }
            prop_assert_eq!(got.satisfying, want.satisfying, "context {}", ci);
            if want.truth == Truth::True {
                prop_assert_eq!(got.best, want.best, "context {}", ci);
            }
        }
    }
    Ok(())
}

/// Tracking's tapes give every manoeuvre node the truth the node evaluator gives it,
/// under each binding of the frame's objects, a missing object (unbound role) included.
fn check_node_tapes(m: &Model, f: &Frame) -> Result<(), TestCaseError> {
    let c = compile(m).expect("compiles");
    let mut sf = SlotFrame::default();
    sf.fill(&c.layout, f).expect("lays out");
    let Some(ego) = sf.ego else { return Ok(()) };
    let mut ev = Evaluator::new(&c).expect("the tapes build");
    let cars = sf.by_class[c.role_class[1].0].clone();
    let roads = sf.by_class[c.role_class[2].0].clone();
    for &other in cars
        .iter()
        .filter(|&&o| o as usize != ego)
        .chain([&UNBOUND])
    {
        for &lane in roads.iter().chain([&UNBOUND]) {
            let mut b = [UNBOUND; tscx_monitor::compile::MAX_ROLES];
            (b[0], b[1], b[2]) = (ego as u32, other, lane);
            for ei in 0..c.manoeuvres.len() {
                let mut got = Vec::new();
                ev.node_truths(&c, ei, &sf, &b, |n, t| got.push((n, t)));
                prop_assert!(!got.is_empty());
                for (n, t) in got {
                    let want = ev.node(&c, n, &sf, &b).truth;
                    prop_assert_eq!(t, want, "node {} under {:?}", n, &b[..3]);
                }
            }
        }
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 400, ..ProptestConfig::default() })]

    #[test]
    fn tapes_agree_with_the_enumeration(f in frame()) {
        check_tape(&model(OVERTAKING), &f)?;
        check_tape(&model(PRINTED), &f)?;
        check_tape(&model(COMPARISONS), &f)?;
    }

    #[test]
    fn manoeuvre_tapes_agree_with_the_node_evaluator(f in frame()) {
        check_node_tapes(&model(OVERTAKING), &f)?;
        check_node_tapes(&model(PRINTED), &f)?;
        check_node_tapes(&model(COMPARISONS), &f)?;
    }

    #[test]
    fn the_monitor_checks_invariants_and_coverage_as_the_reference_does(fs in drive()) {
        for spec in [OVERTAKING, PRINTED, COMPARISONS] {
            check_drive(&model(spec), &fs)?;
        }
    }

    #[test]
    fn compiled_contexts_agree_with_the_reference(f in frame()) {
        check_frame(&model(OVERTAKING), &f)?;
        check_frame(&model(PRINTED), &f)?;
        check_frame(&model(COMPARISONS), &f)?;
    }
}

/// A drive of random frames, now and then with a car driving backwards or the road's
/// lines out of order, both against the class invariants.
fn drive() -> impl Strategy<Value = Vec<Frame>> {
    prop::collection::vec((frame(), 0..8u8), 1..12).prop_map(|fs| {
        fs.into_iter()
            .enumerate()
            .map(|(k, (mut f, bad))| {
                f.t = k as f64 * 0.05;
                match bad {
                    0 => {
                        if let Some(v) = f.objects[0].attrs.iter_mut().find(|a| a.0 == "v") {
                            v.1 = Value::Num(-1.0);
                        }
                    }
                    1 => {
                        let road = f.objects.last_mut().expect("the road");
                        road.attrs[1].1 = Value::Num(5.0);
                    }
                    _ => {}
                }
                f
            })
            .collect()
    })
}

fn check_drive(m: &Model, frames: &[Frame]) -> Result<(), TestCaseError> {
    let reference = Reference::new(m);
    let mut mon = Monitor::new(m, Default::default()).expect("compiles");
    let mut sf = SlotFrame::default();
    let mut events = Vec::new();
    for f in frames {
        sf.fill(mon.layout(), f).expect("lays out");
        events.clear();
        mon.step(&sf, &mut events);
        let invalid = !reference.invariant_violations(f).is_empty();
        prop_assert_eq!(
            events
                .iter()
                .any(|e| e.kind == tscx_monitor::Kind::InvalidFrame),
            invalid,
            "invalid_frame at {}",
            f.t
        );
        for (i, e) in m.explanations.iter().enumerate() {
            let want = reference.verdict(f, m.situations[e.context.0].node);
            prop_assert_eq!(mon.verdicts()[i].truth, want, "{} at {}", e.name, f.t);
        }
        let want = match reference.covered(f) {
            Truth::True => Coverage::Covered,
            Truth::False => Coverage::Uncovered,
            Truth::Unknown => Coverage::Unknown,
        };
        prop_assert_eq!(mon.coverage(), Some(want), "coverage at {}", f.t);
    }
    Ok(())
}

/// Charts with every operator, minimum durations and choices.
const CHARTS: &str = r#"
class Car { pos: vec2 [m]; v: real [m/s]; a, b, c: bool }
ego: Car
node A { ego.a }
node B { ego.b }
node C { ego.c }
node Afor for at least 0.1 s { ego.a }
manoeuvre seq3 = A ; B ; C
manoeuvre seq_min = Afor ; B
manoeuvre choice = alt { A ; C | B ; C }
manoeuvre nested = A ; alt { B | C } ; A
manoeuvre both = par { A ; B & node { ego.a or ego.b } }
manoeuvre negated = not (A ; B)
manoeuvre mixed = par { A ; alt { B | C } & not C }
situation S { ego.v >= 0 }
explanation e {
  context S
  expectable seq3, seq_min, choice, nested
  unexpectable both, negated, mixed
}
"#;

fn bools_frame(t: f64, a: bool, b: bool, c: bool) -> Frame {
    Frame {
        t,
        ego: "ego".into(),
        objects: vec![Object {
            id: "ego".into(),
            class: "Car".into(),
            attrs: vec![
                ("pos".into(), Value::Vec2(0.0, 0.0)),
                ("v".into(), Value::Num(1.0)),
                ("a".into(), Value::Bool(a)),
                ("b".into(), Value::Bool(b)),
                ("c".into(), Value::Bool(c)),
            ],
        }],
    }
}

/// The node sequences of a chart without `par` or `not`.
fn sequences(c: &Chart) -> Option<Vec<Vec<NodeId>>> {
    match c {
        Chart::Node(n) => Some(vec![vec![*n]]),
        Chart::Alt(ps) => ps
            .iter()
            .map(sequences)
            .collect::<Option<Vec<_>>>()
            .map(|v| v.concat()),
        Chart::Seq(ps) => {
            let mut acc = vec![Vec::new()];
            for p in ps {
                let alts = sequences(p)?;
                acc = acc
                    .iter()
                    .flat_map(|a: &Vec<NodeId>| {
                        alts.iter().map(move |b| [a.as_slice(), b].concat())
                    })
                    .collect();
            }
            Some(acc)
        }
        Chart::Par(_) | Chart::Not(_) => None,
    }
}

/// Brute force: the earliest onset over every split of frames `s..=e` into blocks of a
/// sequence, each block holding its node for its minimum duration; the onset of a split
/// is the first frame of its first block whose node is not implied (`Some(None)` when
/// every node is implied, `None` when no split matches).
fn onset_by_splits(
    m: &Model,
    frames: &[Frame],
    s: usize,
    e: usize,
    seq: &[NodeId],
    holds: &dyn Fn(NodeId, usize) -> bool,
    implied: &dyn Fn(NodeId) -> bool,
) -> Option<Option<f64>> {
    let (n, rest) = seq.split_first()?;
    let ok = |b: usize, k: usize| {
        frames[k].t - frames[b].t + 1e-9 >= m.nodes[n.0].min_duration
            && (b..=k).all(|i| holds(*n, i))
    };
    let here = (!implied(*n)).then_some(frames[s].t);
    if rest.is_empty() {
        return ok(s, e).then_some(here);
    }
    let mut best: Option<Option<f64>> = None;
    for k in s..e {
        if !ok(s, k) {
            continue;
        }
        if let Some(o) = onset_by_splits(m, frames, k + 1, e, rest, holds, implied) {
            let o = here.or(o);
            best = Some(match best {
                None => o,
                Some(b) => match (b, o) {
                    (Some(x), Some(y)) => Some(x.min(y)),
                    (x, y) => x.or(y),
                },
            });
        }
    }
    best
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 300, ..ProptestConfig::default() })]

    /// Online tracking finds, at every frame, whether some segment starting at or after
    /// the entry frame ends here and matches, its earliest start, and the onset of that
    /// match (its first node the context does not imply): exactly what a brute-force
    /// enumeration of every segment and every split finds.
    #[test]
    fn sequence_matching_equals_brute_force(
        rows in prop::collection::vec((any::<bool>(), any::<bool>(), any::<bool>(), 1..3u8), 1..8),
        entry in 0usize..3,
        implied_mask in 0u8..16,
    ) {
        let m = model(CHARTS);
        let c = compile(&m).expect("compiles");
        let reference = Reference::new(&m);
        let mut t = 0.0;
        let frames: Vec<Frame> = rows.iter().map(|&(a, b, cc, dt)| { t += 0.05 * f64::from(dt); bools_frame(t, a, b, cc) }).collect();
        let entry = entry.min(frames.len() - 1);
        let min = |n: usize| c.nodes[n].min_duration;
        let implied_model = |n: NodeId| n.0 < 4 && implied_mask & (1 << n.0) != 0;
        let implied = |n: usize| implied_model(c.node_origin[n]);
        for (j, (mi, _, chart)) in c.manoeuvres[0].iter().enumerate() {
            let mut tracker = Tracker::new(chart, &min, &implied);
            let mut ev = Evaluator::new(&c).expect("the tapes build");
            let mut sf = SlotFrame::default();
            let mchart = &m.manoeuvres[*mi].chart;
            let rb = reference.bindings(&frames[0], &m.chart_roles(mchart))[0].clone();
            let node_holds = |n: NodeId, i: usize| reference.node(&frames[i], &rb, n) == Truth::True;
            for (e, f) in frames.iter().enumerate() {
                sf.fill(&c.layout, f).unwrap();
                ev.begin_frame();
                let mut b = [UNBOUND; tscx_monitor::compile::MAX_ROLES];
                b[0] = 0;
                let truths: Vec<bool> = (0..c.nodes.len()).map(|n| ev.node(&c, n, &sf, &b).truth == Truth::True).collect();
                let got = tracker.step(e as u64, f.t, &|n| truths[n], entry as u64, &min);
                let want = (entry..=e).find(|&s| reference.chart(&frames[s..=e], &rb, mchart) == Truth::True);
                let name = &m.manoeuvres[*mi].name;
                prop_assert_eq!(got.map(|s| s.frame as usize), want, "manoeuvre {} ({}) at frame {}", j, name, e);
                let (Some(got), Some(s)) = (got, want) else { continue };
                let want_onset = match sequences(mchart) {
                    // `par` and `not` decide a match as a whole: the onset is its start.
                    None => Some(frames[s].t),
                    Some(seqs) => seqs
                        .iter()
                        .filter_map(|q| onset_by_splits(&m, &frames, s, e, q, &node_holds, &implied_model))
                        .reduce(|a, b| match (a, b) {
                            (Some(x), Some(y)) => Some(x.min(y)),
                            (x, y) => x.or(y),
                        })
                        .flatten(),
                };
                prop_assert_eq!(got.onset, want_onset, "onset of {} at frame {}", name, e);
            }
        }
    }
}

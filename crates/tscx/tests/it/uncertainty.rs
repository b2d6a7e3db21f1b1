//! Monitoring under an error model: sound definite verdicts on noisy drives whose ground
//! truth the simulator knows, and a property test against the reference evaluator on
//! ground truths sampled inside the error box.

use proptest::prelude::*;
use tscx_model::eval::{Evaluator, Truth};
use tscx_model::frame::{Frame, Value};
use tscx_model::{load, Model, SourceFile};
use tscx_monitor::uncertain::{EnterOn, ErrorModel, UncertainMonitor};
use tscx_monitor::{Monitor, Options, SlotFrame};

fn case_study() -> Model {
    load(&SourceFile::new(
        "overtaking.tsc",
        include_str!("../../../../examples/overtaking.tsc"),
    ))
    .model
    .expect("the case study checks")
}

fn error_model(model: &Model, entries: &[&str]) -> ErrorModel {
    let mut em = ErrorModel::default();
    for e in entries {
        em.push(e).expect("an entry");
    }
    em.check(model).expect("fits the spec");
    em
}

/// SplitMix64, for noise the test controls.
struct Rng(u64);

impl Rng {
    fn uniform(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    }

    /// Uniform in [−b, b].
    fn within(&mut self, b: f64) -> f64 {
        (2.0 * self.uniform() - 1.0) * b
    }
}

/// The frame with every vehicle's position moved by at most `b` per component.
fn measured(f: &Frame, b: f64, rng: &mut Rng) -> Frame {
    let mut m = f.clone();
    for o in &mut m.objects {
        for (name, v) in &mut o.attrs {
            if let (true, Value::Vec2(x, y)) = (name == "pos", v) {
                *x += rng.within(b);
                *y += rng.within(b);
            }
        }
    }
    m
}

/// Each explanation's verdict on each frame: (plain monitor on the truth, plain on the
/// measurements, the error model's verdict on the measurements).
fn verdicts(scenario: &str, bound: f64, seed: u64) -> Vec<Vec<(Truth, Truth, &'static str)>> {
    let model = case_study();
    let em = error_model(&model, &[&format!("pos={bound}")]);
    let frames = tscx_sim::run(&tscx_sim::Scenario::builtin(scenario).unwrap(), None);
    let mut truth = Monitor::new(&model, Options::default()).unwrap();
    let mut plain = Monitor::new(&model, Options::default()).unwrap();
    let mut boxed =
        UncertainMonitor::new(&model, &em, Options::default(), EnterOn::Definite).unwrap();
    let (mut st, mut sm, mut sb, mut ev) = (
        SlotFrame::default(),
        SlotFrame::default(),
        SlotFrame::default(),
        Vec::new(),
    );
    let mut rng = Rng(seed);
    let mut out = Vec::new();
    for f in &frames {
        let m = measured(f, bound, &mut rng);
        st.fill(truth.layout(), f).unwrap();
        sm.fill(plain.layout(), &m).unwrap();
        sb.fill(boxed.layout(), &m).unwrap();
        truth.step(&st, &mut ev);
        plain.step(&sm, &mut ev);
        boxed.step(&mut sb, &mut ev);
        let row = (truth.verdicts().iter())
            .zip(plain.verdicts())
            .zip(boxed.verdicts())
            .map(|((t, p), b)| (t.truth, p.truth, b))
            .collect();
        out.push(row);
    }
    out
}

#[test]
fn definite_verdicts_on_noisy_drives_never_contradict_the_ground_truth() {
    let (mut plain_wrong, mut truth_true, mut still_definite) = (0, 0, 0);
    for (scenario, seed) in [
        ("overtaking", 1),
        ("abort", 2),
        ("blocked", 3),
        ("overtaking", 4),
    ] {
        for (k, row) in verdicts(scenario, 0.3, seed).iter().enumerate() {
            for (i, &(truth, plain, boxed)) in row.iter().enumerate() {
                match boxed {
                    "true" => assert_eq!(truth, Truth::True, "{scenario}, frame {k}, context {i}"),
                    "false" => {
                        assert_eq!(truth, Truth::False, "{scenario}, frame {k}, context {i}")
                    }
                    _ => {}
                }
                plain_wrong += usize::from(plain != truth);
                if truth == Truth::True {
                    truth_true += 1;
                    still_definite += usize::from(boxed == "true");
                }
            }
        }
    }
    // The plain monitor on the same measurements is wrong near the boundaries.
    assert!(plain_wrong > 0, "the noise never flipped a plain verdict");
    // And the error model keeps most true verdicts definite.
    let share = still_definite as f64 / truth_true as f64;
    assert!(
        share >= 0.8,
        "{still_definite} of {truth_true} true verdicts definite ({share:.2})"
    );
}

/// A small spec whose contexts are one atom, a conjunction with a shared variable, a
/// nowhere-box and an unreliable boolean.
const SMALL: &str = "class Car {\n  pos: vec2 [m]\n  v: real [m/s]\n  blink: bool\n}\nclass Road {\n  yR, yM, yL: real [m]\n  lane right = yR .. yM\n  lane left = yM .. yL\n}\nego: Car\nrole other: Car\nrole lane: Road\nsituation Ahead { distance ego -> other <= 20 m  ego behind other }\nsituation Band { ego.pos.y - other.pos.y > 1  ego.pos.y < 2 }\nsituation Free { ego in lane right  nowhere Car in lane left within 30 m of ego }\nsituation Blink { other.blink  other.v > ego.v }\nmanoeuvre M = node { ego behind other }\nmanoeuvre N = node { ego ahead of other }\nmanoeuvre P = node { ego in lane right }\nmanoeuvre Q = node { ego in lane left }\nexplanation A { context Ahead expectable M unexpectable N }\nexplanation B { context Band expectable M unexpectable N }\nexplanation F { context Free expectable P unexpectable Q }\nexplanation K { context Blink expectable M unexpectable N }\n";

fn car(id: &str, x: f64, y: f64, v: f64, blink: bool) -> tscx_model::frame::Object {
    tscx_model::frame::Object {
        id: id.into(),
        class: "Car".into(),
        attrs: vec![
            ("pos".into(), Value::Vec2(x, y)),
            ("v".into(), Value::Num(v)),
            ("blink".into(), Value::Bool(blink)),
        ],
    }
}

fn road() -> tscx_model::frame::Object {
    tscx_model::frame::Object {
        id: "road".into(),
        class: "Road".into(),
        attrs: vec![
            ("yR".into(), Value::Num(-3.5)),
            ("yM".into(), Value::Num(0.0)),
            ("yL".into(), Value::Num(3.5)),
        ],
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(300))]

    /// `true` means every sampled ground truth in the box satisfies the context, `false`
    /// that none does; `possible` means a sample or the box's corners decide both ways
    /// for the single-atom context.
    #[test]
    fn verdicts_under_an_error_box_are_sound(
        cars in proptest::collection::vec((-40.0..40.0f64, -5.0..5.0f64, 0.0..30.0f64, any::<bool>()), 2..4),
        e_pos in 0.0..1.5f64,
        e_v in 0.0..2.0f64,
        unreliable in any::<bool>(),
        rel in prop_oneof![Just(0.0), 0.0..5.0f64],
        e_a in proptest::option::of(0.0..2.0f64),
        seed in any::<u64>(),
    ) {
        let model = load(&SourceFile::new("small.tsc", SMALL)).model.expect("checks");
        let blink = if unreliable { "blink=unreliable" } else { "blink=exact" };
        // A relative part, and a bound for one object, take the per-frame path; plain
        // absolute bounds are folded into the atoms.
        let mut entries = vec![format!("pos={e_pos}"), format!("v={e_v}+{rel}%"), blink.to_string()];
        if let Some(e) = e_a {
            entries.push(format!("a.pos={e}"));
        }
        let entries: Vec<&str> = entries.iter().map(String::as_str).collect();
        let em = error_model(&model, &entries);
        let mut objects: Vec<_> = cars
            .iter()
            .enumerate()
            .map(|(i, &(x, y, v, b))| car(if i == 0 { "ego" } else { ["a", "b", "c"][i - 1] }, x, y, v, b))
            .collect();
        objects.push(road());
        let frame = Frame { t: 0.0, ego: "ego".into(), objects };
        let mut mon = UncertainMonitor::new(&model, &em, Options::default(), EnterOn::Definite).unwrap();
        let mut sf = SlotFrame::default();
        sf.fill(mon.layout(), &frame).unwrap();
        mon.step(&mut sf, &mut Vec::new());
        let verdicts = mon.verdicts();
        // Sample ground truths in the box, corners included, and evaluate the measured
        // spec on each with the reference evaluator.
        let reference = Evaluator::new(&model);
        let mut rng = Rng(seed);
        let mut seen = vec![(false, false); model.explanations.len()];
        for k in 0..200 {
            let mut truth = frame.clone();
            for o in truth.objects.iter_mut().filter(|o| o.class == "Car") {
                let e_pos = match (o.id.as_str(), e_a) {
                    ("a", Some(e)) => e,
                    _ => e_pos,
                };
                for (name, v) in &mut o.attrs {
                    let pick = |rng: &mut Rng, b: f64| if k < 8 { if rng.uniform() < 0.5 { -b } else { b } } else { rng.within(b) };
                    match (name.as_str(), v) {
                        ("pos", Value::Vec2(x, y)) => { *x += pick(&mut rng, e_pos); *y += pick(&mut rng, e_pos); }
                        ("v", Value::Num(s)) => {
                            let b = e_v + rel / 100.0 * s.abs();
                            *s += pick(&mut rng, b);
                        }
                        ("blink", Value::Bool(b)) if unreliable && rng.uniform() < 0.5 => *b = !*b,
                        _ => {}
                    }
                }
            }
            for (i, e) in model.explanations.iter().enumerate() {
                let node = model.situations[e.context.0].node;
                let (t, _) = reference.situation(&truth, node);
                if t == Truth::True { seen[i].0 = true } else { seen[i].1 = true }
            }
        }
        for (i, v) in verdicts.iter().enumerate() {
            let name = &model.explanations[i].name;
            match *v {
                "true" => prop_assert!(!seen[i].1, "{name}: true, but a ground truth in the box falsifies it"),
                "false" => prop_assert!(!seen[i].0, "{name}: false, but a ground truth in the box satisfies it"),
                _ => {}
            }
        }
    }
}

#[test]
fn the_command_line_takes_error_models_and_refuses_bad_ones_naming_them() {
    use crate::common::tscx;
    let input = "tests/fixtures/overtaking-noisy.jsonl";
    // Every frame's verdicts carry `possible`; a possible context is an event.
    let (code, out, err) = tscx(&[
        "monitor",
        "examples/overtaking.tsc",
        "--input",
        input,
        "--every-frame",
        "--error",
        "pos=0.3",
        "--error",
        "v=0.1+1%",
        "--error",
        "indicators_left=exact",
    ]);
    assert_eq!(code, 0, "{err}");
    let lines: Vec<serde_json::Value> = out
        .lines()
        .map(|l| serde_json::from_str(l).expect("JSON"))
        .collect();
    let frames: Vec<&serde_json::Value> = lines.iter().filter(|l| l["event"] == "frame").collect();
    let verdict =
        |f: &serde_json::Value, e: &str| f["verdicts"][e]["verdict"].as_str().map(str::to_string);
    assert!(
        frames
            .iter()
            .any(|f| verdict(f, "closing_gap").as_deref() == Some("possible")),
        "no frame reads closing_gap as possible"
    );
    assert!(lines.iter().any(|l| l["event"] == "possible"));
    assert!(lines
        .iter()
        .filter(|l| l["event"] == "outcome")
        .all(|l| l["certain"] == true));
    // The optimistic reading enters on possible verdicts; its outcomes are not certain.
    let (code, out, _) = tscx(&[
        "monitor",
        "examples/overtaking.tsc",
        "--input",
        input,
        "--error",
        "pos=0.3",
        "--enter-on",
        "possible",
    ]);
    assert_eq!(code, 0);
    assert!(out.contains("\"certain\":false"), "{out}");
    // Bad error models, each named.
    for (args, want) in [
        (
            vec!["--error", "v=-0.2"],
            "--error v=-0.2: a bound must be a finite number ≥ 0",
        ),
        (
            vec!["--error", "speed=0.2"],
            "--error speed=0.2: no class of the spec has an attribute `speed`",
        ),
        (
            vec!["--error", "indicators_left=0.5"],
            "`indicators_left` is a bool: say `exact` or `unreliable`",
        ),
        (vec!["--error", "v=unreliable"], "`v` is a number"),
        (vec!["--error", "v.x=0.3"], "`v` is not a vec2"),
        (vec!["--error", "pos"], "write ATTRIBUTE=BOUND"),
        (vec!["--error", "pos=fast"], "`fast` is not a bound"),
        (
            vec!["--error", "v=1e308+1e308"],
            "`1e308+1e308` adds up to more than a number holds",
        ),
        (vec!["--enter-on", "possible"], "give one with --error"),
        (
            vec!["--error", "pos=0.3", "--enter-on", "maybe"],
            "--enter-on takes definite or possible",
        ),
    ] {
        let mut all = vec!["monitor", "examples/overtaking.tsc", "--input", input];
        all.extend(args.iter().copied());
        let (code, _, err) = tscx(&all);
        assert_eq!(code, 2, "{args:?}: {err}");
        assert!(err.contains(want), "{args:?}: {err}");
    }
    let (code, _, err) = tscx(&["formulas", "examples/overtaking.tsc", "--error", "pos=0.3"]);
    assert_eq!(code, 2);
    assert!(err.contains("does not use --error"), "{err}");
    // The demo and the report take an error model too.
    let (code, out, err) = tscx(&["demo", "--headless", "--error", "pos=0.6"]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("possible   closing_gap"), "{out}");
    let (code, _, err) = tscx(&["demo", "--input", input, "--error", "pos=0.6"]);
    assert_eq!(code, 2);
    assert!(err.contains("tscx monitor --input"), "{err}");
    let report = crate::common::temp("possible-report.html");
    let (code, _, err) = tscx(&[
        "report",
        "examples/overtaking.tsc",
        "--input",
        input,
        "--error",
        "pos=0.6",
        "--out",
        report.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    let html = std::fs::read_to_string(&report).unwrap();
    assert!(html.contains("class=\"possible\"") && html.contains("possibly holds"));
}

#[test]
fn margins_are_the_smallest_error_that_confuses_two_contexts_with_witnesses() {
    use tscx_analysis::margins::margins;
    // Near (≤ 20 m) and Far (≥ 30 m) are 10 m apart: each position 5 m off confuses them.
    let spec = "class Car {\n  pos: vec2 [m]\n  v: real [m/s]\n}\nego: Car\nrole other: Car\nsituation Near { ego behind other  distance ego -> other <= 20 m }\nsituation Far { ego behind other  distance ego -> other >= 30 m }\nmanoeuvre M = node { ego behind other }\nmanoeuvre N = node { ego ahead of other }\nexplanation A { context Near expectable M unexpectable N }\nexplanation B { context Far expectable M unexpectable N }\n";
    let model = load(&SourceFile::new("gap.tsc", spec))
        .model
        .expect("checks");
    let found = margins(&model, 100.0, &|_, _, _| 1.0).expect("encodes");
    let pair = found
        .iter()
        .find(|m| m.b.as_deref() == Some("Far"))
        .unwrap();
    assert_eq!(pair.distance, Some(5.0));
    // The witnesses: one frame of each context, no measured value more than 5 m apart.
    let (x, y) = pair.witness.clone().expect("a witness pair");
    let reference = Evaluator::new(&model);
    let node = |n: &str| model.situations.iter().find(|s| s.name == n).unwrap().node;
    assert_eq!(reference.situation(&x, node("Near")).0, Truth::True);
    assert_eq!(reference.situation(&y, node("Far")).0, Truth::True);
    for (a, b) in x.objects.iter().zip(&y.objects) {
        if let (Some(Value::Vec2(x1, y1)), Some(Value::Vec2(x2, y2))) = (a.get("pos"), b.get("pos"))
        {
            assert!((x1 - x2).abs() <= 5.0 + 1e-9 && (y1 - y2).abs() <= 5.0 + 1e-9);
        }
    }
    // In multiples of declared bounds: 2 m tolerates 2.5 of them; 6 m confuses them.
    let found = margins(&model, 100.0, &|_, a, _| if a == "pos" { 2.0 } else { 0.0 }).unwrap();
    assert_eq!(found[0].distance, Some(2.5));
    let found = margins(&model, 100.0, &|_, a, _| if a == "pos" { 6.0 } else { 0.0 }).unwrap();
    assert!(found[0].distance.is_some_and(|d| d < 1.0 && d > 0.83));
    // The case study: consecutive phases touch; a lane change and approaching differ in
    // the indicator, which no position error changes.
    let model = case_study();
    let found = margins(&model, 100.0, &|_, _, _| 1.0).unwrap();
    let get = |a: &str, b: Option<&str>| {
        found
            .iter()
            .find(|m| m.a == a && m.b.as_deref() == b)
            .unwrap()
            .distance
    };
    assert!(get("S1", Some("S2")).is_some_and(|d| d <= 0.001));
    assert_eq!(get("S1", Some("C3")), None);
    assert!(get("C4", None).is_some_and(|d| d <= 0.001));
}

#[test]
fn a_mapping_declares_error_bounds_and_the_command_line_overrides_them() {
    use crate::common::{temp, tscx};
    let base =
        std::fs::read_to_string(crate::common::root().join("examples/highway-env.toml")).unwrap();
    let dir = temp("mapping-errors");
    std::fs::create_dir_all(&dir).unwrap();
    let with = dir.join("with-errors.toml");
    std::fs::write(
        &with,
        format!(
            "{base}\n[errors]\npos = 0.5\nv = \"0.2+2%\"\n\n[objects.other.errors]\npos = 0.8\n"
        ),
    )
    .unwrap();
    let run = |map: &str, extra: &[&str]| {
        let mut args = vec![
            "monitor",
            "examples/overtaking.tsc",
            "--input",
            "tests/fixtures/highway_overtake_20hz.csv",
            "--map",
            map,
        ];
        args.extend(extra);
        tscx(&args)
    };
    let (code, plain, err) = run("examples/highway-env.toml", &[]);
    assert_eq!(code, 0, "{err}");
    let (code, bounded, err) = run(with.to_str().unwrap(), &["--every-frame"]);
    assert_eq!(code, 0, "{err}");
    assert!(!plain.contains("\"possible\""));
    // Near the 25 m boundary the verdicts are possible; the outcomes rest on certain ones.
    assert!(bounded.contains("\"verdict\":\"possible\""));
    assert!(bounded.contains("\"certain\":true"));
    // The command line's exact bounds override the mapping's: the plain events again.
    let (_, exact, _) = run(
        with.to_str().unwrap(),
        &["--error", "pos=exact", "--error", "v=exact"],
    );
    // The same events (outcomes aside, which say they are certain).
    let events = |s: &str| -> Vec<String> {
        s.lines()
            .map(|l| l.replace(",\"certain\":true", ""))
            .collect()
    };
    assert_eq!(events(&exact), events(&plain));
    // A bound the spec cannot take is refused where the mapping writes it.
    let bad = dir.join("bad-errors.toml");
    std::fs::write(&bad, format!("{base}\n[errors]\nindicators_left = 0.5\n")).unwrap();
    let (code, _, err) = run(bad.to_str().unwrap(), &[]);
    assert_eq!(code, 2, "{err}");
    let line = base.lines().count() + 3;
    assert!(
        err.contains(&format!("bad-errors.toml:{line}:1")) && err.contains("is a bool"),
        "{err}"
    );
}

/// The exact verdict of a context over an error box, by the solver: whether some ground
/// truth in the box satisfies it, and whether some falsifies it.
fn exact(
    model: &Model,
    frame: &Frame,
    bound: &dyn Fn(&str, &str) -> f64,
    context: &str,
) -> (bool, bool) {
    use tscx_analysis::encode::{rational, Encoder, Slot, Universe, Vars};
    use z3::{SatResult, Solver};
    let cars: Vec<&tscx_model::frame::Object> =
        frame.objects.iter().filter(|o| o.class == "Car").collect();
    let road = frame.objects.iter().find(|o| o.class == "Road").unwrap();
    let roles: Vec<tscx_model::RoleId> = (0..model.roles.len()).map(tscx_model::RoleId).collect();
    let car = model
        .classes
        .iter()
        .position(|c| c.name == "Car")
        .map(tscx_model::ClassId)
        .unwrap();
    let u = Universe::new(model, &roles, &[(car, cars.len() - 2)]);
    let vars = Vars::new(model, &u, "", None);
    // Universe objects: ego, other, lane, then the extra cars; the frame's in that order.
    let mut of_universe: Vec<&tscx_model::frame::Object> = vec![cars[0], cars[1], road];
    of_universe.extend(&cars[2..]);
    let solver = Solver::new();
    let num = |x: f64| rational(x).unwrap();
    for (obj, attr, k, slot) in vars.iter() {
        let o = of_universe[obj];
        let class = &model.classes[u.objects[obj].class.0];
        let name = &class.attrs[attr.0].name;
        let measured = match o.get(name) {
            Some(Value::Vec2(x, y)) => Value::Num(if k == 0 { x } else { y }),
            Some(v) => v,
            None => continue,
        };
        match (slot, measured) {
            (Slot::Real(t), Value::Num(m)) => {
                let e = bound(&o.id, name);
                solver.assert(t.ge(num(m - e)));
                solver.assert(t.le(num(m + e)));
            }
            (Slot::Bool(b), Value::Bool(m)) if bound(&o.id, name) == 0.0 => {
                solver.assert(b.eq(z3::ast::Bool::from_bool(m)));
            }
            _ => {}
        }
    }
    let node = model
        .situations
        .iter()
        .find(|s| s.name == context)
        .unwrap()
        .node;
    let c = Encoder::new(model).situation(node, &u, &vars).unwrap();
    let sat = |f: z3::ast::Bool| {
        solver.push();
        solver.assert(&f);
        let r = solver.check() == SatResult::Sat;
        solver.pop(1);
        r
    };
    (sat(c.clone()), sat(c.not()))
}

/// The exact verdict under the monitor's reading of roles: `true` if one binding of
/// `other` holds in every ground truth in the box, `false` if none holds in any, else
/// `possible`. With several candidates this is sharper than the solver's verdict over
/// the whole frame, which is also `true` when every ground truth has some binding but no
/// one binding serves them all. Only for contexts that name no object but ego and other.
fn per_binding(
    model: &Model,
    frame: &Frame,
    bound: &dyn Fn(&str, &str) -> f64,
    context: &str,
) -> &'static str {
    let cars: Vec<&tscx_model::frame::Object> =
        frame.objects.iter().filter(|o| o.class == "Car").collect();
    let road = frame.objects.iter().find(|o| o.class == "Road").unwrap();
    let each: Vec<(bool, bool)> = cars[1..]
        .iter()
        .map(|other| {
            let objects = vec![cars[0].clone(), (*other).clone(), road.clone()];
            let one = Frame {
                t: frame.t,
                ego: frame.ego.clone(),
                objects,
            };
            exact(model, &one, bound, context)
        })
        .collect();
    if each.contains(&(true, false)) {
        "true"
    } else if each.iter().all(|&b| b == (false, true)) {
        "false"
    } else {
        "possible"
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(150))]

    /// Against the solver: every verdict is sound (definite only where the solver over the
    /// whole frame agrees), and a context whose atoms are exact over the box (one linear
    /// form, or atoms on disjoint variables) gets exactly the solver's verdict binding by
    /// binding.
    #[test]
    fn possible_verdicts_match_the_solver_where_the_atoms_are_exact(
        cars in proptest::collection::vec((-30.0..30.0f64, -5.0..5.0f64, 0.0..30.0f64, any::<bool>()), 2..4),
        e_pos in 0.0..1.5f64,
        e_v in 0.0..2.0f64,
        rel in prop_oneof![Just(0.0), 0.0..5.0f64],
        unreliable in any::<bool>(),
    ) {
        let model = load(&SourceFile::new("small.tsc", SMALL)).model.expect("checks");
        let blink = if unreliable { "blink=unreliable" } else { "blink=exact" };
        let entries = [format!("pos={e_pos}"), format!("v={e_v}+{rel}%"), blink.to_string()];
        let entries: Vec<&str> = entries.iter().map(String::as_str).collect();
        let em = error_model(&model, &entries);
        let mut objects: Vec<_> = cars
            .iter()
            .enumerate()
            .map(|(i, &(x, y, v, b))| car(if i == 0 { "ego" } else { ["a", "b", "c"][i - 1] }, x, y, v, b))
            .collect();
        objects.push(road());
        let frame = Frame { t: 0.0, ego: "ego".into(), objects };
        let mut mon = UncertainMonitor::new(&model, &em, Options::default(), EnterOn::Definite).unwrap();
        let mut sf = SlotFrame::default();
        sf.fill(mon.layout(), &frame).unwrap();
        mon.step(&mut sf, &mut Vec::new());
        let verdicts = mon.verdicts();
        let speeds: Vec<(String, f64)> = frame.objects.iter().filter_map(|o| match o.get("v") {
            Some(Value::Num(v)) => Some((o.id.clone(), v)),
            _ => None,
        }).collect();
        let bound = |id: &str, attr: &str| match attr {
            "pos" => e_pos,
            "v" => e_v + rel / 100.0 * speeds.iter().find(|(i, _)| i == id).map_or(0.0, |s| s.1.abs()),
            "blink" if unreliable => 1.0,
            _ => 0.0,
        };
        for (i, e) in model.explanations.iter().enumerate() {
            let context = &model.situations[e.context.0].name;
            let (some_true, some_false) = exact(&model, &frame, &bound, context);
            let want = match (some_true, some_false) {
                (true, false) => "true",
                (false, true) => "false",
                _ => "possible",
            };
            if verdicts[i] != "possible" {
                prop_assert_eq!(verdicts[i], want, "{} (sound)", context);
            }
            if matches!(context.as_str(), "Ahead" | "Blink") {
                prop_assert_eq!(verdicts[i], per_binding(&model, &frame, &bound, context), "{}", context);
            }
        }
    }
}

#[test]
fn a_ros2_mapping_bounds_the_attributes_a_topic_feeds() {
    use crate::common::{temp, tscx};
    let base =
        std::fs::read_to_string(crate::common::root().join("tests/fixtures/ros2/highway-env.toml"))
            .unwrap();
    let map = temp("ros2-errors.toml");
    std::fs::write(
        &map,
        format!("{base}\n[topics.\"/carla/ego_vehicle/odometry\".errors]\npos = 0.8\n"),
    )
    .unwrap();
    let (code, out, err) = tscx(&[
        "monitor",
        "examples/overtaking.tsc",
        "--input",
        "tests/fixtures/ros2/highway_overtake.mcap",
        "--map",
        map.to_str().unwrap(),
        "--every-frame",
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("\"verdict\":\"possible\""));
    assert!(out.contains("\"certain\":true"));
    // A bound on an attribute the spec lacks is refused, naming the mapping.
    std::fs::write(&map, format!("{base}\n[errors]\nspeed = 0.2\n")).unwrap();
    let (code, _, err) = tscx(&[
        "monitor",
        "examples/overtaking.tsc",
        "--input",
        "tests/fixtures/ros2/highway_overtake.mcap",
        "--map",
        map.to_str().unwrap(),
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("ros2-errors.toml:")
            && err.contains("no class of the spec has an attribute `speed`"),
        "{err}"
    );
}

/// The coverage each frame's events leave, against its verdicts (`--every-frame`):
/// ⊥ (`uncovered`) only where every verdict is false; a frame where a context possibly
/// holds is `uncovered_unknown`, naming the possible ones.
#[test]
fn under_an_error_model_bottom_is_only_where_no_context_even_possibly_holds() {
    use crate::common::tscx;
    let mut possible_frames = 0;
    let mut unknown_coverage = 0;
    for (input, bound) in [
        ("tests/fixtures/overtaking-nominal.jsonl", "pos=0.3"),
        ("tests/fixtures/overtaking-noisy.jsonl", "pos=0.3"),
        ("tests/fixtures/overtaking-abort.jsonl", "pos=0.5"),
    ] {
        let (code, out, err) = tscx(&[
            "monitor",
            "examples/overtaking.tsc",
            "--input",
            input,
            "--error",
            bound,
            "--every-frame",
            "--format",
            "jsonl",
        ]);
        assert_eq!(code, 0, "{err}");
        let lines: Vec<serde_json::Value> = out
            .lines()
            .map(|l| serde_json::from_str(l).expect("JSON"))
            .collect();
        let mut state = "";
        let mut verdicts: Vec<String> = Vec::new();
        let check = |state: &str, verdicts: &[String], t: &serde_json::Value| {
            if state == "uncovered" {
                assert!(
                    verdicts.iter().all(|v| v == "false"),
                    "{input}: ⊥ at t = {t} with verdicts {verdicts:?}"
                );
            }
        };
        let mut t = serde_json::Value::Null;
        for l in &lines {
            match l["event"].as_str() {
                Some("frame") => {
                    check(state, &verdicts, &t);
                    t = l["t"].clone();
                    verdicts = (l["verdicts"].as_object().into_iter().flatten())
                        .map(|(_, v)| v["verdict"].as_str().unwrap_or("").to_string())
                        .collect();
                    possible_frames += usize::from(verdicts.iter().any(|v| v == "possible"));
                }
                Some("uncovered") => state = "uncovered",
                Some("covered") => state = "covered",
                Some("uncovered_unknown") => {
                    state = "unknown";
                    let named = l["unknown"].as_array().map_or(0, Vec::len);
                    assert!(named > 0, "{l}");
                    unknown_coverage += 1;
                }
                _ => {}
            }
        }
        check(state, &verdicts, &t);
    }
    assert!(
        possible_frames > 10 && unknown_coverage > 0,
        "{possible_frames} {unknown_coverage}"
    );
}

/// A context that stops certainly holding while it still possibly holds says so: a
/// `possible` event after its `leave`; and `--stats` counts the `possible` events.
#[test]
fn a_context_that_drops_from_certain_to_possible_is_reported_and_counted() {
    use crate::common::tscx;
    let (code, out, err) = tscx(&[
        "monitor",
        "examples/overtaking.tsc",
        "--input",
        "tests/fixtures/overtaking-noisy.jsonl",
        "--error",
        "pos=0.3",
        "--stats",
        "--format",
        "jsonl",
    ]);
    assert_eq!(code, 0, "{err}");
    let lines: Vec<serde_json::Value> = out
        .lines()
        .map(|l| serde_json::from_str(l).expect("JSON"))
        .collect();
    let mut dropped = 0;
    for (k, l) in lines.iter().enumerate() {
        if l["event"] == "leave" {
            let next = lines[k + 1..].iter().take_while(|n| n["t"] == l["t"]);
            dropped += next
                .filter(|n| n["event"] == "possible" && n["explanation"] == l["explanation"])
                .count();
        }
    }
    assert!(dropped > 0, "no leave was followed by its possible event");
    let reported = lines.iter().filter(|l| l["event"] == "possible").count();
    let stats = lines.iter().find(|l| l["event"] == "stats").expect("stats");
    assert_eq!(stats["events"]["possible"], reported, "{stats}");
}

/// A frame without the road object its contexts quantify names it in `unknown` events.
#[test]
fn a_missing_road_object_is_named_in_unknown_events() {
    use crate::common::{root, temp, tscx};
    let nominal = std::fs::read_to_string(root().join("tests/fixtures/overtaking-nominal.jsonl"))
        .expect("fixture");
    let mut text = String::new();
    for l in nominal.lines().take(3) {
        let mut v: serde_json::Value = serde_json::from_str(l).expect("a frame");
        if let Some(objects) = v["objects"].as_array_mut() {
            objects.retain(|o| o["class"] != "DoubleLane");
        }
        text.push_str(&format!("{v}\n"));
    }
    let path = temp("no-road.jsonl");
    std::fs::write(&path, text).expect("written");
    let (code, out, err) = tscx(&[
        "monitor",
        "examples/overtaking.tsc",
        "--input",
        &path.to_string_lossy(),
    ]);
    assert_eq!(code, 0, "{err}");
    let unknown: Vec<serde_json::Value> = (out.lines())
        .map(|l| serde_json::from_str(l).expect("JSON"))
        .filter(|e: &serde_json::Value| e["event"] == "unknown")
        .collect();
    assert_eq!(unknown.len(), 4, "{out}");
    for e in unknown {
        assert_eq!(
            e["missing"],
            serde_json::json!(["lane (no object of class DoubleLane in the frame)"]),
            "{e}"
        );
    }
}

//! The encoding means what the reference evaluator means: with every variable pinned to
//! a random frame's values, z3 finds a node satisfiable exactly when the reference
//! evaluator finds it true, for every node of the case study and its printed annex;
//! and a node's closure contains the node.

use crate::common::*;
use proptest::prelude::*;
use tscx_analysis::encode::{rational, Encoder, Slot, Universe, Vars};
use tscx_model::eval::{Evaluator as Reference, Truth};
use tscx_model::frame::{Frame, Object, Value};
use tscx_model::{Model, NodeId, Type};
use z3::ast::Bool;
use z3::{SatResult, Solver};

/// Values on a coarse grid, so that boundaries (25 m, equal speeds, a lane line) are hit.
fn grid() -> impl Strategy<Value = f64> {
    (-8i32..=8).prop_map(|k| f64::from(k) * 6.25)
}

/// Lateral positions: mostly a lane's centre, sometimes on a line or off the road.
fn small() -> impl Strategy<Value = f64> {
    prop_oneof![
        4 => Just(-1.75),
        4 => Just(1.75),
        1 => Just(0.0),
        1 => Just(-3.5),
        1 => Just(3.5),
        1 => Just(-5.0),
    ]
}

fn universe(m: &Model) -> Universe {
    let roles: Vec<_> = (0..m.roles.len()).map(tscx_model::RoleId).collect();
    let car = m.class("Car").expect("Car");
    Universe::new(m, &roles, &[(car, 1)])
}

/// A frame over the universe's objects: random numbers on the grid, random booleans.
fn frame_for(m: &Model, u: &Universe, nums: &[f64], lats: &[f64], bools: &[bool]) -> Frame {
    let (mut n, mut l, mut b) = (0, 0, 0);
    let take = |v: &[f64], i: &mut usize| {
        *i += 1;
        v[(*i - 1) % v.len()]
    };
    let objects = u
        .objects
        .iter()
        .map(|o| {
            let class = &m.classes[o.class.0];
            let attrs = class
                .attrs
                .iter()
                .map(|a| {
                    let v = match a.ty {
                        Type::Vec2 => Value::Vec2(take(nums, &mut n), take(lats, &mut l)),
                        Type::Bool => {
                            b += 1;
                            Value::Bool(bools[(b - 1) % bools.len()])
                        }
                        // Roads as they are: a right and a left lane of 3.5 m.
                        _ if a.name == "yR" => Value::Num(-3.5),
                        _ if a.name == "yM" => Value::Num(0.0),
                        _ if a.name == "yL" => Value::Num(3.5),
                        _ => Value::Num(take(nums, &mut n).abs() / 2.0),
                    };
                    (a.name.clone(), v)
                })
                .collect();
            Object {
                id: o.id.clone(),
                class: class.name.clone(),
                attrs,
            }
        })
        .collect();
    Frame {
        t: 0.0,
        ego: "ego".into(),
        objects,
    }
}

/// Pin every variable to the frame's value.
fn pin(m: &Model, u: &Universe, vars: &Vars, f: &Frame, solver: &Solver) {
    for (obj, attr, k, slot) in vars.iter() {
        let name = &m.classes[u.objects[obj].class.0].attrs[attr.0].name;
        let v = f.objects[obj].get(name).expect("value");
        match (slot, v) {
            (Slot::Real(r), Value::Num(x)) => solver.assert(r.eq(rational(x).expect("finite"))),
            (Slot::Real(r), Value::Vec2(x, y)) => {
                solver.assert(r.eq(rational(if k == 0 { x } else { y }).expect("finite")))
            }
            (Slot::Bool(b), Value::Bool(x)) => solver.assert(b.eq(Bool::from_bool(x))),
            other => panic!("unexpected slot {other:?}"),
        }
    }
}

fn agree(m: &Model, f: &Frame) -> Result<(), TestCaseError> {
    let u = universe(m);
    let vars = Vars::new(m, &u, "", None);
    let exact = Encoder::new(m);
    let closure = Encoder::closure(m);
    let reference = Reference::new(m);
    for n in 0..m.nodes.len() {
        let node = NodeId(n);
        let want = reference.situation(f, node).0;
        let solver = Solver::new();
        pin(m, &u, &vars, f, &solver);
        solver.push();
        solver.assert(exact.situation(node, &u, &vars).expect("encodes"));
        let got = solver.check();
        prop_assert_eq!(
            got == SatResult::Sat,
            want == Truth::True,
            "node {} in {}",
            n,
            f.to_json()
        );
        solver.pop(1);
        if want == Truth::True {
            solver.assert(closure.situation(node, &u, &vars).expect("encodes"));
            prop_assert_eq!(solver.check(), SatResult::Sat, "closure of node {}", n);
        }
    }
    Ok(())
}

fn inputs() -> impl Strategy<Value = (Vec<f64>, Vec<f64>, Vec<bool>)> {
    (
        proptest::collection::vec(grid(), 8),
        proptest::collection::vec(small(), 8),
        proptest::collection::vec(any::<bool>(), 8),
    )
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 32, ..ProptestConfig::default() })]

    #[test]
    fn encoding_agrees_with_the_reference_on_the_example((nums, lats, bools) in inputs()) {
        let (m, _) = load_file("examples/overtaking.tsc");
        let u = universe(&m);
        agree(&m, &frame_for(&m, &u, &nums, &lats, &bools))?;
    }

    #[test]
    fn encoding_agrees_with_the_reference_on_the_annex((nums, lats, bools) in inputs()) {
        let (m, _) = load_file("tests/fixtures/paper-as-printed.tsc");
        let u = universe(&m);
        agree(&m, &frame_for(&m, &u, &nums, &lats, &bools))?;
    }
}

#[test]
fn rationals_are_the_decimals_written() {
    for (x, q) in [
        (25.0, (25, 1)),
        (0.1, (1, 10)),
        (-3.5, (-7, 2)),
        (1e-7, (1, 10_000_000)),
    ] {
        assert_eq!(rational(x).expect("finite").as_rational(), Some(q), "{x}");
    }
    assert!(rational(f64::NAN).is_none());
    assert!(rational(f64::INFINITY).is_none());
}

//! Running queries: one z3 solver per query family, every query recorded as SMT-LIB 2
//! when asked, and models read back as frames.

use tscx_model::frame::{Frame, Object, Value};
use tscx_model::{Model, Type};
use z3::ast::Bool;
use z3::{SatResult, Solver};

use crate::encode::{Slot, Universe, Vars};

/// One query as SMT-LIB 2, for another solver to confirm.
#[derive(Clone, Debug)]
pub struct Query {
    /// A file name: `overlap-S1-C3`, `vacuous-S1`, …
    pub name: String,
    /// The query as SMT-LIB 2.
    pub smt2: String,
    /// What z3 answered: `sat`, `unsat` or `unknown`.
    pub answer: &'static str,
}

/// The queries of one analysis run.
#[derive(Default)]
pub struct Log {
    /// Keep every query's SMT-LIB 2 text (`--emit-smt2`).
    pub emit: bool,
    /// The queries kept.
    pub queries: Vec<Query>,
    /// How many queries were solved, emitted or not.
    pub count: usize,
    /// Queries the solver could not decide, with its reason.
    pub unknown: Vec<(String, String)>,
}

impl Log {
    /// Check the solver's assertions under `assumptions` (tracking literals).
    pub fn check(&mut self, name: &str, solver: &Solver, assumptions: &[Bool]) -> SatResult {
        let answer = if assumptions.is_empty() {
            solver.check()
        } else {
            solver.check_assumptions(assumptions)
        };
        self.count += 1;
        let word = match answer {
            SatResult::Sat => "sat",
            SatResult::Unsat => "unsat",
            SatResult::Unknown => "unknown",
        };
        if answer == SatResult::Unknown {
            let why = solver
                .get_reason_unknown()
                .unwrap_or_else(|| "no reason given".into());
            self.unknown.push((name.to_string(), why));
        }
        if self.emit {
            self.queries.push(Query {
                name: name.to_string(),
                smt2: smt2(name, solver, assumptions, word),
                answer: word,
            });
        }
        answer
    }
}

/// The solver's assertions as a standalone SMT-LIB 2 script: tracking literals become
/// assertions, so that the script is the query itself.
fn smt2(name: &str, solver: &Solver, assumptions: &[Bool], answer: &str) -> String {
    let body = solver.to_smt2();
    let mut out = format!("; tscx query {name}\n; z3 answered: {answer}\n(set-logic ALL)\n");
    let assume: String = assumptions
        .iter()
        .map(|a| format!("(assert {a})\n"))
        .collect();
    match body.rfind("(check-sat)") {
        Some(at) => {
            out.push_str(&body[..at]);
            out.push_str(&assume);
            out.push_str(&body[at..]);
        }
        None => {
            out.push_str(&body);
            out.push_str(&assume);
            out.push_str("(check-sat)\n");
        }
    }
    out
}

/// A rational model value as the nearest `f64`.
fn number(v: &z3::ast::Real) -> Option<f64> {
    if let Some((p, q)) = v.as_rational() {
        return Some(p as f64 / q as f64);
    }
    v.approx(20).parse().ok()
}

/// The frame a model describes: every object of the universe with every attribute.
pub fn frame(model: &Model, u: &Universe, vars: &Vars, m: &z3::Model, t: f64) -> Frame {
    let mut objects: Vec<Object> = u
        .objects
        .iter()
        .map(|o| Object {
            id: o.id.clone(),
            class: model.classes[o.class.0].name.clone(),
            attrs: Vec::new(),
        })
        .collect();
    let mut pending_x: Option<f64> = None;
    for (obj, attr, k, slot) in vars.iter() {
        let a = &model.classes[u.objects[obj].class.0].attrs[attr.0];
        let value = match slot {
            Slot::Real(r) => m.eval(r, true).as_ref().and_then(number),
            Slot::Int(i) => m.eval(i, true).and_then(|i| i.as_i64()).map(|i| i as f64),
            Slot::Bool(b) => {
                let v = m.eval(b, true).and_then(|b| b.as_bool()).unwrap_or(false);
                objects[obj].attrs.push((a.name.clone(), Value::Bool(v)));
                continue;
            }
        }
        .unwrap_or(0.0);
        match (a.ty, k) {
            (Type::Vec2, 0) => pending_x = Some(value),
            (Type::Vec2, _) => {
                let x = pending_x.take().unwrap_or(0.0);
                objects[obj]
                    .attrs
                    .push((a.name.clone(), Value::Vec2(x, value)));
            }
            _ => objects[obj].attrs.push((a.name.clone(), Value::Num(value))),
        }
    }
    Frame {
        t,
        ego: u.objects[0].id.clone(),
        objects,
    }
}

//! Design-time margins: how much measurement error an explanation model tolerates.
//!
//! The margin of two contexts is the smallest L∞ distance between a situation of one
//! and a situation of the other, over the measured quantities (every real-valued
//! attribute of a class with a position: positions, speeds) in SI units, with
//! everything else (roads, booleans) the same in both: a sensor that errs by less can
//! never make a frame of one read as a frame of the other. The margin of a context to
//! ⊥ is the smallest distance from one of its situations to a situation in which no
//! context holds. Each is found by bisection over ε with the solver, to a millimetre,
//! and comes with a witness pair of frames at the distance found. Roads are taken with
//! lanes at least [`MIN_LANE`] wide: a road a millimetre wide would make every lateral
//! margin vanish.

use std::collections::HashMap;

use tscx_model::eval::{Evaluator, Truth};
use tscx_model::frame::Frame;
use tscx_model::{ClassId, Model, NodeId, RoleId, Type};
use z3::ast::{Bool, Real};
use z3::{SatResult, Solver};

use crate::checks::union_roles;
use crate::encode::{rational, EncodeError, Encoder, Slot, Universe, Vars};
use crate::solve::frame;

/// The narrowest lane the margins assume, metres (narrow urban and roadworks lanes).
pub const MIN_LANE: f64 = 2.5;

/// The margin of a pair of contexts, or of a context to ⊥.
#[derive(Clone, Debug)]
pub struct Margin {
    /// The first context.
    pub a: String,
    /// The second, or `None` for "no context holds" (⊥).
    pub b: Option<String>,
    /// The smallest L∞ distance between their situations, SI units; `None` when none
    /// is within `limit` (or one of them never holds).
    pub distance: Option<f64>,
    /// A situation of `a` and one of `b` (or of ⊥) at that distance.
    pub witness: Option<(Frame, Frame)>,
}

/// How far apart two readings of one measured quantity may be per unit of ε: 1 for
/// the plain L∞ distance in SI units; an error model's bound of that quantity to
/// measure distance in multiples of it (0: exact). Arguments: the object's id in the
/// universe (`ego`, or a role's name), the attribute, the component (0, or 1 for y).
pub type Weight<'w> = &'w dyn Fn(&str, &str, usize) -> f64;

/// Every margin of the model: each pair of contexts, then each context to ⊥. Distances
/// beyond `limit` (in units of `weight`) are not searched.
pub fn margins(model: &Model, limit: f64, weight: Weight) -> Result<Vec<Margin>, EncodeError> {
    let enc = Encoder::new(model);
    let reference = Evaluator::new(model);
    let ctxs: Vec<(String, NodeId)> = model
        .situations
        .iter()
        .filter(|s| {
            model
                .explanations
                .iter()
                .any(|e| model.situations[e.context.0].node == s.node)
        })
        .map(|s| (s.name.clone(), s.node))
        .collect();
    let all: Vec<NodeId> = ctxs.iter().map(|c| c.1).collect();
    let mut out = Vec::new();
    let mut universes: HashMap<Vec<RoleId>, Pair> = HashMap::new();
    let mut pair = |nodes: &[NodeId]| -> Result<Pair, EncodeError> {
        let roles = union_roles(model, nodes);
        if let Some(p) = universes.get(&roles) {
            return Ok(p.clone());
        }
        let p = Pair::new(model, &enc, &roles, weight)?;
        universes.insert(roles, p.clone());
        Ok(p)
    };
    for i in 0..ctxs.len() {
        for j in i + 1..ctxs.len() {
            let p = pair(&[ctxs[i].1, ctxs[j].1])?;
            let one = enc.situation(ctxs[i].1, &p.universe, &p.a)?;
            let two = enc.situation(ctxs[j].1, &p.universe, &p.b)?;
            let (distance, witness) = p.search(model, &[one, two], limit);
            let witness = witness.filter(|(x, y)| {
                reference.situation(x, ctxs[i].1).0 == Truth::True
                    && reference.situation(y, ctxs[j].1).0 == Truth::True
            });
            out.push(Margin {
                a: ctxs[i].0.clone(),
                b: Some(ctxs[j].0.clone()),
                distance,
                witness,
            });
        }
    }
    // To ⊥: a situation of the context, and one near it where none holds.
    for (name, node) in &ctxs {
        let p = pair(&all)?;
        let one = enc.situation(*node, &p.universe, &p.a)?;
        let mut none = Vec::new();
        for n in &all {
            none.push(enc.situation(*n, &p.universe, &p.b)?.not());
        }
        let (distance, witness) = p.search(model, &[one, Bool::and(&none)], limit);
        out.push(Margin {
            a: name.clone(),
            b: None,
            distance,
            witness,
        });
    }
    Ok(out)
}

/// Two frames over one universe, with the invariants of both and ε bounding how far
/// their measured quantities are apart.
#[derive(Clone)]
struct Pair {
    universe: Universe,
    a: Vars,
    b: Vars,
    base: Vec<Bool>,
    eps: Real,
}

impl Pair {
    fn new(
        model: &Model,
        enc: &Encoder,
        roles: &[RoleId],
        weight: Weight,
    ) -> Result<Pair, EncodeError> {
        let universe = Universe::new(model, roles, &[]);
        let a = Vars::new(model, &universe, "a.", None);
        let b = Vars::new(model, &universe, "b.", None);
        let eps = Real::new_const("epsilon");
        let mut base = Vec::new();
        for v in [&a, &b] {
            base.extend(enc.invariants(&universe, v)?.into_iter().map(|(f, _, _)| f));
        }
        let measured = |c: ClassId| model.position_anchor(c).is_some();
        // Real lanes: each at least MIN_LANE wide.
        let min_lane =
            rational(MIN_LANE).unwrap_or_else(|| Real::from_int(&z3::ast::Int::from_i64(2)));
        for (oi, o) in universe.objects.iter().enumerate() {
            for lane in &model.classes[o.class.0].lanes {
                for v in [&a, &b] {
                    let field = |attr| tscx_model::formula::Field {
                        attr,
                        comp: tscx_model::formula::Comp::Whole,
                    };
                    if let (Some(Slot::Real(lo)), Some(Slot::Real(hi))) =
                        (v.slot(oi, &field(lane.lo)), v.slot(oi, &field(lane.hi)))
                    {
                        base.push(Real::sub(&[hi.clone(), lo.clone()]).ge(&min_lane));
                    }
                }
            }
        }
        for ((oa, attr, k, sa), (_, _, _, sb)) in a.iter().zip(b.iter()) {
            let class = universe.objects[oa].class;
            let ty = model.classes[class.0].attrs[attr.0].ty;
            let name = &model.classes[class.0].attrs[attr.0].name;
            let w = weight(&universe.objects[oa].id, name, k);
            match (sa, sb) {
                (Slot::Real(x), Slot::Real(y))
                    if measured(class) && matches!(ty, Type::Real | Type::Vec2) && w > 0.0 =>
                {
                    let d = Real::sub(&[x.clone(), y.clone()]);
                    let bound = match rational(w) {
                        Some(r) if w != 1.0 => Real::mul(&[eps.clone(), r]),
                        _ => eps.clone(),
                    };
                    base.push(d.le(&bound));
                    base.push(d.unary_minus().le(&bound));
                }
                (Slot::Real(x), Slot::Real(y)) => base.push(x.eq(y)),
                (Slot::Int(x), Slot::Int(y)) => base.push(x.eq(y)),
                (Slot::Bool(x), Slot::Bool(y)) => base.push(x.eq(y)),
                _ => {}
            }
        }
        Ok(Pair {
            universe,
            a,
            b,
            base,
            eps,
        })
    }

    /// The smallest ε (to 1 mm, at most `limit`) for which the two sides hold together,
    /// with the witness frames at it.
    fn search(
        &self,
        model: &Model,
        sides: &[Bool],
        limit: f64,
    ) -> (Option<f64>, Option<(Frame, Frame)>) {
        let solver = Solver::new_for_logic("QF_LRA").unwrap_or_default();
        for f in self.base.iter().chain(sides) {
            solver.assert(f);
        }
        let at = |e: f64| -> Option<(Frame, Frame)> {
            solver.push();
            if let Some(r) = rational(e) {
                solver.assert(self.eps.le(&r));
            }
            let found = (solver.check() == SatResult::Sat)
                .then(|| solver.get_model())
                .flatten()
                .map(|m| {
                    (
                        frame(model, &self.universe, &self.a, &m, 0.0),
                        frame(model, &self.universe, &self.b, &m, 0.0),
                    )
                });
            solver.pop(1);
            found
        };
        let Some(mut best) = at(limit) else {
            return (None, None);
        };
        let (mut lo, mut hi) = (0.0, limit);
        if let Some(w) = at(0.0) {
            return (Some(0.0), Some(w));
        }
        while hi - lo > 1e-3 {
            let mid = ((lo + hi) / 2.0 * 1e4).round() / 1e4;
            match at(mid) {
                Some(w) => {
                    hi = mid;
                    best = w;
                }
                None => lo = mid,
            }
        }
        // The distance to the millimetre above; exact when a bound is attained there.
        let down = (hi * 1e3).floor() / 1e3;
        if down > lo {
            if let Some(w) = at(down) {
                return (Some(down), Some(w));
            }
        }
        (Some((hi * 1e3).ceil() / 1e3), Some(best))
    }
}

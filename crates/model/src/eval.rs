//! The reference evaluator: the semantics of docs/semantics.md read as directly as possible.
//!
//! It walks formula trees, looks attributes up by name, enumerates every role binding and
//! every split of a sequence. It is slow on purpose; the compiled monitors are tested
//! against it. Verdicts are three-valued (Kleene): a missing signal makes a clause
//! `Unknown`, not false.

use crate::formula::{CmpOp, Comp, Field, Formula, Region, Term, Var};
use crate::frame::{Frame, Value};
use crate::{Chart, ClassId, Model, NodeId, RoleId, EGO};

/// Kleene's three values, ordered False < Unknown < True: ∧ is the minimum, ∨ the maximum.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
#[repr(u8)]
pub enum Truth {
    /// Known not to hold.
    False,
    /// Cannot be decided: a signal is missing.
    Unknown,
    /// Known to hold.
    True,
}

impl Truth {
    /// True or false.
    #[inline]
    pub fn from_bool(b: bool) -> Truth {
        if b {
            Truth::True
        } else {
            Truth::False
        }
    }

    /// Kleene's ∧: the minimum.
    #[inline]
    pub fn and(self, o: Truth) -> Truth {
        self.min(o)
    }

    /// Kleene's ∨: the maximum.
    #[inline]
    pub fn or(self, o: Truth) -> Truth {
        self.max(o)
    }

    /// Kleene's ¬: true and false swap, unknown stays.
    #[allow(clippy::should_implement_trait)]
    #[inline]
    pub fn not(self) -> Truth {
        match self {
            Truth::True => Truth::False,
            Truth::False => Truth::True,
            Truth::Unknown => Truth::Unknown,
        }
    }
}

/// Which frame object each role is bound to (indexed by role; `None` when unbound).
pub type Binding = Vec<Option<usize>>;

/// The reference semantics, evaluated by walking the model's formulas.
pub struct Evaluator<'m> {
    /// The model evaluated.
    pub model: &'m Model,
    params: Vec<f64>,
}

impl<'m> Evaluator<'m> {
    /// An evaluator of `model`.
    pub fn new(model: &'m Model) -> Evaluator<'m> {
        Evaluator {
            model,
            params: model.param_values(),
        }
    }

    fn attr_name(&self, class: ClassId, f: &Field) -> &str {
        &self.model.classes[class.0].attrs[f.attr.0].name
    }

    /// A number from an object, or `None` when missing, NaN, or of another type.
    fn field_value(&self, frame: &Frame, obj: usize, class: ClassId, f: &Field) -> Option<f64> {
        let v = frame.objects.get(obj)?.get(self.attr_name(class, f))?;
        let n = match (v, f.comp) {
            (Value::Num(n), Comp::Whole) => n,
            (Value::Vec2(x, _), Comp::X) => x,
            (Value::Vec2(_, y), Comp::Y) => y,
            _ => return None,
        };
        n.is_finite().then_some(n)
    }

    fn bool_value(&self, frame: &Frame, obj: usize, class: ClassId, f: &Field) -> Option<bool> {
        match frame.objects.get(obj)?.get(self.attr_name(class, f))? {
            Value::Bool(b) => Some(b),
            // 0/1 signals are accepted for booleans, as in the paper's `= 1`.
            Value::Num(n) if n == 0.0 || n == 1.0 => Some(n == 1.0),
            _ => None,
        }
    }

    /// Where a variable lives: the object and its class.
    fn locate(&self, v: &Var, b: &Binding, this: Option<usize>) -> Option<(usize, ClassId, Field)> {
        match v {
            Var::Role(r, f) => Some(((*b.get(r.0)?)?, self.model.roles[r.0].class, *f)),
            Var::This(c, f) | Var::Bound(c, f) => Some((this?, *c, *f)),
        }
    }

    fn var(&self, frame: &Frame, b: &Binding, this: Option<usize>, v: &Var) -> Option<f64> {
        let (o, c, f) = self.locate(v, b, this)?;
        self.field_value(frame, o, c, &f)
    }

    /// A term's value under a binding (`this` for class-level terms); `None` when a signal is missing.
    pub fn term(&self, frame: &Frame, b: &Binding, this: Option<usize>, t: &Term) -> Option<f64> {
        Some(match t {
            Term::Num(n) => *n,
            Term::Param(p) => self.params[p.0],
            Term::Var(v) => self.var(frame, b, this, v)?,
            Term::Neg(a) => -self.term(frame, b, this, a)?,
            Term::Add(x, y) => self.term(frame, b, this, x)? + self.term(frame, b, this, y)?,
            Term::Sub(x, y) => self.term(frame, b, this, x)? - self.term(frame, b, this, y)?,
            Term::Mul(x, y) => self.term(frame, b, this, x)? * self.term(frame, b, this, y)?,
            Term::Div(x, y) => self.term(frame, b, this, x)? / self.term(frame, b, this, y)?,
        })
    }

    /// A formula's truth under a binding.
    pub fn formula(&self, frame: &Frame, b: &Binding, f: &Formula) -> Truth {
        self.formula_at(frame, b, None, f)
    }

    fn formula_at(&self, frame: &Frame, b: &Binding, this: Option<usize>, f: &Formula) -> Truth {
        match f {
            Formula::Const(c) => Truth::from_bool(*c),
            Formula::Bool(v) => match self.locate(v, b, this) {
                Some((o, c, fl)) => self
                    .bool_value(frame, o, c, &fl)
                    .map_or(Truth::Unknown, Truth::from_bool),
                None => Truth::Unknown,
            },
            Formula::Cmp(x, op, y) => {
                match (self.term(frame, b, this, x), self.term(frame, b, this, y)) {
                    (Some(l), Some(r)) => Truth::from_bool(compare(l, *op, r)),
                    _ => Truth::Unknown,
                }
            }
            Formula::Count(region, op, n) => self.count(frame, b, region, *op, *n),
            Formula::Not(g) => self.formula_at(frame, b, this, g).not(),
            Formula::And(gs) => gs.iter().fold(Truth::True, |acc, g| {
                acc.and(self.formula_at(frame, b, this, g))
            }),
            Formula::Or(gs) => gs.iter().fold(Truth::False, |acc, g| {
                acc.or(self.formula_at(frame, b, this, g))
            }),
            Formula::Implies(x, y) => self
                .formula_at(frame, b, this, x)
                .not()
                .or(self.formula_at(frame, b, this, y)),
        }
    }

    /// `#{c : class | c ≠ centre ∧ c in band ∧ |c.x − centre.x| ≤ range} op n`.
    fn count(&self, frame: &Frame, b: &Binding, r: &Region, op: CmpOp, n: u32) -> Truth {
        let (Some(road), Some(centre)) = (
            b.get(r.road.0).copied().flatten(),
            b.get(r.centre.0).copied().flatten(),
        ) else {
            return Truth::Unknown;
        };
        let road_class = self.model.roles[r.road.0].class;
        let lo = self.field_value(frame, road, road_class, &r.lo);
        let hi = self.field_value(frame, road, road_class, &r.hi);
        let centre_class = self.model.roles[r.centre.0].class;
        let centre_anchor = self.model.position_anchor(centre_class);
        let cx = centre_anchor.and_then(|a| {
            self.field_value(
                frame,
                centre,
                centre_class,
                &Field {
                    attr: a,
                    comp: Comp::X,
                },
            )
        });
        let range = r.within.as_ref().map(|t| self.term(frame, b, None, t));
        let class_name = &self.model.classes[r.class.0].name;
        let (mut sure, mut maybe) = (0u32, 0u32);
        for (i, o) in frame.objects.iter().enumerate() {
            if i == centre || &o.class != class_name {
                continue;
            }
            let y = self.field_value(
                frame,
                i,
                r.class,
                &Field {
                    attr: r.anchor,
                    comp: Comp::Y,
                },
            );
            let lat = match (lo, hi, y) {
                (Some(lo), Some(hi), Some(y)) => Truth::from_bool(lo < y && y < hi),
                _ => Truth::Unknown,
            };
            let lon = match range {
                None => Truth::True,
                Some(range) => {
                    let x = self.field_value(
                        frame,
                        i,
                        r.class,
                        &Field {
                            attr: r.anchor,
                            comp: Comp::X,
                        },
                    );
                    match (x, cx, range) {
                        (Some(x), Some(cx), Some(rg)) => Truth::from_bool((x - cx).abs() <= rg),
                        _ => Truth::Unknown,
                    }
                }
            };
            match lat.and(lon) {
                Truth::True => sure += 1,
                Truth::Unknown => maybe += 1,
                Truth::False => {}
            }
        }
        let lo_v = compare(f64::from(sure), op, f64::from(n));
        if maybe == 0 {
            return Truth::from_bool(lo_v);
        }
        // The true count lies in sure..=sure+maybe; known only if every value agrees.
        let all_same =
            (sure..=sure + maybe).all(|k| compare(f64::from(k), op, f64::from(n)) == lo_v);
        if all_same {
            Truth::from_bool(lo_v)
        } else {
            Truth::Unknown
        }
    }

    /// A node's truth under a binding: the conjunction of its elements' clauses.
    pub fn node(&self, frame: &Frame, b: &Binding, node: NodeId) -> Truth {
        self.model.nodes[node.0]
            .elements
            .iter()
            .fold(Truth::True, |acc, e| {
                acc.and(self.formula(frame, b, &e.clause))
            })
    }

    /// Every binding of `roles` to distinct objects of their classes, ego to the frame's ego.
    pub fn bindings(&self, frame: &Frame, roles: &[RoleId]) -> Vec<Binding> {
        let mut out = Vec::new();
        let mut cur: Binding = vec![None; self.model.roles.len()];
        let ego = frame.object(&frame.ego).filter(|&i| {
            frame.objects[i].class == self.model.classes[self.model.roles[EGO.0].class.0].name
        });
        let Some(ego) = ego else { return out };
        cur[EGO.0] = Some(ego);
        let others: Vec<RoleId> = roles.iter().copied().filter(|r| *r != EGO).collect();
        self.extend(frame, &others, &mut cur, &mut out);
        out
    }

    fn extend(&self, frame: &Frame, roles: &[RoleId], cur: &mut Binding, out: &mut Vec<Binding>) {
        let Some((r, rest)) = roles.split_first() else {
            out.push(cur.clone());
            return;
        };
        let class = &self.model.classes[self.model.roles[r.0].class.0].name;
        for (i, o) in frame.objects.iter().enumerate() {
            if &o.class == class && !cur.contains(&Some(i)) {
                cur[r.0] = Some(i);
                self.extend(frame, rest, cur, out);
                cur[r.0] = None;
            }
        }
    }

    /// M_S(σ) with existential roles: true if some binding satisfies the node, false if
    /// every binding falsifies it (or none exists), unknown otherwise. Also returns the
    /// bindings that satisfy it.
    pub fn situation(&self, frame: &Frame, node: NodeId) -> (Truth, Vec<Binding>) {
        let ego_class = &self.model.classes[self.model.roles[EGO.0].class.0].name;
        if !frame
            .objects
            .iter()
            .any(|o| o.id == frame.ego && &o.class == ego_class)
        {
            // Without the ego vehicle no context can be decided.
            return (Truth::Unknown, Vec::new());
        }
        let roles = self.model.nodes[node.0].roles();
        // A road is always there in the world: a frame without an object of a road
        // role's class lacks a signal, as a frame without ego does.
        let road_missing = roles.iter().any(|r| {
            let class = &self.model.classes[self.model.roles[r.0].class.0];
            !class.lanes.is_empty() && !frame.objects.iter().any(|o| o.class == class.name)
        });
        if road_missing {
            return (Truth::Unknown, Vec::new());
        }
        let mut verdict = Truth::False;
        let mut sat = Vec::new();
        for b in self.bindings(frame, &roles) {
            let t = self.node(frame, &b, node);
            if t == Truth::True {
                sat.push(b);
            }
            verdict = verdict.or(t);
        }
        (verdict, sat)
    }

    /// Whether the whole of `frames` (a non-empty block b..e) matches the chart under a
    /// binding, by enumerating every split of every sequence.
    pub fn chart(&self, frames: &[Frame], b: &Binding, chart: &Chart) -> Truth {
        if frames.is_empty() {
            return Truth::False;
        }
        match chart {
            Chart::Node(n) => {
                let min = self.model.nodes[n.0].min_duration;
                let span = frames[frames.len() - 1].t - frames[0].t;
                if span + 1e-9 < min {
                    return Truth::False;
                }
                frames
                    .iter()
                    .fold(Truth::True, |acc, f| acc.and(self.node(f, b, *n)))
            }
            Chart::Seq(parts) => self.seq(frames, b, parts),
            Chart::Alt(parts) => parts
                .iter()
                .fold(Truth::False, |acc, c| acc.or(self.chart(frames, b, c))),
            Chart::Par(parts) => parts
                .iter()
                .fold(Truth::True, |acc, c| acc.and(self.chart(frames, b, c))),
            Chart::Not(c) => self.chart(frames, b, c).not(),
        }
    }

    fn seq(&self, frames: &[Frame], b: &Binding, parts: &[Chart]) -> Truth {
        match parts {
            [] => Truth::False,
            [only] => self.chart(frames, b, only),
            [first, rest @ ..] => {
                let mut acc = Truth::False;
                // Leave at least one frame for each remaining part.
                for k in 1..=frames.len().saturating_sub(rest.len()) {
                    let head = self.chart(&frames[..k], b, first);
                    if head == Truth::False {
                        continue;
                    }
                    acc = acc.or(head.and(self.seq(&frames[k..], b, rest)));
                    if acc == Truth::True {
                        break;
                    }
                }
                acc
            }
        }
    }

    /// M_S(σ) as the monitor reports it: unknown in a frame that breaks a class invariant
    /// (such a frame is no situation the spec speaks of), else [`Self::situation`].
    pub fn verdict(&self, frame: &Frame, node: NodeId) -> Truth {
        if !self.invariant_violations(frame).is_empty() {
            return Truth::Unknown;
        }
        self.situation(frame, node).0
    }

    /// Whether some context holds (docs/semantics.md, ⊥): true when one explanation's context is
    /// true, false (⊥, uncovered) when every one is false, unknown otherwise.
    pub fn covered(&self, frame: &Frame) -> Truth {
        (self.model.explanations.iter()).fold(Truth::False, |acc, e| {
            acc.or(self.verdict(frame, self.model.situations[e.context.0].node))
        })
    }

    /// The class invariants a frame violates: (object id, invariant index).
    pub fn invariant_violations(&self, frame: &Frame) -> Vec<(String, usize)> {
        let mut out = Vec::new();
        let b: Binding = vec![None; self.model.roles.len()];
        for (i, o) in frame.objects.iter().enumerate() {
            let Some(c) = self.model.class(&o.class) else {
                continue;
            };
            for (k, (inv, _)) in self.model.classes[c.0].invariants.iter().enumerate() {
                if self.formula_at(frame, &b, Some(i), inv) == Truth::False {
                    out.push((o.id.clone(), k));
                }
            }
        }
        out
    }
}

/// `l op r` on numbers.
#[inline]
pub fn compare(l: f64, op: CmpOp, r: f64) -> bool {
    match op {
        CmpOp::Lt => l < r,
        CmpOp::Le => l <= r,
        CmpOp::Eq => l == r,
        CmpOp::Ne => l != r,
        CmpOp::Ge => l >= r,
        CmpOp::Gt => l > r,
    }
}

//! Node formulas as z3 terms over a finite universe of objects.
//!
//! A query speaks of a small, explicit set of objects (the universe): ego, one object per
//! role the query mentions, and optionally extra objects for what a negated nowhere-box
//! needs. Roles are existential over that universe exactly as the monitor binds them
//! (distinct objects of the role's class, ego fixed), and a nowhere-box counts every
//! object of its class in the universe except its centre, so a witness read off a model
//! means the same to the monitor as to the solver.

use tscx_model::formula::{CmpOp, Comp, Field, Formula, LinExpr, Region, Term, Var};
use tscx_model::{AttrId, ClassId, Model, NodeId, RoleId, Span, Type, EGO};
use z3::ast::{Bool, Int, Real};

/// One object of a query's universe.
#[derive(Clone, Debug)]
pub struct Object {
    /// The id it has in a witness frame: the role's name, or `Car_1` for an extra object.
    pub id: String,
    /// The object's class.
    pub class: ClassId,
}

/// The objects a query speaks of; object 0 is ego.
#[derive(Clone, Debug)]
pub struct Universe {
    /// Every object of the query; index 0 is ego.
    pub objects: Vec<Object>,
    /// The object each role of the model is bound to in the identity binding.
    pub role_object: Vec<Option<usize>>,
}

/// Role → universe object (`None`: the role is not bound).
pub type Binding = Vec<Option<usize>>;

impl Universe {
    /// Ego, one object per role in `roles`, and `extra` more objects of each listed class.
    pub fn new(model: &Model, roles: &[RoleId], extra: &[(ClassId, usize)]) -> Universe {
        let mut objects = vec![Object {
            id: model.roles[EGO.0].name.clone(),
            class: model.roles[EGO.0].class,
        }];
        let mut role_object = vec![None; model.roles.len()];
        role_object[EGO.0] = Some(0);
        let mut roles: Vec<RoleId> = roles.iter().copied().filter(|r| *r != EGO).collect();
        roles.sort();
        roles.dedup();
        for r in roles {
            role_object[r.0] = Some(objects.len());
            objects.push(Object {
                id: model.roles[r.0].name.clone(),
                class: model.roles[r.0].class,
            });
        }
        for &(class, n) in extra {
            for k in 1..=n {
                let name = &model.classes[class.0].name;
                let mut id = format!("{name}_{k}");
                while objects.iter().any(|o| o.id == id) {
                    id.push('_');
                }
                objects.push(Object { id, class });
            }
        }
        Universe {
            objects,
            role_object,
        }
    }

    /// Every binding of `roles` to distinct objects of their classes, ego to object 0,
    /// in the order the reference evaluator enumerates them.
    pub fn bindings(&self, model: &Model, roles: &[RoleId]) -> Vec<Binding> {
        let mut out = Vec::new();
        let mut cur: Binding = vec![None; model.roles.len()];
        cur[EGO.0] = Some(0);
        let others: Vec<RoleId> = roles.iter().copied().filter(|r| *r != EGO).collect();
        self.extend(model, &others, &mut cur, &mut out);
        out
    }

    fn extend(&self, model: &Model, roles: &[RoleId], cur: &mut Binding, out: &mut Vec<Binding>) {
        let Some((r, rest)) = roles.split_first() else {
            out.push(cur.clone());
            return;
        };
        let class = model.roles[r.0].class;
        for (i, o) in self.objects.iter().enumerate() {
            if o.class == class && !cur.contains(&Some(i)) {
                cur[r.0] = Some(i);
                self.extend(model, rest, cur, out);
                cur[r.0] = None;
            }
        }
    }
}

/// A solver variable of one attribute component.
#[derive(Clone, Debug)]
pub enum Slot {
    /// A real-valued attribute (or component).
    Real(Real),
    /// An integer attribute.
    Int(Int),
    /// A boolean attribute.
    Bool(Bool),
}

/// The variables of one frame: object → attribute → component (one, or x and y).
#[derive(Clone, Debug)]
pub struct Vars {
    slots: Vec<Vec<Vec<Slot>>>,
    /// The class of each object.
    classes: Vec<ClassId>,
}

impl Vars {
    /// Fresh variables named `{prefix}{object}.{attribute}`. With `reals_of`, the real
    /// valued components are that frame's (continuity: positions and speeds are shared
    /// where two nodes meet) and only booleans and integers are new.
    pub fn new(model: &Model, u: &Universe, prefix: &str, reals_of: Option<&Vars>) -> Vars {
        let mut slots = Vec::with_capacity(u.objects.len());
        for (oi, o) in u.objects.iter().enumerate() {
            let class = &model.classes[o.class.0];
            let mut per_attr = Vec::with_capacity(class.attrs.len());
            for (ai, a) in class.attrs.iter().enumerate() {
                let name = format!("{prefix}{}.{}", o.id, a.name);
                let shared = |k: usize| reals_of.map(|v| v.slots[oi][ai][k].clone());
                let comps = match a.ty {
                    Type::Real => {
                        vec![shared(0).unwrap_or_else(|| Slot::Real(Real::new_const(name)))]
                    }
                    Type::Vec2 => vec![
                        shared(0)
                            .unwrap_or_else(|| Slot::Real(Real::new_const(format!("{name}.x")))),
                        shared(1)
                            .unwrap_or_else(|| Slot::Real(Real::new_const(format!("{name}.y")))),
                    ],
                    Type::Int => vec![Slot::Int(Int::new_const(name))],
                    Type::Bool => vec![Slot::Bool(Bool::new_const(name))],
                };
                per_attr.push(comps);
            }
            slots.push(per_attr);
        }
        Vars {
            slots,
            classes: u.objects.iter().map(|o| o.class).collect(),
        }
    }

    /// The solver variable of object `obj`'s field, if the universe gives it one.
    pub fn slot(&self, obj: usize, f: &Field) -> Option<&Slot> {
        let comps = self.slots.get(obj)?.get(f.attr.0)?;
        comps.get(if f.comp == Comp::Y { 1 } else { 0 })
    }

    /// Every (object, attribute, component index, slot), for reading a model.
    pub fn iter(&self) -> impl Iterator<Item = (usize, AttrId, usize, &Slot)> {
        self.slots.iter().enumerate().flat_map(|(o, attrs)| {
            attrs.iter().enumerate().flat_map(move |(a, comps)| {
                comps
                    .iter()
                    .enumerate()
                    .map(move |(k, s)| (o, AttrId(a), k, s))
            })
        })
    }
}

/// An exact rational from the shortest decimal that reads back as `x`: `0.1` is 1/10,
/// as the user wrote it, not the binary fraction nearest to it.
pub fn rational(x: f64) -> Option<Real> {
    if !x.is_finite() {
        return None;
    }
    let s = format!("{x}");
    let (neg, digits) = match s.strip_prefix('-') {
        Some(rest) => (true, rest),
        None => (false, s.as_str()),
    };
    let (int, frac) = digits.split_once('.').unwrap_or((digits, ""));
    let mut num: String = format!("{int}{frac}").trim_start_matches('0').to_string();
    if num.is_empty() {
        num.push('0');
    }
    if neg {
        num.insert(0, '-');
    }
    let den = format!("1{}", "0".repeat(frac.len()));
    Real::from_rational_str(&num, &den)
}

fn real_int(n: i64) -> Real {
    Real::from_int(&Int::from_i64(n))
}

/// Encodes formulas of one model over one universe.
pub struct Encoder<'m> {
    /// The model whose formulas are encoded.
    pub model: &'m Model,
    params: Vec<f64>,
    /// Encode the topological closure instead of the formula: strict comparisons become
    /// non-strict after negations are pushed inwards (the continuity check).
    pub relax: bool,
}

/// A formula the encoder cannot express (a parameter without a finite value).
#[derive(Debug, Clone, PartialEq)]
pub struct EncodeError(pub String);

impl<'m> Encoder<'m> {
    /// An encoder of the model's formulas as they are (not their closure).
    pub fn new(model: &'m Model) -> Encoder<'m> {
        Encoder {
            model,
            params: model.param_values(),
            relax: false,
        }
    }

    /// The encoder of closures, for the continuity check.
    pub fn closure(model: &'m Model) -> Encoder<'m> {
        Encoder {
            relax: true,
            ..Encoder::new(model)
        }
    }

    fn var(&self, vars: &Vars, b: &Binding, this: Option<usize>, v: &Var) -> Option<Real> {
        let (obj, f) = match v {
            Var::Role(r, f) => ((*b.get(r.0)?)?, f),
            Var::This(_, f) | Var::Bound(_, f) => (this?, f),
        };
        Some(match vars.slot(obj, f)? {
            Slot::Real(r) => r.clone(),
            Slot::Int(i) => Real::from_int(i),
            Slot::Bool(x) => x.ite(&real_int(1), &real_int(0)),
        })
    }

    fn lin(
        &self,
        e: &LinExpr,
        vars: &Vars,
        b: &Binding,
        this: Option<usize>,
    ) -> Result<Real, EncodeError> {
        let mut parts = Vec::with_capacity(e.terms.len() + 1);
        for (c, v) in &e.terms {
            let x = self
                .var(vars, b, this, v)
                .ok_or_else(|| EncodeError(format!("`{}` is not bound", self.model.var_name(v))))?;
            let k = rational(*c).ok_or_else(|| EncodeError(format!("coefficient {c}")))?;
            parts.push(if *c == 1.0 { x } else { Real::mul(&[k, x]) });
        }
        if e.constant != 0.0 || parts.is_empty() {
            parts.push(
                rational(e.constant)
                    .ok_or_else(|| EncodeError(format!("constant {}", e.constant)))?,
            );
        }
        Ok(if parts.len() == 1 {
            parts.pop().unwrap_or_else(|| real_int(0))
        } else {
            Real::add(&parts)
        })
    }

    fn term(
        &self,
        t: &Term,
        vars: &Vars,
        b: &Binding,
        this: Option<usize>,
    ) -> Result<Real, EncodeError> {
        self.lin(&t.linearize(&self.params), vars, b, this)
    }

    fn compare(&self, l: &Real, op: CmpOp, r: &Real) -> Bool {
        let op = if self.relax { closed(op) } else { Some(op) };
        match op {
            None => Bool::from_bool(true),
            Some(CmpOp::Lt) => l.lt(r),
            Some(CmpOp::Le) => l.le(r),
            Some(CmpOp::Gt) => l.gt(r),
            Some(CmpOp::Ge) => l.ge(r),
            Some(CmpOp::Eq) => l.eq(r),
            Some(CmpOp::Ne) => l.eq(r).not(),
        }
    }

    /// `f` when `pos`, `¬f` otherwise, with negations pushed down to the comparisons.
    pub fn formula(
        &self,
        f: &Formula,
        vars: &Vars,
        b: &Binding,
        this: Option<usize>,
        pos: bool,
    ) -> Result<Bool, EncodeError> {
        Ok(match f {
            Formula::Const(c) => Bool::from_bool(*c == pos),
            Formula::Bool(v) => {
                let (obj, fl) = match v {
                    Var::Role(r, fl) => (b.get(r.0).copied().flatten(), fl),
                    Var::This(_, fl) | Var::Bound(_, fl) => (this, fl),
                };
                let slot = obj.and_then(|o| vars.slot(o, fl));
                let x = match slot {
                    Some(Slot::Bool(x)) => x.clone(),
                    Some(Slot::Int(i)) => i.eq(Int::from_i64(1)),
                    Some(Slot::Real(r)) => r.eq(real_int(1)),
                    None => {
                        return Err(EncodeError(format!(
                            "`{}` is not bound",
                            self.model.var_name(v)
                        )))
                    }
                };
                if pos {
                    x
                } else {
                    x.not()
                }
            }
            Formula::Cmp(a, op, c) => {
                let l = self.term(
                    &Term::Sub(Box::new(a.clone()), Box::new(c.clone())),
                    vars,
                    b,
                    this,
                )?;
                let op = if pos { *op } else { negate(*op) };
                self.compare(&l, op, &real_int(0))
            }
            Formula::Count(r, op, n) => {
                let op = if pos { *op } else { negate(*op) };
                self.count(r, op, *n, vars, b)?
            }
            Formula::Not(g) => self.formula(g, vars, b, this, !pos)?,
            Formula::And(gs) | Formula::Or(gs) => {
                let parts = gs
                    .iter()
                    .map(|g| self.formula(g, vars, b, this, pos))
                    .collect::<Result<Vec<_>, _>>()?;
                if matches!(f, Formula::And(_)) == pos {
                    Bool::and(&parts)
                } else {
                    Bool::or(&parts)
                }
            }
            Formula::Implies(x, y) => {
                // x → y is ¬x ∨ y.
                let nx = self.formula(x, vars, b, this, !pos)?;
                let y = self.formula(y, vars, b, this, pos)?;
                if pos {
                    Bool::or(&[nx, y])
                } else {
                    Bool::and(&[nx, y])
                }
            }
        })
    }

    /// `#{c : class | c ≠ centre, lo < c.y < hi, |c.x − centre.x| ≤ range} op n`.
    /// Under relaxation a count that may only grow to stay true counts the region's
    /// closure, one that may only shrink counts its interior.
    fn count(
        &self,
        r: &Region,
        op: CmpOp,
        n: u32,
        vars: &Vars,
        b: &Binding,
    ) -> Result<Bool, EncodeError> {
        let n = i64::from(n);
        match op {
            CmpOp::Eq => {
                return Ok(Bool::and(&[
                    self.count(r, CmpOp::Le, n as u32, vars, b)?,
                    self.count(r, CmpOp::Ge, n as u32, vars, b)?,
                ]))
            }
            CmpOp::Ne => {
                return Ok(Bool::or(&[
                    self.count(r, CmpOp::Lt, n as u32, vars, b)?,
                    self.count(r, CmpOp::Gt, n as u32, vars, b)?,
                ]))
            }
            _ => {}
        }
        let growing = matches!(op, CmpOp::Ge | CmpOp::Gt);
        let (road, centre) = match (
            b.get(r.road.0).copied().flatten(),
            b.get(r.centre.0).copied().flatten(),
        ) {
            (Some(a), Some(c)) => (a, c),
            _ => {
                return Err(EncodeError(
                    "a nowhere-box's road or centre is not bound".into(),
                ))
            }
        };
        let get = |obj: usize, f: Field| -> Result<Real, EncodeError> {
            match vars.slot(obj, &f) {
                Some(Slot::Real(x)) => Ok(x.clone()),
                Some(Slot::Int(i)) => Ok(Real::from_int(i)),
                _ => Err(EncodeError("a region's anchor is not a number".into())),
            }
        };
        let lo = get(road, r.lo)?;
        let hi = get(road, r.hi)?;
        let centre_class = self.model.roles[r.centre.0].class;
        let cx = match (r.within.as_ref(), self.model.position_anchor(centre_class)) {
            (Some(_), Some(a)) => Some(get(
                centre,
                Field {
                    attr: a,
                    comp: Comp::X,
                },
            )?),
            (Some(_), None) => return Err(EncodeError("the centre has no position".into())),
            _ => None,
        };
        let range = match &r.within {
            Some(t) => Some(self.term(t, vars, b, None)?),
            None => None,
        };
        let strict = |l: &Real, h: &Real| {
            if self.relax && growing {
                l.le(h)
            } else {
                l.lt(h)
            }
        };
        let within = |d: &Real, rg: &Real| {
            if self.relax && !growing {
                d.lt(rg)
            } else {
                d.le(rg)
            }
        };
        let mut members = Vec::new();
        for (i, class) in vars.classes.iter().enumerate() {
            if i == centre || *class != r.class {
                continue;
            }
            let y = get(
                i,
                Field {
                    attr: r.anchor,
                    comp: Comp::Y,
                },
            )?;
            let mut conds = vec![strict(&lo, &y), strict(&y, &hi)];
            if let (Some(cx), Some(rg)) = (&cx, &range) {
                let x = get(
                    i,
                    Field {
                        attr: r.anchor,
                        comp: Comp::X,
                    },
                )?;
                let d = Real::sub(&[x, cx.clone()]);
                conds.push(within(&d, rg));
                conds.push(within(&d.unary_minus(), rg));
            }
            members.push(Bool::and(&conds));
        }
        let ones: Vec<Real> = members
            .iter()
            .map(|m| m.ite(&real_int(1), &real_int(0)))
            .collect();
        let total = if ones.is_empty() {
            real_int(0)
        } else {
            Real::add(&ones)
        };
        let k = real_int(n);
        Ok(match op {
            CmpOp::Lt => total.lt(&k),
            CmpOp::Le => total.le(&k),
            CmpOp::Gt => total.gt(&k),
            _ => total.ge(&k),
        })
    }

    /// A node's formula under a binding: the conjunction of its elements' clauses.
    pub fn node(&self, node: NodeId, vars: &Vars, b: &Binding) -> Result<Bool, EncodeError> {
        let parts = self.model.nodes[node.0]
            .elements
            .iter()
            .map(|e| self.formula(&e.clause, vars, b, None, true))
            .collect::<Result<Vec<_>, _>>()?;
        Ok(Bool::and(&parts))
    }

    /// M_S with existential roles over the universe: some binding satisfies the node.
    pub fn situation(&self, node: NodeId, u: &Universe, vars: &Vars) -> Result<Bool, EncodeError> {
        let roles = self.model.nodes[node.0].roles();
        let parts = u
            .bindings(self.model, &roles)
            .iter()
            .map(|b| self.node(node, vars, b))
            .collect::<Result<Vec<_>, _>>()?;
        Ok(Bool::or(&parts))
    }

    /// Every class invariant of every object of the universe, with its span.
    pub fn invariants(
        &self,
        u: &Universe,
        vars: &Vars,
    ) -> Result<Vec<(Bool, Span, usize)>, EncodeError> {
        let mut out = Vec::new();
        let none: Binding = vec![None; self.model.roles.len()];
        for (i, o) in u.objects.iter().enumerate() {
            for (inv, span) in &self.model.classes[o.class.0].invariants {
                out.push((self.formula(inv, vars, &none, Some(i), true)?, *span, i));
            }
        }
        Ok(out)
    }
}

/// The comparison that holds exactly where `op` fails.
pub fn negate(op: CmpOp) -> CmpOp {
    match op {
        CmpOp::Lt => CmpOp::Ge,
        CmpOp::Le => CmpOp::Gt,
        CmpOp::Gt => CmpOp::Le,
        CmpOp::Ge => CmpOp::Lt,
        CmpOp::Eq => CmpOp::Ne,
        CmpOp::Ne => CmpOp::Eq,
    }
}

/// The closure of `l op 0`: `None` when it is the whole space (`≠`).
fn closed(op: CmpOp) -> Option<CmpOp> {
    match op {
        CmpOp::Lt => Some(CmpOp::Le),
        CmpOp::Gt => Some(CmpOp::Ge),
        CmpOp::Ne => None,
        other => Some(other),
    }
}

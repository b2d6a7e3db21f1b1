//! Monitoring under measurement error: an error model bounds how far each measured
//! value may be from the true one, and a context's verdict says whether it holds for
//! every ground truth in that box (`true`), for none (`false`), or for some (`possible`).
//! Documented in `docs/uncertainty.md`.
//!
//! The model is rewritten twice, and the unchanged monitor runs both. Every attribute
//! an error model bounds gets a companion attribute `name~` holding the bound of its
//! measured value, which the [`ErrorStage`] writes into each frame (absolute bound plus
//! relative bound times |value|, per object). A linear atom `Σ cᵢ·xᵢ + k > 0` becomes
//! `Σ cᵢ·xᵢ + k − Σ |cᵢ|·xᵢ~ > 0` in the *certain* model and `… + Σ |cᵢ|·xᵢ~ > 0` in the
//! *possible* one (by the atom's polarity under negations): exactly the interval of the
//! atom over the box, so a single atom is decided exactly. Booleans declared unreliable
//! may be either. A count region (a nowhere-box) grows by each object's bounds where
//! that makes the count's claim harder to meet, and shrinks where it makes it easier.
//! Atoms are rewritten one by one, so a formula whose atoms share a variable is
//! over-approximated: sound, never wrong when definite, sometimes `possible` where an
//! exact analysis would decide.

use std::fmt;

use tscx_model::eval::Truth;
use tscx_model::formula::{CmpOp, Comp, Field, Formula, LinExpr, Region, RegionErr, Term, Var};
use tscx_model::layout::{Layout, SlotFrame};
use tscx_model::{AttrId, Attribute, ClassId, Model, Span, Type};

use crate::compile::CompileError;
use crate::event::{Event, Kind};
use crate::{Monitor, Options};

/// One bound of an error model: `pos=0.3`, `van.pos.x=0.5`, `v=0.2+2%`,
/// `indicators_left=unreliable`.
#[derive(Clone, Debug, PartialEq)]
pub struct Entry {
    /// As written, for messages.
    pub text: String,
    /// The object it is for; `None`: every object.
    pub object: Option<String>,
    /// The attribute.
    pub attr: String,
    /// For a `vec2`: the component; `None`: both.
    pub comp: Option<Comp>,
    /// The bound.
    pub bound: Bound,
}

/// How far a measured value may be from the true one.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Bound {
    /// |measured − true| ≤ abs + rel·|measured|, in SI units.
    Within {
        /// The absolute part.
        abs: f64,
        /// The relative part (0.02 for 2 %).
        rel: f64,
    },
    /// A boolean that may be wrong: it may be either.
    Unreliable,
    /// Exact: no error (a boolean, or a number bound to 0).
    Exact,
}

/// A sensor error model: bounds per attribute, later entries overriding earlier ones.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ErrorModel {
    /// The bounds, in the order given.
    pub entries: Vec<Entry>,
}

/// An error model that cannot be used, with the entry at fault.
#[derive(Clone, Debug, PartialEq)]
pub struct ErrorModelError {
    /// The entry as written (`v=-0.2`).
    pub entry: String,
    /// Why.
    pub message: String,
}

impl fmt::Display for ErrorModelError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "error model `{}`: {}", self.entry, self.message)
    }
}

impl std::error::Error for ErrorModelError {}

impl ErrorModel {
    /// Whether it bounds nothing.
    pub fn is_empty(&self) -> bool {
        self.entries.is_empty()
    }

    /// Add an entry as the command line writes it: `[OBJECT.]ATTR[.x|.y]=BOUND`, where
    /// BOUND is `0.3` (SI units), `2%`, `0.2+2%`, `exact` or `unreliable`. Which dotted
    /// part is an object is decided against the spec ([`ErrorModel::check`]).
    pub fn push(&mut self, text: &str) -> Result<(), ErrorModelError> {
        let bad = |m: &str| ErrorModelError {
            entry: text.to_string(),
            message: m.to_string(),
        };
        let (lhs, rhs) = text
            .split_once('=')
            .ok_or_else(|| bad("write ATTRIBUTE=BOUND, as pos=0.3, van.pos=0.5, v=0.2+2% or indicators_left=unreliable"))?;
        let (lhs, rhs) = (lhs.trim(), rhs.trim());
        if lhs.is_empty() || lhs.split('.').any(str::is_empty) {
            return Err(bad("name an attribute before `=`"));
        }
        let bound = match rhs {
            "exact" => Bound::Exact,
            "unreliable" => Bound::Unreliable,
            _ => {
                let (mut abs, mut rel) = (0.0, 0.0);
                for part in rhs.split('+') {
                    let part = part.trim();
                    let (num, pct) = match part.strip_suffix('%') {
                        Some(p) => (p.trim(), true),
                        None => (part, false),
                    };
                    let x: f64 = num.parse().map_err(|_| {
                        bad(&format!("`{part}` is not a bound: write a number in SI units (0.3), a percentage (2%), both (0.2+2%), exact or unreliable"))
                    })?;
                    if !x.is_finite() || x < 0.0 {
                        return Err(bad("a bound must be a finite number ≥ 0"));
                    }
                    if pct {
                        rel += x / 100.0;
                    } else {
                        abs += x;
                    }
                }
                if !(abs.is_finite() && rel.is_finite()) {
                    return Err(bad(&format!("`{rhs}` adds up to more than a number holds")));
                }
                Bound::Within { abs, rel }
            }
        };
        self.entries.push(Entry {
            text: text.to_string(),
            object: None,
            attr: lhs.to_string(),
            comp: None,
            bound,
        });
        Ok(())
    }

    /// Resolve every entry against the spec: split `van.pos.x` into object, attribute and
    /// component, and refuse an attribute no class has, a number on a boolean or
    /// `unreliable` on a number.
    pub fn check(&mut self, model: &Model) -> Result<(), ErrorModelError> {
        let attr_of = |name: &str| -> Option<Type> {
            model
                .classes
                .iter()
                .find_map(|c| c.attr(name).map(|a| c.attrs[a.0].ty))
        };
        for e in &mut self.entries {
            let bad = |m: String| ErrorModelError {
                entry: e.text.clone(),
                message: m,
            };
            // The raw name as pushed; resolved once (a second check keeps it).
            let raw = match (&e.object, e.comp) {
                (None, None) => e.attr.clone(),
                _ => continue,
            };
            let parts: Vec<&str> = raw.split('.').collect();
            let comp = |s: &str| match s {
                "x" => Some(Comp::X),
                "y" => Some(Comp::Y),
                _ => None,
            };
            let (object, attr, c) = match parts.as_slice() {
                [a] => (None, *a, None),
                // `pos.x`: a component; `v.x`: a component of no vec2 (refused below).
                [a, x] if attr_of(a).is_some() && comp(x).is_some() => (None, *a, comp(x)),
                [o, a] => (Some(*o), *a, None),
                [o, a, x] if comp(x).is_some() => (Some(*o), *a, comp(x)),
                _ => {
                    return Err(bad(
                        "write ATTRIBUTE, OBJECT.ATTRIBUTE or their .x/.y".into()
                    ))
                }
            };
            let Some(ty) = attr_of(attr) else {
                let names: Vec<String> = model
                    .classes
                    .iter()
                    .flat_map(|c| c.attrs.iter().map(|a| a.name.clone()))
                    .collect();
                let mut names: Vec<&str> = names.iter().map(String::as_str).collect();
                names.sort();
                names.dedup();
                return Err(bad(format!(
                    "no class of the spec has an attribute `{attr}` (it has {})",
                    names.join(", ")
                )));
            };
            match (ty, e.bound, c) {
                (Type::Bool, Bound::Within { .. }, _) => {
                    return Err(bad(format!(
                        "`{attr}` is a bool: say `exact` or `unreliable`"
                    )))
                }
                (Type::Real | Type::Int | Type::Vec2, Bound::Unreliable, _) => {
                    return Err(bad(format!(
                        "`{attr}` is a number: give a bound (0.3, 2%, 0.2+2%) or `exact`"
                    )))
                }
                (t, _, Some(_)) if t != Type::Vec2 => {
                    return Err(bad(format!("`{attr}` is not a vec2: it has no .x or .y")))
                }
                _ => {}
            }
            e.object = object.map(str::to_string);
            e.attr = attr.to_string();
            e.comp = c;
        }
        Ok(())
    }

    /// The bound of `object`'s `attr` (component `comp`): the last entry that applies.
    fn bound(&self, object: &str, attr: &str, comp: Comp) -> Bound {
        self.entries
            .iter()
            .rev()
            .find(|e| {
                e.attr == attr
                    && e.object.as_deref().is_none_or(|o| o == object)
                    && e.comp.is_none_or(|c| c == comp)
            })
            .map_or(Bound::Exact, |e| e.bound)
    }

    /// The absolute part of the bound of `object`'s `attr`, component `k` (0, or 1 for
    /// y), for design-time margins; 0 for exact and unreliable.
    pub fn absolute(&self, object: &str, attr: &str, k: usize) -> f64 {
        let comp = match k {
            0 => [Comp::Whole, Comp::X],
            _ => [Comp::Y, Comp::Y],
        };
        comp.iter()
            .map(|c| match self.bound(object, attr, *c) {
                Bound::Within { abs, .. } => abs,
                _ => 0.0,
            })
            .fold(0.0, f64::max)
    }

    /// The bound of `attr`'s component when it is one constant for every object and
    /// value (no entry names an object, no relative part): folded into the atoms
    /// instead of read from a companion slot each frame. 1 for an unreliable boolean.
    fn fixed(&self, attr: &str, comp: Comp) -> Option<f64> {
        if self
            .entries
            .iter()
            .any(|e| e.attr == attr && e.object.is_some())
        {
            return None;
        }
        match self.bound("", attr, comp) {
            Bound::Within { abs, rel: 0.0 } => Some(abs),
            Bound::Within { .. } => None,
            Bound::Exact => Some(0.0),
            Bound::Unreliable => Some(1.0),
        }
    }

    /// Whether some entry bounds `attr` by more than nothing.
    fn bounds(&self, attr: &str) -> bool {
        self.entries
            .iter()
            .any(|e| e.attr == attr && e.bound != Bound::Exact)
    }
}

/// Which reading of the error box a rewritten model decides.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Reading {
    /// True only if true for every ground truth in the box.
    Certain,
    /// True if true for some ground truth in the box.
    Possible,
}

/// The companion attribute of each (class, attribute) an error model bounds.
fn companions(model: &mut Model, em: &ErrorModel) -> Vec<Vec<Option<AttrId>>> {
    let mut out = Vec::with_capacity(model.classes.len());
    for c in &mut model.classes {
        let n = c.attrs.len();
        let mut row = vec![None; n];
        for (i, slot) in row.iter_mut().enumerate() {
            let a = &c.attrs[i];
            if em.bounds(&a.name) {
                let ty = if a.ty == Type::Vec2 {
                    Type::Vec2
                } else {
                    Type::Real
                };
                *slot = Some(AttrId(c.attrs.len()));
                c.attrs.push(Attribute {
                    name: format!("{}~", a.name),
                    ty,
                    unit: None,
                    span: Span::default(),
                });
            }
        }
        out.push(row);
    }
    out
}

/// The model an error model's `reading` decides: every clause of every node, and every
/// class invariant (always read as possible: a frame breaks one only if it certainly
/// does), with its atoms moved by the bounds.
pub fn transform(model: &Model, em: &ErrorModel, reading: Reading) -> Model {
    let mut out = model.clone();
    let aux = companions(&mut out, em);
    let rw = Rewrite {
        model: &out,
        em,
        aux: &aux,
        params: out.param_values(),
    };
    let nodes: Vec<Vec<Formula>> = (out.nodes.iter())
        .map(|n| {
            n.elements
                .iter()
                .map(|e| rw.formula(&e.clause, reading == Reading::Certain))
                .collect()
        })
        .collect();
    let invariants: Vec<Vec<Formula>> = (out.classes.iter())
        .map(|c| {
            c.invariants
                .iter()
                .map(|(f, _)| rw.formula(f, false))
                .collect()
        })
        .collect();
    for (n, clauses) in out.nodes.iter_mut().zip(nodes) {
        for (e, c) in n.elements.iter_mut().zip(clauses) {
            e.clause = c;
        }
    }
    for (c, fs) in out.classes.iter_mut().zip(invariants) {
        for (inv, f) in c.invariants.iter_mut().zip(fs) {
            inv.0 = f;
        }
    }
    out
}

struct Rewrite<'m> {
    model: &'m Model,
    em: &'m ErrorModel,
    aux: &'m [Vec<Option<AttrId>>],
    params: Vec<f64>,
}

/// How an atom's variable is bounded.
enum Radius {
    /// By a constant, the same for every object and value.
    Fixed(f64),
    /// By its companion variable, written each frame.
    Var(Var),
}

impl Rewrite<'_> {
    fn class_of(&self, v: &Var) -> ClassId {
        match v {
            Var::Role(r, _) => self.model.roles[r.0].class,
            Var::This(c, _) | Var::Bound(c, _) => *c,
        }
    }

    /// `v`'s bound: a constant, or its companion variable; `None` when it has none.
    fn radius(&self, v: &Var) -> Option<Radius> {
        let e = self.companion(v)?;
        let (field, class) = match v {
            Var::Role(_, f) | Var::This(_, f) | Var::Bound(_, f) => (f, self.class_of(v)),
        };
        let name = &self.model.classes[class.0].attrs[field.attr.0].name;
        Some(match self.em.fixed(name, field.comp) {
            Some(b) => Radius::Fixed(b),
            None => Radius::Var(e),
        })
    }

    /// The variable holding `v`'s bound, if it has one.
    fn companion(&self, v: &Var) -> Option<Var> {
        let (field, class) = match v {
            Var::Role(_, f) | Var::This(_, f) | Var::Bound(_, f) => (f, self.class_of(v)),
        };
        let a = self.aux[class.0][field.attr.0]?;
        let f = Field {
            attr: a,
            comp: field.comp,
        };
        Some(match v {
            Var::Role(r, _) => Var::Role(*r, f),
            Var::This(c, _) => Var::This(*c, f),
            Var::Bound(c, _) => Var::Bound(*c, f),
        })
    }

    /// `f` rewritten; `strict`: it must hold for every ground truth (else for some).
    fn formula(&self, f: &Formula, strict: bool) -> Formula {
        match f {
            Formula::Const(_) => f.clone(),
            Formula::Bool(v) => match self.radius(v) {
                Some(Radius::Fixed(b)) if b > 0.5 => Formula::Const(!strict),
                Some(Radius::Fixed(_)) | None => f.clone(),
                // An unreliable boolean (its bound 1) may be either.
                Some(Radius::Var(e)) => {
                    let unreliable = Formula::Cmp(Term::Var(e), CmpOp::Gt, Term::Num(0.5));
                    if strict {
                        Formula::And(vec![f.clone(), Formula::Not(Box::new(unreliable))])
                    } else {
                        Formula::Or(vec![f.clone(), unreliable])
                    }
                }
            },
            Formula::Cmp(a, op, b) => self.cmp(a, *op, b, strict),
            Formula::Count(r, op, n) => self.count(r, *op, *n, strict),
            Formula::Not(g) => Formula::Not(Box::new(self.formula(g, !strict))),
            Formula::And(gs) => Formula::And(gs.iter().map(|g| self.formula(g, strict)).collect()),
            Formula::Or(gs) => Formula::Or(gs.iter().map(|g| self.formula(g, strict)).collect()),
            Formula::Implies(x, y) => Formula::Implies(
                Box::new(self.formula(x, !strict)),
                Box::new(self.formula(y, strict)),
            ),
        }
    }

    fn cmp(&self, a: &Term, op: CmpOp, b: &Term, strict: bool) -> Formula {
        let la = a.linearize(&self.params);
        let lb = b.linearize(&self.params);
        let mut diff = LinExpr {
            terms: la.terms.clone(),
            constant: la.constant - lb.constant,
        };
        diff.terms.extend(lb.terms.iter().map(|(c, v)| (-c, *v)));
        // The radius: constant bounds folded into one number, the others by variable.
        let (mut fixed, mut radius) = (0.0, Vec::new());
        for (c, v) in &diff.terms {
            match self.radius(v) {
                Some(Radius::Fixed(b)) => fixed += c.abs() * b,
                Some(Radius::Var(e)) => radius.push((c.abs(), e)),
                None => {}
            }
        }
        if radius.is_empty() && fixed == 0.0 {
            return Formula::Cmp(a.clone(), op, b.clone());
        }
        // lhs ± R op 0, the sign chosen so that the claim gets harder (strict) or easier.
        let shifted = |sign: f64, op: CmpOp| {
            let mut t = Term::Num(diff.constant + sign * fixed);
            for (c, v) in &diff.terms {
                t = Term::Add(
                    Box::new(t),
                    Box::new(Term::Mul(Box::new(Term::Num(*c)), Box::new(Term::Var(*v)))),
                );
            }
            for (c, e) in &radius {
                t = Term::Add(
                    Box::new(t),
                    Box::new(Term::Mul(
                        Box::new(Term::Num(sign * c)),
                        Box::new(Term::Var(*e)),
                    )),
                );
            }
            Formula::Cmp(t, op, Term::Num(0.0))
        };
        // For `>`/`≥` the claim is hardest at lhs − R; for `<`/`≤` at lhs + R.
        let (hard, easy) = (-1.0, 1.0);
        match (op, strict) {
            (CmpOp::Gt | CmpOp::Ge, true) => shifted(hard, op),
            (CmpOp::Gt | CmpOp::Ge, false) => shifted(easy, op),
            (CmpOp::Lt | CmpOp::Le, true) => shifted(easy, op),
            (CmpOp::Lt | CmpOp::Le, false) => shifted(hard, op),
            // = holds for every truth only when the box is a point on it; for some when
            // the box reaches it.
            (CmpOp::Eq, true) => {
                Formula::And(vec![shifted(hard, CmpOp::Ge), shifted(easy, CmpOp::Le)])
            }
            (CmpOp::Eq, false) => {
                Formula::And(vec![shifted(easy, CmpOp::Ge), shifted(hard, CmpOp::Le)])
            }
            (CmpOp::Ne, true) => {
                Formula::Or(vec![shifted(hard, CmpOp::Gt), shifted(easy, CmpOp::Lt)])
            }
            (CmpOp::Ne, false) => {
                Formula::Or(vec![shifted(easy, CmpOp::Gt), shifted(hard, CmpOp::Lt)])
            }
        }
    }

    fn count(&self, r: &Region, op: CmpOp, n: u32, strict: bool) -> Formula {
        let road = self.model.roles[r.road.0].class;
        let centre = self.model.roles[r.centre.0].class;
        let anchor = self.aux[r.class.0][r.anchor.0];
        let line = |f: &Field| {
            self.aux[road.0][f.attr.0].map(|a| Field {
                attr: a,
                comp: f.comp,
            })
        };
        let centre_anchor = self
            .model
            .position_anchor(centre)
            .and_then(|a| self.aux[centre.0][a.0]);
        let err = |sign: f64| RegionErr {
            sign,
            anchor,
            lo: line(&r.lo),
            hi: line(&r.hi),
            centre: centre_anchor,
        };
        if anchor.is_none()
            && line(&r.lo).is_none()
            && line(&r.hi).is_none()
            && centre_anchor.is_none()
        {
            return Formula::Count(Box::new(r.clone()), op, n);
        }
        let moved = |sign: f64| {
            let mut m = r.clone();
            m.err = Some(err(sign));
            Box::new(m)
        };
        let (grow, shrink) = (1.0, -1.0);
        // More objects make `=0`, `≤`, `<` harder and `≥`, `>` easier.
        match (op, strict) {
            (CmpOp::Le | CmpOp::Lt, true) | (CmpOp::Ge | CmpOp::Gt, false) => {
                Formula::Count(moved(grow), op, n)
            }
            (CmpOp::Le | CmpOp::Lt, false) | (CmpOp::Ge | CmpOp::Gt, true) => {
                Formula::Count(moved(shrink), op, n)
            }
            // = n for every truth: at least n certainly inside, at most n possibly.
            (CmpOp::Eq, true) => Formula::And(vec![
                Formula::Count(moved(shrink), CmpOp::Ge, n),
                Formula::Count(moved(grow), CmpOp::Le, n),
            ]),
            (CmpOp::Eq, false) => Formula::And(vec![
                Formula::Count(moved(grow), CmpOp::Ge, n),
                Formula::Count(moved(shrink), CmpOp::Le, n),
            ]),
            (CmpOp::Ne, _) => Formula::Not(Box::new(self.count(r, CmpOp::Eq, n, !strict))),
        }
    }
}

/// Writes each frame's bounds into the companion slots: for every object and bounded
/// attribute, abs + rel·|measured value| per component (1 for an unreliable boolean, 0
/// for an exact one); NaN where the value is missing.
#[derive(Clone, Debug)]
pub struct ErrorStage {
    model: ErrorModel,
    /// Per class: the bounded attributes.
    classes: Vec<Vec<Bounded>>,
}

/// One bounded attribute of a class.
#[derive(Clone, Debug)]
struct Bounded {
    name: String,
    slot: usize,
    aux: usize,
    /// Components: 1, or 2 for a `vec2`.
    n: usize,
    /// Per component, the bound when no entry names an object (the usual case): then
    /// no id is compared per frame.
    fixed: [Option<Bound>; 2],
}

impl ErrorStage {
    /// The stage of `em` for frames laid out for `model` (a transformed model).
    pub fn new(em: &ErrorModel, model: &Model, layout: &Layout) -> ErrorStage {
        let classes = (model.classes.iter().enumerate())
            .map(|(ci, c)| {
                let cl = &layout.classes[ci];
                (c.attrs.iter().enumerate())
                    .filter_map(|(ai, a)| {
                        let aux = c.attr(&format!("{}~", a.name))?;
                        let n = if a.ty == Type::Vec2 { 2 } else { 1 };
                        let per_object = em
                            .entries
                            .iter()
                            .any(|e| e.attr == a.name && e.object.is_some());
                        let comps = if n == 2 {
                            [Comp::X, Comp::Y]
                        } else {
                            [Comp::Whole, Comp::Whole]
                        };
                        let fixed = comps.map(|k| (!per_object).then(|| em.bound("", &a.name, k)));
                        Some(Bounded {
                            name: a.name.clone(),
                            slot: cl.attr_slot[ai],
                            aux: cl.attr_slot[aux.0],
                            n,
                            fixed,
                        })
                    })
                    .collect()
            })
            .collect();
        ErrorStage {
            model: em.clone(),
            classes,
        }
    }

    /// Fill the companion slots of a laid-out frame.
    pub fn apply(&self, f: &mut SlotFrame) {
        for o in 0..f.objects.len() {
            let class = f.objects[o].class.0;
            let base = f.objects[o].base as usize;
            for b in &self.classes[class] {
                for k in 0..b.n {
                    let x = f.slots[base + b.slot + k];
                    let bound = b.fixed[k].unwrap_or_else(|| {
                        let comp = match (b.n, k) {
                            (1, _) => Comp::Whole,
                            (_, 0) => Comp::X,
                            _ => Comp::Y,
                        };
                        self.model.bound(f.id(o), &b.name, comp)
                    });
                    let e = match bound {
                        Bound::Within { abs, rel } => abs + rel * x.abs(),
                        Bound::Unreliable => 1.0,
                        Bound::Exact => 0.0,
                    };
                    f.slots[base + b.aux + k] = if x.is_nan() { f64::NAN } else { e };
                }
            }
        }
    }
}

/// Which reading enters an explanation.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum EnterOn {
    /// When its context certainly holds (the default): entries and outcomes are sound.
    #[default]
    Definite,
    /// When its context possibly holds: the optimistic reading.
    Possible,
}

/// A monitor under an error model: the certain and the possible model, each monitored
/// as any model is, over frames whose bounds the [`ErrorStage`] fills. Events come from
/// the reading that enters ([`EnterOn`]); the other adds a `possible` event whenever a
/// context possibly holds while its explanation is not entered.
pub struct UncertainMonitor {
    certain: Monitor,
    possible: Monitor,
    stage: ErrorStage,
    enter_on: EnterOn,
    other: Vec<Event>,
}

impl UncertainMonitor {
    /// Monitor `model` under `em` (already [checked](ErrorModel::check)).
    pub fn new(
        model: &Model,
        em: &ErrorModel,
        options: Options,
        enter_on: EnterOn,
    ) -> Result<UncertainMonitor, CompileError> {
        let certain_model = transform(model, em, Reading::Certain);
        let possible_model = transform(model, em, Reading::Possible);
        // The reading that does not enter only decides contexts: no manoeuvre tracking.
        let (mut c_opts, mut p_opts) = (options.clone(), options);
        match enter_on {
            EnterOn::Definite => p_opts.track = false,
            EnterOn::Possible => c_opts.track = false,
        }
        let certain = Monitor::new(&certain_model, c_opts)?;
        let possible = Monitor::new(&possible_model, p_opts)?;
        let stage = ErrorStage::new(em, &certain_model, certain.layout());
        Ok(UncertainMonitor {
            certain,
            possible,
            stage,
            enter_on,
            other: Vec::new(),
        })
    }

    /// The slot layout frames must be filled for (both readings share it).
    pub fn layout(&self) -> &Layout {
        self.certain.layout()
    }

    /// The monitor whose events are reported.
    pub fn main(&self) -> &Monitor {
        match self.enter_on {
            EnterOn::Definite => &self.certain,
            EnterOn::Possible => &self.possible,
        }
    }

    /// The monitor whose events are reported, mutably (for its statistics and places).
    pub fn main_mut(&mut self) -> &mut Monitor {
        match self.enter_on {
            EnterOn::Definite => &mut self.certain,
            EnterOn::Possible => &mut self.possible,
        }
    }

    /// Evaluate one frame (its bounds are written into it first) and append its events.
    pub fn step(&mut self, f: &mut SlotFrame, out: &mut Vec<Event>) {
        self.stage.apply(f);
        let definite = self.enter_on == EnterOn::Definite;
        let (main, other) = if definite {
            (&mut self.certain, &mut self.possible)
        } else {
            (&mut self.possible, &mut self.certain)
        };
        // The other reading first: entering on certain verdicts, coverage takes the
        // possible ones beside them (a frame where a context possibly holds is not ⊥).
        self.other.clear();
        other.step(f, &mut self.other);
        if definite {
            let cover = &mut main.possible_cover;
            cover.clear();
            cover.extend(other.verdicts().iter().map(|v| v.truth));
        }
        let start = out.len();
        main.step(f, out);
        for e in &mut out[start..] {
            if e.kind == Kind::Outcome {
                e.certain = Some(definite);
            }
        }
        if definite {
            let names = self.certain.explanation_names();
            let index = |e: &Event| names.iter().position(|n| Some(n) == e.explanation.as_ref());
            let before = out.len();
            // Possibly entered, not certainly.
            for e in self.other.iter().filter(|e| e.kind == Kind::Enter) {
                if index(e).is_some_and(|i| !self.certain.active().any(|a| a == i)) {
                    let mut p = e.clone();
                    p.kind = Kind::Possible;
                    out.push(p);
                }
            }
            // Certain no more, still possible.
            let end = out.len();
            for k in start..end {
                let e = &out[k];
                if e.kind == Kind::Leave
                    && index(e).is_some_and(|i| self.possible.active().any(|a| a == i))
                {
                    let mut p = e.clone();
                    p.kind = Kind::Possible;
                    out.push(p);
                }
            }
            // The statistics count what was reported.
            for _ in before..out.len() {
                self.certain.stats.count(Kind::Possible);
            }
        }
    }

    /// Report a frame that could not be read; monitoring goes on with the next one.
    pub fn bad_frame(&mut self, t: Option<f64>, field: &str, message: &str, out: &mut Vec<Event>) {
        self.main_mut().bad_frame(t, field, message, out);
        self.other.clear();
        let definite = self.enter_on == EnterOn::Definite;
        let other = if definite {
            &mut self.possible
        } else {
            &mut self.certain
        };
        other.bad_frame(t, field, message, &mut self.other);
    }

    /// End of the stream: the outcomes still open.
    pub fn finish(&mut self, out: &mut Vec<Event>) {
        let start = out.len();
        let definite = self.enter_on == EnterOn::Definite;
        self.main_mut().finish(out);
        for e in &mut out[start..] {
            if e.kind == Kind::Outcome {
                e.certain = Some(definite);
            }
        }
    }

    /// One line for `--every-frame`: each context's verdict under the error model
    /// (`true`, `false`, `possible` or `unknown`) and its robustness under the worst
    /// ground truth in the box.
    pub fn frame_report(&self, t: f64) -> serde_json::Value {
        let mut report = self.main().frame_report(t);
        let (c, p) = (self.certain.verdicts(), self.possible.verdicts());
        let names = self.certain.explanation_names();
        if let Some(vs) = report.get_mut("verdicts").and_then(|v| v.as_object_mut()) {
            for (i, name) in names.iter().enumerate() {
                let verdict = verdict(c[i].truth, p[i].truth);
                let rob = c[i].rob;
                if let Some(v) = vs.get_mut(name).and_then(|v| v.as_object_mut()) {
                    v.insert("verdict".into(), verdict.into());
                    v.insert("robustness".into(), crate::event::robustness_json(rob));
                }
            }
        }
        report
    }

    /// Each explanation's verdict on the last frame under the error model.
    pub fn verdicts(&self) -> Vec<&'static str> {
        let (c, p) = (self.certain.verdicts(), self.possible.verdicts());
        c.iter()
            .zip(p)
            .map(|(c, p)| verdict(c.truth, p.truth))
            .collect()
    }
}

/// The verdict of the two readings together: `true` if certainly, `false` if not even
/// possibly, `possible` in between, `unknown` when a signal is missing.
fn verdict(certain: Truth, possible: Truth) -> &'static str {
    match (certain, possible) {
        (Truth::True, _) => "true",
        (_, Truth::False) => "false",
        (Truth::Unknown, _) | (_, Truth::Unknown) => "unknown",
        _ => "possible",
    }
}

/// What a command drives over a stream: a monitor, plain or under an error model.
pub trait Monitoring {
    /// The slot layout frames are filled for.
    fn layout(&self) -> &Layout;
    /// Evaluate one frame (which the monitor may complete, as the error stage does).
    fn step_frame(&mut self, f: &mut SlotFrame, out: &mut Vec<Event>);
    /// Report a frame that could not be read.
    fn bad_frame_at(&mut self, t: Option<f64>, field: &str, message: &str, out: &mut Vec<Event>);
    /// End of the stream.
    fn finish_stream(&mut self, out: &mut Vec<Event>);
    /// One `--every-frame` line.
    fn frame_line(&self, t: f64) -> serde_json::Value;
    /// Frames, events and timings so far.
    fn statistics(&self) -> &crate::Stats;
    /// The explanations whose contexts possibly but not certainly hold on the last frame
    /// (always none without an error model).
    fn possible_now(&self) -> Vec<String> {
        Vec::new()
    }
    /// The monitor whose verdicts and events are reported.
    fn reporting(&self) -> &Monitor;
}

impl Monitoring for Monitor {
    fn layout(&self) -> &Layout {
        Monitor::layout(self)
    }
    fn step_frame(&mut self, f: &mut SlotFrame, out: &mut Vec<Event>) {
        self.step(f, out);
    }
    fn bad_frame_at(&mut self, t: Option<f64>, field: &str, message: &str, out: &mut Vec<Event>) {
        self.bad_frame(t, field, message, out);
    }
    fn finish_stream(&mut self, out: &mut Vec<Event>) {
        self.finish(out);
    }
    fn frame_line(&self, t: f64) -> serde_json::Value {
        self.frame_report(t)
    }
    fn statistics(&self) -> &crate::Stats {
        &self.stats
    }
    fn reporting(&self) -> &Monitor {
        self
    }
}

impl Monitoring for UncertainMonitor {
    fn layout(&self) -> &Layout {
        UncertainMonitor::layout(self)
    }
    fn step_frame(&mut self, f: &mut SlotFrame, out: &mut Vec<Event>) {
        self.step(f, out);
    }
    fn bad_frame_at(&mut self, t: Option<f64>, field: &str, message: &str, out: &mut Vec<Event>) {
        self.bad_frame(t, field, message, out);
    }
    fn finish_stream(&mut self, out: &mut Vec<Event>) {
        self.finish(out);
    }
    fn frame_line(&self, t: f64) -> serde_json::Value {
        self.frame_report(t)
    }
    fn statistics(&self) -> &crate::Stats {
        &self.main().stats
    }
    fn reporting(&self) -> &Monitor {
        self.main()
    }
    fn possible_now(&self) -> Vec<String> {
        let names = self.certain.explanation_names();
        (self.verdicts().iter().zip(names))
            .filter(|(v, _)| **v == "possible")
            .map(|(_, n)| n.clone())
            .collect()
    }
}

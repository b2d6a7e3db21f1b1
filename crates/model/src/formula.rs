//! Formulas of nodes: linear arithmetic over attributes and parameters, comparisons,
//! counts of objects in a region (nowhere-boxes), and boolean connectives.

pub use tscx_syntax::ast::CmpOp;

use crate::{AttrId, ClassId, Model, ParamId, RoleId};

/// A scalar component of an attribute: `v`, or `pos.x`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Field {
    /// The attribute.
    pub attr: AttrId,
    /// Which component of it.
    pub comp: Comp,
}

/// Which component of an attribute a field is.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Comp {
    /// A scalar attribute as a whole.
    Whole,
    /// A `vec2` attribute's x.
    X,
    /// A `vec2` attribute's y.
    Y,
}

/// A variable of a formula: an attribute component of a role's object, or (in class
/// invariants and region filters) of the object the formula is about.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Var {
    /// A field of the object a role binds.
    Role(RoleId, Field),
    /// The object of this class that a class invariant speaks of.
    This(ClassId, Field),
    /// The object of this class that a nowhere-box quantifies over.
    Bound(ClassId, Field),
}

/// A numeric term, kept in the shape the user wrote so that it prints as written.
#[derive(Clone, Debug, PartialEq)]
pub enum Term {
    /// A number, SI units.
    Num(f64),
    /// A parameter of the spec.
    Param(ParamId),
    /// A variable.
    Var(Var),
    /// `−t`.
    Neg(Box<Term>),
    /// `a + b`.
    Add(Box<Term>, Box<Term>),
    /// `a − b`.
    Sub(Box<Term>, Box<Term>),
    /// At least one side is constant (checked).
    Mul(Box<Term>, Box<Term>),
    /// The divisor is a non-zero constant (checked).
    Div(Box<Term>, Box<Term>),
}

/// `Σ coeff·var + constant`, the normal form the monitors and the analysis use.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct LinExpr {
    /// `(coefficient, variable)` pairs, each variable once.
    pub terms: Vec<(f64, Var)>,
    /// The constant part.
    pub constant: f64,
}

impl LinExpr {
    /// A constant.
    pub fn constant(c: f64) -> LinExpr {
        LinExpr {
            terms: Vec::new(),
            constant: c,
        }
    }

    fn scale(mut self, k: f64) -> LinExpr {
        for t in &mut self.terms {
            t.0 *= k;
        }
        self.constant *= k;
        self.normalise()
    }

    fn plus(mut self, other: LinExpr) -> LinExpr {
        self.terms.extend(other.terms);
        self.constant += other.constant;
        self.normalise()
    }

    /// Merge equal variables, drop zero coefficients, sort.
    fn normalise(mut self) -> LinExpr {
        self.terms.sort_by_key(|a| a.1);
        let mut out: Vec<(f64, Var)> = Vec::with_capacity(self.terms.len());
        for (c, v) in self.terms {
            match out.last_mut() {
                Some((c0, v0)) if *v0 == v => *c0 += c,
                _ => out.push((c, v)),
            }
        }
        out.retain(|(c, _)| *c != 0.0);
        self.terms = out;
        self
    }

    /// Whether it has no variable.
    pub fn is_constant(&self) -> bool {
        self.terms.is_empty()
    }
}

impl Term {
    /// The linear normal form under the given parameter values. Products and quotients
    /// were checked to have a constant side, so this is exact.
    pub fn linearize(&self, params: &[f64]) -> LinExpr {
        match self {
            Term::Num(n) => LinExpr::constant(*n),
            Term::Param(p) => LinExpr::constant(params.get(p.0).copied().unwrap_or(f64::NAN)),
            Term::Var(v) => LinExpr {
                terms: vec![(1.0, *v)],
                constant: 0.0,
            },
            Term::Neg(t) => t.linearize(params).scale(-1.0),
            Term::Add(a, b) => a.linearize(params).plus(b.linearize(params)),
            Term::Sub(a, b) => a.linearize(params).plus(b.linearize(params).scale(-1.0)),
            Term::Mul(a, b) => {
                let (la, lb) = (a.linearize(params), b.linearize(params));
                if la.is_constant() {
                    lb.scale(la.constant)
                } else {
                    la.scale(lb.constant)
                }
            }
            Term::Div(a, b) => a
                .linearize(params)
                .scale(1.0 / b.linearize(params).constant),
        }
    }

    /// Whether the term mentions no attribute (parameters are constants).
    pub fn is_constant(&self) -> bool {
        match self {
            Term::Num(_) | Term::Param(_) => true,
            Term::Var(_) => false,
            Term::Neg(t) => t.is_constant(),
            Term::Add(a, b) | Term::Sub(a, b) | Term::Mul(a, b) | Term::Div(a, b) => {
                a.is_constant() && b.is_constant()
            }
        }
    }

    /// Every variable of the term, appended to `out`.
    pub fn vars(&self, out: &mut Vec<Var>) {
        match self {
            Term::Num(_) | Term::Param(_) => {}
            Term::Var(v) => out.push(*v),
            Term::Neg(t) => t.vars(out),
            Term::Add(a, b) | Term::Sub(a, b) | Term::Mul(a, b) | Term::Div(a, b) => {
                a.vars(out);
                b.vars(out);
            }
        }
    }
}

/// The objects of one class in a lateral band of the road, optionally within a range
/// along x of a centre object: the region of a nowhere-box or of a counting function.
#[derive(Clone, Debug, PartialEq)]
pub struct Region {
    /// The class of the objects counted.
    pub class: ClassId,
    /// The road whose line anchors bound the band.
    pub road: RoleId,
    /// Line anchor on the band's right (smaller y).
    pub lo: Field,
    /// Line anchor on the band's left (larger y).
    pub hi: Field,
    /// Lane names the band spans, for printing and drawing.
    pub lanes: (String, String),
    /// Longitudinal range: |c.pos.x − centre.pos.x| ≤ range.
    pub within: Option<Term>,
    /// The object the range is measured from; it never counts itself.
    pub centre: RoleId,
    /// The point anchor of the counted class (its position attribute).
    pub anchor: AttrId,
    /// Set when the region is a declared function, e.g. `inRange(left)`: printed so.
    pub via: Option<(String, String)>,
    /// Edges moved by measurement errors; set only by the monitor's uncertainty
    /// transform, `None` in a spec.
    pub err: Option<RegionErr>,
}

/// How a region's edges move under an error model: out by each object's error bounds
/// (`sign` +1: every object that may be inside counts) or in (−1: only objects that
/// are certainly inside count). The attributes hold the bounds (the error stage fills
/// them each frame); `None`: that edge has no error.
#[derive(Clone, Debug, PartialEq)]
pub struct RegionErr {
    /// +1 widens the region, −1 shrinks it.
    pub sign: f64,
    /// The counted class's bounds of its position anchor (a `vec2`).
    pub anchor: Option<AttrId>,
    /// The road class's bounds of its right and left line anchors.
    pub lo: Option<Field>,
    /// See `lo`.
    pub hi: Option<Field>,
    /// The centre's class's bounds of its position anchor (a `vec2`).
    pub centre: Option<AttrId>,
}

/// A clause of a node: linear arithmetic, booleans, counts of objects in a region, and their connectives.
#[derive(Clone, Debug, PartialEq)]
pub enum Formula {
    /// `true` or `false`.
    Const(bool),
    /// A boolean attribute.
    Bool(Var),
    /// A comparison of two terms.
    Cmp(Term, CmpOp, Term),
    /// `#{objects in region} op n`; a nowhere-box is `= 0`.
    Count(Box<Region>, CmpOp, u32),
    /// ¬.
    Not(Box<Formula>),
    /// ∧ of the parts.
    And(Vec<Formula>),
    /// ∨ of the parts.
    Or(Vec<Formula>),
    /// →.
    Implies(Box<Formula>, Box<Formula>),
}

impl Formula {
    /// The conjunction of `parts`, flattened; `true` when empty, the part itself when one.
    pub fn and(parts: Vec<Formula>) -> Formula {
        if parts.len() == 1 {
            parts.into_iter().next().unwrap_or(Formula::Const(true))
        } else {
            Formula::And(parts)
        }
    }

    /// Every role the formula mentions.
    pub fn roles(&self, out: &mut Vec<RoleId>) {
        let mut vars = Vec::new();
        self.visit_vars(&mut vars);
        for v in vars {
            if let Var::Role(r, _) = v {
                out.push(r);
            }
        }
        self.visit_regions(&mut |r| {
            out.push(r.road);
            out.push(r.centre);
        });
    }

    /// Every variable of the formula, appended to `out`.
    pub fn visit_vars(&self, out: &mut Vec<Var>) {
        match self {
            Formula::Const(_) => {}
            Formula::Bool(v) => out.push(*v),
            Formula::Cmp(a, _, b) => {
                a.vars(out);
                b.vars(out);
            }
            Formula::Count(r, _, _) => {
                if let Some(w) = &r.within {
                    w.vars(out);
                }
            }
            Formula::Not(f) => f.visit_vars(out),
            Formula::And(fs) | Formula::Or(fs) => fs.iter().for_each(|f| f.visit_vars(out)),
            Formula::Implies(a, b) => {
                a.visit_vars(out);
                b.visit_vars(out);
            }
        }
    }

    /// Call `f` on every region the formula counts in.
    pub fn visit_regions(&self, f: &mut dyn FnMut(&Region)) {
        match self {
            Formula::Count(r, _, _) => f(r),
            Formula::Not(g) => g.visit_regions(f),
            Formula::And(gs) | Formula::Or(gs) => gs.iter().for_each(|g| g.visit_regions(f)),
            Formula::Implies(a, b) => {
                a.visit_regions(f);
                b.visit_regions(f);
            }
            _ => {}
        }
    }
}

// ---- printing in the paper's notation ----

impl Model {
    /// A variable as written: `ego.pos.x`.
    pub fn var_name(&self, v: &Var) -> String {
        let (prefix, class, field) = match v {
            Var::Role(r, f) => (
                format!("{}.", self.roles[r.0].name),
                self.roles[r.0].class,
                f,
            ),
            Var::This(c, f) => (String::new(), *c, f),
            Var::Bound(c, f) => ("c.".to_string(), *c, f),
        };
        let attr = self
            .classes
            .get(class.0)
            .and_then(|c| c.attrs.get(field.attr.0))
            .map_or("?", |a| a.name.as_str());
        let comp = match field.comp {
            Comp::Whole => "",
            Comp::X => ".x",
            Comp::Y => ".y",
        };
        format!("{prefix}{attr}{comp}")
    }

    /// A term as written, parameters by name.
    pub fn term_to_string(&self, t: &Term) -> String {
        self.term_prec(t, 0)
    }

    fn term_prec(&self, t: &Term, prec: u8) -> String {
        let (s, p) = match t {
            Term::Num(n) => (fmt_num(*n), 3),
            Term::Param(p) => (self.params[p.0].name.clone(), 3),
            Term::Var(v) => (self.var_name(v), 3),
            Term::Neg(a) => (format!("−{}", self.term_prec(a, 3)), 2),
            Term::Add(a, b) => (
                format!("{} + {}", self.term_prec(a, 0), self.term_prec(b, 1)),
                0,
            ),
            Term::Sub(a, b) => (
                format!("{} − {}", self.term_prec(a, 0), self.term_prec(b, 1)),
                0,
            ),
            Term::Mul(a, b) => (
                format!("{} · {}", self.term_prec(a, 1), self.term_prec(b, 2)),
                1,
            ),
            Term::Div(a, b) => (
                format!("{} / {}", self.term_prec(a, 1), self.term_prec(b, 2)),
                1,
            ),
        };
        if p < prec {
            format!("({s})")
        } else {
            s
        }
    }

    /// A formula in the paper's notation (∧, ∨, ¬, ∅).
    pub fn formula_to_string(&self, f: &Formula) -> String {
        self.formula_prec(f, 0)
    }

    fn formula_prec(&self, f: &Formula, prec: u8) -> String {
        let (s, p) = match f {
            Formula::Const(b) => ((if *b { "⊤" } else { "⊥" }).to_string(), 4),
            // The paper writes boolean attributes as `ego.indicators_left = 1`.
            Formula::Bool(v) => (format!("{} = 1", self.var_name(v)), 3),
            Formula::Not(inner) if matches!(**inner, Formula::Bool(_)) => {
                let Formula::Bool(v) = &**inner else {
                    unreachable!()
                };
                (format!("{} = 0", self.var_name(v)), 3)
            }
            Formula::Cmp(a, op, b) => (
                format!(
                    "{} {} {}",
                    self.term_to_string(a),
                    op.symbol(),
                    self.term_to_string(b)
                ),
                3,
            ),
            Formula::Count(r, op, n) => (self.count_to_string(r, *op, *n), 3),
            Formula::Not(g) => (format!("¬{}", self.formula_prec(g, 4)), 4),
            Formula::And(gs) => (
                gs.iter()
                    .map(|g| self.formula_prec(g, 2))
                    .collect::<Vec<_>>()
                    .join(" ∧ "),
                2,
            ),
            Formula::Or(gs) => (
                gs.iter()
                    .map(|g| self.formula_prec(g, 1))
                    .collect::<Vec<_>>()
                    .join(" ∨ "),
                1,
            ),
            Formula::Implies(a, b) => (
                format!("{} → {}", self.formula_prec(a, 1), self.formula_prec(b, 0)),
                0,
            ),
        };
        if p < prec {
            format!("({s})")
        } else {
            s
        }
    }

    fn count_to_string(&self, r: &Region, op: CmpOp, n: u32) -> String {
        let centre = &self.roles[r.centre.0].name;
        let rhs = if n == 0 && matches!(op, CmpOp::Eq | CmpOp::Ne) {
            "∅".to_string()
        } else {
            n.to_string()
        };
        if let Some((func, arg)) = &r.via {
            return format!("{centre}.{func}({arg}) {} {rhs}", op.symbol());
        }
        let road = &self.roles[r.road.0];
        let line = |f: &Field| {
            self.classes[road.class.0]
                .attrs
                .get(f.attr.0)
                .map_or("?", |a| a.name.as_str())
                .to_string()
        };
        let anchor = self.classes[r.class.0]
            .attrs
            .get(r.anchor.0)
            .map_or("pos", |a| a.name.as_str());
        let mut cond = format!(
            "{rd}.{lo} < c.{anchor}.y < {rd}.{hi}",
            rd = road.name,
            lo = line(&r.lo),
            hi = line(&r.hi)
        );
        if let Some(w) = &r.within {
            cond.push_str(&format!(
                " ∧ |c.{anchor}.x − {centre}.{anchor}.x| ≤ {}",
                self.term_to_string(w)
            ));
        }
        format!(
            "|{{c : {} | c ≠ {centre} ∧ {cond}}}| {} {rhs}",
            self.classes[r.class.0].name,
            op.symbol()
        )
    }
}

/// Numbers print without a trailing `.0`: `25`, `0.5`.
pub fn fmt_num(n: f64) -> String {
    if n.fract() == 0.0 && n.abs() < 1e15 {
        format!("{}", n as i64)
    } else {
        format!("{n}")
    }
}

impl Model {
    /// A node's formula with one clause per line, as the paper's annex prints it.
    pub fn node_to_lines(&self, node: crate::NodeId) -> Vec<String> {
        let n = &self.nodes[node.0];
        let mut lines: Vec<String> = n
            .elements
            .iter()
            .map(|e| self.formula_prec(&e.clause, 2))
            .collect();
        if lines.is_empty() {
            lines.push("⊤".into());
        }
        for l in lines.iter_mut().skip(1) {
            *l = format!("∧ {l}");
        }
        if n.min_duration > 0.0 {
            lines[0] = format!("[≥ {} s] {}", fmt_num(n.min_duration), lines[0]);
        }
        lines
    }

    /// A chart in the paper's notation: nodes separated by `;`, and `alt(… | …)`,
    /// `par(… ∥ …)`, `¬(…)` for the other operators; one clause per line.
    pub fn chart_to_lines(&self, chart: &crate::Chart) -> Vec<String> {
        use crate::Chart;
        let join = |parts: &[Chart], sep: &str, open: &str| -> Vec<String> {
            let mut out = Vec::new();
            for (i, p) in parts.iter().enumerate() {
                let mut sub = self.chart_to_lines(p);
                if i + 1 < parts.len() {
                    if let Some(last) = sub.last_mut() {
                        last.push_str(sep);
                    }
                }
                out.extend(sub);
            }
            if !open.is_empty() {
                if let Some(first) = out.first_mut() {
                    *first = format!("{open}({first}");
                }
                if let Some(last) = out.last_mut() {
                    last.push(')');
                }
            }
            out
        };
        match chart {
            Chart::Node(n) => self.node_to_lines(*n),
            Chart::Seq(parts) => join(parts, ";", ""),
            Chart::Alt(parts) => join(parts, " |", "alt"),
            Chart::Par(parts) => join(parts, " ∥", "par"),
            Chart::Not(c) => join(std::slice::from_ref(&**c), "", "¬"),
        }
    }
}

impl Model {
    /// Which explanations list a manoeuvre, and as what.
    pub fn roles_of_manoeuvre(&self, m: crate::ManoeuvreId) -> Vec<(&str, &'static str)> {
        let mut out = Vec::new();
        for e in &self.explanations {
            if e.expectable.contains(&m) {
                out.push((e.name.as_str(), "expectable"));
            }
            if e.unexpectable.contains(&m) {
                out.push((e.name.as_str(), "unexpectable"));
            }
        }
        out
    }

    fn node_json(
        &self,
        node: crate::NodeId,
        file: &tscx_reporting::SourceFile,
    ) -> serde_json::Value {
        let n = &self.nodes[node.0];
        let clauses: Vec<serde_json::Value> = n
            .elements
            .iter()
            .map(|e| {
                let lc = file.line_col(e.span.start);
                serde_json::json!({
                    "element": e.kind.name(),
                    "formula": self.formula_to_string(&e.clause),
                    "span": {"line": lc.line, "col": lc.col, "start": e.span.start, "end": e.span.end},
                })
            })
            .collect();
        serde_json::json!({
            "name": n.name,
            "formula": self.formula_to_string(&n.formula()),
            "min_duration": n.min_duration,
            "clauses": clauses,
        })
    }

    fn chart_json(&self, c: &crate::Chart, file: &tscx_reporting::SourceFile) -> serde_json::Value {
        use crate::Chart;
        let list = |cs: &[Chart]| -> Vec<serde_json::Value> {
            cs.iter().map(|c| self.chart_json(c, file)).collect()
        };
        match c {
            Chart::Node(n) => serde_json::json!({"node": self.node_json(*n, file)}),
            Chart::Seq(cs) => serde_json::json!({"seq": list(cs)}),
            Chart::Alt(cs) => serde_json::json!({"alt": list(cs)}),
            Chart::Par(cs) => serde_json::json!({"par": list(cs)}),
            Chart::Not(c) => serde_json::json!({"not": self.chart_json(c, file)}),
        }
    }

    /// Every context and manoeuvre as data: formula text, and each clause with the
    /// element it came from and its source position.
    pub fn formulas_json(&self, file: &tscx_reporting::SourceFile) -> serde_json::Value {
        let contexts: Vec<serde_json::Value> = self
            .situations
            .iter()
            .enumerate()
            .map(|(i, s)| {
                let of: Vec<&str> = self
                    .explanations
                    .iter()
                    .filter(|e| e.context.0 == i)
                    .map(|e| e.name.as_str())
                    .collect();
                let mut v = self.node_json(s.node, file);
                v["name"] = s.name.clone().into();
                v["description"] = s.description.clone().into();
                v["explanations"] = of.into();
                v
            })
            .collect();
        let manoeuvres: Vec<serde_json::Value> = self
            .manoeuvres
            .iter()
            .enumerate()
            .map(|(i, m)| {
                let of: Vec<serde_json::Value> = self
                    .roles_of_manoeuvre(crate::ManoeuvreId(i))
                    .into_iter()
                    .map(|(e, k)| serde_json::json!({"explanation": e, "kind": k}))
                    .collect();
                serde_json::json!({
                    "name": m.name,
                    "description": m.description,
                    "explanations": of,
                    "formula": self.chart_to_lines(&m.chart).join(" "),
                    "chart": self.chart_json(&m.chart, file),
                })
            })
            .collect();
        serde_json::json!({"contexts": contexts, "manoeuvres": manoeuvres})
    }
}

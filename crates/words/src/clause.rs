//! A node's elements and a raw clause's formula as main clauses: "our car is at most
//! 25 m behind the other car", "unser Auto ist höchstens 25 m hinter dem anderen Auto".
//! Every clause has a verb; no formula, operator or field path reaches the words; a
//! parameter is its value (for a passenger) or its name with its value (for an
//! engineer).

use tscx_model::formula::{fmt_num, CmpOp, Comp, Field, Formula, LinExpr, Term, Var};
use tscx_model::{ClassId, Element, ElementKind, RoleId};
use tscx_syntax::ast::{OrderRel, SpeedRel};

use crate::names::{noun, Case};
use crate::{Audience, Lang, Words};

/// A quantity's unit, for showing values in the reader's terms.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum Unit {
    Metres,
    Speed,
    Angle,
    Turn,
    Seconds,
    None,
}

impl Unit {
    fn of(unit: Option<&str>) -> Unit {
        match unit.map(str::trim) {
            Some("m") | Some("km") | Some("nmi") => Unit::Metres,
            Some("m/s") | Some("km/h") | Some("kn") | Some("mph") => Unit::Speed,
            Some("rad") | Some("deg") | Some("°") => Unit::Angle,
            Some("rad/s") | Some("deg/s") => Unit::Turn,
            Some("s") | Some("ms") | Some("min") => Unit::Seconds,
            _ => Unit::None,
        }
    }
}

impl Words<'_> {
    fn name(&self, r: RoleId, case: Case) -> String {
        self.names.get(r).form(self.lang, case)
    }

    pub(crate) fn at_sea(&self) -> bool {
        noun(&self.model.classes[self.model.roles[0].class.0].name).en == "ship"
    }

    /// A number in the reader's language: a decimal comma in German, at most three
    /// significant decimals.
    pub(crate) fn number(&self, x: f64) -> String {
        let r = if x.abs() >= 100.0 {
            x.round()
        } else if x.abs() >= 10.0 {
            (x * 10.0).round() / 10.0
        } else {
            (x * 1000.0).round() / 1000.0
        };
        let s = fmt_num(r);
        match self.lang {
            Lang::En => s,
            Lang::De => s.replace('.', ","),
        }
    }

    /// A value in SI units, shown in the passenger's unit: km/h (knots at sea), degrees.
    pub(crate) fn value(&self, si: f64, unit: Unit) -> String {
        let engineer = self.audience != Audience::Passenger;
        match unit {
            Unit::Metres => format!("{} m", self.number(si)),
            Unit::Speed if engineer => format!("{} m/s", self.number(si)),
            Unit::Speed if self.at_sea() => format!("{} kn", self.number(si * 3600.0 / 1852.0)),
            Unit::Speed => format!("{} km/h", self.number(si * 3.6)),
            Unit::Angle if engineer => format!("{} rad", self.number(si)),
            Unit::Angle => format!("{}°", self.number(si.to_degrees())),
            Unit::Turn if engineer => format!("{} rad/s", self.number(si)),
            Unit::Turn => format!("{}°/s", self.number(si.to_degrees())),
            Unit::Seconds => format!("{} s", self.number(si)),
            Unit::None => self.number(si),
        }
    }

    /// A constant term: a number, or a parameter (by value for a passenger, by name and
    /// value for an engineer).
    fn constant(&self, t: &Term, unit: Unit) -> String {
        let v = t.linearize(&self.model.param_values()).constant;
        match (t, self.audience) {
            (Term::Param(p), Audience::Engineer | Audience::Assessor) => {
                format!("{} ({})", self.model.params[p.0].name, self.value(v, unit))
            }
            _ => self.value(v, unit),
        }
    }

    fn lane(&self, name: &str, case: Case) -> String {
        let de = match name {
            "right" => Some("recht"),
            "left" => Some("link"),
            "middle" | "centre" | "center" => Some("mittler"),
            _ => None,
        };
        match (self.lang, de) {
            (Lang::En, _) => format!("the {name} lane"),
            (Lang::De, Some(a)) => match case {
                Case::Acc => format!("die {a}e Spur"),
                _ => format!("der {a}en Spur"),
            },
            (Lang::De, None) => match case {
                Case::Acc => format!("die Spur „{name}“"),
                _ => format!("der Spur „{name}“"),
            },
        }
    }

    pub(crate) fn lanes(&self, from: &str, to: &str, case: Case) -> String {
        if from == to {
            self.lane(from, case)
        } else {
            match self.lang {
                Lang::En => format!("{} or {}", self.lane(from, case), self.lane(to, case)),
                Lang::De => format!("{} oder {}", self.lane(from, case), self.lane(to, case)),
            }
        }
    }

    /// The lane lines of a road class, named by the lanes they bound.
    fn line(&self, class: ClassId, attr: usize, case: Case) -> String {
        let c = &self.model.classes[class.0];
        let below: Vec<&str> = c
            .lanes
            .iter()
            .filter(|l| l.hi.0 == attr)
            .map(|l| l.name.as_str())
            .collect();
        let above: Vec<&str> = c
            .lanes
            .iter()
            .filter(|l| l.lo.0 == attr)
            .map(|l| l.name.as_str())
            .collect();
        let de_dat = |s: &str| self.lane(s, Case::Dat);
        match (self.lang, below.first(), above.first()) {
            (Lang::En, Some(b), Some(a)) => format!("the line between the {b} and the {a} lane"),
            (Lang::En, None, Some(_)) => "the right edge of the road".into(),
            (Lang::En, Some(_), None) => "the left edge of the road".into(),
            (Lang::De, Some(b), Some(a)) => {
                let det = if case == Case::Dat { "der" } else { "die" };
                format!("{det} Linie zwischen {} und {}", de_dat(b), de_dat(a))
            }
            (Lang::De, None, Some(_)) => if case == Case::Dat {
                "dem rechten Fahrbahnrand"
            } else {
                "der rechte Fahrbahnrand"
            }
            .into(),
            (Lang::De, Some(_), None) => if case == Case::Dat {
                "dem linken Fahrbahnrand"
            } else {
                "der linke Fahrbahnrand"
            }
            .into(),
            (_, None, None) => {
                let name = &c.attrs[attr].name;
                match self.lang {
                    Lang::En => format!("the {} line", attr_words(name)),
                    Lang::De => format!(
                        "{} Linie „{name}“",
                        if case == Case::Dat { "der" } else { "die" }
                    ),
                }
            }
        }
    }

    /// One element as a main clause, without its full stop.
    pub fn element(&self, e: &Element) -> String {
        let en = self.lang == Lang::En;
        match &e.kind {
            ElementKind::In {
                object, from, to, ..
            } => {
                let o = self.name(*object, Case::Nom);
                if en {
                    format!("{o} is in {}", self.lanes(from, to, Case::Dat))
                } else {
                    format!("{o} fährt auf {}", self.lanes(from, to, Case::Dat))
                }
            }
            ElementKind::Order { a, rel, b } => {
                let x = self.name(*a, Case::Nom);
                let (en_rel, de_rel) = match rel {
                    OrderRel::Behind => ("behind", "hinter"),
                    OrderRel::Ahead => ("ahead of", "vor"),
                    OrderRel::NotBehind => ("level with or ahead of", "gleichauf mit oder vor"),
                    OrderRel::NotAhead => ("behind or level with", "hinter oder gleichauf mit"),
                };
                if en {
                    format!("{x} is {en_rel} {}", self.name(*b, Case::Nom))
                } else {
                    format!("{x} ist {de_rel} {}", self.name(*b, Case::Dat))
                }
            }
            ElementKind::Distance { a, b, op, bound } => {
                let d = self.constant(bound, Unit::Metres);
                let x = self.name(*a, Case::Nom);
                let q = self.quantity(*op);
                if en {
                    format!("{x} is {q} {d} behind {}", self.name(*b, Case::Nom))
                } else {
                    format!("{x} ist {q} {d} hinter {}", self.name(*b, Case::Dat))
                }
            }
            ElementKind::Speed { a, rel, b } => {
                let x = self.name(*a, Case::Nom);
                let y = self.name(*b, Case::Nom);
                let (en_rel, de_rel) = match rel {
                    SpeedRel::Faster => ("faster than", "schneller als"),
                    SpeedRel::Slower => ("slower than", "langsamer als"),
                    SpeedRel::NotFaster => ("not faster than", "nicht schneller als"),
                    SpeedRel::NotSlower => ("not slower than", "nicht langsamer als"),
                };
                if en {
                    format!("{x} is {en_rel} {y}")
                } else {
                    format!("{x} ist {de_rel} {y}")
                }
            }
            ElementKind::Nowhere(r) => {
                let n = noun(&self.model.classes[r.class.0].name);
                let lanes = self.lanes(&r.lanes.0, &r.lanes.1, Case::Dat);
                let within = r.within.as_ref().map(|w| self.constant(w, Unit::Metres));
                let centre = |case| self.name(r.centre, case);
                let none = n.none(self.lang);
                match (en, within) {
                    (true, Some(w)) => {
                        format!("{none} is in {lanes} within {w} of {}", centre(Case::Nom))
                    }
                    (true, None) => format!("{none} is in {lanes}"),
                    (false, Some(w)) => {
                        format!(
                            "im Umkreis von {w} um {} ist {none} auf {lanes}",
                            centre(Case::Acc)
                        )
                    }
                    (false, None) => format!("auf {lanes} ist {none}"),
                }
            }
            ElementKind::Attribute | ElementKind::Raw => self.formula(&e.clause),
        }
    }

    /// "at most", "höchstens": how a quantity compares with a bound.
    pub(crate) fn quantity(&self, op: CmpOp) -> &'static str {
        match (self.lang, op) {
            (Lang::En, CmpOp::Le) => "at most",
            (Lang::En, CmpOp::Lt) => "less than",
            (Lang::En, CmpOp::Ge) => "at least",
            (Lang::En, CmpOp::Gt) => "more than",
            (Lang::En, CmpOp::Eq) => "exactly",
            (Lang::En, CmpOp::Ne) => "not exactly",
            (Lang::De, CmpOp::Le) => "höchstens",
            (Lang::De, CmpOp::Lt) => "weniger als",
            (Lang::De, CmpOp::Ge) => "mindestens",
            (Lang::De, CmpOp::Gt) => "mehr als",
            (Lang::De, CmpOp::Eq) => "genau",
            (Lang::De, CmpOp::Ne) => "nicht genau",
        }
    }

    fn role_of(v: &Var) -> Option<(RoleId, Field)> {
        match v {
            Var::Role(r, f) => Some((*r, *f)),
            _ => None,
        }
    }

    fn attr_name(&self, r: RoleId, f: Field) -> &str {
        let class = &self.model.classes[self.model.roles[r.0].class.0];
        class
            .attrs
            .get(f.attr.0)
            .map_or("value", |a| a.name.as_str())
    }

    fn unit_of(&self, v: &Var) -> Unit {
        let (class, field) = match v {
            Var::Role(r, f) => (self.model.roles[r.0].class, *f),
            Var::This(c, f) | Var::Bound(c, f) => (*c, *f),
        };
        let a = self.model.classes[class.0].attrs.get(field.attr.0);
        Unit::of(a.and_then(|a| a.unit.as_deref()))
    }

    /// "the speed of our car", "die Geschwindigkeit unseres Autos" (as "von" + dative).
    fn quantity_of(&self, v: &Var) -> String {
        let Some((r, f)) = Self::role_of(v) else {
            return match self.lang {
                Lang::En => "a value of the object".into(),
                Lang::De => "ein Wert des Objekts".into(),
            };
        };
        let attr = self.attr_name(r, f);
        let sea = self.at_sea();
        let (en, de) = match (attr, f.comp) {
            (_, Comp::X) if sea => ("the distance ahead of", "der Abstand voraus"),
            (_, Comp::Y) if sea => ("the distance to port of", "der Abstand nach Backbord"),
            (_, Comp::X) => (
                "the position along the road of",
                "die Position entlang der Straße",
            ),
            (_, Comp::Y) => ("the lateral position of", "die seitliche Position"),
            ("v" | "speed", _) => ("the speed of", "die Geschwindigkeit"),
            ("course" | "heading", _) => ("the course of", "der Kurs"),
            ("turn" | "yaw_rate", _) => ("the rate of turn of", "die Drehrate"),
            ("a" | "acc" | "acceleration", _) => ("the acceleration of", "die Beschleunigung"),
            _ => ("", ""),
        };
        let class = self.model.roles[r.0].class;
        let is_line = !self.model.classes[class.0].lanes.is_empty() && f.comp == Comp::Whole;
        if is_line {
            return self.line(class, f.attr.0, Case::Nom);
        }
        match self.lang {
            Lang::En if en.is_empty() => {
                format!("the {} of {}", anchor_words(attr), self.name(r, Case::Nom))
            }
            Lang::En => format!("{en} {}", self.name(r, Case::Nom)),
            Lang::De if de.is_empty() => match anchor_words(attr).as_str() {
                "start" => format!("der Anfang {}", self.name(r, Case::Gen)),
                "end" => format!("das Ende {}", self.name(r, Case::Gen)),
                w => format!("der Wert „{w}“ {}", self.name(r, Case::Gen)),
            },
            Lang::De => format!("{de} {}", self.name(r, Case::Gen)),
        }
    }

    /// A linear expression in words, its constant in `unit`.
    fn expr(&self, e: &LinExpr, unit: Unit) -> String {
        let mut parts: Vec<String> = Vec::new();
        for (i, (c, v)) in e.terms.iter().enumerate() {
            let q = self.quantity_of(v);
            let mag = c.abs();
            let scaled = if (mag - 1.0).abs() < 1e-12 {
                q
            } else {
                match self.lang {
                    Lang::En => format!("{} times {q}", self.number(mag)),
                    Lang::De => format!("{}-mal {q}", self.number(mag)),
                }
            };
            let sign = match (i, *c < 0.0, self.lang) {
                (0, true, Lang::En) => "minus ",
                (0, true, Lang::De) => "minus ",
                (0, false, _) => "",
                (_, true, Lang::En) => " minus ",
                (_, true, Lang::De) => " minus ",
                (_, false, Lang::En) => " plus ",
                (_, false, Lang::De) => " plus ",
            };
            parts.push(format!("{sign}{scaled}"));
        }
        if e.constant != 0.0 || parts.is_empty() {
            let v = self.value(e.constant.abs(), unit);
            let sign = match (parts.is_empty(), e.constant < 0.0) {
                (true, true) => "minus ",
                (true, false) => "",
                (false, true) => " minus ",
                (false, false) => " plus ",
            };
            parts.push(format!("{sign}{v}"));
        }
        parts.concat()
    }

    /// A comparison as a clause: patterns people say (who is behind whom, by how much;
    /// who is faster; which side of a line), the quantities named otherwise.
    fn comparison(&self, a: &Term, op: CmpOp, b: &Term) -> String {
        let params = self.model.param_values();
        let (la, lb) = (a.linearize(&params), b.linearize(&params));
        // lhs − rhs op 0.
        let mut diff = la.clone();
        for (c, v) in &lb.terms {
            match diff.terms.iter_mut().find(|(_, w)| w == v) {
                Some((d, _)) => *d -= c,
                None => diff.terms.push((-c, *v)),
            }
        }
        diff.terms.retain(|(c, _)| c.abs() > 1e-12);
        diff.constant -= lb.constant;
        let unit = (la.terms.iter().chain(&lb.terms))
            .map(|(_, v)| self.unit_of(v))
            .next()
            .unwrap_or(Unit::None);
        // Two objects, the same quantity, unit coefficients: x_a − x_b op −k.
        if let [(c1, v1), (c2, v2)] = diff.terms.as_slice() {
            if (c1 + c2).abs() < 1e-12 && (c1.abs() - 1.0).abs() < 1e-12 {
                if let (Some((r1, f1)), Some((r2, f2))) = (Self::role_of(v1), Self::role_of(v2)) {
                    if f1 == f2 {
                        // Normalise to x_p − x_q op k with p the positive side.
                        let (p, q, k, op) = if *c1 > 0.0 {
                            (r1, r2, -diff.constant, op)
                        } else {
                            (r2, r1, diff.constant, op.flip())
                        };
                        if let Some(s) = self.difference(p, q, f1, op, k, unit) {
                            return s;
                        }
                    }
                }
            }
        }
        // Our position against another object's anchor (where a crossing begins).
        if let [(c1, v1), (c2, v2)] = diff.terms.as_slice() {
            if (c1 + c2).abs() < 1e-12 && (c1.abs() - 1.0).abs() < 1e-12 {
                if let Some(s) = self.against_anchor(v1, *c1, v2, op, diff.constant) {
                    return s;
                }
            }
        }
        // One quantity against a constant.
        if let [(c, v)] = diff.terms.as_slice() {
            let k = -diff.constant / c;
            let op = if *c > 0.0 { op } else { op.flip() };
            let q = self.quantity_of(v);
            return self.compare(&q, op, &self.value(k, unit));
        }
        let lhs = self.expr(&la, unit);
        let rhs = self.expr(&lb, unit);
        self.compare(&lhs, op, &rhs)
    }

    /// `x_p − x_q op k` for a position, a speed or another quantity.
    fn difference(
        &self,
        p: RoleId,
        q: RoleId,
        f: Field,
        op: CmpOp,
        k: f64,
        unit: Unit,
    ) -> Option<String> {
        let attr = self.attr_name(p, f);
        let en = self.lang == Lang::En;
        let (ahead_en, ahead_de, behind_en, behind_de) = match (f.comp, attr) {
            (Comp::X, _) => ("ahead of", "vor", "behind", "hinter"),
            (Comp::Y, _) => (
                "to the left of",
                "links von",
                "to the right of",
                "rechts von",
            ),
            (_, "v" | "speed") => (
                "faster than",
                "schneller als",
                "slower than",
                "langsamer als",
            ),
            _ => return None,
        };
        let speed = f.comp == Comp::Whole;
        // x_p − x_q op k: with k ≥ 0, p is (op) k ahead of q; with k < 0, q is ahead.
        let (subject, object, op, k, rel_en, rel_de) = if k >= 0.0 {
            (p, q, op, k, ahead_en, ahead_de)
        } else {
            // x_q − x_p (flip op) −k
            (p, q, op, -k, behind_en, behind_de)
        };
        // With k < 0 "x_p − x_q ≥ −k'" means p is at most k' behind q: the bound turns.
        let op = if rel_en == behind_en {
            match op {
                CmpOp::Ge => CmpOp::Le,
                CmpOp::Gt => CmpOp::Lt,
                CmpOp::Le => CmpOp::Ge,
                CmpOp::Lt => CmpOp::Gt,
                o => o,
            }
        } else {
            op
        };
        let x = self.name(subject, Case::Nom);
        let v = self.value(k, unit);
        if k == 0.0 {
            let (e, d) = match op {
                CmpOp::Gt => (rel_en.to_string(), rel_de.to_string()),
                CmpOp::Ge => (
                    format!("level with or {rel_en}"),
                    format!("gleichauf mit oder {rel_de}"),
                ),
                CmpOp::Lt => (behind_en.to_string(), behind_de.to_string()),
                CmpOp::Le => (
                    format!("level with or {behind_en}"),
                    format!("gleichauf mit oder {behind_de}"),
                ),
                CmpOp::Eq => ("level with".to_string(), "gleichauf mit".to_string()),
                CmpOp::Ne => (
                    "not level with".to_string(),
                    "nicht gleichauf mit".to_string(),
                ),
            };
            return Some(if en {
                format!("{x} is {e} {}", self.name(object, Case::Nom))
            } else if speed {
                format!("{x} ist {d} {}", self.name(object, Case::Nom))
            } else {
                format!("{x} ist {d} {}", self.name(object, Case::Dat))
            });
        }
        let qty = self.quantity(op);
        Some(if en {
            format!("{x} is {qty} {v} {rel_en} {}", self.name(object, Case::Nom))
        } else if speed {
            format!(
                "{x} ist {qty} {v} {rel_de} {}",
                self.name(object, Case::Nom)
            )
        } else {
            format!(
                "{x} ist {qty} {v} {rel_de} {}",
                self.name(object, Case::Dat)
            )
        })
    }

    /// `c1·v1 − c1·v2 + k op 0` where one variable is an object's position along the road
    /// and the other an anchor of an object without lanes (a crossing's start):
    /// "our car is less than 80 m before the start of the crossing".
    fn against_anchor(&self, v1: &Var, c1: f64, v2: &Var, op: CmpOp, k: f64) -> Option<String> {
        let kind = |v: &Var| -> Option<(RoleId, Field, bool)> {
            let (r, f) = Self::role_of(v)?;
            let class = &self.model.classes[self.model.roles[r.0].class.0];
            let anchor = f.comp == Comp::Whole
                && class.lanes.is_empty()
                && Unit::of(class.attrs.get(f.attr.0)?.unit.as_deref()) == Unit::Metres;
            Some((r, f, anchor))
        };
        let (a, b) = (kind(v1)?, kind(v2)?);
        // (object, anchor, sign of the object's position in the difference)
        let (obj, anc, sign) = match (
            a.1.comp == Comp::X && !a.2,
            b.2,
            b.1.comp == Comp::X && !b.2,
            a.2,
        ) {
            (true, true, _, _) => ((a.0, a.1), (b.0, b.1), c1),
            (_, _, true, true) => ((b.0, b.1), (a.0, a.1), -c1),
            _ => return None,
        };
        // sign·(x_obj − x_anc) + k op 0  ⇒  x_obj − x_anc op' −k/sign
        let (op, bound) = if sign > 0.0 { (op, -k) } else { (op.flip(), k) };
        let attr = self.attr_name(anc.0, anc.1);
        let words = anchor_words(attr);
        let place = |case: Case| match self.lang {
            Lang::En => format!("the {words} of {}", self.name(anc.0, Case::Nom)),
            Lang::De => {
                let (det, n) = match (words.as_str(), case) {
                    ("start", Case::Dat) => ("dem", "Anfang"),
                    ("start", _) => ("den", "Anfang"),
                    ("end", _) => ("dem", "Ende"),
                    (_, _) => ("dem", "Punkt"),
                };
                format!("{det} {n} {}", self.name(anc.0, Case::Gen))
            }
        };
        let x = self.name(obj.0, Case::Nom);
        let en = self.lang == Lang::En;
        // x_obj − x_anc op bound: positive is past the anchor.
        Some(if bound == 0.0 {
            match (op, en) {
                (CmpOp::Lt, true) => format!("{x} is before {}", place(Case::Nom)),
                (CmpOp::Le, true) => format!("{x} is before or at {}", place(Case::Nom)),
                (CmpOp::Gt, true) => format!("{x} is past {}", place(Case::Nom)),
                (CmpOp::Ge, true) => format!("{x} is at or past {}", place(Case::Nom)),
                (CmpOp::Lt | CmpOp::Le, false) => format!("{x} ist vor {}", place(Case::Dat)),
                (CmpOp::Gt | CmpOp::Ge, false) => format!("{x} ist hinter {}", place(Case::Dat)),
                _ => return None,
            }
        } else if bound < 0.0 {
            // x_anc − x_obj op' −bound: "less than 80 m before".
            let q = self.quantity(op.flip());
            let d = self.value(-bound, Unit::Metres);
            if en {
                format!("{x} is {q} {d} before {}", place(Case::Nom))
            } else {
                format!("{x} ist {q} {d} vor {}", place(Case::Dat))
            }
        } else {
            let q = self.quantity(op);
            let d = self.value(bound, Unit::Metres);
            if en {
                format!("{x} is {q} {d} past {}", place(Case::Nom))
            } else {
                format!("{x} ist {q} {d} hinter {}", place(Case::Dat))
            }
        })
    }

    fn compare(&self, lhs: &str, op: CmpOp, rhs: &str) -> String {
        let w = match (self.lang, op) {
            (Lang::En, CmpOp::Le) => "is at most",
            (Lang::En, CmpOp::Lt) => "is less than",
            (Lang::En, CmpOp::Ge) => "is at least",
            (Lang::En, CmpOp::Gt) => "is more than",
            (Lang::En, CmpOp::Eq) => "equals",
            (Lang::En, CmpOp::Ne) => "differs from",
            (Lang::De, CmpOp::Le) => "ist höchstens",
            (Lang::De, CmpOp::Lt) => "ist kleiner als",
            (Lang::De, CmpOp::Ge) => "ist mindestens",
            (Lang::De, CmpOp::Gt) => "ist größer als",
            (Lang::De, CmpOp::Eq) => "ist gleich",
            (Lang::De, CmpOp::Ne) => "ist ungleich",
        };
        format!("{lhs} {w} {rhs}")
    }

    /// A boolean attribute: indicators are said as people say them.
    fn flag(&self, v: &Var, on: bool) -> String {
        let Some((r, f)) = Self::role_of(v) else {
            return match (self.lang, on) {
                (Lang::En, true) => "a signal of the object is on".into(),
                (Lang::En, false) => "a signal of the object is off".into(),
                (Lang::De, true) => "ein Signal des Objekts ist an".into(),
                (Lang::De, false) => "ein Signal des Objekts ist aus".into(),
            };
        };
        let attr = self.attr_name(r, f);
        let x = self.name(r, Case::Nom);
        for (side, de) in [("left", "links"), ("right", "rechts")] {
            if attr == format!("indicators_{side}") || attr == format!("indicator_{side}") {
                return match (self.lang, on) {
                    (Lang::En, true) => format!("{x} indicates {side}"),
                    (Lang::En, false) => format!("{x} does not indicate {side}"),
                    (Lang::De, true) => format!("{x} blinkt {de}"),
                    (Lang::De, false) => format!("{x} blinkt nicht {de}"),
                };
            }
        }
        let (en, de) = match attr {
            "siren" => ("siren", "das Martinshorn"),
            "blue_light" | "bluelight" => ("blue light", "das Blaulicht"),
            "brake" | "brakes" | "braking" => ("brake lights", "das Bremslicht"),
            "hazard" | "hazards" => ("hazard lights", "die Warnblinkanlage"),
            _ => ("", ""),
        };
        match self.lang {
            Lang::En => {
                let thing = if en.is_empty() {
                    attr_words(attr)
                } else {
                    en.to_string()
                };
                format!("the {thing} of {x} is {}", if on { "on" } else { "off" })
            }
            Lang::De => {
                let y = self.name(r, Case::Dat);
                let thing = if de.is_empty() {
                    format!("„{}“", attr_words(attr))
                } else {
                    de.to_string()
                };
                format!("bei {y} ist {thing} {}", if on { "an" } else { "aus" })
            }
        }
    }

    /// A formula as a clause.
    pub fn formula(&self, f: &Formula) -> String {
        let en = self.lang == Lang::En;
        match f {
            Formula::Const(true) => if en {
                "this always holds"
            } else {
                "das gilt immer"
            }
            .into(),
            Formula::Const(false) => if en {
                "this never holds"
            } else {
                "das gilt nie"
            }
            .into(),
            Formula::Bool(v) => self.flag(v, true),
            Formula::Not(g) => match &**g {
                Formula::Bool(v) => self.flag(v, false),
                g => {
                    if en {
                        format!("it is not the case that {}", self.formula(g))
                    } else {
                        format!("es gilt nicht: {}", self.formula(g))
                    }
                }
            },
            Formula::Cmp(a, op, b) => {
                if let Some(s) = self.lateral(a, *op, b) {
                    return s;
                }
                self.comparison(a, *op, b)
            }
            Formula::Count(r, op, n) => {
                let class = noun(&self.model.classes[r.class.0].name);
                let lanes = self.lanes(&r.lanes.0, &r.lanes.1, Case::Dat);
                let q = self.quantity(*op);
                if en {
                    format!("the number of {}s in {lanes} is {q} {n}", class.en)
                } else {
                    format!(
                        "die Anzahl der Objekte „{}“ auf {lanes} ist {q} {n}",
                        class.de
                    )
                }
            }
            Formula::And(gs) => self.join(gs, if en { "and" } else { "und" }),
            Formula::Or(gs) => self.join(gs, if en { "or" } else { "oder" }),
            Formula::Implies(a, b) => {
                if en {
                    format!("if {}, then {}", self.formula(a), self.formula(b))
                } else {
                    format!(
                        "wenn gilt: {}, dann gilt: {}",
                        self.formula(a),
                        self.formula(b)
                    )
                }
            }
        }
    }

    fn join(&self, parts: &[Formula], word: &str) -> String {
        let p: Vec<String> = parts.iter().map(|g| self.formula(g)).collect();
        join_list(&p, word)
    }

    /// An object's lateral position against a lane line: "right of the line between the
    /// right and the left lane".
    fn lateral(&self, a: &Term, op: CmpOp, b: &Term) -> Option<String> {
        let (Term::Var(x), Term::Var(y)) = (a, b) else {
            return None;
        };
        let side = |v: &Var| -> Option<(RoleId, bool)> {
            let (r, f) = Self::role_of(v)?;
            let class = self.model.roles[r.0].class;
            let line = !self.model.classes[class.0].lanes.is_empty() && f.comp == Comp::Whole;
            if f.comp == Comp::Y {
                Some((r, false))
            } else if line {
                Some((r, true))
            } else {
                None
            }
        };
        let ((p, p_line), (q, q_line)) = (side(x)?, side(y)?);
        let (obj, line_var, op) = match (p_line, q_line) {
            (false, true) => (p, y, op),
            (true, false) => (q, x, op.flip()),
            _ => return None,
        };
        let (_, lf) = Self::role_of(line_var)?;
        let lc = self.model.roles[Self::role_of(line_var)?.0 .0].class;
        let o = self.name(obj, Case::Nom);
        let right = matches!(op, CmpOp::Lt | CmpOp::Le);
        if !matches!(op, CmpOp::Lt | CmpOp::Le | CmpOp::Gt | CmpOp::Ge) {
            return None;
        }
        Some(match self.lang {
            Lang::En => format!(
                "{o} is {} of {}",
                if right { "right" } else { "left" },
                self.line(lc, lf.attr.0, Case::Nom)
            ),
            Lang::De => format!(
                "{o} ist {} von {}",
                if right { "rechts" } else { "links" },
                self.line(lc, lf.attr.0, Case::Dat)
            ),
        })
    }

    /// A node's elements as one clause list, and how long it must hold.
    pub fn node_clauses(&self, node: tscx_model::NodeId) -> Vec<String> {
        let n = &self.model.nodes[node.0];
        let mut out: Vec<String> = n.elements.iter().map(|e| self.element(e)).collect();
        if n.min_duration > 0.0 {
            let d = self.value(n.min_duration, Unit::Seconds);
            out.push(match self.lang {
                Lang::En => format!("this holds for at least {d}"),
                Lang::De => format!("das gilt mindestens {d} lang"),
            });
        }
        out
    }
}

/// "a, b and c".
pub(crate) fn join_list(parts: &[String], word: &str) -> String {
    match parts.len() {
        0 => String::new(),
        1 => parts[0].clone(),
        k => format!("{} {word} {}", parts[..k - 1].join(", "), parts[k - 1]),
    }
}

/// An attribute's name as words: `indicators_left` → "indicators left".
pub(crate) fn attr_words(name: &str) -> String {
    name.replace('_', " ")
}

/// An anchor of a class without lanes: `x0` is where the object begins along the road,
/// `x1` where it ends; other names are their words.
fn anchor_words(name: &str) -> String {
    let b = name.as_bytes();
    if b.len() == 2 && b[0].is_ascii_alphabetic() && (b[1] == b'0' || b[1] == b'1') {
        return if b[1] == b'0' { "start" } else { "end" }.into();
    }
    attr_words(name)
}

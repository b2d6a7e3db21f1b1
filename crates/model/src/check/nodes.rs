//! Nodes and their elements: somewhere- and nowhere-boxes, orderings, distance lines, velocity relations and the regions they cover.

use tscx_reporting::{unknown, Diagnostic, Span};
use tscx_syntax::ast::{self, CmpOp, OrderRel, SpeedRel};

use super::*;
use crate::formula::{Comp, Field, Formula, Region, Term, Var};
use crate::units::Dim;

impl<'a> Checker<'a> {
    pub(super) fn role_id(&mut self, id: &ast::Ident) -> Option<RoleId> {
        if let Some(r) = self.model.role(&id.name) {
            return Some(r);
        }
        let d = unknown(
            "unknown-role",
            id.span,
            "role",
            &id.name,
            self.model.roles.iter().map(|r| r.name.as_str()),
        );
        self.err(d.with_help_suffix(format!(
            "; roles are declared with `role {}: Class`",
            id.name
        )));
        None
    }

    pub(super) fn lane_of(&mut self, road: RoleId, lane: &ast::Ident) -> Option<usize> {
        let cid = self.model.roles[road.0].class;
        let class = &self.model.classes[cid.0];
        if let Some(i) = class.lanes.iter().position(|l| l.name == lane.name) {
            return Some(i);
        }
        if self.poisoned.contains(&cid) {
            return None;
        }
        let d = unknown(
            "unknown-lane",
            lane.span,
            "lane",
            &lane.name,
            class.lanes.iter().map(|l| l.name.as_str()),
        );
        let d = if class.lanes.is_empty() {
            let role = &self.model.roles[road.0].name;
            d.with_message(format!(
                "role `{role}` is a `{}`, which has no lanes",
                class.name
            ))
            .with_help(format!(
                "declare lanes in class `{}`, e.g. `lane right = yR .. yM`",
                class.name
            ))
        } else {
            d.with_message(format!("`{}` has no lane `{}`", class.name, lane.name))
        };
        self.err(d);
        None
    }

    /// The position attribute of a role's class: its first point anchor, else `pos`.
    pub(super) fn anchor(&mut self, role: RoleId, span: Span, what: &str) -> Option<AttrId> {
        let cid = self.model.roles[role.0].class;
        if self.poisoned.contains(&cid) {
            return None;
        }
        let class = &self.model.classes[cid.0];
        match self.model.position_anchor(cid) {
            Some(a) => Some(a),
            None => {
                let msg = format!(
                    "role `{}` is a `{}`, which has no position for {what}",
                    self.model.roles[role.0].name, class.name
                );
                self.err(
                    Diagnostic::error("attribute-not-in-class", span, msg).with_help(format!(
                    "give `{}` an attribute `pos: vec2` or a point anchor in the symbol dictionary",
                    class.name
                )),
                );
                None
            }
        }
    }

    pub(super) fn speed(&mut self, role: RoleId, span: Span) -> Option<Term> {
        let cid = self.model.roles[role.0].class;
        if self.poisoned.contains(&cid) {
            return None;
        }
        let class = &self.model.classes[cid.0];
        match class.attr("v") {
            Some(a) if matches!(class.attrs[a.0].ty, Type::Real | Type::Int) => {
                Some(Term::Var(Var::Role(
                    role,
                    Field {
                        attr: a,
                        comp: Comp::Whole,
                    },
                )))
            }
            _ => {
                let msg = format!(
                    "role `{}` is a `{}`, which has no speed attribute `v` to compare",
                    self.model.roles[role.0].name, class.name
                );
                self.err(
                    Diagnostic::error("attribute-not-in-class", span, msg)
                        .with_help(format!("add `v: real [m/s]` to class `{}`", class.name)),
                );
                None
            }
        }
    }

    pub(super) fn pos(role: RoleId, attr: AttrId, comp: Comp) -> Term {
        Term::Var(Var::Role(role, Field { attr, comp }))
    }

    pub(super) fn named_nodes(&mut self, file: &'a ast::SpecFile) {
        for item in &file.items {
            let (nn, situation) = match item {
                ast::Item::Situation(nn) => (nn, true),
                ast::Item::Node(nn) => (nn, false),
                ast::Item::Manoeuvre(m) => {
                    if self.chart_name_free(&m.name) {
                        let idx = self.manoeuvre_decls.len();
                        self.manoeuvre_decls.insert(idx, m);
                        self.charts.insert(
                            m.name.name.clone(),
                            (ChartName::Manoeuvre(idx), m.name.span),
                        );
                    }
                    continue;
                }
                _ => continue,
            };
            if !self.chart_name_free(&nn.name) {
                continue;
            }
            let node = self.node(&nn.body, Some(nn.name.name.clone()), nn.description.clone());
            let name = if situation {
                let id = SituationId(self.model.situations.len());
                self.model.situations.push(Situation {
                    name: nn.name.name.clone(),
                    description: nn.description.clone(),
                    node,
                    span: nn.name.span,
                });
                ChartName::Situation(id)
            } else {
                ChartName::Node(node)
            };
            self.charts
                .insert(nn.name.name.clone(), (name, nn.name.span));
        }
    }

    pub(super) fn chart_name_free(&mut self, name: &ast::Ident) -> bool {
        if let Some((_, first)) = self.charts.get(&name.name) {
            let first = *first;
            self.duplicate("chart", name, first);
            return false;
        }
        if self.model.role(&name.name).is_some() || self.model.class(&name.name).is_some() {
            self.err(
                Diagnostic::error(
                    "duplicate",
                    name.span,
                    format!("`{}` already names a role or class", name.name),
                )
                .with_help("give the chart its own name"),
            );
            return false;
        }
        true
    }

    pub(super) fn node(
        &mut self,
        body: &ast::NodeBody,
        name: Option<String>,
        description: Option<String>,
    ) -> NodeId {
        let mut elements = Vec::new();
        for e in &body.elements {
            if let Some(el) = self.element(e) {
                elements.push(el);
            }
        }
        let mut min_duration = 0.0;
        if let Some(q) = &body.min_duration {
            let (v, dim) = self.quantity(q);
            if dim.is_some_and(|d| d != Dim::TIME) || v < 0.0 {
                self.err(
                    Diagnostic::error(
                        "type-mismatch",
                        q.span,
                        "a minimum duration is a non-negative time",
                    )
                    .with_help("write it in seconds, e.g. `for at least 1 s`"),
                );
            } else {
                min_duration = v;
            }
        }
        let id = NodeId(self.model.nodes.len());
        self.model.nodes.push(Node {
            name,
            description,
            elements,
            min_duration,
            span: body.span,
        });
        id
    }

    pub(super) fn element(&mut self, e: &ast::Element) -> Option<Element> {
        use ast::ElementKind as K;
        let (kind, clause) = match &e.kind {
            K::In {
                object,
                road,
                from,
                to,
            } => {
                let (o, r) = (self.role_id(object), self.role_id(road));
                let (o, r) = (o?, r?);
                let a = self.anchor(o, object.span, "a somewhere-box");
                let lf = self.lane_of(r, from);
                let lt = match to {
                    Some(t) => self.lane_of(r, t),
                    None => lf,
                };
                let (a, lf, lt) = (a?, lf?, lt?);
                let rc = self.model.roles[r.0].class;
                let lanes = &self.model.classes[rc.0].lanes;
                // Lanes are declared from right to left; a band spans from the rightmost.
                let (right, left) = (lf.min(lt), lf.max(lt));
                let (lo, hi) = (lanes[right].lo, lanes[left].hi);
                let (fname, tname) = (lanes[right].name.clone(), lanes[left].name.clone());
                let y = Self::pos(o, a, Comp::Y);
                let clause = Formula::And(vec![
                    Formula::Cmp(y.clone(), CmpOp::Gt, Self::pos(r, lo, Comp::Whole)),
                    Formula::Cmp(y, CmpOp::Lt, Self::pos(r, hi, Comp::Whole)),
                ]);
                (
                    ElementKind::In {
                        object: o,
                        road: r,
                        from: fname,
                        to: tname,
                    },
                    clause,
                )
            }
            K::Order { a, rel, b } => {
                let (ra, rb) = (self.role_id(a), self.role_id(b));
                let (ra, rb) = (ra?, rb?);
                let (pa, pb) = (
                    self.anchor(ra, a.span, "an ordering"),
                    self.anchor(rb, b.span, "an ordering"),
                );
                let (pa, pb) = (pa?, pb?);
                let op = match rel {
                    OrderRel::Behind => CmpOp::Lt,
                    OrderRel::Ahead => CmpOp::Gt,
                    OrderRel::NotBehind => CmpOp::Ge,
                    OrderRel::NotAhead => CmpOp::Le,
                };
                let clause =
                    Formula::Cmp(Self::pos(ra, pa, Comp::X), op, Self::pos(rb, pb, Comp::X));
                (
                    ElementKind::Order {
                        a: ra,
                        rel: *rel,
                        b: rb,
                    },
                    clause,
                )
            }
            K::Distance { a, b, op, bound } => {
                let (ra, rb) = (self.role_id(a), self.role_id(b));
                let bound = self.range_term(bound);
                let (ra, rb) = (ra?, rb?);
                let (pa, pb) = (
                    self.anchor(ra, a.span, "a distance line"),
                    self.anchor(rb, b.span, "a distance line"),
                );
                let (pa, pb, bound) = (pa?, pb?, bound?);
                // distance(a → b) op d  ⟺  a.x + d op' b.x, as the paper writes it.
                let clause = Formula::Cmp(
                    Term::Add(
                        Box::new(Self::pos(ra, pa, Comp::X)),
                        Box::new(bound.clone()),
                    ),
                    op.flip(),
                    Self::pos(rb, pb, Comp::X),
                );
                (
                    ElementKind::Distance {
                        a: ra,
                        b: rb,
                        op: *op,
                        bound,
                    },
                    clause,
                )
            }
            K::Nowhere(region) => {
                let r = self.region(region)?;
                (
                    ElementKind::Nowhere(r.clone()),
                    Formula::Count(Box::new(r), CmpOp::Eq, 0),
                )
            }
            K::Speed { a, rel, b } => {
                let (ra, rb) = (self.role_id(a), self.role_id(b));
                let (ra, rb) = (ra?, rb?);
                let (va, vb) = (self.speed(ra, a.span), self.speed(rb, b.span));
                let (va, vb) = (va?, vb?);
                let op = match rel {
                    SpeedRel::Faster => CmpOp::Gt,
                    SpeedRel::Slower => CmpOp::Lt,
                    SpeedRel::NotFaster => CmpOp::Le,
                    SpeedRel::NotSlower => CmpOp::Ge,
                };
                (
                    ElementKind::Speed {
                        a: ra,
                        rel: *rel,
                        b: rb,
                    },
                    Formula::Cmp(va, op, vb),
                )
            }
            K::Clause(expr) => {
                let f = self.condition(expr, Scope::Node)?;
                let simple = |t: &Term| matches!(t, Term::Var(_) | Term::Num(_) | Term::Param(_));
                let kind = match &f {
                    Formula::Bool(_) => ElementKind::Attribute,
                    Formula::Not(g) if matches!(**g, Formula::Bool(_)) => ElementKind::Attribute,
                    Formula::Cmp(a, _, b) if simple(a) && simple(b) => ElementKind::Attribute,
                    _ => ElementKind::Raw,
                };
                (kind, f)
            }
        };
        Some(Element {
            kind,
            clause,
            span: e.span,
        })
    }

    /// A distance bound or range: a constant length.
    pub(super) fn range_term(&mut self, e: &ast::Expr) -> Option<Term> {
        match self.expr(e, Scope::Node) {
            Typed::Num(t, dim) => {
                if !t.is_constant() {
                    self.err(
                        Diagnostic::error("type-mismatch", e.span, "a distance bound must be a constant")
                            .with_help("use a number with a unit or a parameter, e.g. `25 m` or `safe_dist`; write a raw clause for anything else"),
                    );
                    return None;
                }
                if let Some(d) = dim {
                    if d != Dim::LENGTH {
                        self.err(Diagnostic::error(
                            "unit-mismatch",
                            e.span,
                            format!("a distance is a length, but this is {}", d.describe()),
                        ));
                        return None;
                    }
                }
                Some(t)
            }
            Typed::Error => None,
            other => {
                self.mismatch(e.span, "a length", &other);
                None
            }
        }
    }

    pub(super) fn region(&mut self, r: &ast::Region) -> Option<Region> {
        let class = self.class_id(&r.class);
        let road = self.role_id(&r.road)?;
        let within = match &r.within {
            Some((e, _)) => Some(self.range_term(e)?),
            None => None,
        };
        let centre = match r.within.as_ref().and_then(|(_, of)| of.as_ref()) {
            Some(of) => self.role_id(of)?,
            None => EGO,
        };
        self.region_with(
            class,
            road,
            &r.from,
            r.to.as_ref(),
            within,
            centre,
            r.span,
            None,
        )
    }

    #[allow(clippy::too_many_arguments)]
    pub(super) fn region_with(
        &mut self,
        class: ClassId,
        road: RoleId,
        from: &ast::Ident,
        to: Option<&ast::Ident>,
        within: Option<Term>,
        centre: RoleId,
        span: Span,
        via: Option<(String, String)>,
    ) -> Option<Region> {
        let lf = self.lane_of(road, from);
        let lt = match to {
            Some(t) => self.lane_of(road, t),
            None => lf,
        };
        let (lf, lt) = (lf?, lt?);
        if self.poisoned.contains(&class) {
            return None;
        }
        let Some(anchor) = self.model.position_anchor(class) else {
            let msg = format!(
                "class `{}` has no position, so it cannot be in a lane",
                self.model.classes[class.0].name
            );
            self.err(Diagnostic::error("attribute-not-in-class", span, msg));
            return None;
        };
        // The range is measured from the centre's position: it must have one.
        self.anchor(centre, span, "a range")?;
        let rc = self.model.roles[road.0].class;
        let lanes = &self.model.classes[rc.0].lanes;
        let (right, left) = (lf.min(lt), lf.max(lt));
        let mut region = Region {
            class,
            road,
            lo: Field {
                attr: lanes[right].lo,
                comp: Comp::Whole,
            },
            hi: Field {
                attr: lanes[left].hi,
                comp: Comp::Whole,
            },
            lanes: (lanes[right].name.clone(), lanes[left].name.clone()),
            within,
            centre,
            anchor,
            via,
            err: None,
        };
        if region.via.is_none() {
            region.via = self.function_for(&region);
        }
        Some(region)
    }

    /// A declared counting function of the centre's class that denotes this very region:
    /// then the paper's notation `ego.inRange(left) = ∅` is used for it.
    pub(super) fn function_for(&self, r: &Region) -> Option<(String, String)> {
        if r.lanes.0 != r.lanes.1 {
            return None;
        }
        let cc = self.model.roles[r.centre.0].class;
        self.model.classes[cc.0].functions.iter().find_map(|f| {
            let lane_ok = f.to.is_none() && (f.params.contains(&f.from) || f.from == r.lanes.0);
            (lane_ok && f.counted == r.class && f.road == r.road && f.within == r.within)
                .then(|| (f.name.clone(), r.lanes.0.clone()))
        })
    }
}

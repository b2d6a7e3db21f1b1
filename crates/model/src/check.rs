//! Name resolution and type checking: syntax tree in, typed [`Model`] and diagnostics out.
//!
//! The checker reports every problem it finds and keeps going; a declaration with an error
//! is still entered under its name, so that one mistake does not cause a cascade.

use std::collections::HashMap;

use tscx_reporting::{suggestion, Diagnostic, Span};
use tscx_syntax::ast::{self, BinOp, CmpOp, ExprKind, OrderRel, SpeedRel};

use crate::formula::{Comp, Field, Formula, Region, Term, Var};
use crate::units::{self, Dim};
use crate::*;

pub fn check(file: &ast::SpecFile) -> (Model, Vec<Diagnostic>) {
    let mut c = Checker {
        diags: Vec::new(),
        model: Model {
            classes: Vec::new(),
            roles: Vec::new(),
            params: Vec::new(),
            symbols: SymbolDictionary::default(),
            nodes: Vec::new(),
            situations: Vec::new(),
            manoeuvres: Vec::new(),
            explanations: Vec::new(),
            domain: None,
            wellformed: false,
        },
        poisoned: Vec::new(),
        charts: HashMap::new(),
        manoeuvre_state: HashMap::new(),
        manoeuvre_decls: HashMap::new(),
    };
    c.run(file);
    (c.model, c.diags)
}

/// What a chart name stands for.
#[derive(Clone, Copy)]
enum ChartName {
    Situation(SituationId),
    Node(NodeId),
    Manoeuvre(usize),
}

#[derive(Clone, PartialEq)]
enum Lowering {
    InProgress,
    Done(Option<Chart>),
}

struct Checker<'a> {
    diags: Vec<Diagnostic>,
    model: Model,
    /// Classes standing in for something undeclared: lookups on them stay silent.
    poisoned: Vec<ClassId>,
    charts: HashMap<String, (ChartName, Span)>,
    manoeuvre_state: HashMap<usize, Lowering>,
    manoeuvre_decls: HashMap<usize, &'a ast::ManoeuvreDecl>,
}

/// A formula or term while it is being typed.
enum Typed {
    Num(Term, Option<Dim>),
    Bool(Formula),
    Vec2(String),
    Count(Region),
    Empty,
    /// Already reported.
    Error,
}

/// Where a formula is written: in a node (roles) or in a class (its own attributes).
#[derive(Clone, Copy)]
enum Scope {
    Node,
    Class(ClassId),
}

impl<'a> Checker<'a> {
    fn err(&mut self, d: Diagnostic) {
        self.diags.push(d);
    }

    fn run(&mut self, file: &'a ast::SpecFile) {
        self.classes(file);
        self.roles(file);
        self.params(file);
        self.class_bodies(file);
        self.symbols(file);
        self.named_nodes(file);
        self.manoeuvres();
        self.explanations(file);
        for item in &file.items {
            match item {
                ast::Item::Domain(body) => {
                    if self.model.domain.is_some() {
                        self.err(Diagnostic::error(
                            "duplicate",
                            body.span,
                            "the operational design domain is declared twice",
                        ));
                    }
                    let id = self.node(body, Some("domain".into()), None);
                    self.model.domain = Some(id);
                }
                ast::Item::WellFormed(_) => self.model.wellformed = true,
                _ => {}
            }
        }
    }

    fn duplicate(&mut self, what: &str, name: &ast::Ident, first: Span) {
        self.err(
            Diagnostic::error(
                "duplicate",
                name.span,
                format!("{what} `{}` is declared twice", name.name),
            )
            .with_label("declared again here")
            .with_secondary(first, "first declared here")
            .with_help(format!("rename one of the two {what}s or remove one")),
        );
    }

    // ---- object model ----

    fn classes(&mut self, file: &ast::SpecFile) {
        for item in &file.items {
            let ast::Item::Class(cd) = item else { continue };
            if let Some(prev) = self.model.classes.iter().find(|c| c.name == cd.name.name) {
                let first = prev.span;
                self.duplicate("class", &cd.name, first);
                continue;
            }
            let mut class = Class {
                name: cd.name.name.clone(),
                attrs: Vec::new(),
                lanes: Vec::new(),
                functions: Vec::new(),
                invariants: Vec::new(),
                span: cd.name.span,
            };
            for m in &cd.members {
                let ast::ClassMember::Attr { names, ty, unit } = m else {
                    continue;
                };
                let t = match ty.name.as_str() {
                    "real" => Some(Type::Real),
                    "int" => Some(Type::Int),
                    "bool" => Some(Type::Bool),
                    "vec2" => Some(Type::Vec2),
                    other => {
                        let help = suggestion("type", other, ["real", "int", "bool", "vec2"]);
                        self.err(
                            Diagnostic::error(
                                "unknown-type",
                                ty.span,
                                format!("unknown type `{other}`"),
                            )
                            .with_help(help),
                        );
                        None
                    }
                };
                let unit_name = unit.as_ref().map(|u| u.to_string());
                if let Some(u) = unit {
                    match units::parse(&u.num, u.den.as_deref()) {
                        Err(bad) => {
                            let help = suggestion("unit", &bad, units::unit_names());
                            self.err(
                                Diagnostic::error(
                                    "unknown-unit",
                                    u.span,
                                    format!("unknown unit `{bad}`"),
                                )
                                .with_help(help),
                            );
                        }
                        Ok(_) if !units::is_si(&u.num, u.den.as_deref()) => self.err(
                            Diagnostic::error(
                                "unit",
                                u.span,
                                format!("attributes hold SI values, not `{u}`"),
                            )
                            .with_help("declare the attribute in m, s, m/s or rad and convert the data in the mapping file"),
                        ),
                        Ok(_) => {}
                    }
                }
                for n in names {
                    if let Some(prev) = class.attrs.iter().find(|a| a.name == n.name) {
                        let first = prev.span;
                        self.duplicate("attribute", n, first);
                        continue;
                    }
                    class.attrs.push(Attribute {
                        name: n.name.clone(),
                        ty: t.unwrap_or(Type::Real),
                        unit: unit_name.clone(),
                        span: n.span,
                    });
                }
            }
            for m in &cd.members {
                let ast::ClassMember::Lane { name, lo, hi } = m else {
                    continue;
                };
                if let Some(prev) = class.lanes.iter().find(|l| l.name == name.name) {
                    let first = prev.span;
                    self.duplicate("lane", name, first);
                    continue;
                }
                let line = |id: &ast::Ident, this: &mut Self| -> Option<AttrId> {
                    match class.attr(&id.name) {
                        Some(a) if class.attrs[a.0].ty == Type::Real => Some(a),
                        Some(a) => {
                            this.err(Diagnostic::error(
                                "type-mismatch",
                                id.span,
                                format!(
                                    "a lane boundary must be a real line anchor, but `{}` is a {}",
                                    id.name,
                                    class.attrs[a.0].ty.name()
                                ),
                            ));
                            None
                        }
                        None => {
                            let help = suggestion(
                                "attribute",
                                &id.name,
                                class.attrs.iter().map(|a| a.name.as_str()),
                            );
                            this.err(
                                Diagnostic::error(
                                    "unknown-attribute",
                                    id.span,
                                    format!(
                                        "class `{}` has no attribute `{}`",
                                        class.name, id.name
                                    ),
                                )
                                .with_help(help),
                            );
                            None
                        }
                    }
                };
                let (l, h) = (line(lo, self), line(hi, self));
                if let (Some(lo), Some(hi)) = (l, h) {
                    class.lanes.push(Lane {
                        name: name.name.clone(),
                        lo,
                        hi,
                        span: name.span,
                    });
                }
            }
            self.model.classes.push(class);
        }
    }

    fn class_id(&mut self, id: &ast::Ident) -> ClassId {
        if let Some(c) = self.model.class(&id.name) {
            return c;
        }
        let help = suggestion(
            "class",
            &id.name,
            self.model.classes.iter().map(|c| c.name.as_str()),
        );
        self.err(
            Diagnostic::error(
                "unknown-class",
                id.span,
                format!("unknown class `{}`", id.name),
            )
            .with_help(help),
        );
        self.poison(&id.name, id.span)
    }

    /// A stand-in class for an undeclared one, so checking can go on quietly.
    fn poison(&mut self, name: &str, span: Span) -> ClassId {
        let id = ClassId(self.model.classes.len());
        self.model.classes.push(Class {
            name: name.to_string(),
            attrs: Vec::new(),
            lanes: Vec::new(),
            functions: Vec::new(),
            invariants: Vec::new(),
            span,
        });
        self.poisoned.push(id);
        id
    }

    fn roles(&mut self, file: &ast::SpecFile) {
        let egos: Vec<_> = file
            .items
            .iter()
            .filter_map(|i| match i {
                ast::Item::Ego { class, span } => Some((class, *span)),
                _ => None,
            })
            .collect();
        match egos.first() {
            Some((class, span)) => {
                let c = self.class_id(class);
                self.model.roles.push(Role {
                    name: "ego".into(),
                    class: c,
                    span: *span,
                });
            }
            None => {
                self.err(
                    Diagnostic::error(
                        "no-ego",
                        Span::new(0, 0),
                        "the spec does not say which class the ego vehicle has",
                    )
                    .with_help("declare it, e.g. `ego: Car`"),
                );
                let c = self.poison("?", Span::new(0, 0));
                self.model.roles.push(Role {
                    name: "ego".into(),
                    class: c,
                    span: Span::new(0, 0),
                });
            }
        }
        for (_, span) in egos.iter().skip(1) {
            let first = self.model.roles[0].span;
            self.err(
                Diagnostic::error("duplicate", *span, "ego is declared twice")
                    .with_secondary(first, "first declared here"),
            );
        }
        for item in &file.items {
            let ast::Item::Role { name, class, span } = item else {
                continue;
            };
            if let Some(prev) = self.model.roles.iter().find(|r| r.name == name.name) {
                let first = prev.span;
                self.duplicate("role", name, first);
                continue;
            }
            let c = self.class_id(class);
            self.model.roles.push(Role {
                name: name.name.clone(),
                class: c,
                span: *span,
            });
        }
        self.model.symbols.role_colours = vec![None; self.model.roles.len()];
    }

    fn params(&mut self, file: &ast::SpecFile) {
        for item in &file.items {
            let ast::Item::Param { name, value, .. } = item else {
                continue;
            };
            if let Some(prev) = self.model.params.iter().find(|p| p.name == name.name) {
                let first = prev.span;
                self.duplicate("parameter", name, first);
                continue;
            }
            if self.model.role(&name.name).is_some() {
                self.err(Diagnostic::error(
                    "duplicate",
                    name.span,
                    format!("`{}` names both a role and a parameter", name.name),
                ));
            }
            let (v, _) = self.quantity(value);
            self.model.params.push(Param {
                name: name.name.clone(),
                value: v,
                default: v,
                unit: value.unit.as_ref().map(|u| u.to_string()),
                span: name.span,
            });
        }
    }

    /// A literal in SI units with its dimension (`None` when written without a unit).
    fn quantity(&mut self, q: &ast::Quantity) -> (f64, Option<Dim>) {
        match &q.unit {
            None => (q.value, None),
            Some(u) => match units::parse(&u.num, u.den.as_deref()) {
                Ok((f, d)) => (q.value * f, Some(d)),
                Err(bad) => {
                    let help = suggestion("unit", &bad, units::unit_names());
                    self.err(
                        Diagnostic::error("unknown-unit", u.span, format!("unknown unit `{bad}`"))
                            .with_help(help),
                    );
                    (q.value, None)
                }
            },
        }
    }

    fn class_bodies(&mut self, file: &ast::SpecFile) {
        for item in &file.items {
            let ast::Item::Class(cd) = item else { continue };
            let Some(cid) = self.model.class(&cd.name.name) else {
                continue;
            };
            if self.model.classes[cid.0].span != cd.name.span {
                continue; // a duplicate, already reported
            }
            for m in &cd.members {
                match m {
                    ast::ClassMember::Invariant(e) => {
                        if let Some(f) = self.condition(e, Scope::Class(cid)) {
                            self.model.classes[cid.0].invariants.push((f, e.span));
                        }
                    }
                    ast::ClassMember::Function {
                        name,
                        params,
                        region,
                        span,
                    } => {
                        if self.model.classes[cid.0]
                            .functions
                            .iter()
                            .any(|f| f.name == name.name)
                        {
                            let first = self.model.classes[cid.0].span;
                            self.duplicate("function", name, first);
                            continue;
                        }
                        let counted = self.class_id(&region.class);
                        let road = self.role_id(&region.road);
                        let within = match &region.within {
                            Some((e, of)) => {
                                if let Some(of) = of {
                                    self.err(Diagnostic::error(
                                        "syntax",
                                        of.span,
                                        "a function's range is measured from its own object",
                                    ).with_help("remove `of …`: the function is called on the object, e.g. `ego.inRange(left)`"));
                                }
                                self.range_term(e)
                            }
                            None => None,
                        };
                        let param_names: Vec<String> =
                            params.iter().map(|p| p.name.clone()).collect();
                        if let Some(road) = road {
                            for lane in std::iter::once(&region.from).chain(region.to.as_ref()) {
                                if !param_names.contains(&lane.name) {
                                    self.lane_of(road, lane);
                                }
                            }
                        }
                        if let Some(road) = road {
                            self.model.classes[cid.0].functions.push(Function {
                                name: name.name.clone(),
                                params: param_names,
                                counted,
                                road,
                                from: region.from.name.clone(),
                                to: region.to.as_ref().map(|t| t.name.clone()),
                                within,
                                span: *span,
                            });
                        }
                    }
                    _ => {}
                }
            }
        }
    }

    // ---- symbol dictionary ----

    fn symbols(&mut self, file: &ast::SpecFile) {
        let n = self.model.classes.len();
        let mut dict: Vec<Option<Symbol>> = vec![None; n];
        for item in &file.items {
            let ast::Item::Symbols(entries) = item else {
                continue;
            };
            for e in entries {
                match e {
                    ast::SymbolEntry::RoleColour { role, colour } => {
                        if let Some(r) = self.role_id(role) {
                            let c = self.colour(colour);
                            self.model.symbols.role_colours[r.0] = Some(c);
                        }
                    }
                    ast::SymbolEntry::Class { class, features } => {
                        let cid = self.class_id(class);
                        if cid.0 >= n {
                            continue;
                        }
                        let sym = self.symbol(cid, features);
                        dict[cid.0] = Some(sym);
                    }
                }
            }
        }
        self.model.symbols.classes = (0..self.model.classes.len())
            .map(|i| {
                dict.get(i)
                    .cloned()
                    .flatten()
                    .unwrap_or_else(|| default_symbol(&self.model.classes[i]))
            })
            .collect();
    }

    fn colour(&mut self, c: &ast::Ident) -> String {
        const NAMES: &[&str] = &[
            "blue", "red", "green", "yellow", "orange", "grey", "gray", "black", "white", "purple",
            "brown", "cyan", "magenta",
        ];
        let ok = NAMES.contains(&c.name.as_str())
            || (c.name.starts_with('#')
                && matches!(c.name.len(), 4 | 7)
                && c.name[1..].chars().all(|ch| ch.is_ascii_hexdigit()));
        if !ok {
            let help = suggestion("colour", &c.name, NAMES.iter().copied());
            self.err(
                Diagnostic::error(
                    "unknown-colour",
                    c.span,
                    format!("unknown colour `{}`", c.name),
                )
                .with_help(format!("{help} (or a hex colour such as \"#1f77b4\")")),
            );
        }
        c.name.clone()
    }

    fn symbol(&mut self, cid: ClassId, features: &[ast::SymbolFeature]) -> Symbol {
        let mut sym = default_symbol(&self.model.classes[cid.0]);
        sym.anchors.clear();
        sym.lines.clear();
        sym.blobs.clear();
        for f in features {
            match f {
                ast::SymbolFeature::Shape(s) => {
                    const SHAPES: &[&str] =
                        &["car", "truck", "van", "road", "box", "ship", "person"];
                    if !SHAPES.contains(&s.name.as_str()) {
                        let help = suggestion("shape", &s.name, SHAPES.iter().copied());
                        self.err(
                            Diagnostic::error(
                                "unknown-shape",
                                s.span,
                                format!("unknown shape `{}`", s.name),
                            )
                            .with_help(help),
                        );
                    }
                    sym.shape = s.name.clone();
                }
                ast::SymbolFeature::Colour(c) => sym.colour = self.colour(c),
                ast::SymbolFeature::Anchor { name, attr } => {
                    if let Some(a) =
                        self.class_attr_of_type(cid, attr, Type::Vec2, "a point anchor")
                    {
                        sym.anchors.push((name.name.clone(), a));
                    }
                }
                ast::SymbolFeature::Line { attr, style } => {
                    if !["solid", "dashed"].contains(&style.name.as_str()) {
                        let help = suggestion("line style", &style.name, ["solid", "dashed"]);
                        self.err(
                            Diagnostic::error(
                                "unknown-style",
                                style.span,
                                format!("unknown line style `{}`", style.name),
                            )
                            .with_help(help),
                        );
                    }
                    if let Some(a) = self.class_attr_of_type(cid, attr, Type::Real, "a line anchor")
                    {
                        sym.lines.push((a, style.name.clone()));
                    }
                }
                ast::SymbolFeature::Blob { attr, at, colour } => {
                    const PLACES: &[&str] = &[
                        "front-left",
                        "front-right",
                        "rear-left",
                        "rear-right",
                        "front",
                        "rear",
                        "left",
                        "right",
                        "centre",
                        "center",
                    ];
                    if !PLACES.contains(&at.name.as_str()) {
                        let help = suggestion("position", &at.name, PLACES.iter().copied());
                        self.err(
                            Diagnostic::error(
                                "unknown-position",
                                at.span,
                                format!("unknown position `{}`", at.name),
                            )
                            .with_help(help),
                        );
                    }
                    let col = colour
                        .as_ref()
                        .map_or_else(|| "yellow".to_string(), |c| self.colour(c));
                    if let Some(a) =
                        self.class_attr_of_type(cid, attr, Type::Bool, "a visual feature")
                    {
                        sym.blobs.push((a, at.name.clone(), col));
                    }
                }
            }
        }
        sym
    }

    fn class_attr_of_type(
        &mut self,
        cid: ClassId,
        id: &ast::Ident,
        ty: Type,
        what: &str,
    ) -> Option<AttrId> {
        let class = &self.model.classes[cid.0];
        match class.attr(&id.name) {
            Some(a) if class.attrs[a.0].ty == ty => Some(a),
            Some(a) => {
                let msg = format!(
                    "{what} must be bound to a {} attribute, but `{}` is a {}",
                    ty.name(),
                    id.name,
                    class.attrs[a.0].ty.name()
                );
                self.err(Diagnostic::error("type-mismatch", id.span, msg));
                None
            }
            None => {
                let help = suggestion(
                    "attribute",
                    &id.name,
                    class.attrs.iter().map(|a| a.name.as_str()),
                );
                let msg = format!("class `{}` has no attribute `{}`", class.name, id.name);
                self.err(Diagnostic::error("unknown-attribute", id.span, msg).with_help(help));
                None
            }
        }
    }

    // ---- nodes ----

    fn role_id(&mut self, id: &ast::Ident) -> Option<RoleId> {
        if let Some(r) = self.model.role(&id.name) {
            return Some(r);
        }
        let help = suggestion(
            "role",
            &id.name,
            self.model.roles.iter().map(|r| r.name.as_str()),
        );
        self.err(
            Diagnostic::error(
                "unknown-role",
                id.span,
                format!("unknown role `{}`", id.name),
            )
            .with_help(format!(
                "{help}; roles are declared with `role {}: Class`",
                id.name
            )),
        );
        None
    }

    fn lane_of(&mut self, road: RoleId, lane: &ast::Ident) -> Option<usize> {
        let cid = self.model.roles[road.0].class;
        let class = &self.model.classes[cid.0];
        if let Some(i) = class.lanes.iter().position(|l| l.name == lane.name) {
            return Some(i);
        }
        if self.poisoned.contains(&cid) {
            return None;
        }
        let msg = if class.lanes.is_empty() {
            format!(
                "role `{}` is a `{}`, which has no lanes",
                self.model.roles[road.0].name, class.name
            )
        } else {
            format!("`{}` has no lane `{}`", class.name, lane.name)
        };
        let help = if class.lanes.is_empty() {
            format!(
                "declare lanes in class `{}`, e.g. `lane right = yR .. yM`",
                class.name
            )
        } else {
            suggestion(
                "lane",
                &lane.name,
                class.lanes.iter().map(|l| l.name.as_str()),
            )
        };
        self.err(Diagnostic::error("unknown-lane", lane.span, msg).with_help(help));
        None
    }

    /// The position attribute of a role's class: its first point anchor, else `pos`.
    fn anchor(&mut self, role: RoleId, span: Span, what: &str) -> Option<AttrId> {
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

    fn speed(&mut self, role: RoleId, span: Span) -> Option<Term> {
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

    fn pos(role: RoleId, attr: AttrId, comp: Comp) -> Term {
        Term::Var(Var::Role(role, Field { attr, comp }))
    }

    fn named_nodes(&mut self, file: &'a ast::SpecFile) {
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

    fn chart_name_free(&mut self, name: &ast::Ident) -> bool {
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

    fn node(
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

    fn element(&mut self, e: &ast::Element) -> Option<Element> {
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
    fn range_term(&mut self, e: &ast::Expr) -> Option<Term> {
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

    fn region(&mut self, r: &ast::Region) -> Option<Region> {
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
    fn region_with(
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
        };
        if region.via.is_none() {
            region.via = self.function_for(&region);
        }
        Some(region)
    }

    /// A declared counting function of the centre's class that denotes this very region:
    /// then the paper's notation `ego.inRange(left) = ∅` is used for it.
    fn function_for(&self, r: &Region) -> Option<(String, String)> {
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

    // ---- formulas ----

    fn condition(&mut self, e: &ast::Expr, scope: Scope) -> Option<Formula> {
        match self.expr(e, scope) {
            Typed::Bool(f) => Some(f),
            Typed::Error => None,
            other => {
                self.mismatch(e.span, "a condition", &other);
                None
            }
        }
    }

    fn describe(t: &Typed) -> &'static str {
        match t {
            Typed::Num(..) => "a number",
            Typed::Bool(_) => "a condition (bool)",
            Typed::Vec2(_) => "a vec2",
            Typed::Count(_) => "a count of objects",
            Typed::Empty => "the empty set ∅",
            Typed::Error => "an error",
        }
    }

    fn mismatch(&mut self, span: Span, expected: &str, found: &Typed) {
        let mut d = Diagnostic::error(
            "type-mismatch",
            span,
            format!("expected {expected}, found {}", Self::describe(found)),
        );
        d = match found {
            Typed::Vec2(name) => d.with_help(format!(
                "a vec2 is not a number: write `{name}.x` (along the road) or `{name}.y` (lateral)"
            )),
            Typed::Num(..) if expected == "a condition" => d.with_help("compare it, e.g. `… > 0`"),
            Typed::Count(_) => {
                d.with_help("compare the count with `∅` or a whole number, e.g. `= ∅`")
            }
            Typed::Bool(_) => {
                d.with_help("a bool can only be tested, negated, or compared with `= 1`, `= 0`")
            }
            _ => d,
        };
        self.err(d);
    }

    fn num(&mut self, e: &ast::Expr, scope: Scope) -> Option<(Term, Option<Dim>)> {
        match self.expr(e, scope) {
            Typed::Num(t, d) => Some((t, d)),
            Typed::Error => None,
            other => {
                self.mismatch(e.span, "a number", &other);
                None
            }
        }
    }

    fn same_dim(&mut self, span: Span, a: Option<Dim>, b: Option<Dim>) -> Option<Dim> {
        match (a, b) {
            (Some(x), Some(y)) if x != y => {
                self.err(
                    Diagnostic::error(
                        "unit-mismatch",
                        span,
                        format!("this combines {} with {}", x.describe(), y.describe()),
                    )
                    .with_help("both sides must have the same unit dimension"),
                );
                Some(x)
            }
            (Some(x), _) | (_, Some(x)) => Some(x),
            _ => None,
        }
    }

    fn expr(&mut self, e: &ast::Expr, scope: Scope) -> Typed {
        match &e.kind {
            ExprKind::Number(q) => {
                let (v, d) = self.quantity(q);
                Typed::Num(Term::Num(v), d)
            }
            ExprKind::Bool(b) => Typed::Bool(Formula::Const(*b)),
            ExprKind::Empty => Typed::Empty,
            ExprKind::Path(segs) => self.path(segs, scope),
            ExprKind::Call { target, func, args } => self.call(target, func, args, e.span),
            ExprKind::Not(inner) => match self.condition(inner, scope) {
                Some(f) => Typed::Bool(Formula::Not(Box::new(f))),
                None => Typed::Error,
            },
            ExprKind::Neg(inner) => match self.num(inner, scope) {
                Some((t, d)) => Typed::Num(Term::Neg(Box::new(t)), d),
                None => Typed::Error,
            },
            ExprKind::Binary(op, a, b) => match op {
                BinOp::And | BinOp::Or | BinOp::Implies => {
                    let (fa, fb) = (self.condition(a, scope), self.condition(b, scope));
                    let (Some(fa), Some(fb)) = (fa, fb) else {
                        return Typed::Error;
                    };
                    Typed::Bool(match op {
                        BinOp::And => flatten(fa, fb, true),
                        BinOp::Or => flatten(fa, fb, false),
                        _ => Formula::Implies(Box::new(fa), Box::new(fb)),
                    })
                }
                BinOp::Add | BinOp::Sub => {
                    let (ta, tb) = (self.num(a, scope), self.num(b, scope));
                    let (Some((ta, da)), Some((tb, db))) = (ta, tb) else {
                        return Typed::Error;
                    };
                    let d = self.same_dim(e.span, da, db);
                    let t = if *op == BinOp::Add {
                        Term::Add(Box::new(ta), Box::new(tb))
                    } else {
                        Term::Sub(Box::new(ta), Box::new(tb))
                    };
                    Typed::Num(t, d)
                }
                BinOp::Mul | BinOp::Div => {
                    let (ta, tb) = (self.num(a, scope), self.num(b, scope));
                    let (Some((ta, da)), Some((tb, db))) = (ta, tb) else {
                        return Typed::Error;
                    };
                    let linear = if *op == BinOp::Mul {
                        ta.is_constant() || tb.is_constant()
                    } else {
                        tb.is_constant()
                    };
                    if !linear {
                        let what = if *op == BinOp::Mul {
                            "multiplies two attributes"
                        } else {
                            "divides by an attribute"
                        };
                        self.err(
                            Diagnostic::error("non-linear", e.span, format!("non-linear arithmetic: this {what}"))
                                .with_label("not linear")
                                .with_help("node formulas are linear (attributes may only be scaled by constants) so that every clause stays decidable for the analysis and cheap for the monitor; introduce a signal for the product in the mapping file instead"),
                        );
                        return Typed::Error;
                    }
                    if *op == BinOp::Div {
                        let values: Vec<f64> = self.model.params.iter().map(|p| p.value).collect();
                        if tb.linearize(&values).constant == 0.0 {
                            self.err(Diagnostic::error(
                                "division-by-zero",
                                b.span,
                                "division by zero",
                            ));
                            return Typed::Error;
                        }
                    }
                    let d = match (da, db) {
                        (Some(x), Some(y)) => Some(if *op == BinOp::Mul {
                            x.times(y)
                        } else {
                            x.per(y)
                        }),
                        _ => None,
                    };
                    let t = if *op == BinOp::Mul {
                        Term::Mul(Box::new(ta), Box::new(tb))
                    } else {
                        Term::Div(Box::new(ta), Box::new(tb))
                    };
                    Typed::Num(t, d)
                }
            },
            ExprKind::Compare(first, rest) => {
                let mut lhs = (self.expr(first, scope), first.span);
                let mut parts = Vec::new();
                let mut failed = false;
                for (op, rhs_e) in rest {
                    let rhs = self.expr(rhs_e, scope);
                    let span = lhs.1.to(rhs_e.span);
                    match self.compare(lhs.0, *op, &rhs, span) {
                        Some(f) => parts.push(f),
                        None => failed = true,
                    }
                    // In a chain the right side is the next left side.
                    lhs = (rhs, rhs_e.span);
                }
                if failed {
                    Typed::Error
                } else {
                    Typed::Bool(Formula::and(parts))
                }
            }
        }
    }

    fn compare(&mut self, lhs: Typed, op: CmpOp, rhs: &Typed, span: Span) -> Option<Formula> {
        let int_literal = |t: &Term| match t {
            Term::Num(n) if *n >= 0.0 && n.fract() == 0.0 && *n < u32::MAX as f64 => {
                Some(*n as u32)
            }
            _ => None,
        };
        match (lhs, rhs) {
            (Typed::Error, _) | (_, Typed::Error) => None,
            (Typed::Num(a, da), Typed::Num(b, db)) => {
                self.same_dim(span, da, *db);
                Some(Formula::Cmp(a, op, b.clone()))
            }
            (Typed::Bool(f), Typed::Num(Term::Num(n), None))
                if matches!(op, CmpOp::Eq | CmpOp::Ne) && (*n == 0.0 || *n == 1.0) =>
            {
                // The paper's notation: `ego.indicators_left = 1`.
                let positive = (*n == 1.0) == (op == CmpOp::Eq);
                Some(if positive {
                    f
                } else {
                    Formula::Not(Box::new(f))
                })
            }
            (Typed::Bool(f), Typed::Bool(g)) if matches!(op, CmpOp::Eq | CmpOp::Ne) => {
                let same = Formula::Or(vec![
                    Formula::And(vec![f.clone(), g.clone()]),
                    Formula::And(vec![
                        Formula::Not(Box::new(f)),
                        Formula::Not(Box::new(g.clone())),
                    ]),
                ]);
                Some(if op == CmpOp::Eq {
                    same
                } else {
                    Formula::Not(Box::new(same))
                })
            }
            (Typed::Count(r), Typed::Empty) if matches!(op, CmpOp::Eq | CmpOp::Ne) => {
                Some(Formula::Count(Box::new(r), op, 0))
            }
            (Typed::Count(r), Typed::Num(t, _)) if int_literal(t).is_some() => {
                Some(Formula::Count(Box::new(r), op, int_literal(t).unwrap_or(0)))
            }
            (Typed::Empty, Typed::Count(r)) if matches!(op, CmpOp::Eq | CmpOp::Ne) => {
                Some(Formula::Count(Box::new(r.clone()), op, 0))
            }
            (l, r) => {
                let (a, b) = (Self::describe(&l), Self::describe(r));
                let mut d = Diagnostic::error(
                    "type-mismatch",
                    span,
                    format!("type mismatch: this compares {a} with {b}"),
                );
                if let Typed::Vec2(name) = &l {
                    d = d.with_help(format!(
                        "a vec2 is not a number: write `{name}.x` or `{name}.y`"
                    ));
                } else if let Typed::Vec2(name) = r {
                    d = d.with_help(format!(
                        "a vec2 is not a number: write `{name}.x` or `{name}.y`"
                    ));
                } else if matches!(l, Typed::Bool(_)) || matches!(r, Typed::Bool(_)) {
                    d = d.with_help("a bool can only be tested, negated, or compared with `= 1`, `= 0` or another bool");
                } else if matches!(l, Typed::Count(_)) || matches!(r, Typed::Count(_)) {
                    d = d.with_help(
                        "compare a count with `∅` or a whole number, e.g. `ego.inRange(left) = ∅`",
                    );
                }
                self.err(d);
                None
            }
        }
    }

    fn path(&mut self, segs: &[ast::Ident], scope: Scope) -> Typed {
        let head = &segs[0];
        let (cid, owner, rest, prefix): (ClassId, Owner, &[ast::Ident], String) = match scope {
            Scope::Class(cid) if self.model.classes[cid.0].attr(&head.name).is_some() => {
                (cid, Owner::This(cid), segs, String::new())
            }
            _ => {
                if let Some(r) = self.model.role(&head.name) {
                    if segs.len() == 1 {
                        let msg = format!("`{}` is a role, not a value", head.name);
                        let attrs: Vec<String> = self.model.classes[self.model.roles[r.0].class.0]
                            .attrs
                            .iter()
                            .map(|a| format!("`{}.{}`", head.name, a.name))
                            .collect();
                        self.err(
                            Diagnostic::error("type-mismatch", head.span, msg).with_help(format!(
                                "use one of its attributes: {}",
                                attrs.join(", ")
                            )),
                        );
                        return Typed::Error;
                    }
                    let cid = self.model.roles[r.0].class;
                    (cid, Owner::Role(r), &segs[1..], format!("{}.", head.name))
                } else if let Some(p) = self.model.params.iter().position(|p| p.name == head.name) {
                    if segs.len() > 1 {
                        self.err(Diagnostic::error(
                            "type-mismatch",
                            segs[1].span,
                            format!(
                                "parameter `{}` is a number and has no attribute `{}`",
                                head.name, segs[1].name
                            ),
                        ));
                        return Typed::Error;
                    }
                    let dim = self.model.params[p]
                        .unit
                        .as_deref()
                        .and_then(|u| units::parse_written(u).ok().map(|x| x.1));
                    return Typed::Num(Term::Param(ParamId(p)), dim);
                } else {
                    return self.unknown_name(segs, scope);
                }
            }
        };
        if self.poisoned.contains(&cid) {
            return Typed::Error;
        }
        let class = &self.model.classes[cid.0];
        let attr_id = &rest[0];
        let Some(a) = class.attr(&attr_id.name) else {
            let owners: Vec<&str> = self
                .model
                .classes
                .iter()
                .filter(|c| c.attr(&attr_id.name).is_some())
                .map(|c| c.name.as_str())
                .collect();
            let role = prefix.trim_end_matches('.');
            if !owners.is_empty() && !role.is_empty() {
                let msg = format!(
                    "role `{role}` is a `{}`, which has no attribute `{}`",
                    class.name, attr_id.name
                );
                let help = format!(
                    "`{}` is an attribute of `{}`; use a role of that class",
                    attr_id.name,
                    owners.join("`, `")
                );
                self.err(
                    Diagnostic::error("attribute-not-in-class", attr_id.span, msg).with_help(help),
                );
            } else {
                let help = suggestion(
                    "attribute",
                    &attr_id.name,
                    class.attrs.iter().map(|a| a.name.as_str()),
                );
                let msg = format!("class `{}` has no attribute `{}`", class.name, attr_id.name);
                self.err(Diagnostic::error("unknown-attribute", attr_id.span, msg).with_help(help));
            }
            return Typed::Error;
        };
        let attr = &class.attrs[a.0];
        let dim = attr
            .unit
            .as_deref()
            .and_then(|u| units::parse_written(u).ok().map(|x| x.1));
        let full = format!("{prefix}{}", attr.name);
        match (attr.ty, rest.get(1)) {
            (Type::Vec2, None) => Typed::Vec2(full),
            (Type::Vec2, Some(c)) => {
                let comp = match c.name.as_str() {
                    "x" => Comp::X,
                    "y" => Comp::Y,
                    _ => {
                        self.err(
                            Diagnostic::error(
                                "unknown-attribute",
                                c.span,
                                format!("a vec2 has no component `{}`", c.name),
                            )
                            .with_help("its components are `x` (along the road) and `y` (lateral)"),
                        );
                        return Typed::Error;
                    }
                };
                if let Some(extra) = rest.get(2) {
                    self.err(Diagnostic::error(
                        "type-mismatch",
                        extra.span,
                        format!(
                            "`{full}.{}` is a number and has no attribute `{}`",
                            c.name, extra.name
                        ),
                    ));
                    return Typed::Error;
                }
                Typed::Num(Term::Var(owner.var(Field { attr: a, comp })), dim)
            }
            (ty, Some(extra)) => {
                self.err(Diagnostic::error(
                    "type-mismatch",
                    extra.span,
                    format!(
                        "`{full}` is a {} and has no component `{}`",
                        ty.name(),
                        extra.name
                    ),
                ));
                Typed::Error
            }
            (Type::Bool, None) => Typed::Bool(Formula::Bool(owner.var(Field {
                attr: a,
                comp: Comp::Whole,
            }))),
            (_, None) => Typed::Num(
                Term::Var(owner.var(Field {
                    attr: a,
                    comp: Comp::Whole,
                })),
                dim,
            ),
        }
    }

    fn unknown_name(&mut self, segs: &[ast::Ident], scope: Scope) -> Typed {
        let head = &segs[0];
        if segs.len() > 1 {
            let help = suggestion(
                "role",
                &head.name,
                self.model.roles.iter().map(|r| r.name.as_str()),
            );
            self.err(
                Diagnostic::error(
                    "unknown-role",
                    head.span,
                    format!("unknown role `{}`", head.name),
                )
                .with_help(help),
            );
        } else {
            let mut known: Vec<&str> = self.model.params.iter().map(|p| p.name.as_str()).collect();
            if let Scope::Class(c) = scope {
                known.extend(
                    self.model.classes[c.0]
                        .attrs
                        .iter()
                        .map(|a| a.name.as_str()),
                );
            }
            let mut help = suggestion("parameter", &head.name, known.iter().copied());
            if self.model.classes[self.model.roles[0].class.0]
                .attr(&head.name)
                .is_some()
            {
                help = format!("did you mean `ego.{}`?", head.name);
            }
            self.err(
                Diagnostic::error(
                    "unknown-parameter",
                    head.span,
                    format!("unknown parameter `{}`", head.name),
                )
                .with_help(help),
            );
        }
        Typed::Error
    }

    fn call(
        &mut self,
        target: &[ast::Ident],
        func: &ast::Ident,
        args: &[ast::Ident],
        span: Span,
    ) -> Typed {
        let Some(head) = target.first() else {
            self.err(
                Diagnostic::error(
                    "unknown-function",
                    func.span,
                    format!("`{}` is called on nothing", func.name),
                )
                .with_help(format!("call it on a role, e.g. `ego.{}(…)`", func.name)),
            );
            return Typed::Error;
        };
        let Some(role) = self.role_id(head) else {
            return Typed::Error;
        };
        if target.len() > 1 {
            self.err(Diagnostic::error(
                "type-mismatch",
                target[1].span,
                "functions are called on a role, e.g. `ego.inRange(left)`",
            ));
            return Typed::Error;
        }
        let cid = self.model.roles[role.0].class;
        if self.poisoned.contains(&cid) {
            return Typed::Error;
        }
        let class = &self.model.classes[cid.0];
        let Some(f) = class
            .functions
            .iter()
            .find(|f| f.name == func.name)
            .cloned()
        else {
            let help = suggestion(
                "function",
                &func.name,
                class.functions.iter().map(|f| f.name.as_str()),
            );
            let msg = format!("class `{}` has no function `{}`", class.name, func.name);
            self.err(Diagnostic::error("unknown-function", func.span, msg).with_help(help));
            return Typed::Error;
        };
        if args.len() != f.params.len() {
            self.err(Diagnostic::error(
                "wrong-arity",
                span,
                format!(
                    "`{}` takes {} argument(s), not {}",
                    f.name,
                    f.params.len(),
                    args.len()
                ),
            ));
            return Typed::Error;
        }
        let subst = |name: &str| -> ast::Ident {
            let i = f.params.iter().position(|p| p == name);
            match i {
                Some(i) => args[i].clone(),
                None => ast::Ident {
                    name: name.to_string(),
                    span,
                },
            }
        };
        let from = subst(&f.from);
        let to = f.to.as_deref().map(subst);
        let via = Some((f.name.clone(), from.name.clone()));
        match self.region_with(
            f.counted,
            f.road,
            &from,
            to.as_ref(),
            f.within.clone(),
            role,
            span,
            via,
        ) {
            Some(r) => Typed::Count(r),
            None => Typed::Error,
        }
    }

    // ---- charts ----

    fn manoeuvres(&mut self) {
        let mut idx: Vec<usize> = self.manoeuvre_decls.keys().copied().collect();
        idx.sort();
        for i in idx {
            let decl = self.manoeuvre_decls[&i];
            if let Some(chart) = self.manoeuvre_chart(i) {
                self.model.manoeuvres.push(Manoeuvre {
                    name: decl.name.name.clone(),
                    description: decl.description.clone(),
                    chart,
                    span: decl.name.span,
                });
            }
        }
    }

    fn manoeuvre_chart(&mut self, i: usize) -> Option<Chart> {
        match self.manoeuvre_state.get(&i) {
            Some(Lowering::Done(c)) => return c.clone(),
            Some(Lowering::InProgress) => {
                let decl = self.manoeuvre_decls[&i];
                self.err(
                    Diagnostic::error(
                        "recursive-chart",
                        decl.name.span,
                        format!("manoeuvre `{}` refers to itself", decl.name.name),
                    )
                    .with_help("a chart is finite: remove the reference cycle"),
                );
                self.manoeuvre_state.insert(i, Lowering::Done(None));
                return None;
            }
            None => {}
        }
        self.manoeuvre_state.insert(i, Lowering::InProgress);
        let decl = self.manoeuvre_decls[&i];
        let chart = self.chart(&decl.chart);
        if self.manoeuvre_state.get(&i) == Some(&Lowering::InProgress) {
            self.manoeuvre_state
                .insert(i, Lowering::Done(chart.clone()));
        }
        chart
    }

    fn chart(&mut self, c: &ast::Chart) -> Option<Chart> {
        match c {
            ast::Chart::Node(body) => Some(Chart::Node(self.node(body, None, None))),
            ast::Chart::Ref(id) => match self.charts.get(&id.name).copied() {
                Some((ChartName::Situation(s), _)) => {
                    Some(Chart::Node(self.model.situations[s.0].node))
                }
                Some((ChartName::Node(n), _)) => Some(Chart::Node(n)),
                Some((ChartName::Manoeuvre(i), _)) => self.manoeuvre_chart(i),
                None => {
                    let names: Vec<String> = self.charts.keys().cloned().collect();
                    let help = suggestion("chart", &id.name, names.iter().map(|s| s.as_str()));
                    self.err(
                        Diagnostic::error(
                            "unknown-manoeuvre",
                            id.span,
                            format!("no manoeuvre, situation or node is named `{}`", id.name),
                        )
                        .with_help(help),
                    );
                    None
                }
            },
            ast::Chart::Seq(parts, _) | ast::Chart::Alt(parts, _) | ast::Chart::Par(parts, _) => {
                let lowered: Vec<Option<Chart>> = parts.iter().map(|p| self.chart(p)).collect();
                let lowered: Option<Vec<Chart>> = lowered.into_iter().collect();
                let lowered = lowered?;
                Some(match c {
                    ast::Chart::Seq(..) => Chart::Seq(lowered),
                    ast::Chart::Alt(..) => Chart::Alt(lowered),
                    _ => Chart::Par(lowered),
                })
            }
            ast::Chart::Not(inner, _) => self.chart(inner).map(|c| Chart::Not(Box::new(c))),
        }
    }

    /// A manoeuvre's roles must be bound by its explanation's context: a manoeuvre
    /// inherits the binding that made the context true (docs/semantics.md, roles), and has no
    /// object for a role the context never mentions.
    fn inherited_roles(
        &mut self,
        ed: &ast::ExplanationDecl,
        context: SituationId,
        m: &ast::Ident,
        id: ManoeuvreId,
    ) {
        // After an error the context's node may lack clauses, and so roles: no guesses.
        if self.diags.iter().any(Diagnostic::is_error) {
            return;
        }
        let bound = self.model.nodes[self.model.situations[context.0].node.0].roles();
        let roles = self.model.chart_roles(&self.model.manoeuvres[id.0].chart);
        for r in roles {
            if r == crate::EGO || bound.contains(&r) {
                continue;
            }
            let (role, situation) = (
                self.model.roles[r.0].name.clone(),
                self.model.situations[context.0].name.clone(),
            );
            self.err(
                Diagnostic::error(
                    "unbound-role",
                    m.span,
                    format!(
                        "manoeuvre `{}` uses role `{role}`, which context `{situation}` of explanation `{}` does not bind",
                        m.name, ed.name.name
                    ),
                )
                .with_help(format!(
                    "a manoeuvre inherits the binding of its context; mention `{role}` in `{situation}`, or leave it out of `{}`",
                    m.name
                )),
            );
        }
    }

    fn explanations(&mut self, file: &ast::SpecFile) {
        let mut seen: HashMap<String, Span> = HashMap::new();
        let mut used = vec![false; self.model.manoeuvres.len()];
        for item in &file.items {
            let ast::Item::Explanation(ed) = item else {
                continue;
            };
            if let Some(first) = seen.get(&ed.name.name) {
                let first = *first;
                self.duplicate("explanation", &ed.name, first);
                continue;
            }
            seen.insert(ed.name.name.clone(), ed.name.span);
            let context = match &ed.context {
                None => {
                    self.err(
                        Diagnostic::error(
                            "missing-context",
                            ed.name.span,
                            format!("explanation `{}` has no context", ed.name.name),
                        )
                        .with_help("name the situation it explains, e.g. `context S2`"),
                    );
                    None
                }
                Some(c) => match self.charts.get(&c.name).copied() {
                    Some((ChartName::Situation(s), _)) => Some(s),
                    Some(_) => {
                        self.err(
                            Diagnostic::error(
                                "type-mismatch",
                                c.span,
                                format!("the context `{}` is not a situation", c.name),
                            )
                            .with_help("a context is a one-node chart declared with `situation`"),
                        );
                        None
                    }
                    None => {
                        let help = suggestion(
                            "situation",
                            &c.name,
                            self.model.situations.iter().map(|s| s.name.as_str()),
                        );
                        self.err(
                            Diagnostic::error(
                                "unknown-situation",
                                c.span,
                                format!("no situation is named `{}`", c.name),
                            )
                            .with_help(help),
                        );
                        None
                    }
                },
            };
            let mut sets = [Vec::new(), Vec::new()];
            for (k, (list, what)) in [
                (&ed.expectable, "expectable"),
                (&ed.unexpectable, "unexpectable"),
            ]
            .into_iter()
            .enumerate()
            {
                if list.is_empty() {
                    self.err(
                        Diagnostic::error(
                            "empty-manoeuvre-set",
                            ed.name.span,
                            format!("explanation `{}` has no {what} manoeuvre", ed.name.name),
                        )
                        .with_help(format!("an explanation E = (S, F_E, F_V) needs both sets non-empty; add `{what} <manoeuvre>`")),
                    );
                }
                for m in list {
                    match self.model.manoeuvre(&m.name) {
                        Some(id) => {
                            used[id.0] = true;
                            sets[k].push(id);
                            if let Some(s) = context {
                                self.inherited_roles(ed, s, m, id);
                            }
                        }
                        None if matches!(
                            self.charts.get(&m.name),
                            Some((ChartName::Manoeuvre(_), _))
                        ) => {}
                        None => {
                            let help = suggestion(
                                "manoeuvre",
                                &m.name,
                                self.model.manoeuvres.iter().map(|m| m.name.as_str()),
                            );
                            self.err(
                                Diagnostic::error(
                                    "unknown-manoeuvre",
                                    m.span,
                                    format!("no manoeuvre is named `{}`", m.name),
                                )
                                .with_help(help),
                            );
                        }
                    }
                }
            }
            if let Some(context) = context {
                let [expectable, unexpectable] = sets;
                self.model.explanations.push(Explanation {
                    name: ed.name.name.clone(),
                    description: ed.description.clone(),
                    context,
                    expectable,
                    unexpectable,
                    span: ed.name.span,
                });
            }
        }
        for (i, u) in used.iter().enumerate() {
            if !u {
                let m = &self.model.manoeuvres[i];
                let d = Diagnostic::warning(
                    "unused",
                    m.span,
                    format!("manoeuvre `{}` belongs to no explanation", m.name),
                )
                .with_help(
                    "list it as `expectable` or `unexpectable` in an explanation, or remove it",
                );
                self.diags.push(d);
            }
        }
    }
}

/// Whose attribute a path names.
#[derive(Clone, Copy)]
enum Owner {
    This(ClassId),
    Role(RoleId),
}

impl Owner {
    fn var(self, f: Field) -> Var {
        match self {
            Owner::This(c) => Var::This(c, f),
            Owner::Role(r) => Var::Role(r, f),
        }
    }
}

fn flatten(a: Formula, b: Formula, conj: bool) -> Formula {
    let mut parts = Vec::new();
    for f in [a, b] {
        match f {
            Formula::And(fs) if conj => parts.extend(fs),
            Formula::Or(fs) if !conj => parts.extend(fs),
            other => parts.push(other),
        }
    }
    if conj {
        Formula::And(parts)
    } else {
        Formula::Or(parts)
    }
}

/// The symbol a class gets when the dictionary says nothing of it.
fn default_symbol(class: &Class) -> Symbol {
    let pos = class
        .attr("pos")
        .filter(|a| class.attrs[a.0].ty == Type::Vec2);
    if !class.lanes.is_empty() {
        let mut lines: Vec<AttrId> = Vec::new();
        for l in &class.lanes {
            for a in [l.lo, l.hi] {
                if !lines.contains(&a) {
                    lines.push(a);
                }
            }
        }
        let n = lines.len();
        return Symbol {
            shape: "road".into(),
            colour: "grey".into(),
            anchors: Vec::new(),
            lines: lines
                .into_iter()
                .enumerate()
                .map(|(i, a)| {
                    (
                        a,
                        if i == 0 || i + 1 == n {
                            "solid"
                        } else {
                            "dashed"
                        }
                        .to_string(),
                    )
                })
                .collect(),
            blobs: Vec::new(),
        };
    }
    Symbol {
        shape: if pos.is_some() { "car" } else { "box" }.into(),
        colour: "grey".into(),
        anchors: pos
            .map(|a| vec![("centre".to_string(), a)])
            .unwrap_or_default(),
        lines: Vec::new(),
        blobs: Vec::new(),
    }
}

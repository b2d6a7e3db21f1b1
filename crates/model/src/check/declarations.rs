//! Declarations: classes and their attributes, lanes, counting functions and invariants; roles, parameters and the symbol dictionary.

use tscx_reporting::{unknown, Diagnostic, Span};
use tscx_syntax::ast::{self};

use super::*;
use crate::units::{self, Dim};

impl<'a> Checker<'a> {
    pub(super) fn classes(&mut self, file: &ast::SpecFile) {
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
                        self.err(unknown(
                            "unknown-type",
                            ty.span,
                            "type",
                            other,
                            ["real", "int", "bool", "vec2"],
                        ));
                        None
                    }
                };
                let unit_name = unit.as_ref().map(|u| u.to_string());
                if let Some(u) = unit {
                    match units::parse(&u.num, u.den.as_deref()) {
                        Err(bad) => {
                            self.err(unknown("unknown-unit", u.span, "unit", &bad.0, units::unit_names()));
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
                            this.err(
                                unknown(
                                    "unknown-attribute",
                                    id.span,
                                    "attribute",
                                    &id.name,
                                    class.attrs.iter().map(|a| a.name.as_str()),
                                )
                                .with_message(format!(
                                    "class `{}` has no attribute `{}`",
                                    class.name, id.name
                                )),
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

    pub(super) fn class_id(&mut self, id: &ast::Ident) -> ClassId {
        if let Some(c) = self.model.class(&id.name) {
            return c;
        }
        self.err(unknown(
            "unknown-class",
            id.span,
            "class",
            &id.name,
            self.model.classes.iter().map(|c| c.name.as_str()),
        ));
        self.poison(&id.name, id.span)
    }

    /// A stand-in class for an undeclared one, so checking can go on quietly.
    pub(super) fn poison(&mut self, name: &str, span: Span) -> ClassId {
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

    pub(super) fn roles(&mut self, file: &ast::SpecFile) {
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

    /// `phrase NAME "…" de "…"`: NAME is a role, a manoeuvre or a situation; a role's German words
    /// begin with their article, which gives the noun's gender.
    pub(super) fn phrases(&mut self, file: &ast::SpecFile) {
        for item in &file.items {
            let ast::Item::Phrase { name, en, de, span } = item else {
                continue;
            };
            let target = match (
                self.model.role(&name.name),
                self.model.manoeuvre(&name.name),
                self.model.situation(&name.name),
            ) {
                (Some(r), _, _) => PhraseFor::Role(r),
                (None, Some(m), _) => PhraseFor::Manoeuvre(m),
                (None, None, Some(s)) => PhraseFor::Situation(s),
                (None, None, None) => {
                    let known: Vec<String> = (self.model.roles.iter().map(|r| r.name.clone()))
                        .chain(self.model.manoeuvres.iter().map(|m| m.name.clone()))
                        .chain(self.model.situations.iter().map(|m| m.name.clone()))
                        .collect();
                    self.err(unknown(
                        "unknown-name",
                        name.span,
                        "role, manoeuvre or situation",
                        &name.name,
                        known.iter().map(String::as_str),
                    ));
                    continue;
                }
            };
            if self.model.phrases.iter().any(|p| p.target == target) {
                self.err(Diagnostic::error(
                    "duplicate",
                    name.span,
                    format!("`{}` has a phrase already", name.name),
                ));
                continue;
            }
            if en.name.trim().is_empty() {
                self.err(Diagnostic::error("empty", en.span, "a phrase needs words"));
                continue;
            }
            if let (PhraseFor::Role(_), Some(d)) = (target, de) {
                let article = d.name.split_whitespace().next().unwrap_or("");
                if !["der", "die", "das"].contains(&article) {
                    self.err(
                        Diagnostic::error(
                            "phrase-article",
                            d.span,
                            format!("the German words for role `{}` begin with `{article}`, not with their article", name.name),
                        )
                        .with_help("begin with der, die or das (`de \"der Transporter\"`): the article gives the noun's gender"),
                    );
                    continue;
                }
            }
            self.model.phrases.push(Phrase {
                target,
                en: en.name.clone(),
                de: de.as_ref().map(|d| d.name.clone()),
                span: *span,
            });
        }
    }

    pub(super) fn params(&mut self, file: &ast::SpecFile) {
        // By name, so that a spec of many thousand parameters is checked in linear time.
        let mut seen: std::collections::HashMap<&str, Span> = std::collections::HashMap::new();
        for item in &file.items {
            let ast::Item::Param { name, value, .. } = item else {
                continue;
            };
            if let Some(&first) = seen.get(name.name.as_str()) {
                self.duplicate("parameter", name, first);
                continue;
            }
            seen.insert(&name.name, name.span);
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
    pub(super) fn quantity(&mut self, q: &ast::Quantity) -> (f64, Option<Dim>) {
        match &q.unit {
            None => (q.value, None),
            Some(u) => match units::parse(&u.num, u.den.as_deref()) {
                Ok((f, d)) => (q.value * f, Some(d)),
                Err(bad) => {
                    self.err(unknown(
                        "unknown-unit",
                        u.span,
                        "unit",
                        &bad.0,
                        units::unit_names(),
                    ));
                    (q.value, None)
                }
            },
        }
    }

    pub(super) fn class_bodies(&mut self, file: &ast::SpecFile) {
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

    pub(super) fn symbols(&mut self, file: &ast::SpecFile) {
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

    pub(super) fn colour(&mut self, c: &ast::Ident) -> String {
        const NAMES: &[&str] = &[
            "blue", "red", "green", "yellow", "orange", "grey", "gray", "black", "white", "purple",
            "brown", "cyan", "magenta",
        ];
        let ok = NAMES.contains(&c.name.as_str())
            || (c.name.starts_with('#')
                && matches!(c.name.len(), 4 | 7)
                && c.name[1..].chars().all(|ch| ch.is_ascii_hexdigit()));
        if !ok {
            let d = unknown(
                "unknown-colour",
                c.span,
                "colour",
                &c.name,
                NAMES.iter().copied(),
            );
            self.err(d.with_help_suffix(" (or a hex colour such as \"#1f77b4\")"));
        }
        c.name.clone()
    }

    pub(super) fn symbol(&mut self, cid: ClassId, features: &[ast::SymbolFeature]) -> Symbol {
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
                        self.err(unknown(
                            "unknown-shape",
                            s.span,
                            "shape",
                            &s.name,
                            SHAPES.iter().copied(),
                        ));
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
                        self.err(unknown(
                            "unknown-style",
                            style.span,
                            "line style",
                            &style.name,
                            ["solid", "dashed"],
                        ));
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
                        self.err(unknown(
                            "unknown-position",
                            at.span,
                            "position",
                            &at.name,
                            PLACES.iter().copied(),
                        ));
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

    pub(super) fn class_attr_of_type(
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
                let d = unknown(
                    "unknown-attribute",
                    id.span,
                    "attribute",
                    &id.name,
                    class.attrs.iter().map(|a| a.name.as_str()),
                );
                let msg = format!("class `{}` has no attribute `{}`", class.name, id.name);
                self.err(d.with_message(msg));
                None
            }
        }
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

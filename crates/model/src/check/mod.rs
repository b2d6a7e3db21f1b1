//! Name resolution and type checking: syntax tree in, typed [`Model`] and diagnostics out.
//!
//! The checker reports every problem it finds and keeps going; a declaration with an error
//! is still entered under its name, so that one mistake does not cause a cascade.

use std::collections::HashMap;

use tscx_reporting::{Diagnostic, Span};
use tscx_syntax::ast::{self};

use crate::formula::{Formula, Region, Term};
use crate::units::Dim;
use crate::*;

mod charts;
mod declarations;
mod expressions;
mod nodes;

/// Check a syntax tree: the model (complete only without errors) and every diagnostic.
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
            phrases: Vec::new(),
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
        self.phrases(file);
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
}

//! Charts and explanations: manoeuvres as sequences, alternatives and parallels of nodes; explanations that tie a context to its manoeuvres.

use tscx_reporting::{unknown, Diagnostic, Span};
use tscx_syntax::ast::{self};

use super::*;

impl<'a> Checker<'a> {
    pub(super) fn manoeuvres(&mut self) {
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

    pub(super) fn manoeuvre_chart(&mut self, i: usize) -> Option<Chart> {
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

    pub(super) fn chart(&mut self, c: &ast::Chart) -> Option<Chart> {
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
                    self.err(
                        unknown(
                            "unknown-manoeuvre",
                            id.span,
                            "chart",
                            &id.name,
                            names.iter().map(|s| s.as_str()),
                        )
                        .with_message(format!(
                            "no manoeuvre, situation or node is named `{}`",
                            id.name
                        )),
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
    pub(super) fn inherited_roles(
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

    pub(super) fn explanations(&mut self, file: &ast::SpecFile) {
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
                        self.err(
                            unknown(
                                "unknown-situation",
                                c.span,
                                "situation",
                                &c.name,
                                self.model.situations.iter().map(|s| s.name.as_str()),
                            )
                            .with_message(format!("no situation is named `{}`", c.name)),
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
                            self.err(
                                unknown(
                                    "unknown-manoeuvre",
                                    m.span,
                                    "manoeuvre",
                                    &m.name,
                                    self.model.manoeuvres.iter().map(|m| m.name.as_str()),
                                )
                                .with_message(format!("no manoeuvre is named `{}`", m.name)),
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

//! Where a manoeuvre starts: the nodes a context implies (for the onset of a manoeuvre),
//! manoeuvres that cannot start from their context, and lanes without an order.

use tscx_model::{Chart, ClassId, Model, NodeId, Severity};
use z3::ast::Bool;
use z3::SatResult;

use super::{union_roles, Cx, Tracked};
use crate::encode::{EncodeError, Universe, Vars};
use crate::{Clause, Finding, Kind, Options};

/// For each explanation (by index), the nodes of its manoeuvres that its context
/// implies: every situation of the context, under the binding that satisfies it,
/// satisfies the node too. A manoeuvre's onset is the first frame of its first node
/// not among them. A query the solver cannot decide counts as not implied.
pub fn implied(model: &Model, options: &Options) -> Vec<(usize, NodeId)> {
    // No finding comes of this: only queries.
    let mut none = |_: Finding| {};
    let mut cx = Cx::new(model, options, &mut none);
    let mut out = Vec::new();
    for (ei, e) in model.explanations.iter().enumerate() {
        let context = model.situations[e.context.0].node;
        let mut nodes = Vec::new();
        for m in e.expectable.iter().chain(&e.unexpectable) {
            model.manoeuvres[m.0].chart.nodes(&mut nodes);
        }
        nodes.sort();
        nodes.dedup();
        for n in nodes {
            if cx.implies(context, n) == Ok(true) {
                out.push((ei, n));
            }
        }
    }
    out
}

/// What comes next after each explanation: for each expectable manoeuvre, the other
/// explanations whose context a situation of its last node can be in, under the same
/// binding (the manoeuvre inherits the context's). Decided with the solver; the
/// explanation model's own prediction of the next context, which no kinematics can give
/// when a decision (an indicator switched on) enters it.
#[derive(Clone, Debug, PartialEq)]
pub struct Next {
    /// The explanation, by index.
    pub explanation: usize,
    /// Its expectable manoeuvre.
    pub manoeuvre: String,
    /// The explanations (by index) whose contexts the manoeuvre's end can be in.
    pub next: Vec<usize>,
}

/// The explanation model's "what comes next" graph ([`Next`]), one entry per
/// explanation and expectable manoeuvre whose chart is a set of node sequences.
pub fn next_contexts(model: &Model, options: &Options) -> Vec<Next> {
    let mut none = |_: Finding| {};
    let mut cx = Cx::new(model, options, &mut none);
    let mut out = Vec::new();
    for (ei, e) in model.explanations.iter().enumerate() {
        for m in &e.expectable {
            let man = &model.manoeuvres[m.0];
            let Some(seqs) = sequences(&man.chart) else {
                continue;
            };
            let mut lasts: Vec<NodeId> = seqs.iter().filter_map(|s| s.last().copied()).collect();
            lasts.sort();
            lasts.dedup();
            let mut next = Vec::new();
            for (fi, f) in model.explanations.iter().enumerate() {
                if fi == ei || f.context == e.context {
                    continue;
                }
                let ctx = model.situations[f.context.0].node;
                if lasts.iter().any(|&n| cx.meets(n, ctx) == Ok(true)) {
                    next.push(fi);
                }
            }
            out.push(Next {
                explanation: ei,
                manoeuvre: man.name.clone(),
                next,
            });
        }
    }
    out
}

/// The node sequences a chart's matches are made of, if it has no `par` or `not`.
fn sequences(c: &Chart) -> Option<Vec<Vec<NodeId>>> {
    const LIMIT: usize = 64;
    match c {
        Chart::Node(n) => Some(vec![vec![*n]]),
        Chart::Alt(parts) => {
            let mut out = Vec::new();
            for p in parts {
                out.extend(sequences(p)?);
            }
            (out.len() <= LIMIT).then_some(out)
        }
        Chart::Seq(parts) => {
            let mut acc: Vec<Vec<NodeId>> = vec![Vec::new()];
            for p in parts {
                let alts = sequences(p)?;
                acc = acc
                    .iter()
                    .flat_map(|a| alts.iter().map(move |b| [a.as_slice(), b].concat()))
                    .collect();
                if acc.len() > LIMIT {
                    return None;
                }
            }
            Some(acc)
        }
        Chart::Par(_) | Chart::Not(_) => None,
    }
}

impl Cx<'_> {
    /// Whether `context` implies `node` under one binding of their roles. Nowhere-boxes
    /// count over extra objects, so that "no car in the left lane" is not implied by a
    /// context that only speaks of the cars it binds.
    fn implies(&mut self, context: NodeId, node: NodeId) -> Result<bool, EncodeError> {
        Ok(self.together(context, node, false, "implies")? == SatResult::Unsat)
    }

    /// Whether a situation satisfies both nodes under one binding.
    fn meets(&mut self, a: NodeId, b: NodeId) -> Result<bool, EncodeError> {
        Ok(self.together(a, b, true, "meets")? == SatResult::Sat)
    }

    /// `a ∧ b` (or `a ∧ ¬b`) under the identity binding of their roles, over ego, one
    /// object per role and the extra objects of every class they count.
    fn together(
        &mut self,
        a: NodeId,
        b: NodeId,
        both: bool,
        what: &str,
    ) -> Result<SatResult, EncodeError> {
        let model = self.model;
        let mut counted: Vec<ClassId> = Vec::new();
        for n in [a, b] {
            for e in &model.nodes[n.0].elements {
                e.clause.visit_regions(&mut |r| counted.push(r.class));
            }
        }
        counted.sort();
        counted.dedup();
        let extra: Vec<(ClassId, usize)> = (counted.iter())
            .map(|c| (*c, self.options.extra_objects))
            .collect();
        let u = Universe::new(model, &union_roles(model, &[a, b]), &extra);
        let vars = Vars::new(model, &u, "", None);
        let bind = u.role_object.clone();
        let solver = self.solver();
        self.invariants(&u, &[&vars], &solver, None)?;
        solver.assert(self.exact.node(a, &vars, &bind)?);
        let second = self.exact.node(b, &vars, &bind)?;
        solver.assert(if both { second } else { second.not() });
        let name = format!("{what}-{}-{}", a.0, b.0);
        Ok(self.log.check(&name, &solver, &[]))
    }

    // ---- cannot-start ----

    pub(super) fn cannot_start(&mut self, vacuous: &std::collections::HashSet<NodeId>) {
        let model = self.model;
        for e in &model.explanations {
            let context = model.situations[e.context.0].node;
            if vacuous.contains(&context) {
                continue;
            }
            for m in e.expectable.iter().chain(&e.unexpectable) {
                let man = &model.manoeuvres[m.0];
                let Some(seqs) = sequences(&man.chart) else {
                    continue;
                };
                if seqs.iter().flatten().any(|n| vacuous.contains(n)) {
                    continue;
                }
                match self.start_from(&e.name, context, &man.name, &seqs) {
                    Ok(None) => {}
                    Ok(Some(core)) => {
                        let ctx = &model.situations[e.context.0].name;
                        self.findings.push(Finding {
                            kind: Kind::CannotStart,
                            severity: Severity::Warning,
                            subjects: vec![e.name.clone(), man.name.clone()],
                            message: format!(
                                "explanation {}: no continuous evolution from a situation of {ctx} performs {}, so it can never be observed after the context: {}",
                                e.name,
                                man.name,
                                if core.len() == 1 {
                                    "this clause and the class invariants rule it out".to_string()
                                } else {
                                    format!("these {} clauses rule it out", core.len())
                                }
                            ),
                            span: man.span,
                            clauses: core,
                            witness: Vec::new(),
                            confirmed: None,
                        });
                    }
                    Err(err) => self.skipped.push(format!(
                        "whether {} can start from {}: {}",
                        man.name, model.situations[e.context.0].name, err.0
                    )),
                }
            }
        }
    }

    /// `None` when some sequence of the manoeuvre can start from the context; otherwise
    /// the clauses that rule the first sequence out. The query asks for the boundary
    /// situations of a continuous evolution: one between the context and the first node
    /// (their closures meet on the real-valued attributes, as in the jump check), and one
    /// between each pair of consecutive nodes. A node's own region is taken to connect
    /// the two boundaries it lies between.
    fn start_from(
        &mut self,
        explanation: &str,
        context: NodeId,
        manoeuvre: &str,
        seqs: &[Vec<NodeId>],
    ) -> Result<Option<Vec<Clause>>, EncodeError> {
        let model = self.model;
        let mut first_core = None;
        for (si, seq) in seqs.iter().enumerate() {
            let mut nodes = vec![context];
            nodes.extend(seq);
            let u = Universe::new(model, &union_roles(model, &nodes), &[]);
            let bind = u.role_object.clone();
            let solver = self.solver();
            // One literal per (node, clause), asserted at every boundary the node touches.
            let mut tracked: Vec<Tracked> = Vec::new();
            let mut lit_of: std::collections::HashMap<(NodeId, usize), usize> =
                std::collections::HashMap::new();
            let mut frames: Vec<Vars> = Vec::new();
            for (k, w) in nodes.windows(2).enumerate() {
                let before = Vars::new(model, &u, &format!("b{k}.before."), None);
                let after = Vars::new(model, &u, &format!("b{k}.after."), Some(&before));
                for (n, vars) in [(w[0], &before), (w[1], &after)] {
                    for (ci, el) in model.nodes[n.0].elements.iter().enumerate() {
                        let f = self.closure.formula(&el.clause, vars, &bind, None, true)?;
                        let idx = *lit_of.entry((n, ci)).or_insert_with(|| {
                            let subject = if n == context {
                                model.situations.iter().find(|s| s.node == n).map_or_else(
                                    || self.node_label(n),
                                    |s| format!("context {}", s.name),
                                )
                            } else {
                                self.node_label(n)
                            };
                            tracked.push(Tracked {
                                lit: Bool::new_const(format!("n{}c{ci}", n.0)),
                                clause: Clause {
                                    span: el.span,
                                    subject,
                                    text: model.formula_to_string(&el.clause),
                                },
                            });
                            tracked.len() - 1
                        });
                        solver.assert(tracked[idx].lit.implies(&f));
                    }
                }
                frames.push(before);
                frames.push(after);
            }
            let refs: Vec<&Vars> = frames.iter().collect();
            self.invariants(&u, &refs, &solver, Some(&mut tracked))?;
            let lits: Vec<Bool> = tracked.iter().map(|t| t.lit.clone()).collect();
            let name = format!("cannot-start-{explanation}-{manoeuvre}-{si}");
            match self.log.check(&name, &solver, &lits) {
                SatResult::Unsat => {
                    if first_core.is_none() {
                        let core = self.minimal_core(&solver, &tracked);
                        first_core =
                            Some(core.iter().map(|&k| tracked[k].clause.clone()).collect());
                    }
                }
                // Possible, or undecided (the log keeps why): no finding.
                _ => return Ok(None),
            }
        }
        Ok(first_core)
    }

    // ---- lane-order ----

    /// A lane whose line anchors the class invariants do not order (`lo < hi`) may have
    /// zero or negative width, and every finding about it is then meaningless.
    pub(super) fn lane_order(&mut self) {
        let model = self.model;
        for (ci, class) in model.classes.iter().enumerate() {
            if class.lanes.is_empty() {
                continue;
            }
            let u = Universe::new(model, &[], &[(ClassId(ci), 1)]);
            let Some(obj) = u.objects.iter().position(|o| o.class.0 == ci) else {
                continue;
            };
            let vars = Vars::new(model, &u, "", None);
            let solver = self.solver();
            if let Err(e) = self.invariants(&u, &[&vars], &solver, None) {
                self.skipped
                    .push(format!("lane order of {}: {}", class.name, e.0));
                continue;
            }
            let mut unordered = Vec::new();
            for lane in &class.lanes {
                let field = |attr| tscx_model::formula::Field {
                    attr,
                    comp: tscx_model::formula::Comp::Whole,
                };
                let (Some(crate::encode::Slot::Real(lo)), Some(crate::encode::Slot::Real(hi))) = (
                    vars.slot(obj, &field(lane.lo)),
                    vars.slot(obj, &field(lane.hi)),
                ) else {
                    continue;
                };
                let name = format!("lane-order-{}-{}", class.name, lane.name);
                let wide = lo.lt(hi);
                if self.log.check(&name, &solver, &[wide.not()]) != SatResult::Unsat {
                    unordered.push(lane);
                }
            }
            if unordered.is_empty() {
                continue;
            }
            let attr = |a: tscx_model::AttrId| class.attrs[a.0].name.clone();
            let orders: Vec<String> = (unordered.iter())
                .map(|l| format!("{} < {}", attr(l.lo), attr(l.hi)))
                .collect();
            self.findings.push(Finding {
                kind: Kind::LaneOrder,
                severity: Severity::Warning,
                subjects: vec![format!("class {}", class.name)],
                message: format!(
                    "class {}: no invariant orders the line anchors of lane{} {}, so a lane may have zero or negative width and findings about it are meaningless; add `invariant {}`",
                    class.name,
                    if unordered.len() == 1 { "" } else { "s" },
                    unordered.iter().map(|l| l.name.as_str()).collect::<Vec<_>>().join(", "),
                    orders.join(" ∧ ")
                ),
                span: unordered[0].span,
                clauses: unordered
                    .iter()
                    .map(|l| Clause {
                        span: l.span,
                        subject: format!("class {}", class.name),
                        text: format!("lane {} = {} .. {}", l.name, attr(l.lo), attr(l.hi)),
                    })
                    .collect(),
                witness: Vec::new(),
                confirmed: None,
            });
        }
    }
}

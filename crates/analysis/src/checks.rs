//! The checks. Each builds its queries over a universe, asks z3, and turns a model
//! into a witness (confirmed with the reference evaluator) or an unsat core into the
//! clauses that contradict each other.

use std::collections::{HashMap, HashSet};

use tscx_model::eval::{Evaluator as Reference, Truth};
use tscx_model::frame::Frame;
use tscx_model::{Chart, ClassId, Model, NodeId, RoleId, Severity, SituationId, Span};
use z3::ast::{Bool, Real};
use z3::{SatResult, Solver};

use crate::encode::{rational, Binding, EncodeError, Encoder, Universe, Vars};
use crate::solve::{frame, Log};
use crate::{Analysis, Clause, Finding, Kind, Options};

mod start;

pub use start::{implied, next_contexts, Next};

/// Run every check on a model; the findings come sorted (by kind, place, and the places
/// of their clauses).
pub fn analyse(model: &Model, options: &Options) -> Analysis {
    let mut findings = Vec::new();
    let mut analysis = analyse_each(model, options, &mut |f| findings.push(f));
    analysis.findings = findings;
    analysis
}

/// Run every check, handing each finding to `emit` as soon as its place in the sorted
/// order is known, and keep none: overlaps (first in the order, and the one check whose
/// findings grow with the square of the spec: 1,000 contexts that all overlap give
/// 499,500) go out as the solver finds them; the other checks' findings, linear in the
/// spec, are sorted and handed on at the end. `Analysis::findings` is left empty.
pub fn analyse_each(model: &Model, options: &Options, emit: &mut dyn FnMut(Finding)) -> Analysis {
    let mut cx = Cx::new(model, options, emit);
    let on = |k: Kind| options.checks.contains(&k);
    // Vacuous nodes are left out of the other checks, so they are always looked for.
    let vacuous = cx.vacuous(on(Kind::Vacuous));
    if on(Kind::Overlap) {
        cx.overlaps(&vacuous);
    }
    if on(Kind::Jump) {
        cx.jumps(&vacuous);
    }
    if on(Kind::Ambiguous) {
        cx.ambiguities();
    }
    if on(Kind::Uncovered) {
        cx.uncovered();
    }
    if on(Kind::CannotStart) {
        cx.cannot_start(&vacuous);
    }
    if on(Kind::LaneOrder) {
        cx.lane_order();
    }
    let mut findings = std::mem::take(&mut cx.findings);
    findings.sort_by_key(sort_key);
    for f in findings {
        (cx.emit)(f);
    }
    Analysis {
        findings: Vec::new(),
        query_count: cx.log.count,
        queries: cx.log.queries,
        undecided: cx.log.unknown,
        skipped: cx.skipped,
    }
}

/// The order of findings: by kind, then place, then the places of their clauses.
fn sort_key(f: &Finding) -> (Kind, u32, Vec<u32>) {
    let clauses = f.clauses.iter().map(|c| c.span.start).collect();
    (f.kind, f.span.start, clauses)
}

struct Cx<'m> {
    model: &'m Model,
    /// Where findings that need no sorting go at once (overlaps).
    emit: &'m mut dyn FnMut(Finding),
    options: &'m Options,
    exact: Encoder<'m>,
    closure: Encoder<'m>,
    reference: Reference<'m>,
    log: Log,
    findings: Vec<Finding>,
    skipped: Vec<String>,
    /// Who uses each node: situations, manoeuvres, the domain.
    users: Vec<Vec<String>>,
}

fn node_users(model: &Model) -> Vec<Vec<String>> {
    let mut users = vec![Vec::new(); model.nodes.len()];
    for s in &model.situations {
        users[s.node.0].push(s.name.clone());
    }
    for m in &model.manoeuvres {
        let mut nodes = Vec::new();
        m.chart.nodes(&mut nodes);
        nodes.dedup();
        for n in nodes {
            if !users[n.0].contains(&m.name) {
                users[n.0].push(m.name.clone());
            }
        }
    }
    if let Some(d) = model.domain {
        users[d.0].push("domain".into());
    }
    users
}

/// The contexts of the explanations, each situation once, with the explanations it opens.
fn contexts(model: &Model) -> Vec<(SituationId, Vec<String>)> {
    let mut out: Vec<(SituationId, Vec<String>)> = Vec::new();
    for e in &model.explanations {
        match out.iter_mut().find(|(s, _)| *s == e.context) {
            Some((_, names)) => names.push(e.name.clone()),
            None => out.push((e.context, vec![e.name.clone()])),
        }
    }
    out
}

/// The roles the nodes mention, sorted, each once.
pub(crate) fn union_roles(model: &Model, nodes: &[NodeId]) -> Vec<RoleId> {
    let mut roles: Vec<RoleId> = nodes
        .iter()
        .flat_map(|n| model.nodes[n.0].roles())
        .collect();
    roles.sort();
    roles.dedup();
    roles
}

/// A tracked clause of a query, for unsat cores.
struct Tracked {
    lit: Bool,
    clause: Clause,
}

impl<'m> Cx<'m> {
    fn new(model: &'m Model, options: &'m Options, emit: &'m mut dyn FnMut(Finding)) -> Cx<'m> {
        Cx {
            model,
            emit,
            options,
            exact: Encoder::new(model),
            closure: Encoder::closure(model),
            reference: Reference::new(model),
            log: Log {
                emit: options.emit_smt2,
                ..Log::default()
            },
            findings: Vec::new(),
            skipped: Vec::new(),
            users: node_users(model),
        }
    }

    /// A solver for linear real arithmetic (and integers when the model has them): the
    /// dedicated solver answers these small queries several times faster than the
    /// general one.
    fn solver(&self) -> Solver {
        let ints = self
            .model
            .classes
            .iter()
            .any(|c| c.attrs.iter().any(|a| a.ty == tscx_model::Type::Int));
        Solver::new_for_logic(if ints { "QF_LIRA" } else { "QF_LRA" }).unwrap_or_default()
    }

    /// `node in_left_lane_behind`, or `node 2 of P1_FV1` for an anonymous one.
    fn node_label(&self, n: NodeId) -> String {
        let model = self.model;
        if let Some(name) = &model.nodes[n.0].name {
            return format!("node {name}");
        }
        for m in &model.manoeuvres {
            let mut nodes = Vec::new();
            m.chart.nodes(&mut nodes);
            if let Some(k) = nodes.iter().position(|x| *x == n) {
                return format!("node {} of {}", k + 1, m.name);
            }
        }
        match self.users[n.0].first() {
            Some(user) => format!("the node of {user}"),
            None => "a node".into(),
        }
    }

    fn invariants(
        &mut self,
        u: &Universe,
        frames: &[&Vars],
        solver: &Solver,
        tracked: Option<&mut Vec<Tracked>>,
    ) -> Result<(), EncodeError> {
        let mut per_inv: Vec<(Vec<Bool>, Span, usize)> = Vec::new();
        for vars in frames {
            for (k, (f, span, obj)) in self.exact.invariants(u, vars)?.into_iter().enumerate() {
                match per_inv.get_mut(k) {
                    Some(p) => p.0.push(f),
                    None => per_inv.push((vec![f], span, obj)),
                }
            }
        }
        match tracked {
            None => {
                for (fs, _, _) in per_inv {
                    fs.iter().for_each(|f| solver.assert(f));
                }
            }
            Some(tracked) => {
                for (k, (fs, span, obj)) in per_inv.into_iter().enumerate() {
                    let lit = Bool::new_const(format!("invariant{k}"));
                    solver.assert(lit.implies(Bool::and(&fs)));
                    let class = &self.model.classes[u.objects[obj].class.0].name;
                    tracked.push(Tracked {
                        lit,
                        clause: Clause {
                            span,
                            subject: format!("class {class}"),
                            text: format!(
                                "invariant {} (of {})",
                                self.model.classes[u.objects[obj].class.0]
                                    .invariants
                                    .iter()
                                    .find(|(_, s)| *s == span)
                                    .map(|(f, _)| self.model.formula_to_string(f))
                                    .unwrap_or_default(),
                                u.objects[obj].id
                            ),
                        },
                    });
                }
            }
        }
        Ok(())
    }

    /// Deletion-based minimisation of z3's core: every clause left is needed.
    fn minimal_core(&mut self, solver: &Solver, tracked: &[Tracked]) -> Vec<usize> {
        let core: HashSet<String> = solver
            .get_unsat_core()
            .iter()
            .map(|b| b.to_string())
            .collect();
        let mut keep: Vec<usize> = (0..tracked.len())
            .filter(|&i| core.contains(&tracked[i].lit.to_string()))
            .collect();
        let mut i = 0;
        while i < keep.len() {
            let trial: Vec<usize> = keep
                .iter()
                .enumerate()
                .filter(|(j, _)| *j != i)
                .map(|(_, &k)| k)
                .collect();
            let lits: Vec<Bool> = trial.iter().map(|&k| tracked[k].lit.clone()).collect();
            self.log.count += 1;
            if solver.check_assumptions(&lits) == SatResult::Unsat {
                keep = trial;
            } else {
                i += 1;
            }
        }
        keep
    }

    // ---- vacuous ----

    fn vacuous(&mut self, report: bool) -> HashSet<NodeId> {
        let mut out = HashSet::new();
        let before = self.findings.len();
        for i in 0..self.model.nodes.len() {
            let n = NodeId(i);
            match self.vacuous_node(n) {
                Ok(true) => {
                    out.insert(n);
                }
                Ok(false) => {}
                Err(e) => self
                    .skipped
                    .push(format!("{}: {}", self.node_label(n), e.0)),
            }
        }
        if !report {
            self.findings.truncate(before);
        }
        out
    }

    fn vacuous_node(&mut self, n: NodeId) -> Result<bool, EncodeError> {
        let model = self.model;
        let node = &model.nodes[n.0];
        let u = Universe::new(model, &node.roles(), &[]);
        let vars = Vars::new(model, &u, "", None);
        let b: Binding = u.role_object.clone();
        let solver = self.solver();
        let subject = self.users[n.0]
            .first()
            .cloned()
            .unwrap_or_else(|| self.node_label(n));
        let mut tracked = Vec::new();
        for (k, e) in node.elements.iter().enumerate() {
            let f = self.exact.formula(&e.clause, &vars, &b, None, true)?;
            let lit = Bool::new_const(format!("clause{k}"));
            solver.assert(lit.implies(&f));
            tracked.push(Tracked {
                lit,
                clause: Clause {
                    span: e.span,
                    subject: subject.clone(),
                    text: model.formula_to_string(&e.clause),
                },
            });
        }
        self.invariants(&u, &[&vars], &solver, Some(&mut tracked))?;
        let lits: Vec<Bool> = tracked.iter().map(|t| t.lit.clone()).collect();
        let name = format!("vacuous-{}", slug(&subject, n));
        if self.log.check(&name, &solver, &lits) != SatResult::Unsat {
            return Ok(false);
        }
        let core = self.minimal_core(&solver, &tracked);
        let users = &self.users[n.0];
        let what = if model.situations.iter().any(|s| s.node == n) {
            format!("context {subject}")
        } else {
            self.node_label(n)
        };
        self.findings.push(Finding {
            kind: Kind::Vacuous,
            severity: Severity::Error,
            subjects: users.clone(),
            message: format!(
                "{what} holds in no situation: {} contradict each other",
                if core.len() == 1 {
                    "its clause and the class invariants".to_string()
                } else {
                    format!("these {} clauses", core.len())
                }
            ),
            span: node.span,
            clauses: core.iter().map(|&k| tracked[k].clause.clone()).collect(),
            witness: Vec::new(),
            confirmed: None,
        });
        Ok(true)
    }

    // ---- overlap ----

    fn overlaps(&mut self, vacuous: &HashSet<NodeId>) {
        let model = self.model;
        // By place, so that the pairs come in the findings' sorted order and can be handed
        // on as they are found.
        let mut ctxs = contexts(model);
        ctxs.sort_by_key(|(s, _)| model.situations[s.0].span.start);
        // Pairs that mention the same roles share a universe and a solver.
        let mut families: HashMap<Vec<RoleId>, Family> = HashMap::new();
        for i in 0..ctxs.len() {
            for j in i + 1..ctxs.len() {
                let (si, sj) = (
                    &model.situations[ctxs[i].0 .0],
                    &model.situations[ctxs[j].0 .0],
                );
                if vacuous.contains(&si.node) || vacuous.contains(&sj.node) {
                    continue;
                }
                let roles = union_roles(model, &[si.node, sj.node]);
                if !families.contains_key(&roles) {
                    match self.family(&roles) {
                        Ok(f) => families.insert(roles.clone(), f),
                        Err(e) => {
                            self.skipped
                                .push(format!("overlap of {} and {}: {}", si.name, sj.name, e.0));
                            continue;
                        }
                    };
                }
                let Some(fam) = families.get_mut(&roles) else {
                    continue;
                };
                let (ei, ej) = match (
                    fam.context(&self.exact, si.node),
                    fam.context(&self.exact, sj.node),
                ) {
                    (Ok(a), Ok(b)) => (a, b),
                    (Err(e), _) | (_, Err(e)) => {
                        self.skipped
                            .push(format!("overlap of {} and {}: {}", si.name, sj.name, e.0));
                        continue;
                    }
                };
                fam.solver.push();
                fam.solver.assert(&ei);
                fam.solver.assert(&ej);
                let name = format!("overlap-{}-{}", si.name, sj.name);
                if self.log.check(&name, &fam.solver, &[]) == SatResult::Sat {
                    if let Some(m) = fam.solver.get_model() {
                        let w = frame(model, &fam.universe, &fam.vars, &m, 0.0);
                        let confirmed = self.reference.situation(&w, si.node).0 == Truth::True
                            && self.reference.situation(&w, sj.node).0 == Truth::True;
                        let strict = self.options.strict || model.wellformed;
                        (self.emit)(Finding {
                            kind: Kind::Overlap,
                            severity: if strict { Severity::Error } else { Severity::Warning },
                            subjects: vec![si.name.clone(), sj.name.clone()],
                            message: format!(
                                "contexts {} ({}) and {} ({}) hold in the same situation: the explanation set is not well-formed",
                                si.name,
                                ctxs[i].1.join(", "),
                                sj.name,
                                ctxs[j].1.join(", ")
                            ),
                            span: si.span,
                            clauses: [si, sj]
                                .iter()
                                .map(|s| Clause {
                                    span: s.span,
                                    subject: s.name.clone(),
                                    text: model.formula_to_string(&model.nodes[s.node.0].formula()),
                                })
                                .collect(),
                            witness: vec![w],
                            confirmed: Some(confirmed),
                        });
                    }
                }
                fam.solver.pop(1);
            }
        }
    }

    fn family(&mut self, roles: &[RoleId]) -> Result<Family, EncodeError> {
        let mut classes: Vec<ClassId> = roles
            .iter()
            .filter(|r| **r != tscx_model::EGO)
            .map(|r| self.model.roles[r.0].class)
            // One road: a second one with other lane lines would put ego in two lanes.
            .filter(|c| self.model.classes[c.0].lanes.is_empty())
            .collect();
        classes.sort();
        classes.dedup();
        let extra: Vec<(ClassId, usize)> = classes
            .into_iter()
            .map(|c| (c, self.options.overlap_objects))
            .collect();
        let universe = Universe::new(self.model, roles, &extra);
        let vars = Vars::new(self.model, &universe, "", None);
        let solver = self.solver();
        self.invariants(&universe, &[&vars], &solver, None)?;
        Ok(Family {
            universe,
            vars,
            solver,
            encoded: HashMap::new(),
        })
    }

    // ---- jump ----

    fn jumps(&mut self, vacuous: &HashSet<NodeId>) {
        let model = self.model;
        let mut pairs: Vec<((NodeId, NodeId), Vec<String>)> = Vec::new();
        for m in &model.manoeuvres {
            let mut ps = Vec::new();
            meetings(&m.chart, &mut ps);
            for p in ps {
                match pairs.iter_mut().find(|(q, _)| *q == p) {
                    Some((_, names)) if !names.contains(&m.name) => names.push(m.name.clone()),
                    Some(_) => {}
                    None => pairs.push((p, vec![m.name.clone()])),
                }
            }
        }
        for ((a, b), names) in pairs {
            if vacuous.contains(&a) || vacuous.contains(&b) {
                continue;
            }
            if let Err(e) = self.jump(a, b, &names) {
                self.skipped.push(format!(
                    "{} then {}: {}",
                    self.node_label(a),
                    self.node_label(b),
                    e.0
                ));
            }
        }
    }

    fn jump(&mut self, a: NodeId, b: NodeId, names: &[String]) -> Result<(), EncodeError> {
        let model = self.model;
        let u = Universe::new(model, &union_roles(model, &[a, b]), &[]);
        let first = Vars::new(model, &u, "before.", None);
        let second = Vars::new(model, &u, "after.", Some(&first));
        let bind = u.role_object.clone();
        let solver = self.solver();
        let mut tracked = Vec::new();
        for (which, n, vars) in [("before", a, &first), ("after", b, &second)] {
            for (k, e) in model.nodes[n.0].elements.iter().enumerate() {
                let f = self.closure.formula(&e.clause, vars, &bind, None, true)?;
                let lit = Bool::new_const(format!("{which}{k}"));
                solver.assert(lit.implies(&f));
                tracked.push(Tracked {
                    lit,
                    clause: Clause {
                        span: e.span,
                        subject: format!("{} ({which})", self.node_label(n)),
                        text: model.formula_to_string(&e.clause),
                    },
                });
            }
        }
        self.invariants(&u, &[&first, &second], &solver, Some(&mut tracked))?;
        let lits: Vec<Bool> = tracked.iter().map(|t| t.lit.clone()).collect();
        let name = format!("jump-{}-{}-{}", names[0], a.0, b.0);
        if self.log.check(&name, &solver, &lits) != SatResult::Unsat {
            return Ok(());
        }
        let core = self.minimal_core(&solver, &tracked);
        let span = model
            .manoeuvres
            .iter()
            .find(|m| m.name == names[0])
            .map_or(model.nodes[a.0].span, |m| m.span);
        self.findings.push(Finding {
            kind: Kind::Jump,
            severity: Severity::Warning,
            subjects: names.to_vec(),
            message: format!(
                "{}: {} cannot be followed by {}: their closures are disjoint on the real-valued attributes, so no continuous motion performs the sequence",
                names.join(", "),
                self.node_label(a),
                self.node_label(b)
            ),
            span,
            clauses: core.iter().map(|&k| tracked[k].clause.clone()).collect(),
            witness: Vec::new(),
            confirmed: None,
        });
        Ok(())
    }

    // ---- ambiguous ----

    fn ambiguities(&mut self) {
        let model = self.model;
        for e in &model.explanations {
            for &fe in &e.expectable {
                for &fv in &e.unexpectable {
                    if let Err(err) = self.ambiguous(&e.name, fe.0, fv.0) {
                        self.skipped.push(format!(
                            "ambiguity of {} and {}: {}",
                            model.manoeuvres[fe.0].name, model.manoeuvres[fv.0].name, err.0
                        ));
                    }
                }
            }
        }
    }

    fn ambiguous(&mut self, explanation: &str, fe: usize, fv: usize) -> Result<(), EncodeError> {
        let model = self.model;
        let (me, mv) = (&model.manoeuvres[fe], &model.manoeuvres[fv]);
        let mut nodes = Vec::new();
        me.chart.nodes(&mut nodes);
        let ne = nodes.len();
        mv.chart.nodes(&mut nodes);
        let nv = nodes.len() - ne;
        let u = Universe::new(model, &union_roles(model, &nodes), &[]);
        let bind = u.role_object.clone();
        let lo = min_frames(&me.chart).max(min_frames(&mv.chart)).max(1);
        let hi = (self.options.frames_per_node * ne.max(nv)).max(lo);
        let period = rational(self.options.frame_period)
            .ok_or_else(|| EncodeError("the frame period is not a number".into()))?;
        for len in lo..=hi {
            let frames: Vec<Vars> = (0..len)
                .map(|k| Vars::new(model, &u, &format!("f{k}."), None))
                .collect();
            let times: Vec<Real> = (0..len).map(|k| Real::new_const(format!("t{k}"))).collect();
            let solver = self.solver();
            let refs: Vec<&Vars> = frames.iter().collect();
            self.invariants(&u, &refs, &solver, None)?;
            solver.assert(times[0].eq(Real::from_int(&z3::ast::Int::from_i64(0))));
            for w in times.windows(2) {
                solver.assert(Real::sub(&[w[1].clone(), w[0].clone()]).ge(&period));
            }
            let mut trace = Trace {
                enc: &self.exact,
                frames: &frames,
                times: &times,
                bind: &bind,
                nodes: HashMap::new(),
            };
            let a = trace.chart(&me.chart, 0, len - 1)?;
            let b = trace.chart(&mv.chart, 0, len - 1)?;
            solver.assert(&a);
            solver.assert(&b);
            let name = format!("ambiguous-{}-{}-{}-{len}", explanation, me.name, mv.name);
            if self.log.check(&name, &solver, &[]) != SatResult::Sat {
                continue;
            }
            let Some(m) = solver.get_model() else {
                continue;
            };
            let witness: Vec<Frame> = frames
                .iter()
                .zip(&times)
                .map(|(vars, t)| {
                    let t = m
                        .eval(t, true)
                        .and_then(|v| v.as_rational())
                        .map_or(0.0, |(p, q)| p as f64 / q as f64);
                    frame(model, &u, vars, &m, t)
                })
                .collect();
            let confirmed = self.reference.chart(&witness, &bind, &me.chart) == Truth::True
                && self.reference.chart(&witness, &bind, &mv.chart) == Truth::True;
            self.findings.push(Finding {
                kind: Kind::Ambiguous,
                severity: Severity::Warning,
                subjects: vec![explanation.to_string(), me.name.clone(), mv.name.clone()],
                message: format!(
                    "explanation {explanation}: one evolution of {len} frame(s) matches both the expectable {} and the unexpectable {}",
                    me.name, mv.name
                ),
                span: me.span,
                clauses: [me, mv]
                    .iter()
                    .map(|x| Clause {
                        span: x.span,
                        subject: x.name.clone(),
                        text: x.description.clone().unwrap_or_else(|| x.name.clone()),
                    })
                    .collect(),
                witness,
                confirmed: Some(confirmed),
            });
            return Ok(());
        }
        Ok(())
    }

    // ---- uncovered ----

    fn uncovered(&mut self) {
        let model = self.model;
        let Some(domain) = model.domain else { return };
        if let Err(e) = self.uncovered_in(domain) {
            self.skipped
                .push(format!("coverage of the domain: {}", e.0));
        }
    }

    fn uncovered_in(&mut self, domain: NodeId) -> Result<(), EncodeError> {
        let model = self.model;
        let ctxs = contexts(model);
        let mut nodes: Vec<NodeId> = ctxs
            .iter()
            .map(|(s, _)| model.situations[s.0].node)
            .collect();
        nodes.push(domain);
        // A negated nowhere-box needs an object inside the box: the extra objects.
        let mut counted: Vec<ClassId> = Vec::new();
        for n in &nodes {
            for e in &model.nodes[n.0].elements {
                e.clause.visit_regions(&mut |r| counted.push(r.class));
            }
        }
        counted.sort();
        counted.dedup();
        let extra: Vec<(ClassId, usize)> = counted
            .iter()
            .map(|c| (*c, self.options.extra_objects))
            .collect();
        let u = Universe::new(model, &union_roles(model, &nodes), &extra);
        let vars = Vars::new(model, &u, "", None);
        let solver = self.solver();
        self.invariants(&u, &[&vars], &solver, None)?;
        solver.assert(self.exact.situation(domain, &u, &vars)?);
        for (s, _) in &ctxs {
            solver.assert(
                self.exact
                    .situation(model.situations[s.0].node, &u, &vars)?
                    .not(),
            );
        }
        if self.log.check("uncovered", &solver, &[]) != SatResult::Sat {
            return Ok(());
        }
        let Some(m) = solver.get_model() else {
            return Ok(());
        };
        let w = frame(model, &u, &vars, &m, 0.0);
        let confirmed = self.reference.situation(&w, domain).0 == Truth::True
            && ctxs.iter().all(|(s, _)| {
                self.reference.situation(&w, model.situations[s.0].node).0 == Truth::False
            });
        let node = &model.nodes[domain.0];
        self.findings.push(Finding {
            kind: Kind::Uncovered,
            severity: Severity::Warning,
            subjects: vec!["domain".into()],
            message: format!(
                "a situation inside the domain satisfies none of the {} contexts: the monitor would report it uncovered (⊥)",
                ctxs.len()
            ),
            span: node.span,
            clauses: node
                .elements
                .iter()
                .map(|e| Clause {
                    span: e.span,
                    subject: "domain".into(),
                    text: model.formula_to_string(&e.clause),
                })
                .collect(),
            witness: vec![w],
            confirmed: Some(confirmed),
        });
        Ok(())
    }
}

/// A universe, its variables and a solver with its invariants, shared by queries.
struct Family {
    universe: Universe,
    vars: Vars,
    solver: Solver,
    encoded: HashMap<NodeId, Bool>,
}

impl Family {
    fn context(&mut self, enc: &Encoder, node: NodeId) -> Result<Bool, EncodeError> {
        if let Some(b) = self.encoded.get(&node) {
            return Ok(b.clone());
        }
        let b = enc.situation(node, &self.universe, &self.vars)?;
        self.encoded.insert(node, b.clone());
        Ok(b)
    }
}

/// A file name for a query: the subject, or the node's index.
fn slug(subject: &str, n: NodeId) -> String {
    let s: String = subject
        .chars()
        .map(|c| {
            if c.is_alphanumeric() || c == '_' || c == '-' {
                c
            } else {
                '_'
            }
        })
        .collect();
    format!("{s}-{}", n.0)
}

/// The fewest frames a chart can match.
fn min_frames(c: &Chart) -> usize {
    match c {
        Chart::Node(_) | Chart::Not(_) => 1,
        Chart::Seq(parts) => parts.iter().map(min_frames).sum(),
        Chart::Alt(parts) => parts.iter().map(min_frames).min().unwrap_or(1),
        Chart::Par(parts) => parts.iter().map(min_frames).max().unwrap_or(1),
    }
}

/// The nodes a chart's match can begin with (`None` when a `par` or `not` decides it).
fn firsts(c: &Chart) -> Option<Vec<NodeId>> {
    match c {
        Chart::Node(n) => Some(vec![*n]),
        Chart::Seq(parts) => parts.first().and_then(firsts),
        Chart::Alt(parts) => parts
            .iter()
            .map(firsts)
            .collect::<Option<Vec<_>>>()
            .map(|v| v.concat()),
        Chart::Par(_) | Chart::Not(_) => None,
    }
}

fn lasts(c: &Chart) -> Option<Vec<NodeId>> {
    match c {
        Chart::Node(n) => Some(vec![*n]),
        Chart::Seq(parts) => parts.last().and_then(lasts),
        Chart::Alt(parts) => parts
            .iter()
            .map(lasts)
            .collect::<Option<Vec<_>>>()
            .map(|v| v.concat()),
        Chart::Par(_) | Chart::Not(_) => None,
    }
}

/// Every pair of nodes where a sequence goes from one to the next. Inside `not` an
/// impossible sequence is harmless, so it is not searched.
fn meetings(c: &Chart, out: &mut Vec<(NodeId, NodeId)>) {
    match c {
        Chart::Node(_) | Chart::Not(_) => {}
        Chart::Seq(parts) => {
            for w in parts.windows(2) {
                if let (Some(ls), Some(fs)) = (lasts(&w[0]), firsts(&w[1])) {
                    for &l in &ls {
                        for &f in &fs {
                            if !out.contains(&(l, f)) {
                                out.push((l, f));
                            }
                        }
                    }
                }
            }
            parts.iter().for_each(|p| meetings(p, out));
        }
        Chart::Alt(parts) | Chart::Par(parts) => parts.iter().for_each(|p| meetings(p, out)),
    }
}

/// Chart matching over a bounded trace, unrolled: `chart(c, b, e)` holds when frames
/// b..=e match `c` (docs/semantics.md, nodes and time), as the reference evaluator defines it.
struct Trace<'a, 'm> {
    enc: &'a Encoder<'m>,
    frames: &'a [Vars],
    times: &'a [Real],
    bind: &'a Binding,
    nodes: HashMap<(NodeId, usize), Bool>,
}

impl Trace<'_, '_> {
    fn node(&mut self, n: NodeId, t: usize) -> Result<Bool, EncodeError> {
        if let Some(b) = self.nodes.get(&(n, t)) {
            return Ok(b.clone());
        }
        let b = self.enc.node(n, &self.frames[t], self.bind)?;
        self.nodes.insert((n, t), b.clone());
        Ok(b)
    }

    fn chart(&mut self, c: &Chart, b: usize, e: usize) -> Result<Bool, EncodeError> {
        Ok(match c {
            Chart::Node(n) => {
                let mut parts = (b..=e)
                    .map(|t| self.node(*n, t))
                    .collect::<Result<Vec<_>, _>>()?;
                let min = self.enc.model.nodes[n.0].min_duration;
                if min > 0.0 {
                    let d = rational(min)
                        .ok_or_else(|| EncodeError("a duration is not a number".into()))?;
                    parts.push(Real::sub(&[self.times[e].clone(), self.times[b].clone()]).ge(&d));
                }
                Bool::and(&parts)
            }
            Chart::Seq(parts) => self.seq(parts, b, e)?,
            Chart::Alt(parts) => {
                let xs = parts
                    .iter()
                    .map(|p| self.chart(p, b, e))
                    .collect::<Result<Vec<_>, _>>()?;
                Bool::or(&xs)
            }
            Chart::Par(parts) => {
                let xs = parts
                    .iter()
                    .map(|p| self.chart(p, b, e))
                    .collect::<Result<Vec<_>, _>>()?;
                Bool::and(&xs)
            }
            Chart::Not(inner) => self.chart(inner, b, e)?.not(),
        })
    }

    fn seq(&mut self, parts: &[Chart], b: usize, e: usize) -> Result<Bool, EncodeError> {
        match parts {
            [] => Ok(Bool::from_bool(false)),
            [only] => self.chart(only, b, e),
            [first, rest @ ..] => {
                let mut ways = Vec::new();
                // The first part takes b..=k; at least one frame is left for each other part.
                let mut k = b;
                while k + rest.len() <= e {
                    let head = self.chart(first, b, k)?;
                    let tail = self.seq(rest, k + 1, e)?;
                    ways.push(Bool::and(&[head, tail]));
                    k += 1;
                }
                Ok(Bool::or(&ways))
            }
        }
    }
}

//! A manoeuvre as what the car does: the clauses of its nodes that differ from its
//! context's, each said as an action of ours ("change to the left lane", "pass the other
//! car", "slow down to the speed of the other car") or, for other objects, as a
//! circumstance ("while the pedestrian is on the crossing"). The phrase is an infinitive
//! ("auf die linke Spur wechseln"), so that "our car will …" and "it will not …" take it.

use tscx_model::formula::{CmpOp, Comp, Formula, Term, Var};
use tscx_model::{Chart, Element, ElementKind, NodeId, RoleId};
use tscx_syntax::ast::{OrderRel, SpeedRel};

use crate::clause::join_list;
use crate::names::Case;
use crate::{Lang, Words};

const EGO: RoleId = RoleId(0);

fn first_node(c: &Chart) -> NodeId {
    match c {
        Chart::Node(n) => *n,
        Chart::Seq(p) | Chart::Alt(p) | Chart::Par(p) => first_node(&p[0]),
        Chart::Not(c) => first_node(c),
    }
}

fn last_node(c: &Chart) -> NodeId {
    match c {
        Chart::Node(n) => *n,
        Chart::Seq(p) => last_node(&p[p.len() - 1]),
        Chart::Alt(p) | Chart::Par(p) => last_node(&p[0]),
        Chart::Not(c) => last_node(c),
    }
}

impl Words<'_> {
    fn n(&self, r: RoleId, case: Case) -> String {
        self.names.get(r).form(self.lang, case)
    }

    /// What a chart has the car do, against the context node `ctx`.
    pub(crate) fn act(&self, ctx: NodeId, chart: &Chart) -> String {
        match chart {
            Chart::Alt(parts) => {
                let p: Vec<String> = parts.iter().map(|c| self.act(ctx, c)).collect();
                join_list(&p, self.or())
            }
            Chart::Par(parts) => {
                let p: Vec<String> = parts.iter().map(|c| self.act(ctx, c)).collect();
                join_list(&p, self.and())
            }
            Chart::Not(c) => match self.lang {
                Lang::En => format!("avoid this: {}", self.act(ctx, c)),
                Lang::De => format!("vermeiden, {}", self.act(ctx, c)),
            },
            c => {
                let (first, last) = (first_node(c), last_node(c));
                self.act_nodes(ctx, first, last)
            }
        }
    }

    fn act_nodes(&self, ctx: NodeId, first: NodeId, last: NodeId) -> String {
        let ctx_el = &self.model.nodes[ctx.0].elements;
        let in_ctx = |e: &Element| ctx_el.iter().any(|c| c.clause == e.clause);
        let last_el = &self.model.nodes[last.0].elements;
        let mut acts: Vec<String> = Vec::new();
        let mut circumstances: Vec<String> = Vec::new();
        // A signal the first node adds and the last does not keep: how it begins.
        if first != last {
            for e in &self.model.nodes[first.0].elements {
                let kept = last_el.iter().any(|l| l.clause == e.clause);
                if in_ctx(e) || kept || e.kind != ElementKind::Attribute || !about_ego(e) {
                    continue;
                }
                if let Some(a) = self.action(e, ctx_el) {
                    push_new(&mut acts, a);
                }
            }
        }
        for e in last_el {
            if in_ctx(e) {
                continue;
            }
            if about_ego(e) {
                // None: a state the context already implies, kept up.
                if let Some(a) = self.action(e, ctx_el) {
                    push_new(&mut acts, a);
                }
                continue;
            }
            push_new(&mut circumstances, self.element(e));
        }
        if acts.is_empty() {
            // Nothing of ours changes: keeping to the lane is what it does.
            for e in last_el {
                if let ElementKind::In {
                    object, from, to, ..
                } = &e.kind
                {
                    if *object == EGO {
                        acts.push(match self.lang {
                            Lang::En => format!("stay in {}", self.lanes(from, to, Case::Dat)),
                            Lang::De => {
                                format!("auf {} bleiben", self.lanes(from, to, Case::Dat))
                            }
                        });
                    }
                }
            }
        }
        if acts.is_empty() {
            acts.push(match self.lang {
                Lang::En => "carry on as before".into(),
                Lang::De => "weiterfahren wie bisher".into(),
            });
        }
        let mut s = join_list(&acts, self.and());
        if !circumstances.is_empty() {
            match self.lang {
                Lang::En => {
                    s.push_str(" while ");
                    s.push_str(&join_list(&circumstances, "and"));
                }
                Lang::De => {
                    // A main clause inside parentheses keeps its word order.
                    s = format!("{s} (dabei gilt: {})", join_list(&circumstances, "und"));
                }
            }
        }
        s
    }

    /// One clause of ours as an action, given the context's clauses.
    fn action(&self, e: &Element, ctx: &[Element]) -> Option<String> {
        let en = self.lang == Lang::En;
        Some(match &e.kind {
            ElementKind::In {
                object, from, to, ..
            } if *object == EGO => {
                let before = ctx.iter().find_map(|c| match &c.kind {
                    ElementKind::In {
                        object, from, to, ..
                    } if *object == EGO => Some((from.clone(), to.clone())),
                    _ => None,
                });
                let target = self.lanes(from, to, Case::Acc);
                let within = |l: &str| before.as_ref().is_some_and(|(f, t)| f == l || t == l);
                // A range that takes in where the car was is no move yet.
                if from != to
                    && before
                        .as_ref()
                        .is_some_and(|(f, t)| f == t && (f == from || f == to))
                {
                    return None;
                }
                match (en, from == to && within(from)) {
                    (true, true) => {
                        format!("move into {}", self.lanes(from, to, Case::Acc))
                    }
                    (true, false) => format!("change to {target}"),
                    (false, true) => format!("auf {target} fahren"),
                    (false, false) => format!("auf {target} wechseln"),
                }
            }
            ElementKind::Order { .. } => {
                let (other, rel) = order_of_ours(e)?;
                // What the context says of us and the other: only a change is an action.
                let was_ahead = (ctx.iter().filter_map(order_of_ours))
                    .any(|(o, r)| o == other && matches!(r, OrderRel::Ahead | OrderRel::NotBehind));
                let behind_now = matches!(rel, OrderRel::Behind | OrderRel::NotAhead);
                if behind_now != was_ahead {
                    return None;
                }
                match (self.lang, rel) {
                    (Lang::En, OrderRel::Ahead | OrderRel::NotBehind) => {
                        format!("pass {}", self.n(other, Case::Nom))
                    }
                    (Lang::En, OrderRel::Behind) => {
                        format!("fall back behind {}", self.n(other, Case::Nom))
                    }
                    (Lang::En, OrderRel::NotAhead) => {
                        format!("stay behind or level with {}", self.n(other, Case::Nom))
                    }
                    (Lang::De, OrderRel::Ahead | OrderRel::NotBehind) => {
                        format!("{} überholen", self.n(other, Case::Acc))
                    }
                    (Lang::De, OrderRel::Behind) => {
                        format!("hinter {} zurückfallen", self.n(other, Case::Dat))
                    }
                    (Lang::De, OrderRel::NotAhead) => {
                        format!("hinter oder neben {} bleiben", self.n(other, Case::Dat))
                    }
                }
            }
            ElementKind::Speed { .. } => {
                let (other, rel) = speed_of_ours(e)?;
                let o = self.n(other, Case::Nom);
                let od = self.n(other, Case::Dat);
                // Being faster is kept up unless the context has us slower.
                let was_slower = (ctx.iter().filter_map(speed_of_ours)).any(|(x, r)| {
                    x == other && matches!(r, SpeedRel::Slower | SpeedRel::NotFaster)
                });
                if matches!(rel, SpeedRel::Faster | SpeedRel::NotSlower) && !was_slower {
                    return None;
                }
                match (self.lang, rel) {
                    (Lang::En, SpeedRel::NotFaster) => format!("slow down to the speed of {o}"),
                    (Lang::En, SpeedRel::Slower) => format!("become slower than {o}"),
                    (Lang::En, SpeedRel::Faster) => format!("become faster than {o}"),
                    (Lang::En, SpeedRel::NotSlower) => format!("keep up with {o}"),
                    (Lang::De, SpeedRel::NotFaster) => format!(
                        "auf die Geschwindigkeit {} abbremsen",
                        self.n(other, Case::Gen)
                    ),
                    (Lang::De, SpeedRel::Slower) => format!("langsamer als {o} werden"),
                    (Lang::De, SpeedRel::Faster) => format!("schneller als {o} werden"),
                    (Lang::De, SpeedRel::NotSlower) => format!("mit {od} mithalten"),
                }
            }
            ElementKind::Distance { a, b, op, bound } => {
                let d = match bound {
                    Term::Param(p) if self.audience != crate::Audience::Passenger => format!(
                        "{} ({})",
                        self.model.params[p.0].name,
                        self.value(
                            bound.linearize(&self.model.param_values()).constant,
                            crate::clause::Unit::Metres
                        )
                    ),
                    _ => self.value(
                        bound.linearize(&self.model.param_values()).constant,
                        crate::clause::Unit::Metres,
                    ),
                };
                let q = self.quantity(*op);
                let keep = matches!(op, CmpOp::Gt | CmpOp::Ge);
                match (self.lang, *a == EGO, keep) {
                    (Lang::En, true, true) => {
                        format!("keep {q} {d} behind {}", self.n(*b, Case::Nom))
                    }
                    (Lang::En, true, false) => {
                        format!("come up to {q} {d} behind {}", self.n(*b, Case::Nom))
                    }
                    (Lang::En, false, _) => {
                        format!("stay {q} {d} ahead of {}", self.n(*a, Case::Nom))
                    }
                    (Lang::De, true, true) => {
                        format!("{q} {d} hinter {} bleiben", self.n(*b, Case::Dat))
                    }
                    (Lang::De, true, false) => format!(
                        "bis auf {q} {d} hinter {} aufschließen",
                        self.n(*b, Case::Dat)
                    ),
                    (Lang::De, false, _) => {
                        format!("{q} {d} vor {} bleiben", self.n(*a, Case::Dat))
                    }
                }
            }
            ElementKind::Attribute | ElementKind::Raw => return self.raw_action(&e.clause),
            _ => return None,
        })
    }

    fn raw_action(&self, f: &Formula) -> Option<String> {
        let en = self.lang == Lang::En;
        let indicator = |v: &Var| -> Option<&'static str> {
            let Var::Role(r, fld) = v else { return None };
            let class = &self.model.classes[self.model.roles[r.0].class.0];
            let name = class.attrs.get(fld.attr.0)?.name.as_str();
            match name {
                "indicators_left" | "indicator_left" => Some("left"),
                "indicators_right" | "indicator_right" => Some("right"),
                _ => None,
            }
        };
        let side_de = |s: &str| if s == "left" { "links" } else { "rechts" };
        match f {
            Formula::Bool(v) => {
                if let Some(side) = indicator(v) {
                    return Some(if en {
                        format!("indicate {side}")
                    } else {
                        format!("{} blinken", side_de(side))
                    });
                }
            }
            Formula::Not(g) => {
                if let Formula::Bool(v) = &**g {
                    if let Some(side) = indicator(v) {
                        return Some(if en {
                            format!("stop indicating {side}")
                        } else {
                            format!("aufhören, {} zu blinken", side_de(side))
                        });
                    }
                }
            }
            Formula::Cmp(Term::Var(Var::Role(r, fld)), op, k)
            | Formula::Cmp(k, op, Term::Var(Var::Role(r, fld)))
                if *r == EGO && fld.comp == Comp::Whole && k.is_constant() =>
            {
                let class = &self.model.classes[self.model.roles[0].class.0];
                let attr = class.attrs.get(fld.attr.0)?;
                if matches!(attr.name.as_str(), "turn" | "yaw_rate") {
                    let op = if matches!(f, Formula::Cmp(Term::Var(_), _, _)) {
                        *op
                    } else {
                        op.flip()
                    };
                    let k = k.linearize(&self.model.param_values()).constant;
                    let v = self.value(k.abs(), crate::clause::Unit::Turn);
                    let q = self.quantity(op);
                    return Some(match (en, op, k > 0.0) {
                        (true, CmpOp::Ge | CmpOp::Gt, true) => {
                            format!("turn to starboard at a rate of {q} {v}")
                        }
                        (true, CmpOp::Le | CmpOp::Lt, false) => {
                            format!("turn to port at a rate of {} {v}", self.quantity(op.flip()))
                        }
                        (true, _, _) => "keep its course".to_string(),
                        (false, CmpOp::Ge | CmpOp::Gt, true) => {
                            format!("mit {q} {v} nach Steuerbord drehen")
                        }
                        (false, CmpOp::Le | CmpOp::Lt, false) => {
                            format!("mit {} {v} nach Backbord drehen", self.quantity(op.flip()))
                        }
                        (false, _, _) => "den Kurs halten".to_string(),
                    });
                }
                if matches!(attr.name.as_str(), "v" | "speed") {
                    // Which side the constant is on decides the direction.
                    let op = if matches!(f, Formula::Cmp(Term::Var(_), _, _)) {
                        *op
                    } else {
                        op.flip()
                    };
                    let v = self.value(
                        k.linearize(&self.model.param_values()).constant,
                        crate::clause::Unit::Speed,
                    );
                    let q = self.quantity(op);
                    let slow = matches!(op, CmpOp::Lt | CmpOp::Le);
                    return Some(match (en, slow) {
                        (true, true) => format!("slow down to {q} {v}"),
                        (true, false) => format!("keep a speed of {q} {v}"),
                        (false, true) => format!("auf {q} {v} abbremsen"),
                        (false, false) => format!("{q} {v} fahren"),
                    });
                }
            }
            _ => {}
        }
        let clause = self.formula(f);
        let me = self.n(EGO, Case::Nom);
        // A clause about us becomes what we will be or do: "is right of the line" →
        // "be right of the line"; "ist rechts von …" → "rechts von … sein".
        let rest = clause.strip_prefix(&format!("{me} "));
        Some(match (self.lang, rest) {
            (Lang::En, Some(r)) if r.starts_with("is ") => format!("be {}", &r[3..]),
            (Lang::En, Some(r)) if r.starts_with("does not ") => format!("not {}", &r[9..]),
            (Lang::De, Some(r)) if r.starts_with("ist ") => format!("{} sein", &r[4..]),
            (Lang::En, _) if self.at_sea() => format!("steer so that {clause}"),
            (Lang::De, _) if self.at_sea() => format!("so steuern, dass gilt: {clause}"),
            (Lang::En, _) => format!("drive so that {clause}"),
            (Lang::De, _) => format!("so fahren, dass gilt: {clause}"),
        })
    }
}

/// An ordering said from our side: the other object, and how we stand to it ("x behind
/// ego" is "ego ahead of x"); `None` when we are not in it.
fn order_of_ours(e: &Element) -> Option<(RoleId, OrderRel)> {
    match &e.kind {
        ElementKind::Order { a, rel, b } if *a == EGO => Some((*b, *rel)),
        ElementKind::Order { a, rel, b } if *b == EGO => Some((*a, rel.flip())),
        _ => None,
    }
}

/// A velocity relation said from our side, as [`order_of_ours`].
fn speed_of_ours(e: &Element) -> Option<(RoleId, SpeedRel)> {
    match &e.kind {
        ElementKind::Speed { a, rel, b } if *a == EGO => Some((*b, *rel)),
        ElementKind::Speed { a, rel, b } if *b == EGO => Some((*a, rel.flip())),
        _ => None,
    }
}

/// Whether an element is about our car: its subject, or a clause that mentions it.
fn about_ego(e: &Element) -> bool {
    match &e.kind {
        ElementKind::In { object, .. } => *object == EGO,
        ElementKind::Order { a, b, .. }
        | ElementKind::Speed { a, b, .. }
        | ElementKind::Distance { a, b, .. } => *a == EGO || *b == EGO,
        ElementKind::Nowhere(_) => false,
        ElementKind::Attribute | ElementKind::Raw => {
            let mut roles = Vec::new();
            e.clause.roles(&mut roles);
            roles.contains(&EGO)
        }
    }
}

fn push_new(v: &mut Vec<String>, s: String) {
    if !v.contains(&s) {
        v.push(s);
    }
}

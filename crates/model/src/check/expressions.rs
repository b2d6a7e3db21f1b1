//! Expressions and typing: paths to attributes, units, comparisons and calls, lowered to formula clauses.

use tscx_reporting::{unknown, Diagnostic, Span};
use tscx_syntax::ast::{self, BinOp, CmpOp, ExprKind};

use super::*;
use crate::formula::{Comp, Field, Formula, Term, Var};
use crate::units::{self, Dim};

impl<'a> Checker<'a> {
    pub(super) fn condition(&mut self, e: &ast::Expr, scope: Scope) -> Option<Formula> {
        match self.expr(e, scope) {
            Typed::Bool(f) => Some(f),
            Typed::Error => None,
            other => {
                self.mismatch(e.span, "a condition", &other);
                None
            }
        }
    }

    pub(super) fn describe(t: &Typed) -> &'static str {
        match t {
            Typed::Num(..) => "a number",
            Typed::Bool(_) => "a condition (bool)",
            Typed::Vec2(_) => "a vec2",
            Typed::Count(_) => "a count of objects",
            Typed::Empty => "the empty set ∅",
            Typed::Error => "an error",
        }
    }

    pub(super) fn mismatch(&mut self, span: Span, expected: &str, found: &Typed) {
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

    pub(super) fn num(&mut self, e: &ast::Expr, scope: Scope) -> Option<(Term, Option<Dim>)> {
        match self.expr(e, scope) {
            Typed::Num(t, d) => Some((t, d)),
            Typed::Error => None,
            other => {
                self.mismatch(e.span, "a number", &other);
                None
            }
        }
    }

    pub(super) fn same_dim(&mut self, span: Span, a: Option<Dim>, b: Option<Dim>) -> Option<Dim> {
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

    pub(super) fn expr(&mut self, e: &ast::Expr, scope: Scope) -> Typed {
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

    pub(super) fn compare(
        &mut self,
        lhs: Typed,
        op: CmpOp,
        rhs: &Typed,
        span: Span,
    ) -> Option<Formula> {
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

    pub(super) fn path(&mut self, segs: &[ast::Ident], scope: Scope) -> Typed {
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
                self.err(
                    unknown(
                        "unknown-attribute",
                        attr_id.span,
                        "attribute",
                        &attr_id.name,
                        class.attrs.iter().map(|a| a.name.as_str()),
                    )
                    .with_message(format!(
                        "class `{}` has no attribute `{}`",
                        class.name, attr_id.name
                    )),
                );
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

    pub(super) fn unknown_name(&mut self, segs: &[ast::Ident], scope: Scope) -> Typed {
        let head = &segs[0];
        if segs.len() > 1 {
            self.err(unknown(
                "unknown-role",
                head.span,
                "role",
                &head.name,
                self.model.roles.iter().map(|r| r.name.as_str()),
            ));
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
            let mut d = unknown(
                "unknown-parameter",
                head.span,
                "parameter",
                &head.name,
                known.iter().copied(),
            );
            if self.model.classes[self.model.roles[0].class.0]
                .attr(&head.name)
                .is_some()
            {
                d = d.with_help(format!("did you mean `ego.{}`?", head.name));
            }
            self.err(d);
        }
        Typed::Error
    }

    pub(super) fn call(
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
            self.err(
                unknown(
                    "unknown-function",
                    func.span,
                    "function",
                    &func.name,
                    class.functions.iter().map(|f| f.name.as_str()),
                )
                .with_message(format!(
                    "class `{}` has no function `{}`",
                    class.name, func.name
                )),
            );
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

//! Explanations as text: a sentence for every node, generated from its elements, and one
//! for every chart ("first …, then …"), for readers who do not read formulas.

use tscx_syntax::ast::{CmpOp, OrderRel, SpeedRel};

use crate::formula::{fmt_num, Formula, Term};
use crate::{Chart, Element, ElementKind, Model, NodeId};

impl Model {
    fn role_name(&self, r: crate::RoleId) -> &str {
        &self.roles[r.0].name
    }

    /// A constant length as text: `25 m`, or `safe_dist (20 m)`.
    fn length(&self, t: &Term) -> String {
        match t {
            Term::Num(n) => format!("{} m", fmt_num(*n)),
            Term::Param(p) => {
                let p = &self.params[p.0];
                format!("{} ({} m)", p.name, fmt_num(p.value))
            }
            other => format!(
                "{} m",
                fmt_num(other.linearize(&self.param_values()).constant)
            ),
        }
    }

    /// `indicators_left` reads "left indicator"; other names lose their underscores.
    fn attribute_words(name: &str) -> String {
        for side in ["left", "right"] {
            if name == format!("indicators_{side}") || name == format!("indicator_{side}") {
                return format!("{side} indicator");
            }
        }
        name.replace('_', " ")
    }

    /// One element as a phrase: "ego drives in the right lane".
    pub fn element_text(&self, e: &Element) -> String {
        match &e.kind {
            ElementKind::In {
                object, from, to, ..
            } => {
                let o = self.role_name(*object);
                if from == to {
                    format!("{o} drives in the {from} lane")
                } else {
                    format!("{o} drives in the {from} or the {to} lane")
                }
            }
            ElementKind::Order { a, rel, b } => {
                let (a, b) = (self.role_name(*a), self.role_name(*b));
                match rel {
                    OrderRel::Behind => format!("{a} is behind {b}"),
                    OrderRel::Ahead => format!("{a} is ahead of {b}"),
                    OrderRel::NotBehind => format!("{a} is level with or ahead of {b}"),
                    OrderRel::NotAhead => format!("{a} is behind or level with {b}"),
                }
            }
            ElementKind::Distance { a, b, op, bound } => {
                let (a, b) = (self.role_name(*a), self.role_name(*b));
                let d = self.length(bound);
                match op {
                    CmpOp::Le => format!("{a} is at most {d} behind {b}"),
                    CmpOp::Lt => format!("{a} is less than {d} behind {b}"),
                    CmpOp::Ge => format!("{a} is at least {d} behind {b}"),
                    CmpOp::Gt => format!("{a} is more than {d} behind {b}"),
                    CmpOp::Eq => format!("{a} is exactly {d} behind {b}"),
                    CmpOp::Ne => format!("{a} is not exactly {d} behind {b}"),
                }
            }
            ElementKind::Nowhere(r) => {
                let class = self.classes[r.class.0].name.to_lowercase();
                let lanes = if r.lanes.0 == r.lanes.1 {
                    format!("the {} lane", r.lanes.0)
                } else {
                    format!("the {} or the {} lane", r.lanes.0, r.lanes.1)
                };
                match &r.within {
                    Some(w) => format!(
                        "no {class} is in {lanes} within {} of {}",
                        self.length(w),
                        self.role_name(r.centre)
                    ),
                    None => format!("no {class} is in {lanes}"),
                }
            }
            ElementKind::Speed { a, rel, b } => {
                let (a, b) = (self.role_name(*a), self.role_name(*b));
                match rel {
                    SpeedRel::Faster => format!("{a} is faster than {b}"),
                    SpeedRel::Slower => format!("{a} is slower than {b}"),
                    SpeedRel::NotFaster => format!("{a} is not faster than {b}"),
                    SpeedRel::NotSlower => format!("{a} is not slower than {b}"),
                }
            }
            ElementKind::Attribute | ElementKind::Raw => self.clause_text(&e.clause),
        }
    }

    /// `ego.pos.y < lane.yM` reads "ego is right of lane's yM line".
    fn lateral_text(&self, f: &Formula) -> Option<String> {
        let Formula::Cmp(Term::Var(a), op, Term::Var(b)) = f else {
            return None;
        };
        let name = |v: &crate::formula::Var| -> Option<(String, bool)> {
            let crate::formula::Var::Role(r, field) = v else {
                return None;
            };
            let class = &self.classes[self.roles[r.0].class.0];
            let attr = &class.attrs.get(field.attr.0)?.name;
            let is_y = field.comp == crate::formula::Comp::Y;
            let is_line = !class.lanes.is_empty() && field.comp == crate::formula::Comp::Whole;
            if is_y {
                Some((self.role_name(*r).to_string(), true))
            } else if is_line {
                Some((attr.clone(), false))
            } else {
                None
            }
        };
        let ((x, xy), (y, yy)) = (name(a)?, name(b)?);
        let (obj, line, op) = match (xy, yy) {
            (true, false) => (x, y, *op),
            (false, true) => (y, x, op.flip()),
            _ => return None,
        };
        Some(match op {
            CmpOp::Lt | CmpOp::Le => format!("{obj} is right of the line {line}"),
            CmpOp::Gt | CmpOp::Ge => format!("{obj} is left of the line {line}"),
            _ => return None,
        })
    }

    fn clause_text(&self, f: &Formula) -> String {
        if let Some(t) = self.lateral_text(f) {
            return t;
        }
        let bool_var = |v: &crate::formula::Var| -> Option<String> {
            let crate::formula::Var::Role(r, field) = v else {
                return None;
            };
            let class = &self.classes[self.roles[r.0].class.0];
            let attr = &class.attrs.get(field.attr.0)?.name;
            Some(format!(
                "{}'s {}",
                self.role_name(*r),
                Self::attribute_words(attr)
            ))
        };
        match f {
            Formula::Bool(v) => {
                bool_var(v).map_or_else(|| self.formula_to_string(f), |s| format!("{s} is on"))
            }
            Formula::Not(g) => match &**g {
                Formula::Bool(v) => {
                    bool_var(v).map_or_else(|| self.formula_to_string(f), |s| format!("{s} is off"))
                }
                _ => self.formula_to_string(f),
            },
            _ => self.formula_to_string(f),
        }
    }

    /// One sentence for a node: its elements in the order written.
    pub fn node_text(&self, node: NodeId) -> String {
        let n = &self.nodes[node.0];
        let parts: Vec<String> = n.elements.iter().map(|e| self.element_text(e)).collect();
        let mut s = match parts.len() {
            0 => "anything".to_string(),
            1 => parts[0].clone(),
            k => format!("{} and {}", parts[..k - 1].join(", "), parts[k - 1]),
        };
        if n.min_duration > 0.0 {
            s.push_str(&format!(", for at least {} s", fmt_num(n.min_duration)));
        }
        s
    }

    /// A chart as text: "first …; then …", "either … or …", "… while …".
    pub fn chart_text(&self, chart: &Chart) -> String {
        match chart {
            Chart::Node(n) => self.node_text(*n),
            Chart::Seq(parts) => parts
                .iter()
                .enumerate()
                .map(|(i, p)| {
                    format!(
                        "{} {}",
                        if i == 0 { "first" } else { "then" },
                        self.chart_text(p)
                    )
                })
                .collect::<Vec<_>>()
                .join("; "),
            Chart::Alt(parts) => format!(
                "either {}",
                parts
                    .iter()
                    .map(|p| self.chart_text(p))
                    .collect::<Vec<_>>()
                    .join(", or ")
            ),
            Chart::Par(parts) => parts
                .iter()
                .map(|p| self.chart_text(p))
                .collect::<Vec<_>>()
                .join(", while at the same time "),
            Chart::Not(c) => format!("it does not happen that {}", self.chart_text(c)),
        }
    }
}

#[cfg(test)]
mod tests {
    use crate::{load, SourceFile};

    #[test]
    fn nodes_and_charts_read_as_sentences() {
        let m = load(&SourceFile::new(
            "o.tsc",
            include_str!("../../../examples/overtaking.tsc"),
        ))
        .model
        .unwrap();
        let s2 = m.situations[m.situation("S2").unwrap().0].node;
        assert_eq!(
            m.node_text(s2),
            "ego drives in the right lane, other drives in the right lane, ego is at most 25 m behind other, \
             ego is behind other, ego is faster than other, no car is in the left lane within lca_range (50 m) of ego \
             and ego's left indicator is off"
        );
        let f = &m.manoeuvres[m.manoeuvre("close_overtake").unwrap().0].chart;
        let t = m.chart_text(f);
        assert!(
            t.starts_with("first ego drives in the right or the left lane"),
            "{t}"
        );
        assert!(
            t.contains("ego's left indicator is on; then ego drives in the left lane"),
            "{t}"
        );
    }
}

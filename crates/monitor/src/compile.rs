//! From the typed model to programs over slots.
//!
//! Every comparison becomes a linear atom `Σ cᵢ·xᵢ + k op 0` whose variables are (role,
//! slot) pairs, with parameters folded in. Atoms are deduplicated across all contexts and
//! manoeuvres, so a clause that two contexts share is evaluated once per binding. A node
//! becomes a list of conjuncts, each a small flattened boolean program with the set of
//! roles it mentions, so that the evaluator can test a conjunct as soon as its roles are
//! bound and prune the bindings that cannot satisfy it.

use std::collections::HashMap;

use tscx_model::formula::{CmpOp, Formula, LinExpr, Var};
use tscx_model::{Chart, ClassId, Model, NodeId, RoleId, Span};

use tscx_model::layout::Layout;

/// Bit `r` is set when the conjunct mentions role `r`.
pub type RoleMask = u64;

/// The most roles a spec may have: bindings are fixed-size arrays, copied often.
pub const MAX_ROLES: usize = 16;

/// A comparison or test that the monitors evaluate once per binding and share across contexts.
#[derive(Clone, Debug, PartialEq)]
pub enum Atom {
    /// `Σ c·x + k op 0`.
    Linear {
        /// `(c, role, slot)`: coefficient and variable.
        terms: Vec<(f64, u16, u16)>,
        /// The constant.
        k: f64,
        /// The comparison with 0.
        op: CmpOp,
    },
    /// A boolean attribute: true when its slot holds 1.
    Bool {
        /// The role whose object it tests.
        role: u16,
        /// The slot.
        slot: u16,
    },
    /// `#{c ∈ class, c ≠ centre, lo < c.y < hi, |c.x − centre.x| ≤ range} op n`.
    Count(CountAtom),
}

/// A count of objects in a lateral band of a road, near a centre object.
#[derive(Clone, Debug, PartialEq)]
pub struct CountAtom {
    /// The class counted.
    pub class: ClassId,
    /// The role of the road.
    pub road: u16,
    /// The road's slot of the band's right line.
    pub lo: u16,
    /// The road's slot of the band's left line.
    pub hi: u16,
    /// The counted class's x slot.
    pub x: u16,
    /// The counted class's y slot.
    pub y: u16,
    /// The role the range is measured from; it never counts itself.
    pub centre: u16,
    /// The centre's x slot.
    pub centre_x: u16,
    /// The longitudinal range, metres; `None`: the whole road.
    pub range: Option<f64>,
    /// How the count compares with `n`.
    pub op: CmpOp,
    /// The number compared with.
    pub n: u32,
    /// Under an error model: how the region's edges move, by bounds in these slots.
    pub err: Option<CountErr>,
}

/// A count region's edges under an error model ([`tscx_model::formula::RegionErr`]):
/// the slots of the bounds, [`NO_SLOT`] for an edge without one.
#[derive(Clone, Debug, PartialEq)]
pub struct CountErr {
    /// +1 widens the region, −1 shrinks it.
    pub sign: f64,
    /// The counted class's bounds of x and y.
    pub ex: u16,
    /// See `ex`.
    pub ey: u16,
    /// The road's bounds of the band's right and left lines.
    pub elo: u16,
    /// See `elo`.
    pub ehi: u16,
    /// The centre's bound of x.
    pub ecx: u16,
}

/// A slot that does not exist: its bound is 0.
pub const NO_SLOT: u16 = u16::MAX;

impl Atom {
    /// The roles the atom reads, as a bit mask.
    pub fn roles(&self) -> RoleMask {
        match self {
            Atom::Linear { terms, .. } => terms.iter().fold(0, |m, t| m | (1 << t.1)),
            Atom::Bool { role, .. } => 1 << role,
            Atom::Count(c) => (1 << c.road) | (1 << c.centre),
        }
    }
}

/// A flattened boolean program; the last op is the root.
#[derive(Clone, Debug, Default)]
pub struct Program {
    /// The ops, children before parents.
    pub ops: Vec<Op>,
    /// The children of `And` and `Or` ops, by index into `ops`.
    pub children: Vec<u32>,
}

/// One op of a program.
#[derive(Clone, Copy, Debug)]
pub enum Op {
    /// A constant.
    Const(bool),
    /// The atom of this index.
    Atom(u32),
    /// ¬ of the op of this index.
    Not(u32),
    /// Children `children[start..start + len]`.
    And(u32, u32),
    /// ∨ of children `children[start..start + len]`.
    Or(u32, u32),
}

/// One clause of a node, with the roles it needs.
#[derive(Clone, Debug)]
pub struct Conjunct {
    /// The clause as a program.
    pub program: Program,
    /// The roles it reads.
    pub roles: RoleMask,
}

/// A node compiled: the conjunction of its conjuncts.
#[derive(Clone, Debug)]
pub struct CompiledNode {
    /// Its conjuncts.
    pub conjuncts: Vec<Conjunct>,
    /// Every role it reads.
    pub roles: RoleMask,
    /// How long it must hold in a sequence, seconds.
    pub min_duration: f64,
}

/// A context monitor M_S: the context's node, evaluated over every binding of its roles.
#[derive(Clone, Debug)]
pub struct CompiledContext {
    /// The explanation (index) whose context it is.
    pub explanation: usize,
    /// The context's compiled node.
    pub node: usize,
    /// The roles to bind, in enumeration order: ego first, then roads, then the rest.
    pub order: Vec<RoleId>,
    /// For each conjunct of the node, the level (index into `order`) at which all its
    /// roles are bound.
    pub level_of: Vec<usize>,
    /// The conjuncts to test at each level.
    pub by_level: Vec<Vec<usize>>,
}

/// A manoeuvre chart over compiled node indices.
#[derive(Clone, Debug, PartialEq)]
pub enum CChart {
    /// One node.
    Node(usize),
    /// The parts one after another.
    Seq(Vec<CChart>),
    /// One of the parts.
    Alt(Vec<CChart>),
    /// Every part over the same frames.
    Par(Vec<CChart>),
    /// Not the part.
    Not(Box<CChart>),
}

impl CChart {
    /// The nodes of the chart, each once, in order of appearance, appended to `out`.
    pub fn nodes(&self, out: &mut Vec<usize>) {
        match self {
            CChart::Node(n) => {
                if !out.contains(n) {
                    out.push(*n)
                }
            }
            CChart::Seq(cs) | CChart::Alt(cs) | CChart::Par(cs) => {
                cs.iter().for_each(|c| c.nodes(out))
            }
            CChart::Not(c) => c.nodes(out),
        }
    }
}

/// Why a model cannot be monitored.
#[derive(Clone, Debug, PartialEq)]
pub enum CompileError {
    /// More roles than [`MAX_ROLES`].
    TooManyRoles(usize),
    /// A manoeuvre uses a role its context does not bind.
    UnboundRole {
        /// The explanation.
        explanation: String,
        /// The manoeuvre.
        manoeuvre: String,
        /// The role.
        role: String,
    },
    /// Something else the monitor cannot run, and why.
    Unsupported(String),
}

impl std::fmt::Display for CompileError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            CompileError::TooManyRoles(n) => write!(f, "the spec has {n} roles; the monitor supports {MAX_ROLES}"),
            CompileError::UnboundRole { explanation, manoeuvre, role } => write!(
                f,
                "manoeuvre `{manoeuvre}` of explanation `{explanation}` uses role `{role}`, which its context does not bind; manoeuvres inherit the context's binding"
            ),
            CompileError::Unsupported(s) => f.write_str(s),
        }
    }
}

impl std::error::Error for CompileError {}

/// A class invariant compiled over one object: role 0 of each program is that object.
#[derive(Clone, Debug)]
pub struct CompiledInvariant {
    /// The class whose objects it holds for.
    pub class: ClassId,
    /// The conjuncts that are no single short comparison (those are in
    /// [`Compiled::invariant_checks`]): the invariant is broken when one is false.
    pub programs: Vec<Program>,
    /// The invariant in the paper's notation, for the events that name it.
    pub text: String,
    /// Where the spec states it.
    pub span: Span,
}

/// One conjunct of an invariant that is a single comparison of at most
/// [`CHECK_TERMS`] of the object's slots, `Σ c·slot + k op 0` (negated when `negated`):
/// most invariants are, and every frame tests every object's invariants.
#[derive(Clone, Copy, Debug)]
pub struct InvariantCheck {
    /// The class (index) whose objects it tests.
    pub class: u32,
    /// The invariant (index into `Compiled::invariants`).
    pub invariant: u32,
    /// `(c, slot)` pairs; unused ones have c = 0.
    pub terms: [(f64, u16); CHECK_TERMS],
    /// The constant.
    pub k: f64,
    /// The comparison with 0.
    pub op: CmpOp,
    /// Whether the invariant holds when the comparison is false.
    pub negated: bool,
}

/// The most slots an [`InvariantCheck`] reads; unused terms have coefficient 0 and
/// read the first term's slot.
pub const CHECK_TERMS: usize = 3;

/// A model compiled for the monitor: slot programs over (role, slot) variables.
#[derive(Clone, Debug)]
pub struct Compiled {
    /// How frames are laid out.
    pub layout: Layout,
    /// Every atom, each once.
    pub atoms: Vec<Atom>,
    /// Every node of every context and manoeuvre.
    pub nodes: Vec<CompiledNode>,
    /// One per explanation.
    pub contexts: Vec<CompiledContext>,
    /// Per explanation: (manoeuvre index, expectable?, chart).
    pub manoeuvres: Vec<Vec<(usize, bool, CChart)>>,
    /// Role classes, by role id.
    pub role_class: Vec<ClassId>,
    /// The model node each compiled node came from.
    pub node_origin: Vec<NodeId>,
    /// The x slot of each role's position anchor (y is the next slot), if it has one.
    pub role_anchor: Vec<Option<u16>>,
    /// Contexts that bind the same roles in the same order, evaluated together: one
    /// enumeration of bindings, and each shared atom evaluated once per binding.
    pub groups: Vec<Group>,
    /// Every class invariant, checked on every object of its class in every frame.
    pub invariants: Vec<CompiledInvariant>,
    /// The invariants' short comparisons, in one flat list.
    pub invariant_checks: Vec<InvariantCheck>,
}

/// Contexts that bind the same roles in the same order.
#[derive(Clone, Debug)]
pub struct Group {
    /// The roles, ego first.
    pub order: Vec<RoleId>,
    /// The contexts (indices into `Compiled::contexts`).
    pub contexts: Vec<usize>,
    /// The roles after ego, each with its class id: what a frame's candidates are
    /// looked up by.
    pub others: Vec<(usize, usize)>,
    /// Whether two roles after ego share a class, so that one object could be picked
    /// for both.
    pub shared_class: bool,
    /// The classes of its road roles (classes with lanes). A road is always there in the
    /// world: a frame without an object of such a class lacks a signal, and the group's
    /// verdicts are unknown, as without ego.
    pub road_classes: Vec<usize>,
    /// For each atom, the level at which its roles are all bound (`u8::MAX` if never).
    pub atom_level: Vec<u8>,
}

struct Builder<'m> {
    model: &'m Model,
    layout: Layout,
    params: Vec<f64>,
    atoms: Vec<Atom>,
    atom_index: HashMap<String, u32>,
    nodes: Vec<CompiledNode>,
    node_index: HashMap<NodeId, usize>,
    node_origin: Vec<NodeId>,
}

/// Compile a model; refused when it has too many roles or a manoeuvre uses a role its context does not bind.
pub fn compile(model: &Model) -> Result<Compiled, CompileError> {
    if model.roles.len() > MAX_ROLES {
        return Err(CompileError::TooManyRoles(model.roles.len()));
    }
    let mut b = Builder {
        model,
        layout: Layout::new(model),
        params: model.param_values(),
        atoms: Vec::new(),
        atom_index: HashMap::new(),
        nodes: Vec::new(),
        node_index: HashMap::new(),
        node_origin: Vec::new(),
    };
    let mut contexts = Vec::new();
    let mut manoeuvres = Vec::new();
    for (ei, e) in model.explanations.iter().enumerate() {
        let node_id = model.situations[e.context.0].node;
        let node = b.node(node_id);
        let roles = b.nodes[node].roles | 1; // ego is always bound
        let order = binding_order(model, roles);
        let level_of: Vec<usize> = b.nodes[node]
            .conjuncts
            .iter()
            .map(|c| {
                order
                    .iter()
                    .rposition(|r| c.roles & (1 << r.0) != 0)
                    .unwrap_or(0)
            })
            .collect();
        let mut by_level = vec![Vec::new(); order.len()];
        for (j, &l) in level_of.iter().enumerate() {
            by_level[l].push(j);
        }
        contexts.push(CompiledContext {
            explanation: ei,
            node,
            order,
            level_of,
            by_level,
        });
        let mut ms = Vec::new();
        for (set, expectable) in [(&e.expectable, true), (&e.unexpectable, false)] {
            for m in set {
                let man = &model.manoeuvres[m.0];
                let chart = b.chart(&man.chart);
                let mut used = 0;
                mask_of(&b.nodes, &chart, &mut used);
                if let Some(r) =
                    (0..model.roles.len()).find(|r| used & (1 << r) != 0 && roles & (1 << r) == 0)
                {
                    return Err(CompileError::UnboundRole {
                        explanation: e.name.clone(),
                        manoeuvre: man.name.clone(),
                        role: model.roles[r].name.clone(),
                    });
                }
                ms.push((m.0, expectable, chart));
            }
        }
        manoeuvres.push(ms);
    }
    let mut invariants = Vec::new();
    let mut invariant_checks = Vec::new();
    for (ci, class) in model.classes.iter().enumerate() {
        for (f, span) in &class.invariants {
            let mut parts = Vec::new();
            split_and(f, &mut parts);
            let mut programs = Vec::new();
            for g in parts {
                let mut program = Program::default();
                let mut roles = 0;
                b.formula(g, &mut program, &mut roles);
                let (atom, negated) = match program.ops.as_slice() {
                    [Op::Atom(a)] => (*a, false),
                    [Op::Atom(a), Op::Not(0)] => (*a, true),
                    _ => {
                        programs.push(program);
                        continue;
                    }
                };
                match &b.atoms[atom as usize] {
                    Atom::Linear { terms, k, op } if (1..=CHECK_TERMS).contains(&terms.len()) => {
                        // Padded with the first slot: 0 · NaN is NaN only when that
                        // term is NaN itself, and then the comparison is unknown anyway.
                        let mut t = [(0.0, terms[0].2); CHECK_TERMS];
                        for (j, &(c, _, slot)) in terms.iter().enumerate() {
                            t[j] = (c, slot);
                        }
                        invariant_checks.push(InvariantCheck {
                            class: ci as u32,
                            invariant: invariants.len() as u32,
                            terms: t,
                            k: *k,
                            op: *op,
                            negated,
                        });
                    }
                    _ => programs.push(program),
                }
            }
            invariants.push(CompiledInvariant {
                class: ClassId(ci),
                programs,
                text: model.formula_to_string(f),
                span: *span,
            });
        }
    }
    let role_anchor = model
        .roles
        .iter()
        .map(|r| {
            model
                .position_anchor(r.class)
                .map(|a| b.layout.classes[r.class.0].attr_slot[a.0] as u16)
        })
        .collect();
    let mut groups: Vec<Group> = Vec::new();
    for (ci, ctx) in contexts.iter().enumerate() {
        match groups.iter_mut().find(|g| g.order == ctx.order) {
            Some(g) => g.contexts.push(ci),
            None => {
                let others: Vec<(usize, usize)> = (ctx.order.iter().skip(1))
                    .map(|r| (r.0, model.roles[r.0].class.0))
                    .collect();
                let shared_class = (others.iter().enumerate())
                    .any(|(i, a)| others[..i].iter().any(|b| b.1 == a.1));
                let road_classes = (others.iter())
                    .map(|&(_, c)| c)
                    .filter(|&c| !model.classes[c].lanes.is_empty())
                    .collect();
                groups.push(Group {
                    order: ctx.order.clone(),
                    contexts: vec![ci],
                    others,
                    shared_class,
                    road_classes,
                    atom_level: Vec::new(),
                })
            }
        }
    }
    for g in &mut groups {
        g.atom_level = b
            .atoms
            .iter()
            .map(|a| {
                let roles = a.roles();
                let all_bound = (0..MAX_ROLES)
                    .all(|r| roles & (1 << r) == 0 || g.order.iter().any(|o| o.0 == r));
                if !all_bound {
                    return u8::MAX;
                }
                g.order
                    .iter()
                    .rposition(|r| roles & (1 << r.0) != 0)
                    .unwrap_or(0) as u8
            })
            .collect();
    }
    let compiled = Compiled {
        groups,
        role_anchor,
        role_class: model.roles.iter().map(|r| r.class).collect(),
        layout: b.layout,
        atoms: b.atoms,
        nodes: b.nodes,
        contexts,
        manoeuvres,
        node_origin: b.node_origin,
        invariants,
        invariant_checks,
    };
    Ok(compiled)
}

fn mask_of(nodes: &[CompiledNode], c: &CChart, out: &mut RoleMask) {
    match c {
        CChart::Node(n) => *out |= nodes[*n].roles,
        CChart::Seq(cs) | CChart::Alt(cs) | CChart::Par(cs) => {
            cs.iter().for_each(|c| mask_of(nodes, c, out))
        }
        CChart::Not(c) => mask_of(nodes, c, out),
    }
}

/// Ego first; then roles of classes with lanes (roads: few objects, many clauses depend
/// on them); then the others in declaration order.
fn binding_order(model: &Model, roles: RoleMask) -> Vec<RoleId> {
    let mut order = vec![RoleId(0)];
    let mut rest: Vec<RoleId> = (1..model.roles.len())
        .filter(|r| roles & (1 << r) != 0)
        .map(RoleId)
        .collect();
    rest.sort_by_key(|r| {
        (
            model.classes[model.roles[r.0].class.0].lanes.is_empty(),
            r.0,
        )
    });
    order.extend(rest);
    order
}

impl Builder<'_> {
    fn node(&mut self, id: NodeId) -> usize {
        if let Some(&i) = self.node_index.get(&id) {
            return i;
        }
        let node = &self.model.nodes[id.0];
        let mut conjuncts = Vec::new();
        for e in &node.elements {
            // Split top-level conjunctions: finer conjuncts prune earlier.
            let mut parts = Vec::new();
            split_and(&e.clause, &mut parts);
            for f in parts {
                let mut p = Program::default();
                let mut roles = 0;
                self.formula(f, &mut p, &mut roles);
                conjuncts.push(Conjunct { program: p, roles });
            }
        }
        let roles = conjuncts.iter().fold(0, |m, c| m | c.roles);
        let i = self.nodes.len();
        self.nodes.push(CompiledNode {
            conjuncts,
            roles,
            min_duration: node.min_duration,
        });
        self.node_origin.push(id);
        self.node_index.insert(id, i);
        i
    }

    fn chart(&mut self, c: &Chart) -> CChart {
        match c {
            Chart::Node(n) => CChart::Node(self.node(*n)),
            Chart::Seq(cs) => CChart::Seq(cs.iter().map(|c| self.chart(c)).collect()),
            Chart::Alt(cs) => CChart::Alt(cs.iter().map(|c| self.chart(c)).collect()),
            Chart::Par(cs) => CChart::Par(cs.iter().map(|c| self.chart(c)).collect()),
            Chart::Not(c) => CChart::Not(Box::new(self.chart(c))),
        }
    }

    fn slot_of(&self, v: &Var) -> (u16, u16) {
        match v {
            Var::Role(r, f) => {
                let class = self.model.roles[r.0].class;
                (r.0 as u16, self.layout.classes[class.0].slot(f) as u16)
            }
            // An invariant's object is role 0 of its program.
            Var::This(c, f) => (0, self.layout.classes[c.0].slot(f) as u16),
            // Node formulas only speak of roles; the checker guarantees it.
            Var::Bound(..) => (0, 0),
        }
    }

    fn atom(&mut self, a: Atom) -> u32 {
        let key = format!("{a:?}");
        if let Some(&i) = self.atom_index.get(&key) {
            return i;
        }
        let i = self.atoms.len() as u32;
        self.atoms.push(a);
        self.atom_index.insert(key, i);
        i
    }

    fn push(p: &mut Program, op: Op) -> u32 {
        p.ops.push(op);
        (p.ops.len() - 1) as u32
    }

    fn formula(&mut self, f: &Formula, p: &mut Program, roles: &mut RoleMask) -> u32 {
        match f {
            Formula::Const(b) => Self::push(p, Op::Const(*b)),
            Formula::Bool(v) => {
                let (role, slot) = self.slot_of(v);
                *roles |= 1 << role;
                let a = self.atom(Atom::Bool { role, slot });
                Self::push(p, Op::Atom(a))
            }
            Formula::Cmp(l, op, r) => {
                let lhs = l.linearize(&self.params);
                let rhs = r.linearize(&self.params);
                let mut terms = Vec::new();
                let mut diff = LinExpr::default();
                diff.terms.extend(lhs.terms);
                diff.terms
                    .extend(rhs.terms.into_iter().map(|(c, v)| (-c, v)));
                diff.constant = lhs.constant - rhs.constant;
                // Merge equal variables; keep a canonical order so that atoms dedupe.
                let mut merged: Vec<(f64, (u16, u16))> = Vec::new();
                for (c, v) in &diff.terms {
                    let s = self.slot_of(v);
                    match merged.iter_mut().find(|m| m.1 == s) {
                        Some(m) => m.0 += c,
                        None => merged.push((*c, s)),
                    }
                }
                merged.retain(|m| m.0 != 0.0);
                merged.sort_by_key(|m| m.1);
                for (c, (r, s)) in merged {
                    *roles |= 1 << r;
                    terms.push((c, r, s));
                }
                // One atom for a comparison and its complement, and for `a < b` and
                // `b > a`: `≥`, `≤`, `=` become ¬`<`, ¬`>`, ¬`≠` (Kleene's ¬ keeps NaN
                // unknown; robustness only changes sign), and the first coefficient is
                // made positive. Both are exact in floating point.
                let (mut op, negated) = match op {
                    CmpOp::Ge => (CmpOp::Lt, true),
                    CmpOp::Le => (CmpOp::Gt, true),
                    CmpOp::Eq => (CmpOp::Ne, true),
                    op => (*op, false),
                };
                let mut k = diff.constant;
                if terms.first().is_some_and(|t| t.0 < 0.0) {
                    for t in &mut terms {
                        t.0 = -t.0;
                    }
                    k = -k;
                    op = match op {
                        CmpOp::Lt => CmpOp::Gt,
                        CmpOp::Gt => CmpOp::Lt,
                        op => op,
                    };
                }
                let a = self.atom(Atom::Linear { terms, k, op });
                let a = Self::push(p, Op::Atom(a));
                if negated {
                    Self::push(p, Op::Not(a))
                } else {
                    a
                }
            }
            Formula::Count(region, op, n) => {
                let road_class = self.model.roles[region.road.0].class;
                let rl = &self.layout.classes[road_class.0];
                let cl = &self.layout.classes[region.class.0];
                let centre_class = self.model.roles[region.centre.0].class;
                let centre_anchor = self
                    .model
                    .position_anchor(centre_class)
                    .unwrap_or(tscx_model::AttrId(0));
                let ccl = &self.layout.classes[centre_class.0];
                let c = CountAtom {
                    class: region.class,
                    road: region.road.0 as u16,
                    lo: rl.slot(&region.lo) as u16,
                    hi: rl.slot(&region.hi) as u16,
                    x: cl.attr_slot[region.anchor.0] as u16,
                    y: (cl.attr_slot[region.anchor.0] + 1) as u16,
                    centre: region.centre.0 as u16,
                    centre_x: ccl.attr_slot[centre_anchor.0] as u16,
                    range: region
                        .within
                        .as_ref()
                        .map(|t| t.linearize(&self.params).constant),
                    op: *op,
                    n: *n,
                    err: region.err.as_ref().map(|e| {
                        let vec2 = |cl: &tscx_model::layout::ClassLayout,
                                    a: Option<tscx_model::AttrId>,
                                    k: usize| {
                            a.map_or(NO_SLOT, |a| (cl.attr_slot[a.0] + k) as u16)
                        };
                        CountErr {
                            sign: e.sign,
                            ex: vec2(cl, e.anchor, 0),
                            ey: vec2(cl, e.anchor, 1),
                            elo: e.lo.as_ref().map_or(NO_SLOT, |f| rl.slot(f) as u16),
                            ehi: e.hi.as_ref().map_or(NO_SLOT, |f| rl.slot(f) as u16),
                            ecx: vec2(ccl, e.centre, 0),
                        }
                    }),
                };
                *roles |= (1 << c.road) | (1 << c.centre);
                let a = self.atom(Atom::Count(c));
                Self::push(p, Op::Atom(a))
            }
            Formula::Not(g) => {
                let c = self.formula(g, p, roles);
                // ¬¬a is a: the inner ¬ is the last op, right after a.
                if let (Some(&Op::Not(x)), true) =
                    (p.ops.get(c as usize), c as usize + 1 == p.ops.len())
                {
                    p.ops.pop();
                    return x;
                }
                Self::push(p, Op::Not(c))
            }
            Formula::And(gs) | Formula::Or(gs) => {
                let kids: Vec<u32> = gs.iter().map(|g| self.formula(g, p, roles)).collect();
                let start = p.children.len() as u32;
                p.children.extend(kids);
                let len = gs.len() as u32;
                let op = if matches!(f, Formula::And(_)) {
                    Op::And(start, len)
                } else {
                    Op::Or(start, len)
                };
                Self::push(p, op)
            }
            Formula::Implies(a, b) => {
                let x = self.formula(a, p, roles);
                let nx = Self::push(p, Op::Not(x));
                let y = self.formula(b, p, roles);
                let start = p.children.len() as u32;
                p.children.extend([nx, y]);
                Self::push(p, Op::Or(start, 2))
            }
        }
    }
}

fn split_and<'f>(f: &'f Formula, out: &mut Vec<&'f Formula>) {
    match f {
        Formula::And(gs) => gs.iter().for_each(|g| split_and(g, out)),
        other => out.push(other),
    }
}

//! Straight-line evaluation of a group's contexts under one complete binding.
//!
//! The joint enumeration of [`crate::eval`] tests conjuncts as soon as their roles are
//! bound and prunes the bindings that fail, which pays when a frame has many candidates
//! per role. Most frames have very few (the case study: one car besides ego, one road),
//! and there the bookkeeping of pruning costs more than the atoms themselves. A tape
//! evaluates every atom the group needs once, in order, into registers, then the boolean
//! steps of every context's node over those registers: no recursion, no memo, no pruning.
//! Every conjunct is evaluated, so a tape's verdict is the exact one, robustness included.
//! Without exact robustness ([`crate::eval::Evaluator::exact`]) a tape computes truth
//! only: atoms become bits, and a node that is a conjunction of atoms and negated atoms
//! (most are) is decided by a few word operations on them.
//!
//! How the evaluator uses tapes: `eval::Evaluator::contexts` evaluates all contexts that
//! bind the same roles together (a `Group`). A frame with at most four candidate bindings
//! (the case study always has one) runs the group's `Tape`: a straight-line program that gathers the binding's
//! variables into a dense buffer, evaluates every atom the group needs once, in a loop
//! per kind (short linear, long linear, boolean, count), then decides each node. Without
//! `exact` a tape computes truth only: atoms become bits, and a node that is a
//! conjunction of literals is decided by a few word operations on them. When the atoms
//! fit one word (the case study: 12) the bits stay in registers: short linear atoms are
//! all `> 0` (`< 0` is `−v > 0`) and tested without branches, and the count atoms are
//! skipped when every root that uses one is already false. The variable buffer
//! (`Vars`) has room for every `u16` variable number, so that no read needs a
//! bounds check, and variables are numbered in (role, slot) order and gathered one role
//! at a time; the frame's only binding writes its verdicts directly. A frame with more
//! bindings goes through the pruning enumeration: each conjunct tested as soon as its
//! roles are bound, each atom memoised for the binding at its level.

use tscx_model::eval::Truth;
use tscx_model::formula::CmpOp;

use crate::compile::{Atom, CompileError, Compiled, Group, Op, Program, MAX_ROLES};
use crate::value::{self, compare, Binding, ContextVerdict, Val};
use tscx_model::layout::SlotFrame;

/// How many variables a tape may have: its variable numbers are `u16`.
pub const VARS: usize = 1 << 16;

/// Every tape of a compiled model: one per group of contexts, for frames with few
/// bindings, and one per explanation with every node its manoeuvres use, each reported
/// under its own index (tracking evaluates them under one binding).
#[derive(Debug, Default)]
pub struct Tapes {
    /// One tape per group of contexts (`Compiled::groups`).
    pub groups: Vec<Tape>,
    /// One tape per explanation: every node its manoeuvres use.
    pub manoeuvres: Vec<Tape>,
}

impl Tapes {
    /// The tapes of `compiled`; refused when one reads more signals than a tape's
    /// variable buffer holds.
    pub fn build(compiled: &Compiled) -> Result<Tapes, CompileError> {
        let groups: Vec<Tape> = compiled
            .groups
            .iter()
            .map(|g| Tape::build(compiled, g))
            .collect();
        let manoeuvres: Vec<Tape> = compiled
            .manoeuvres
            .iter()
            .map(|ms| {
                let mut nodes = Vec::new();
                for (_, _, chart) in ms {
                    chart.nodes(&mut nodes);
                }
                let roots: Vec<(usize, usize)> = nodes.iter().map(|&n| (n, n)).collect();
                Tape::of_nodes(compiled, &roots)
            })
            .collect();
        let signals = groups.iter().chain(&manoeuvres).map(Tape::signals).max();
        if let Some(n) = signals.filter(|&n| n > VARS) {
            return Err(CompileError::Unsupported(format!(
                "a context or its manoeuvres read {n} distinct signals of their roles; the monitor supports {VARS}"
            )));
        }
        Ok(Tapes { groups, manoeuvres })
    }
}

/// The variables of one binding, by a tape's variable number. The buffer has room for
/// every number a `u16` can hold, so that no read needs a bounds check; the pages no
/// tape reaches are never touched.
pub struct Vars(Box<[f64; VARS]>);

impl Default for Vars {
    fn default() -> Self {
        let zeros = vec![0.0; VARS].into_boxed_slice();
        match zeros.try_into() {
            Ok(b) => Vars(b),
            Err(_) => unreachable!("the buffer has VARS entries"),
        }
    }
}

impl std::fmt::Debug for Vars {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("Vars")
    }
}

impl Clone for Vars {
    fn clone(&self) -> Self {
        Vars::default()
    }
}

impl Vars {
    #[inline]
    fn at(&self, v: u16) -> f64 {
        self.0[v as usize]
    }
}

/// A linear atom of at most two terms: `k + c₀·x[v₀] + c₁·x[v₁] op 0`. A missing term
/// reads variable 0, the constant 0, with coefficient 0.
#[derive(Clone, Copy, Debug)]
struct Lin2 {
    k: f64,
    c: [f64; 2],
    v: [u16; 2],
    op: CmpOp,
    accept: u8,
}

/// A longer linear atom: `k + Σ terms[start..end] op 0`.
#[derive(Clone, Copy, Debug)]
struct LinN {
    start: u32,
    end: u32,
    k: f64,
    op: CmpOp,
    accept: u8,
}

/// A count atom: its index in [`Compiled::atoms`] and the variables of its region's
/// bounds and centre, gathered with the others.
#[derive(Clone, Copy, Debug)]
struct CountReg {
    atom: u32,
    lo: u16,
    hi: u16,
    centre_x: u16,
}

/// A register reference with this bit set reads the register negated.
const NEG: u32 = 1 << 31;

/// One register computed from earlier ones.
#[derive(Clone, Copy, Debug)]
enum Step {
    Const(bool),
    /// Over the register references `children[start..end]`.
    And(u32, u32),
    Or(u32, u32),
}

/// The straight-line program of one group of contexts.
///
/// A binding's run first gathers the variables (role, slot) the atoms read into a dense
/// buffer, then fills registers in this order: the short linear atoms, the long ones,
/// the boolean atoms, the count atoms, then the steps. Each kind has a loop of its own,
/// without dispatch.
#[derive(Clone, Debug, Default)]
pub struct Tape {
    /// The distinct (role, slot) pairs read; variable 0 is the constant 0.
    vars: Vec<(u8, u16)>,
    /// The short linear atoms, all `> 0` (the compiler makes every comparison `<`, `>`
    /// or `≠`; `< 0` becomes `−v > 0`). Any other goes with the long ones.
    lin2: Vec<Lin2>,
    lin_n: Vec<LinN>,
    /// Terms of the long linear atoms: (coefficient, variable).
    terms: Vec<(f64, u16)>,
    /// Boolean atoms, by variable.
    bools: Vec<u16>,
    /// Count atoms, by their index in [`Compiled::atoms`].
    counts: Vec<CountReg>,
    steps: Vec<Step>,
    children: Vec<u32>,
    /// Each context of the group and the register reference of its node's value.
    roots: Vec<(usize, u32)>,
    /// Per root, when its node is a conjunction of atoms and negated atoms: the atoms
    /// that must be true and those that must be false, as bit masks over the atom
    /// registers. Truth-only evaluation then decides the node in a few word operations.
    literals: Vec<Option<Literals>>,
    /// When every root is such a conjunction and the atoms fit one word: each root's
    /// index and its two masks, for the common case without a look at `literals`.
    word_roots: Vec<(usize, u64, u64)>,
    /// With `word_roots`: the bits of the count atoms.
    count_mask: u64,
    /// Whether some root needs the steps in truth-only evaluation.
    steps_for_truth: bool,
    /// The slot of each variable; after variable 0 they are ordered by role.
    var_slots: Vec<u16>,
    /// Each role the variables belong to, with the range of its variables: one object
    /// lookup per role.
    roles: Vec<(u8, u16, u16)>,
}

/// The most atoms a group may have for truth-only evaluation by bits; a group with more
/// is evaluated with robustness, and its truth taken from that.
pub const MAX_BIT_ATOMS: usize = 256;
const WORDS: usize = MAX_BIT_ATOMS / 64;

/// A conjunction of literals over the atom registers: per word of 64 atoms, those that
/// must be true and those that must be false.
#[derive(Clone, Copy, Debug, Default)]
struct Literals {
    pos: [u64; WORDS],
    neg: [u64; WORDS],
}

/// The truth of every atom register of one binding, as bits.
#[derive(Clone, Copy, Debug, Default)]
struct Bits {
    truth: [u64; WORDS],
    unknown: [u64; WORDS],
}

impl Bits {
    #[inline]
    fn set(&mut self, i: usize, t: Truth) {
        let (w, b) = (i / 64 % WORDS, 1u64 << (i % 64));
        match t {
            Truth::True => self.truth[w] |= b,
            Truth::Unknown => self.unknown[w] |= b,
            Truth::False => {}
        }
    }

    /// Register `i` is `v op 0`, where `accept` is [`accepts`]`(op)`.
    #[inline]
    fn test(&mut self, i: usize, v: f64, accept: u8) {
        let (t, u) = test(v, accept);
        let (w, s) = (i / 64 % WORDS, i % 64);
        self.truth[w] |= t << s;
        self.unknown[w] |= u << s;
    }

    #[inline]
    fn get(&self, i: usize) -> Truth {
        let (w, b) = (i / 64 % WORDS, 1u64 << (i % 64));
        if self.truth[w] & b != 0 {
            Truth::True
        } else if self.unknown[w] & b != 0 {
            Truth::Unknown
        } else {
            Truth::False
        }
    }

    #[inline]
    fn conjunction(&self, l: &Literals, words: usize) -> Truth {
        if words <= 1 {
            let (t, u) = (self.truth[0], self.unknown[0]);
            return if (!t & !u & l.pos[0]) | (t & l.neg[0]) != 0 {
                Truth::False
            } else if u & (l.pos[0] | l.neg[0]) != 0 {
                Truth::Unknown
            } else {
                Truth::True
            };
        }
        let (mut false_, mut unknown) = (0, 0);
        for w in 0..words.min(WORDS) {
            let (t, u) = (self.truth[w], self.unknown[w]);
            false_ |= (!t & !u & l.pos[w]) | (t & l.neg[w]);
            unknown |= u & (l.pos[w] | l.neg[w]);
        }
        if false_ != 0 {
            Truth::False
        } else if unknown != 0 {
            Truth::Unknown
        } else {
            Truth::True
        }
    }
}

impl Tape {
    /// The tape of a group: each atom its contexts use becomes one register, shared by
    /// every context that uses it. Roots are the contexts' indices.
    pub fn build(c: &Compiled, g: &Group) -> Tape {
        let roots: Vec<(usize, usize)> = g
            .contexts
            .iter()
            .map(|&ci| (ci, c.contexts[ci].node))
            .collect();
        Tape::of_nodes(c, &roots)
    }

    /// The tape of compiled nodes, each given with the index it is reported under.
    pub fn of_nodes(c: &Compiled, nodes: &[(usize, usize)]) -> Tape {
        let mut tape = Tape {
            // Variable 0, the constant 0, under a key no (role, slot) has.
            vars: vec![(u8::MAX, u16::MAX)],
            ..Tape::default()
        };
        let mut used: Vec<u32> = Vec::new();
        for &(_, n) in nodes {
            for conj in &c.nodes[n].conjuncts {
                for op in &conj.program.ops {
                    if let Op::Atom(a) = op {
                        if !used.contains(a) {
                            used.push(*a);
                        }
                    }
                }
            }
        }
        // Registers in the order the run fills them.
        let kind = |a: &u32| match &c.atoms[*a as usize] {
            Atom::Linear { terms, op, .. }
                if terms.len() <= 2 && matches!(op, CmpOp::Gt | CmpOp::Lt) =>
            {
                0
            }
            Atom::Linear { .. } => 1,
            Atom::Bool { .. } => 2,
            Atom::Count(_) => 3,
        };
        used.sort_by_key(kind);
        let mut atom_reg = vec![None; c.atoms.len()];
        for (r, &a) in used.iter().enumerate() {
            atom_reg[a as usize] = Some(r as u32);
            match &c.atoms[a as usize] {
                Atom::Linear { terms, k, op } if kind(&a) == 0 => {
                    // `v < 0` as `−v > 0`: negation is exact and keeps the robustness,
                    // and leaves one test, `> 0`.
                    let (sign, op) = match op {
                        CmpOp::Lt => (-1.0, CmpOp::Gt),
                        op => (1.0, *op),
                    };
                    let mut l = Lin2 {
                        k: sign * k,
                        c: [0.0; 2],
                        v: [0; 2],
                        op,
                        accept: accepts(op),
                    };
                    for (j, &(coef, role, slot)) in terms.iter().enumerate() {
                        l.c[j] = sign * coef;
                        l.v[j] = tape.var(role, slot);
                    }
                    tape.lin2.push(l);
                }
                Atom::Linear { terms, k, op } => {
                    let start = tape.terms.len() as u32;
                    for &(coef, role, slot) in terms {
                        let v = tape.var(role, slot);
                        tape.terms.push((coef, v));
                    }
                    tape.lin_n.push(LinN {
                        start,
                        end: tape.terms.len() as u32,
                        k: *k,
                        op: *op,
                        accept: accepts(*op),
                    });
                }
                Atom::Bool { role, slot } => {
                    let v = tape.var(*role, *slot);
                    tape.bools.push(v);
                }
                Atom::Count(ca) => {
                    let count = CountReg {
                        atom: a,
                        lo: tape.var(ca.road, ca.lo),
                        hi: tape.var(ca.road, ca.hi),
                        centre_x: tape.var(ca.centre, ca.centre_x),
                    };
                    tape.counts.push(count);
                }
            }
        }
        let mut b = TapeBuilder {
            tape,
            atom_reg,
            atoms: used.len() as u32,
        };
        for &(ci, n) in nodes {
            let node = &c.nodes[n];
            let regs: Vec<u32> = node
                .conjuncts
                .iter()
                .map(|conj| b.program(&conj.program))
                .collect();
            let root = match regs.as_slice() {
                [] => b.push(Step::Const(true)),
                [one] => *one,
                _ => b.list(&regs, true),
            };
            b.tape.roots.push((ci, root));
            let literals = node
                .conjuncts
                .iter()
                .map(|conj| literal(&conj.program))
                .collect::<Option<Vec<_>>>()
                .map(|ls| {
                    let mut l = Literals::default();
                    for (a, negated) in ls {
                        let r = b.atom_reg[a as usize].unwrap_or(0) as usize;
                        let (w, bit) = (r / 64 % WORDS, 1u64 << (r % 64));
                        if negated {
                            l.neg[w] |= bit;
                        } else {
                            l.pos[w] |= bit;
                        }
                    }
                    l
                });
            b.tape.literals.push(literals);
        }
        b.tape.steps_for_truth = b.tape.literals.iter().any(Option::is_none);
        if !b.tape.steps_for_truth && b.tape.atoms() <= 64 {
            b.tape.word_roots = (b.tape.roots.iter().zip(&b.tape.literals))
                .filter_map(|(&(ci, _), l)| l.map(|l| (ci, l.pos[0], l.neg[0])))
                .collect();
            let first = b.tape.atoms() - b.tape.counts.len();
            b.tape.count_mask = (first..b.tape.atoms()).fold(0, |m, i| m | 1 << (i % 64));
        }
        b.tape.group_vars_by_role();
        b.tape
    }

    /// Renumber the variables in (role, slot) order, variable 0 first, and record each
    /// role's range.
    fn group_vars_by_role(&mut self) {
        let mut order: Vec<usize> = (1..self.vars.len()).collect();
        order.sort_by_key(|&i| self.vars[i]);
        order.insert(0, 0);
        let mut new = vec![0u16; self.vars.len()];
        for (n, &old) in order.iter().enumerate() {
            new[old] = n as u16;
        }
        let re = |v: &mut u16| *v = new[*v as usize];
        for l in &mut self.lin2 {
            l.v.iter_mut().for_each(re);
        }
        self.terms.iter_mut().for_each(|t| re(&mut t.1));
        self.bools.iter_mut().for_each(re);
        for c in &mut self.counts {
            [&mut c.lo, &mut c.hi, &mut c.centre_x]
                .into_iter()
                .for_each(re);
        }
        self.vars = order.iter().map(|&i| self.vars[i]).collect();
        self.var_slots = self.vars.iter().map(|v| v.1).collect();
        self.roles.clear();
        for (i, &(role, _)) in self.vars.iter().enumerate().skip(1) {
            match self.roles.last_mut() {
                Some(last) if last.0 == role => last.2 = i as u16 + 1,
                _ => self.roles.push((role, i as u16, i as u16 + 1)),
            }
        }
    }

    fn var(&mut self, role: u16, slot: u16) -> u16 {
        let key = (role as u8, slot);
        match self.vars.iter().position(|&v| v == key) {
            Some(i) => i as u16,
            None => {
                self.vars.push(key);
                (self.vars.len() - 1) as u16
            }
        }
    }

    /// How many distinct signals (role, slot) the tape reads.
    pub fn signals(&self) -> usize {
        self.vars.len() - 1
    }

    fn atoms(&self) -> usize {
        self.lin2.len() + self.lin_n.len() + self.bools.len() + self.counts.len()
    }

    /// How many registers the tape fills.
    pub fn len(&self) -> usize {
        self.atoms() + self.steps.len()
    }

    /// Whether the tape has no register.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Whether truth-only evaluation by bits applies: the group's atoms fit the masks.
    pub fn bits(&self) -> bool {
        self.atoms() <= MAX_BIT_ATOMS
    }

    /// The variables of binding `b`, in `x`: a missing object or signal is NaN.
    #[inline]
    fn gather(&self, f: &SlotFrame, b: &Binding, x: &mut Vars) {
        let x = &mut x.0;
        x[0] = 0.0;
        for &(role, start, end) in &self.roles {
            // The role's object's slots; none for an unbound role, so that each of its
            // variables reads as missing.
            let row = (f.objects.get(b[role as usize % MAX_ROLES] as usize))
                .and_then(|o| f.slots.get(o.base as usize..))
                .unwrap_or_default();
            let slots = self.var_slots.get(start as usize..end as usize);
            for (j, &slot) in slots.unwrap_or_default().iter().enumerate() {
                let v = row.get(slot as usize).copied().unwrap_or(f64::NAN);
                x[(start as usize + j) % VARS] = v;
            }
        }
    }

    /// The value of each linear atom, in register order, to `put`.
    #[inline]
    fn linear(&self, x: &Vars, mut put: impl FnMut(usize, f64, CmpOp, u8)) {
        let at = |v: u16| x.at(v);
        for (i, l) in self.lin2.iter().enumerate() {
            let v = l.k + l.c[0] * at(l.v[0]) + l.c[1] * at(l.v[1]);
            put(i, v, l.op, l.accept);
        }
        let n = self.lin2.len();
        for (i, l) in self.lin_n.iter().enumerate() {
            put(n + i, self.sum(l, x), l.op, l.accept);
        }
    }

    /// The truth and unknown bits of the linear atoms when they fit one word: kept in
    /// registers rather than stored per atom.
    #[inline]
    fn linear_word(&self, x: &Vars) -> (u64, u64) {
        let at = |v: u16| x.at(v);
        let (mut truth, mut unknown) = (0u64, 0u64);
        // Last register first, each shifting the earlier ones up: register i ends at bit
        // i, with no shift by a variable amount.
        for l in self.lin_n.iter().rev() {
            let (t, u) = test(self.sum(l, x), l.accept);
            truth = truth << 1 | t;
            unknown = unknown << 1 | u;
        }
        // One comparison per atom: NaN is not greater, and unordered.
        for l in self.lin2.iter().rev() {
            let v = l.k + l.c[0] * at(l.v[0]) + l.c[1] * at(l.v[1]);
            truth = truth << 1 | u64::from(v > 0.0);
            unknown = unknown << 1 | u64::from(v.is_nan());
        }
        (truth, unknown)
    }

    /// [`Self::truths`] when the atoms fit one word and every root is a conjunction of
    /// literals: the bits stay in registers.
    #[inline]
    fn word_truths(
        &self,
        c: &Compiled,
        f: &SlotFrame,
        b: &Binding,
        x: &Vars,
        mut emit: impl FnMut(usize, Truth),
    ) {
        // The truth and the unknown bit of each atom register.
        let (mut t, mut u) = self.linear_word(x);
        let put = |t: &mut u64, u: &mut u64, i: usize, v: Truth| {
            *t |= u64::from(v == Truth::True) << (i % 64);
            *u |= u64::from(v == Truth::Unknown) << (i % 64);
        };
        let mut i = self.lin2.len() + self.lin_n.len();
        for &v in &self.bools {
            put(&mut t, &mut u, i, Val::of_bool(x.at(v)).truth);
            i += 1;
        }
        // Count atoms cost a pass over objects: none is needed when every root that uses
        // one is already false by another literal.
        let counts = self.count_mask;
        let needed = self.word_roots.iter().any(|&(_, pos, neg)| {
            (pos | neg) & counts != 0 && ((!t & !u & pos) | (t & neg)) & !counts == 0
        });
        if needed {
            for r in &self.counts {
                put(&mut t, &mut u, i, self.count_truth(r, c, f, b, x));
                i += 1;
            }
        }
        for &(ci, pos, neg) in &self.word_roots {
            // False if a literal is known false, else unknown if one is unknown.
            let false_ = (!t & !u & pos) | (t & neg);
            let unknown = u & (pos | neg);
            emit(ci, word_truth(false_ == 0, unknown == 0));
        }
    }

    /// A count atom's truth, its region read from the variables.
    #[inline]
    fn count_truth(
        &self,
        r: &CountReg,
        c: &Compiled,
        f: &SlotFrame,
        b: &Binding,
        x: &Vars,
    ) -> Truth {
        let Some(Atom::Count(ca)) = c.atoms.get(r.atom as usize) else {
            return Truth::Unknown;
        };
        let centre = b[ca.centre as usize % MAX_ROLES];
        let region = (x.at(r.lo), x.at(r.hi), centre, x.at(r.centre_x));
        value::count_truth(ca, f, region, b)
    }

    /// A long linear atom's value.
    #[inline]
    fn sum(&self, l: &LinN, x: &Vars) -> f64 {
        let at = |v: u16| x.at(v);
        let terms = self.terms.get(l.start as usize..l.end as usize);
        terms
            .unwrap_or(&[])
            .iter()
            .fold(l.k, |v, &(coef, var)| v + coef * at(var))
    }

    /// Evaluate the tape with robustness under a complete binding `b` and record each
    /// context's value. `unique`: `b` is the frame's only binding, so no distance to ego
    /// is needed to choose among bindings.
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn run(
        &self,
        c: &Compiled,
        f: &SlotFrame,
        b: &Binding,
        unique: bool,
        x: &mut Vars,
        regs: &mut Vec<Val>,
        out: &mut [ContextVerdict],
    ) {
        self.gather(f, b, x);
        if regs.len() < self.len() {
            regs.resize(self.len(), Val::TRUE);
        }
        let (atoms, steps) = regs.split_at_mut(self.atoms());
        self.linear(x, |i, v, op, _| atoms[i] = compare(v, op));
        let mut i = self.lin2.len() + self.lin_n.len();
        for &v in &self.bools {
            atoms[i] = Val::of_bool(x.at(v));
            i += 1;
        }
        for r in &self.counts {
            if let Atom::Count(ca) = &c.atoms[r.atom as usize] {
                atoms[i] = value::count(ca, f, b);
            }
            i += 1;
        }
        let done = atoms.len();
        for (i, step) in self.steps.iter().enumerate() {
            let (before, now) = steps.split_at_mut(i);
            let read = |r: u32| read(atoms, before, done, r);
            now[0] = match *step {
                Step::Const(true) => Val::TRUE,
                Step::Const(false) => Val::FALSE,
                Step::And(start, end) => self.children[start as usize..end as usize]
                    .iter()
                    .fold(Val::TRUE, |acc, &r| acc.and(read(r))),
                Step::Or(start, end) => self.children[start as usize..end as usize]
                    .iter()
                    .fold(Val::FALSE, |acc, &r| acc.or(read(r))),
            };
        }
        for &(ci, r) in &self.roots {
            let v = read(atoms, steps, done, r);
            out[ci].record(v, || distance(c, f, b, unique), b);
        }
    }

    /// Evaluate the tape's truth only under a complete binding `b` and record each
    /// context's verdict; robustness is ±∞ by the truth.
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn run_truth(
        &self,
        c: &Compiled,
        f: &SlotFrame,
        b: &Binding,
        unique: bool,
        x: &mut Vars,
        regs: &mut Vec<Truth>,
        out: &mut [ContextVerdict],
    ) {
        self.truths(c, f, b, x, regs, |ci, t| {
            out[ci].record(Val::of_truth(t), || distance(c, f, b, unique), b)
        });
    }

    /// The truth of each root under the complete binding `b`, to `emit` with the index
    /// the root was given.
    pub(crate) fn truths(
        &self,
        c: &Compiled,
        f: &SlotFrame,
        b: &Binding,
        x: &mut Vars,
        regs: &mut Vec<Truth>,
        mut emit: impl FnMut(usize, Truth),
    ) {
        self.gather(f, b, x);
        if !self.word_roots.is_empty() {
            return self.word_truths(c, f, b, x, emit);
        }
        let mut bits = Bits::default();
        self.linear(x, |i, v, _, accept| bits.test(i, v, accept));
        let mut i = self.lin2.len() + self.lin_n.len();
        for &v in &self.bools {
            bits.set(i, Val::of_bool(x.at(v)).truth);
            i += 1;
        }
        for r in &self.counts {
            bits.set(i, self.count_truth(r, c, f, b, x));
            i += 1;
        }
        let done = self.atoms();
        let words = done.div_ceil(64);
        let read = |regs: &[Truth], r: u32| {
            let i = (r & !NEG) as usize;
            let t = if i < done {
                bits.get(i)
            } else {
                regs.get(i - done).copied().unwrap_or(Truth::Unknown)
            };
            if r & NEG != 0 {
                t.not()
            } else {
                t
            }
        };
        if self.steps_for_truth {
            regs.clear();
            for step in &self.steps {
                let t = match *step {
                    Step::Const(v) => Truth::from_bool(v),
                    Step::And(start, end) => self.children[start as usize..end as usize]
                        .iter()
                        .fold(Truth::True, |acc, &r| acc.and(read(regs, r))),
                    Step::Or(start, end) => self.children[start as usize..end as usize]
                        .iter()
                        .fold(Truth::False, |acc, &r| acc.or(read(regs, r))),
                };
                regs.push(t);
            }
        }
        for (&(ci, r), lit) in self.roots.iter().zip(&self.literals) {
            let t = match lit {
                Some(l) => bits.conjunction(l, words),
                None => read(regs, r),
            };
            emit(ci, t);
        }
    }
}

/// A conjunction's truth from whether no literal is false and whether none is unknown.
#[inline]
fn word_truth(none_false: bool, none_unknown: bool) -> Truth {
    match u8::from(none_false) * (1 + u8::from(none_unknown)) {
        0 => Truth::False,
        1 => Truth::Unknown,
        _ => Truth::True,
    }
}

/// The distance that chooses among a frame's bindings; none is needed for the only one.
#[inline]
fn distance(c: &Compiled, f: &SlotFrame, b: &Binding, unique: bool) -> f64 {
    if unique {
        0.0
    } else {
        value::distance(c, f, b)
    }
}

/// A register reference's value: atoms below `done`, steps from it on.
#[inline]
fn read(atoms: &[Val], steps: &[Val], done: usize, r: u32) -> Val {
    let i = (r & !NEG) as usize;
    let v = if i < done { atoms[i] } else { steps[i - done] };
    if r & NEG != 0 {
        v.not()
    } else {
        v
    }
}

struct TapeBuilder {
    tape: Tape,
    /// The register of each compiled atom the group uses.
    atom_reg: Vec<Option<u32>>,
    atoms: u32,
}

impl TapeBuilder {
    fn push(&mut self, s: Step) -> u32 {
        self.tape.steps.push(s);
        self.atoms + (self.tape.steps.len() - 1) as u32
    }

    fn list(&mut self, regs: &[u32], and: bool) -> u32 {
        let start = self.tape.children.len() as u32;
        self.tape.children.extend_from_slice(regs);
        let end = self.tape.children.len() as u32;
        self.push(if and {
            Step::And(start, end)
        } else {
            Step::Or(start, end)
        })
    }

    fn program(&mut self, p: &Program) -> u32 {
        self.op(p, (p.ops.len() - 1) as u32)
    }

    fn op(&mut self, p: &Program, i: u32) -> u32 {
        match p.ops[i as usize] {
            Op::Const(v) => self.push(Step::Const(v)),
            // Every atom of the group's nodes got a register in `build`.
            Op::Atom(a) => self.atom_reg[a as usize].unwrap_or(0),
            Op::Not(x) => self.op(p, x) ^ NEG,
            Op::And(start, len) | Op::Or(start, len) => {
                let regs: Vec<u32> = p.children[start as usize..(start + len) as usize]
                    .iter()
                    .map(|&k| self.op(p, k))
                    .collect();
                self.list(&regs, matches!(p.ops[i as usize], Op::And(..)))
            }
        }
    }
}

/// A conjunct that is an atom or a negated atom, as (atom, negated).
fn literal(p: &Program) -> Option<(u32, bool)> {
    let mut i = p.ops.len().checked_sub(1)?;
    let mut negated = false;
    loop {
        match p.ops[i] {
            Op::Atom(a) => return Some((a, negated)),
            Op::Not(x) => {
                negated = !negated;
                i = x as usize;
            }
            _ => return None,
        }
    }
}

/// `v op 0` as a truth bit and an unknown bit, where `accept` is [`accepts`]`(op)`:
/// branch-free, as the sign class of `v` indexes the accepted classes.
#[inline]
fn test(v: f64, accept: u8) -> (u64, u64) {
    let nan = v.is_nan();
    // 0 negative, 1 zero, 2 positive, 3 NaN (which no comparison accepts).
    let class = u32::from(v > 0.0) * 2 + u32::from(v == 0.0) + u32::from(nan) * 3;
    (u64::from((accept >> class) & 1), u64::from(nan))
}

/// The signs of `v` for which `v op 0` holds, as bits: 1 negative, 2 zero, 4 positive.
const fn accepts(op: CmpOp) -> u8 {
    match op {
        CmpOp::Lt => 1,
        CmpOp::Le => 1 | 2,
        CmpOp::Eq => 2,
        CmpOp::Ne => 1 | 4,
        CmpOp::Ge => 2 | 4,
        CmpOp::Gt => 4,
    }
}

/// How many complete bindings a frame may have for a group to be evaluated on its tape
/// rather than by pruning enumeration.
pub const TAPE_BINDINGS: usize = 4;

//! Evaluating compiled programs on a slot frame: three-valued verdicts with robustness
//! (the signed margin by which the frame is from flipping the verdict: min over ∧, max
//! over ∨, negation over ¬), memoised atoms, and binding enumeration that tests each
//! conjunct as soon as its roles are bound.

use tscx_model::eval::Truth;

use crate::compile::CompileError;
use crate::compile::{Atom, Compiled, Op, Program, MAX_ROLES};
use crate::tape::{Tape, Tapes, TAPE_BINDINGS};
use crate::value::{compare, count, distance, get};
pub use crate::value::{Binding, ContextVerdict, Val, UNBOUND};
use tscx_model::layout::SlotFrame;

/// The evaluator of the compiled contexts: it chooses, per frame and group, a tape or the pruning enumeration of bindings, and keeps their buffers from frame to frame.
pub struct Evaluator {
    /// Per atom: the binding generation its memoised value belongs to.
    memo_gen: Vec<u32>,
    memo_val: Vec<Val>,
    /// Per level: the generation of the binding currently at that level.
    level_gen: [u32; MAX_ROLES],
    gen: u32,
    /// Contexts still alive at each level of the joint enumeration (reused buffers).
    alive: Vec<Vec<(usize, Val)>>,
    /// Evaluate every conjunct of every binding, for exact robustness.
    pub exact: bool,
    /// Evaluate groups with few bindings on their tapes (exact, and faster); off only to
    /// compare the two ways.
    pub tape: bool,
    /// The tapes' registers (reused buffers).
    regs: Vec<Val>,
    truths: Vec<Truth>,
    vars: crate::tape::Vars,
    /// The tapes this evaluator chooses among.
    tapes: Tapes,
}

impl Evaluator {
    /// An evaluator of `c`, with its tapes built; refused when a tape would read more
    /// signals than it can hold.
    pub fn new(c: &Compiled) -> Result<Evaluator, CompileError> {
        Ok(Evaluator {
            memo_gen: vec![0; c.atoms.len()],
            memo_val: vec![Val::TRUE; c.atoms.len()],
            level_gen: [u32::MAX; MAX_ROLES],
            gen: 0,
            alive: vec![Vec::new(); MAX_ROLES + 1],
            exact: false,
            tape: true,
            regs: Vec::new(),
            truths: Vec::new(),
            vars: Default::default(),
            tapes: Tapes::build(c)?,
        })
    }

    /// The tapes this evaluator runs.
    pub fn tapes(&self) -> &Tapes {
        &self.tapes
    }

    /// Call once per frame before evaluating: nothing memoised survives it.
    pub fn begin_frame(&mut self) {
        self.level_gen = [u32::MAX; MAX_ROLES];
    }

    /// A new binding at `level`: memoised atoms of that level are void.
    fn bump(&mut self, level: usize) {
        self.gen = self.gen.wrapping_add(1);
        if self.gen == u32::MAX {
            self.gen = 1;
            self.memo_gen.iter_mut().for_each(|g| *g = 0);
        }
        self.level_gen[level] = self.gen;
    }

    /// An atom's value under a binding.
    #[inline]
    pub fn atom(&mut self, c: &Compiled, i: u32, f: &SlotFrame, b: &Binding) -> Val {
        match &c.atoms[i as usize] {
            Atom::Linear { terms, k, op } => {
                let mut v = *k;
                for &(coef, role, slot) in terms {
                    v += coef * get(f, b, role, slot);
                }
                compare(v, *op)
            }
            Atom::Bool { role, slot } => Val::of_bool(get(f, b, *role, *slot)),
            Atom::Count(ca) => count(ca, f, b),
        }
    }

    /// An atom, memoised for the current binding when evaluating a group.
    #[inline]
    fn atom_in(
        &mut self,
        c: &Compiled,
        i: u32,
        f: &SlotFrame,
        b: &Binding,
        levels: Option<&[u8]>,
    ) -> Val {
        let Some(levels) = levels else {
            return self.atom(c, i, f, b);
        };
        let l = levels[i as usize] as usize;
        if l >= MAX_ROLES {
            return self.atom(c, i, f, b);
        }
        let g = self.level_gen[l];
        if self.memo_gen[i as usize] == g {
            return self.memo_val[i as usize];
        }
        let v = self.atom(c, i, f, b);
        self.memo_gen[i as usize] = g;
        self.memo_val[i as usize] = v;
        v
    }

    /// A program's value under a binding.
    pub fn program(&mut self, c: &Compiled, p: &Program, f: &SlotFrame, b: &Binding) -> Val {
        self.program_in(c, p, f, b, None)
    }

    fn program_in(
        &mut self,
        c: &Compiled,
        p: &Program,
        f: &SlotFrame,
        b: &Binding,
        lv: Option<&[u8]>,
    ) -> Val {
        let root = (p.ops.len() - 1) as u32;
        // Most conjuncts are a single atom or its negation (≥, ≤ and = are negated <, >
        // and ≠).
        let (atom, negated) = match (p.ops.as_slice(), p.ops[root as usize]) {
            (_, Op::Atom(a)) => (a, false),
            ([Op::Atom(a), Op::Not(0)], _) => (*a, true),
            _ => return self.op(c, p, root, f, b, lv),
        };
        let v = self.atom_in(c, atom, f, b, lv);
        if negated {
            v.not()
        } else {
            v
        }
    }

    fn op(
        &mut self,
        c: &Compiled,
        p: &Program,
        i: u32,
        f: &SlotFrame,
        b: &Binding,
        lv: Option<&[u8]>,
    ) -> Val {
        match p.ops[i as usize] {
            Op::Const(v) => {
                if v {
                    Val::TRUE
                } else {
                    Val::TRUE.not()
                }
            }
            Op::Atom(a) => self.atom_in(c, a, f, b, lv),
            Op::Not(x) => self.op(c, p, x, f, b, lv).not(),
            Op::And(start, len) => {
                let mut acc = Val::TRUE;
                for k in start..start + len {
                    acc = acc.and(self.op(c, p, p.children[k as usize], f, b, lv));
                    if acc.truth == Truth::False && !self.exact {
                        break;
                    }
                }
                acc
            }
            Op::Or(start, len) => {
                let mut acc = Val::TRUE.not();
                for k in start..start + len {
                    acc = acc.or(self.op(c, p, p.children[k as usize], f, b, lv));
                    if acc.truth == Truth::True && !self.exact {
                        break;
                    }
                }
                acc
            }
        }
    }

    /// A node under one fixed binding.
    pub fn node(&mut self, c: &Compiled, node: usize, f: &SlotFrame, b: &Binding) -> Val {
        self.node_in(c, node, f, b, None)
    }

    fn node_in(
        &mut self,
        c: &Compiled,
        node: usize,
        f: &SlotFrame,
        b: &Binding,
        lv: Option<&[u8]>,
    ) -> Val {
        let mut acc = Val::TRUE;
        for conj in &c.nodes[node].conjuncts {
            acc = acc.and(self.program_in(c, &conj.program, f, b, lv));
            if acc.truth == Truth::False && !self.exact {
                break;
            }
        }
        acc
    }

    /// M_S(σ): the context over every binding of its roles.
    pub fn context(&mut self, c: &Compiled, ci: usize, f: &SlotFrame) -> ContextVerdict {
        let mut res = ContextVerdict::default();
        let ctx = &c.contexts[ci];
        let Some(ego) = f.ego.filter(|&e| f.objects[e].class == c.role_class[0]) else {
            res.truth = Truth::Unknown;
            res.rob = f64::NAN;
            return res;
        };
        let mut b: Binding = [UNBOUND; MAX_ROLES];
        b[0] = ego as u32;
        let acc = self.level(c, ci, 0, Val::TRUE, f, &b);
        if acc.truth == Truth::False && !self.exact {
            res.rob = acc.rob;
            return res;
        }
        self.enumerate(c, ci, 1, acc, f, &mut b, &mut res);
        if ctx.order.len() == 1 {
            // Only ego: the single binding was recorded by `enumerate`.
        }
        res
    }

    fn level(
        &mut self,
        c: &Compiled,
        ci: usize,
        level: usize,
        mut acc: Val,
        f: &SlotFrame,
        b: &Binding,
    ) -> Val {
        let ctx = &c.contexts[ci];
        let node = &c.nodes[ctx.node];
        for &j in &ctx.by_level[level] {
            acc = acc.and(self.program(c, &node.conjuncts[j].program, f, b));
            if acc.truth == Truth::False && !self.exact {
                break;
            }
        }
        acc
    }

    #[allow(clippy::too_many_arguments)]
    fn enumerate(
        &mut self,
        c: &Compiled,
        ci: usize,
        level: usize,
        acc: Val,
        f: &SlotFrame,
        b: &mut Binding,
        res: &mut ContextVerdict,
    ) {
        let ctx = &c.contexts[ci];
        if level == ctx.order.len() {
            res.record(acc, || distance(c, f, b), b);
            return;
        }
        let role = ctx.order[level].0;
        let class = c.role_class[role];
        for k in 0..f.by_class[class.0].len() {
            let o = f.by_class[class.0][k];
            if ctx.order[..level].iter().any(|r| b[r.0] == o) {
                continue;
            }
            b[role] = o;
            let v = self.level(c, ci, level, acc, f, b);
            if v.truth == Truth::False && !self.exact {
                // Every extension of this binding is false; its margin bounds theirs.
                res.rob = res.rob.max(v.rob);
                continue;
            }
            self.enumerate(c, ci, level + 1, v, f, b, res);
        }
        b[role] = UNBOUND;
    }

    /// Every context monitor on one frame, in `out` (one verdict per context): contexts
    /// that bind the same roles share one enumeration of bindings and their atoms.
    pub fn contexts(&mut self, c: &Compiled, f: &SlotFrame, out: &mut [ContextVerdict]) {
        // The tapes are moved out for the frame (no allocation), so that running one can
        // borrow the evaluator's buffers.
        let tapes = std::mem::take(&mut self.tapes);
        self.contexts_on(c, &tapes, f, out);
        self.tapes = tapes;
    }

    fn contexts_on(
        &mut self,
        c: &Compiled,
        tapes: &Tapes,
        f: &SlotFrame,
        out: &mut [ContextVerdict],
    ) {
        let ego = f.ego.filter(|&e| f.objects[e].class == c.role_class[0]);
        for (gi, g) in c.groups.iter().enumerate() {
            let tape = &tapes.groups[gi];
            let mut b: Binding = [UNBOUND; MAX_ROLES];
            if let Some(ego) = ego {
                b[0] = ego as u32;
            }
            if ego.is_some() && self.tape && Self::only_binding(g, f, &mut b) {
                // Unless that repeats an object, the frame's only binding.
                let repeated = g.shared_class
                    && (g.others.iter().enumerate())
                        .any(|(i, r)| g.others[..i].iter().any(|p| b[p.0] == b[r.0]));
                if !repeated && !self.exact && tape.bits() {
                    // Each of the group's verdicts is this binding's: written, not merged.
                    let (vars, truths) = (&mut self.vars, &mut self.truths);
                    tape.truths(c, f, &b, vars, truths, |ci, t| out[ci].only(t, &b));
                    continue;
                }
                Self::reset(g, out);
                if !repeated {
                    self.run_tape(c, tape, f, &b, true, out);
                }
                continue;
            }
            Self::reset(g, out);
            let road_missing = (g.road_classes.iter()).any(|&c| f.by_class[c].is_empty());
            if ego.is_none() || road_missing {
                for &ci in &g.contexts {
                    out[ci].truth = Truth::Unknown;
                    out[ci].rob = f64::NAN;
                }
                continue;
            }
            for r in &g.others {
                b[r.0] = UNBOUND;
            }
            let tuples = Self::candidate_tuples(c, g, f);
            if self.tape && (1..=TAPE_BINDINGS).contains(&tuples) {
                self.on_tape(c, tape, g, 1, f, &mut b, out);
                continue;
            }
            self.bump(0);
            let mut first = std::mem::take(&mut self.alive[0]);
            first.clear();
            first.extend(g.contexts.iter().map(|&ci| (ci, Val::TRUE)));
            self.alive[0] = first;
            self.joint(c, g, 0, f, &mut b, out);
        }
    }

    /// The group's verdicts before any binding is recorded: false, no margin.
    fn reset(g: &crate::compile::Group, out: &mut [ContextVerdict]) {
        for &ci in &g.contexts {
            out[ci] = ContextVerdict::default();
        }
    }

    /// Bind each role after ego to its candidate, if every one has exactly one (ego is
    /// no candidate); false otherwise.
    #[inline]
    fn only_binding(g: &crate::compile::Group, f: &SlotFrame, b: &mut Binding) -> bool {
        let ego = b[0];
        for &(role, class) in &g.others {
            let o = match f.by_class.get(class).map(Vec::as_slice) {
                Some(&[o]) if o != ego => o,
                Some(&[a, o]) | Some(&[o, a]) if a == ego => o,
                _ => return false,
            };
            b[role % MAX_ROLES] = o;
        }
        true
    }

    /// How many tuples of candidates the frame has for the group's roles other than ego:
    /// ego is no candidate, other repetitions are counted. At most the number of
    /// bindings; 1 means exactly one binding or none.
    fn candidate_tuples(c: &Compiled, g: &crate::compile::Group, f: &SlotFrame) -> usize {
        g.order[1..].iter().fold(1usize, |n, r| {
            let class = c.role_class[r.0];
            let k = f.by_class[class.0].len() - usize::from(class == c.role_class[0]);
            n.saturating_mul(k)
        })
    }

    /// The truth of every node on a tape of nodes under one complete binding, to `emit`.
    pub fn node_truths(
        &mut self,
        c: &Compiled,
        explanation: usize,
        f: &SlotFrame,
        b: &Binding,
        emit: impl FnMut(usize, Truth),
    ) {
        let tape = &self.tapes.manoeuvres[explanation];
        tape.truths(c, f, b, &mut self.vars, &mut self.truths, emit);
    }

    /// One complete binding on a group's tape; `unique`: the frame's only binding.
    fn run_tape(
        &mut self,
        c: &Compiled,
        tape: &Tape,
        f: &SlotFrame,
        b: &Binding,
        unique: bool,
        out: &mut [ContextVerdict],
    ) {
        if self.exact || !tape.bits() {
            tape.run(c, f, b, unique, &mut self.vars, &mut self.regs, out);
        } else {
            tape.run_truth(c, f, b, unique, &mut self.vars, &mut self.truths, out);
        }
    }

    /// Every binding of the roles from `level` on, in the joint enumeration's order, each
    /// evaluated on the group's tape.
    #[allow(clippy::too_many_arguments)]
    fn on_tape(
        &mut self,
        c: &Compiled,
        tape: &Tape,
        g: &crate::compile::Group,
        level: usize,
        f: &SlotFrame,
        b: &mut Binding,
        out: &mut [ContextVerdict],
    ) {
        if level == g.order.len() {
            self.run_tape(c, tape, f, b, false, out);
            return;
        }
        let role = g.order[level].0;
        for &o in &f.by_class[c.role_class[role].0] {
            if g.order[..level].iter().any(|r| b[r.0] == o) {
                continue;
            }
            b[role] = o;
            self.on_tape(c, tape, g, level + 1, f, b, out);
        }
        b[role] = UNBOUND;
    }

    /// Test the conjuncts of `level` for the contexts alive in `alive[level]`; recurse
    /// into the next role's candidates with the survivors.
    fn joint(
        &mut self,
        c: &Compiled,
        g: &crate::compile::Group,
        level: usize,
        f: &SlotFrame,
        b: &mut Binding,
        out: &mut [ContextVerdict],
    ) {
        let input = std::mem::take(&mut self.alive[level]);
        let mut next = std::mem::take(&mut self.alive[level + 1]);
        next.clear();
        for &(ci, acc) in &input {
            let ctx = &c.contexts[ci];
            let node = &c.nodes[ctx.node];
            let mut v = acc;
            for &j in &ctx.by_level[level] {
                v = v.and(self.program_in(
                    c,
                    &node.conjuncts[j].program,
                    f,
                    b,
                    Some(&g.atom_level),
                ));
                if v.truth == Truth::False && !self.exact {
                    break;
                }
            }
            if v.truth == Truth::False && !self.exact {
                out[ci].rob = out[ci].rob.max(v.rob);
                continue;
            }
            next.push((ci, v));
        }
        self.alive[level] = input;
        if level + 1 == g.order.len() {
            for &(ci, v) in &next {
                out[ci].record(v, || distance(c, f, b), b);
            }
            self.alive[level + 1] = next;
            return;
        }
        let empty = next.is_empty();
        self.alive[level + 1] = next;
        if empty {
            return;
        }
        let role = g.order[level + 1].0;
        let class = c.role_class[role];
        for k in 0..f.by_class[class.0].len() {
            let o = f.by_class[class.0][k];
            if g.order[..=level].iter().any(|r| b[r.0] == o) {
                continue;
            }
            b[role] = o;
            self.bump(level + 1);
            self.joint(c, g, level + 1, f, b, out);
        }
        b[role] = UNBOUND;
    }
}

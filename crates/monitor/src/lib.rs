//! Runtime monitoring of TSC explanation contexts.
//!
//! [`Monitor`] compiles a [`tscx_model::Model`] into context monitors M_Si over a slot
//! layout, evaluates them frame by frame (V(σ, E): the explanations whose context holds),
//! turns verdict changes into `enter` / `leave` / `uncovered` / `covered` events, and
//! tracks online which manoeuvre of F_E ∪ F_V the vehicle then performed: the
//! explanation's outcome, with its lead time. Semantics: docs/semantics.md; events: docs/events.md.
#![forbid(unsafe_code)]

pub mod compile;
pub mod eval;
pub mod event;
pub mod predict;
pub mod stats;
pub mod tape;
pub mod track;
pub mod uncertain;
pub mod value;

use std::time::Instant;

use tscx_model::eval::Truth;
use tscx_model::{Model, NodeId, SourceFile};

pub use compile::{compile, CompileError, Compiled};
use eval::{Binding, ContextVerdict, Evaluator, UNBOUND};
pub use event::{Event, Kind, OutcomeKind, Presentation, Recurrence};
pub use stats::Stats;
use track::Tracker;
pub use tscx_model::layout::{Layout, SlotFrame};

/// How the monitor turns verdicts into events.
#[derive(Clone, Debug)]
pub struct Options {
    /// Seconds after an explanation is left within which its outcome may still complete.
    pub horizon: f64,
    /// A context must hold this long before `enter` fires.
    pub debounce: f64,
    /// `leave` fires only when robustness falls below −hysteresis.
    pub hysteresis: f64,
    /// Evaluate every conjunct of every binding, for exact robustness in every verdict.
    pub exact: bool,
    /// Time each frame's evaluation for the statistics.
    pub timing: bool,
    /// The nodes each explanation's context implies, as (explanation, node) pairs,
    /// decided at design time: a manoeuvre's onset is the first frame of its first node
    /// not among them. Empty: no node is implied, and the onset is the match's start.
    pub implied: Vec<(usize, NodeId)>,
    /// The longest step forward in time a frame may take (seconds). A frame further
    /// ahead is a `bad_frame` and the clock stays, so that one wild time stamp does not
    /// make every later frame "backwards"; unless the frame after it confirms the jump
    /// (it follows the refused frame within this gap, not the clock): then the data
    /// really paused, and monitoring resumes from there. Infinite: any gap is taken.
    pub max_gap: f64,
    /// Track manoeuvres for outcomes. Off for a monitor that only decides contexts (the
    /// second reading under an error model): no outcome events, and no manoeuvre tapes.
    pub track: bool,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            horizon: 10.0,
            debounce: 0.0,
            hysteresis: 0.0,
            exact: false,
            timing: false,
            implied: Vec::new(),
            max_gap: 5.0,
            track: true,
        }
    }
}

#[derive(Clone, Debug, Default)]
struct ExplState {
    active: bool,
    pending_since: Option<f64>,
    unknown: bool,
    binding: Vec<(String, String)>,
    /// The object ids of the satisfying binding shown while entered, by role.
    shown_ids: Vec<Option<String>>,
}

/// Whether some context holds in a frame (docs/semantics.md: ⊥ is that none holds).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Coverage {
    /// Some context's verdict is true.
    Covered,
    /// Every context's verdict is false: ⊥.
    Uncovered,
    /// None is true and some are unknown: nobody knows whether one holds.
    Unknown,
}

#[derive(Clone, Debug)]
struct Instance {
    explanation: usize,
    entry_frame: u64,
    entry_t: f64,
    left_t: Option<f64>,
    /// Object id bound to each role (ego included), from the entry.
    binding_ids: Vec<Option<String>>,
    /// Where each bound object was in the last frame: checked first.
    last_index: Vec<u32>,
    binding: Vec<(String, String)>,
    trackers: Vec<Tracker>,
}

/// The runtime monitor of a model: frames in, events out.
pub struct Monitor {
    /// The model compiled into slot programs.
    pub compiled: Compiled,
    eval: Evaluator,
    /// The options it runs with.
    pub options: Options,
    explanation_names: Vec<String>,
    context_names: Vec<String>,
    manoeuvre_names: Vec<String>,
    role_names: Vec<String>,
    states: Vec<ExplState>,
    instances: Vec<Instance>,
    verdicts: Vec<ContextVerdict>,
    /// Node truths of this frame, one table per distinct instance binding: instances that
    /// bind the same objects (the usual case) evaluate each node once.
    truth_cache: Vec<(Binding, Vec<Option<bool>>)>,
    cached: usize,
    frame_no: u64,
    last_t: Option<f64>,
    /// The time of the last frame refused for jumping ahead (`Options::max_gap`).
    jumped: Option<f64>,
    coverage: Option<Coverage>,
    /// Under an error model, the possible reading's verdicts of this frame, which the
    /// certain reading's coverage takes beside its own (`UncertainMonitor`); empty
    /// otherwise.
    possible_cover: Vec<Truth>,
    /// Where each invariant is written, `file:line:col`, once a source is named.
    invariant_places: Vec<Option<String>>,
    /// Per explanation, per compiled node: whether the context implies it.
    implied: Vec<Vec<bool>>,
    /// The (invariant, object) pairs a frame breaks (a reused buffer).
    broken: Vec<(u32, u32)>,
    /// Frames, events and timings so far.
    pub stats: Stats,
}

impl Monitor {
    /// A monitor of `model`; refused when the model cannot be compiled (too many roles or signals).
    pub fn new(model: &Model, options: Options) -> Result<Monitor, CompileError> {
        let compiled = compile(model)?;
        let mut eval = Evaluator::new(&compiled)?;
        eval.exact = options.exact || options.hysteresis > 0.0;
        let n = compiled.contexts.len();
        let implied = (0..n)
            .map(|e| {
                (compiled.node_origin.iter())
                    .map(|id| options.implied.contains(&(e, *id)))
                    .collect()
            })
            .collect();
        Ok(Monitor {
            implied,
            broken: Vec::new(),
            invariant_places: vec![None; compiled.invariants.len()],
            eval,
            options,
            explanation_names: model.explanations.iter().map(|e| e.name.clone()).collect(),
            context_names: model
                .explanations
                .iter()
                .map(|e| model.situations[e.context.0].name.clone())
                .collect(),
            manoeuvre_names: model.manoeuvres.iter().map(|m| m.name.clone()).collect(),
            role_names: model.roles.iter().map(|r| r.name.clone()).collect(),
            states: vec![ExplState::default(); n],
            instances: Vec::new(),
            verdicts: vec![ContextVerdict::default(); n],
            truth_cache: Vec::new(),
            cached: 0,
            frame_no: 0,
            last_t: None,
            jumped: None,
            coverage: None,
            possible_cover: Vec::new(),
            stats: Stats::default(),
            compiled,
        })
    }

    /// Name the spec's file, so that `invalid_frame` events say where an invariant is.
    pub fn name_places(&mut self, file: &SourceFile) {
        for (i, inv) in self.compiled.invariants.iter().enumerate() {
            let lc = file.line_col(inv.span.start);
            self.invariant_places[i] = Some(format!("{}:{}:{}", file.name(), lc.line, lc.col));
        }
    }

    /// Whether a context held in the last frame.
    pub fn coverage(&self) -> Option<Coverage> {
        self.coverage
    }

    /// The slot layout frames must come in.
    pub fn layout(&self) -> &Layout {
        &self.compiled.layout
    }

    /// The verdicts of the last frame, one per explanation.
    pub fn verdicts(&self) -> &[ContextVerdict] {
        &self.verdicts
    }

    /// The explanations' names, by index.
    pub fn explanation_names(&self) -> &[String] {
        &self.explanation_names
    }

    /// Explanations active after the last frame.
    pub fn active(&self) -> impl Iterator<Item = usize> + '_ {
        self.states
            .iter()
            .enumerate()
            .filter(|(_, s)| s.active)
            .map(|(i, _)| i)
    }

    fn event(&mut self, kind: Kind, t: Option<f64>, expl: Option<usize>) -> Event {
        self.stats.count(kind);
        let mut e = Event::new(kind, t, self.frame_no);
        if let Some(i) = expl {
            e.explanation = Some(self.explanation_names[i].clone());
            e.context = Some(self.context_names[i].clone());
        }
        e
    }

    /// Report a frame that could not be read; monitoring goes on with the next one.
    pub fn bad_frame(
        &mut self,
        t: Option<f64>,
        field: impl Into<String>,
        message: impl Into<String>,
        out: &mut Vec<Event>,
    ) {
        self.frame_no += 1;
        self.stats.bad_frames += 1;
        let mut e = self.event(Kind::BadFrame, t, None);
        let field = field.into();
        e.field = (!field.is_empty()).then_some(field);
        e.message = Some(message.into());
        out.push(e);
    }

    /// Evaluate one frame and append its events to `out`.
    pub fn step(&mut self, f: &SlotFrame, out: &mut Vec<Event>) {
        if !f.t.is_finite() {
            return self.bad_frame(None, "t", "the time stamp is not a finite number", out);
        }
        if let Some(last) = self.last_t {
            if f.t < last {
                return self.bad_frame(
                    Some(f.t),
                    "t",
                    format!("time went backwards: {} after {}", f.t, last),
                    out,
                );
            }
            if f.t == last {
                return self.bad_frame(Some(f.t), "t", format!("repeated time stamp {}", f.t), out);
            }
            let gap = self.options.max_gap;
            if f.t - last > gap {
                // A jump the previous refused frame announced is a pause in the data.
                let confirmed = self.jumped.is_some_and(|j| f.t > j && f.t - j <= gap);
                if !confirmed {
                    self.jumped = Some(f.t);
                    return self.bad_frame(
                        Some(f.t),
                        "t",
                        format!(
                            "time jumped {} s ahead, more than --max-gap {gap} s: {} after {last}",
                            f.t - last,
                            f.t
                        ),
                        out,
                    );
                }
            }
        }
        self.jumped = None;
        self.frame_no += 1;
        self.stats.frames += 1;
        let start = self.options.timing.then(Instant::now);

        self.eval.begin_frame();
        let valid = self.check_invariants(f, out);
        self.eval.contexts(&self.compiled, f, &mut self.verdicts);
        if !valid {
            // A frame that breaks an invariant is no situation: nothing is known of it.
            for v in &mut self.verdicts {
                v.truth = Truth::Unknown;
                v.rob = f64::NAN;
            }
        }
        if let Some(s) = start {
            self.stats.record_time(s.elapsed().as_nanos() as u64);
        }

        if let (Some(last), Some(Coverage::Uncovered)) = (self.last_t, self.coverage) {
            self.stats.uncovered_time += f.t - last;
        }
        self.stats.first_t.get_or_insert(f.t);
        self.stats.last_t = Some(f.t);
        self.last_t = Some(f.t);
        self.transitions(f, valid, out);
        self.track(f, valid, out);
        self.cover(f, out);
    }

    /// `covered`, `uncovered` (⊥) and `uncovered_unknown` from this frame's verdicts:
    /// what holds, whatever debounce and hysteresis show.
    fn cover(&mut self, f: &SlotFrame, out: &mut Vec<Event>) {
        let (mut any_true, mut any_unknown) = (false, false);
        for (i, v) in self.verdicts.iter().enumerate() {
            let truth = self.covering(i, v.truth);
            any_true |= truth == Truth::True;
            any_unknown |= truth == Truth::Unknown;
        }
        let now = if any_true {
            Coverage::Covered
        } else if any_unknown {
            Coverage::Unknown
        } else {
            Coverage::Uncovered
        };
        if self.coverage == Some(now) {
            return;
        }
        // The first frame announces only a start that is not covered.
        if self.coverage.is_some() || now != Coverage::Covered {
            let kind = match now {
                Coverage::Covered => Kind::Covered,
                Coverage::Uncovered => Kind::Uncovered,
                Coverage::Unknown => Kind::UncoveredUnknown,
            };
            let mut e = self.event(kind, Some(f.t), None);
            if now == Coverage::Unknown {
                e.missing = (self.verdicts.iter().enumerate())
                    .filter(|(i, v)| self.covering(*i, v.truth) == Truth::Unknown)
                    .map(|(i, _)| self.explanation_names[i].clone())
                    .collect();
            }
            out.push(e);
        }
        self.coverage = Some(now);
    }

    /// An explanation's verdict for coverage: its own, or under an error model, with the
    /// possible reading's beside it, "possibly true" counting as unknown, not false: ⊥
    /// is only where no context even possibly holds.
    fn covering(&self, i: usize, truth: Truth) -> Truth {
        match self.possible_cover.get(i) {
            Some(&p) if truth != Truth::True && p != Truth::False => Truth::Unknown,
            _ => truth,
        }
    }

    /// Check every class invariant on every object of its class; report each broken one.
    /// True when the frame breaks none.
    fn check_invariants(&mut self, f: &SlotFrame, out: &mut Vec<Event>) -> bool {
        let c = &self.compiled;
        let mut broken = std::mem::take(&mut self.broken);
        broken.clear();
        for chk in &c.invariant_checks {
            for &o in &f.by_class[chk.class as usize] {
                let base = f.objects[o as usize].base as usize;
                let s = |slot: u16| f.slots[base + slot as usize];
                let [a, b, d] = chk.terms;
                let v = chk.k + a.0 * s(a.1) + b.0 * s(b.1) + d.0 * s(d.1);
                // NaN (a missing signal) breaks nothing: unknown is not false.
                if !v.is_nan() && value::compare(v, chk.op).truth == Truth::from_bool(chk.negated) {
                    broken.push((chk.invariant, o));
                }
            }
        }
        let mut b: Binding = [UNBOUND; compile::MAX_ROLES];
        for (i, inv) in c.invariants.iter().enumerate() {
            for p in &inv.programs {
                for &o in &f.by_class[inv.class.0] {
                    b[0] = o;
                    if self.eval.program(c, p, f, &b).truth == Truth::False {
                        broken.push((i as u32, o));
                    }
                }
            }
        }
        broken.sort_unstable();
        broken.dedup();
        for &(i, o) in &broken {
            self.stats.count(Kind::InvalidFrame);
            let mut e = Event::new(Kind::InvalidFrame, Some(f.t), self.frame_no);
            e.object = Some(f.id(o as usize).to_string());
            e.invariant = Some(c.invariants[i as usize].text.clone());
            e.at = self.invariant_places[i as usize].clone();
            out.push(e);
        }
        let valid = broken.is_empty();
        self.broken = broken;
        valid
    }

    fn binding_of(
        &self,
        f: &SlotFrame,
        b: &Binding,
    ) -> (Vec<(String, String)>, Vec<Option<String>>) {
        let mut pairs = Vec::new();
        let mut ids = vec![None; self.role_names.len()];
        for (r, name) in self.role_names.iter().enumerate() {
            if b[r] != UNBOUND {
                let id = f.id(b[r] as usize).to_string();
                if r != 0 {
                    pairs.push((name.clone(), id.clone()));
                }
                ids[r] = Some(id);
            }
        }
        (pairs, ids)
    }

    fn transitions(&mut self, f: &SlotFrame, valid: bool, out: &mut Vec<Event>) {
        let t = f.t;
        for i in 0..self.states.len() {
            let v = &self.verdicts[i];
            let (truth, rob, others) = (v.truth, v.rob, v.satisfying.saturating_sub(1));
            match truth {
                Truth::True => {
                    self.states[i].unknown = false;
                    if self.states[i].active {
                        self.rebind(i, f, out);
                        continue;
                    }
                    let since = *self.states[i].pending_since.get_or_insert(t);
                    if t - since + 1e-9 < self.options.debounce {
                        continue;
                    }
                    let best = self.verdicts[i].best;
                    let (pairs, ids) = self.binding_of(f, &best);
                    let mut e = self.event(Kind::Enter, Some(t), Some(i));
                    e.binding = pairs.clone();
                    e.others = others;
                    out.push(e);
                    let st = &mut self.states[i];
                    st.active = true;
                    st.pending_since = None;
                    st.binding = pairs.clone();
                    st.shown_ids = ids.clone();
                    if !self.options.track {
                        continue;
                    }
                    let min = |n: usize| self.compiled.nodes[n].min_duration;
                    let implied = |n: usize| self.implied[i][n];
                    let trackers = self.compiled.manoeuvres[i]
                        .iter()
                        .map(|(_, _, chart)| Tracker::new(chart, &min, &implied))
                        .collect();
                    self.instances.push(Instance {
                        explanation: i,
                        entry_frame: self.frame_no,
                        entry_t: t,
                        left_t: None,
                        last_index: vec![UNBOUND; ids.len()],
                        binding_ids: ids,
                        binding: pairs,
                        trackers,
                    });
                }
                Truth::False => {
                    self.states[i].unknown = false;
                    self.states[i].pending_since = None;
                    let h = self.options.hysteresis;
                    if self.states[i].active && (h <= 0.0 || rob.is_nan() || rob < -h) {
                        let mut e = self.event(Kind::Leave, Some(t), Some(i));
                        e.binding = std::mem::take(&mut self.states[i].binding);
                        out.push(e);
                        self.states[i].active = false;
                        for inst in &mut self.instances {
                            if inst.explanation == i && inst.left_t.is_none() {
                                inst.left_t = Some(t);
                            }
                        }
                    }
                }
                Truth::Unknown => {
                    self.states[i].pending_since = None;
                    if !self.states[i].unknown {
                        self.states[i].unknown = true;
                        let mut e = self.event(Kind::Unknown, Some(t), Some(i));
                        if valid {
                            e.missing = self.missing(i, f);
                        } else {
                            e.message = Some("the frame breaks a class invariant".into());
                        }
                        out.push(e);
                    }
                }
            }
        }
    }

    /// An entered context that holds now for another binding than the one shown:
    /// `rebind`, so that nothing names an object that no longer fits the context.
    fn rebind(&mut self, i: usize, f: &SlotFrame, out: &mut Vec<Event>) {
        let best = self.verdicts[i].best;
        let st = &self.states[i];
        // Compared by id: no strings are built in the usual frame. Role 0 is the frame's
        // ego whichever binding holds.
        let same = (st.shown_ids.iter().enumerate().skip(1)).all(|(r, id)| match id {
            None => best[r] == UNBOUND,
            Some(id) => best[r] != UNBOUND && f.id(best[r] as usize) == id,
        });
        if same {
            return;
        }
        // The binding shown may still hold beside a nearer one: then it stays.
        let mut old: Binding = [UNBOUND; compile::MAX_ROLES];
        let mut found = true;
        for (r, id) in st.shown_ids.iter().enumerate() {
            if let Some(id) = id {
                match f.find(id) {
                    Some(o) => old[r] = o as u32,
                    None => found = false,
                }
            }
        }
        let node = self.compiled.contexts[i].node;
        if found && self.eval.node(&self.compiled, node, f, &old).truth == Truth::True {
            return;
        }
        let (pairs, ids) = self.binding_of(f, &best);
        let mut e = self.event(Kind::Rebind, Some(f.t), Some(i));
        e.binding = pairs.clone();
        e.others = self.verdicts[i].satisfying.saturating_sub(1);
        let st = &mut self.states[i];
        e.old_binding = std::mem::replace(&mut st.binding, pairs);
        st.shown_ids = ids;
        out.push(e);
    }

    /// The signals a context needs that this frame lacks, as `object.attribute`.
    fn missing(&self, ci: usize, f: &SlotFrame) -> Vec<String> {
        let c = &self.compiled;
        let node = &c.nodes[c.contexts[ci].node];
        let mut out: Vec<String> = Vec::new();
        let Some(ego) = f.ego.filter(|&e| f.objects[e].class == c.role_class[0]) else {
            return vec!["ego (no object of the frame is the ego vehicle)".to_string()];
        };
        let mut note = |obj: usize, slot: u16| {
            if f.slot(obj, slot as usize).is_nan() {
                let cl = &c.layout.classes[f.objects[obj].class.0];
                let name = format!("{}.{}", f.id(obj), cl.slot_name(slot as usize));
                if !out.contains(&name) {
                    out.push(name);
                }
            }
        };
        let candidates = |role: u16| -> Vec<usize> {
            if role == 0 {
                vec![ego]
            } else {
                f.by_class[c.role_class[role as usize].0]
                    .iter()
                    .map(|&o| o as usize)
                    .collect()
            }
        };
        for conj in &node.conjuncts {
            for op in &conj.program.ops {
                let compile::Op::Atom(a) = op else { continue };
                match &c.atoms[*a as usize] {
                    compile::Atom::Linear { terms, .. } => {
                        for &(_, role, slot) in terms {
                            for o in candidates(role) {
                                note(o, slot);
                            }
                        }
                    }
                    compile::Atom::Bool { role, slot } => {
                        for o in candidates(*role) {
                            note(o, *slot);
                        }
                    }
                    compile::Atom::Count(ca) => {
                        for o in candidates(ca.road) {
                            note(o, ca.lo);
                            note(o, ca.hi);
                        }
                        for &o in &f.by_class[ca.class.0] {
                            note(o as usize, ca.y);
                        }
                    }
                }
            }
        }
        // A role with no object of its class in the frame (the road object left out by
        // a mapping): named with its class, as a missing ego is.
        if out.is_empty() {
            for r in 1..c.role_class.len() {
                let class = c.role_class[r];
                if node.roles & (1 << r) != 0 && f.by_class[class.0].is_empty() {
                    out.push(format!(
                        "{} (no object of class {} in the frame)",
                        self.role_names[r], c.layout.classes[class.0].name
                    ));
                }
            }
        }
        out.truncate(16);
        out
    }

    fn track(&mut self, f: &SlotFrame, valid: bool, out: &mut Vec<Event>) {
        self.cached = 0;
        let mut k = 0;
        while k < self.instances.len() {
            let done = self.track_one(k, f, valid, out);
            if done {
                self.instances.swap_remove(k);
            } else {
                k += 1;
            }
        }
    }

    /// Advance one instance's trackers; true when its outcome has been reported.
    fn track_one(&mut self, k: usize, f: &SlotFrame, valid: bool, out: &mut Vec<Event>) -> bool {
        // Past the horizon nothing counts, not even a manoeuvre completed in this frame.
        if let Some(left) = self.instances[k].left_t {
            if f.t - left > self.options.horizon {
                let ei = self.instances[k].explanation;
                let mut e = self.event(Kind::Outcome, Some(f.t), Some(ei));
                e.binding = self.instances[k].binding.clone();
                e.outcome = Some(OutcomeKind::None);
                e.message = Some(format!(
                    "no manoeuvre within {} s after the context was left",
                    self.options.horizon
                ));
                out.push(e);
                return true;
            }
        }
        let mut b: Binding = [UNBOUND; compile::MAX_ROLES];
        let inst = &mut self.instances[k];
        for (r, id) in inst.binding_ids.iter().enumerate() {
            if let Some(id) = id {
                let last = inst.last_index[r] as usize;
                // Objects seldom change places between frames.
                let o = if last < f.objects.len() && f.id(last) == id {
                    Some(last)
                } else {
                    f.find(id)
                };
                b[r] = o.map_or(UNBOUND, |o| o as u32);
                inst.last_index[r] = b[r];
            }
        }
        let ei = inst.explanation;
        let slot = match self.truth_cache[..self.cached]
            .iter()
            .position(|(cb, _)| *cb == b)
        {
            Some(i) => i,
            None => {
                let n = self.compiled.nodes.len();
                if self.cached == self.truth_cache.len() {
                    self.truth_cache.push((b, vec![None; n]));
                } else {
                    let entry = &mut self.truth_cache[self.cached];
                    entry.0 = b;
                    entry.1.iter_mut().for_each(|t| *t = None);
                }
                self.cached += 1;
                self.cached - 1
            }
        };
        let cache = &mut self.truth_cache[slot].1;
        if self.instances[k]
            .trackers
            .iter()
            .any(|tr| tr.nodes.iter().any(|&n| cache[n].is_none()))
        {
            // Every node of the explanation's manoeuvres at once. A node holds only when
            // it is known to hold: unknown is not performed.
            self.eval.node_truths(&self.compiled, ei, f, &b, |n, t| {
                cache[n] = Some(t == Truth::True)
            });
        }
        let truths = &self.truth_cache[slot].1;
        // In a frame that breaks an invariant no node is known to hold.
        let holds = |n: usize| valid && truths[n] == Some(true);
        let nodes = &self.compiled.nodes;
        let min = |n: usize| nodes[n].min_duration;
        let (entry_frame, entry_t) = (self.instances[k].entry_frame, self.instances[k].entry_t);
        let mut completed: Option<(usize, track::Start)> = None;
        for (j, tr) in self.instances[k].trackers.iter_mut().enumerate() {
            if let Some(start) = tr.step(self.frame_no, f.t, &holds, entry_frame, &min) {
                if completed.is_none_or(|(_, s)| start.frame < s.frame) {
                    completed = Some((j, start));
                }
            }
        }
        if let Some((j, start)) = completed {
            let (m, expectable, _) = &self.compiled.manoeuvres[ei][j];
            let (m, expectable) = (*m, *expectable);
            let mut e = self.event(Kind::Outcome, Some(f.t), Some(ei));
            e.binding = self.instances[k].binding.clone();
            e.manoeuvre = Some(self.manoeuvre_names[m].clone());
            e.outcome = Some(if expectable {
                OutcomeKind::Expectable
            } else {
                OutcomeKind::Unexpectable
            });
            e.match_start = Some(start.t);
            e.onset = start.onset;
            e.lead_time = start.onset.map(|o| o - entry_t);
            out.push(e);
            return true;
        }
        false
    }

    /// End of the stream: explanations still waiting for an outcome get `none`.
    pub fn finish(&mut self, out: &mut Vec<Event>) {
        let t = self.last_t;
        for inst in std::mem::take(&mut self.instances) {
            let mut e = self.event(Kind::Outcome, t, Some(inst.explanation));
            e.binding = inst.binding;
            e.outcome = Some(OutcomeKind::None);
            e.message = Some("the stream ended before a manoeuvre completed".into());
            out.push(e);
        }
    }

    /// One line for `--every-frame`: every verdict with its robustness.
    pub fn frame_report(&self, t: f64) -> serde_json::Value {
        let mut verdicts = serde_json::Map::new();
        for (i, v) in self.verdicts.iter().enumerate() {
            let truth = match v.truth {
                Truth::True => "true",
                Truth::False => "false",
                Truth::Unknown => "unknown",
            };
            let rob = event::robustness_json(v.rob);
            verdicts.insert(
                self.explanation_names[i].clone(),
                serde_json::json!({"context": self.context_names[i], "verdict": truth, "robustness": rob, "active": self.states[i].active}),
            );
        }
        serde_json::json!({"event": "frame", "t": event::round(t), "frame": self.frame_no, "verdicts": verdicts})
    }
}

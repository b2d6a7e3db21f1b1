//! Online recognition of manoeuvres: has the vehicle, since an explanation was entered,
//! performed a segment of frames that matches the manoeuvre's chart?
//!
//! A sequence `N1 ; … ; Nn` matches frames b..e when they split into consecutive
//! non-empty blocks, block i satisfying Ni for at least its minimum duration. For each
//! stage i the tracker keeps the earliest start b of a match of `N1 ; … ; Ni` ending at the
//! current frame. That needs only the previous frame's values, plus, for a node with a
//! minimum duration, the candidates whose block is not yet long enough: memory is bounded
//! by the longest minimum duration, never by the length of the stream. Choices (`alt`)
//! distribute over sequences and run side by side. Charts with `par` or `not` use a
//! bounded window of [`WINDOW`] frames, matched exactly as the reference does.

use std::collections::{HashMap, VecDeque};

use crate::compile::CChart;

/// Frames of history kept for charts with `par` or `not`.
pub const WINDOW: usize = 256;

/// The first frame of a match: its frame number and time stamp, and the match's onset:
/// the time of the first frame of its first node that the context does not imply
/// (`None` when the context implies every node of the match).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Start {
    /// The frame the match starts at.
    pub frame: u64,
    /// Its time.
    pub t: f64,
    /// The time of the first frame of the first node the context does not imply, if the match has reached it.
    pub onset: Option<f64>,
}

impl Start {
    /// Whether this start makes a better match than `other`: it starts earlier, or as
    /// early with an earlier onset (an onset beats none: the vehicle did something the
    /// context does not already say).
    pub fn before(&self, other: &Start) -> bool {
        if self.frame != other.frame {
            return self.frame < other.frame;
        }
        match (self.onset, other.onset) {
            (Some(a), Some(b)) => a < b,
            (Some(_), None) => true,
            _ => false,
        }
    }
}

#[derive(Clone, Debug, Default)]
struct Stage {
    in_run: bool,
    acc: Option<Start>,
    /// Candidate starts whose block began at `.0` and is still shorter than the minimum.
    pending: VecDeque<(f64, Start)>,
}

#[derive(Clone, Debug)]
struct SeqTracker {
    nodes: Vec<usize>,
    min: Vec<f64>,
    /// Whether the explanation's context implies each node.
    implied: Vec<bool>,
    stages: Vec<Stage>,
    prev: Vec<Option<Start>>,
    cur: Vec<Option<Start>>,
}

impl SeqTracker {
    // Stage i reads stage i − 1 of the previous frame: indices, not iterators.
    #[allow(clippy::needless_range_loop)]
    fn step(
        &mut self,
        frame: u64,
        t: f64,
        holds: &dyn Fn(usize) -> bool,
        entry: u64,
    ) -> Option<Start> {
        let mut best = std::mem::take(&mut self.cur);
        best.clear();
        best.resize(self.nodes.len(), None);
        for i in 0..self.nodes.len() {
            let cand = if i == 0 {
                (frame >= entry).then_some(Start {
                    frame,
                    t,
                    onset: None,
                })
            } else {
                self.prev[i - 1]
            };
            // Block i begins in this frame: the onset, if no earlier node gave one.
            let cand = cand.map(|s| Start {
                onset: s.onset.or((!self.implied[i]).then_some(t)),
                ..s
            });
            let st = &mut self.stages[i];
            if !holds(self.nodes[i]) {
                *st = Stage::default();
                continue;
            }
            if !st.in_run {
                *st = Stage {
                    in_run: true,
                    ..Stage::default()
                };
            }
            if let Some(s) = cand {
                st.pending.push_back((t, s));
            }
            while let Some(&(tb, s)) = st.pending.front() {
                if t - tb + 1e-9 < self.min[i] {
                    break;
                }
                st.pending.pop_front();
                if st.acc.is_none_or(|a| s.before(&a)) {
                    st.acc = Some(s);
                }
            }
            best[i] = st.acc;
        }
        self.cur = std::mem::replace(&mut self.prev, best);
        self.prev.last().copied().flatten()
    }
}

/// A chart flattened for the windowed matcher.
#[derive(Clone, Debug)]
struct Window {
    chart: CChart,
    rows: VecDeque<(u64, f64, Vec<bool>)>,
    nodes: Vec<usize>,
}

impl Window {
    fn step(
        &mut self,
        frame: u64,
        t: f64,
        holds: &dyn Fn(usize) -> bool,
        entry: u64,
        min: &dyn Fn(usize) -> f64,
    ) -> Option<Start> {
        let row: Vec<bool> = self.nodes.iter().map(|&n| holds(n)).collect();
        self.rows.push_back((frame, t, row));
        while self.rows.len() > WINDOW {
            self.rows.pop_front();
        }
        let e = self.rows.len() - 1;
        let mut memo = HashMap::new();
        for b in 0..=e {
            if self.rows[b].0 < entry {
                continue;
            }
            if self.matches(&self.chart, b, e, &mut memo, min) {
                // `par` and `not` decide a match as a whole: its onset is its start.
                return Some(Start {
                    frame: self.rows[b].0,
                    t: self.rows[b].1,
                    onset: Some(self.rows[b].1),
                });
            }
        }
        None
    }

    fn matches(
        &self,
        c: &CChart,
        b: usize,
        e: usize,
        memo: &mut HashMap<(usize, usize, usize), bool>,
        min: &dyn Fn(usize) -> f64,
    ) -> bool {
        let key = (c as *const CChart as usize, b, e);
        if let Some(&v) = memo.get(&key) {
            return v;
        }
        let v = match c {
            CChart::Node(n) => {
                let k = self.nodes.iter().position(|m| m == n).unwrap_or(0);
                self.rows[e].1 - self.rows[b].1 + 1e-9 >= min(*n)
                    && (b..=e).all(|i| self.rows[i].2[k])
            }
            CChart::Seq(parts) => self.seq(parts, b, e, memo, min),
            CChart::Alt(parts) => parts.iter().any(|p| self.matches(p, b, e, memo, min)),
            CChart::Par(parts) => parts.iter().all(|p| self.matches(p, b, e, memo, min)),
            CChart::Not(p) => !self.matches(p, b, e, memo, min),
        };
        memo.insert(key, v);
        v
    }

    fn seq(
        &self,
        parts: &[CChart],
        b: usize,
        e: usize,
        memo: &mut HashMap<(usize, usize, usize), bool>,
        min: &dyn Fn(usize) -> f64,
    ) -> bool {
        match parts {
            [] => false,
            [only] => self.matches(only, b, e, memo, min),
            [first, rest @ ..] => (b..e).any(|k| {
                e - k >= rest.len()
                    && self.matches(first, b, k, memo, min)
                    && self.seq(rest, k + 1, e, memo, min)
            }),
        }
    }
}

/// The chart as a choice of sequences of nodes, if it has no `par` or `not` (and the
/// expansion stays small).
fn alternatives(c: &CChart) -> Option<Vec<Vec<usize>>> {
    const LIMIT: usize = 64;
    match c {
        CChart::Node(n) => Some(vec![vec![*n]]),
        CChart::Alt(parts) => {
            let mut out = Vec::new();
            for p in parts {
                out.extend(alternatives(p)?);
            }
            (out.len() <= LIMIT).then_some(out)
        }
        CChart::Seq(parts) => {
            let mut acc: Vec<Vec<usize>> = vec![Vec::new()];
            for p in parts {
                let alts = alternatives(p)?;
                let mut next = Vec::new();
                for a in &acc {
                    for b in &alts {
                        let mut v = a.clone();
                        v.extend(b);
                        next.push(v);
                    }
                }
                if next.len() > LIMIT {
                    return None;
                }
                acc = next;
            }
            Some(acc)
        }
        CChart::Par(_) | CChart::Not(_) => None,
    }
}

/// Tracks one manoeuvre for one entered explanation.
#[derive(Clone, Debug)]
pub struct Tracker {
    seqs: Vec<SeqTracker>,
    window: Option<Window>,
    /// The compiled nodes this chart evaluates.
    pub nodes: Vec<usize>,
}

impl Tracker {
    /// `implied(node)`: whether the explanation's context implies the node, which then
    /// gives no onset.
    pub fn new(
        chart: &CChart,
        min_duration: &dyn Fn(usize) -> f64,
        implied: &dyn Fn(usize) -> bool,
    ) -> Tracker {
        let mut nodes = Vec::new();
        chart.nodes(&mut nodes);
        match alternatives(chart) {
            Some(alts) => Tracker {
                seqs: alts
                    .into_iter()
                    .map(|ns| SeqTracker {
                        min: ns.iter().map(|&n| min_duration(n)).collect(),
                        implied: ns.iter().map(|&n| implied(n)).collect(),
                        stages: vec![Stage::default(); ns.len()],
                        prev: vec![None; ns.len()],
                        cur: Vec::with_capacity(ns.len()),
                        nodes: ns,
                    })
                    .collect(),
                window: None,
                nodes,
            },
            None => Tracker {
                seqs: Vec::new(),
                window: Some(Window {
                    chart: chart.clone(),
                    rows: VecDeque::new(),
                    nodes: nodes.clone(),
                }),
                nodes,
            },
        }
    }

    /// Feed one frame; `holds(node)` says whether a node holds in it. Returns the start of
    /// the earliest-starting match with start ≥ `entry` that ends at this frame, if any.
    pub fn step(
        &mut self,
        frame: u64,
        t: f64,
        holds: &dyn Fn(usize) -> bool,
        entry: u64,
        min_duration: &dyn Fn(usize) -> f64,
    ) -> Option<Start> {
        let mut best: Option<Start> = None;
        for s in &mut self.seqs {
            if let Some(st) = s.step(frame, t, holds, entry) {
                if best.is_none_or(|b| st.before(&b)) {
                    best = Some(st);
                }
            }
        }
        if let Some(w) = &mut self.window {
            if let Some(st) = w.step(frame, t, holds, entry, min_duration) {
                best = Some(st);
            }
        }
        best
    }
}

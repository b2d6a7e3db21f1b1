//! Look-ahead: which contexts will hold within the next seconds, and when.
//!
//! Each frame is extrapolated over the look-ahead with a motion model, and the compiled
//! context monitors, unchanged, are evaluated on the predicted frames (ten per second
//! by default). A context that does not hold now but holds on a predicted frame is
//! predicted, with the time to the first such frame: a `predict` event, repeated when
//! that time moves by more than [`Predictor::RETELL`], and a `withdraw` event when the
//! prediction disappears without the context being entered. A prediction is extra
//! information: the semantics of enter, leave and outcome do not change.
//!
//! The motion models move every object with a position by its velocity, estimated from
//! its positions over the last second (a least-squares fit, so that the models need no
//! velocity attribute and measurement noise averages out): constant velocity, the
//! default; constant acceleration along x; or along the road with lateral motion only
//! while the object indicates. In the road frame (and in the road coordinates a map gives) x
//! runs along the road, so both models follow the road. Lateral motion is continued as
//! measured: a lane change under way goes on.

use std::collections::HashMap;

use tscx_model::eval::Truth;
use tscx_model::layout::SlotFrame;
use tscx_model::{ClassId, Model};

use crate::compile::{CompileError, Compiled};
use crate::eval::Evaluator;
use crate::event::{Event, Kind};
use crate::value::{ContextVerdict, UNBOUND};
use crate::Monitor;

/// How objects are extrapolated.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Motion {
    /// x and y continue at their current rates.
    #[default]
    ConstantVelocity,
    /// x continues with its current acceleration, y at its current rate.
    ConstantAcceleration,
    /// Along the road at constant velocity; lateral motion continued only while the
    /// object indicates (a boolean attribute whose name has `indicator` in it is true),
    /// else held: weaving within a lane is not read as a lane change.
    Indicated,
}

impl Motion {
    /// Its name in events.
    pub fn name(self) -> &'static str {
        match self {
            Motion::ConstantVelocity => "constant-velocity",
            Motion::ConstantAcceleration => "constant-acceleration",
            Motion::Indicated => "along-road-lateral-while-indicating",
        }
    }
}

/// An object's estimated motion.
#[derive(Clone, Debug)]
struct Track {
    t: f64,
    /// The positions of the last [`WINDOW`] seconds: (t, x, y).
    recent: std::collections::VecDeque<(f64, f64, f64)>,
    vx: f64,
    vy: f64,
    ax: f64,
}

/// The seconds of positions a velocity is fitted to: long enough to average measurement
/// noise out (0.15 m of noise at 20 Hz is ±4 m/s between two frames, ±0.1 m/s over a
/// second), short enough to follow a lane change.
const WINDOW: f64 = 1.0;

/// The least-squares slopes of x and y over time.
fn slopes(pts: &std::collections::VecDeque<(f64, f64, f64)>) -> Option<(f64, f64)> {
    let n = pts.len() as f64;
    if pts.len() < 2 {
        return None;
    }
    let t0 = pts[0].0;
    let (mut st, mut sx, mut sy, mut stt, mut stx, mut sty) = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0);
    for &(t, x, y) in pts {
        let t = t - t0;
        st += t;
        sx += x;
        sy += y;
        stt += t * t;
        stx += t * x;
        sty += t * y;
    }
    let d = n * stt - st * st;
    (d > 0.0).then(|| ((n * stx - st * sx) / d, (n * sty - st * sy) / d))
}

/// How well the kinematic predictions did over a stream.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Scores {
    /// Predicted contexts that were entered while predicted (hits).
    pub hits: u32,
    /// Predictions withdrawn without the context being entered.
    pub false_alarms: u32,
    /// Per hit: how much earlier the first prediction came than the entry, seconds.
    pub gains: Vec<f64>,
    /// Per hit: |predicted − actual| time of entry, for the prediction in force one
    /// second before the entry (or the first, when it came later), seconds.
    pub errors: Vec<f64>,
    /// Per hit and per announcement: (time to entry predicted, time to entry actual).
    pub pairs: Vec<(f64, f64)>,
}

impl Scores {
    /// The share of predictions that came true (hits over hits and false alarms).
    pub fn hit_rate(&self) -> Option<f64> {
        let n = self.hits + self.false_alarms;
        (n > 0).then(|| f64::from(self.hits) / f64::from(n))
    }

    /// The median of some numbers.
    pub fn median(xs: &[f64]) -> Option<f64> {
        let mut v = xs.to_vec();
        v.sort_by(f64::total_cmp);
        (!v.is_empty()).then(|| v[v.len() / 2])
    }

    /// One line of `--stats`.
    pub fn to_text(&self) -> String {
        let f = |x: Option<f64>| x.map_or("–".to_string(), |x| format!("{x:.2}"));
        format!(
            "predictions: {} came true, {} false alarms (hit rate {}); lead-time gain median {} s; time error median {} s (max {})",
            self.hits,
            self.false_alarms,
            self.hit_rate().map_or("–".to_string(), |r| format!("{:.0} %", r * 100.0)),
            f(Self::median(&self.gains)),
            f(Self::median(&self.errors)),
            f(self.errors.iter().copied().reduce(f64::max)),
        )
    }

    /// The same as JSON.
    pub fn to_json(&self) -> serde_json::Value {
        serde_json::json!({
            "event": "prediction_stats",
            "hits": self.hits,
            "false_alarms": self.false_alarms,
            "hit_rate": self.hit_rate(),
            "lead_time_gain_median": Self::median(&self.gains),
            "time_error_median": Self::median(&self.errors),
            "time_error_max": self.errors.iter().copied().reduce(f64::max),
        })
    }
}

/// One context's open prediction: every announcement (made at, predicted entry).
#[derive(Clone, Debug, Default)]
struct Episode {
    told: Vec<(f64, f64)>,
}

/// The predictions of one monitor's contexts.
pub struct Predictor {
    horizon: f64,
    step: f64,
    motion: Motion,
    eval: Evaluator,
    /// Per class: the x slot of its position anchor (y is the next).
    anchor: Vec<Option<usize>>,
    /// Per class: the slots of its indicator booleans.
    indicators: Vec<Vec<usize>>,
    tracks: HashMap<String, Track>,
    scratch: SlotFrame,
    /// This frame's moving objects: (x slot, x, y, vx, vy, ax), so that each predicted
    /// frame rewrites positions only.
    moving: Vec<(usize, f64, f64, f64, f64, f64)>,
    verdicts: Vec<ContextVerdict>,
    /// Per explanation: the absolute time last announced for its context.
    announced: Vec<Option<f64>>,
    /// Per explanation: the explanations its expectable manoeuvres lead into, decided at
    /// design time (`tscx_analysis::next_contexts`); empty: no model predictions.
    next: Vec<Vec<usize>>,
    /// Per explanation: predicted as expected next while this explanation is active.
    expected: Vec<Option<usize>>,
    /// Explanations active on the last frame.
    was_active: Vec<bool>,
    /// Per explanation: the kinematic prediction open now.
    episodes: Vec<Episode>,
    /// Per explanation, this frame: the first predicted entry (time ahead, binding),
    /// whether its context holds now, whether it is entered. Kept to reuse.
    first: Vec<Option<(f64, crate::value::Binding)>>,
    now: Vec<bool>,
    active: Vec<bool>,
    /// How the predictions did so far.
    pub scores: Scores,
}

impl Predictor {
    /// A `predict` event is repeated when the predicted time of entry moves by more
    /// than this, seconds.
    pub const RETELL: f64 = 0.25;

    /// Predict over `horizon` seconds in steps of `step` for the monitor's model.
    pub fn new(
        model: &Model,
        compiled: &Compiled,
        horizon: f64,
        step: f64,
        motion: Motion,
    ) -> Result<Predictor, CompileError> {
        let anchor = (0..model.classes.len())
            .map(|c| {
                model
                    .position_anchor(ClassId(c))
                    .map(|a| compiled.layout.classes[c].attr_slot[a.0])
            })
            .collect();
        let indicators = (0..model.classes.len())
            .map(|c| {
                let class = &model.classes[c];
                (class.attrs.iter().enumerate())
                    .filter(|(_, a)| a.ty == tscx_model::Type::Bool && a.name.contains("indicator"))
                    .map(|(i, _)| compiled.layout.classes[c].attr_slot[i])
                    .collect()
            })
            .collect();
        Ok(Predictor {
            indicators,
            horizon,
            step,
            motion,
            eval: Evaluator::new(compiled)?,
            anchor,
            tracks: HashMap::new(),
            scratch: SlotFrame::default(),
            moving: Vec::new(),
            verdicts: vec![ContextVerdict::default(); compiled.contexts.len()],
            announced: vec![None; compiled.contexts.len()],
            next: vec![Vec::new(); compiled.contexts.len()],
            expected: vec![None; compiled.contexts.len()],
            was_active: vec![false; compiled.contexts.len()],
            episodes: vec![Episode::default(); compiled.contexts.len()],
            first: Vec::new(),
            now: Vec::new(),
            active: Vec::new(),
            scores: Scores::default(),
        })
    }

    /// Predict from the explanation model too: `next[e]` are the explanations the
    /// expectable manoeuvres of explanation `e` lead into. When `e` is entered, each is
    /// predicted as expected next, without a countdown; the prediction is withdrawn when
    /// `e` is left and it has not been entered.
    pub fn with_next(mut self, next: Vec<Vec<usize>>) -> Predictor {
        if next.len() == self.next.len() {
            self.next = next;
        }
        self
    }

    /// Update the motion estimates from a frame the monitor has just stepped, predict,
    /// and append `predict` and `withdraw` events.
    pub fn step(&mut self, monitor: &Monitor, f: &SlotFrame, out: &mut Vec<Event>) {
        self.observe(f);
        let n = self.announced.len();
        // This frame's buffers, reused from frame to frame: no allocation per frame.
        let (mut first, mut now, mut active) = (
            std::mem::take(&mut self.first),
            std::mem::take(&mut self.now),
            std::mem::take(&mut self.active),
        );
        first.clear();
        first.resize(n, None);
        now.clear();
        now.extend(monitor.verdicts().iter().map(|v| v.truth == Truth::True));
        active.clear();
        active.resize(n, false);
        for i in monitor.active() {
            active[i] = true;
        }
        if self.horizon > 0.0 && now.iter().any(|h| !h) {
            self.prepare(f);
            let steps = (self.horizon / self.step).round() as usize;
            for k in 1..=steps {
                let tau = k as f64 * self.step;
                self.extrapolate(f, tau);
                self.eval.begin_frame();
                self.eval
                    .contexts(&monitor.compiled, &self.scratch, &mut self.verdicts);
                for (i, v) in self.verdicts.iter().enumerate() {
                    if !now[i] && first[i].is_none() && v.truth == Truth::True {
                        first[i] = Some((tau, v.best));
                    }
                }
                if first.iter().zip(&now).all(|(p, h)| p.is_some() || *h) {
                    break;
                }
            }
        }
        let names = monitor.explanation_names();
        self.model_predictions(monitor, f, &active, &now, out);
        for i in 0..n {
            if active[i] || now[i] {
                // Entered (or holding): the prediction came true; nothing to withdraw.
                self.score_hit(i, f.t);
                self.announced[i] = None;
                continue;
            }
            match (first[i], self.announced[i]) {
                (Some((tau, best)), last) => {
                    let at = f.t + tau;
                    if last.is_none_or(|l| (l - at).abs() > Self::RETELL) {
                        let mut e = Event::new(Kind::Predict, Some(f.t), 0);
                        e.explanation = Some(names[i].clone());
                        e.context = monitor.context_name(i).map(str::to_string);
                        e.binding = monitor.role_pairs(f, &best);
                        e.predicted_in = Some(tau);
                        e.motion = Some(self.motion.name());
                        e.predicted_by = Some("kinematic");
                        out.push(e);
                        self.announced[i] = Some(at);
                        self.episodes[i].told.push((f.t, at));
                    }
                }
                (None, Some(_)) => {
                    let mut e = Event::new(Kind::Withdraw, Some(f.t), 0);
                    e.predicted_by = Some("kinematic");
                    e.explanation = Some(names[i].clone());
                    e.context = monitor.context_name(i).map(str::to_string);
                    out.push(e);
                    self.announced[i] = None;
                    if !self.episodes[i].told.is_empty() {
                        self.scores.false_alarms += 1;
                    }
                    self.episodes[i].told.clear();
                }
                (None, None) => {}
            }
        }
        (self.first, self.now, self.active) = (first, now, active);
    }

    /// A predicted context was entered at `t`: score its open prediction.
    fn score_hit(&mut self, i: usize, t: f64) {
        let told = std::mem::take(&mut self.episodes[i].told);
        let Some(&(first, _)) = told.first() else {
            return;
        };
        self.scores.hits += 1;
        self.scores.gains.push(t - first);
        let in_force = told
            .iter()
            .rev()
            .find(|(made, _)| *made <= t - 1.0)
            .or(told.first());
        if let Some(&(_, at)) = in_force {
            self.scores.errors.push((at - t).abs());
        }
        for &(made, at) in &told {
            self.scores.pairs.push((at - made, t - made));
        }
    }

    /// Predictions from the explanation model: on entering an explanation, the ones its
    /// expectable manoeuvres lead into; withdrawn when it is left before they come.
    fn model_predictions(
        &mut self,
        monitor: &Monitor,
        f: &SlotFrame,
        is_active: &[bool],
        now: &[bool],
        out: &mut Vec<Event>,
    ) {
        let names = monitor.explanation_names();
        let n = self.next.len();
        for j in 0..n {
            if let Some(from) = self.expected[j] {
                // Another explanation that leads into it carries the prediction on: an
                // active one, or one whose context holds while it waits out its
                // debounce (else the prediction would be withdrawn and made again).
                let carrier = (0..n)
                    .find(|&i| (is_active[i] || now[i]) && i != from && self.next[i].contains(&j));
                if is_active[j] || now[j] {
                    self.expected[j] = None; // it came
                } else if !is_active[from] && !now[from] && carrier.is_some() {
                    self.expected[j] = carrier;
                } else if !is_active[from] && !now[from] {
                    let mut e = Event::new(Kind::Withdraw, Some(f.t), 0);
                    e.explanation = Some(names[j].clone());
                    e.context = monitor.context_name(j).map(str::to_string);
                    e.predicted_by = Some("model");
                    out.push(e);
                    self.expected[j] = None;
                }
            }
        }
        for i in 0..n {
            if is_active[i] && !self.was_active[i] {
                for &j in &self.next[i] {
                    if is_active[j] || now[j] || self.expected[j].is_some() {
                        continue;
                    }
                    let mut e = Event::new(Kind::Predict, Some(f.t), 0);
                    e.explanation = Some(names[j].clone());
                    e.context = monitor.context_name(j).map(str::to_string);
                    e.binding = monitor.shown_binding(i);
                    e.predicted_by = Some("model");
                    out.push(e);
                    self.expected[j] = Some(i);
                }
            }
        }
        self.was_active.copy_from_slice(is_active);
    }

    /// The context verdicts on the frame predicted `tau` seconds after `f` (which the
    /// predictor has seen): what a prediction is made from.
    pub fn verdicts_ahead(&mut self, monitor: &Monitor, f: &SlotFrame, tau: f64) -> Vec<Truth> {
        self.prepare(f);
        self.extrapolate(f, tau);
        self.eval.begin_frame();
        self.eval
            .contexts(&monitor.compiled, &self.scratch, &mut self.verdicts);
        self.verdicts.iter().map(|v| v.truth).collect()
    }

    /// Update each object's velocity (and acceleration) from its new position.
    fn observe(&mut self, f: &SlotFrame) {
        // Accelerations, the change of the fitted velocity, are smoothed hard.
        const ALPHA_A: f64 = 0.05;
        for o in 0..f.objects.len() {
            let Some(p) = self.anchor[f.objects[o].class.0] else {
                continue;
            };
            let base = f.objects[o].base as usize;
            let (x, y) = (f.slots[base + p], f.slots[base + p + 1]);
            if !(x.is_finite() && y.is_finite()) {
                continue;
            }
            let tr = self.tracks.entry(f.id(o).to_string()).or_insert(Track {
                t: f64::NEG_INFINITY,
                recent: std::collections::VecDeque::new(),
                vx: f64::NAN,
                vy: f64::NAN,
                ax: 0.0,
            });
            if f.t <= tr.t {
                continue;
            }
            let dt = f.t - tr.t;
            tr.t = f.t;
            tr.recent.push_back((f.t, x, y));
            while tr.recent.front().is_some_and(|r| r.0 < f.t - WINDOW) {
                tr.recent.pop_front();
            }
            if let Some((vx, vy)) = slopes(&tr.recent) {
                if tr.vx.is_finite() && dt.is_finite() {
                    let ax = (vx - tr.vx) / dt;
                    tr.ax = ALPHA_A * ax + (1.0 - ALPHA_A) * tr.ax;
                }
                (tr.vx, tr.vy) = (vx, vy);
            }
        }
    }

    /// The scratch frame for this frame's predictions, and what moves in it.
    fn prepare(&mut self, f: &SlotFrame) {
        self.scratch.clone_from(f);
        self.moving.clear();
        for o in 0..f.objects.len() {
            let Some(p) = self.anchor[f.objects[o].class.0] else {
                continue;
            };
            // An object seen once has no velocity yet: it stays where it is.
            let Some(tr) = self.tracks.get(f.id(o)).filter(|t| t.vx.is_finite()) else {
                continue;
            };
            let base = f.objects[o].base as usize;
            let slot = base + p;
            let ax = match self.motion {
                Motion::ConstantVelocity | Motion::Indicated => 0.0,
                Motion::ConstantAcceleration => tr.ax,
            };
            let indicating =
                (self.indicators[f.objects[o].class.0].iter()).any(|&i| f.slots[base + i] == 1.0);
            let vy = if self.motion == Motion::Indicated && !indicating {
                0.0
            } else {
                tr.vy
            };
            self.moving
                .push((slot, f.slots[slot], f.slots[slot + 1], tr.vx, vy, ax));
        }
    }

    /// The frame `tau` seconds ahead under the motion model, in the scratch frame.
    fn extrapolate(&mut self, f: &SlotFrame, tau: f64) {
        self.scratch.t = f.t + tau;
        for &(slot, x, y, vx, vy, ax) in &self.moving {
            self.scratch.slots[slot] = x + vx * tau + 0.5 * ax * tau * tau;
            self.scratch.slots[slot + 1] = y + vy * tau;
        }
    }
}

impl Monitor {
    /// The binding explanation `i` was entered with (role → object id), if it is active.
    pub fn shown_binding(&self, i: usize) -> Vec<(String, String)> {
        self.states
            .get(i)
            .map(|s| s.binding.clone())
            .unwrap_or_default()
    }

    /// The context name of explanation `i`.
    pub fn context_name(&self, i: usize) -> Option<&str> {
        self.context_names.get(i).map(String::as_str)
    }

    /// A binding as role → object id pairs, ego left out.
    pub fn role_pairs(&self, f: &SlotFrame, b: &crate::value::Binding) -> Vec<(String, String)> {
        (self.role_names.iter().enumerate().skip(1))
            .filter(|(r, _)| b[*r] != UNBOUND && (b[*r] as usize) < f.objects.len())
            .map(|(r, name)| (name.clone(), f.id(b[r] as usize).to_string()))
            .collect()
    }
}

//! The events a monitor emits, and their two renderings: one JSON object per line for
//! machines, one coloured line per event for people.

use serde_json::json;

/// What an event says.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Kind {
    /// An explanation is entered: its context holds (after the debounce).
    Enter,
    /// An entered explanation is left: its context no longer holds (past the hysteresis).
    Leave,
    /// No context holds: the drive is outside every explanation (⊥).
    Uncovered,
    /// A context holds again after an uncovered stretch.
    Covered,
    /// What the vehicle did under an explanation: expectable, unexpectable or none.
    Outcome,
    /// A line or message that is not a frame.
    BadFrame,
    /// A context's verdict became unknown: a signal it needs is missing, NaN or stale.
    Unknown,
    /// No context holds for certain, and some are unknown: nobody knows whether one holds.
    UncoveredUnknown,
    /// The binding that satisfies an entered context changed.
    Rebind,
    /// A frame breaks a class invariant: its verdicts are unknown.
    InvalidFrame,
    /// Under an error model: a context possibly holds (for some ground truth in the
    /// measurement box), but not certainly, so its explanation is not entered.
    Possible,
    /// With a look-ahead: a context that does not hold now is predicted to hold.
    Predict,
    /// A prediction disappeared without its context being entered.
    Withdraw,
}

impl Kind {
    /// Every kind, in the order of the statistics.
    pub const ALL: [Kind; 13] = [
        Kind::Enter,
        Kind::Leave,
        Kind::Uncovered,
        Kind::Covered,
        Kind::Outcome,
        Kind::BadFrame,
        Kind::Unknown,
        Kind::UncoveredUnknown,
        Kind::Rebind,
        Kind::InvalidFrame,
        Kind::Possible,
        Kind::Predict,
        Kind::Withdraw,
    ];

    /// The kind's name in events: `enter`, `bad_frame`, …
    pub fn name(self) -> &'static str {
        match self {
            Kind::Enter => "enter",
            Kind::Leave => "leave",
            Kind::Uncovered => "uncovered",
            Kind::Covered => "covered",
            Kind::Outcome => "outcome",
            Kind::BadFrame => "bad_frame",
            Kind::Unknown => "unknown",
            Kind::UncoveredUnknown => "uncovered_unknown",
            Kind::Rebind => "rebind",
            Kind::InvalidFrame => "invalid_frame",
            Kind::Possible => "possible",
            Kind::Predict => "predict",
            Kind::Withdraw => "withdraw",
        }
    }
}

/// How an explanation ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum OutcomeKind {
    /// A manoeuvre of F_E was performed.
    Expectable,
    /// A manoeuvre of F_V was performed.
    Unexpectable,
    /// Neither, within the horizon.
    None,
}

impl OutcomeKind {
    /// The outcome's name in events.
    pub fn name(self) -> &'static str {
        match self {
            OutcomeKind::Expectable => "expectable",
            OutcomeKind::Unexpectable => "unexpectable",
            OutcomeKind::None => "none",
        }
    }
}

/// One event of the monitor; fields that do not apply to its kind are `None` or empty.
#[derive(Clone, Debug, PartialEq)]
pub struct Event {
    /// What the event says.
    pub kind: Kind,
    /// Time stamp of the frame; `None` for a bad frame without a readable time.
    pub t: Option<f64>,
    /// 1-based number of the frame (or input line) in the stream.
    pub frame: u64,
    /// The explanation it is about.
    pub explanation: Option<String>,
    /// The explanation's context.
    pub context: Option<String>,
    /// Role → object id, ego excluded.
    pub binding: Vec<(String, String)>,
    /// How many other bindings also satisfied the context.
    pub others: u32,
    /// For an outcome: the manoeuvre performed.
    pub manoeuvre: Option<String>,
    /// For an outcome: its kind.
    pub outcome: Option<OutcomeKind>,
    /// Onset-based: from the explanation's entry to the manoeuvre's onset, the first
    /// frame of its first node the context does not imply; `None` without an onset.
    pub lead_time: Option<f64>,
    /// The time of the manoeuvre's onset.
    pub onset: Option<f64>,
    /// The time of the first frame of the match (the first node's first frame).
    pub match_start: Option<f64>,
    /// For `rebind`: the binding before.
    pub old_binding: Vec<(String, String)>,
    /// For `invalid_frame`: the object, the invariant it breaks and where the spec says it.
    pub object: Option<String>,
    /// The invariant, as written.
    pub invariant: Option<String>,
    /// Where the spec states it: `file:line:col`.
    pub at: Option<String>,
    /// For bad frames: the field at fault, and why.
    pub field: Option<String>,
    /// Why the frame was refused.
    pub message: Option<String>,
    /// For unknown verdicts: the signals that are missing, NaN or stale.
    pub missing: Vec<String>,
    /// Under an error model, for outcomes: whether they rest on certain node verdicts.
    pub certain: Option<bool>,
    /// For `predict`: the predicted time to the context, seconds.
    pub predicted_in: Option<f64>,
    /// For `predict`: the motion model that predicted it.
    pub motion: Option<&'static str>,
    /// For `predict` and `withdraw`: `kinematic` (extrapolated, with a countdown) or
    /// `model` (what the explanation model says comes next, without one).
    pub predicted_by: Option<&'static str>,
    /// For `enter`, with an explanation history: the earlier occurrences of the
    /// explanation in a similar situation.
    pub recurrence: Option<Box<Recurrence>>,
    /// For `enter`, with an explanation history: how the explanation is presented.
    pub presentation: Option<Presentation>,
}

/// How an entered explanation is presented, as an explanation history's policy decides.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Presentation {
    /// Context, manoeuvres and pictures: the first times, or when nothing similar came before.
    Full,
    /// One line: the situation is known.
    Short,
    /// Not shown again: it repeats within the policy's quiet time.
    Suppressed,
}

impl Presentation {
    /// The form's name in events and in the history: `full`, `short`, `suppressed`.
    pub fn name(self) -> &'static str {
        match self {
            Presentation::Full => "full",
            Presentation::Short => "short",
            Presentation::Suppressed => "suppressed",
        }
    }

    /// The form of a name, as [`Presentation::name`] writes it.
    pub fn from_name(s: &str) -> Option<Presentation> {
        match s {
            "full" => Some(Presentation::Full),
            "short" => Some(Presentation::Short),
            "suppressed" => Some(Presentation::Suppressed),
            _ => None,
        }
    }
}

/// The earlier occurrences of an explanation in a similar situation (its key values in
/// the same bands), from an explanation history.
#[derive(Clone, Debug, PartialEq)]
pub struct Recurrence {
    /// How often it occurred before.
    pub before: u64,
    /// The band signature that made them similar (`distance.ego.other=2;ego.v=5`).
    pub band: String,
    /// The drive of the last occurrence, as the history numbers drives.
    pub last_drive: i64,
    /// Its time in that drive.
    pub last_t: f64,
    /// Seconds between the last occurrence and this one.
    pub ago: f64,
    /// What the vehicle did then: the outcome's kind, `None` while it is not known.
    pub then: Option<OutcomeKind>,
    /// The manoeuvre it performed then.
    pub then_manoeuvre: Option<String>,
}

impl Event {
    /// An event of `kind` at a frame, every other field empty.
    pub fn new(kind: Kind, t: Option<f64>, frame: u64) -> Event {
        Event {
            kind,
            t,
            frame,
            explanation: None,
            context: None,
            binding: Vec::new(),
            others: 0,
            manoeuvre: None,
            outcome: None,
            lead_time: None,
            onset: None,
            match_start: None,
            old_binding: Vec::new(),
            object: None,
            invariant: None,
            at: None,
            field: None,
            message: None,
            missing: Vec::new(),
            certain: None,
            predicted_in: None,
            motion: None,
            predicted_by: None,
            recurrence: None,
            presentation: None,
        }
    }

    /// The event in the event contract (docs/events.md), one JSON object.
    pub fn to_json(&self) -> serde_json::Value {
        let map = |b: &[(String, String)]| -> serde_json::Map<String, serde_json::Value> {
            b.iter()
                .map(|(r, o)| (r.clone(), o.clone().into()))
                .collect()
        };
        let binding = map(&self.binding);
        let mut v = json!({
            "event": self.kind.name(),
            "t": self.t.map(round),
            "explanation": self.explanation,
            "context": self.context,
            "binding": binding,
        });
        let m = v.as_object_mut().expect("an object");
        match self.kind {
            Kind::Enter | Kind::Possible => {
                m.insert("others".into(), self.others.into());
                if let Some(p) = self.presentation {
                    m.insert("presentation".into(), p.name().into());
                }
                if let Some(r) = &self.recurrence {
                    m.insert(
                        "recurrence".into(),
                        json!({
                            "before": r.before,
                            "band": r.band,
                            "last": {"drive": r.last_drive, "t": round(r.last_t), "ago": round(r.ago)},
                            "then": r.then.map(OutcomeKind::name),
                            "then_manoeuvre": r.then_manoeuvre,
                        }),
                    );
                }
            }
            Kind::Outcome => {
                m.insert("manoeuvre".into(), self.manoeuvre.clone().into());
                m.insert("kind".into(), self.outcome.map(OutcomeKind::name).into());
                m.insert("lead_time".into(), self.lead_time.map(round).into());
                m.insert("onset".into(), self.onset.map(round).into());
                m.insert("match_start".into(), self.match_start.map(round).into());
                if let Some(msg) = &self.message {
                    m.insert("reason".into(), msg.clone().into());
                }
                if let Some(c) = self.certain {
                    m.insert("certain".into(), c.into());
                }
            }
            Kind::Predict => {
                m.insert("in".into(), self.predicted_in.map(round).into());
                m.insert(
                    "kind".into(),
                    self.predicted_by.unwrap_or("kinematic").into(),
                );
                m.insert("motion".into(), self.motion.into());
            }
            Kind::Withdraw => {
                m.insert(
                    "kind".into(),
                    self.predicted_by.unwrap_or("kinematic").into(),
                );
            }
            Kind::BadFrame => {
                m.insert("line".into(), self.frame.into());
                m.insert("field".into(), self.field.clone().into());
                m.insert("message".into(), self.message.clone().into());
            }
            Kind::Unknown => {
                m.insert("missing".into(), self.missing.clone().into());
                if let Some(msg) = &self.message {
                    m.insert("reason".into(), msg.clone().into());
                }
            }
            Kind::UncoveredUnknown => {
                m.insert("unknown".into(), self.missing.clone().into());
            }
            Kind::Rebind => {
                m.insert("old_binding".into(), map(&self.old_binding).into());
                m.insert("others".into(), self.others.into());
            }
            Kind::InvalidFrame => {
                m.insert("object".into(), self.object.clone().into());
                m.insert("invariant".into(), self.invariant.clone().into());
                m.insert("at".into(), self.at.clone().into());
            }
            _ => {}
        }
        v
    }

    /// The event with every control character in its strings (ids and messages come
    /// from the data) written as `\u{…}`, so that a text line cannot recolour a terminal
    /// or forge another line.
    fn printable(&self) -> Event {
        let c = |s: &str| -> String {
            if !s.chars().any(char::is_control) {
                return s.to_string();
            }
            s.chars()
                .map(|ch| {
                    if ch.is_control() {
                        format!("\\u{{{:x}}}", ch as u32)
                    } else {
                        ch.to_string()
                    }
                })
                .collect()
        };
        let o = |s: &Option<String>| s.as_deref().map(c);
        let pairs = |b: &[(String, String)]| b.iter().map(|(r, v)| (c(r), c(v))).collect();
        Event {
            explanation: o(&self.explanation),
            context: o(&self.context),
            binding: pairs(&self.binding),
            old_binding: pairs(&self.old_binding),
            manoeuvre: o(&self.manoeuvre),
            field: o(&self.field),
            message: o(&self.message),
            object: o(&self.object),
            invariant: o(&self.invariant),
            at: o(&self.at),
            missing: self.missing.iter().map(|m| c(m)).collect(),
            ..self.clone()
        }
    }

    /// One readable line; ANSI colours when `color`. Control characters in the event's
    /// strings are escaped.
    pub fn to_text(&self, color: bool) -> String {
        self.printable().text(color)
    }

    fn text(&self, color: bool) -> String {
        let paint = |code: &str, s: String| {
            if color {
                format!("\x1b[{code}m{s}\x1b[0m")
            } else {
                s
            }
        };
        let t = self
            .t
            .map_or("       ?".to_string(), |t| format!("{t:8.2}"));
        let pairs = |b: &[(String, String)]| {
            b.iter()
                .map(|(r, o)| format!("{r}={o}"))
                .collect::<Vec<_>>()
                .join(" ")
        };
        let binding = pairs(&self.binding);
        let expl = format!(
            "{} ({})",
            self.explanation.as_deref().unwrap_or("?"),
            self.context.as_deref().unwrap_or("?")
        );
        match self.kind {
            Kind::Enter => {
                let others = if self.others > 0 {
                    format!(" (+{} other binding(s))", self.others)
                } else {
                    String::new()
                };
                let again = match (&self.recurrence, self.presentation) {
                    (Some(r), p) => format!(
                        "  (seen {} time(s) before, last {:.0} s ago{}{})",
                        r.before,
                        r.ago,
                        match (r.then, &r.then_manoeuvre) {
                            (Some(k), Some(m)) => format!(", then {} {m}", k.name()),
                            (Some(k), None) => format!(", then {}", k.name()),
                            _ => String::new(),
                        },
                        p.map_or(String::new(), |p| format!("; shown {}", p.name()))
                    ),
                    (None, Some(p)) => format!("  (shown {})", p.name()),
                    (None, None) => String::new(),
                };
                format!(
                    "{t}  {}  {expl}  {binding}{others}{again}",
                    paint("1;32", "enter    ".into())
                )
            }
            Kind::Predict => match self.predicted_in {
                Some(tau) => format!(
                    "{t}  {}  {expl}  {binding}  in {tau:.2} s ({})",
                    paint("2;36", "predict  ".into()),
                    self.motion.unwrap_or("?")
                ),
                None => format!(
                    "{t}  {}  {expl}  {binding}  expected next (the explanation model)",
                    paint("2;36", "predict  ".into()),
                ),
            },
            Kind::Withdraw => format!("{t}  {}  {expl}", paint("2;33", "withdraw ".into())),
            Kind::Possible => format!(
                "{t}  {}  {expl}  {binding}  (holds for some ground truths in the error box, not all)",
                paint("2;32", "possible ".into())
            ),
            Kind::Leave => format!("{t}  {}  {expl}", paint("33", "leave    ".into())),
            Kind::Uncovered => format!(
                "{t}  {}  no context holds (⊥)",
                paint("35", "uncovered".into())
            ),
            Kind::Covered => format!("{t}  {}", paint("35", "covered  ".into())),
            Kind::Outcome => {
                let kind = self.outcome.unwrap_or(OutcomeKind::None);
                let code = match kind {
                    OutcomeKind::Expectable => "1;32",
                    OutcomeKind::Unexpectable => "1;31",
                    OutcomeKind::None => "2",
                };
                let what = match (&self.manoeuvre, self.lead_time) {
                    (Some(m), Some(l)) => format!("{m}, lead time {l:.2} s"),
                    (Some(m), None) => format!("{m}, no onset (the context implies every node)"),
                    _ => self
                        .message
                        .clone()
                        .unwrap_or_else(|| "no manoeuvre within the horizon".into()),
                };
                format!(
                    "{t}  {}  {expl}  {}: {what}",
                    paint("36", "outcome  ".into()),
                    paint(code, kind.name().into())
                )
            }
            Kind::BadFrame => format!(
                "{t}  {}  line {}: {}{}",
                paint("1;31", "bad frame".into()),
                self.frame,
                self.field
                    .as_ref()
                    .map(|f| format!("field `{f}`: "))
                    .unwrap_or_default(),
                self.message.as_deref().unwrap_or("")
            ),
            Kind::Unknown => match &self.message {
                Some(m) => format!("{t}  {}  {expl}  {m}", paint("2", "unknown  ".into())),
                None => format!(
                    "{t}  {}  {expl}  missing: {}",
                    paint("2", "unknown  ".into()),
                    self.missing.join(", ")
                ),
            },
            Kind::UncoveredUnknown => format!(
                "{t}  {}  no context holds for certain; unknown: {}",
                paint("35", "uncovered?".into()),
                self.missing.join(", ")
            ),
            Kind::Rebind => format!(
                "{t}  {}  {expl}  {} (was {})",
                paint("33", "rebind   ".into()),
                binding,
                pairs(&self.old_binding)
            ),
            Kind::InvalidFrame => format!(
                "{t}  {}  frame {}: {} breaks the invariant {}{}",
                paint("1;31", "invalid  ".into()),
                self.frame,
                self.object.as_deref().unwrap_or("?"),
                self.invariant.as_deref().unwrap_or("?"),
                self.at
                    .as_ref()
                    .map(|a| format!(" ({a})"))
                    .unwrap_or_default()
            ),
        }
    }
}

/// A robustness in `--every-frame` records: rounded, `"+inf"` / `"-inf"`, or `null` for
/// an unknown verdict, which has none.
pub(crate) fn robustness_json(rob: f64) -> serde_json::Value {
    if rob.is_finite() {
        json!(round(rob))
    } else if rob.is_nan() {
        serde_json::Value::Null
    } else if rob > 0.0 {
        "+inf".into()
    } else {
        "-inf".into()
    }
}

/// Times and lead times to the microsecond, so that 10.95 prints as 10.95.
pub fn round(x: f64) -> f64 {
    (x * 1e6).round() / 1e6
}

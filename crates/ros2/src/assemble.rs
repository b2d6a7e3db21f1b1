//! Frames from messages: each topic's latest value is held; a frame is cut at a fixed
//! rate or at every message of a trigger topic, once every message up to its time has
//! been seen. A value older than its topic's staleness limit is a missing signal, so the
//! monitor's verdicts that need it become unknown.

use std::collections::{BTreeMap, HashMap, HashSet, VecDeque};
use std::path::Path;
use std::rc::Rc;

use tscx_io::MappingError;
use tscx_model::frame::{Frame, Object, Value as FrameValue};

use crate::bag::{BagError, BagReader};
use crate::mapping::{Clock, RosMapping, Source, TimeBase};
use crate::schema::{get, number, Value};

/// What the source gives next.
#[derive(Debug, Clone, PartialEq)]
pub enum Item {
    /// A frame, cut at the clock's instant.
    Frame(Frame),
    /// A message that could not be decoded: reported, and reading goes on.
    Bad {
        /// The message's time, when it has one.
        t: Option<f64>,
        /// The topic (and field) at fault.
        field: String,
        /// Why the message cannot be read.
        message: String,
    },
    /// Something the user should know that stops nothing: a mapped topic the bag never
    /// carried.
    Warning(String),
}

/// A held message: when it was received (log time), its header stamp if it has one.
#[derive(Debug, Clone)]
struct Held {
    recv: u64,
    stamp: Option<u64>,
    value: Rc<Value>,
}

/// How many messages of a topic are kept, for frames aligned on header stamps.
const HISTORY: usize = 8;

/// Which messages make up a frame.
#[derive(Debug, Clone, Copy)]
struct Cut {
    /// The frame's (log) time: staleness of unstamped topics is measured from it.
    recv: u64,
    /// With `time = "stamp"` and a trigger: the trigger's header stamp. A stamped topic
    /// then contributes its latest message stamped at or before it, whenever it arrived.
    stamp: Option<u64>,
}

/// Holds the latest messages of every topic and cuts frames.
pub struct Assembler {
    map: RosMapping,
    latest: HashMap<String, VecDeque<Held>>,
    start: Option<u64>,
    last: u64,
    next_frame: u64,
    period: u64,
    pending: Option<u64>,
    /// The header stamp of the pending trigger message, in nanoseconds.
    pending_stamp: Option<u64>,
    /// Cut trigger frames on header stamps: a frame is complete when the next trigger
    /// message (a later stamp) arrives, so that messages of the same step that arrive
    /// after the trigger still belong to it.
    aligned: bool,
    /// Element ids → object ids, from the bag (`tscx.names`); the mapping's win.
    pub bag_names: BTreeMap<String, String>,
}

impl Assembler {
    /// An assembler of frames through `map`.
    pub fn new(map: RosMapping) -> Assembler {
        let period = match map.clock {
            Clock::Rate(r) => (1e9 / r).round() as u64,
            Clock::Trigger(_) => 0,
        };
        let aligned = matches!(map.clock, Clock::Trigger(_)) && map.time == TimeBase::Stamp;
        Assembler {
            map,
            latest: HashMap::new(),
            start: None,
            last: 0,
            next_frame: 0,
            period: period.max(1),
            pending: None,
            pending_stamp: None,
            aligned,
            bag_names: BTreeMap::new(),
        }
    }

    /// The mapping it assembles through.
    pub fn mapping(&self) -> &RosMapping {
        &self.map
    }

    /// Feed one decoded message (time in nanoseconds); frames completed before it are
    /// appended to `out`.
    pub fn message(&mut self, topic: &str, ns: u64, v: Value, out: &mut Vec<Frame>) {
        let start = *self.start.get_or_insert(ns);
        if self.next_frame == 0 {
            self.next_frame = start;
        }
        let msg_stamp = stamp(&v);
        let is_trigger = matches!(&self.map.clock, Clock::Trigger(t) if t == topic);
        match &self.map.clock {
            Clock::Rate(_) => {
                while self.next_frame < ns {
                    out.push(self.cut(Cut {
                        recv: self.next_frame,
                        stamp: None,
                    }));
                    self.next_frame += self.period;
                }
            }
            Clock::Trigger(_) if self.aligned => {
                if let (true, Some(p)) = (is_trigger, self.pending) {
                    // A trigger of the same stamp is the same step, published again.
                    let later = match (msg_stamp, self.pending_stamp) {
                        (Some(s), Some(ps)) => s > ps,
                        _ => ns > p,
                    };
                    if later {
                        out.push(self.cut(Cut {
                            recv: ns.max(p),
                            stamp: self.pending_stamp,
                        }));
                        self.pending = None;
                    }
                }
            }
            Clock::Trigger(_) => {
                if let Some(p) = self.pending {
                    if ns > p {
                        out.push(self.cut(Cut {
                            recv: p,
                            stamp: None,
                        }));
                        self.pending = None;
                    }
                }
            }
        }
        if is_trigger {
            self.pending = Some(ns);
            self.pending_stamp = msg_stamp;
        }
        let held = self.latest.entry(topic.to_string()).or_default();
        if held.len() == HISTORY {
            held.pop_front();
        }
        held.push_back(Held {
            recv: ns,
            stamp: msg_stamp,
            value: Rc::new(v),
        });
        self.last = self.last.max(ns);
    }

    /// A pending trigger frame, now, without waiting for the next trigger (live topics
    /// that went quiet).
    pub fn flush(&mut self, out: &mut Vec<Frame>) {
        if let Some(p) = self.pending.take() {
            out.push(self.cut(Cut {
                recv: self.last.max(p),
                stamp: if self.aligned {
                    self.pending_stamp
                } else {
                    None
                },
            }));
        }
    }

    /// The frames still due at the end of the stream.
    pub fn finish(&mut self, out: &mut Vec<Frame>) {
        if self.start.is_none() {
            return;
        }
        match &self.map.clock {
            Clock::Rate(_) => {
                while self.next_frame <= self.last {
                    out.push(self.cut(Cut {
                        recv: self.next_frame,
                        stamp: None,
                    }));
                    self.next_frame += self.period;
                }
            }
            Clock::Trigger(_) => self.flush(out),
        }
    }

    /// A log time (nanoseconds) as the frame time the mapping's `time` gives.
    pub fn time(&self, ns: u64) -> f64 {
        match self.map.time {
            TimeBase::Absolute => ns as f64 / 1e9,
            TimeBase::Relative | TimeBase::Stamp => {
                ns.saturating_sub(self.start.unwrap_or(ns)) as f64 / 1e9
            }
        }
    }

    fn cut(&self, at: Cut) -> Frame {
        let mut f = self.frame_at(at);
        if let (TimeBase::Stamp, Some(s)) = (self.map.time, at.stamp.or(self.pending_stamp)) {
            // Whole nanoseconds, divided once: the same time as the stamp's decimal.
            f.t = s as f64 / 1e9;
        }
        f
    }

    /// A topic's message for a frame: with a stamp to align on, the latest stamped at or
    /// before it; otherwise the latest received. `None` when there is none or it is
    /// stale (its age is measured in stamps when aligned, in log time otherwise).
    fn pick(&self, topic: &str, at: Cut) -> Option<(&Held, bool)> {
        let held = self.latest.get(topic)?;
        let chosen = match at.stamp {
            Some(s) if held.back().is_some_and(|h| h.stamp.is_some()) => held
                .iter()
                .rev()
                .find(|h| h.stamp.is_some_and(|hs| hs <= s))?,
            _ => held
                .iter()
                .rev()
                .find(|h| h.recv <= at.recv)
                .or(held.back())?,
        };
        let age = match (at.stamp, chosen.stamp) {
            (Some(s), Some(hs)) => s.saturating_sub(hs),
            _ => at.recv.saturating_sub(chosen.recv),
        } as f64
            / 1e9;
        Some((chosen, age > self.map.stale_after(topic)))
    }

    fn fresh(&self, topic: &str, at: Cut) -> Option<&Value> {
        match self.pick(topic, at)? {
            (h, false) => Some(&*h.value),
            (_, true) => None,
        }
    }

    fn read(&self, s: &Source, msg: &Value) -> Option<(String, FrameValue)> {
        let v = get(msg, &s.field)?;
        let value = if s.transform {
            let x = number(get(v, "x")?)?;
            let y = number(get(v, "y")?)?;
            let (x0, y0, c, sn) = self.map.transform;
            let (dx, dy) = (x - x0, y - y0);
            FrameValue::Vec2(c * dx + sn * dy, -sn * dx + c * dy)
        } else if s.norm {
            let x = number(get(v, "x")?)?;
            let y = number(get(v, "y")?)?;
            FrameValue::Num(x.hypot(y) * s.scale + s.offset)
        } else if s.ty == tscx_model::Type::Bool {
            let b = match (v, s.mask) {
                (Value::Bool(b), _) => *b,
                (v, Some(m)) => (number(v)? as u64) & m != 0,
                (v, None) => number(v)? != 0.0,
            };
            FrameValue::Bool(b)
        } else {
            FrameValue::Num(number(v)? * s.scale + s.offset)
        };
        Some((s.attr.clone(), value))
    }

    fn element_id(&self, raw: &Value) -> Option<String> {
        match raw {
            Value::String(s) => Some(s.clone()),
            v => number(v).map(|n| format!("{}", n as i64)),
        }
    }

    /// The frame of a cut: ego, the array elements, the other objects.
    fn frame_at(&self, at: Cut) -> Frame {
        let ns = at.recv;
        let mut objects = Vec::new();
        let fixed = |o: &crate::mapping::Object| {
            let mut attrs: Vec<(String, FrameValue)> = Vec::new();
            for (topic, s) in &o.sources {
                if let Some(kv) = self.fresh(topic, at).and_then(|m| self.read(s, m)) {
                    attrs.push(kv);
                }
            }
            attrs.extend(o.constants.iter().cloned());
            Object {
                id: o.id.clone(),
                class: o.class.clone(),
                attrs,
            }
        };
        for o in self.map.objects.iter().filter(|o| o.id == self.map.ego) {
            objects.push(fixed(o));
        }
        for a in &self.map.arrays {
            // A stale array still says which objects there were: their attributes are
            // missing, so verdicts about them are unknown rather than false.
            let Some((held, stale)) = self.pick(&a.topic, at) else {
                continue;
            };
            let elements = match get(&held.value, &a.elements) {
                Some(Value::Sequence(xs) | Value::Array(xs)) => xs.as_slice(),
                _ => &[],
            };
            for e in elements {
                let Some(raw) = get(e, &a.id).and_then(|v| self.element_id(v)) else {
                    continue;
                };
                let id = a
                    .names
                    .get(&raw)
                    .or_else(|| self.bag_names.get(&raw))
                    .cloned()
                    .unwrap_or_else(|| format!("{}{raw}", a.id_prefix));
                let attrs = if stale {
                    Vec::new()
                } else {
                    a.sources.iter().filter_map(|s| self.read(s, e)).collect()
                };
                objects.push(Object {
                    id,
                    class: a.class.clone(),
                    attrs,
                });
            }
        }
        for o in self.map.objects.iter().filter(|o| o.id != self.map.ego) {
            objects.push(fixed(o));
        }
        Frame {
            t: self.time(ns),
            ego: self.map.ego.clone(),
            objects,
        }
    }
}

/// `header.stamp` in nanoseconds, when the message has one.
fn stamp(v: &Value) -> Option<u64> {
    let sec = number(get(v, "header.stamp.sec")?)?;
    let nsec = number(get(v, "header.stamp.nanosec")?)?;
    (sec >= 0.0).then(|| sec as u64 * 1_000_000_000 + nsec as u64)
}

impl BagSource {
    /// At the end of the bag: a trigger topic that never appeared is an error (no frame
    /// could be cut); any other mapped topic that never appeared is a warning.
    fn unseen_topics(&mut self) -> Result<(), SourceError> {
        let map = self.asm.mapping();
        let trigger = match &map.clock {
            crate::mapping::Clock::Trigger(t) => Some(t.clone()),
            crate::mapping::Clock::Rate(_) => None,
        };
        let mut unseen: Vec<&String> = self.wanted.difference(&self.seen).collect();
        unseen.sort();
        let carried = || {
            let mut topics: Vec<&str> = (self.reader.channels.values())
                .map(|c| c.topic.as_str())
                .collect();
            topics.sort();
            topics.dedup();
            if topics.is_empty() {
                "none".to_string()
            } else {
                topics.join(", ")
            }
        };
        if let Some(t) = trigger.filter(|t| unseen.contains(&t)) {
            return Err(SourceError::Mapping(MappingError {
                file: map.file.clone(),
                at: map.trigger_at,
                message: format!(
                    "the trigger topic `{t}` never appears in {}, so no frame can be cut; the bag carries: {}",
                    self.file,
                    carried()
                ),
            }));
        }
        for t in unseen {
            self.queue.push_back(Item::Warning(format!(
                "{}: mapped topic `{t}` never appears in {}; the signals it feeds are missing (the bag carries: {})",
                map.file,
                self.file,
                carried()
            )));
        }
        Ok(())
    }
}

/// Why a bag cannot be monitored.
#[derive(Debug)]
pub enum SourceError {
    /// The bag cannot be read.
    Bag(BagError),
    /// The mapping does not fit the bag's schemas.
    Mapping(MappingError),
}

impl std::fmt::Display for SourceError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            SourceError::Bag(e) => write!(f, "{e}"),
            SourceError::Mapping(e) => write!(f, "{e}"),
        }
    }
}

impl std::error::Error for SourceError {}

impl From<BagError> for SourceError {
    fn from(e: BagError) -> SourceError {
        SourceError::Bag(e)
    }
}

/// Frames from a recorded bag through a mapping.
pub struct BagSource {
    reader: BagReader,
    asm: Assembler,
    wanted: HashSet<String>,
    /// Mapped topics that have had a message.
    seen: HashSet<String>,
    checked: HashSet<u16>,
    queue: VecDeque<Item>,
    frames: Vec<Frame>,
    done: bool,
    file: String,
}

impl BagSource {
    /// Open a bag (a file or a rosbag2 directory) to be read through `mapping`.
    pub fn open(path: &Path, mapping: RosMapping) -> Result<BagSource, SourceError> {
        let reader = BagReader::open(path)?;
        Ok(BagSource {
            reader,
            wanted: mapping.topics().into_iter().collect(),
            seen: HashSet::new(),
            asm: Assembler::new(mapping),
            checked: HashSet::new(),
            queue: VecDeque::new(),
            frames: Vec::new(),
            done: false,
            file: path.display().to_string(),
        })
    }

    /// The next frame or bad message; `None` at the end of the bag.
    pub fn next_item(&mut self) -> Result<Option<Item>, SourceError> {
        loop {
            if let Some(item) = self.queue.pop_front() {
                return Ok(Some(item));
            }
            if self.done {
                return Ok(None);
            }
            let Some(m) = self.reader.next_message()? else {
                self.asm.finish(&mut self.frames);
                self.queue.extend(self.frames.drain(..).map(Item::Frame));
                self.done = true;
                self.unseen_topics()?;
                continue;
            };
            let Some(ch) = self.reader.channels.get(&m.channel) else {
                self.queue.push_back(Item::Bad {
                    t: Some(self.asm.time(m.log_time)),
                    field: String::new(),
                    message: format!("{}: a message on unknown channel {}", self.file, m.channel),
                });
                continue;
            };
            if !self.wanted.contains(&ch.topic) {
                continue;
            }
            if !self.seen.contains(&ch.topic) {
                self.seen.insert(ch.topic.clone());
            }
            let schema = match &ch.schema {
                Ok(s) => s.clone(),
                Err(why) => {
                    return Err(SourceError::Bag(BagError {
                        file: self.file.clone(),
                        message: format!(
                        "topic `{}` (type `{}`) is mapped, but its messages cannot be read: {why}",
                        ch.topic, ch.type_name
                    ),
                    }))
                }
            };
            if self.checked.insert(m.channel) {
                self.asm
                    .mapping()
                    .check_topic(&ch.topic, &schema)
                    .map_err(SourceError::Mapping)?;
            }
            if self.asm.bag_names.len() != self.reader.names.len() {
                self.asm.bag_names = self.reader.names.clone();
            }
            let topic = ch.topic.clone();
            match schema.decode(&m.data) {
                Ok(v) => {
                    self.asm.message(&topic, m.log_time, v, &mut self.frames);
                    self.queue.extend(self.frames.drain(..).map(Item::Frame));
                }
                Err(e) => self.queue.push_back(Item::Bad {
                    t: Some(self.asm.time(m.log_time)),
                    field: topic,
                    message: e.to_string(),
                }),
            }
        }
    }
}

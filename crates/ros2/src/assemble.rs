//! Frames from messages: each topic's latest value is held; a frame is cut at a fixed
//! rate or at every message of a trigger topic, once every message up to its time has
//! been seen. A value older than its topic's staleness limit is a missing signal, so the
//! monitor's verdicts that need it become unknown.

use std::collections::{BTreeMap, VecDeque};
use std::path::Path;

use tscx_io::MappingError;
use tscx_model::frame::{Frame, Object, Value as FrameValue};

use crate::bag::{BagError, BagReader, Prefetch};
use crate::mapping::{Clock, RosMapping, Source, TimeBase};
use crate::plan::{Cell, Fields, Needs, Plan, STAMP_NANOSEC, STAMP_SEC};
use crate::schema::Value;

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
    value: Fields,
}

/// Where a source's value is in its topic's `Fields`: one slot, or the slots of `x` and
/// `y` for vectors.
#[derive(Debug, Clone, Copy)]
struct Slots {
    topic: usize,
    first: usize,
    y: Option<usize>,
}

/// Where an array's elements and their attributes are in its topic's `Fields`.
#[derive(Debug, Clone)]
struct ArraySlots {
    topic: usize,
    group: usize,
    id: usize,
    sources: Vec<Slots>,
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
    /// The topics the mapping reads, sorted: a topic is its index here.
    topics: Vec<String>,
    /// Per topic: its latest messages.
    latest: Vec<VecDeque<Held>>,
    /// Per topic: its staleness limit, seconds.
    stale: Vec<f64>,
    /// The trigger topic's index.
    trigger: Option<usize>,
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
    /// Per topic: the paths it is read at.
    needs: Vec<Needs>,
    /// Per object, per source: its slots.
    object_slots: Vec<Vec<Slots>>,
    /// Per array: its slots.
    array_slots: Vec<ArraySlots>,
    /// Frames given back, to be written into.
    spare: Vec<Frame>,
    /// Messages no longer held, to be decoded into.
    spare_fields: Vec<Fields>,
}

fn slots(
    topic: usize,
    n: &mut Needs,
    s: &Source,
    mut at: impl FnMut(&mut Needs, &str) -> usize,
) -> Slots {
    let paths = crate::plan::source_paths(s);
    let first = at(n, &paths[0]);
    let y = paths.get(1).map(|p| at(n, p));
    Slots { topic, first, y }
}

impl Assembler {
    /// An assembler of frames through `map`.
    pub fn new(map: RosMapping) -> Assembler {
        let period = match map.clock {
            Clock::Rate(r) => (1e9 / r).round() as u64,
            Clock::Trigger(_) => 0,
        };
        let aligned = matches!(map.clock, Clock::Trigger(_)) && map.time == TimeBase::Stamp;
        // `topics()` holds every topic a source, an array or the trigger names.
        let topics = map.topics();
        let ix = |t: &str| topics.binary_search_by(|x| x.as_str().cmp(t)).unwrap_or(0);
        let mut needs = vec![Needs::new(); topics.len()];
        let object_slots = (map.objects.iter())
            .map(|o| {
                (o.sources.iter())
                    .map(|(t, s)| slots(ix(t), &mut needs[ix(t)], s, |n, p| n.top_slot(p)))
                    .collect()
            })
            .collect();
        let array_slots = (map.arrays.iter())
            .map(|a| {
                let topic = ix(&a.topic);
                let n = &mut needs[topic];
                let (group, id) = n.cell_slot(&a.elements, &a.id);
                let sources = (a.sources.iter())
                    .map(|s| slots(topic, n, s, |n, p| n.cell_slot(&a.elements, p).1))
                    .collect();
                ArraySlots {
                    topic,
                    group,
                    id,
                    sources,
                }
            })
            .collect();
        let trigger = match &map.clock {
            Clock::Trigger(t) => Some(ix(t)),
            Clock::Rate(_) => None,
        };
        Assembler {
            latest: vec![VecDeque::new(); topics.len()],
            stale: topics.iter().map(|t| map.stale_after(t)).collect(),
            trigger,
            topics,
            needs,
            object_slots,
            array_slots,
            spare: Vec::new(),
            spare_fields: Vec::new(),
            map,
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

    /// A topic's index, when the mapping reads it.
    pub fn topic(&self, name: &str) -> Option<usize> {
        self.topics.binary_search_by(|x| x.as_str().cmp(name)).ok()
    }

    /// The paths a topic is read at.
    pub fn needs(&self, topic: usize) -> Option<&Needs> {
        self.needs.get(topic)
    }

    /// A decoding plan for a topic's schema: `None` when its schema needs the value
    /// tree.
    pub fn plan(&self, topic: usize, schema: &crate::schema::Schema) -> Option<Plan> {
        Plan::compile(schema, self.needs(topic)?).ok()
    }

    /// A message no longer held, for a plan to decode into (`Plan::decode_into`).
    pub fn spare_fields(&mut self) -> Fields {
        self.spare_fields.pop().unwrap_or_default()
    }

    /// Feed one decoded message tree (time in nanoseconds); frames completed before it
    /// are appended to `out`.
    pub fn message(&mut self, topic: &str, ns: u64, v: Value, out: &mut Vec<Frame>) {
        let ix = self.topic(topic);
        let fields = self.tree_fields(ix, &v);
        self.fields(ix, ns, fields, out);
    }

    /// What a topic (its index) reads of a decoded message tree.
    fn tree_fields(&self, topic: Option<usize>, v: &Value) -> Fields {
        match topic.and_then(|i| self.needs.get(i)) {
            Some(n) => Fields::from_value(n, v),
            None => Fields::from_value(&Needs::new(), v),
        }
    }

    /// Feed one message of a topic (its index; `None` for one the mapping does not
    /// read) as its plan decoded it, time in nanoseconds; frames completed before it are
    /// appended to `out`.
    pub fn fields(&mut self, topic: Option<usize>, ns: u64, v: Fields, out: &mut Vec<Frame>) {
        let start = *self.start.get_or_insert(ns);
        if self.next_frame == 0 {
            self.next_frame = start;
        }
        let msg_stamp = stamp(&v);
        let is_trigger = topic.is_some() && topic == self.trigger;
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
        if let Some(held) = topic.and_then(|t| self.latest.get_mut(t)) {
            if held.len() == HISTORY {
                if let Some(old) = held.pop_front() {
                    if self.spare_fields.len() < 8 {
                        self.spare_fields.push(old.value);
                    }
                }
            }
            held.push_back(Held {
                recv: ns,
                stamp: msg_stamp,
                value: v,
            });
        }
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

    fn cut(&mut self, at: Cut) -> Frame {
        let mut f = self.spare.pop().unwrap_or_else(|| Frame {
            t: 0.0,
            ego: String::new(),
            objects: Vec::new(),
        });
        self.frame_into(at, &mut f);
        if let (TimeBase::Stamp, Some(s)) = (self.map.time, at.stamp.or(self.pending_stamp)) {
            // Whole nanoseconds, divided once: the same time as the stamp's decimal.
            f.t = s as f64 / 1e9;
        }
        f
    }

    /// Give back a frame that has been read: the next frame is written into its
    /// allocations.
    pub fn recycle(&mut self, f: Frame) {
        if self.spare.len() < 4 {
            self.spare.push(f);
        }
    }

    /// A topic's message for a frame: with a stamp to align on, the latest stamped at or
    /// before it; otherwise the latest received. `None` when there is none or it is
    /// stale (its age is measured in stamps when aligned, in log time otherwise).
    fn pick(&self, topic: usize, at: Cut) -> Option<(&Held, bool)> {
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
        Some((chosen, age > self.stale[topic]))
    }

    fn fresh(&self, topic: usize, at: Cut) -> Option<&Fields> {
        match self.pick(topic, at)? {
            (h, false) => Some(&h.value),
            (_, true) => None,
        }
    }

    /// A message's value in SI units; one that the mapping's scale takes beyond what a
    /// number holds is missing (its verdicts unknown, the signal named), never infinite.
    fn read(&self, s: &Source, at: Slots, cells: &[Cell]) -> Option<FrameValue> {
        let within = |x: f64| (!x.is_infinite()).then_some(x);
        let v = cells.get(at.first)?;
        let y = || cells.get(at.y?)?.number();
        Some(if s.transform {
            // Into metres in the map frame first: the transform's origin is in metres.
            let x = v.number()? * s.scale;
            let y = y()? * s.scale;
            let (x0, y0, c, sn) = self.map.transform;
            let (dx, dy) = (x - x0, y - y0);
            FrameValue::Vec2(c * dx + sn * dy, -sn * dx + c * dy)
        } else if s.norm {
            let x = v.number()?;
            let y = y()?;
            FrameValue::Num(within(x.hypot(y) * s.scale + s.offset)?)
        } else if s.ty == tscx_model::Type::Bool {
            let b = match (v, s.mask) {
                (Cell::Bool(b), _) => *b,
                (v, Some(m)) => (v.number()? as u64) & m != 0,
                (v, None) => v.number()? != 0.0,
            };
            FrameValue::Bool(b)
        } else {
            FrameValue::Num(within(v.number()? * s.scale + s.offset)?)
        })
    }

    /// The frame of a cut, written into `f`'s allocations: ego, the array elements, the
    /// other objects.
    fn frame_into(&self, at: Cut, f: &mut Frame) {
        f.t = self.time(at.recv);
        f.ego.clone_from(&self.map.ego);
        let mut n = 0;
        let fixed = |o: &crate::mapping::Object, slots: &[Slots], obj: &mut Object| {
            obj.id.clone_from(&o.id);
            obj.class.clone_from(&o.class);
            let mut k = 0;
            for ((_, s), sl) in o.sources.iter().zip(slots) {
                if let Some(v) = (self.fresh(sl.topic, at)).and_then(|m| self.read(s, *sl, &m.top))
                {
                    put_attr(&mut obj.attrs, &mut k, &s.attr, v);
                }
            }
            for (name, v) in &o.constants {
                put_attr(&mut obj.attrs, &mut k, name, *v);
            }
            obj.attrs.truncate(k);
        };
        let objs = || self.map.objects.iter().zip(&self.object_slots);
        for (o, sl) in objs().filter(|(o, _)| o.id == self.map.ego) {
            fixed(o, sl, next_object(&mut f.objects, &mut n));
        }
        let mut digits = [0u8; 24];
        for (a, sl) in self.map.arrays.iter().zip(&self.array_slots) {
            // A stale array still says which objects there were: their attributes are
            // missing, so verdicts about them are unknown rather than false.
            let Some((held, stale)) = self.pick(sl.topic, at) else {
                continue;
            };
            let Some(rows) = held.value.rows.get(sl.group) else {
                continue;
            };
            for e in rows.elements() {
                let raw: &str = match e.get(sl.id) {
                    Some(Cell::Text(s)) => s,
                    Some(v) => match v.number() {
                        Some(x) => {
                            use std::io::Write;
                            let mut c = std::io::Cursor::new(&mut digits[..]);
                            let _ = write!(c, "{}", x as i64);
                            let len = c.position() as usize;
                            std::str::from_utf8(&digits[..len]).unwrap_or("")
                        }
                        None => continue,
                    },
                    None => continue,
                };
                let obj = next_object(&mut f.objects, &mut n);
                match a.names.get(raw).or_else(|| self.bag_names.get(raw)) {
                    Some(name) => obj.id.clone_from(name),
                    None => {
                        obj.id.clear();
                        obj.id.push_str(&a.id_prefix);
                        obj.id.push_str(raw);
                    }
                }
                obj.class.clone_from(&a.class);
                let mut k = 0;
                if !stale {
                    for (s, at) in a.sources.iter().zip(&sl.sources) {
                        if let Some(v) = self.read(s, *at, e) {
                            put_attr(&mut obj.attrs, &mut k, &s.attr, v);
                        }
                    }
                }
                obj.attrs.truncate(k);
            }
        }
        for (o, sl) in objs().filter(|(o, _)| o.id != self.map.ego) {
            fixed(o, sl, next_object(&mut f.objects, &mut n));
        }
        f.objects.truncate(n);
    }
}

/// The `n`th object of a frame being rewritten, added if the frame has fewer.
fn next_object<'f>(objects: &'f mut Vec<Object>, n: &mut usize) -> &'f mut Object {
    if objects.len() == *n {
        objects.push(Object {
            id: String::new(),
            class: String::new(),
            attrs: Vec::new(),
        });
    }
    *n += 1;
    &mut objects[*n - 1]
}

/// Set the `k`th attribute of an object being rewritten, reusing its name's allocation.
fn put_attr(attrs: &mut Vec<(String, FrameValue)>, k: &mut usize, name: &str, v: FrameValue) {
    match attrs.get_mut(*k) {
        Some((n, old)) => {
            n.clear();
            n.push_str(name);
            *old = v;
        }
        None => attrs.push((name.to_string(), v)),
    }
    *k += 1;
}

/// `header.stamp` in nanoseconds, when the message has one.
fn stamp(v: &Fields) -> Option<u64> {
    let sec = v.top.get(STAMP_SEC)?.number()?;
    let nsec = v.top.get(STAMP_NANOSEC)?.number()?;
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
        // The assembler's topics are sorted.
        let unseen: Vec<&String> = (self.asm.topics.iter().zip(&self.seen))
            .filter(|(_, seen)| !**seen)
            .map(|(t, _)| t)
            .collect();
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

/// A channel, as the source reads it.
#[derive(Clone)]
enum Channel {
    /// No channel record came before its message.
    Unknown,
    /// A topic the mapping does not read.
    Ignored,
    /// A mapped topic: its index, name, schema and plan.
    Read {
        topic: usize,
        name: String,
        schema: std::sync::Arc<crate::schema::Schema>,
        plan: Option<Plan>,
    },
}

/// Frames from a recorded bag through a mapping.
pub struct BagSource {
    reader: Prefetch,
    asm: Assembler,
    /// Per topic of the assembler: whether it has had a message.
    seen: Vec<bool>,
    /// Per channel id: what its messages are, once one has come.
    channels: Vec<Option<Channel>>,
    /// The reader's channel generation the cache is of.
    generation: u64,
    queue: VecDeque<Item>,
    frames: Vec<Frame>,
    done: bool,
    file: String,
}

impl BagSource {
    /// Open a bag (a file or a rosbag2 directory) to be read through `mapping`.
    pub fn open(path: &Path, mapping: RosMapping) -> Result<BagSource, SourceError> {
        let reader = Prefetch::spawn(BagReader::open(path)?)?;
        let asm = Assembler::new(mapping);
        Ok(BagSource {
            reader,
            seen: vec![false; asm.topics.len()],
            asm,
            channels: Vec::new(),
            generation: u64::MAX,
            queue: VecDeque::new(),
            frames: Vec::new(),
            done: false,
            file: path.display().to_string(),
        })
    }

    /// Give back a frame that has been read: the next one is written into it.
    pub fn recycle(&mut self, f: Frame) {
        self.asm.recycle(f);
    }

    /// What a channel's messages are to the mapping, worked out on its first message.
    fn channel(&mut self, id: u16) -> Result<(), SourceError> {
        let i = id as usize;
        if self.channels.len() <= i {
            self.channels.resize(i + 1, None);
        }
        if self.channels[i].is_none() {
            let state = match self.reader.channels.get(&id) {
                None => Channel::Unknown,
                Some(ch) => match self.asm.topic(&ch.topic) {
                    None => Channel::Ignored,
                    Some(topic) => {
                        let schema = ch.schema.clone().map_err(|why| {
                            SourceError::Bag(BagError {
                                file: self.file.clone(),
                                message: format!(
                                    "topic `{}` (type `{}`) is mapped, but its messages cannot be read: {why}",
                                    ch.topic, ch.type_name
                                ),
                            })
                        })?;
                        self.asm
                            .mapping()
                            .check_topic(&ch.topic, &schema)
                            .map_err(SourceError::Mapping)?;
                        let plan = self.asm.plan(topic, &schema);
                        Channel::Read {
                            topic,
                            name: ch.topic.clone(),
                            schema,
                            plan,
                        }
                    }
                },
            };
            self.channels[i] = Some(state);
        }
        Ok(())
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
            let Some((id, log_time, _)) = self.reader.next_message()? else {
                self.asm.finish(&mut self.frames);
                self.queue.extend(self.frames.drain(..).map(Item::Frame));
                self.done = true;
                self.unseen_topics()?;
                continue;
            };
            if self.generation != self.reader.generation() {
                // A new channel record, or the next file of the bag: ids mean anew.
                self.generation = self.reader.generation();
                self.channels.clear();
            }
            self.channel(id)?;
            let data = self.reader.payload();
            let (topic, schema, plan, name) =
                match self.channels.get(id as usize).and_then(Option::as_ref) {
                    Some(Channel::Read {
                        topic,
                        schema,
                        plan,
                        name,
                    }) => (*topic, schema, plan, name),
                    Some(Channel::Ignored) => continue,
                    Some(Channel::Unknown) | None => {
                        let t = self.asm.time(log_time);
                        self.queue.push_back(Item::Bad {
                            t: Some(t),
                            field: String::new(),
                            message: format!("{}: a message on unknown channel {id}", self.file),
                        });
                        continue;
                    }
                };
            if let Some(seen) = self.seen.get_mut(topic) {
                *seen = true;
            }
            if self.asm.bag_names.len() != self.reader.names.len() {
                self.asm.bag_names = (*self.reader.names).clone();
            }
            let planned = plan.as_ref().and_then(|p| {
                let mut f = self.asm.spare_fields();
                p.decode_into(data, &mut f).ok().map(|()| f)
            });
            let fields = match planned {
                Some(f) => f,
                // No plan, or the plan refused the payload: the tree decoder says why.
                None => match schema.decode(data) {
                    Ok(v) => self.asm.tree_fields(Some(topic), &v),
                    Err(e) => {
                        self.queue.push_back(Item::Bad {
                            t: Some(self.asm.time(log_time)),
                            field: name.clone(),
                            message: e.to_string(),
                        });
                        continue;
                    }
                },
            };
            self.asm
                .fields(Some(topic), log_time, fields, &mut self.frames);
            self.queue.extend(self.frames.drain(..).map(Item::Frame));
        }
    }
}

//! Live ROS 2 topics over DDS, with no ROS installation (ros2-client and rustdds, pure
//! Rust). Topics follow ROS 2's conventions (`rt/` prefix, `pkg::msg::dds_::Type_`
//! type names); discovery stays on this host unless asked otherwise, like
//! `ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST`.
//!
//! Messages are taken in the order their publishers wrote them (the DDS source
//! timestamp) after a short settling delay, then assembled into frames exactly as from a
//! bag, so that a live run and its recording give the same events.

use std::collections::{BTreeMap, VecDeque};
use std::net::{IpAddr, Ipv4Addr};
use std::sync::Arc;
use std::time::{Duration, Instant};

use ros2_client::{
    Context, MessageTypeName, Name, Node, NodeName, NodeOptions, Publisher, QosProfile,
    Subscription,
};
use rustdds::mio1::{Events, Interest, Poll, Token};
use rustdds::DomainParticipantBuilder;

pub use ros2_client;

use crate::assemble::{Assembler, Item};
use crate::carla;
use crate::mapping::RosMapping;
use crate::schema::{Schema, Value};

use crate::serde_cdr::{Encoded, MessageSeed};

/// Why live ROS 2 cannot be joined, a topic subscribed or published, or a message read;
/// the message names the domain or topic at fault.
#[derive(Debug, Clone, PartialEq)]
pub struct LiveError {
    /// What failed, naming the domain or topic.
    pub message: String,
}

impl std::fmt::Display for LiveError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.message)
    }
}

impl std::error::Error for LiveError {}

impl From<String> for LiveError {
    fn from(message: String) -> LiveError {
        LiveError { message }
    }
}

/// How to join the ROS 2 graph.
#[derive(Debug, Clone)]
pub struct LiveOptions {
    /// `ROS_DOMAIN_ID`.
    pub domain: u16,
    /// Discover and talk on the loopback interface only (the default).
    pub localhost_only: bool,
    /// End after this long without a message (once one has come); `None`: run on.
    pub idle: Option<Duration>,
    /// How long a message waits so that messages written before it, on other topics,
    /// can still arrive and be put before it.
    pub settle: Duration,
}

impl Default for LiveOptions {
    fn default() -> LiveOptions {
        LiveOptions {
            domain: 0,
            localhost_only: true,
            idle: None,
            settle: Duration::from_millis(100),
        }
    }
}

/// A DDS participant for tscx, on the loopback interface unless asked otherwise.
pub fn context(o: &LiveOptions) -> Result<Context, LiveError> {
    let mut b = DomainParticipantBuilder::new(o.domain);
    if o.localhost_only {
        b = b.with_only_networks([IpAddr::V4(Ipv4Addr::LOCALHOST)]);
    }
    let dp = b
        .build()
        .map_err(|e| format!("cannot join DDS domain {}: {e}", o.domain))?;
    Context::from_domain_participant(dp)
        .map_err(|e| format!("cannot start ROS 2: {e}"))
        .map_err(LiveError::from)
}

/// A node whose spinner runs on a thread of its own: it keeps the node's view of the
/// graph (who subscribes to what) and announces the node's own topics.
pub fn node(ctx: &Context, name: &str) -> Result<Node, LiveError> {
    let name = NodeName::new("/", name).map_err(|e| format!("node name `{name}`: {e:?}"))?;
    let mut node = ctx
        .new_node(name, NodeOptions::new().enable_rosout(false))
        .map_err(|e| format!("cannot create the ROS 2 node: {e:?}"))?;
    let spinner = node
        .spinner()
        .map_err(|e| format!("cannot start discovery: {e:?}"))?;
    std::thread::spawn(move || futures::executor::block_on(spinner.spin()));
    Ok(node)
}

/// `/carla/ego_vehicle/odometry` as a ROS 2 name.
fn topic_name(topic: &str) -> Result<Name, String> {
    let (ns, base) = topic
        .rsplit_once('/')
        .ok_or_else(|| format!("topic `{topic}` is not an absolute ROS 2 name"))?;
    let ns = if ns.is_empty() { "/" } else { ns };
    Name::new(ns, base).map_err(|e| format!("topic `{topic}`: {e:?}"))
}

/// `nav_msgs/msg/Odometry` (or `nav_msgs/Odometry`) as a message type name.
fn type_name(ty: &str) -> Result<MessageTypeName, String> {
    let parts: Vec<&str> = ty.split('/').collect();
    match parts.as_slice() {
        [pkg, "msg", name] | [pkg, name] => Ok(MessageTypeName::new(pkg, name)),
        _ => Err(format!("message type `{ty}` is not `package/msg/Type`")),
    }
}

/// Reliable and deep enough that a burst at the start loses nothing.
fn qos() -> QosProfile {
    QosProfile::publisher_default().history(ros2_client::qos::History::KeepLast { depth: 1000 })
}

/// For `/tscx/events`: also kept for subscribers that join late (an HMI started after
/// the monitor still gets the explanations so far), up to the last 1,000.
pub fn events_qos() -> QosProfile {
    qos().durability(ros2_client::qos::Durability::TransientLocal)
}

/// The type and schema of a mapped topic: declared in the mapping (`[topics."T"] type`,
/// with `schema` for a type tscx does not know), or the CARLA bridge's.
pub fn topic_schema(map: &RosMapping, topic: &str) -> Result<(String, Schema), LiveError> {
    let (ty, file) = match map.types.get(topic) {
        Some((ty, file)) => (ty.clone(), file.clone()),
        None => match carla::TOPICS.iter().find(|(t, _)| *t == topic) {
            Some((_, ty)) => (ty.to_string(), None),
            None => {
                return Err(format!(
                    "live topic `{topic}`: give its type in the mapping, `[topics.\"{topic}\"] type = \"pkg/msg/Type\"` (DDS does not carry message definitions)"
                ).into())
            }
        },
    };
    let text = match file {
        Some(f) => std::fs::read_to_string(&f)
            .map_err(|e| format!("topic `{topic}`: cannot read schema `{f}`: {e}"))?,
        None => carla::schema_text(&ty).ok_or_else(|| {
            format!("topic `{topic}`: tscx does not know `{ty}`; give `schema = \"file.msg\"` with its definition and every `MSG:` dependency")
        })?,
    };
    let schema = Schema::parse(&ty, &text).map_err(|e| format!("topic `{topic}`: {e}"))?;
    Ok((ty, schema))
}

/// A message as a subscription holds it. rustdds asks subscription types to be
/// `Deserialize` for polling; tscx always reads them through a schema (`Seed`).
struct Raw(Value);

impl<'de> serde::Deserialize<'de> for Raw {
    fn deserialize<D: serde::Deserializer<'de>>(_: D) -> Result<Raw, D::Error> {
        Err(serde::de::Error::custom(
            "a ROS 2 message is read through its schema",
        ))
    }
}

#[derive(Clone)]
struct Seed(Arc<Schema>);

impl<'de> serde::de::DeserializeSeed<'de> for Seed {
    type Value = Raw;
    fn deserialize<D: serde::Deserializer<'de>>(self, d: D) -> Result<Raw, D::Error> {
        MessageSeed(self.0).deserialize(d).map(Raw)
    }
}

struct Sub {
    topic: String,
    schema: Arc<Schema>,
    sub: Subscription<Raw>,
}

/// A message waiting to be put in order.
struct Waiting {
    written: u64,
    arrived: Instant,
    topic: String,
    value: Value,
}

/// Frames from live topics through a mapping.
pub struct LiveSource {
    _ctx: Context,
    _node: Node,
    subs: Vec<Sub>,
    poll: Poll,
    events: Events,
    waiting: Vec<Waiting>,
    asm: Assembler,
    frames: Vec<tscx_model::frame::Frame>,
    queue: VecDeque<Item>,
    options: LiveOptions,
    last_message: Option<Instant>,
    done: bool,
    /// Text topics published from this participant (`/tscx/events`).
    strings: Strings,
}

impl LiveSource {
    /// Join the ROS 2 graph and subscribe to every topic the mapping reads.
    pub fn open(mapping: RosMapping, options: LiveOptions) -> Result<LiveSource, LiveError> {
        let ctx = context(&options)?;
        let mut node = node(&ctx, "tscx_monitor")?;
        let poll = Poll::new().map_err(|e| e.to_string())?;
        let mut subs = Vec::new();
        for (i, topic) in mapping.topics().into_iter().enumerate() {
            let (ty, schema) = topic_schema(&mapping, &topic)?;
            mapping
                .check_topic(&topic, &schema)
                .map_err(|e| e.to_string())?;
            let t = node
                .create_topic(&topic_name(&topic)?, type_name(&ty)?, &qos())
                .map_err(|e| format!("topic `{topic}`: {e:?}"))?;
            let mut sub = node
                .create_subscription::<Raw>(&t, Some(qos()))
                .map_err(|e| format!("cannot subscribe to `{topic}`: {e:?}"))?;
            poll.registry()
                .register(&mut sub, Token(i), Interest::READABLE)
                .map_err(|e| e.to_string())?;
            subs.push(Sub {
                topic,
                schema: Arc::new(schema),
                sub,
            });
        }
        Ok(LiveSource {
            _ctx: ctx,
            _node: node,
            subs,
            poll,
            events: Events::with_capacity(64),
            waiting: Vec::new(),
            asm: Assembler::new(mapping),
            frames: Vec::new(),
            queue: VecDeque::new(),
            options,
            last_message: None,
            done: false,
            strings: Strings::default(),
        })
    }

    /// Publish text on `topic` (std_msgs/String, reliable, transient-local) from this
    /// source's own participant: one participant per monitor keeps discovery small.
    pub fn string_topic(&mut self, topic: &str) -> Result<(), LiveError> {
        self.strings
            .add(&mut self._node, topic)
            .map_err(LiveError::from)
    }

    /// Publish a string (an event's JSON) on a topic added with `string_topic`.
    pub fn publish_string(&self, topic: &str, text: &str) -> Result<(), LiveError> {
        self.strings.publish(topic, text).map_err(LiveError::from)
    }

    /// Put settled messages, oldest written first, into the assembler.
    fn release(&mut self, all: bool) {
        let now = Instant::now();
        let settle = self.options.settle;
        let mut ready: Vec<Waiting> = Vec::new();
        let mut i = 0;
        while i < self.waiting.len() {
            if all || now.duration_since(self.waiting[i].arrived) >= settle {
                ready.push(self.waiting.swap_remove(i));
            } else {
                i += 1;
            }
        }
        // Never release a message written after one still waiting.
        if let Some(oldest) = self.waiting.iter().map(|w| w.written).min() {
            let (go, keep): (Vec<Waiting>, Vec<Waiting>) =
                ready.into_iter().partition(|w| w.written < oldest);
            self.waiting.extend(keep);
            ready = go;
        }
        ready.sort_by_key(|w| w.written);
        for w in ready {
            self.asm
                .message(&w.topic, w.written, w.value, &mut self.frames);
        }
        self.queue.extend(self.frames.drain(..).map(Item::Frame));
    }

    /// The next frame or bad message; `None` once the topics have been quiet for the
    /// idle time.
    pub fn next_item(&mut self) -> Result<Option<Item>, LiveError> {
        loop {
            if let Some(i) = self.queue.pop_front() {
                return Ok(Some(i));
            }
            if self.done {
                return Ok(None);
            }
            self.release(false);
            if !self.queue.is_empty() {
                continue;
            }
            let quiet = self.last_message.map(|t| t.elapsed());
            if let (Some(idle), Some(q)) = (self.options.idle, quiet) {
                if q >= idle {
                    self.release(true);
                    self.asm.finish(&mut self.frames);
                    self.queue.extend(self.frames.drain(..).map(Item::Frame));
                    self.done = true;
                    continue;
                }
            }
            if self.waiting.is_empty() && quiet.is_some_and(|q| q >= self.options.settle * 2) {
                // A quiet stream: the last trigger frame need not wait for the next one.
                self.asm.flush(&mut self.frames);
                self.queue.extend(self.frames.drain(..).map(Item::Frame));
            }
            self.poll
                .poll(&mut self.events, Some(Duration::from_millis(10)))
                .map_err(|e| format!("waiting for ROS 2 messages: {e}"))?;
            for s in &self.subs {
                loop {
                    match s.sub.take_seed(Seed(s.schema.clone())) {
                        Ok(Some((Raw(value), info))) => {
                            let now = std::time::SystemTime::now()
                                .duration_since(std::time::UNIX_EPOCH)
                                .map_or(0, |d| d.as_nanos() as i64);
                            let written = info.source_timestamp().map_or(now, |t| t.to_nanos());
                            self.waiting.push(Waiting {
                                written: written.max(0) as u64,
                                arrived: Instant::now(),
                                topic: s.topic.clone(),
                                value,
                            });
                            self.last_message = Some(Instant::now());
                        }
                        Ok(None) => break,
                        Err(e) => {
                            self.queue.push_back(Item::Bad {
                                t: None,
                                field: s.topic.clone(),
                                message: format!(
                                    "cannot decode a `{}` message: {e:?}",
                                    s.schema.name
                                ),
                            });
                            self.last_message = Some(Instant::now());
                            break;
                        }
                    }
                }
            }
        }
    }
}

/// `std_msgs/String` topics a participant publishes on (`/tscx/events`): reliable and
/// transient-local.
#[derive(Default)]
struct Strings(BTreeMap<String, Publisher<String>>);

impl Strings {
    fn add(&mut self, node: &mut Node, topic: &str) -> Result<(), String> {
        let t = node
            .create_topic(
                &topic_name(topic)?,
                MessageTypeName::new("std_msgs", "String"),
                &events_qos(),
            )
            .map_err(|e| format!("topic `{topic}`: {e:?}"))?;
        let p = node
            .create_publisher::<String>(&t, Some(events_qos()))
            .map_err(|e| format!("cannot publish `{topic}`: {e:?}"))?;
        self.0.insert(topic.to_string(), p);
        Ok(())
    }

    fn publish(&self, topic: &str, text: &str) -> Result<(), String> {
        let p = self
            .0
            .get(topic)
            .ok_or_else(|| format!("topic `{topic}` was not added"))?;
        p.publish(text.to_string())
            .map_err(|e| format!("publishing on `{topic}`: {e:?}"))
    }
}

/// Publishes messages on topics of known schemas, e.g. the simulator as the bridge.
pub struct LivePublisher {
    _ctx: Context,
    node: Node,
    pubs: BTreeMap<String, (Arc<Schema>, Publisher<Encoded>)>,
    strings: Strings,
}

impl LivePublisher {
    /// A node named `name` in the domain the options give.
    pub fn new(options: &LiveOptions, name: &str) -> Result<LivePublisher, LiveError> {
        let ctx = context(options)?;
        let node = node(&ctx, name)?;
        Ok(LivePublisher {
            _ctx: ctx,
            node,
            pubs: BTreeMap::new(),
            strings: Strings::default(),
        })
    }

    /// Offer a topic of this type, its messages written through `schema`.
    pub fn topic(&mut self, topic: &str, ty: &str, schema: Schema) -> Result<(), LiveError> {
        let t = self
            .node
            .create_topic(&topic_name(topic)?, type_name(ty)?, &qos())
            .map_err(|e| format!("topic `{topic}`: {e:?}"))?;
        let p = self
            .node
            .create_publisher::<Encoded>(&t, Some(qos()))
            .map_err(|e| format!("cannot publish `{topic}`: {e:?}"))?;
        self.pubs.insert(topic.to_string(), (Arc::new(schema), p));
        Ok(())
    }

    /// A `std_msgs/String` topic, e.g. `/tscx/events`.
    pub fn string_topic(&mut self, topic: &str) -> Result<(), LiveError> {
        self.strings
            .add(&mut self.node, topic)
            .map_err(LiveError::from)
    }

    /// Publish a message on a topic added with `topic`.
    pub fn publish(&self, topic: &str, value: &Value) -> Result<(), LiveError> {
        let (schema, p) = self
            .pubs
            .get(topic)
            .ok_or_else(|| format!("topic `{topic}` was not added"))?;
        p.publish(Encoded {
            schema: schema.clone(),
            value: value.clone(),
        })
        .map_err(|e| format!("publishing on `{topic}`: {e}"))
        .map_err(LiveError::from)
    }

    /// Publish a string on a topic added with `string_topic`.
    pub fn publish_string(&self, topic: &str, text: &str) -> Result<(), LiveError> {
        self.strings.publish(topic, text).map_err(LiveError::from)
    }

    /// Wait until `topic` has a subscriber, at most `timeout`; false on timeout. A
    /// subscriber's other topics match at about the same time: a short grace follows.
    pub fn wait_for_subscriber(
        &mut self,
        topic: &str,
        timeout: Duration,
    ) -> Result<bool, LiveError> {
        let (_, p) = self
            .pubs
            .get(topic)
            .ok_or_else(|| format!("topic `{topic}` was not added"))?;
        let start = Instant::now();
        while start.elapsed() < timeout {
            // Matched readers, or failing that readers discovered on the topic.
            if p.get_subscription_count(&self.node) > 0 || self.node.subscription_count(topic) > 0 {
                std::thread::sleep(Duration::from_millis(500));
                return Ok(true);
            }
            std::thread::sleep(Duration::from_millis(20));
        }
        Ok(false)
    }
}

/// The simulator as the CARLA bridge: each frame published on the bridge's topics.
pub struct CarlaPublisher {
    /// The publisher of the bridge's topics.
    pub publisher: LivePublisher,
    schemas: [Schema; 4],
    ids: carla::ActorIds,
}

impl CarlaPublisher {
    /// A publisher of the CARLA bridge's topics.
    pub fn new(options: &LiveOptions) -> Result<CarlaPublisher, LiveError> {
        let mut publisher = LivePublisher::new(options, "tscx_simulator")?;
        let schemas = carla::TOPICS.map(|(_, ty)| carla::schema(ty));
        for ((topic, ty), schema) in carla::TOPICS.iter().zip(schemas.iter()) {
            publisher.topic(topic, ty, schema.clone())?;
        }
        Ok(CarlaPublisher {
            publisher,
            schemas,
            ids: carla::ActorIds::default(),
        })
    }

    /// One frame: odometry first (the trigger), then the objects, status and lights.
    /// Cars get ids 1, 2, … in the order they appear (`carla::ActorIds`).
    pub fn publish(&mut self, f: &tscx_model::frame::Frame) -> Result<(), LiveError> {
        self.ids.observe(f);
        let t_ns = (f.t * 1e9).round().max(0.0) as u64;
        let ids = &self.ids;
        let m = carla::messages(&self.schemas, f, t_ns, &|name| ids.id(name));
        let p = &self.publisher;
        p.publish(carla::ODOMETRY, &m.odometry)?;
        p.publish(carla::OBJECTS, &m.objects)?;
        p.publish(carla::STATUS, &m.status)?;
        p.publish(carla::LIGHTS, &m.lights)
    }
}

/// The actor names `CarlaPublisher` gives the cars of a frame, for
/// `[arrays.vehicles.names]`.
pub fn carla_names(first: &tscx_model::frame::Frame) -> BTreeMap<String, String> {
    let mut ids = carla::ActorIds::default();
    ids.observe(first);
    ids.names()
}

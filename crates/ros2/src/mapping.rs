//! The ROS 2 part of the semantic interface: which topic and field feed which object
//! attribute, the transform from the map frame to the road frame, arrays of objects, and
//! each topic's staleness limit. Checked against the spec when read, and against each
//! topic's schema when the bag or the network names it.

use std::collections::BTreeMap;

use serde::Deserialize;
use tscx_io::mapping::{position, Must};
use tscx_io::MappingError;
use tscx_model::{units, ClassId, Model, Type};

use crate::schema::{Leaf, Schema};

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Spec {
    #[serde(default = "default_ego")]
    ego: String,
    rate: Option<f64>,
    trigger: Option<String>,
    stale_after: Option<f64>,
    time: Option<String>,
    #[serde(default)]
    transform: TransformSpec,
    #[serde(default)]
    objects: BTreeMap<String, ObjSpec>,
    #[serde(default)]
    arrays: BTreeMap<String, ArraySpec>,
    #[serde(default)]
    topics: BTreeMap<String, TopicSpec>,
    #[serde(default)]
    map: Option<tscx_io::road::MapSpec>,
    /// Measurement error bounds for every object (read by [`error_entries`]).
    #[serde(default)]
    errors: BTreeMap<String, toml::Value>,
}

fn default_ego() -> String {
    "ego".into()
}

#[derive(Deserialize, Default, Clone, Copy)]
#[serde(deny_unknown_fields)]
struct TransformSpec {
    #[serde(default)]
    x: f64,
    #[serde(default)]
    y: f64,
    /// Degrees, counter-clockwise: the road's driving direction in the map frame.
    #[serde(default)]
    yaw: f64,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ObjSpec {
    class: String,
    /// How a passenger calls the object ("van").
    #[serde(default)]
    label: Option<String>,
    #[serde(default)]
    attributes: BTreeMap<String, SourceSpec>,
    #[serde(default)]
    constants: BTreeMap<String, toml::Value>,
    #[serde(default)]
    errors: BTreeMap<String, toml::Value>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ArraySpec {
    topic: String,
    elements: String,
    id: String,
    class: String,
    id_prefix: Option<String>,
    /// How a passenger calls each element's object ("truck").
    #[serde(default)]
    label: Option<String>,
    #[serde(default)]
    names: BTreeMap<String, String>,
    #[serde(default)]
    attributes: BTreeMap<String, SourceSpec>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct TopicSpec {
    stale_after: Option<f64>,
    /// The message type, for live topics (`nav_msgs/msg/Odometry`): DDS does not carry
    /// the definition, so it must be a type tscx knows or come with `schema`.
    #[serde(rename = "type")]
    ty: Option<String>,
    /// A file with the type's definition and its dependencies, as rosbag2 stores it.
    schema: Option<String>,
    /// Measurement error bounds of the attributes this topic feeds.
    #[serde(default)]
    errors: BTreeMap<String, toml::Value>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct SourceSpec {
    topic: Option<String>,
    field: String,
    unit: Option<String>,
    scale: Option<f64>,
    offset: Option<f64>,
    /// A boolean from the bits of an integer field: `value & mask != 0`.
    mask: Option<u64>,
    /// The length of a vector field's (x, y): a speed from a velocity.
    #[serde(default)]
    norm: bool,
    /// A point (x, y) in the map frame, taken to the road frame.
    #[serde(default)]
    transform: bool,
}

/// The measurement error bounds a ROS 2 mapping declares, as error model entries in the
/// command line's form with where each is written: `[errors]` for every object,
/// `[objects.ID.errors]` for one object, and `[topics."/name".errors]` for the
/// attributes of the named objects that topic feeds. Entries come general first, then
/// per topic, then per object, so that the more specific override.
pub fn error_entries(
    file: &str,
    text: &str,
) -> Result<Vec<tscx_io::mapping::ErrorEntry>, MappingError> {
    let err = |at: Option<(usize, usize)>, message: String| MappingError {
        file: file.to_string(),
        at,
        message,
    };
    let spec: Spec = toml::from_str(text).map_err(|e| {
        let at = e.span().map(|s| position(text, s.start));
        err(at, e.message().to_string())
    })?;
    let bound = |attr: &str, v: &toml::Value| {
        tscx_io::mapping::bound_text(attr, v).map_err(|m| err(locate(text, "errors", attr), m))
    };
    let mut out = Vec::new();
    for (attr, v) in &spec.errors {
        out.push((
            format!("{attr}={}", bound(attr, v)?),
            locate(text, "errors", attr),
        ));
    }
    for (topic, t) in &spec.topics {
        for (attr, v) in &t.errors {
            let b = bound(attr, v)?;
            // The named objects whose `attr` comes from this topic.
            for (id, o) in &spec.objects {
                let fed = o.attributes.iter().any(|(a, s)| {
                    a.split('.').next() == Some(attr.as_str()) && s.topic.as_deref() == Some(topic)
                });
                if fed {
                    out.push((format!("{id}.{attr}={b}"), locate(text, "errors", attr)));
                }
            }
        }
    }
    for (id, o) in &spec.objects {
        for (attr, v) in &o.errors {
            out.push((
                format!("{id}.{attr}={}", bound(attr, v)?),
                locate(text, "errors", attr),
            ));
        }
    }
    Ok(out)
}

/// How one attribute is read from a message.
#[derive(Debug, Clone)]
pub struct Source {
    /// The attribute (`pos`, `v`).
    pub attr: String,
    /// Its type.
    pub ty: Type,
    /// The field path in the message (`pose.pose.position`).
    pub field: String,
    /// Factor after the unit conversion, the unit's factor included: of the number, or
    /// of both coordinates of a point before the transform (whose origin is in metres).
    pub scale: f64,
    /// Added last, SI units.
    pub offset: f64,
    /// A boolean from these bits of an integer field.
    pub mask: Option<u64>,
    /// The length of a vector field's (x, y).
    pub norm: bool,
    /// A position in the map frame, turned into the road frame.
    pub transform: bool,
    /// Where the attribute is in the mapping file, for messages.
    pub at: Option<(usize, usize)>,
}

/// An object fed by topics.
#[derive(Debug, Clone)]
pub struct Object {
    /// Its id in frames and events.
    pub id: String,
    /// Its class.
    pub class: String,
    /// (topic, source) per mapped attribute.
    pub sources: Vec<(String, Source)>,
    /// Attributes the data lacks, the same in every frame.
    pub constants: Vec<(String, tscx_model::frame::Value)>,
    /// How a passenger calls it (`label = "van"`).
    pub label: Option<String>,
}

/// Objects from the elements of an array field (the bridge's ObjectArray).
#[derive(Debug, Clone)]
pub struct Array {
    /// The array's name in the mapping.
    pub name: String,
    /// The topic.
    pub topic: String,
    /// The field path of the array.
    pub elements: String,
    /// The field of an element that identifies it.
    pub id: String,
    /// Put before an element's id to make its object id.
    pub id_prefix: String,
    /// The class of its objects.
    pub class: String,
    /// Object ids by element id, for cars the user has named.
    pub names: BTreeMap<String, String>,
    /// How each attribute is read from an element.
    pub sources: Vec<Source>,
    /// How a passenger calls its objects (`label = "truck"`).
    pub label: Option<String>,
}

/// How frames are cut from the message stream.
#[derive(Debug, Clone, PartialEq)]
pub enum Clock {
    /// Frames at a fixed rate, each holding the latest value of every topic.
    Rate(f64),
    /// A frame at every message of this topic.
    Trigger(String),
}

/// Where a frame's time stamp comes from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum TimeBase {
    /// Seconds since the first message (log times).
    Relative,
    /// Log times as recorded, in seconds.
    Absolute,
    /// The trigger message's `header.stamp` (the bridge's simulation time); with a fixed
    /// rate, as `Relative`.
    Stamp,
}

/// A resolved ROS 2 mapping.
#[derive(Debug, Clone)]
pub struct RosMapping {
    /// The mapping file.
    pub file: String,
    /// The id of the object bound to ego.
    pub ego: String,
    /// How frames are cut.
    pub clock: Clock,
    /// Where the mapping names its trigger topic, for errors about it.
    pub trigger_at: Option<(usize, usize)>,
    /// Where a frame's time comes from.
    pub time: TimeBase,
    /// Map frame → road frame: (x0, y0, cos, sin).
    pub transform: (f64, f64, f64, f64),
    /// Objects fed by topics.
    pub objects: Vec<Object>,
    /// Objects from arrays.
    pub arrays: Vec<Array>,
    /// Staleness limits by topic, seconds.
    pub stale: BTreeMap<String, f64>,
    /// The limit of the other topics.
    pub default_stale: f64,
    /// Declared message types of topics: (type, schema file).
    pub types: BTreeMap<String, (String, Option<String>)>,
    /// The `[map]` table: the positions are in this OpenDRIVE map's frame.
    pub map: Option<tscx_io::road::MapSpec>,
}

/// Where `needle` first appears after the table header `section`, for messages: the
/// line that sets it as a key (`needle = …`) if there is one, else its first appearance
/// outside a comment, else its first appearance at all, else the header.
fn locate(text: &str, section: &str, needle: &str) -> Option<(usize, usize)> {
    let from = text.find(section).unwrap_or(0);
    let rest = &text[from..];
    let mut key = None;
    let mut uncommented = None;
    let mut start = 0;
    for line in rest.split_inclusive('\n') {
        let code = line.split('#').next().unwrap_or("");
        let indent = line.len() - line.trim_start().len();
        let sets = (line[indent..].strip_prefix(needle))
            .or_else(|| line[indent..].strip_prefix(&format!("\"{needle}\"")))
            .is_some_and(|after| after.trim_start().starts_with('='));
        if sets {
            key = Some(start + indent);
            break;
        }
        if uncommented.is_none() {
            uncommented = code.find(needle).map(|i| start + i);
        }
        start += line.len();
    }
    key.or(uncommented)
        .or_else(|| rest.find(needle))
        .map(|i| position(text, from + i))
        .or_else(|| text.find(section).map(|i| position(text, i)))
}

impl RosMapping {
    /// Parse a mapping file and check it against the spec's object model.
    pub fn parse(file: &str, text: &str, model: &Model) -> Result<RosMapping, MappingError> {
        let err = |at: Option<(usize, usize)>, message: String| MappingError {
            file: file.to_string(),
            at,
            message,
        };
        let spec: Spec = toml::from_str(text).map_err(|e| {
            let at = e.span().map(|s| position(text, s.start));
            err(at, e.message().to_string())
        })?;
        // Every number must be one data can be read with (worded as the CSV mapping does).
        let check = |key: &str, x: Option<f64>, must: Must| match x {
            Some(x) => must
                .check(x)
                .map_err(|m| err(locate(text, "", key), format!("`{key} = {x}` must be {m}"))),
            None => Ok(()),
        };
        check("stale_after", spec.stale_after, Must::PositiveSeconds)?;
        for t in spec.topics.values() {
            check("stale_after", t.stale_after, Must::PositiveSeconds)?;
        }
        let t = spec.transform;
        for (key, x) in [("x", t.x), ("y", t.y), ("yaw", t.yaw)] {
            check(key, Some(x), Must::Finite)?;
        }
        let sources = (spec.objects.values().flat_map(|o| o.attributes.values()))
            .chain(spec.arrays.values().flat_map(|a| a.attributes.values()));
        for src in sources {
            check("scale", src.scale, Must::Finite)?;
            check("offset", src.offset, Must::Finite)?;
        }
        for o in spec.objects.values() {
            for (key, v) in &o.constants {
                if let toml::Value::Float(x) = v {
                    check(key, Some(*x), Must::Finite)?;
                }
            }
        }
        let clock = match (&spec.rate, &spec.trigger) {
            (Some(_), Some(_)) => {
                return Err(err(
                    locate(text, "", "trigger"),
                    "give either `rate` or `trigger`, not both".into(),
                ))
            }
            (Some(r), None) if !(r.is_finite() && *r > 0.0 && *r <= 1000.0) => {
                return Err(err(
                    locate(text, "", "rate"),
                    format!("`rate = {r}` must be between 0 and 1000 frames per second"),
                ))
            }
            (Some(r), None) => Clock::Rate(*r),
            (None, Some(t)) => Clock::Trigger(t.clone()),
            (None, None) => Clock::Rate(20.0),
        };
        let time = match spec.time.as_deref() {
            None | Some("relative") => TimeBase::Relative,
            Some("absolute") => TimeBase::Absolute,
            Some("stamp") => TimeBase::Stamp,
            Some(other) => {
                return Err(err(
                    locate(text, "", "time ="),
                    format!("`time = \"{other}\"`: use \"relative\" (from the first message), \"absolute\" (log times) or \"stamp\" (the trigger message's header.stamp)"),
                ))
            }
        };
        let yaw = spec.transform.yaw.to_radians();
        // Road coordinates of a map point p: R(−yaw)·(p − origin).
        let transform = (spec.transform.x, spec.transform.y, yaw.cos(), yaw.sin());
        let class_of = |name: &str, section: &str| -> Result<ClassId, MappingError> {
            model.class(name).ok_or_else(|| {
                let names: Vec<&str> = model.classes.iter().map(|c| c.name.as_str()).collect();
                err(
                    locate(text, section, name),
                    format!(
                        "class `{name}` is not in the spec (it has {})",
                        names.join(", ")
                    ),
                )
            })
        };
        let source = |class: ClassId,
                      key: &str,
                      s: &SourceSpec,
                      section: &str|
         -> Result<Source, MappingError> {
            let at = locate(text, section, key);
            let c = &model.classes[class.0];
            let attr = c.attrs.iter().find(|a| a.name == key).ok_or_else(|| {
                let names: Vec<&str> = c.attrs.iter().map(|a| a.name.as_str()).collect();
                err(
                    at,
                    format!(
                        "class `{}` has no attribute `{key}` (it has {}); a vec2 attribute is mapped whole, from a point",
                        c.name,
                        names.join(", ")
                    ),
                )
            })?;
            if attr.ty == Type::Vec2 && !s.transform {
                return Err(err(
                    at,
                    format!("`{key}` is a vec2: map it from a point field with `transform = true` (use `[transform]` for the identity)"),
                ));
            }
            if attr.ty == Type::Vec2 && s.offset.is_some() {
                return Err(err(
                    at,
                    format!("`offset` applies to a scalar; `{key}` is a vec2, whose points the transform moves (a vehicle-frame offset such as front bumper → centre is not supported: publish the centre, or map a point that is)"),
                ));
            }
            if attr.ty == Type::Vec2 && s.norm {
                return Err(err(
                    at,
                    format!("`norm` gives a number, the length of a vector's x and y (a speed from a velocity); `{key}` is a vec2, a point the transform takes whole (the length of a position would be its distance from the map's origin, which no attribute means)"),
                ));
            }
            if attr.ty != Type::Vec2 && s.transform {
                return Err(err(
                    at,
                    format!(
                        "`transform` applies to a vec2 attribute; `{key}` is {}",
                        attr.ty.name()
                    ),
                ));
            }
            if s.mask.is_some() && attr.ty != Type::Bool {
                return Err(err(
                    at,
                    format!("`mask` gives a boolean; `{key}` is {}", attr.ty.name()),
                ));
            }
            let factor = match &s.unit {
                None => 1.0,
                Some(u) => units::data_factor(u, attr.ty, attr.unit.as_deref())
                    .map_err(|why| err(at, format!("`{key}`: {why}")))?,
            };
            Ok(Source {
                attr: key.to_string(),
                ty: attr.ty,
                field: s.field.clone(),
                scale: s.scale.unwrap_or(1.0) * factor,
                offset: s.offset.unwrap_or(0.0),
                mask: s.mask,
                norm: s.norm,
                transform: s.transform,
                at,
            })
        };
        let mut objects = Vec::new();
        for (id, o) in &spec.objects {
            let section = format!("[objects.{id}");
            let class = class_of(&o.class, &section)?;
            let mut sources = Vec::new();
            for (key, s) in &o.attributes {
                let Some(topic) = &s.topic else {
                    return Err(err(
                        locate(text, &section, key),
                        format!("`objects.{id}.attributes.{key}` needs a `topic`"),
                    ));
                };
                sources.push((topic.clone(), source(class, key, s, &section)?));
            }
            let mut constants = Vec::new();
            for (key, v) in &o.constants {
                let c = &model.classes[class.0];
                let attr = c.attrs.iter().find(|a| &a.name == key).ok_or_else(|| {
                    err(
                        locate(text, &section, key),
                        format!("class `{}` has no attribute `{key}`", c.name),
                    )
                })?;
                let value = match (attr.ty, v) {
                    (Type::Bool, toml::Value::Boolean(b)) => tscx_model::frame::Value::Bool(*b),
                    (Type::Real | Type::Int, toml::Value::Float(x)) => {
                        tscx_model::frame::Value::Num(*x)
                    }
                    (Type::Real | Type::Int, toml::Value::Integer(x)) => {
                        tscx_model::frame::Value::Num(*x as f64)
                    }
                    _ => {
                        return Err(err(
                            locate(text, &section, key),
                            format!("constant `{key}` must be a {}", attr.ty.name()),
                        ))
                    }
                };
                constants.push((key.clone(), value));
            }
            objects.push(Object {
                id: id.clone(),
                class: o.class.clone(),
                sources,
                constants,
                label: o.label.clone(),
            });
        }
        let mut arrays = Vec::new();
        for (name, a) in &spec.arrays {
            let section = format!("[arrays.{name}");
            let class = class_of(&a.class, &section)?;
            let mut sources = Vec::new();
            for (key, s) in &a.attributes {
                if s.topic.is_some() {
                    return Err(err(
                        locate(text, &section, key),
                        format!("`arrays.{name}.attributes.{key}`: fields of an array element come from the array's topic; leave out `topic`"),
                    ));
                }
                sources.push(source(class, key, s, &section)?);
            }
            arrays.push(Array {
                name: name.clone(),
                topic: a.topic.clone(),
                elements: a.elements.clone(),
                id: a.id.clone(),
                id_prefix: a.id_prefix.clone().unwrap_or_else(|| format!("{name}_")),
                class: a.class.clone(),
                names: a.names.clone(),
                sources,
                label: a.label.clone(),
            });
        }
        if !objects.iter().any(|o| o.id == spec.ego) {
            return Err(err(
                None,
                format!(
                    "no object `{}` for ego: add `[objects.{}]` or set `ego`",
                    spec.ego, spec.ego
                ),
            ));
        }
        let mut stale = BTreeMap::new();
        let mut types = BTreeMap::new();
        for (topic, t) in &spec.topics {
            if let Some(s) = t.stale_after {
                stale.insert(topic.clone(), s);
            }
            if let Some(ty) = &t.ty {
                types.insert(topic.clone(), (ty.clone(), t.schema.clone()));
            }
        }
        Ok(RosMapping {
            file: file.to_string(),
            ego: spec.ego,
            trigger_at: matches!(clock, Clock::Trigger(_))
                .then(|| locate(text, "", "trigger"))
                .flatten(),
            clock,
            time,
            transform,
            objects,
            arrays,
            stale,
            default_stale: spec.stale_after.unwrap_or(f64::INFINITY),
            types,
            map: spec.map,
        })
    }

    /// How a passenger calls an object of the frames, where the mapping says so: an
    /// object's `label`, or its array's for an element's object.
    pub fn label_of(&self, id: &str) -> Option<&str> {
        if let Some(o) = self.objects.iter().find(|o| o.id == id) {
            return o.label.as_deref();
        }
        (self.arrays.iter())
            .find(|a| id.starts_with(&a.id_prefix) || a.names.values().any(|n| n == id))
            .and_then(|a| a.label.as_deref())
    }

    /// Every topic the mapping reads.
    pub fn topics(&self) -> Vec<String> {
        let mut t: Vec<String> = self
            .objects
            .iter()
            .flat_map(|o| o.sources.iter().map(|(t, _)| t.clone()))
            .chain(self.arrays.iter().map(|a| a.topic.clone()))
            .chain(match &self.clock {
                Clock::Trigger(t) => Some(t.clone()),
                Clock::Rate(_) => None,
            })
            .collect();
        t.sort();
        t.dedup();
        t
    }

    /// The staleness limit of a topic, seconds.
    pub fn stale_after(&self, topic: &str) -> f64 {
        self.stale.get(topic).copied().unwrap_or(self.default_stale)
    }

    /// Check every field path of a topic against its schema.
    pub fn check_topic(&self, topic: &str, schema: &Schema) -> Result<(), MappingError> {
        let err = |at, message: String| MappingError {
            file: self.file.clone(),
            at,
            message,
        };
        for o in &self.objects {
            for (t, s) in &o.sources {
                if t == topic {
                    check_source(schema, s).map_err(|m| {
                        err(
                            s.at,
                            format!(
                                "`{}.{}` from `{topic}` ({}): {m}",
                                o.id, s.attr, schema.name
                            ),
                        )
                    })?;
                }
            }
        }
        for a in self.arrays.iter().filter(|a| a.topic == topic) {
            let elem = match schema.leaf(&a.elements) {
                Ok(Leaf::Array(ty)) => ty,
                Ok(other) => {
                    return Err(err(
                        None,
                        format!(
                            "array `{}`: `{}` of {} is {other:?}, not an array of messages",
                            a.name, a.elements, schema.name
                        ),
                    ))
                }
                Err(m) => return Err(err(None, format!("array `{}`: {m}", a.name))),
            };
            let es = schema.element_schema(&elem).ok_or_else(|| {
                err(
                    None,
                    format!("array `{}`: type {elem} is not in the schema", a.name),
                )
            })?;
            match es.leaf(&a.id) {
                Ok(Leaf::Number | Leaf::Text) => {}
                Ok(other) => {
                    return Err(err(
                        None,
                        format!(
                            "array `{}`: id `{}` is {other:?}, not a number or a string",
                            a.name, a.id
                        ),
                    ))
                }
                Err(m) => return Err(err(None, format!("array `{}`, id: {m}", a.name))),
            }
            for s in &a.sources {
                check_source(&es, s).map_err(|m| {
                    err(
                        s.at,
                        format!("array `{}`, `{}` ({elem}): {m}", a.name, s.attr),
                    )
                })?;
            }
        }
        Ok(())
    }
}

fn check_source(schema: &Schema, s: &Source) -> Result<(), String> {
    let leaf = schema.leaf(&s.field).map_err(|e| e.to_string())?;
    let ok = match (&leaf, s.ty) {
        (Leaf::Message(_), Type::Vec2) => s.transform,
        (Leaf::Message(_), Type::Real) => s.norm,
        (Leaf::Number, Type::Real | Type::Int) => !s.norm,
        (Leaf::Number, Type::Bool) => true,
        (Leaf::Bool, Type::Bool) => s.mask.is_none(),
        _ => false,
    };
    if ok {
        Ok(())
    } else {
        Err(format!(
            "field `{}` is {leaf:?}, which does not give a {} attribute{}",
            s.field,
            s.ty.name(),
            match (&leaf, s.ty) {
                (Leaf::Message(_), Type::Real) => " (add `norm = true` for the length of a vector)",
                _ => "",
            }
        ))
    }
}

//! JSON Lines frames (the native contract of docs/frames.md), decoded straight into a
//! [`SlotFrame`]: no intermediate tree, no allocation once the buffers have grown.

use std::fmt;
use std::io::BufRead;

use serde::de::{self, DeserializeSeed, Deserializer, IgnoredAny, MapAccess, SeqAccess, Visitor};
use tscx_model::layout::{Layout, SlotFrame};
use tscx_model::Type;

/// Lines longer than this are refused (and skipped in bounded memory).
pub const MAX_LINE: usize = 1 << 20;

/// A frame that does not fit the contract, naming the field at fault.
#[derive(Clone, Debug, PartialEq)]
pub struct DecodeError {
    /// The field at fault, as a path (`objects[1].pos.x`); empty for the whole line.
    pub field: String,
    /// Why the line is not a frame.
    pub message: String,
    /// The time stamp, when it was read before the error.
    pub t: Option<f64>,
}

impl fmt::Display for DecodeError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.field.is_empty() {
            f.write_str(&self.message)
        } else {
            write!(f, "field `{}`: {}", self.field, self.message)
        }
    }
}

impl std::error::Error for DecodeError {}

#[derive(Clone, Copy, Debug)]
enum Raw {
    Num(f64),
    Bool(bool),
    Vec2(f64, f64),
}

/// Buffers reused from line to line.
#[derive(Default)]
pub struct Decoder {
    id: String,
    class: String,
    ego: String,
    attrs: Vec<(u16, Raw)>,
    error: Option<(String, String)>,
    t: Option<f64>,
    fast: crate::scan::Scratch,
    shape: crate::shape::Shape,
    /// Lines in a row that did not have the shape; a new one is learnt from the first
    /// miss and then at every power of two, so that lines of changing shapes cost little.
    misses: u32,
    by_shape: u64,
}

impl Decoder {
    /// Decode one line into `out`.
    pub fn decode(
        &mut self,
        layout: &Layout,
        line: &str,
        out: &mut SlotFrame,
    ) -> Result<(), DecodeError> {
        // A line of the last shape is read by its values alone; another well-formed line
        // takes the fast path; anything else the full one.
        if self.shape.apply(layout, line, out).is_ok() {
            self.misses = 0;
            self.by_shape += 1;
            return Ok(());
        }
        let learn = self.misses.count_ones() <= 1;
        self.misses = self.misses.saturating_add(1);
        match crate::scan::decode(layout, line, out, &mut self.fast, learn) {
            Ok(true) => {
                self.shape.learn(layout, line, &self.fast.marks, out);
                Ok(())
            }
            Ok(false) => Ok(()),
            Err(_) => self.decode_full(layout, line, out),
        }
    }

    /// How many lines were read by their shape ([`crate::shape`]).
    pub fn read_by_shape(&self) -> u64 {
        self.by_shape
    }

    /// The full decoder: every line, every error named by its field.
    pub fn decode_full(
        &mut self,
        layout: &Layout,
        line: &str,
        out: &mut SlotFrame,
    ) -> Result<(), DecodeError> {
        out.clear(layout);
        self.ego.clear();
        self.ego.push_str("ego");
        self.error = None;
        self.t = None;
        let mut de = serde_json::Deserializer::from_str(line);
        let r = FrameSeed {
            d: self,
            layout,
            out,
        }
        .deserialize(&mut de)
        .and_then(|()| de.end());
        match r {
            Ok(()) => {}
            Err(e) => {
                let (field, message) = self
                    .error
                    .take()
                    .unwrap_or_else(|| (String::new(), format!("not valid JSON: {e}")));
                return Err(DecodeError {
                    field,
                    message,
                    t: self.t,
                });
            }
        }
        let Some(t) = self.t else {
            return Err(DecodeError {
                field: "t".into(),
                message: "missing time stamp".into(),
                t: None,
            });
        };
        out.t = t;
        out.ego = out.find(&self.ego);
        Ok(())
    }
}

struct FrameSeed<'a> {
    d: &'a mut Decoder,
    layout: &'a Layout,
    out: &'a mut SlotFrame,
}

enum TopKey {
    T,
    Ego,
    Objects,
    Other,
}

struct TopKeySeed;

impl<'de> DeserializeSeed<'de> for TopKeySeed {
    type Value = TopKey;
    fn deserialize<D: Deserializer<'de>>(self, d: D) -> Result<TopKey, D::Error> {
        d.deserialize_str(TopKeySeed)
    }
}

impl Visitor<'_> for TopKeySeed {
    type Value = TopKey;
    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str("a key")
    }
    fn visit_str<E: de::Error>(self, v: &str) -> Result<TopKey, E> {
        Ok(match v {
            "t" => TopKey::T,
            "ego" => TopKey::Ego,
            "objects" => TopKey::Objects,
            _ => TopKey::Other,
        })
    }
}

fn fail<E: de::Error>(d: &mut Decoder, field: String, message: impl Into<String>) -> E {
    let message = message.into();
    let e = E::custom(&message);
    d.error = Some((field, message));
    e
}

impl<'de> DeserializeSeed<'de> for FrameSeed<'_> {
    type Value = ();
    fn deserialize<D: Deserializer<'de>>(self, d: D) -> Result<(), D::Error> {
        d.deserialize_map(self)
    }
}

impl<'de> Visitor<'de> for FrameSeed<'_> {
    type Value = ();
    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str("a frame object {\"t\": …, \"objects\": […]}")
    }

    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<(), A::Error> {
        let mut seen_objects = false;
        while let Some(k) = map.next_key_seed(TopKeySeed)? {
            match k {
                TopKey::T => match map.next_value::<f64>() {
                    Ok(t) if t.is_finite() => self.d.t = Some(t),
                    _ => {
                        return Err(fail(
                            self.d,
                            "t".into(),
                            "the time stamp must be a number of seconds",
                        ))
                    }
                },
                TopKey::Ego => match map.next_value_seed(StrSink(&mut self.d.ego)) {
                    Ok(()) => {}
                    Err(_) => {
                        return Err(fail(self.d, "ego".into(), "the ego id must be a string"))
                    }
                },
                TopKey::Objects => {
                    seen_objects = true;
                    map.next_value_seed(ObjectsSeed {
                        d: &mut *self.d,
                        layout: self.layout,
                        out: &mut *self.out,
                    })?;
                }
                TopKey::Other => {
                    map.next_value::<IgnoredAny>()?;
                }
            }
        }
        if !seen_objects {
            return Err(fail(self.d, "objects".into(), "missing list of objects"));
        }
        Ok(())
    }
}

struct ObjectsSeed<'a> {
    d: &'a mut Decoder,
    layout: &'a Layout,
    out: &'a mut SlotFrame,
}

impl<'de> DeserializeSeed<'de> for ObjectsSeed<'_> {
    type Value = ();
    fn deserialize<D: Deserializer<'de>>(self, d: D) -> Result<(), D::Error> {
        d.deserialize_seq(self)
    }
}

impl<'de> Visitor<'de> for ObjectsSeed<'_> {
    type Value = ();
    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str("a list of objects")
    }

    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<(), A::Error> {
        let mut i = 0;
        loop {
            let seed = ObjectSeed {
                d: &mut *self.d,
                layout: self.layout,
                out: &mut *self.out,
                index: i,
            };
            match seq.next_element_seed(seed)? {
                Some(()) => i += 1,
                None => return Ok(()),
            }
        }
    }
}

struct ObjectSeed<'a> {
    d: &'a mut Decoder,
    layout: &'a Layout,
    out: &'a mut SlotFrame,
    index: usize,
}

enum ObjKey {
    Id,
    Class,
    Attr(u16),
    Other,
}

struct ObjKeySeed<'a> {
    layout: &'a Layout,
}

impl<'de> DeserializeSeed<'de> for ObjKeySeed<'_> {
    type Value = ObjKey;
    fn deserialize<D: Deserializer<'de>>(self, d: D) -> Result<ObjKey, D::Error> {
        d.deserialize_str(self)
    }
}

impl Visitor<'_> for ObjKeySeed<'_> {
    type Value = ObjKey;
    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str("a key")
    }
    fn visit_str<E: de::Error>(self, v: &str) -> Result<ObjKey, E> {
        Ok(match v {
            "id" => ObjKey::Id,
            "class" => ObjKey::Class,
            _ => match self.layout.name_id(v) {
                Some(n) => ObjKey::Attr(n),
                // Signals the model does not use are ignored.
                None => ObjKey::Other,
            },
        })
    }
}

/// Appends a JSON string to a buffer without allocating (serde's `Cow<str>` always
/// allocates).
struct StrSink<'a>(&'a mut String);

impl<'de> DeserializeSeed<'de> for StrSink<'_> {
    type Value = ();
    fn deserialize<D: Deserializer<'de>>(self, d: D) -> Result<(), D::Error> {
        d.deserialize_str(self)
    }
}

impl Visitor<'_> for StrSink<'_> {
    type Value = ();
    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str("a string")
    }
    fn visit_str<E: de::Error>(self, v: &str) -> Result<(), E> {
        self.0.clear();
        self.0.push_str(v);
        Ok(())
    }
}

/// The key of a vector component: `x`, `y` or anything else.
struct CompKey;

impl<'de> DeserializeSeed<'de> for CompKey {
    type Value = u8;
    fn deserialize<D: Deserializer<'de>>(self, d: D) -> Result<u8, D::Error> {
        d.deserialize_str(self)
    }
}

impl Visitor<'_> for CompKey {
    type Value = u8;
    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str("a key")
    }
    fn visit_str<E: de::Error>(self, v: &str) -> Result<u8, E> {
        Ok(match v {
            "x" => 0,
            "y" => 1,
            _ => 2,
        })
    }
}

/// An attribute value: a number, a bool, `null` (missing) or `{"x": …, "y": …}`.
struct RawSeed;

impl<'de> DeserializeSeed<'de> for RawSeed {
    type Value = Option<Raw>;
    fn deserialize<D: Deserializer<'de>>(self, d: D) -> Result<Option<Raw>, D::Error> {
        d.deserialize_any(RawSeed)
    }
}

impl<'de> Visitor<'de> for RawSeed {
    type Value = Option<Raw>;
    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str("a number, a bool, null or {\"x\": …, \"y\": …}")
    }
    fn visit_f64<E: de::Error>(self, v: f64) -> Result<Self::Value, E> {
        Ok(Some(Raw::Num(v)))
    }
    fn visit_i64<E: de::Error>(self, v: i64) -> Result<Self::Value, E> {
        Ok(Some(Raw::Num(v as f64)))
    }
    fn visit_u64<E: de::Error>(self, v: u64) -> Result<Self::Value, E> {
        Ok(Some(Raw::Num(v as f64)))
    }
    fn visit_bool<E: de::Error>(self, v: bool) -> Result<Self::Value, E> {
        Ok(Some(Raw::Bool(v)))
    }
    fn visit_unit<E: de::Error>(self) -> Result<Self::Value, E> {
        Ok(None)
    }
    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<Self::Value, A::Error> {
        let (mut x, mut y) = (None, None);
        while let Some(k) = map.next_key_seed(CompKey)? {
            match k {
                0 => x = map.next_value::<Option<f64>>()?,
                1 => y = map.next_value::<Option<f64>>()?,
                _ => {
                    map.next_value::<IgnoredAny>()?;
                }
            }
        }
        // A vector with a missing component is missing as a whole.
        Ok(match (x, y) {
            (Some(x), Some(y)) => Some(Raw::Vec2(x, y)),
            _ => Some(Raw::Vec2(x.unwrap_or(f64::NAN), y.unwrap_or(f64::NAN))),
        })
    }
}

impl<'de> DeserializeSeed<'de> for ObjectSeed<'_> {
    type Value = ();
    fn deserialize<D: Deserializer<'de>>(self, d: D) -> Result<(), D::Error> {
        d.deserialize_map(self)
    }
}

impl<'de> Visitor<'de> for ObjectSeed<'_> {
    type Value = ();
    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str("an object {\"id\": …, \"class\": …}")
    }

    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<(), A::Error> {
        let i = self.index;
        let d = self.d;
        d.id.clear();
        d.class.clear();
        d.attrs.clear();
        let (mut has_id, mut has_class) = (false, false);
        loop {
            let key = map.next_key_seed(ObjKeySeed {
                layout: self.layout,
            })?;
            let Some(key) = key else { break };
            match key {
                ObjKey::Id => match map.next_value_seed(StrSink(&mut d.id)) {
                    Ok(()) => has_id = true,
                    Err(_) => return Err(fail(d, format!("objects[{i}].id"), "must be a string")),
                },
                ObjKey::Class => match map.next_value_seed(StrSink(&mut d.class)) {
                    Ok(()) => has_class = true,
                    Err(_) => {
                        return Err(fail(d, format!("objects[{i}].class"), "must be a string"))
                    }
                },
                ObjKey::Attr(n) => match map.next_value_seed(RawSeed) {
                    Ok(Some(v)) => d.attrs.push((n, v)),
                    Ok(None) => {}
                    Err(_) => {
                        let name = self.layout.name_list[usize::from(n)].clone();
                        return Err(fail(
                            d,
                            format!("objects[{i}].{name}"),
                            "must be a number, a bool, null or {\"x\": …, \"y\": …}",
                        ));
                    }
                },
                ObjKey::Other => {
                    map.next_value::<IgnoredAny>()?;
                }
            }
        }
        if !has_id {
            return Err(fail(d, format!("objects[{i}].id"), "missing object id"));
        }
        if !has_class {
            return Err(fail(d, format!("objects[{i}].class"), "missing class"));
        }
        let Some(class) = self.layout.class(&d.class) else {
            let msg = format!("unknown class `{}` of object `{}`", d.class, d.id);
            return Err(fail(d, format!("objects[{i}].class"), msg));
        };
        let o = match self.out.push_object(self.layout, &d.id, class) {
            Ok(o) => o,
            Err(_) => {
                let msg = format!("duplicate object id `{}`", d.id);
                return Err(fail(d, format!("objects[{i}].id"), msg));
            }
        };
        let cl = &self.layout.classes[class.0];
        for k in 0..d.attrs.len() {
            let (n, v) = d.attrs[k];
            let Some(a) = cl.attr_by_name_id(n) else {
                continue;
            };
            let s = cl.attr_slot[a];
            match (cl.attr_ty[a], v) {
                (Type::Vec2, Raw::Vec2(x, y)) => {
                    self.out.set(o, s, x);
                    self.out.set(o, s + 1, y);
                }
                (Type::Real | Type::Int, Raw::Num(x)) => self.out.set(o, s, x),
                (Type::Bool, Raw::Bool(b)) => self.out.set(o, s, f64::from(u8::from(b))),
                (Type::Bool, Raw::Num(x)) if x == 0.0 || x == 1.0 => self.out.set(o, s, x),
                (ty, _) => {
                    let name = self.layout.name_list[usize::from(n)].clone();
                    let msg = format!("must be a {} for class `{}`", ty.name(), cl.name);
                    return Err(fail(d, format!("objects[{i}].{name}"), msg));
                }
            }
        }
        Ok(())
    }
}

/// One line of input: its number, and its text or why it cannot be read.
pub enum Line<'a> {
    /// A line of text, without its line ending.
    Text(&'a str),
    /// A line longer than the limit, skipped; its length in bytes.
    TooLong(usize),
    /// A line that is not UTF-8.
    NotUtf8,
}

/// Reads lines in bounded memory: a line longer than [`MAX_LINE`] is skipped to its end.
pub struct LineReader<R> {
    inner: R,
    buf: Vec<u8>,
    /// The number of the last line read, from 1.
    pub line_no: u64,
    /// The last line had no final newline (a truncated write).
    pub unterminated: bool,
}

impl<R: BufRead> LineReader<R> {
    /// A reader of `inner`'s lines.
    pub fn new(inner: R) -> LineReader<R> {
        LineReader {
            inner,
            buf: Vec::with_capacity(4096),
            line_no: 0,
            unterminated: false,
        }
    }

    /// The next line, or `None` at the end of the input.
    pub fn next_line(&mut self) -> std::io::Result<Option<Line<'_>>> {
        self.buf.clear();
        let mut skipped = 0usize;
        let mut any = false;
        loop {
            let chunk = match self.inner.fill_buf() {
                Ok(c) => c,
                Err(e) if e.kind() == std::io::ErrorKind::Interrupted => continue,
                Err(e) => return Err(e),
            };
            if chunk.is_empty() {
                self.unterminated = any;
                break;
            }
            any = true;
            let (take, done) = match chunk.iter().position(|&b| b == b'\n') {
                Some(p) => (p, true),
                None => (chunk.len(), false),
            };
            if skipped == 0 && self.buf.len() + take <= MAX_LINE {
                self.buf.extend_from_slice(&chunk[..take]);
            } else {
                skipped += self.buf.len() + take;
                self.buf.clear();
            }
            self.inner.consume(take + usize::from(done));
            if done {
                self.unterminated = false;
                break;
            }
        }
        if !any {
            return Ok(None);
        }
        self.line_no += 1;
        if skipped > 0 {
            return Ok(Some(Line::TooLong(skipped)));
        }
        if self.buf.last() == Some(&b'\r') {
            self.buf.pop();
        }
        // A UTF-8 byte-order mark before the first line is no part of it (editors and
        // spreadsheets write one).
        let text = if self.line_no == 1 {
            self.buf.strip_prefix(b"\xEF\xBB\xBF").unwrap_or(&self.buf)
        } else {
            &self.buf
        };
        match std::str::from_utf8(text) {
            Ok(s) => Ok(Some(Line::Text(s))),
            Err(_) => Ok(Some(Line::NotUtf8)),
        }
    }
}

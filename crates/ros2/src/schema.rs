//! ROS 2 message schemas (`ros2msg`, as rosbag2 stores them: the main definition, then
//! each dependency after a line of `=` and a `MSG: pkg/Type` header), CDR decoding
//! through them, CDR encoding for the bags tscx writes, and field paths.

use std::collections::{BTreeMap, HashMap};

use re_cdr::{BigEndian, CdrReader, CdrWriter, LittleEndian};
pub use re_ros_msg::deserialize::primitive_array::PrimitiveArray;
pub use re_ros_msg::deserialize::Value;
use re_ros_msg::deserialize::{decode_message, TypeResolver};
use re_ros_msg::message_spec::{
    message_package, ArraySize, BuiltInType, ComplexType, MessageSpecification, Type,
};
use re_ros_msg::MessageSchema;

/// `geometry_msgs/msg/Pose` and `geometry_msgs/Pose` are the same type.
fn normalise(name: &str) -> String {
    name.replace("/msg/", "/")
}

/// A parsed schema with every type it depends on.
#[derive(Debug, Clone)]
pub struct Schema {
    /// The message type's name, `nav_msgs/msg/Odometry`.
    pub name: String,
    main: MessageSpecification,
    types: HashMap<String, MessageSpecification>,
}

/// What a field path leads to.
#[derive(Debug, Clone, PartialEq)]
pub enum Leaf {
    /// A number of any width.
    Number,
    /// A boolean.
    Bool,
    /// A string.
    Text,
    /// A message (a point, a vector): its `x` and `y` are read.
    Message(String),
    /// An array of messages.
    Array(String),
    /// An array of numbers or booleans.
    Primitives,
}

impl TypeResolver for Schema {
    fn resolve(
        &self,
        scope: &MessageSpecification,
        ty: &ComplexType,
    ) -> Option<&MessageSpecification> {
        self.lookup_type(scope, ty)
    }
}

/// Why a schema cannot be read, a message decoded or encoded, or a field path followed.
#[derive(Debug, Clone, PartialEq)]
pub enum SchemaError {
    /// The `ros2msg` text of a schema (or one of its dependencies) is not valid.
    Parse(String),
    /// A CDR payload that does not fit its schema.
    Decode(String),
    /// A value that does not fit the schema it is written with.
    Encode(String),
    /// A dotted field path that the message type does not have.
    Path(String),
}

impl std::fmt::Display for SchemaError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            SchemaError::Parse(m)
            | SchemaError::Decode(m)
            | SchemaError::Encode(m)
            | SchemaError::Path(m) => f.write_str(m),
        }
    }
}

impl std::error::Error for SchemaError {}

impl Schema {
    /// A schema from its `ros2msg` text, dependencies after `MSG:` lines.
    pub fn parse(name: &str, text: &str) -> Result<Schema, SchemaError> {
        Schema::parse_text(name, text).map_err(SchemaError::Parse)
    }

    fn parse_text(name: &str, text: &str) -> Result<Schema, String> {
        let parsed = MessageSchema::parse(name, text).map_err(|e| format!("{e:#}"))?;
        let mut types = HashMap::new();
        for d in parsed.dependencies {
            types.insert(normalise(&d.name), d);
        }
        types.insert(normalise(name), parsed.spec.clone());
        let schema = Schema {
            name: name.to_string(),
            main: parsed.spec,
            types,
        };
        schema.check_complete(&schema.main, &mut Vec::new())?;
        Ok(schema)
    }

    /// Every referenced type must be defined: a schema without its `MSG:` dependencies
    /// cannot be decoded, and saying so now beats failing on the first message.
    fn check_complete(
        &self,
        spec: &MessageSpecification,
        seen: &mut Vec<String>,
    ) -> Result<(), String> {
        if seen.contains(&spec.name) {
            return Ok(());
        }
        seen.push(spec.name.clone());
        for f in &spec.fields {
            let mut ty = &f.ty;
            while let Type::Array { ty: inner, .. } = ty {
                ty = inner;
            }
            if let Type::Complex(c) = ty {
                let dep = self.lookup_type(spec, c).ok_or_else(|| {
                    format!(
                        "schema `{}`: field `{}` has type `{}`, which the schema does not define (a `MSG: {}` section is missing)",
                        self.name,
                        f.name,
                        complex_name(spec, c),
                        complex_name(spec, c)
                    )
                })?;
                self.check_complete(dep, seen)?;
            }
        }
        Ok(())
    }

    pub(crate) fn main_spec(&self) -> &MessageSpecification {
        &self.main
    }

    pub(crate) fn resolve_type(
        &self,
        scope: &MessageSpecification,
        ty: &ComplexType,
    ) -> Option<&MessageSpecification> {
        self.lookup_type(scope, ty)
    }

    fn lookup_type(
        &self,
        scope: &MessageSpecification,
        ty: &ComplexType,
    ) -> Option<&MessageSpecification> {
        self.types.get(&normalise(&complex_name(scope, ty)))
    }

    /// Decode a CDR payload: 4 bytes of encapsulation, then the message. Arrays grow
    /// element by element, so a damaged length cannot make the decoder allocate ahead
    /// of what the payload holds.
    pub fn decode(&self, payload: &[u8]) -> Result<Value, SchemaError> {
        self.decode_cdr(payload).map_err(SchemaError::Decode)
    }

    fn decode_cdr(&self, payload: &[u8]) -> Result<Value, String> {
        if payload.len() < 4 {
            return Err(format!(
                "{} bytes are too few for a CDR message",
                payload.len()
            ));
        }
        let body = &payload[4..];
        let seed = crate::serde_cdr::SchemaSeed(self);
        let r = match payload[1] {
            0x01 => re_cdr::from_bytes_with::<_, LittleEndian>(body, seed),
            0x00 => re_cdr::from_bytes_with::<_, BigEndian>(body, seed),
            other => {
                return Err(format!(
                    "CDR encapsulation 0x{:02x}{other:02x} is not plain CDR (only CDR_LE and CDR_BE are read)",
                    payload[0]
                ))
            }
        };
        r.map(|(v, _)| v)
            .map_err(|e| format!("cannot decode {}: {e}", self.name))
    }

    /// The same through re_ros_msg's decoder, which reads the schema directly.
    pub fn decode_direct(&self, payload: &[u8]) -> Result<Value, SchemaError> {
        self.decode_with_re_ros_msg(payload)
            .map_err(SchemaError::Decode)
    }

    fn decode_with_re_ros_msg(&self, payload: &[u8]) -> Result<Value, String> {
        if payload.len() < 4 {
            return Err(format!(
                "{} bytes are too few for a CDR message",
                payload.len()
            ));
        }
        let body = &payload[4..];
        let r = match payload[1] {
            0x01 => decode_message(&mut CdrReader::<LittleEndian>::new(body), &self.main, self),
            0x00 => decode_message(&mut CdrReader::<BigEndian>::new(body), &self.main, self),
            other => {
                return Err(format!(
                    "CDR encapsulation 0x{:02x}{other:02x} is not plain CDR",
                    payload[0]
                ))
            }
        };
        r.map_err(|e| format!("cannot decode {}: {e}", self.name))
    }

    /// A message of this type with every field at its zero (or declared default) value.
    pub fn zero(&self) -> Value {
        self.zero_of(&self.main)
    }

    fn zero_of(&self, spec: &MessageSpecification) -> Value {
        let mut fields = BTreeMap::new();
        for f in &spec.fields {
            fields.insert(f.name.clone(), self.zero_value(spec, &f.ty));
        }
        Value::Message(fields)
    }

    fn zero_value(&self, scope: &MessageSpecification, ty: &Type) -> Value {
        match ty {
            Type::BuiltIn(b) => zero_scalar(b),
            Type::Complex(c) => match self.lookup_type(scope, c) {
                Some(s) if is_enum_like(s) => Value::U8(0),
                Some(s) => self.zero_of(s),
                None => Value::Message(BTreeMap::new()),
            },
            Type::Array { ty, size } => {
                let n = match size {
                    ArraySize::Fixed(n) => *n,
                    _ => 0,
                };
                let fixed = matches!(size, ArraySize::Fixed(_));
                match &**ty {
                    Type::BuiltIn(b) => {
                        let a = zero_array(b, n);
                        if fixed {
                            Value::PrimitiveArray(a)
                        } else {
                            Value::PrimitiveSeq(a)
                        }
                    }
                    inner => {
                        let items = (0..n).map(|_| self.zero_value(scope, inner)).collect();
                        if fixed {
                            Value::Array(items)
                        } else {
                            Value::Sequence(items)
                        }
                    }
                }
            }
        }
    }

    /// Encode a message as little-endian CDR with its encapsulation header.
    pub fn encode(&self, v: &Value) -> Result<Vec<u8>, SchemaError> {
        self.encode_cdr(v).map_err(SchemaError::Encode)
    }

    fn encode_cdr(&self, v: &Value) -> Result<Vec<u8>, String> {
        let mut out = vec![0x00, 0x01, 0x00, 0x00];
        {
            let mut w = CdrWriter::<LittleEndian>::new(&mut out);
            self.encode_message(&mut w, &self.main, v)?;
        }
        Ok(out)
    }

    fn encode_message(
        &self,
        w: &mut CdrWriter<'_, LittleEndian>,
        spec: &MessageSpecification,
        v: &Value,
    ) -> Result<(), String> {
        let Value::Message(fields) = v else {
            return Err(format!("`{}` needs a message value", spec.name));
        };
        for f in &spec.fields {
            let fv = fields
                .get(&f.name)
                .ok_or_else(|| format!("`{}` lacks field `{}`", spec.name, f.name))?;
            self.encode_value(w, spec, &f.ty, fv)
                .map_err(|e| format!("{}.{}: {e}", spec.name, f.name))?;
        }
        Ok(())
    }

    fn encode_value(
        &self,
        w: &mut CdrWriter<'_, LittleEndian>,
        scope: &MessageSpecification,
        ty: &Type,
        v: &Value,
    ) -> Result<(), String> {
        match (ty, v) {
            (Type::BuiltIn(b), v) => encode_scalar(w, b, v),
            (Type::Complex(c), v) => {
                let spec = self
                    .lookup_type(scope, c)
                    .ok_or_else(|| format!("unknown type {}", complex_name(scope, c)))?;
                if is_enum_like(spec) {
                    encode_scalar(w, &BuiltInType::UInt8, v)
                } else {
                    self.encode_message(w, spec, v)
                }
            }
            (Type::Array { ty, size }, v) => {
                let fixed = matches!(size, ArraySize::Fixed(_));
                let len = match v {
                    Value::Array(xs) | Value::Sequence(xs) => xs.len(),
                    Value::PrimitiveArray(a) | Value::PrimitiveSeq(a) => prim_len(a),
                    _ => return Err("an array needs an array value".into()),
                };
                match size {
                    ArraySize::Fixed(n) if *n != len => {
                        return Err(format!("{len} elements for an array of {n}"))
                    }
                    ArraySize::Bounded(n) if len > *n => {
                        return Err(format!("{len} elements for an array of at most {n}"))
                    }
                    _ => {}
                }
                if !fixed {
                    w.write_sequence_length(len);
                }
                match v {
                    Value::Array(xs) | Value::Sequence(xs) => {
                        for x in xs {
                            self.encode_value(w, scope, ty, x)?;
                        }
                        Ok(())
                    }
                    Value::PrimitiveArray(a) | Value::PrimitiveSeq(a) => encode_prims(w, a),
                    _ => Err("an array needs an array value".into()),
                }
            }
        }
    }

    /// What a dotted field path of this message type leads to.
    pub fn leaf(&self, path: &str) -> Result<Leaf, SchemaError> {
        self.leaf_in(&self.main, path).map_err(SchemaError::Path)
    }

    /// The type of the messages of an array field, for paths inside its elements.
    pub fn element_schema(&self, type_name: &str) -> Option<Schema> {
        let spec = self.types.get(&normalise(type_name))?.clone();
        Some(Schema {
            name: type_name.to_string(),
            main: spec,
            types: self.types.clone(),
        })
    }

    fn leaf_in(&self, spec: &MessageSpecification, path: &str) -> Result<Leaf, String> {
        let (head, rest) = match path.split_once('.') {
            Some((h, r)) => (h, Some(r)),
            None => (path, None),
        };
        let field = spec.fields.iter().find(|f| f.name == head).ok_or_else(|| {
            let names: Vec<&str> = spec.fields.iter().map(|f| f.name.as_str()).collect();
            format!(
                "`{}` has no field `{head}` (it has {})",
                spec.name,
                names.join(", ")
            )
        })?;
        match (&field.ty, rest) {
            (Type::BuiltIn(b), None) => Ok(match b {
                BuiltInType::Bool => Leaf::Bool,
                BuiltInType::String(_) | BuiltInType::WString(_) => Leaf::Text,
                _ => Leaf::Number,
            }),
            (Type::Complex(c), rest) => {
                let inner = self
                    .lookup_type(spec, c)
                    .ok_or_else(|| format!("unknown type {}", complex_name(spec, c)))?;
                match rest {
                    None if is_enum_like(inner) => Ok(Leaf::Number),
                    None => Ok(Leaf::Message(inner.name.clone())),
                    Some(r) => self.leaf_in(inner, r),
                }
            }
            (Type::Array { ty, .. }, None) => match &**ty {
                Type::Complex(c) => Ok(Leaf::Array(
                    self.lookup_type(spec, c)
                        .map_or_else(|| complex_name(spec, c), |s| s.name.clone()),
                )),
                _ => Ok(Leaf::Primitives),
            },
            (_, Some(_)) => Err(format!(
                "`{}.{head}` is not a message: the path cannot go on past it",
                spec.name
            )),
        }
    }
}

fn complex_name(scope: &MessageSpecification, c: &ComplexType) -> String {
    match c {
        ComplexType::Absolute { package, name } => format!("{package}/{name}"),
        ComplexType::Relative { name } => match message_package(&scope.name) {
            Some(p) => format!("{p}/{name}"),
            None => name.clone(),
        },
    }
}

/// A type of constants only: an enumeration, one octet on the wire.
pub(crate) fn is_enum_like(s: &MessageSpecification) -> bool {
    s.fields.is_empty() && !s.constants.is_empty()
}

fn zero_scalar(b: &BuiltInType) -> Value {
    match b {
        BuiltInType::Bool => Value::Bool(false),
        BuiltInType::Byte | BuiltInType::Char | BuiltInType::UInt8 => Value::U8(0),
        BuiltInType::Int8 => Value::I8(0),
        BuiltInType::Int16 => Value::I16(0),
        BuiltInType::UInt16 => Value::U16(0),
        BuiltInType::Int32 => Value::I32(0),
        BuiltInType::UInt32 => Value::U32(0),
        BuiltInType::Int64 => Value::I64(0),
        BuiltInType::UInt64 => Value::U64(0),
        BuiltInType::Float32 => Value::F32(0.0),
        BuiltInType::Float64 => Value::F64(0.0),
        BuiltInType::String(_) | BuiltInType::WString(_) => Value::String(String::new()),
    }
}

fn zero_array(b: &BuiltInType, n: usize) -> PrimitiveArray {
    match b {
        BuiltInType::Bool => PrimitiveArray::Bool(vec![false; n]),
        BuiltInType::Byte | BuiltInType::Char | BuiltInType::UInt8 => {
            PrimitiveArray::U8(vec![0; n])
        }
        BuiltInType::Int8 => PrimitiveArray::I8(vec![0; n]),
        BuiltInType::Int16 => PrimitiveArray::I16(vec![0; n]),
        BuiltInType::UInt16 => PrimitiveArray::U16(vec![0; n]),
        BuiltInType::Int32 => PrimitiveArray::I32(vec![0; n]),
        BuiltInType::UInt32 => PrimitiveArray::U32(vec![0; n]),
        BuiltInType::Int64 => PrimitiveArray::I64(vec![0; n]),
        BuiltInType::UInt64 => PrimitiveArray::U64(vec![0; n]),
        BuiltInType::Float32 => PrimitiveArray::F32(vec![0.0; n]),
        BuiltInType::Float64 => PrimitiveArray::F64(vec![0.0; n]),
        BuiltInType::String(_) | BuiltInType::WString(_) => {
            PrimitiveArray::String(vec![String::new(); n])
        }
    }
}

fn prim_len(a: &PrimitiveArray) -> usize {
    match a {
        PrimitiveArray::Bool(v) => v.len(),
        PrimitiveArray::I8(v) => v.len(),
        PrimitiveArray::U8(v) => v.len(),
        PrimitiveArray::I16(v) => v.len(),
        PrimitiveArray::U16(v) => v.len(),
        PrimitiveArray::I32(v) => v.len(),
        PrimitiveArray::U32(v) => v.len(),
        PrimitiveArray::I64(v) => v.len(),
        PrimitiveArray::U64(v) => v.len(),
        PrimitiveArray::F32(v) => v.len(),
        PrimitiveArray::F64(v) => v.len(),
        PrimitiveArray::String(v) => v.len(),
    }
}

/// Every scalar is written with its own alignment (CDR aligns each primitive to its size).
fn encode_scalar(
    w: &mut CdrWriter<'_, LittleEndian>,
    b: &BuiltInType,
    v: &Value,
) -> Result<(), String> {
    let n = number(v);
    let bad = || format!("{v:?} does not fit {b:?}");
    match b {
        BuiltInType::Bool => match v {
            Value::Bool(x) => w.write_bool(*x),
            _ => return Err(bad()),
        },
        BuiltInType::Byte | BuiltInType::Char | BuiltInType::UInt8 => {
            w.write_u8(n.ok_or_else(bad)? as u8)
        }
        BuiltInType::Int8 => w.write_i8(n.ok_or_else(bad)? as i8),
        BuiltInType::Int16 => w.write_i16(n.ok_or_else(bad)? as i16),
        BuiltInType::UInt16 => w.write_u16(n.ok_or_else(bad)? as u16),
        BuiltInType::Int32 => w.write_i32(n.ok_or_else(bad)? as i32),
        BuiltInType::UInt32 => w.write_u32(n.ok_or_else(bad)? as u32),
        BuiltInType::Int64 => w.write_i64(n.ok_or_else(bad)? as i64),
        BuiltInType::UInt64 => w.write_u64(n.ok_or_else(bad)? as u64),
        BuiltInType::Float32 => w.write_f32(n.ok_or_else(bad)? as f32),
        BuiltInType::Float64 => w.write_f64(n.ok_or_else(bad)?),
        BuiltInType::String(_) => match v {
            Value::String(s) => w.write_string(s),
            _ => return Err(bad()),
        },
        BuiltInType::WString(_) => return Err("wstring is not written".into()),
    }
    Ok(())
}

fn encode_prims(w: &mut CdrWriter<'_, LittleEndian>, a: &PrimitiveArray) -> Result<(), String> {
    match a {
        PrimitiveArray::Bool(v) => v.iter().for_each(|x| w.write_bool(*x)),
        PrimitiveArray::I8(v) => v.iter().for_each(|x| w.write_i8(*x)),
        PrimitiveArray::U8(v) => v.iter().for_each(|x| w.write_u8(*x)),
        PrimitiveArray::I16(v) => v.iter().for_each(|x| w.write_i16(*x)),
        PrimitiveArray::U16(v) => v.iter().for_each(|x| w.write_u16(*x)),
        PrimitiveArray::I32(v) => v.iter().for_each(|x| w.write_i32(*x)),
        PrimitiveArray::U32(v) => v.iter().for_each(|x| w.write_u32(*x)),
        PrimitiveArray::I64(v) => v.iter().for_each(|x| w.write_i64(*x)),
        PrimitiveArray::U64(v) => v.iter().for_each(|x| w.write_u64(*x)),
        PrimitiveArray::F32(v) => v.iter().for_each(|x| w.write_f32(*x)),
        PrimitiveArray::F64(v) => v.iter().for_each(|x| w.write_f64(*x)),
        PrimitiveArray::String(v) => v.iter().for_each(|x| w.write_string(x)),
    }
    Ok(())
}

/// A scalar value as a number (booleans are 0 and 1).
pub fn number(v: &Value) -> Option<f64> {
    Some(match v {
        Value::Bool(b) => f64::from(u8::from(*b)),
        Value::I8(x) => f64::from(*x),
        Value::U8(x) => f64::from(*x),
        Value::I16(x) => f64::from(*x),
        Value::U16(x) => f64::from(*x),
        Value::I32(x) => f64::from(*x),
        Value::U32(x) => f64::from(*x),
        Value::I64(x) => *x as f64,
        Value::U64(x) => *x as f64,
        Value::F32(x) => f64::from(*x),
        Value::F64(x) => *x,
        _ => return None,
    })
}

/// The value at a dotted path inside a message.
pub fn get<'v>(v: &'v Value, path: &str) -> Option<&'v Value> {
    let mut cur = v;
    for part in path.split('.') {
        match cur {
            Value::Message(fields) => cur = fields.get(part)?,
            _ => return None,
        }
    }
    Some(cur)
}

/// Set the value at a dotted path inside a message (the path must exist).
pub fn set(v: &mut Value, path: &str, x: Value) -> bool {
    let mut cur = v;
    for part in path.split('.') {
        match cur {
            Value::Message(fields) => match fields.get_mut(part) {
                Some(next) => cur = next,
                None => return false,
            },
            _ => return false,
        }
    }
    *cur = x;
    true
}

//! Messages through serde, driven by a schema: DDS middleware (rustdds) hands a CDR
//! deserializer to a `DeserializeSeed` and takes a `Serialize`, so a schema walked field
//! by field decodes and encodes any message without generated types.

use std::fmt;
use std::sync::Arc;

use re_ros_msg::deserialize::primitive_array::PrimitiveArray;
use re_ros_msg::message_spec::{ArraySize, BuiltInType, MessageSpecification, Type};
use serde::de::{self, DeserializeSeed, SeqAccess, Visitor};
use serde::ser::{self, Serialize, SerializeSeq, SerializeTuple};

use crate::schema::{number, Schema, Value};

/// Decodes one message of a schema's main type.
#[derive(Clone)]
pub struct MessageSeed(pub Arc<Schema>);

impl<'de> DeserializeSeed<'de> for MessageSeed {
    type Value = Value;
    fn deserialize<D: de::Deserializer<'de>>(self, d: D) -> Result<Value, D::Error> {
        SpecSeed {
            schema: &self.0,
            spec: self.0.main_spec(),
        }
        .deserialize(d)
    }
}

/// Decodes one message of a borrowed schema's main type.
#[derive(Clone, Copy)]
pub struct SchemaSeed<'s>(pub &'s Schema);

impl<'de> DeserializeSeed<'de> for SchemaSeed<'_> {
    type Value = Value;
    fn deserialize<D: de::Deserializer<'de>>(self, d: D) -> Result<Value, D::Error> {
        SpecSeed {
            schema: self.0,
            spec: self.0.main_spec(),
        }
        .deserialize(d)
    }
}

struct SpecSeed<'s> {
    schema: &'s Schema,
    spec: &'s MessageSpecification,
}

impl<'de> DeserializeSeed<'de> for SpecSeed<'_> {
    type Value = Value;
    fn deserialize<D: de::Deserializer<'de>>(self, d: D) -> Result<Value, D::Error> {
        let n = self.spec.fields.len();
        d.deserialize_tuple(n, self)
    }
}

impl<'de> Visitor<'de> for SpecSeed<'_> {
    type Value = Value;
    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        write!(f, "a {} message", self.spec.name)
    }
    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Value, A::Error> {
        let mut fields = std::collections::BTreeMap::new();
        for f in &self.spec.fields {
            let v = seq
                .next_element_seed(TypeSeed {
                    schema: self.schema,
                    scope: self.spec,
                    ty: &f.ty,
                })?
                .ok_or_else(|| {
                    de::Error::custom(format!("{} ends before `{}`", self.spec.name, f.name))
                })?;
            fields.insert(f.name.clone(), v);
        }
        Ok(Value::Message(fields))
    }
}

struct TypeSeed<'s> {
    schema: &'s Schema,
    scope: &'s MessageSpecification,
    ty: &'s Type,
}

impl<'de> DeserializeSeed<'de> for TypeSeed<'_> {
    type Value = Value;
    fn deserialize<D: de::Deserializer<'de>>(self, d: D) -> Result<Value, D::Error> {
        match self.ty {
            Type::BuiltIn(b) => match b {
                BuiltInType::Bool => d.deserialize_bool(Scalar),
                BuiltInType::Byte | BuiltInType::Char | BuiltInType::UInt8 => {
                    d.deserialize_u8(Scalar)
                }
                BuiltInType::Int8 => d.deserialize_i8(Scalar),
                BuiltInType::Int16 => d.deserialize_i16(Scalar),
                BuiltInType::UInt16 => d.deserialize_u16(Scalar),
                BuiltInType::Int32 => d.deserialize_i32(Scalar),
                BuiltInType::UInt32 => d.deserialize_u32(Scalar),
                BuiltInType::Int64 => d.deserialize_i64(Scalar),
                BuiltInType::UInt64 => d.deserialize_u64(Scalar),
                BuiltInType::Float32 => d.deserialize_f32(Scalar),
                BuiltInType::Float64 => d.deserialize_f64(Scalar),
                BuiltInType::String(_) => d.deserialize_string(Scalar),
                BuiltInType::WString(_) => Err(de::Error::custom("wstring is not read")),
            },
            Type::Complex(c) => {
                let spec = self
                    .schema
                    .resolve_type(self.scope, c)
                    .ok_or_else(|| de::Error::custom(format!("unknown type {c:?}")))?;
                if spec.fields.is_empty() && !spec.constants.is_empty() {
                    d.deserialize_u8(Scalar)
                } else {
                    SpecSeed {
                        schema: self.schema,
                        spec,
                    }
                    .deserialize(d)
                }
            }
            Type::Array { ty, size } => {
                let v = Elements {
                    schema: self.schema,
                    scope: self.scope,
                    ty,
                    fixed: match size {
                        ArraySize::Fixed(n) => Some(*n),
                        _ => None,
                    },
                };
                match size {
                    ArraySize::Fixed(n) => d.deserialize_tuple(*n, v),
                    _ => d.deserialize_seq(v),
                }
            }
        }
    }
}

struct Elements<'s> {
    schema: &'s Schema,
    scope: &'s MessageSpecification,
    ty: &'s Type,
    fixed: Option<usize>,
}

impl<'de> Visitor<'de> for Elements<'_> {
    type Value = Value;
    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str("an array")
    }
    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Value, A::Error> {
        let mut out = Vec::new();
        loop {
            if self.fixed.is_some_and(|n| out.len() == n) {
                break;
            }
            match seq.next_element_seed(TypeSeed {
                schema: self.schema,
                scope: self.scope,
                ty: self.ty,
            })? {
                Some(v) => out.push(v),
                None => break,
            }
        }
        Ok(if self.fixed.is_some() {
            Value::Array(out)
        } else {
            Value::Sequence(out)
        })
    }
}

struct Scalar;

macro_rules! visit {
    ($($f:ident: $t:ty => $v:ident),*) => {$(
        fn $f<E: de::Error>(self, x: $t) -> Result<Value, E> {
            Ok(Value::$v(x))
        }
    )*};
}

impl Visitor<'_> for Scalar {
    type Value = Value;
    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str("a number, a boolean or a string")
    }
    visit!(visit_bool: bool => Bool, visit_i8: i8 => I8, visit_u8: u8 => U8, visit_i16: i16 => I16,
        visit_u16: u16 => U16, visit_i32: i32 => I32, visit_u32: u32 => U32, visit_i64: i64 => I64,
        visit_u64: u64 => U64, visit_f32: f32 => F32, visit_f64: f64 => F64, visit_string: String => String);
    fn visit_str<E: de::Error>(self, x: &str) -> Result<Value, E> {
        Ok(Value::String(x.trim_end_matches('\0').to_string()))
    }
}

/// A message with its schema, for publishing: serialized field by field.
pub struct Encoded {
    /// The message's type.
    pub schema: Arc<Schema>,
    /// The message.
    pub value: Value,
}

impl Serialize for Encoded {
    fn serialize<S: ser::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        SpecSer {
            schema: &self.schema,
            spec: self.schema.main_spec(),
            value: &self.value,
        }
        .serialize(s)
    }
}

struct SpecSer<'a> {
    schema: &'a Schema,
    spec: &'a MessageSpecification,
    value: &'a Value,
}

impl Serialize for SpecSer<'_> {
    fn serialize<S: ser::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let Value::Message(fields) = self.value else {
            return Err(ser::Error::custom(format!(
                "{} needs a message",
                self.spec.name
            )));
        };
        let mut t = s.serialize_tuple(self.spec.fields.len())?;
        for f in &self.spec.fields {
            let v = fields.get(&f.name).ok_or_else(|| {
                ser::Error::custom(format!("{} lacks `{}`", self.spec.name, f.name))
            })?;
            t.serialize_element(&TypeSer {
                schema: self.schema,
                scope: self.spec,
                ty: &f.ty,
                value: v,
            })?;
        }
        t.end()
    }
}

struct TypeSer<'a> {
    schema: &'a Schema,
    scope: &'a MessageSpecification,
    ty: &'a Type,
    value: &'a Value,
}

/// The elements of a primitive array, as values.
pub fn prim_values(a: &PrimitiveArray) -> Vec<Value> {
    match a {
        PrimitiveArray::Bool(v) => v.iter().map(|x| Value::Bool(*x)).collect(),
        PrimitiveArray::I8(v) => v.iter().map(|x| Value::I8(*x)).collect(),
        PrimitiveArray::U8(v) => v.iter().map(|x| Value::U8(*x)).collect(),
        PrimitiveArray::I16(v) => v.iter().map(|x| Value::I16(*x)).collect(),
        PrimitiveArray::U16(v) => v.iter().map(|x| Value::U16(*x)).collect(),
        PrimitiveArray::I32(v) => v.iter().map(|x| Value::I32(*x)).collect(),
        PrimitiveArray::U32(v) => v.iter().map(|x| Value::U32(*x)).collect(),
        PrimitiveArray::I64(v) => v.iter().map(|x| Value::I64(*x)).collect(),
        PrimitiveArray::U64(v) => v.iter().map(|x| Value::U64(*x)).collect(),
        PrimitiveArray::F32(v) => v.iter().map(|x| Value::F32(*x)).collect(),
        PrimitiveArray::F64(v) => v.iter().map(|x| Value::F64(*x)).collect(),
        PrimitiveArray::String(v) => v.iter().map(|x| Value::String(x.clone())).collect(),
    }
}

impl Serialize for TypeSer<'_> {
    fn serialize<S: ser::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let n = || {
            number(self.value)
                .ok_or_else(|| ser::Error::custom(format!("{:?} is not a number", self.value)))
        };
        match self.ty {
            Type::BuiltIn(b) => match b {
                BuiltInType::Bool => s.serialize_bool(n()? != 0.0),
                BuiltInType::Byte | BuiltInType::Char | BuiltInType::UInt8 => {
                    s.serialize_u8(n()? as u8)
                }
                BuiltInType::Int8 => s.serialize_i8(n()? as i8),
                BuiltInType::Int16 => s.serialize_i16(n()? as i16),
                BuiltInType::UInt16 => s.serialize_u16(n()? as u16),
                BuiltInType::Int32 => s.serialize_i32(n()? as i32),
                BuiltInType::UInt32 => s.serialize_u32(n()? as u32),
                BuiltInType::Int64 => s.serialize_i64(n()? as i64),
                BuiltInType::UInt64 => s.serialize_u64(n()? as u64),
                BuiltInType::Float32 => s.serialize_f32(n()? as f32),
                BuiltInType::Float64 => s.serialize_f64(n()?),
                BuiltInType::String(_) => match self.value {
                    Value::String(x) => s.serialize_str(x),
                    _ => Err(ser::Error::custom("a string field needs a string")),
                },
                BuiltInType::WString(_) => Err(ser::Error::custom("wstring is not written")),
            },
            Type::Complex(c) => {
                let spec = self
                    .schema
                    .resolve_type(self.scope, c)
                    .ok_or_else(|| ser::Error::custom(format!("unknown type {c:?}")))?;
                if spec.fields.is_empty() && !spec.constants.is_empty() {
                    s.serialize_u8(n()? as u8)
                } else {
                    SpecSer {
                        schema: self.schema,
                        spec,
                        value: self.value,
                    }
                    .serialize(s)
                }
            }
            Type::Array { ty, size } => {
                let owned;
                let items: &[Value] = match self.value {
                    Value::Array(xs) | Value::Sequence(xs) => xs,
                    Value::PrimitiveArray(a) | Value::PrimitiveSeq(a) => {
                        owned = prim_values(a);
                        &owned
                    }
                    _ => return Err(ser::Error::custom("an array field needs an array")),
                };
                fn elem<'b>(t: &TypeSer<'b>, ty: &'b Type, v: &'b Value) -> TypeSer<'b> {
                    TypeSer {
                        schema: t.schema,
                        scope: t.scope,
                        ty,
                        value: v,
                    }
                }
                match size {
                    ArraySize::Fixed(_) => {
                        let mut t = s.serialize_tuple(items.len())?;
                        for v in items {
                            t.serialize_element(&elem(self, ty, v))?;
                        }
                        t.end()
                    }
                    _ => {
                        let mut q = s.serialize_seq(Some(items.len()))?;
                        for v in items {
                            q.serialize_element(&elem(self, ty, v))?;
                        }
                        q.end()
                    }
                }
            }
        }
    }
}

//! Concrete traffic situations σ: a time stamp and the valuation ρ of every object's
//! attributes, in the native JSON Lines contract of docs/frames.md.

use std::fmt;

/// An attribute's value in a frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Value {
    /// A real or integer attribute, SI units.
    Num(f64),
    /// A boolean attribute.
    Bool(bool),
    /// A `vec2` attribute: x and y in the road frame.
    Vec2(f64, f64),
}

/// One object of a frame.
#[derive(Clone, Debug, PartialEq)]
pub struct Object {
    /// Its id, unique in the frame; events and bindings name it.
    pub id: String,
    /// Its class, one of the spec's.
    pub class: String,
    /// Attribute values by name; an absent attribute is a missing signal.
    pub attrs: Vec<(String, Value)>,
}

impl Object {
    /// The value of attribute `name`, if the frame gives it.
    pub fn get(&self, name: &str) -> Option<Value> {
        self.attrs.iter().find(|(n, _)| n == name).map(|(_, v)| *v)
    }
}

/// One traffic situation: a time stamp and the value of every object's attributes.
#[derive(Clone, Debug, PartialEq)]
pub struct Frame {
    /// Time stamp, seconds.
    pub t: f64,
    /// The id of the object bound to `ego`.
    pub ego: String,
    /// The frame's objects.
    pub objects: Vec<Object>,
}

/// A frame that does not fit the contract, naming the field at fault.
#[derive(Clone, Debug, PartialEq)]
pub struct FrameError {
    /// A path into the frame, e.g. `objects[1].pos.x`; empty for the whole line.
    pub field: String,
    /// Why the frame does not fit.
    pub message: String,
}

impl fmt::Display for FrameError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.field.is_empty() {
            f.write_str(&self.message)
        } else {
            write!(f, "field `{}`: {}", self.field, self.message)
        }
    }
}

impl std::error::Error for FrameError {}

fn ferr(field: impl Into<String>, message: impl Into<String>) -> FrameError {
    FrameError {
        field: field.into(),
        message: message.into(),
    }
}

impl Frame {
    /// The index of the object with this id.
    pub fn object(&self, id: &str) -> Option<usize> {
        self.objects.iter().position(|o| o.id == id)
    }

    /// Decode one JSON line. Unknown or malformed fields are errors that name the field;
    /// `null` is a missing signal.
    pub fn from_json(line: &str) -> Result<Frame, FrameError> {
        let v: serde_json::Value =
            serde_json::from_str(line).map_err(|e| ferr("", format!("not JSON: {e}")))?;
        let obj = v
            .as_object()
            .ok_or_else(|| ferr("", "a frame is a JSON object"))?;
        let t = obj
            .get("t")
            .ok_or_else(|| ferr("t", "missing time stamp"))?
            .as_f64()
            .filter(|t| t.is_finite())
            .ok_or_else(|| ferr("t", "the time stamp must be a number of seconds"))?;
        let ego = match obj.get("ego") {
            None => "ego".to_string(),
            Some(serde_json::Value::String(s)) => s.clone(),
            Some(_) => return Err(ferr("ego", "the ego id must be a string")),
        };
        let list = obj
            .get("objects")
            .ok_or_else(|| ferr("objects", "missing list of objects"))?
            .as_array()
            .ok_or_else(|| ferr("objects", "must be a list"))?;
        let mut objects: Vec<Object> = Vec::with_capacity(list.len());
        for (i, o) in list.iter().enumerate() {
            let at = |f: &str| format!("objects[{i}].{f}");
            let o = o
                .as_object()
                .ok_or_else(|| ferr(format!("objects[{i}]"), "an object is a JSON object"))?;
            let id = o
                .get("id")
                .and_then(|v| v.as_str())
                .ok_or_else(|| ferr(at("id"), "missing or not a string"))?
                .to_string();
            if objects.iter().any(|p| p.id == id) {
                return Err(ferr(at("id"), format!("duplicate object id `{id}`")));
            }
            let class = o
                .get("class")
                .and_then(|v| v.as_str())
                .ok_or_else(|| ferr(at("class"), "missing or not a string"))?
                .to_string();
            let mut attrs = Vec::new();
            for (k, v) in o {
                if k == "id" || k == "class" {
                    continue;
                }
                let value = match v {
                    serde_json::Value::Null => continue,
                    serde_json::Value::Bool(b) => Value::Bool(*b),
                    serde_json::Value::Number(n) => {
                        Value::Num(n.as_f64().ok_or_else(|| ferr(at(k), "not a number"))?)
                    }
                    serde_json::Value::Object(m) => {
                        let c = |name: &str| {
                            m.get(name).and_then(|x| x.as_f64()).ok_or_else(|| {
                                ferr(format!("{}.{name}", at(k)), "missing or not a number")
                            })
                        };
                        Value::Vec2(c("x")?, c("y")?)
                    }
                    _ => return Err(ferr(at(k), "must be a number, a bool or {\"x\", \"y\"}")),
                };
                attrs.push((k.clone(), value));
            }
            objects.push(Object { id, class, attrs });
        }
        Ok(Frame { t, ego, objects })
    }

    /// Encode in the native contract (the inverse of [`Frame::from_json`]).
    pub fn to_json(&self) -> serde_json::Value {
        let objects: Vec<serde_json::Value> = self
            .objects
            .iter()
            .map(|o| {
                let mut m = serde_json::Map::new();
                m.insert("id".into(), o.id.clone().into());
                m.insert("class".into(), o.class.clone().into());
                for (k, v) in &o.attrs {
                    let j = match v {
                        Value::Num(n) => serde_json::json!(n),
                        Value::Bool(b) => serde_json::json!(b),
                        Value::Vec2(x, y) => serde_json::json!({"x": x, "y": y}),
                    };
                    m.insert(k.clone(), j);
                }
                serde_json::Value::Object(m)
            })
            .collect();
        serde_json::json!({"t": self.t, "ego": self.ego, "objects": objects})
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn decodes_the_design_contract() {
        let f = Frame::from_json(r#"{"t": 12.35, "ego": "ego", "objects": [{"id": "ego", "class": "Car", "pos": {"x": 0.0, "y": -1.75}, "v": 27.8, "indicators_left": true}, {"id": "road", "class": "DoubleLane", "yR": -3.5, "yM": 0.0, "yL": 3.5}]}"#).unwrap();
        assert_eq!(f.t, 12.35);
        assert_eq!(f.objects[0].get("pos"), Some(Value::Vec2(0.0, -1.75)));
        assert_eq!(f.objects[0].get("indicators_left"), Some(Value::Bool(true)));
        assert_eq!(f.objects[1].get("yM"), Some(Value::Num(0.0)));
        assert_eq!(Frame::from_json(&f.to_json().to_string()).unwrap(), f);
    }

    #[test]
    fn errors_name_the_field() {
        let e = Frame::from_json(
            r#"{"t": 1, "objects": [{"id": "a", "class": "Car"}, {"id": "a", "class": "Car"}]}"#,
        )
        .unwrap_err();
        assert_eq!(e.field, "objects[1].id");
        let e = Frame::from_json(
            r#"{"t": 1, "objects": [{"id": "a", "class": "Car", "pos": {"x": 1}}]}"#,
        )
        .unwrap_err();
        assert_eq!(e.field, "objects[0].pos.y");
        let e = Frame::from_json(r#"{"objects": []}"#).unwrap_err();
        assert_eq!(e.field, "t");
        assert!(Frame::from_json("{\"t\": 1,").is_err());
    }
}

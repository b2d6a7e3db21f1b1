//! The semantic interface: a TOML mapping file that says which signal feeds which object
//! attribute, with unit conversion, constants the data lacks, and staleness limits; and
//! the wide CSV source that uses it. The format is documented in `docs/mapping.md`.

use std::collections::BTreeMap;
use std::fmt;

use serde::Deserialize;
use tscx_model::layout::{Layout, SlotFrame};
use tscx_model::{units, Type};

use crate::jsonl::DecodeError;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct FileSpec {
    #[serde(default = "default_time")]
    time: String,
    #[serde(default)]
    time_unit: Option<String>,
    #[serde(default = "default_ego")]
    ego: String,
    #[serde(default)]
    stale_after: Option<f64>,
    #[serde(default)]
    objects: BTreeMap<String, ObjectSpec>,
    #[serde(default)]
    map: Option<crate::road::MapSpec>,
}

fn default_time() -> String {
    "t".into()
}

fn default_ego() -> String {
    "ego".into()
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct ObjectSpec {
    class: String,
    #[serde(default)]
    stale_after: Option<f64>,
    #[serde(default)]
    attributes: BTreeMap<String, SignalSpec>,
    #[serde(default)]
    constants: BTreeMap<String, toml::Value>,
}

#[derive(Debug, Deserialize)]
#[serde(untagged)]
enum SignalSpec {
    Column(String),
    Full(FullSignal),
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct FullSignal {
    column: String,
    #[serde(default)]
    unit: Option<String>,
    #[serde(default)]
    scale: Option<f64>,
    #[serde(default)]
    offset: Option<f64>,
    #[serde(default)]
    stale_after: Option<f64>,
}

/// A mapping that does not fit the spec or the data.
#[derive(Clone, Debug, PartialEq)]
pub struct MappingError {
    pub file: String,
    /// 1-based line and column in the mapping file, when the problem has a place there.
    pub at: Option<(usize, usize)>,
    pub message: String,
}

impl fmt::Display for MappingError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.at {
            Some((l, c)) => write!(f, "{}:{l}:{c}: {}", self.file, self.message),
            None => write!(f, "{}: {}", self.file, self.message),
        }
    }
}

impl std::error::Error for MappingError {}

/// One object attribute component fed by a column.
#[derive(Clone, Debug)]
struct Feed {
    /// Signal name for messages: `ego.pos.x`.
    name: String,
    column: String,
    col: usize,
    obj: usize,
    slot: usize,
    bool_slot: bool,
    scale: f64,
    offset: f64,
    stale_after: f64,
}

#[derive(Clone, Debug)]
struct ObjPlan {
    id: String,
    class: tscx_model::ClassId,
    constants: Vec<(usize, f64)>,
}

/// A resolved mapping: every feed knows its column and its slot.
#[derive(Clone, Debug)]
pub struct Mapping {
    file: String,
    time: String,
    time_scale: f64,
    ego: String,
    objects: Vec<ObjPlan>,
    feeds: Vec<Feed>,
    default_stale: f64,
    /// The `[map]` table, if the positions are in an OpenDRIVE map's frame.
    pub map: Option<crate::road::MapSpec>,
}

/// 1-based line and column of a byte offset in a mapping file's text.
pub fn position(text: &str, offset: usize) -> (usize, usize) {
    // A span that does not fall on a character boundary counts from the start.
    let before = text.get(..offset.min(text.len())).unwrap_or("");
    let line = before.matches('\n').count() + 1;
    let col = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    (line, col)
}

/// Where a key first appears in the mapping text, for messages.
pub fn locate_key(text: &str, key: &str) -> Option<(usize, usize)> {
    locate(text, key)
}

fn locate(text: &str, key: &str) -> Option<(usize, usize)> {
    let quoted = format!("\"{key}\"");
    text.find(&quoted)
        .or_else(|| {
            text.match_indices(key).find_map(|(i, _)| {
                let before = text[..i].chars().next_back();
                let after = text[i + key.len()..].chars().next();
                let boundary =
                    |c: Option<char>| c.is_none_or(|c| !(c.is_alphanumeric() || c == '_'));
                (boundary(before) && boundary(after)).then_some(i)
            })
        })
        .map(|i| position(text, i))
}

impl Mapping {
    /// The objects the mapping declares, with their classes.
    pub fn objects(&self) -> impl Iterator<Item = (&str, tscx_model::ClassId)> {
        self.objects.iter().map(|o| (o.id.as_str(), o.class))
    }

    pub fn file(&self) -> &str {
        &self.file
    }

    /// Parse a mapping file and resolve it against the model's layout.
    pub fn parse(file: &str, text: &str, layout: &Layout) -> Result<Mapping, MappingError> {
        let err = |at: Option<(usize, usize)>, message: String| MappingError {
            file: file.to_string(),
            at,
            message,
        };
        let spec: FileSpec = toml::from_str(text).map_err(|e| {
            let at = e.span().map(|s| position(text, s.start));
            err(at, e.message().trim().to_string())
        })?;
        let time_scale = match spec.time_unit.as_deref() {
            None => 1.0,
            Some(u) => match units::parse(u, None) {
                Ok((f, d)) if d == units::Dim::TIME => f,
                _ => {
                    return Err(err(
                        locate(text, "time_unit"),
                        format!("`time_unit = \"{u}\"` is not a unit of time (s, ms, min, h)"),
                    ))
                }
            },
        };
        let default_stale = spec.stale_after.unwrap_or(f64::INFINITY);
        let mut objects = Vec::new();
        let mut feeds = Vec::new();
        for (oi, (id, o)) in spec.objects.iter().enumerate() {
            let class = layout.class(&o.class).ok_or_else(|| {
                let known: Vec<&str> = layout.classes.iter().map(|c| c.name.as_str()).collect();
                err(
                    locate(text, &o.class),
                    format!(
                        "object `{id}`: the spec has no class `{}` (it has {})",
                        o.class,
                        known.join(", ")
                    ),
                )
            })?;
            let cl = &layout.classes[class.0];
            let slot_of = |key: &str| -> Result<(usize, Type), MappingError> {
                let (attr, comp) = match key.split_once('.') {
                    Some((a, c)) => (a, Some(c)),
                    None => (key, None),
                };
                let a = cl.attr_name.iter().position(|n| n == attr).ok_or_else(|| {
                    err(
                        locate(text, key),
                        format!(
                            "object `{id}`: class `{}` has no attribute `{attr}` (it has {})",
                            cl.name,
                            cl.attr_name.join(", ")
                        ),
                    )
                })?;
                let ty = cl.attr_ty[a];
                match (ty, comp) {
                    (Type::Vec2, Some("x")) => Ok((cl.attr_slot[a], ty)),
                    (Type::Vec2, Some("y")) => Ok((cl.attr_slot[a] + 1, ty)),
                    (Type::Vec2, _) => Err(err(locate(text, key), format!("object `{id}`: `{attr}` is a vec2; map `{attr}.x` and `{attr}.y` separately"))),
                    (_, None) => Ok((cl.attr_slot[a], ty)),
                    (_, Some(c)) => Err(err(locate(text, key), format!("object `{id}`: `{attr}` has no component `{c}`"))),
                }
            };
            let mut constants = Vec::new();
            for (key, v) in &o.constants {
                let (slot, ty) = slot_of(key)?;
                let value = match v {
                    toml::Value::Float(f) => *f,
                    toml::Value::Integer(i) => *i as f64,
                    toml::Value::Boolean(b) if ty == Type::Bool => f64::from(u8::from(*b)),
                    _ => {
                        return Err(err(
                            locate(text, key),
                            format!("object `{id}`: constant `{key}` must be a number"),
                        ))
                    }
                };
                constants.push((slot, value));
            }
            for (key, s) in &o.attributes {
                let (slot, ty) = slot_of(key)?;
                let (column, unit, scale, offset, stale) = match s {
                    SignalSpec::Column(c) => (c.clone(), None, None, None, None),
                    SignalSpec::Full(f) => (
                        f.column.clone(),
                        f.unit.clone(),
                        f.scale,
                        f.offset,
                        f.stale_after,
                    ),
                };
                let unit_factor = match &unit {
                    None => 1.0,
                    Some(u) => {
                        units::parse_written(u)
                            .map_err(|bad| {
                                err(locate(text, u), format!("object `{id}`, `{key}`: {bad}"))
                            })?
                            .0
                    }
                };
                feeds.push(Feed {
                    name: format!("{id}.{key}"),
                    column,
                    col: usize::MAX,
                    obj: oi,
                    slot,
                    bool_slot: ty == Type::Bool,
                    scale: scale.unwrap_or(1.0) * unit_factor,
                    offset: offset.unwrap_or(0.0),
                    stale_after: stale.or(o.stale_after).unwrap_or(default_stale),
                });
            }
            objects.push(ObjPlan {
                id: id.clone(),
                class,
                constants,
            });
        }
        Ok(Mapping {
            file: file.to_string(),
            time: spec.time,
            time_scale,
            ego: spec.ego,
            objects,
            feeds,
            default_stale,
            map: spec.map,
        })
    }
}

/// A wide CSV file read through a mapping, one frame per row.
pub struct CsvSource {
    mapping: Mapping,
    time_col: usize,
    columns: usize,
    /// Last value of each feed and when it was read.
    held: Vec<(f64, f64)>,
    cells: Vec<(usize, usize)>,
    fresh: Vec<Option<f64>>,
}

/// Split a CSV line into cell ranges; quoted cells may hold commas.
fn split_cells(line: &str, out: &mut Vec<(usize, usize)>) {
    out.clear();
    let b = line.as_bytes();
    let mut start = 0;
    let mut quoted = false;
    for (i, &c) in b.iter().enumerate() {
        match c {
            b'"' => quoted = !quoted,
            b',' if !quoted => {
                out.push((start, i));
                start = i + 1;
            }
            _ => {}
        }
    }
    out.push((start, b.len()));
}

fn cell(line: &str, r: (usize, usize)) -> &str {
    line[r.0..r.1].trim().trim_matches('"')
}

impl CsvSource {
    /// Resolve the mapping against the CSV header. Every column the mapping names must be
    /// there; attributes the mapping leaves out are fed by a column `id.attr` when the
    /// header has one.
    pub fn new(
        mut mapping: Mapping,
        header: &str,
        layout: &Layout,
    ) -> Result<CsvSource, MappingError> {
        let mut cells = Vec::new();
        split_cells(header, &mut cells);
        let names: Vec<String> = cells.iter().map(|&r| cell(header, r).to_string()).collect();
        let find = |c: &str| names.iter().position(|n| n == c);
        let time_col = find(&mapping.time).ok_or_else(|| MappingError {
            file: mapping.file.clone(),
            at: None,
            message: format!(
                "the CSV has no time column `{}` (its columns: {})",
                mapping.time,
                names.join(", ")
            ),
        })?;
        // Default feeds: columns named after the object model.
        for (oi, o) in mapping.objects.iter().enumerate() {
            let cl = &layout.classes[o.class.0];
            for (a, name) in cl.attr_name.iter().enumerate() {
                let comps: Vec<(String, usize)> = match cl.attr_ty[a] {
                    Type::Vec2 => vec![
                        (format!("{name}.x"), cl.attr_slot[a]),
                        (format!("{name}.y"), cl.attr_slot[a] + 1),
                    ],
                    _ => vec![(name.clone(), cl.attr_slot[a])],
                };
                for (key, slot) in comps {
                    let column = format!("{}.{key}", o.id);
                    let taken = mapping.feeds.iter().any(|f| f.obj == oi && f.slot == slot)
                        || o.constants.iter().any(|c| c.0 == slot);
                    if !taken && find(&column).is_some() {
                        mapping.feeds.push(Feed {
                            name: column.clone(),
                            column,
                            col: usize::MAX,
                            obj: oi,
                            slot,
                            bool_slot: cl.attr_ty[a] == Type::Bool,
                            scale: 1.0,
                            offset: 0.0,
                            stale_after: mapping.default_stale,
                        });
                    }
                }
            }
        }
        for f in &mut mapping.feeds {
            f.col = find(&f.column).ok_or_else(|| MappingError {
                file: mapping.file.clone(),
                at: None,
                message: format!("the mapping feeds `{}` from column `{}`, which the CSV does not have (its columns: {})", f.name, f.column, names.join(", ")),
            })?;
        }
        let n = mapping.feeds.len();
        Ok(CsvSource {
            mapping,
            time_col,
            columns: names.len(),
            held: vec![(f64::NAN, f64::NEG_INFINITY); n],
            cells,
            fresh: Vec::with_capacity(n),
        })
    }

    /// Read one data row into `out`; `line` is the row's text.
    pub fn row(
        &mut self,
        layout: &Layout,
        line: &str,
        out: &mut SlotFrame,
    ) -> Result<(), DecodeError> {
        split_cells(line, &mut self.cells);
        if self.cells.len() != self.columns {
            return Err(DecodeError {
                field: String::new(),
                message: format!(
                    "expected {} fields, found {}",
                    self.columns,
                    self.cells.len()
                ),
                t: None,
            });
        }
        let t_text = cell(line, self.cells[self.time_col]);
        let t = match t_text.parse::<f64>() {
            Ok(t) if t.is_finite() => t * self.mapping.time_scale,
            _ => {
                return Err(DecodeError {
                    field: self.mapping.time.clone(),
                    message: format!("the time stamp `{t_text}` is not a number"),
                    t: None,
                })
            }
        };
        // Parse every cell before touching the held values: a bad row changes nothing.
        let mut fresh = std::mem::take(&mut self.fresh);
        fresh.clear();
        for f in &self.mapping.feeds {
            let text = cell(line, self.cells[f.col]);
            let v = match text {
                "" => None,
                "nan" | "NaN" | "NA" | "null" => Some(f64::NAN),
                "true" | "True" | "TRUE" => Some(1.0),
                "false" | "False" | "FALSE" => Some(0.0),
                _ => match text.parse::<f64>() {
                    Ok(x) => Some(x),
                    Err(_) => {
                        self.fresh = fresh;
                        return Err(DecodeError {
                            field: f.column.clone(),
                            message: format!("`{text}` is not a number (feeding `{}`)", f.name),
                            t: Some(t),
                        });
                    }
                },
            };
            if f.bool_slot {
                if let Some(x) = v {
                    if !(x.is_nan() || x == 0.0 || x == 1.0) {
                        self.fresh = fresh;
                        return Err(DecodeError {
                            field: f.column.clone(),
                            message: format!(
                                "`{text}` is not a boolean 0/1 (feeding `{}`)",
                                f.name
                            ),
                            t: Some(t),
                        });
                    }
                }
            }
            fresh.push(v);
        }
        out.clear(layout);
        out.t = t;
        for o in &self.mapping.objects {
            let i = out
                .push_object(layout, &o.id, o.class)
                .map_err(|e| DecodeError {
                    field: String::new(),
                    message: e.to_string(),
                    t: Some(t),
                })?;
            for &(slot, v) in &o.constants {
                out.set(i, slot, v);
            }
        }
        for (k, f) in self.mapping.feeds.iter().enumerate() {
            if let Some(v) = fresh[k] {
                let v = if f.bool_slot {
                    v
                } else {
                    v * f.scale + f.offset
                };
                self.held[k] = (v, t);
            }
            let (v, at) = self.held[k];
            // A value older than its staleness limit is missing.
            let v = if t - at > f.stale_after { f64::NAN } else { v };
            out.set(f.obj, f.slot, v);
        }
        self.fresh = fresh;
        out.ego = out.find(&self.mapping.ego);
        Ok(())
    }
}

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
    #[serde(default)]
    own_ship: Option<crate::ship::OwnShipSpec>,
    /// Measurement error bounds (read by [`error_entries`]).
    #[serde(default)]
    errors: BTreeMap<String, toml::Value>,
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
    /// How a passenger calls the object ("van"), for the words of explanations.
    #[serde(default)]
    label: Option<String>,
    #[serde(default)]
    stale_after: Option<f64>,
    #[serde(default)]
    attributes: BTreeMap<String, SignalSpec>,
    #[serde(default)]
    constants: BTreeMap<String, toml::Value>,
    #[serde(default)]
    errors: BTreeMap<String, toml::Value>,
}

/// A signal: a column's name, or a table with the column and how to read it. Read from
/// the TOML value by hand, so that an unknown key in a table is named with the keys
/// allowed (an untagged enum would only say that no variant matched).
#[derive(Debug)]
enum SignalSpec {
    Column(String),
    Full(FullSignal),
}

impl<'de> Deserialize<'de> for SignalSpec {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<SignalSpec, D::Error> {
        use serde::de::Error;
        match toml::Value::deserialize(d)? {
            toml::Value::String(c) => Ok(SignalSpec::Column(c)),
            v @ toml::Value::Table(_) => FullSignal::deserialize(v)
                .map(SignalSpec::Full)
                .map_err(|e| D::Error::custom(e.message().trim())),
            other => Err(D::Error::custom(format!(
                "a signal is a column name or a table with `column`, not {}",
                other.type_str()
            ))),
        }
    }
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
    /// The mapping file.
    pub file: String,
    /// 1-based line and column in the mapping file, when the problem has a place there.
    pub at: Option<(usize, usize)>,
    /// What does not fit.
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

/// What a mapping file reads: columns of a CSV file, or topics of ROS 2 data.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    /// Columns of a wide CSV file (`column = "…"`, or a column's name).
    Csv,
    /// Topics of a bag or of live ROS 2 (`topic = "…"`, `[arrays]`, `[topics]`, `trigger`).
    Ros2,
}

impl Kind {
    /// The kind of a mapping, recognised from its tables: one that names a topic for
    /// any source, or has `[arrays]`, `[topics]` or a `trigger`, reads ROS 2 data;
    /// any other, CSV columns. Refused when the text is no TOML.
    pub fn of(file: &str, text: &str) -> Result<Kind, MappingError> {
        let doc: toml::Table = text.parse().map_err(|e: toml::de::Error| MappingError {
            file: file.to_string(),
            at: e.span().map(|s| position(text, s.start)),
            message: e.message().to_string(),
        })?;
        let names_topic = |v: &toml::Value| v.as_table().is_some_and(|t| t.contains_key("topic"));
        let in_objects = (doc
            .get("objects")
            .and_then(toml::Value::as_table)
            .into_iter())
        .flat_map(|objects| objects.values())
        .filter_map(|o| o.get("attributes").and_then(toml::Value::as_table))
        .any(|attrs| attrs.values().any(names_topic));
        let ros2 = in_objects
            || ["arrays", "topics", "trigger"]
                .iter()
                .any(|k| doc.contains_key(*k));
        Ok(if ros2 { Kind::Ros2 } else { Kind::Csv })
    }
}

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
    /// The `[own_ship]` table, if the positions are latitudes and longitudes.
    pub own_ship: Option<crate::ship::OwnShipSpec>,
    /// Object id → how a passenger calls it (`label = "van"`).
    pub labels: BTreeMap<String, String>,
}

/// A mapping's error bound as the command line writes it: a number (SI units) or a
/// string (`"0.2+2%"`, `"exact"`, `"unreliable"`); else why not. The CSV and the ROS 2
/// mappings read their `errors` tables with it.
pub fn bound_text(attr: &str, v: &toml::Value) -> Result<String, String> {
    match v {
        toml::Value::Float(x) => Ok(x.to_string()),
        toml::Value::Integer(n) => Ok(n.to_string()),
        toml::Value::String(s) => Ok(s.clone()),
        other => Err(format!(
            "error bound `{attr}`: give a number (0.3), or a string (\"0.2+2%\", \"exact\", \"unreliable\"), not {}",
            other.type_str()
        )),
    }
}

/// A mapping file's TOML, or where and why it is not one.
fn read_spec(file: &str, text: &str) -> Result<FileSpec, MappingError> {
    toml::from_str(text).map_err(|e| MappingError {
        file: file.to_string(),
        at: e.span().map(|s| position(text, s.start)),
        message: e.message().trim().to_string(),
    })
}

/// An error bound as `tscx monitor --error` writes it, with its line and column.
pub type ErrorEntry = (String, Option<(usize, usize)>);

/// The measurement error bounds a mapping declares, as error model entries in the
/// command line's form (`pos=0.3`, `van.pos=0.5`) with where each is written: an
/// `[errors]` table bounds an attribute of every object, an `[objects.ID.errors]` table
/// one object's. A bound is a number (SI units) or a string (`"0.2+2%"`, `"exact"`,
/// `"unreliable"`). Entries come in the file's order of tables, every-object first, so
/// that an object's own bound overrides the general one.
pub fn error_entries(file: &str, text: &str) -> Result<Vec<ErrorEntry>, MappingError> {
    let err = |at: Option<(usize, usize)>, message: String| MappingError {
        file: file.to_string(),
        at,
        message,
    };
    let spec = read_spec(file, text)?;
    let bound =
        |attr: &str, v: &toml::Value| bound_text(attr, v).map_err(|m| err(locate(text, attr), m));
    let mut out = Vec::new();
    for (attr, v) in &spec.errors {
        let at = locate_in(text, "errors", attr);
        out.push((format!("{attr}={}", bound(attr, v)?), at));
    }
    for (id, o) in &spec.objects {
        for (attr, v) in &o.errors {
            let at = locate_in(text, &format!("objects.{id}.errors"), attr);
            out.push((format!("{id}.{attr}={}", bound(attr, v)?), at));
        }
    }
    Ok(out)
}

/// Where `key = …` is written in the table `[table]`, else where `key` first appears.
fn locate_in(text: &str, table: &str, key: &str) -> Option<(usize, usize)> {
    let header = format!("[{table}]");
    let mut inside = false;
    let mut offset = 0;
    for line in text.split_inclusive('\n') {
        let t = line.trim();
        if t.starts_with('[') {
            inside = t == header;
        } else if inside {
            let k = t.split('=').next().unwrap_or("").trim().trim_matches('"');
            if k == key && t.contains('=') {
                let col = line.len() - line.trim_start().len();
                return Some(position(text, offset + col));
            }
        }
        offset += line.len();
    }
    locate(text, key)
}

/// What a number in a mapping file must be, so that data can be read with it. The CSV and
/// the ROS 2 mappings check their numbers with it, and so word their refusals alike.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Must {
    /// A staleness limit: a positive, finite number of seconds.
    PositiveSeconds,
    /// A constant, scale or offset: any finite number.
    Finite,
}

impl Must {
    /// `Ok` when `x` is such a number; else what it must be, for the message.
    pub fn check(self, x: f64) -> Result<(), &'static str> {
        match self {
            Must::PositiveSeconds if !(x.is_finite() && x > 0.0) => {
                Err("a positive number of seconds")
            }
            Must::Finite if !x.is_finite() => Err("a finite number"),
            _ => Ok(()),
        }
    }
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
    // Not in a comment: a `#` earlier on the line (mapping values hold no `#`).
    let code = |i: usize| {
        let line = text[..i].rfind('\n').map_or(0, |n| n + 1);
        !text[line..i].contains('#')
    };
    let quoted = format!("\"{key}\"");
    (text
        .match_indices(&quoted)
        .map(|(i, _)| i)
        .find(|&i| code(i)))
    .or_else(|| {
        text.match_indices(key).find_map(|(i, _)| {
            let before = text[..i].chars().next_back();
            let after = text[i + key.len()..].chars().next();
            let boundary = |c: Option<char>| c.is_none_or(|c| !(c.is_alphanumeric() || c == '_'));
            (boundary(before) && boundary(after) && code(i)).then_some(i)
        })
    })
    .map(|i| position(text, i))
}

impl Mapping {
    /// The objects the mapping declares, with their classes.
    pub fn objects(&self) -> impl Iterator<Item = (&str, tscx_model::ClassId)> {
        self.objects.iter().map(|o| (o.id.as_str(), o.class))
    }

    /// The mapping file's name, for messages.
    pub fn file(&self) -> &str {
        &self.file
    }

    /// The object that is the ego vehicle (`ego = "…"`).
    pub fn ego(&self) -> &str {
        &self.ego
    }

    /// Parse a mapping file and resolve it against the model's layout.
    pub fn parse(file: &str, text: &str, layout: &Layout) -> Result<Mapping, MappingError> {
        let err = |at: Option<(usize, usize)>, message: String| MappingError {
            file: file.to_string(),
            at,
            message,
        };
        let spec = read_spec(file, text)?;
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
        // Every number a mapping gives must be one the data can be read with.
        let check = |v: Option<f64>, must: Must, key: &str, what: &str| match v {
            Some(x) => must.check(x).map_err(|m| {
                err(
                    locate(text, key),
                    format!("{what}`{key} = {x}` must be {m}"),
                )
            }),
            None => Ok(()),
        };
        let positive = |v, key: &str, what: &str| check(v, Must::PositiveSeconds, key, what);
        let finite = |v, key: &str, what: &str| check(v, Must::Finite, key, what);
        positive(spec.stale_after, "stale_after", "")?;
        for (id, o) in &spec.objects {
            positive(o.stale_after, "stale_after", &format!("object `{id}`: "))?;
            for (key, s) in &o.attributes {
                if let SignalSpec::Full(f) = s {
                    let what = format!("object `{id}`, `{key}`: ");
                    positive(f.stale_after, "stale_after", &what)?;
                    finite(f.scale, "scale", &what)?;
                    finite(f.offset, "offset", &what)?;
                }
            }
            for (key, v) in &o.constants {
                if let toml::Value::Float(x) = v {
                    finite(Some(*x), key, &format!("object `{id}`: constant "))?;
                }
            }
        }
        if spec.map.is_some() && spec.own_ship.is_some() {
            return Err(err(
                locate(text, "own_ship"),
                "a mapping has either a [map] table (positions on an OpenDRIVE map) or an [own_ship] table (latitudes and longitudes at sea), not both".into(),
            ));
        }
        if !spec.objects.is_empty() && !spec.objects.contains_key(&spec.ego) {
            let names: Vec<&str> = spec.objects.keys().map(String::as_str).collect();
            return Err(err(
                locate(text, "ego").or(Some((1, 1))),
                format!(
                    "`ego = \"{}\"` names no object of the mapping ({})",
                    spec.ego,
                    names.join(", ")
                ),
            ));
        }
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
            let slot_of = |key: &str| -> Result<(usize, Type, Option<&str>), MappingError> {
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
                let unit = cl.attr_unit[a].as_deref();
                match (ty, comp) {
                    (Type::Vec2, Some("x")) => Ok((cl.attr_slot[a], ty, unit)),
                    (Type::Vec2, Some("y")) => Ok((cl.attr_slot[a] + 1, ty, unit)),
                    (Type::Vec2, _) => Err(err(locate(text, key), format!("object `{id}`: `{attr}` is a vec2; map `{attr}.x` and `{attr}.y` separately"))),
                    (_, None) => Ok((cl.attr_slot[a], ty, unit)),
                    (_, Some(c)) => Err(err(locate(text, key), format!("object `{id}`: `{attr}` has no component `{c}`"))),
                }
            };
            let mut constants = Vec::new();
            for (key, v) in &o.constants {
                let (slot, ty, _) = slot_of(key)?;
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
                let (slot, ty, declared) = slot_of(key)?;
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
                    Some(u) => units::data_factor(u, ty, declared).map_err(|why| {
                        err(locate(text, u), format!("object `{id}`, `{key}`: {why}"))
                    })?,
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
        let labels = (spec.objects.iter())
            .filter_map(|(id, o)| o.label.clone().map(|l| (id.clone(), l)))
            .collect();
        Ok(Mapping {
            file: file.to_string(),
            time: spec.time,
            time_scale,
            ego: spec.ego,
            objects,
            feeds,
            default_stale,
            map: spec.map,
            own_ship: spec.own_ship,
            labels,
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
                // One rule for every input: JSON Lines has no infinities and no numbers
                // beyond f64, so neither has CSV (`inf`, `1e999`).
                _ => match text.parse::<f64>() {
                    Ok(x) if x.is_finite() => Some(x),
                    Ok(_) => {
                        self.fresh = fresh;
                        return Err(DecodeError {
                            field: f.column.clone(),
                            message: format!(
                                "`{text}` is not a finite number (feeding `{}`)",
                                f.name
                            ),
                            t: Some(t),
                        });
                    }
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
                    let si = v * f.scale + f.offset;
                    // A finite value the mapping's scale takes beyond what a number
                    // holds is a bad frame, not an infinite signal.
                    if si.is_infinite() && v.is_finite() {
                        return Err(DecodeError {
                            field: f.column.clone(),
                            message: format!(
                                "{v} × {} + {} (the mapping's scale and offset for {}) is beyond what a number holds",
                                f.scale, f.offset, f.name
                            ),
                            t: Some(t),
                        });
                    }
                    si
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

#[cfg(test)]
mod tests {
    use super::*;

    fn layout() -> Layout {
        let text = include_str!("../../../examples/overtaking.tsc");
        let m = tscx_model::load(&tscx_model::SourceFile::new("o.tsc", text)).model;
        Layout::new(&m.expect("the case study loads"))
    }

    /// The error of a mapping made of `objects` (TOML after a `time` line).
    fn refused(body: &str) -> String {
        let text = format!("time = \"t\"\n{body}");
        match Mapping::parse("m.toml", &text, &layout()) {
            Err(e) => e.to_string(),
            Ok(_) => panic!("accepted:\n{text}"),
        }
    }

    const EGO: &str = "[objects.ego]\nclass = \"Car\"\n";

    #[test]
    fn a_unit_must_measure_what_its_attribute_does() {
        let e = refused(&format!(
            "{EGO}[objects.ego.attributes]\nv = {{ column = \"v\", unit = \"m\" }}\n"
        ));
        assert!(
            e.contains("m.toml:5:")
                && e.contains(
                    "`m` measures a length, but the attribute is declared in m/s (a speed)"
                ),
            "{e}"
        );
        let e = refused(&format!("{EGO}[objects.ego.attributes]\nindicators_left = {{ column = \"l\", unit = \"km/h\" }}\n"));
        assert!(e.contains("a boolean takes no unit"), "{e}");
        let e = refused(&format!(
            "{EGO}[objects.ego.attributes]\n\"pos.x\" = {{ column = \"x\", unit = \"deg\" }}\n"
        ));
        assert!(
            e.contains(
                "`deg` measures a plain number or an angle, but the attribute is declared in m"
            ),
            "{e}"
        );
        let e = refused(&format!(
            "{EGO}[objects.ego.attributes]\nv = {{ column = \"v\", unit = \"kmh\" }}\n"
        ));
        assert!(
            e.contains("m.toml:5:28: object `ego`, `v`: unknown unit `kmh` (did you mean `km/h`?)"),
            "{e}"
        );
        // The right dimension in another unit is converted.
        let ok = format!("time = \"t\"\n{EGO}[objects.ego.attributes]\nv = {{ column = \"v\", unit = \"km/h\" }}\n");
        assert!(Mapping::parse("m.toml", &ok, &layout()).is_ok());
    }

    #[test]
    fn numbers_that_cannot_read_data_are_refused_at_their_place() {
        let e = refused(&format!("stale_after = -1.0\n{EGO}"));
        assert!(
            e.contains("m.toml:2:1: `stale_after = -1` must be a positive number of seconds"),
            "{e}"
        );
        let e = refused(&format!("{EGO}[objects.ego.constants]\nv = nan\n"));
        assert!(
            e.contains("constant `v = NaN` must be a finite number"),
            "{e}"
        );
        let e = refused(&format!("{EGO}[objects.ego.constants]\nv = inf\n"));
        assert!(e.contains("must be a finite number"), "{e}");
        let e = refused(&format!(
            "{EGO}[objects.ego.attributes]\nv = {{ column = \"v\", scale = inf }}\n"
        ));
        assert!(e.contains("`scale = inf` must be a finite number"), "{e}");
    }

    #[test]
    fn ego_must_name_a_mapped_object() {
        let e = refused("ego = \"me\"\n[objects.car]\nclass = \"Car\"\n");
        assert!(
            e.contains("m.toml:2:1: `ego = \"me\"` names no object of the mapping (car)"),
            "{e}"
        );
    }

    #[test]
    fn an_unknown_key_of_a_signal_names_the_keys_allowed() {
        let e = refused(&format!(
            "{EGO}[objects.ego.attributes]\nv = {{ colum = \"v\" }}\n"
        ));
        assert!(
            e.contains("unknown field `colum`") && e.contains("column"),
            "{e}"
        );
        assert!(!e.contains("untagged"), "{e}");
    }

    #[test]
    fn csv_cells_follow_the_json_rule_no_infinities() {
        let text = format!("time = \"t\"\n{EGO}[objects.ego.attributes]\nv = \"v\"\n");
        let l = layout();
        let m = Mapping::parse("m.toml", &text, &l).expect("a mapping");
        let mut src = CsvSource::new(m, "t,v", &l).expect("the header fits");
        let mut out = SlotFrame::default();
        assert!(src.row(&l, "0.0,27.0", &mut out).is_ok());
        for bad in ["inf", "1e999", "-inf"] {
            let e = src
                .row(&l, &format!("0.05,{bad}"), &mut out)
                .expect_err(bad);
            assert_eq!(e.field, "v");
            assert!(e.message.contains("not a finite number"), "{}", e.message);
        }
    }
}

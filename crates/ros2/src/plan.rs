//! Decoding plans: the mapping's field paths compiled against a topic's schema into a
//! flat list of steps (skip so many bytes, align, read this number into that slot,
//! repeat for each element), so that a CDR message is decoded without building its value
//! tree. A plan reads only what the mapping needs, but still walks the whole message, so
//! that it accepts and refuses exactly the payloads the tree decoder (`Schema::decode`)
//! does, and gives the values that decoder gives at those paths.
//!
//! Alignment is resolved when the plan is compiled wherever the position modulo 8 is
//! known (after an 8-byte read it is, until a string or a sequence of unknown length);
//! runs of fields nobody reads become a single bounds-checked skip.

use std::collections::HashMap;

use re_ros_msg::message_spec::{ArraySize, BuiltInType, MessageSpecification, Type};

use crate::schema::{get, is_enum_like, Schema, Value};

/// The field paths one topic's messages are read at, from the mapping.
#[derive(Debug, Clone, PartialEq)]
pub struct Needs {
    /// Paths from the message's root to scalars; the first two are always the header's
    /// stamp (`header.stamp.sec`, `header.stamp.nanosec`).
    pub top: Vec<String>,
    /// Arrays of messages read element by element.
    pub groups: Vec<Group>,
}

/// An array of messages and the scalar paths read in each element.
#[derive(Debug, Clone, PartialEq)]
pub struct Group {
    /// The path of the array from the message's root.
    pub elements: String,
    /// Paths from an element's root.
    pub fields: Vec<String>,
}

/// The slot of the stamp's seconds in `Fields::top`.
pub const STAMP_SEC: usize = 0;
/// The slot of the stamp's nanoseconds in `Fields::top`.
pub const STAMP_NANOSEC: usize = 1;

impl Default for Needs {
    fn default() -> Needs {
        Needs::new()
    }
}

impl Needs {
    /// Needs with only the header stamp.
    pub fn new() -> Needs {
        Needs {
            top: vec!["header.stamp.sec".into(), "header.stamp.nanosec".into()],
            groups: Vec::new(),
        }
    }

    /// The slot of a top-level path, added if new.
    pub fn top_slot(&mut self, path: &str) -> usize {
        slot(&mut self.top, path)
    }

    /// The group of an array path and the slot of an element path in it, added if new.
    pub fn cell_slot(&mut self, elements: &str, path: &str) -> (usize, usize) {
        let g = match self.groups.iter().position(|g| g.elements == elements) {
            Some(g) => g,
            None => {
                self.groups.push(Group {
                    elements: elements.to_string(),
                    fields: Vec::new(),
                });
                self.groups.len() - 1
            }
        };
        (g, slot(&mut self.groups[g].fields, path))
    }
}

/// The scalar paths a source reads: its field, or the field's `x` and `y`.
pub fn source_paths(s: &crate::mapping::Source) -> Vec<String> {
    if s.transform || s.norm {
        vec![format!("{}.x", s.field), format!("{}.y", s.field)]
    } else {
        vec![s.field.clone()]
    }
}

fn slot(paths: &mut Vec<String>, path: &str) -> usize {
    match paths.iter().position(|p| p == path) {
        Some(i) => i,
        None => {
            paths.push(path.to_string());
            paths.len() - 1
        }
    }
}

/// A scalar as the mapping reads it: numbers of every width as `f64` (as
/// `schema::number` converts them), booleans, strings.
#[derive(Debug, Clone, PartialEq, Default)]
pub enum Cell {
    /// The message has no scalar at the path.
    #[default]
    Missing,
    /// A number.
    Num(f64),
    /// A boolean.
    Bool(bool),
    /// A string.
    Text(String),
}

impl Cell {
    /// The cell as a number (booleans are 0 and 1), as `schema::number` gives it.
    pub fn number(&self) -> Option<f64> {
        match self {
            Cell::Num(x) => Some(*x),
            Cell::Bool(b) => Some(f64::from(u8::from(*b))),
            _ => None,
        }
    }

    /// The cell of a decoded value.
    pub fn of(v: Option<&Value>) -> Cell {
        match v {
            Some(Value::Bool(b)) => Cell::Bool(*b),
            Some(Value::String(s)) => Cell::Text(s.clone()),
            Some(v) => match crate::schema::number(v) {
                Some(x) => Cell::Num(x),
                None => Cell::Missing,
            },
            None => Cell::Missing,
        }
    }
}

/// A message as the mapping needs it: the scalars at the needed paths, and the elements
/// of each needed array.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Fields {
    /// One slot per `Needs::top` path.
    pub top: Vec<Cell>,
    /// One per `Needs::groups`.
    pub rows: Vec<Rows>,
}

/// The elements of an array: `width` slots per element, one per `Group::fields` path.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Rows {
    /// Slots per element.
    pub width: usize,
    /// The slots, element after element.
    pub cells: Vec<Cell>,
}

impl Rows {
    /// The slots of each element.
    pub fn elements(&self) -> impl Iterator<Item = &[Cell]> {
        self.cells.chunks(self.width.max(1))
    }
}

impl Fields {
    /// The fields of a decoded value tree (live topics, and the reference the plans are
    /// tested against).
    pub fn from_value(needs: &Needs, v: &Value) -> Fields {
        let top = needs.top.iter().map(|p| Cell::of(get(v, p))).collect();
        let rows = needs
            .groups
            .iter()
            .map(|g| {
                let mut cells = Vec::new();
                if let Some(Value::Sequence(xs) | Value::Array(xs)) = get(v, &g.elements) {
                    for e in xs.iter().filter(|e| matches!(e, Value::Message(_))) {
                        cells.extend(g.fields.iter().map(|p| Cell::of(get(e, p))));
                    }
                }
                Rows {
                    width: g.fields.len(),
                    cells,
                }
            })
            .collect();
        Fields { top, rows }
    }
}

/// A primitive as it is read.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Prim {
    Bool,
    I8,
    U8,
    I16,
    U16,
    I32,
    U32,
    I64,
    U64,
    F32,
    F64,
}

impl Prim {
    fn of(b: &BuiltInType) -> Option<Prim> {
        Some(match b {
            BuiltInType::Bool => Prim::Bool,
            BuiltInType::Byte | BuiltInType::Char | BuiltInType::UInt8 => Prim::U8,
            BuiltInType::Int8 => Prim::I8,
            BuiltInType::Int16 => Prim::I16,
            BuiltInType::UInt16 => Prim::U16,
            BuiltInType::Int32 => Prim::I32,
            BuiltInType::UInt32 => Prim::U32,
            BuiltInType::Int64 => Prim::I64,
            BuiltInType::UInt64 => Prim::U64,
            BuiltInType::Float32 => Prim::F32,
            BuiltInType::Float64 => Prim::F64,
            BuiltInType::String(_) | BuiltInType::WString(_) => return None,
        })
    }

    fn size(self) -> usize {
        match self {
            Prim::Bool | Prim::I8 | Prim::U8 => 1,
            Prim::I16 | Prim::U16 => 2,
            Prim::I32 | Prim::U32 | Prim::F32 => 4,
            Prim::I64 | Prim::U64 | Prim::F64 => 8,
        }
    }
}

/// Where a read value goes.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Slot {
    Top(u16),
    Cell(u16),
}

/// How many times a loop runs.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Count {
    Fixed(usize),
    /// A sequence: a 4-aligned u32 count first.
    Read,
}

/// One step of a plan.
#[derive(Debug, Clone, PartialEq)]
enum Op {
    /// Advance so many bytes, which must be there.
    Skip(usize),
    /// Advance to a multiple of this (the next step reads there).
    Align(usize),
    /// Read a primitive here (already aligned).
    Read(Prim, Slot),
    /// A boolean nobody reads: it must still be 0 or 1.
    Bool,
    /// A string here (the length is 4-aligned already): length, bytes, UTF-8.
    Str(Option<Slot>),
    /// A sequence of blocks of `size` bytes aligned to `align`, nobody reads: the count,
    /// then the blocks; `bools` when they are booleans, each to be checked.
    Blocks {
        align: usize,
        size: usize,
        bools: bool,
    },
    /// A loop over elements; `group` when its elements fill a group's rows.
    Loop {
        count: Count,
        group: Option<u16>,
        body: Vec<Op>,
    },
}

/// Why a schema is decoded through its value tree instead: what the plans do not cover.
#[derive(Debug, Clone, PartialEq)]
pub struct NoPlan(pub String);

/// A topic's decoding plan.
#[derive(Debug, Clone)]
pub struct Plan {
    ops: Vec<Op>,
    top: usize,
    widths: Vec<usize>,
}

/// What the compiler knows of the position: it is `r` modulo `m`.
#[derive(Debug, Clone, Copy)]
struct Phase {
    m: usize,
    r: usize,
}

const UNKNOWN: Phase = Phase { m: 1, r: 0 };

/// Fixed arrays of messages up to this length are unrolled; longer ones loop.
const UNROLL: usize = 8;
/// Nesting deeper than this is not planned (ROS types do not recurse).
const DEPTH: usize = 32;

struct Compiler<'s> {
    schema: &'s Schema,
    groups: &'s [Group],
    phase: Phase,
    pending: usize,
    ops: Vec<Op>,
}

/// The paths wanted under the current prefix, with their slots.
struct Wanted<'n> {
    scalars: HashMap<&'n str, Slot>,
    groups: HashMap<&'n str, usize>,
}

impl<'s> Compiler<'s> {
    fn new(schema: &'s Schema, groups: &'s [Group], phase: Phase) -> Compiler<'s> {
        Compiler {
            schema,
            groups,
            phase,
            pending: 0,
            ops: Vec::new(),
        }
    }

    fn resolve(
        &self,
        scope: &MessageSpecification,
        c: &re_ros_msg::message_spec::ComplexType,
    ) -> Result<&'s MessageSpecification, NoPlan> {
        self.schema
            .resolve_type(scope, c)
            .ok_or_else(|| NoPlan(format!("unknown type {c:?}")))
    }

    fn flush(&mut self) {
        if self.pending > 0 {
            self.ops.push(Op::Skip(self.pending));
            self.pending = 0;
        }
    }

    fn push(&mut self, op: Op) {
        self.flush();
        self.ops.push(op);
    }

    /// Make the position a multiple of `a`, statically where the phase allows.
    fn align(&mut self, a: usize) {
        if a <= 1 {
            return;
        }
        if a <= self.phase.m {
            let pad = (a - self.phase.r % a) % a;
            self.pending += pad;
            self.phase.r = (self.phase.r + pad) % self.phase.m;
        } else {
            self.push(Op::Align(a));
            self.phase = Phase { m: a, r: 0 };
        }
    }

    fn advance(&mut self, n: usize) {
        self.phase.r = (self.phase.r + n) % self.phase.m;
    }

    /// A primitive, read into `slot` or skipped.
    fn primitive(&mut self, p: Prim, slot: Option<Slot>) {
        self.align(p.size());
        match (slot, p) {
            (Some(s), p) => self.push(Op::Read(p, s)),
            (None, Prim::Bool) => self.push(Op::Bool),
            (None, p) => self.pending += p.size(),
        }
        self.advance(p.size());
    }

    fn string(&mut self, slot: Option<Slot>) {
        self.align(4);
        self.push(Op::Str(slot));
        self.phase = UNKNOWN;
    }

    fn message(
        &mut self,
        spec: &MessageSpecification,
        prefix: &str,
        wanted: &Wanted,
        depth: usize,
    ) -> Result<(), NoPlan> {
        if depth > DEPTH {
            return Err(NoPlan(format!("`{}` nests too deep", spec.name)));
        }
        for f in &spec.fields {
            let path = if prefix.is_empty() {
                f.name.clone()
            } else {
                format!("{prefix}.{}", f.name)
            };
            self.field(spec, &f.ty, &path, wanted, depth)?;
        }
        Ok(())
    }

    fn field(
        &mut self,
        scope: &MessageSpecification,
        ty: &Type,
        path: &str,
        wanted: &Wanted,
        depth: usize,
    ) -> Result<(), NoPlan> {
        let slot = wanted.scalars.get(path).copied();
        match ty {
            Type::BuiltIn(BuiltInType::WString(_)) => {
                Err(NoPlan("wide strings are not decoded".into()))
            }
            Type::BuiltIn(BuiltInType::String(_)) => {
                self.string(slot);
                Ok(())
            }
            Type::BuiltIn(b) => {
                let p = Prim::of(b).ok_or_else(|| NoPlan(format!("{b:?}")))?;
                self.primitive(p, slot);
                Ok(())
            }
            Type::Complex(c) => {
                let inner = self.resolve(scope, c)?;
                if is_enum_like(inner) {
                    // An enumeration: one octet, as the tree decoder reads it.
                    self.primitive(Prim::U8, slot);
                    Ok(())
                } else {
                    self.message(inner, path, wanted, depth + 1)
                }
            }
            Type::Array { ty: elem, size } => {
                // Only an array of messages has elements that paths go into.
                let group = wanted
                    .groups
                    .get(path)
                    .copied()
                    .filter(|_| self.is_message(scope, elem));
                self.array(scope, elem, size, group, depth)
            }
        }
    }

    fn array(
        &mut self,
        scope: &MessageSpecification,
        elem: &Type,
        size: &ArraySize,
        group: Option<usize>,
        depth: usize,
    ) -> Result<(), NoPlan> {
        let fixed = match size {
            ArraySize::Fixed(n) => Some(*n),
            _ => None,
        };
        // Elements nobody reads that are blocks of one primitive width: skipped whole.
        let block = match group {
            Some(_) => None,
            None => self.block(scope, elem, depth)?,
        };
        if let (Some((p, k)), Some(n)) = (block, fixed) {
            if n > 0 {
                if p == Prim::Bool {
                    for _ in 0..n * k {
                        self.primitive(Prim::Bool, None);
                    }
                } else {
                    self.align(p.size());
                    self.pending += n * k * p.size();
                    self.advance(n * k * p.size());
                }
            }
            return Ok(());
        }
        if let (Some((p, k)), None) = (block, fixed) {
            self.align(4);
            self.push(Op::Blocks {
                align: p.size(),
                size: k * p.size(),
                bools: p == Prim::Bool,
            });
            self.phase = Phase {
                m: p.size().min(4),
                r: 0,
            };
            return Ok(());
        }
        if let (Some(n), None) = (fixed, group) {
            if n <= UNROLL {
                for _ in 0..n {
                    self.field(scope, elem, "", &Wanted::none(), depth + 1)?;
                }
                return Ok(());
            }
        }
        let count = match fixed {
            Some(n) => Count::Fixed(n),
            None => {
                self.align(4);
                Count::Read
            }
        };
        let mut body = Compiler::new(self.schema, self.groups, UNKNOWN);
        match group {
            Some(g) => {
                // Paths inside an element are the group's.
                body.element(scope, elem, g, depth)?;
            }
            None => body.field(scope, elem, "", &Wanted::none(), depth + 1)?,
        }
        body.flush();
        self.push(Op::Loop {
            count,
            group: group.map(|g| g as u16),
            body: body.ops,
        });
        self.phase = UNKNOWN;
        Ok(())
    }

    fn is_message(&self, scope: &MessageSpecification, ty: &Type) -> bool {
        match ty {
            Type::Complex(c) => self
                .schema
                .resolve_type(scope, c)
                .is_some_and(|s| !is_enum_like(s)),
            _ => false,
        }
    }

    /// The body of a group's loop: the element's scalars go to the row's cells. Only an
    /// array of messages has a group (`is_message`).
    fn element(
        &mut self,
        scope: &MessageSpecification,
        elem: &Type,
        group: usize,
        depth: usize,
    ) -> Result<(), NoPlan> {
        let wanted = Wanted {
            scalars: self.groups[group]
                .fields
                .iter()
                .enumerate()
                .map(|(i, p)| (p.as_str(), Slot::Cell(i as u16)))
                .collect(),
            groups: HashMap::new(),
        };
        let Type::Complex(c) = elem else {
            return Err(NoPlan(format!("elements of {elem:?} are no messages")));
        };
        let inner = self.resolve(scope, c)?;
        self.message(inner, "", &wanted, depth + 1)
    }

    /// When every element is `k` primitives of one width (a point, a pose, a number)
    /// with no string or sequence in it: that primitive and `k`.
    fn block(
        &self,
        scope: &MessageSpecification,
        ty: &Type,
        depth: usize,
    ) -> Result<Option<(Prim, usize)>, NoPlan> {
        if depth > DEPTH {
            return Err(NoPlan("types nest too deep".into()));
        }
        Ok(match ty {
            Type::BuiltIn(b) => Prim::of(b).map(|p| (p, 1)),
            Type::Complex(c) => {
                let inner = self.resolve(scope, c)?;
                if is_enum_like(inner) {
                    return Ok(Some((Prim::U8, 1)));
                }
                let mut acc: Option<(Prim, usize)> = None;
                for f in &inner.fields {
                    let Some((p, k)) = self.block(inner, &f.ty, depth + 1)? else {
                        return Ok(None);
                    };
                    acc = match acc {
                        None => Some((p, k)),
                        Some((q, j)) if same_width(p, q) && p != Prim::Bool && q != Prim::Bool => {
                            Some((q, j + k))
                        }
                        Some(_) => return Ok(None),
                    };
                }
                acc
            }
            Type::Array {
                ty,
                size: ArraySize::Fixed(n),
            } if *n > 0 => self.block(scope, ty, depth + 1)?.map(|(p, k)| (p, k * n)),
            Type::Array { .. } => None,
        })
    }
}

fn same_width(a: Prim, b: Prim) -> bool {
    a.size() == b.size()
}

impl Wanted<'static> {
    fn none() -> Wanted<'static> {
        Wanted {
            scalars: HashMap::new(),
            groups: HashMap::new(),
        }
    }
}

impl Plan {
    /// Compile `needs` against a schema. `NoPlan` for what plans do not cover (wide
    /// strings); such topics are decoded through the value tree.
    pub fn compile(schema: &Schema, needs: &Needs) -> Result<Plan, NoPlan> {
        let wanted = Wanted {
            scalars: needs
                .top
                .iter()
                .enumerate()
                .map(|(i, p)| (p.as_str(), Slot::Top(i as u16)))
                .collect(),
            groups: needs
                .groups
                .iter()
                .enumerate()
                .map(|(i, g)| (g.elements.as_str(), i))
                .collect(),
        };
        if needs.top.len() > u16::MAX as usize
            || needs
                .groups
                .iter()
                .any(|g| g.fields.len() > u16::MAX as usize)
        {
            return Err(NoPlan("too many fields".into()));
        }
        let mut c = Compiler::new(schema, &needs.groups, Phase { m: 8, r: 0 });
        c.message(schema.main_spec(), "", &wanted, 0)?;
        c.flush();
        Ok(Plan {
            ops: c.ops,
            top: needs.top.len(),
            widths: needs.groups.iter().map(|g| g.fields.len()).collect(),
        })
    }

    /// Decode a CDR payload (4 bytes of encapsulation, then the message). `Err` exactly
    /// when the tree decoder refuses it; ask that decoder for the reason.
    pub fn decode(&self, payload: &[u8]) -> Result<Fields, Refused> {
        let mut out = Fields::default();
        self.decode_into(payload, &mut out)?;
        Ok(out)
    }

    /// The same into a message decoded before, reusing its allocations.
    pub fn decode_into(&self, payload: &[u8], out: &mut Fields) -> Result<(), Refused> {
        out.top.clear();
        out.top.resize(self.top, Cell::Missing);
        out.rows.truncate(self.widths.len());
        for (i, &w) in self.widths.iter().enumerate() {
            match out.rows.get_mut(i) {
                Some(r) => {
                    r.width = w;
                    r.cells.clear();
                }
                None => out.rows.push(Rows {
                    width: w,
                    cells: Vec::new(),
                }),
            }
        }
        if payload.len() < 4 {
            return Err(Refused);
        }
        let le = match payload[1] {
            0x01 => true,
            0x00 => false,
            _ => return Err(Refused),
        };
        let mut r = Reader {
            buf: &payload[4..],
            pos: 0,
            le,
        };
        run(&self.ops, &mut r, out, None)
    }
}

/// A payload the plan refuses (the tree decoder says why).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Refused;

struct Reader<'b> {
    buf: &'b [u8],
    pos: usize,
    le: bool,
}

impl<'b> Reader<'b> {
    #[inline]
    fn take(&mut self, n: usize) -> Result<&'b [u8], Refused> {
        let end = self.pos.checked_add(n).ok_or(Refused)?;
        let s = self.buf.get(self.pos..end).ok_or(Refused)?;
        self.pos = end;
        Ok(s)
    }

    #[inline]
    fn align(&mut self, a: usize) {
        self.pos = self.pos.div_ceil(a) * a;
    }

    #[inline]
    fn u32(&mut self) -> Result<u32, Refused> {
        let b: [u8; 4] = self.take(4)?.try_into().map_err(|_| Refused)?;
        Ok(if self.le {
            u32::from_le_bytes(b)
        } else {
            u32::from_be_bytes(b)
        })
    }

    /// A sequence's length, as the tree decoder bounds it.
    fn count(&mut self) -> Result<usize, Refused> {
        let n = self.u32()?;
        if n > 100_000_000 {
            return Err(Refused);
        }
        Ok(n as usize)
    }

    fn bool(&mut self) -> Result<bool, Refused> {
        match self.take(1)?[0] {
            0 => Ok(false),
            1 => Ok(true),
            _ => Err(Refused),
        }
    }

    fn string(&mut self) -> Result<&'b str, Refused> {
        let n = self.u32()? as usize;
        if n == 0 {
            return Ok("");
        }
        let b = self.take(n)?;
        let b = b.strip_suffix(&[0]).unwrap_or(b);
        std::str::from_utf8(b).map_err(|_| Refused)
    }

    /// A primitive, converted as `schema::number` converts it.
    fn read(&mut self, p: Prim) -> Result<Cell, Refused> {
        macro_rules! num {
            ($t:ty, $n:expr) => {{
                let b: [u8; $n] = self.take($n)?.try_into().map_err(|_| Refused)?;
                if self.le {
                    <$t>::from_le_bytes(b)
                } else {
                    <$t>::from_be_bytes(b)
                }
            }};
        }
        Ok(match p {
            Prim::Bool => Cell::Bool(self.bool()?),
            Prim::I8 => Cell::Num(f64::from(self.take(1)?[0] as i8)),
            Prim::U8 => Cell::Num(f64::from(self.take(1)?[0])),
            Prim::I16 => Cell::Num(f64::from(num!(i16, 2))),
            Prim::U16 => Cell::Num(f64::from(num!(u16, 2))),
            Prim::I32 => Cell::Num(f64::from(num!(i32, 4))),
            Prim::U32 => Cell::Num(f64::from(num!(u32, 4))),
            Prim::I64 => Cell::Num(num!(i64, 8) as f64),
            Prim::U64 => Cell::Num(num!(u64, 8) as f64),
            Prim::F32 => Cell::Num(f64::from(num!(f32, 4))),
            Prim::F64 => Cell::Num(num!(f64, 8)),
        })
    }
}

/// The current row of a group's loop: its group and where its cells start.
type Row = Option<(usize, usize)>;

#[inline]
fn put(out: &mut Fields, row: Row, slot: Slot, v: Cell) {
    match (slot, row) {
        (Slot::Top(i), _) => out.top[i as usize] = v,
        (Slot::Cell(i), Some((g, start))) => out.rows[g].cells[start + i as usize] = v,
        // Cells outside a group's loop are never compiled.
        (Slot::Cell(_), None) => {}
    }
}

fn run(ops: &[Op], r: &mut Reader, out: &mut Fields, row: Row) -> Result<(), Refused> {
    for op in ops {
        match op {
            Op::Skip(n) => {
                r.take(*n)?;
            }
            Op::Align(a) => r.align(*a),
            Op::Read(p, s) => {
                let v = r.read(*p)?;
                put(out, row, *s, v);
            }
            Op::Bool => {
                r.bool()?;
            }
            Op::Str(s) => {
                let text = r.string()?;
                if let Some(s) = s {
                    put(out, row, *s, Cell::Text(text.trim_end_matches('\0').into()));
                }
            }
            Op::Blocks { align, size, bools } => {
                let n = r.count()?;
                if n > 0 {
                    r.align(*align);
                    let bytes = r.take(n.checked_mul(*size).ok_or(Refused)?)?;
                    if *bools && bytes.iter().any(|b| *b > 1) {
                        return Err(Refused);
                    }
                }
            }
            Op::Loop { count, group, body } => {
                let n = match count {
                    Count::Fixed(n) => *n,
                    Count::Read => r.count()?,
                };
                for _ in 0..n {
                    let inner = match group {
                        Some(g) => {
                            let g = *g as usize;
                            let rows = &mut out.rows[g];
                            let start = rows.cells.len();
                            // Grown element by element: a damaged count cannot make
                            // this allocate ahead of what the payload holds.
                            rows.cells.resize(start + rows.width, Cell::Missing);
                            Some((g, start))
                        }
                        None => row,
                    };
                    run(body, r, out, inner)?;
                }
            }
        }
    }
    Ok(())
}

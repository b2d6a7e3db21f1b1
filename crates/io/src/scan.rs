//! A fast path for the common frame: a byte scanner for well-formed lines in the native
//! contract, with no escapes in its strings. Anything it is not sure about — an escape, a
//! malformed token, a type that does not fit — makes it give up, and the full serde
//! decoder reads the line instead, so that every error is reported the same way.

use tscx_model::layout::{Layout, SlotFrame};
use tscx_model::Type;

/// Why the fast path stepped aside; the caller falls back to the full decoder.
pub struct GiveUp;

type R<T> = Result<T, GiveUp>;

/// An attribute value, with the marks of its scalars (`NO_MARK` when not recording).
#[derive(Clone, Copy)]
enum Raw {
    Num(f64, usize),
    Bool(bool, usize),
    Vec2(f64, f64, [usize; 2]),
    Null(usize),
}

const NO_MARK: usize = usize::MAX;

/// A scalar of the line (number, `true`, `false`, `null`) and where its value goes:
/// recorded while a line's shape is learnt ([`crate::shape`]).
#[derive(Clone, Copy, Debug)]
pub(crate) struct Mark {
    pub start: u32,
    pub end: u32,
    pub to: To,
}

/// Where a scalar goes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum To {
    /// The frame's time stamp.
    Time,
    /// A number slot (absolute index into the frame's slots); `null` leaves it missing.
    Num(u32),
    /// A boolean slot: `true`, `false`, 0, 1, or `null`.
    Bool(u32),
    /// Must be `null` (a vector attribute that is missing as a whole).
    Null,
    /// Read and ignored (a key no class has, or an attribute the object's class lacks).
    Skip,
}

pub(crate) struct Scan<'a> {
    s: &'a str,
    b: &'a [u8],
    i: usize,
    /// Whether to record marks, and the marks recorded.
    record: bool,
    marks: Vec<Mark>,
    /// Two scalars of the line went to one slot: the line's shape is not learnt.
    repeated: bool,
    /// The first mark of the object being read: slots are the object's own, so a repeat
    /// can only be among the marks since (checking all would be quadratic in objects).
    object_marks: usize,
}

/// Powers of ten exactly representable as f64.
const POW10: [f64; 16] = [
    1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9, 1e10, 1e11, 1e12, 1e13, 1e14, 1e15,
];

const ONES: u64 = 0x0101_0101_0101_0101;
const HIGHS: u64 = 0x8080_8080_8080_8080;
const QUOTES: u64 = ONES * b'"' as u64;
const BACKSLASHES: u64 = ONES * b'\\' as u64;

/// The high bit of each byte of `w` that is zero (and perhaps of bytes above a zero one:
/// only the lowest set bit is exact, which is the one used).
#[inline]
fn has_zero(w: u64) -> u64 {
    w.wrapping_sub(ONES) & !w & HIGHS
}

/// The high bit of each byte of `w` below `n` (n ≤ 128; exact for the lowest such byte).
#[inline]
fn has_less(w: u64, n: u8) -> u64 {
    w.wrapping_sub(ONES * u64::from(n)) & !w & HIGHS
}

impl<'a> Scan<'a> {
    pub(crate) fn new(line: &'a str) -> Scan<'a> {
        Scan {
            s: line,
            b: line.as_bytes(),
            i: 0,
            record: false,
            marks: Vec::new(),
            repeated: false,
            object_marks: 0,
        }
    }

    /// The bytes `text`, exactly, at the scan's position.
    #[inline]
    pub(crate) fn expect(&mut self, text: &[u8]) -> R<()> {
        let end = self.i + text.len();
        if self.b.get(self.i..end) != Some(text) {
            return Err(GiveUp);
        }
        self.i = end;
        Ok(())
    }

    pub(crate) fn at_end(&mut self) -> bool {
        self.ws();
        self.i == self.b.len()
    }

    /// A number, or `null` (none).
    #[inline]
    pub(crate) fn number_or_null(&mut self) -> R<Option<f64>> {
        if self.peek() == Some(b'n') {
            self.literal(b"null").map(|()| None)
        } else {
            self.number().map(Some)
        }
    }

    /// A boolean as the slot holds it: `true`, `false`, 0 or 1; or `null` (none).
    #[inline]
    pub(crate) fn bool_or_null(&mut self) -> R<Option<f64>> {
        match self.peek().ok_or(GiveUp)? {
            b't' => self.literal(b"true").map(|()| Some(1.0)),
            b'f' => self.literal(b"false").map(|()| Some(0.0)),
            b'n' => self.literal(b"null").map(|()| None),
            _ => match self.number()? {
                x if x == 0.0 || x == 1.0 => Ok(Some(x)),
                _ => Err(GiveUp),
            },
        }
    }

    pub(crate) fn null(&mut self) -> R<()> {
        self.literal(b"null")
    }

    /// Any scalar: a number, `true`, `false` or `null`.
    pub(crate) fn scalar(&mut self) -> R<()> {
        match self.peek().ok_or(GiveUp)? {
            b't' => self.literal(b"true"),
            b'f' => self.literal(b"false"),
            b'n' => self.literal(b"null"),
            _ => self.number().map(|_| ()),
        }
    }

    /// Record the scalar from `start` to the scan's position, going nowhere yet.
    #[inline]
    fn mark(&mut self, start: usize) -> usize {
        if !self.record {
            return NO_MARK;
        }
        self.marks.push(Mark {
            start: start as u32,
            end: self.i as u32,
            to: To::Skip,
        });
        self.marks.len() - 1
    }

    /// Where the marked scalar goes.
    fn send(&mut self, mark: usize, to: To) {
        if mark == NO_MARK {
            return;
        }
        let from = if to == To::Time { 0 } else { self.object_marks };
        let earlier = self.marks.get(from..).unwrap_or(&[]);
        if to != To::Skip && to != To::Null && earlier.iter().any(|m| m.to == to) {
            self.repeated = true;
        }
        if let Some(m) = self.marks.get_mut(mark) {
            m.to = to;
        }
    }

    #[inline]
    fn ws(&mut self) {
        // Most lines have no white space between tokens: one test leaves at once.
        while let Some(&c) = self.b.get(self.i) {
            if c > b' ' || !matches!(c, b' ' | b'\t' | b'\r' | b'\n') {
                break;
            }
            self.i += 1;
        }
    }

    #[inline]
    fn eat(&mut self, c: u8) -> R<()> {
        self.ws();
        if self.b.get(self.i) == Some(&c) {
            self.i += 1;
            Ok(())
        } else {
            Err(GiveUp)
        }
    }

    #[inline]
    fn peek(&mut self) -> Option<u8> {
        self.ws();
        self.b.get(self.i).copied()
    }

    /// A string without escapes or control characters.
    #[inline]
    fn string(&mut self) -> R<&'a str> {
        self.eat(b'"')?;
        let start = self.i;
        // Eight bytes at a time up to the first that needs a look: a quote, a backslash
        // or a control character.
        while let Some(chunk) = self.b.get(self.i..self.i + 8) {
            let w = u64::from_le_bytes(chunk.try_into().map_err(|_| GiveUp)?);
            let special = has_zero(w ^ QUOTES) | has_zero(w ^ BACKSLASHES) | has_less(w, 0x20);
            if special != 0 {
                self.i += (special.trailing_zeros() / 8) as usize;
                break;
            }
            self.i += 8;
        }
        while self.i < self.b.len() {
            match self.b[self.i] {
                b'"' => {
                    // Quotes are ASCII, so both ends are character boundaries.
                    let s = self.s.get(start..self.i).ok_or(GiveUp)?;
                    self.i += 1;
                    return Ok(s);
                }
                b'\\' | 0..=0x1f => return Err(GiveUp),
                _ => self.i += 1,
            }
        }
        Err(GiveUp)
    }

    /// A JSON number, strictly (no leading zeros, no `+`, digits around the point).
    #[inline]
    pub(crate) fn number(&mut self) -> R<f64> {
        self.ws();
        let start = self.i;
        let b = self.b;
        let mut i = self.i;
        if b.get(i) == Some(&b'-') {
            i += 1;
        }
        let int_start = i;
        // The mantissa as an integer, for the exact fast path below.
        let mut mant: u64 = 0;
        let mut digits = 0u32;
        while i < b.len() && b[i].is_ascii_digit() {
            mant = mant.wrapping_mul(10).wrapping_add(u64::from(b[i] - b'0'));
            digits += 1;
            i += 1;
        }
        let int_len = i - int_start;
        if int_len == 0 || (int_len > 1 && b[int_start] == b'0') {
            return Err(GiveUp);
        }
        let mut frac = 0usize;
        if b.get(i) == Some(&b'.') {
            i += 1;
            let f = i;
            while i < b.len() && b[i].is_ascii_digit() {
                mant = mant.wrapping_mul(10).wrapping_add(u64::from(b[i] - b'0'));
                digits += 1;
                i += 1;
            }
            frac = i - f;
            if frac == 0 {
                return Err(GiveUp);
            }
        }
        // At most 15 digits and no exponent: mantissa and power of ten are exact in f64,
        // so one division is correctly rounded, as a full parse would be.
        if digits <= 15 && frac < POW10.len() && !matches!(b.get(i), Some(b'e' | b'E')) {
            self.i = i;
            let v = mant as f64 / POW10[frac];
            return Ok(if b[start] == b'-' { -v } else { v });
        }
        if matches!(b.get(i), Some(b'e' | b'E')) {
            i += 1;
            if matches!(b.get(i), Some(b'+' | b'-')) {
                i += 1;
            }
            let e = i;
            while i < b.len() && b[i].is_ascii_digit() {
                i += 1;
            }
            if i == e {
                return Err(GiveUp);
            }
        }
        self.i = i;
        let text = self.s.get(start..i).ok_or(GiveUp)?;
        let v: f64 = text.parse().map_err(|_| GiveUp)?;
        if v.is_finite() {
            Ok(v)
        } else {
            Err(GiveUp)
        }
    }

    fn literal(&mut self, word: &[u8]) -> R<()> {
        self.ws();
        if self.b[self.i..].starts_with(word) {
            self.i += word.len();
            Ok(())
        } else {
            Err(GiveUp)
        }
    }

    /// Skip any value, checking its structure (nesting bounded).
    fn skip(&mut self, depth: usize) -> R<()> {
        if depth > 64 {
            return Err(GiveUp);
        }
        match self.peek().ok_or(GiveUp)? {
            b'"' => self.string().map(|_| ()),
            b'{' => {
                self.i += 1;
                if self.peek() == Some(b'}') {
                    self.i += 1;
                    return Ok(());
                }
                loop {
                    self.string()?;
                    self.eat(b':')?;
                    self.skip(depth + 1)?;
                    match self.peek() {
                        Some(b',') => self.i += 1,
                        Some(b'}') => {
                            self.i += 1;
                            return Ok(());
                        }
                        _ => return Err(GiveUp),
                    }
                }
            }
            b'[' => {
                self.i += 1;
                if self.peek() == Some(b']') {
                    self.i += 1;
                    return Ok(());
                }
                loop {
                    self.skip(depth + 1)?;
                    match self.peek() {
                        Some(b',') => self.i += 1,
                        Some(b']') => {
                            self.i += 1;
                            return Ok(());
                        }
                        _ => return Err(GiveUp),
                    }
                }
            }
            _ => {
                let start = self.i;
                self.scalar()?;
                self.mark(start);
                Ok(())
            }
        }
    }

    /// An attribute value; `null` is a missing signal.
    fn raw(&mut self) -> R<Raw> {
        let start = self.i;
        match self.peek().ok_or(GiveUp)? {
            b't' => self
                .literal(b"true")
                .map(|()| Raw::Bool(true, self.mark(start))),
            b'f' => self
                .literal(b"false")
                .map(|()| Raw::Bool(false, self.mark(start))),
            b'n' => self.literal(b"null").map(|()| Raw::Null(self.mark(start))),
            b'{' => {
                self.i += 1;
                let (mut x, mut y) = (None, None);
                let mut marks = [NO_MARK; 2];
                if self.peek() == Some(b'}') {
                    self.i += 1;
                } else {
                    loop {
                        let k = self.string()?;
                        self.eat(b':')?;
                        match k {
                            "x" | "y" => {
                                let start = self.i;
                                let v = if self.peek() == Some(b'n') {
                                    self.literal(b"null")?;
                                    None
                                } else {
                                    Some(self.number()?)
                                };
                                // A repeated component: the last one counts, as in the
                                // full decoder; the earlier one's mark goes nowhere.
                                let c = usize::from(k == "y");
                                marks[c] = self.mark(start);
                                if c == 0 {
                                    x = v;
                                } else {
                                    y = v;
                                }
                            }
                            _ => self.skip(1)?,
                        }
                        match self.peek() {
                            Some(b',') => self.i += 1,
                            Some(b'}') => {
                                self.i += 1;
                                break;
                            }
                            _ => return Err(GiveUp),
                        }
                    }
                }
                Ok(Raw::Vec2(
                    x.unwrap_or(f64::NAN),
                    y.unwrap_or(f64::NAN),
                    marks,
                ))
            }
            b'-' | b'0'..=b'9' => {
                let v = self.number()?;
                Ok(Raw::Num(v, self.mark(start)))
            }
            _ => Err(GiveUp),
        }
    }
}

/// Scratch space reused from line to line.
#[derive(Default)]
pub struct Scratch {
    attrs: Vec<(u16, Raw)>,
    ego: String,
    /// The marks of the last line decoded with `learn`, if its shape can be learnt.
    pub(crate) marks: Vec<Mark>,
}

/// Decode a line on the fast path, or give up. On success `out` holds the same frame the
/// full decoder would produce. With `learn`, returns whether `sc.marks` then describe
/// every scalar of the line, for [`crate::shape::Shape::learn`].
pub fn decode(
    layout: &Layout,
    line: &str,
    out: &mut SlotFrame,
    sc: &mut Scratch,
    learn: bool,
) -> R<bool> {
    let mut marks = std::mem::take(&mut sc.marks);
    marks.clear();
    let mut s = Scan {
        record: learn,
        marks,
        ..Scan::new(line)
    };
    let r = decode_scan(layout, &mut s, out, sc);
    sc.marks = std::mem::take(&mut s.marks);
    r.map(|()| learn && !s.repeated)
}

fn decode_scan(layout: &Layout, s: &mut Scan, out: &mut SlotFrame, sc: &mut Scratch) -> R<()> {
    out.clear(layout);
    let mut t = None;
    let mut seen_objects = false;
    sc.ego.clear();
    sc.ego.push_str("ego");
    s.eat(b'{')?;
    if s.peek() == Some(b'}') {
        return Err(GiveUp);
    }
    loop {
        let key = s.string()?;
        s.eat(b':')?;
        match key {
            "t" => {
                s.ws();
                let start = s.i;
                t = Some(s.number()?);
                let m = s.mark(start);
                s.send(m, To::Time);
            }
            "ego" => {
                let e = s.string()?;
                sc.ego.clear();
                sc.ego.push_str(e);
            }
            "objects" => {
                if seen_objects {
                    return Err(GiveUp);
                }
                seen_objects = true;
                objects(s, layout, out, sc)?;
            }
            _ => s.skip(1)?,
        }
        match s.peek() {
            Some(b',') => s.i += 1,
            Some(b'}') => {
                s.i += 1;
                break;
            }
            _ => return Err(GiveUp),
        }
    }
    s.ws();
    if s.i != s.b.len() || !seen_objects {
        return Err(GiveUp);
    }
    out.t = t.ok_or(GiveUp)?;
    out.ego = out.find(&sc.ego);
    Ok(())
}

fn objects(s: &mut Scan, layout: &Layout, out: &mut SlotFrame, sc: &mut Scratch) -> R<()> {
    s.eat(b'[')?;
    if s.peek() == Some(b']') {
        s.i += 1;
        return Ok(());
    }
    loop {
        object(s, layout, out, sc)?;
        match s.peek() {
            Some(b',') => s.i += 1,
            Some(b']') => {
                s.i += 1;
                return Ok(());
            }
            _ => return Err(GiveUp),
        }
    }
}

fn object(s: &mut Scan, layout: &Layout, out: &mut SlotFrame, sc: &mut Scratch) -> R<()> {
    s.eat(b'{')?;
    s.object_marks = s.marks.len();
    let (mut id, mut class) = (None, None);
    sc.attrs.clear();
    if s.peek() != Some(b'}') {
        loop {
            let key = s.string()?;
            s.eat(b':')?;
            match key {
                "id" => id = Some(s.string()?),
                "class" => class = Some(s.string()?),
                _ => match layout.name_id(key) {
                    Some(n) => {
                        let v = s.raw()?;
                        sc.attrs.push((n, v));
                    }
                    None => s.skip(1)?,
                },
            }
            match s.peek() {
                Some(b',') => s.i += 1,
                Some(b'}') => break,
                _ => return Err(GiveUp),
            }
        }
    }
    s.i += 1;
    let (Some(id), Some(class)) = (id, class) else {
        return Err(GiveUp);
    };
    let class = layout.class(class).ok_or(GiveUp)?;
    let o = out.push_object(layout, id, class).map_err(|_| GiveUp)?;
    let cl = &layout.classes[class.0];
    for &(n, v) in &sc.attrs {
        let Some(a) = cl.attr_by_name_id(n) else {
            continue;
        };
        let slot = cl.attr_slot[a];
        let base = out.objects[o].base;
        let at = |k: usize| To::Num(base + (slot + k) as u32);
        match (cl.attr_ty[a], v) {
            (Type::Vec2, Raw::Vec2(x, y, m)) => {
                out.set(o, slot, x);
                out.set(o, slot + 1, y);
                s.send(m[0], at(0));
                s.send(m[1], at(1));
            }
            (Type::Real | Type::Int, Raw::Num(x, m)) => {
                out.set(o, slot, x);
                s.send(m, at(0));
            }
            (Type::Bool, Raw::Bool(b, m)) => {
                out.set(o, slot, f64::from(u8::from(b)));
                s.send(m, bool_at(at(0)));
            }
            (Type::Bool, Raw::Num(x, m)) if x == 0.0 || x == 1.0 => {
                out.set(o, slot, x);
                s.send(m, bool_at(at(0)));
            }
            // A missing signal: the slot stays NaN.
            (Type::Vec2, Raw::Null(m)) => s.send(m, To::Null),
            (Type::Bool, Raw::Null(m)) => s.send(m, bool_at(at(0))),
            (Type::Real | Type::Int, Raw::Null(m)) => s.send(m, at(0)),
            _ => return Err(GiveUp),
        }
    }
    Ok(())
}

fn bool_at(to: To) -> To {
    match to {
        To::Num(i) => To::Bool(i),
        to => to,
    }
}

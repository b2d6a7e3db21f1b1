//! The `.tscp` file format, version 1. Little-endian throughout; a string is its length
//! in bytes (u32) and its UTF-8; a list is its length (u32) and its items.
//!
//! ```text
//! magic        8 bytes  "TSCXPLAN"
//! format       u32      1
//! tscx         string   the version of tscx that wrote it
//! spec name    string   the spec's name in its diagnostics and events
//! origin       string   builtin:NAME, or the spec file's absolute path
//! spec hash    u64      FNV-1a of the spec's text
//! model hash   u64      FNV-1a of the checked model
//! layout hash  u64      FNV-1a of the slot layout
//! spec text    string
//! params       list of (string name, string value)
//! implied      list of (u32 explanation, u32 node)
//! next         list (one per explanation) of lists of u32 explanation
//! checksum     u64      FNV-1a of every byte before it
//! ```
//!
//! The format number changes whenever the layout does; a reader refuses any other
//! number, and any tscx version but its own, before it reads further.

use crate::{fnv1a, Facts, Plan};
use tscx_model::NodeId;

/// The magic bytes a plan file starts with.
pub const MAGIC: &[u8; 8] = b"TSCXPLAN";

/// The format version this tscx writes and reads.
pub const FORMAT: u32 = 1;

/// Why bytes are not a plan this tscx reads.
#[derive(Debug)]
pub enum FormatError {
    /// Another format or tscx version.
    Version(String),
    /// Not a plan, truncated or damaged.
    Damaged(String),
}

/// The bytes of a plan file.
pub fn encode(plan: &Plan) -> Vec<u8> {
    let mut w = Vec::with_capacity(plan.spec_text.len() + 256);
    w.extend_from_slice(MAGIC);
    w.extend_from_slice(&FORMAT.to_le_bytes());
    string(&mut w, &plan.tscx_version);
    string(&mut w, &plan.spec_name);
    string(&mut w, &plan.origin);
    for h in [plan.spec_hash, plan.model_hash, plan.layout_hash] {
        w.extend_from_slice(&h.to_le_bytes());
    }
    string(&mut w, &plan.spec_text);
    count(&mut w, plan.params.len());
    for (k, v) in &plan.params {
        string(&mut w, k);
        string(&mut w, v);
    }
    count(&mut w, plan.facts.implied.len());
    for &(e, n) in &plan.facts.implied {
        count(&mut w, e);
        count(&mut w, n.0);
    }
    count(&mut w, plan.facts.next.len());
    for to in &plan.facts.next {
        count(&mut w, to.len());
        for &j in to {
            count(&mut w, j);
        }
    }
    let sum = fnv1a(&w);
    w.extend_from_slice(&sum.to_le_bytes());
    w
}

fn count(w: &mut Vec<u8>, n: usize) {
    // Counts and indices of a spec are far below 2³²; `usize` to `u32` saturates rather
    // than wraps should one not be.
    w.extend_from_slice(&u32::try_from(n).unwrap_or(u32::MAX).to_le_bytes());
}

fn string(w: &mut Vec<u8>, s: &str) {
    count(w, s.len());
    w.extend_from_slice(s.as_bytes());
}

/// A plan from a file's bytes.
pub fn decode(bytes: &[u8]) -> Result<Plan, FormatError> {
    if bytes.len() < MAGIC.len() || &bytes[..MAGIC.len()] != MAGIC {
        return Err(FormatError::Damaged(
            "it does not begin as a plan does (tscx compile writes plans)".into(),
        ));
    }
    // The checksum before any field is believed, the format number included.
    if bytes.len() < 8 + 4 + 8 {
        return Err(FormatError::Damaged("it is truncated".into()));
    }
    let (body, sum) = bytes.split_at(bytes.len() - 8);
    let mut s = [0u8; 8];
    s.copy_from_slice(sum);
    if fnv1a(body) != u64::from_le_bytes(s) {
        return Err(FormatError::Damaged(
            "its checksum does not match: the file is truncated or damaged".into(),
        ));
    }
    let mut r = Reader { bytes: body, at: 8 };
    let format = r.u32()?;
    if format != FORMAT {
        return Err(FormatError::Version(format!(
            "a plan of format {format}; this tscx reads format {FORMAT}: compile the spec again"
        )));
    }
    let tscx_version = r.string()?;
    if tscx_version != crate::TSCX_VERSION {
        return Err(FormatError::Version(format!(
            "compiled by tscx {tscx_version}; this is tscx {}: compile the spec again",
            crate::TSCX_VERSION
        )));
    }
    let spec_name = r.string()?;
    let origin = r.string()?;
    let spec_hash = r.u64()?;
    let model_hash = r.u64()?;
    let layout_hash = r.u64()?;
    let spec_text = r.string()?;
    let mut params = Vec::new();
    for _ in 0..r.len(8)? {
        params.push((r.string()?, r.string()?));
    }
    let mut implied = Vec::new();
    for _ in 0..r.len(8)? {
        implied.push((r.index()?, NodeId(r.index()?)));
    }
    let mut next = Vec::new();
    for _ in 0..r.len(4)? {
        let mut to = Vec::new();
        for _ in 0..r.len(4)? {
            to.push(r.index()?);
        }
        next.push(to);
    }
    if r.at != body.len() {
        return Err(FormatError::Damaged(format!(
            "{} bytes after its last field, at byte {}",
            body.len() - r.at,
            r.at
        )));
    }
    Ok(Plan {
        tscx_version,
        spec_name,
        origin,
        spec_text,
        params,
        spec_hash,
        model_hash,
        layout_hash,
        facts: Facts { implied, next },
    })
}

struct Reader<'b> {
    bytes: &'b [u8],
    at: usize,
}

impl Reader<'_> {
    fn take(&mut self, n: usize) -> Result<&[u8], FormatError> {
        let end = self.at.checked_add(n).filter(|&e| e <= self.bytes.len());
        let Some(end) = end else {
            return Err(FormatError::Damaged(format!(
                "it ends inside a field at byte {}",
                self.at
            )));
        };
        let s = &self.bytes[self.at..end];
        self.at = end;
        Ok(s)
    }

    fn u32(&mut self) -> Result<u32, FormatError> {
        let mut b = [0u8; 4];
        b.copy_from_slice(self.take(4)?);
        Ok(u32::from_le_bytes(b))
    }

    fn u64(&mut self) -> Result<u64, FormatError> {
        let mut b = [0u8; 8];
        b.copy_from_slice(self.take(8)?);
        Ok(u64::from_le_bytes(b))
    }

    fn index(&mut self) -> Result<usize, FormatError> {
        Ok(self.u32()? as usize)
    }

    /// A list's length, refused when its items (at least `item` bytes each) cannot fit
    /// in what is left: a damaged count never makes the reader allocate for it.
    fn len(&mut self, item: usize) -> Result<usize, FormatError> {
        let at = self.at;
        let n = self.index()?;
        if n.saturating_mul(item) > self.bytes.len() - self.at {
            return Err(FormatError::Damaged(format!(
                "a list of {n} items at byte {at} is longer than the file"
            )));
        }
        Ok(n)
    }

    fn string(&mut self) -> Result<String, FormatError> {
        let at = self.at;
        let n = self.len(1)?;
        let b = self.take(n)?;
        String::from_utf8(b.to_vec())
            .map_err(|_| FormatError::Damaged(format!("the text at byte {at} is not UTF-8")))
    }
}

//! The shape of a producer's lines. A simulator or logger writes every frame with the
//! same keys, the same objects in the same order, the same ids and classes: only the
//! numbers and booleans change. Learnt from one line decoded on the fast path, a shape
//! is the line's text with its scalars cut out, and where each scalar goes. A later line
//! that has exactly that text between its scalars is the same frame with other values:
//! its scalars are parsed and written straight into the slots, without looking at a key.
//!
//! Anything else, a key in another order, another object, white space where there was
//! none, a string in place of a number, is a miss: the line goes to the fast path (and
//! from there, if need be, to the full decoder), which decides what it means and reports
//! its errors. A hit gives the very frame those would give.

use tscx_model::layout::{Layout, SlotFrame};

use crate::scan::{Mark, Scan, To};

type R<T> = Result<T, crate::scan::GiveUp>;

/// A learnt line shape; empty until [`Shape::learn`].
#[derive(Default)]
pub struct Shape {
    /// The layout the slots are of.
    layout: Option<u64>,
    /// The text between the scalars, back to back.
    text: Vec<u8>,
    /// Per scalar: the end in `text` of the run before it, and where it goes.
    steps: Vec<(u32, To)>,
    /// The frame with every value missing: objects, ids and classes only.
    template: SlotFrame,
}

impl Shape {
    /// Learn the shape of `line`, which the fast path has just decoded into `out`
    /// recording `marks` (every scalar of the line, in order).
    pub(crate) fn learn(&mut self, layout: &Layout, line: &str, marks: &[Mark], out: &SlotFrame) {
        let b = line.as_bytes();
        self.text.clear();
        self.steps.clear();
        let mut at = 0usize;
        for m in marks {
            let (start, end) = (m.start as usize, m.end as usize);
            let Some(run) = b.get(at..start) else {
                self.layout = None;
                return;
            };
            self.text.extend_from_slice(run);
            self.steps.push((self.text.len() as u32, m.to));
            at = end;
        }
        self.text.extend_from_slice(b.get(at..).unwrap_or_default());
        self.template.copy_from(out);
        self.template.t = f64::NAN;
        self.template.slots.fill(f64::NAN);
        self.layout = Some(layout.id());
    }

    /// Decode `line` if it has this shape.
    pub(crate) fn apply(&self, layout: &Layout, line: &str, out: &mut SlotFrame) -> R<()> {
        if self.layout != Some(layout.id()) {
            return Err(crate::scan::GiveUp);
        }
        let mut s = Scan::new(line);
        let mut run = 0usize;
        let mut t = f64::NAN;
        // Check the first run before touching `out`: most misses are caught there.
        let first = self
            .steps
            .first()
            .map_or(self.text.len(), |&(e, _)| e as usize);
        s.expect(self.text.get(..first).unwrap_or_default())?;
        if out.same_objects(&self.template) {
            out.slots.copy_from_slice(&self.template.slots);
        } else {
            out.copy_from(&self.template);
        }
        for (k, &(end, to)) in self.steps.iter().enumerate() {
            if k > 0 {
                s.expect(self.text.get(run..end as usize).unwrap_or_default())?;
            }
            run = end as usize;
            match to {
                To::Time => t = s.number()?,
                To::Num(i) => {
                    if let Some(v) = s.number_or_null()? {
                        *out.slots.get_mut(i as usize).ok_or(crate::scan::GiveUp)? = v;
                    }
                }
                To::Bool(i) => {
                    if let Some(v) = s.bool_or_null()? {
                        *out.slots.get_mut(i as usize).ok_or(crate::scan::GiveUp)? = v;
                    }
                }
                To::Null => s.null()?,
                To::Skip => s.scalar()?,
            }
        }
        if !self.steps.is_empty() {
            s.expect(self.text.get(run..).unwrap_or_default())?;
        }
        if !s.at_end() {
            return Err(crate::scan::GiveUp);
        }
        out.t = t;
        Ok(())
    }
}

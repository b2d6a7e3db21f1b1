//! Where each attribute of each class lives in a frame: the slot layout. Compiled monitors
//! address attributes by slot, never by name.

use std::collections::HashMap;

use crate::formula::{Comp, Field};
use crate::frame::{Frame, Value};
use crate::{ClassId, Model, Type};

/// Where the attributes of one class lie in an object's slots.
#[derive(Clone, Debug)]
pub struct ClassLayout {
    /// The class's name.
    pub name: String,
    /// Number of f64 slots an object of this class occupies.
    pub width: usize,
    /// First slot of each attribute (by `AttrId`); a `vec2` takes two (x, y).
    pub attr_slot: Vec<usize>,
    /// Each attribute's type (by `AttrId`).
    pub attr_ty: Vec<Type>,
    /// Each attribute's name (by `AttrId`).
    pub attr_name: Vec<String>,
    /// The unit each attribute is declared in, as written in the spec.
    pub attr_unit: Vec<Option<String>>,
    /// Attribute by global name id.
    by_name: Vec<Option<usize>>,
}

impl ClassLayout {
    /// The slot of a field, relative to the object's first.
    pub fn slot(&self, f: &Field) -> usize {
        self.attr_slot[f.attr.0] + usize::from(f.comp == Comp::Y)
    }

    /// The attribute (index) a global name id stands for in this class.
    pub fn attr_by_name_id(&self, id: u16) -> Option<usize> {
        self.by_name.get(usize::from(id)).copied().flatten()
    }

    /// The name of a slot, e.g. `pos.x`.
    pub fn slot_name(&self, slot: usize) -> String {
        for (a, &s) in self.attr_slot.iter().enumerate() {
            if s == slot {
                return match self.attr_ty[a] {
                    Type::Vec2 => format!("{}.x", self.attr_name[a]),
                    _ => self.attr_name[a].clone(),
                };
            }
            if self.attr_ty[a] == Type::Vec2 && s + 1 == slot {
                return format!("{}.y", self.attr_name[a]);
            }
        }
        format!("#{slot}")
    }
}

/// Up to this many attribute names, `Layout::name_id` scans rather than hashes.
const SCAN_NAMES: usize = 16;

/// Every class's slots: how a frame is laid out for a model.
#[derive(Clone, Debug)]
pub struct Layout {
    /// By `ClassId`.
    pub classes: Vec<ClassLayout>,
    /// Every attribute name of every class, to a small id.
    pub names: HashMap<String, u16>,
    /// The same, as a list indexed by id: with a handful of names, a scan by length and
    /// bytes beats hashing.
    pub name_list: Vec<String>,
    /// Tells layouts apart (clones share it): what a decoder learnt about one layout's
    /// slots is not applied to another's.
    id: u64,
}

impl Layout {
    /// The layout of a model's classes.
    pub fn new(model: &Model) -> Layout {
        let mut names: HashMap<String, u16> = HashMap::new();
        for c in &model.classes {
            for a in &c.attrs {
                let n = names.len() as u16;
                names.entry(a.name.clone()).or_insert(n);
            }
        }
        let classes = model
            .classes
            .iter()
            .map(|c| {
                let mut width = 0;
                let mut attr_slot = Vec::new();
                for a in &c.attrs {
                    attr_slot.push(width);
                    width += if a.ty == Type::Vec2 { 2 } else { 1 };
                }
                let mut by_name = vec![None; names.len()];
                for (i, a) in c.attrs.iter().enumerate() {
                    by_name[usize::from(names[&a.name])] = Some(i);
                }
                ClassLayout {
                    name: c.name.clone(),
                    width,
                    attr_slot,
                    attr_ty: c.attrs.iter().map(|a| a.ty).collect(),
                    attr_name: c.attrs.iter().map(|a| a.name.clone()).collect(),
                    attr_unit: c.attrs.iter().map(|a| a.unit.clone()).collect(),
                    by_name,
                }
            })
            .collect();
        let mut name_list = vec![String::new(); names.len()];
        for (n, &i) in &names {
            name_list[usize::from(i)] = n.clone();
        }
        static LAYOUTS: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
        Layout {
            classes,
            names,
            name_list,
            id: LAYOUTS.fetch_add(1, std::sync::atomic::Ordering::Relaxed),
        }
    }

    /// Distinct for layouts made apart, equal for clones.
    pub fn id(&self) -> u64 {
        self.id
    }

    /// The id of an attribute name, if any class has it: by a scan of the few names a
    /// model usually has, by hash beyond them, so that a model of many attributes does
    /// not pay a scan per attribute of every frame.
    #[inline]
    pub fn name_id(&self, name: &str) -> Option<u16> {
        if self.name_list.len() > SCAN_NAMES {
            return self.names.get(name).copied();
        }
        self.name_list
            .iter()
            .position(|n| n.len() == name.len() && n == name)
            .map(|i| i as u16)
    }

    /// The class of this name.
    pub fn class(&self, name: &str) -> Option<ClassId> {
        self.classes
            .iter()
            .position(|c| c.name == name)
            .map(ClassId)
    }
}

/// One object of a frame: its class and where its slots begin.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ObjRow {
    /// Its class.
    pub class: ClassId,
    /// Its first slot in `SlotFrame::slots`.
    pub base: u32,
    id_start: u32,
    id_end: u32,
}

/// A frame laid out in slots, reused from frame to frame so that monitoring allocates
/// nothing once the buffers have grown to the largest frame. Missing signals are NaN.
#[derive(Clone, Debug, Default)]
pub struct SlotFrame {
    /// Time stamp, seconds.
    pub t: f64,
    /// The object bound to ego, if the frame has it.
    pub ego: Option<usize>,
    /// The frame's objects, in the order they came.
    pub objects: Vec<ObjRow>,
    /// Every object's slots, one after another; NaN is a missing signal.
    pub slots: Vec<f64>,
    ids: String,
    /// Objects of each class, by class id.
    pub by_class: Vec<Vec<u32>>,
    /// Objects by a hash of their id, once a frame has more than [`INDEXED`] of them:
    /// looking an id up (and refusing a duplicate) stays constant in time on frames of
    /// thousands of objects. Cleared, not freed, from frame to frame.
    index: std::collections::HashMap<u64, u32>,
}

/// Frames with at most this many objects find ids by a scan, which is faster there.
const INDEXED: usize = 32;

fn id_hash(id: &str) -> u64 {
    use std::hash::{Hash, Hasher};
    let mut h = std::collections::hash_map::DefaultHasher::new();
    id.hash(&mut h);
    h.finish()
}

/// Why a frame cannot be laid out.
#[derive(Clone, Debug, PartialEq)]
pub enum LayoutError {
    /// An object of a class the spec does not declare.
    UnknownClass {
        /// Its id.
        object: String,
        /// The class it gives.
        class: String,
    },
    /// Two objects of one frame with the same id.
    DuplicateId(String),
    /// An attribute of the wrong type.
    WrongType {
        /// The object's id.
        object: String,
        /// The attribute.
        attr: String,
        /// The type the spec declares.
        expected: Type,
    },
}

impl std::fmt::Display for LayoutError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            LayoutError::UnknownClass { object, class } => {
                write!(
                    f,
                    "object `{object}` has class `{class}`, which the spec does not declare"
                )
            }
            LayoutError::DuplicateId(id) => write!(f, "object id `{id}` appears twice"),
            LayoutError::WrongType {
                object,
                attr,
                expected,
            } => {
                write!(f, "`{object}.{attr}` must be a {}", expected.name())
            }
        }
    }
}

impl SlotFrame {
    /// Empty the frame for a new one, keeping its buffers.
    pub fn clear(&mut self, layout: &Layout) {
        self.t = f64::NAN;
        self.ego = None;
        self.objects.clear();
        self.slots.clear();
        self.ids.clear();
        self.index.clear();
        self.by_class.resize_with(layout.classes.len(), Vec::new);
        for v in &mut self.by_class {
            v.clear();
        }
    }

    /// Make this frame a copy of `other`, reusing the buffers (no allocation once they
    /// have grown).
    pub fn copy_from(&mut self, other: &SlotFrame) {
        self.t = other.t;
        self.ego = other.ego;
        self.objects.clone_from(&other.objects);
        self.slots.clone_from(&other.slots);
        self.ids.clone_from(&other.ids);
        self.by_class.clone_from(&other.by_class);
        self.index.clone_from(&other.index);
    }

    /// Whether both frames have the same objects (ids, classes, slots) and ego; only
    /// their values may differ.
    pub fn same_objects(&self, other: &SlotFrame) -> bool {
        self.ego == other.ego
            && self.objects == other.objects
            && self.slots.len() == other.slots.len()
            && self.ids == other.ids
            && self.by_class == other.by_class
    }

    /// Whether both frames hold the same frame: time, ego, objects (ids, classes) and
    /// every slot's value, a missing signal (NaN) equal to a missing one. What the
    /// decoders' paths are tested and fuzzed against each other with.
    pub fn same_frame(&self, other: &SlotFrame) -> bool {
        (self.t == other.t || (self.t.is_nan() && other.t.is_nan()))
            && self.ego == other.ego
            && self.by_class == other.by_class
            && self.objects.len() == other.objects.len()
            && (0..self.objects.len()).all(|i| {
                self.id(i) == other.id(i) && self.objects[i].class == other.objects[i].class
            })
            && self.slots.len() == other.slots.len()
            && (self.slots.iter().zip(&other.slots))
                .all(|(x, y)| x == y || (x.is_nan() && y.is_nan()))
    }

    /// Object `obj`'s id.
    pub fn id(&self, obj: usize) -> &str {
        let o = &self.objects[obj];
        &self.ids[o.id_start as usize..o.id_end as usize]
    }

    /// The index of the object with this id.
    pub fn find(&self, id: &str) -> Option<usize> {
        if self.objects.len() > INDEXED {
            // Two ids with one hash (never seen in practice) fall back to the scan.
            match self.index.get(&id_hash(id)) {
                Some(&i) if self.id(i as usize) == id => return Some(i as usize),
                None => return None,
                Some(_) => {}
            }
        }
        (0..self.objects.len()).find(|&i| self.id(i) == id)
    }

    /// Add an object with every slot missing (NaN); returns its index.
    pub fn push_object(
        &mut self,
        layout: &Layout,
        id: &str,
        class: ClassId,
    ) -> Result<usize, LayoutError> {
        if self.find(id).is_some() {
            return Err(LayoutError::DuplicateId(id.to_string()));
        }
        let base = self.slots.len() as u32;
        let id_start = self.ids.len() as u32;
        self.ids.push_str(id);
        self.slots
            .extend(std::iter::repeat_n(f64::NAN, layout.classes[class.0].width));
        self.objects.push(ObjRow {
            class,
            base,
            id_start,
            id_end: self.ids.len() as u32,
        });
        let i = self.objects.len() - 1;
        self.by_class[class.0].push(i as u32);
        if self.objects.len() == INDEXED + 1 {
            for j in 0..self.objects.len() {
                let h = id_hash(self.id(j));
                self.index.entry(h).or_insert(j as u32);
            }
        } else if self.objects.len() > INDEXED + 1 {
            let h = id_hash(id);
            self.index.entry(h).or_insert(i as u32);
        }
        Ok(i)
    }

    #[inline]
    /// The frame in the JSON Lines contract, as the monitor sees it: a missing signal
    /// (NaN) is left out, a boolean slot is `true` or `false`.
    pub fn to_frame(&self, layout: &Layout, ego: &str) -> Frame {
        use crate::frame::Object;
        let objects = (0..self.objects.len())
            .map(|o| {
                let row = self.objects[o];
                let cl = &layout.classes[row.class.0];
                let attrs = (0..cl.attr_name.len())
                    .filter_map(|a| {
                        let v = self.slot(o, cl.attr_slot[a]);
                        let value = match cl.attr_ty[a] {
                            Type::Vec2 => {
                                let y = self.slot(o, cl.attr_slot[a] + 1);
                                (!v.is_nan() && !y.is_nan()).then_some(Value::Vec2(v, y))
                            }
                            Type::Bool => (v == 0.0 || v == 1.0).then_some(Value::Bool(v == 1.0)),
                            _ => (!v.is_nan()).then_some(Value::Num(v)),
                        }?;
                        Some((cl.attr_name[a].clone(), value))
                    })
                    .collect();
                Object {
                    id: self.id(o).to_string(),
                    class: cl.name.clone(),
                    attrs,
                }
            })
            .collect();
        let ego = self.ego.map_or(ego.to_string(), |e| self.id(e).to_string());
        Frame {
            t: self.t,
            ego,
            objects,
        }
    }

    /// Slot `slot` of object `obj`.
    pub fn slot(&self, obj: usize, slot: usize) -> f64 {
        self.slots[self.objects[obj].base as usize + slot]
    }

    /// Set slot `slot` of object `obj`.
    pub fn set(&mut self, obj: usize, slot: usize, v: f64) {
        let b = self.objects[obj].base as usize;
        self.slots[b + slot] = v;
    }

    /// Lay out a frame of the native contract. Attributes the spec does not know are
    /// ignored: data may carry more signals than a model uses.
    pub fn fill(&mut self, layout: &Layout, frame: &Frame) -> Result<(), LayoutError> {
        self.clear(layout);
        self.t = frame.t;
        for o in &frame.objects {
            let class = layout
                .class(&o.class)
                .ok_or_else(|| LayoutError::UnknownClass {
                    object: o.id.clone(),
                    class: o.class.clone(),
                })?;
            let i = self.push_object(layout, &o.id, class)?;
            let cl = &layout.classes[class.0];
            for (name, v) in &o.attrs {
                let Some(nid) = layout.name_id(name) else {
                    continue;
                };
                let Some(a) = cl.attr_by_name_id(nid) else {
                    continue;
                };
                let s = cl.attr_slot[a];
                let wrong = || LayoutError::WrongType {
                    object: o.id.clone(),
                    attr: name.clone(),
                    expected: cl.attr_ty[a],
                };
                match (cl.attr_ty[a], v) {
                    (Type::Vec2, Value::Vec2(x, y)) => {
                        self.set(i, s, *x);
                        self.set(i, s + 1, *y);
                    }
                    (Type::Real | Type::Int, Value::Num(n)) => self.set(i, s, *n),
                    (Type::Bool, Value::Bool(b)) => self.set(i, s, f64::from(u8::from(*b))),
                    (Type::Bool, Value::Num(n)) if *n == 0.0 || *n == 1.0 => self.set(i, s, *n),
                    _ => return Err(wrong()),
                }
            }
        }
        self.ego = self.find(&frame.ego);
        Ok(())
    }
}

//! The values the monitor computes: three-valued truth with robustness ([`Val`]), a
//! binding of roles to frame objects, a context's verdict over its bindings, and the
//! atoms that need more than arithmetic (counts of objects in a region, distances to
//! ego). Both the tapes and the enumerating evaluator compute with these.

use tscx_model::eval::Truth;
use tscx_model::formula::CmpOp;
use tscx_model::layout::SlotFrame;

use crate::compile::{Compiled, CountAtom, MAX_ROLES, NO_SLOT};

/// The object of a role no binding has given one.
pub const UNBOUND: u32 = u32::MAX;

/// A binding: the frame object of each role, `UNBOUND` for roles not bound.
pub type Binding = [u32; MAX_ROLES];

/// A three-valued truth with its robustness: how far the frame is from flipping it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Val {
    /// The truth.
    pub truth: Truth,
    /// NaN when unknown.
    pub rob: f64,
}

impl Val {
    /// True, by an infinite margin.
    pub const TRUE: Val = Val {
        truth: Truth::True,
        rob: f64::INFINITY,
    };
    /// False, by an infinite margin.
    pub const FALSE: Val = Val {
        truth: Truth::False,
        rob: f64::NEG_INFINITY,
    };
    /// Unknown: no margin (NaN).
    pub const UNKNOWN: Val = Val {
        truth: Truth::Unknown,
        rob: f64::NAN,
    };

    /// A verdict without a margin: robustness ±∞ by the truth, NaN when unknown (a table
    /// by the truth's number: no branch).
    #[inline]
    pub fn of_truth(t: Truth) -> Val {
        const ROB: [f64; 3] = [Val::FALSE.rob, Val::UNKNOWN.rob, Val::TRUE.rob];
        Val {
            truth: t,
            rob: ROB[t as usize],
        }
    }

    /// A boolean slot: 1 is true, 0 false, anything else (NaN: missing) unknown.
    #[inline]
    pub fn of_bool(x: f64) -> Val {
        if x == 1.0 {
            Val::TRUE
        } else if x == 0.0 {
            Val::FALSE
        } else {
            Val::UNKNOWN
        }
    }

    /// Kleene's ∧; robustness is the minimum, and NaN when the result is unknown, as an
    /// unknown value has no margin (true ∧ unknown is not +∞ from the unknown's side).
    #[inline]
    pub(crate) fn and(self, o: Val) -> Val {
        let truth = self.truth.and(o.truth);
        Val {
            truth,
            rob: no_margin_if_unknown(truth, self.rob.min(o.rob)),
        }
    }

    /// Kleene's ∨; robustness is the maximum, NaN when the result is unknown.
    #[inline]
    pub(crate) fn or(self, o: Val) -> Val {
        let truth = self.truth.or(o.truth);
        Val {
            truth,
            rob: no_margin_if_unknown(truth, self.rob.max(o.rob)),
        }
    }

    #[inline]
    pub(crate) fn not(self) -> Val {
        Val {
            truth: self.truth.not(),
            rob: -self.rob,
        }
    }
}

/// The verdict of one context monitor on one frame.
#[derive(Clone, Debug)]
pub struct ContextVerdict {
    /// The context's truth over every binding.
    pub truth: Truth,
    /// Max over bindings (∃). Exact in exact mode; otherwise only its sign is
    /// meaningful (an upper bound from pruned enumeration, ±∞ from a truth-only tape).
    pub rob: f64,
    /// How many bindings satisfy the context.
    pub satisfying: u32,
    /// The satisfying binding whose objects are nearest to ego; only meaningful when the
    /// truth is true.
    pub best: Binding,
    best_dist: f64,
}

/// An unknown value's robustness is NaN; a known one keeps its margin.
#[inline]
fn no_margin_if_unknown(t: Truth, rob: f64) -> f64 {
    if t == Truth::Unknown {
        f64::NAN
    } else {
        rob
    }
}

/// A count atom's region under a binding: the road's bounds, the centre object and its
/// x.
pub(crate) type Region = (f64, f64, u32, f64);

impl ContextVerdict {
    /// Make this the verdict of `b`, the frame's only binding, whose value is `t`.
    #[inline]
    pub(crate) fn only(&mut self, t: Truth, b: &Binding) {
        let holds = t == Truth::True;
        self.truth = t;
        self.rob = Val::of_truth(t).rob;
        self.satisfying = u32::from(holds);
        if holds {
            self.best = *b;
            self.best_dist = 0.0;
        }
    }

    /// One complete binding's value: ∃ is max (NaN while the verdict is unknown); the
    /// nearest satisfying binding is kept.
    pub(crate) fn record(&mut self, v: Val, distance: impl FnOnce() -> f64, b: &Binding) {
        self.truth = self.truth.or(v.truth);
        self.rob = no_margin_if_unknown(self.truth, self.rob.max(v.rob));
        if v.truth == Truth::True {
            self.satisfying += 1;
            let distance = distance();
            if distance < self.best_dist {
                self.best_dist = distance;
                self.best = *b;
            }
        }
    }
}

impl Default for ContextVerdict {
    fn default() -> Self {
        ContextVerdict {
            truth: Truth::False,
            rob: f64::NEG_INFINITY,
            satisfying: 0,
            best: [UNBOUND; MAX_ROLES],
            best_dist: f64::INFINITY,
        }
    }
}

#[inline]
pub(crate) fn compare(v: f64, op: CmpOp) -> Val {
    if v.is_nan() {
        return Val {
            truth: Truth::Unknown,
            rob: f64::NAN,
        };
    }
    let (truth, rob) = match op {
        CmpOp::Gt => (v > 0.0, v),
        CmpOp::Ge => (v >= 0.0, v),
        CmpOp::Lt => (v < 0.0, -v),
        CmpOp::Le => (v <= 0.0, -v),
        CmpOp::Eq => (v == 0.0, -v.abs()),
        CmpOp::Ne => (v != 0.0, v.abs()),
    };
    Val {
        truth: Truth::from_bool(truth),
        rob,
    }
}

/// A role's signal under `b`; NaN for an unbound role.
#[inline]
pub(crate) fn get(f: &SlotFrame, b: &Binding, role: u16, slot: u16) -> f64 {
    let o = b[role as usize];
    if o == UNBOUND {
        return f64::NAN;
    }
    f.slot(o as usize, slot as usize)
}

/// Under an error model, how far an object's region edges move for object `o`: the
/// right line, the left line and the range, signed (out when widening). Zero without one.
#[inline]
fn moved(ca: &CountAtom, f: &SlotFrame, b: &Binding, o: u32) -> (f64, f64, f64) {
    let Some(e) = &ca.err else {
        return (0.0, 0.0, 0.0);
    };
    let at = |obj: u32, slot: u16| {
        if slot == NO_SLOT || obj == UNBOUND {
            0.0
        } else {
            f.slot(obj as usize, slot as usize)
        }
    };
    let road = b[ca.road as usize % MAX_ROLES];
    let centre = b[ca.centre as usize % MAX_ROLES];
    let (ex, ey) = (at(o, e.ex), at(o, e.ey));
    (
        e.sign * (ey + at(road, e.elo)),
        e.sign * (ey + at(road, e.ehi)),
        e.sign * (ex + at(centre, e.ecx)),
    )
}

/// A count atom's truth alone, in its region ([`count_region`]) under `b`.
pub(crate) fn count_truth(ca: &CountAtom, f: &SlotFrame, region: Region, b: &Binding) -> Truth {
    let (lo, hi, centre, cx) = region;
    let (mut sure, mut maybe) = (0u32, 0u32);
    for &o in &f.by_class[ca.class.0] {
        if o == centre {
            continue;
        }
        let y = f.slot(o as usize, ca.y as usize);
        let (dlo, dhi, dr) = moved(ca, f, b, o);
        let (lo, hi) = (lo - dlo, hi + dhi);
        // Kleene's ∧ of the lateral and the longitudinal test: false when either is
        // known false, unknown when neither is and one needs a missing signal.
        let known = !(lo.is_nan() || hi.is_nan() || y.is_nan());
        let mut inside = known && lo < y && y < hi;
        let mut outside = known && !inside;
        if let Some(range) = ca.range {
            let d = (f.slot(o as usize, ca.x as usize) - cx).abs();
            inside &= d <= range + dr;
            outside |= d > range + dr;
        }
        if outside {
            continue;
        }
        if inside {
            sure += 1;
        } else {
            maybe += 1;
        }
    }
    count_holds(ca, sure, maybe)
}

/// `#objects op n` when `sure` objects are in the region and `maybe` more may be:
/// known only if every count in between gives the same answer.
fn count_holds(ca: &CountAtom, sure: u32, maybe: u32) -> Truth {
    let n = f64::from(ca.n);
    let holds = |k: u32| tscx_model::eval::compare(f64::from(k), ca.op, n);
    let lo_v = holds(sure);
    if maybe == 0 || (sure..=sure + maybe).all(|k| holds(k) == lo_v) {
        Truth::from_bool(lo_v)
    } else {
        Truth::Unknown
    }
}

/// A count atom's region under `b`: the road's bounds, the centre object and its x.
pub(crate) fn count_region(ca: &CountAtom, f: &SlotFrame, b: &Binding) -> Region {
    let lo = get(f, b, ca.road, ca.lo);
    let hi = get(f, b, ca.road, ca.hi);
    (
        lo,
        hi,
        b[ca.centre as usize],
        get(f, b, ca.centre, ca.centre_x),
    )
}

pub(crate) fn count(ca: &CountAtom, f: &SlotFrame, b: &Binding) -> Val {
    let (lo, hi, centre, cx) = count_region(ca, f, b);
    let (mut sure, mut maybe) = (0u32, 0u32);
    // Robustness of "no object in the region": min over objects of −ρ(object in region).
    let mut rob_none = f64::INFINITY;
    for &o in &f.by_class[ca.class.0] {
        if o == centre {
            continue;
        }
        let y = f.slot(o as usize, ca.y as usize);
        let (dlo, dhi, dr) = moved(ca, f, b, o);
        let (lo, hi, range) = (lo - dlo, hi + dhi, ca.range.map(|r| r + dr));
        let mut inside = (y - lo).min(hi - y);
        let mut lat = if lo.is_nan() || hi.is_nan() || y.is_nan() {
            Truth::Unknown
        } else {
            Truth::from_bool(lo < y && y < hi)
        };
        if let Some(range) = range {
            let x = f.slot(o as usize, ca.x as usize);
            let d = (x - cx).abs();
            inside = inside.min(range - d);
            lat = lat.and(if d.is_nan() {
                Truth::Unknown
            } else {
                Truth::from_bool(d <= range)
            });
        }
        match lat {
            Truth::True => sure += 1,
            Truth::Unknown => maybe += 1,
            Truth::False => {}
        }
        rob_none = rob_none.min(-inside);
    }
    let truth = count_holds(ca, sure, maybe);
    let rob = match (ca.op, ca.n) {
        (CmpOp::Eq, 0) => rob_none,
        (CmpOp::Ne, 0) => -rob_none,
        _ => Val::of_truth(truth).rob,
    };
    let rob = if truth == Truth::Unknown {
        f64::NAN
    } else {
        rob
    };
    Val { truth, rob }
}

/// Sum of the distances from ego to the bound objects that have a position.
pub(crate) fn distance(c: &Compiled, f: &SlotFrame, b: &Binding) -> f64 {
    let Some(ex) = c.role_anchor[0] else {
        return 0.0;
    };
    let ego = b[0] as usize;
    let (x0, y0) = (f.slot(ego, ex as usize), f.slot(ego, ex as usize + 1));
    let mut d = 0.0;
    for (r, anchor) in c.role_anchor.iter().enumerate().skip(1) {
        let (Some(a), o) = (anchor, b[r]) else {
            continue;
        };
        if o == UNBOUND {
            continue;
        }
        let (x, y) = (
            f.slot(o as usize, *a as usize),
            f.slot(o as usize, *a as usize + 1),
        );
        let e = ((x - x0).powi(2) + (y - y0).powi(2)).sqrt();
        if e.is_finite() {
            d += e;
        }
    }
    d
}

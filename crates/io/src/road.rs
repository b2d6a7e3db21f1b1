//! The road frame from a map: map-frame positions become road coordinates (x along the
//! road in ego's driving direction, continuing across linked roads; y to the left), and
//! the line anchors of the road object become the lane boundaries at ego. Documented in
//! `docs/maps.md`.

use serde::Deserialize;
use tscx_map::{Network, RoadPos};
use tscx_model::layout::{Layout, SlotFrame};
use tscx_model::{Model, Type};

use crate::mapping::{locate_key, MappingError};

/// The `[map]` table of a mapping file.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MapSpec {
    /// The OpenDRIVE file, relative to the mapping file.
    pub file: String,
    /// The objects whose positions are in the map's frame (default: every object with
    /// a position).
    #[serde(default)]
    pub objects: Option<Vec<String>>,
    /// The object whose line anchors the map fills (default: the mapping's one object
    /// of a class with lanes, or, without one, every object of a class with lanes).
    #[serde(default)]
    pub road: Option<String>,
    /// The OpenDRIVE lane ids that fill the road object's lanes, right to left (default:
    /// the rightmost driving lanes of ego's carriageway).
    #[serde(default)]
    pub lanes: Option<Vec<i32>>,
    /// A real attribute holding each object's map-frame yaw (radians), replaced by the
    /// heading relative to the road.
    #[serde(default)]
    pub yaw: Option<String>,
}

/// One class's slots that the map rewrites.
#[derive(Clone, Debug, Default)]
struct ClassSlots {
    /// The x slot of the position anchor (y is the next one).
    pos: Option<usize>,
    yaw: Option<usize>,
    /// The line anchors, right to left, when the class has lanes.
    anchors: Vec<usize>,
}

/// Turns map-frame frames into road-frame frames, in place.
pub struct RoadStage {
    net: Network,
    classes: Vec<ClassSlots>,
    /// Object ids whose positions are map-frame; empty: all.
    objects: Vec<String>,
    road: Option<String>,
    lanes: Option<Vec<i32>>,
    /// Ego's map-frame position in the last frame (NaN when it had none): what a plan of
    /// the drive on the map draws.
    ego_map: std::cell::Cell<(f64, f64)>,
}

impl RoadStage {
    /// Resolve a `[map]` table against the spec. `text` and `file` are the mapping
    /// file's, for errors; `default_road` is the mapping's object of a class with lanes.
    pub fn new(
        spec: &MapSpec,
        net: Network,
        model: &Model,
        layout: &Layout,
        file: &str,
        text: &str,
        default_road: Option<String>,
    ) -> Result<RoadStage, MappingError> {
        let err = |key: &str, message: String| MappingError {
            file: file.to_string(),
            at: locate_key(text, key),
            message,
        };
        let mut classes = vec![ClassSlots::default(); layout.classes.len()];
        for (ci, c) in model.classes.iter().enumerate() {
            let cl = &layout.classes[ci];
            let slots = &mut classes[ci];
            slots.pos = model
                .position_anchor(tscx_model::ClassId(ci))
                .map(|a| cl.attr_slot[a.0]);
            if let Some(y) = &spec.yaw {
                slots.yaw = c
                    .attr(y)
                    .filter(|a| c.attrs[a.0].ty == Type::Real)
                    .map(|a| cl.attr_slot[a.0]);
            }
            if !c.lanes.is_empty() {
                // The lanes chained right to left: each one's left line is the next one's right.
                let mut order = vec![];
                let first = c
                    .lanes
                    .iter()
                    .find(|l| !c.lanes.iter().any(|m| m.hi == l.lo))
                    .ok_or_else(|| {
                        err(
                            "road",
                            format!("class `{}`: its lanes form a ring, not a road", c.name),
                        )
                    })?;
                order.push(first.lo);
                let mut cur = first;
                order.push(cur.hi);
                while let Some(next) = c.lanes.iter().find(|l| l.lo == cur.hi) {
                    if order.contains(&next.hi) {
                        break;
                    }
                    order.push(next.hi);
                    cur = next;
                }
                if order.len() != c.lanes.len() + 1 {
                    return Err(err(
                        "road",
                        format!("class `{}`: its lanes are not side by side (each lane's left line the next one's right)", c.name),
                    ));
                }
                slots.anchors = order.iter().map(|a| cl.attr_slot[a.0]).collect();
            }
        }
        if let Some(y) = &spec.yaw {
            if classes.iter().all(|c| c.yaw.is_none()) {
                return Err(err(
                    "yaw",
                    format!("`yaw = \"{y}\"`: no class of the spec has a real attribute `{y}`"),
                ));
            }
        }
        if let Some(lanes) = &spec.lanes {
            // A lane listed twice would make two of the road object's lanes one.
            let twice = (lanes.iter().enumerate()).find(|(k, id)| lanes[..*k].contains(id));
            if let Some((_, id)) = twice {
                return Err(err("lanes", format!("lane {id} is listed twice")));
            }
            for &id in lanes {
                let exists = (0..net.road_count()).any(|r| {
                    net.road(r)
                        .sections
                        .iter()
                        .any(|s| s.left.iter().chain(&s.right).any(|l| l.id == id))
                });
                if !exists {
                    return Err(err(
                        "lanes",
                        format!("lane {id} is on no road of {}", net.file),
                    ));
                }
            }
        }
        Ok(RoadStage {
            net,
            classes,
            objects: spec.objects.clone().unwrap_or_default(),
            road: spec.road.clone().or(default_road),
            lanes: spec.lanes.clone(),
            ego_map: std::cell::Cell::new((f64::NAN, f64::NAN)),
        })
    }

    /// The road network the stage locates positions on.
    pub fn network(&self) -> &Network {
        &self.net
    }

    /// Ego's map-frame position in the last frame applied.
    pub fn ego_map(&self) -> (f64, f64) {
        self.ego_map.get()
    }

    fn mapped(&self, id: &str) -> bool {
        self.objects.is_empty() || self.objects.iter().any(|o| o == id)
    }

    /// Rewrite a frame's map-frame positions (and yaws) in road coordinates, and fill
    /// the road object's line anchors at ego. An object on no road, or on a road ego's
    /// is not linked to, gets missing positions: its verdicts become unknown.
    pub fn apply(&self, f: &mut SlotFrame) {
        self.ego_map.set((f64::NAN, f64::NAN));
        let ego = f.ego.and_then(|e| {
            let cs = &self.classes[f.objects[e].class.0];
            let p = cs.pos?;
            let base = f.objects[e].base as usize;
            let (x, y) = (f.slots[base + p], f.slots[base + p + 1]);
            self.ego_map.set((x, y));
            self.net.locate(x, y)
        });
        // Ego drives along the chain on its right-hand side (right-hand traffic), or
        // against it on the other; yaw, where given, decides.
        let sign = ego.map_or(1.0, |p| {
            let e = f.ego.unwrap_or(0);
            let cs = &self.classes[f.objects[e].class.0];
            match cs.yaw.map(|y| f.slots[f.objects[e].base as usize + y]) {
                Some(yaw) if yaw.is_finite() => {
                    if self.net.relative_heading(&p, yaw).abs() <= std::f64::consts::FRAC_PI_2 {
                        1.0
                    } else {
                        -1.0
                    }
                }
                _ => {
                    if p.chain_t <= 0.0 {
                        1.0
                    } else {
                        -1.0
                    }
                }
            }
        });
        for o in 0..f.objects.len() {
            let (class, base) = (f.objects[o].class.0, f.objects[o].base as usize);
            let cs = &self.classes[class];
            if let Some(p) = cs.pos.filter(|_| self.mapped(f.id(o))) {
                let here = if Some(o) == f.ego {
                    ego
                } else {
                    self.net.locate(f.slots[base + p], f.slots[base + p + 1])
                };
                let on = here.filter(|h| ego.is_some_and(|e| e.chain == h.chain));
                let (x, y) = on.map_or((f64::NAN, f64::NAN), |h| {
                    (sign * h.chain_s, sign * h.chain_t)
                });
                f.slots[base + p] = x;
                f.slots[base + p + 1] = y;
                if let Some(ys) = cs.yaw {
                    let yaw = f.slots[base + ys];
                    f.slots[base + ys] = match on {
                        Some(h) if yaw.is_finite() => {
                            let r = self.net.relative_heading(&h, yaw);
                            if sign > 0.0 {
                                r
                            } else {
                                (r + std::f64::consts::TAU).rem_euclid(std::f64::consts::TAU)
                                    - std::f64::consts::PI
                            }
                        }
                        _ => f64::NAN,
                    };
                }
            }
        }
        // The road object named, or else every object of a class with lanes.
        let named = self.road.as_deref().map(|r| f.find(r));
        for road in 0..f.objects.len() {
            let (class, base) = (f.objects[road].class.0, f.objects[road].base as usize);
            let anchors = &self.classes[class].anchors;
            let chosen = match named {
                Some(n) => n == Some(road),
                None => !anchors.is_empty(),
            };
            if !chosen {
                continue;
            }
            let filled = ego.is_some_and(|e| self.boundaries(&e, sign, f, base, anchors));
            if !filled {
                for &slot in anchors {
                    f.slots[base + slot] = f64::NAN;
                }
            }
        }
    }

    /// Write the `slots.len()` line anchors at ego, right to left in ego's driving
    /// direction, into the road object's slots; false when the lanes there do not fit.
    fn boundaries(
        &self,
        ego: &RoadPos,
        sign: f64,
        f: &mut SlotFrame,
        base: usize,
        slots: &[usize],
    ) -> bool {
        let ch = self.net.chain(ego.road);
        // Lateral position in ego's frame: chain direction, then ego's.
        let lat = |t: f64| sign * ch.dir * t;
        let n = slots.len();
        // The lanes as (right edge, left edge) in ego's frame, right to left; a few.
        let mut chosen = [(0.0f64, 0.0f64); 16];
        let mut k = 0;
        let side = ego.lane.signum();
        let ids = self.lanes.as_deref();
        self.net.lanes_into(ego.road, ego.s, |id, kind, a, b| {
            let wanted = match ids {
                Some(ids) => ids.contains(&id),
                None => id.signum() == side && kind == "driving",
            };
            if wanted && k < chosen.len() {
                chosen[k] = (lat(a).min(lat(b)), lat(a).max(lat(b)));
                k += 1;
            }
        });
        let lanes = &mut chosen[..k];
        lanes.sort_by(|a, b| a.0.total_cmp(&b.0));
        let lanes: &[(f64, f64)] = match ids {
            // Every lane named must be there.
            Some(ids) if ids.len() != k => return false,
            Some(_) => lanes,
            // The rightmost driving lanes.
            None => &lanes[..k.min(n.saturating_sub(1))],
        };
        if lanes.len() + 1 != n {
            return false;
        }
        f.slots[base + slots[0]] = lanes[0].0;
        for (j, l) in lanes.iter().enumerate() {
            f.slots[base + slots[j + 1]] = l.1;
        }
        true
    }
}

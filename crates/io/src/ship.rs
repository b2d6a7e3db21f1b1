//! The own ship's frame, for data at sea: positions in WGS 84 latitude and longitude (as
//! AIS reports them) become metres in a frame that moves and turns with ego, x ahead
//! along its course and y to port; courses become courses relative to ego's. Distances
//! and bearings are geodesics on the WGS 84 ellipsoid (GeographicLib's algorithms, by
//! the `geographiclib-rs` crate), so the frame is exact at any range AIS reaches, and
//! the contexts of a spec stay linear: "on our starboard bow" is `other.pos.y < 0`.
//! Documented in `docs/mapping.md`.

use geographiclib_rs::{Geodesic, InverseGeodesic};
use serde::Deserialize;
use tscx_model::layout::{Layout, SlotFrame};
use tscx_model::{Model, Type};

use crate::mapping::{locate_key, MappingError};

/// The `[own_ship]` table of a mapping file.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OwnShipSpec {
    /// The real attribute holding each vessel's course over ground (after the mapping's
    /// unit conversion: radians, clockwise from north); it becomes the course relative to
    /// ego's, clockwise, in [0, 2π).
    pub course: String,
    /// The objects whose positions are latitude and longitude (default: every object
    /// with a position).
    #[serde(default)]
    pub objects: Option<Vec<String>>,
}

/// One class's slots the stage rewrites.
#[derive(Clone, Copy, Debug, Default)]
struct ClassSlots {
    /// The x slot of the position anchor (longitude; latitude is the next one).
    pos: Option<usize>,
    course: Option<usize>,
}

/// Turns frames of latitudes and longitudes into the own ship's frame, in place.
pub struct ShipStage {
    geodesic: Geodesic,
    classes: Vec<ClassSlots>,
    /// Object ids whose positions are geodetic; empty: all.
    objects: Vec<String>,
}

impl ShipStage {
    /// Resolve an `[own_ship]` table against the spec; `file` and `text` are the mapping
    /// file's, for errors.
    pub fn new(
        spec: &OwnShipSpec,
        model: &Model,
        layout: &Layout,
        file: &str,
        text: &str,
    ) -> Result<ShipStage, MappingError> {
        let mut classes = vec![ClassSlots::default(); layout.classes.len()];
        for (ci, c) in model.classes.iter().enumerate() {
            let cl = &layout.classes[ci];
            classes[ci] = ClassSlots {
                pos: model
                    .position_anchor(tscx_model::ClassId(ci))
                    .map(|a| cl.attr_slot[a.0]),
                course: c
                    .attr(&spec.course)
                    .filter(|a| c.attrs[a.0].ty == Type::Real)
                    .map(|a| cl.attr_slot[a.0]),
            };
        }
        if classes.iter().all(|c| c.course.is_none()) {
            return Err(MappingError {
                file: file.to_string(),
                at: locate_key(text, "course"),
                message: format!(
                    "`course = \"{}\"`: no class of the spec has a real attribute `{}`",
                    spec.course, spec.course
                ),
            });
        }
        Ok(ShipStage {
            geodesic: Geodesic::wgs84(),
            classes,
            objects: spec.objects.clone().unwrap_or_default(),
        })
    }

    fn geodetic(&self, id: &str) -> bool {
        self.objects.is_empty() || self.objects.iter().any(|o| o == id)
    }

    /// Rewrite a frame's latitudes and longitudes (degrees, in `pos.y` and `pos.x`) as
    /// metres in ego's frame, and its courses as courses relative to ego's. A position
    /// off the globe (|latitude| > 90°, |longitude| > 180°), or a frame without ego's
    /// position or course, gives missing values: the verdicts that need them are unknown.
    pub fn apply(&self, f: &mut SlotFrame) {
        let at = |f: &SlotFrame, o: usize| {
            let cs = self.classes[f.objects[o].class.0];
            let base = f.objects[o].base as usize;
            let pos = cs.pos.map(|p| (f.slots[base + p + 1], f.slots[base + p]));
            let course = cs.course.map(|c| f.slots[base + c]);
            (pos.filter(|&(lat, lon)| on_globe(lat, lon)), course)
        };
        let (own, own_course) = match f.ego.map(|e| at(f, e)) {
            Some((Some(p), Some(c))) if c.is_finite() => (Some(p), c),
            _ => (None, f64::NAN),
        };
        for o in 0..f.objects.len() {
            let cs = self.classes[f.objects[o].class.0];
            let base = f.objects[o].base as usize;
            let (pos, course) = at(f, o);
            if let Some(c) = cs.course {
                f.slots[base + c] = match course {
                    Some(c) if own.is_some() => (c - own_course).rem_euclid(std::f64::consts::TAU),
                    _ => f64::NAN,
                };
            }
            let Some(p) = cs.pos.filter(|_| self.geodetic(f.id(o))) else {
                continue;
            };
            let (x, y) = match (own, pos) {
                (Some(_), _) if Some(o) == f.ego => (0.0, 0.0),
                (Some((lat0, lon0)), Some((lat, lon))) => {
                    let (s12, azi1, _, _): (f64, f64, f64, f64) =
                        self.geodesic.inverse(lat0, lon0, lat, lon);
                    // Bearing relative to the bow, clockwise; y is to port.
                    let b = azi1.to_radians() - own_course;
                    (s12 * b.cos(), -s12 * b.sin())
                }
                _ => (f64::NAN, f64::NAN),
            };
            f.slots[base + p] = x;
            f.slots[base + p + 1] = y;
        }
    }
}

fn on_globe(lat: f64, lon: f64) -> bool {
    (-90.0..=90.0).contains(&lat) && (-180.0..=180.0).contains(&lon)
}

#[cfg(test)]
mod tests {
    use super::*;
    use geographiclib_rs::DirectGeodesic;
    use tscx_model::frame::{Frame, Object, Value};
    use tscx_model::{load, SourceFile};

    const SPEC: &str = "class Vessel {\n  pos: vec2 [m]\n  v: real [m/s]\n  course: real [rad]\n}\nego: Vessel\nrole other: Vessel\nsituation S { other.pos.x > 0 }\nmanoeuvre M = node { other.pos.x > 0 }\nmanoeuvre N = node { other.pos.x < 0 }\nexplanation E { context S expectable M unexpectable N }\n";

    fn vessel(id: &str, lat: f64, lon: f64, course_deg: f64) -> Object {
        Object {
            id: id.into(),
            class: "Vessel".into(),
            attrs: vec![
                ("pos".into(), Value::Vec2(lon, lat)),
                ("v".into(), Value::Num(5.0)),
                ("course".into(), Value::Num(course_deg.to_radians())),
            ],
        }
    }

    fn stage(model: &Model, layout: &Layout) -> ShipStage {
        let spec = OwnShipSpec {
            course: "course".into(),
            objects: None,
        };
        ShipStage::new(&spec, model, layout, "m.toml", "").expect("resolves")
    }

    fn own_frame(own_course: f64, bearing: f64, range: f64, other_course: f64) -> Vec<f64> {
        let model = load(&SourceFile::new("v.tsc", SPEC)).model.expect("checks");
        let layout = Layout::new(&model);
        let (lat0, lon0) = (54.3, 10.15); // Kiel Fjord
        let (lat, lon): (f64, f64) =
            Geodesic::wgs84().direct(lat0, lon0, own_course + bearing, range);
        let frame = Frame {
            t: 0.0,
            ego: "own".into(),
            objects: vec![
                vessel("own", lat0, lon0, own_course),
                vessel("tgt", lat, lon, other_course),
            ],
        };
        let mut sf = SlotFrame::default();
        sf.fill(&layout, &frame).expect("lays out");
        stage(&model, &layout).apply(&mut sf);
        sf.slots
    }

    #[test]
    fn a_vessel_is_placed_by_range_and_bearing_from_the_bow() {
        // 2 km fine on the starboard bow (30° right of the bow), heading north-west while
        // we head east: in our frame x = 2000 cos 30°, y = −2000 sin 30° (starboard), and
        // its course relative to ours is 315° − 90° = 225°.
        let s = own_frame(90.0, 30.0, 2000.0, 315.0);
        // Slots: own pos.x, pos.y, v, course; then the other's.
        assert!(s[0].abs() < 1e-9 && s[1].abs() < 1e-9 && s[3].abs() < 1e-12);
        assert!(
            (s[4] - 2000.0 * 30f64.to_radians().cos()).abs() < 1e-6,
            "{s:?}"
        );
        assert!((s[5] + 1000.0).abs() < 1e-6, "{s:?}");
        assert!((s[7] - 225f64.to_radians()).abs() < 1e-12, "{s:?}");
        // Dead astern, on a course just west of ours: behind us, relative course near 2π.
        let s = own_frame(10.0, 180.0, 500.0, 5.0);
        assert!((s[4] + 500.0).abs() < 1e-6 && s[5].abs() < 1e-6, "{s:?}");
        assert!((s[7] - 355f64.to_radians()).abs() < 1e-12, "{s:?}");
    }

    #[test]
    fn positions_off_the_globe_or_without_ego_become_missing() {
        let model = load(&SourceFile::new("v.tsc", SPEC)).model.expect("checks");
        let layout = Layout::new(&model);
        let frame = Frame {
            t: 0.0,
            ego: "own".into(),
            objects: vec![
                vessel("own", 54.3, 10.15, 0.0),
                vessel("tgt", 91.0, 10.0, 0.0),
            ],
        };
        let mut sf = SlotFrame::default();
        sf.fill(&layout, &frame).unwrap();
        stage(&model, &layout).apply(&mut sf);
        assert!(sf.slots[4].is_nan() && sf.slots[5].is_nan());
        assert_eq!(sf.slots[7], 0.0, "its course is still known");
        let frame = Frame {
            t: 0.0,
            ego: "own".into(),
            objects: vec![
                vessel("own", 54.3, 181.0, 0.0),
                vessel("tgt", 54.0, 10.0, 0.0),
            ],
        };
        sf.fill(&layout, &frame).unwrap();
        stage(&model, &layout).apply(&mut sf);
        assert!(
            sf.slots.iter().skip(4).all(|v| v.is_nan() || *v == 5.0),
            "{:?}",
            sf.slots
        );
    }

    #[test]
    fn a_course_attribute_no_class_has_is_refused() {
        let model = load(&SourceFile::new("v.tsc", SPEC)).model.expect("checks");
        let layout = Layout::new(&model);
        let spec = OwnShipSpec {
            course: "heading".into(),
            objects: None,
        };
        let text = "[own_ship]\ncourse = \"heading\"\n";
        let e = ShipStage::new(&spec, &model, &layout, "m.toml", text)
            .err()
            .expect("refused");
        assert_eq!(e.at, Some((2, 1)));
        assert!(e
            .message
            .contains("no class of the spec has a real attribute `heading`"));
    }
}

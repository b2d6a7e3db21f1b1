//! One node (a spatial view) drawn in TSC's visual syntax: the invariant node's frame, the
//! road and its line anchors, nowhere- and somewhere-boxes, velocity arrows, distance lines,
//! the symbols with their blobs, and the clauses no symbol shows.

use std::collections::BTreeMap;

use tscx_model::ast::SpeedRel;
use tscx_model::formula::CmpOp;
use tscx_model::{ClassId, ElementKind, Model, Node, NodeId, RoleId};

use crate::layout::*;
use crate::style::palette::*;
use crate::style::{text_width, Paint, Rect, Stroke, Text};
use crate::svg::{Label, Svg};
use crate::{colour, Picture};

const FRAME: Paint = Paint::fill(WHITE)
    .stroke(Stroke::new(INK, 1.5))
    .radius(10.0);
const LINE_ANCHOR: Stroke = Stroke::new(SLATE, 2.0);
const NOWHERE_BOX: Paint = Paint::fill(NOWHERE_FILL)
    .stroke(Stroke::new(RED, 1.5).dash("6,4"))
    .radius(4.0);
const CROSS: Stroke = Stroke::new(RED, 3.0);
const SOMEWHERE_BOX: Paint = Paint::NONE
    .stroke(Stroke::new(SLATE, 1.2).dash("4,3"))
    .radius(6.0);
const DISTANCE: Stroke = Stroke::new(INK, 1.5);
const DISTANCE_LEAD: Stroke = Stroke::new(MUTED, 1.0).dash("2,3");

/// Who a node's picture is drawn for.
#[derive(Clone, Copy, Default)]
pub enum Audience<'a> {
    /// An engineer: the spec's names for the roles, the lines and the node, the relation
    /// words on the velocity arrows, bounds by their parameters' names, and the clauses no
    /// symbol shows listed under the canvas.
    #[default]
    Engineer,
    /// A passenger: objects named as people name them, bounds by their values, text
    /// 1.4 times as large (the pictures are shown small), and nothing that the words
    /// beside the picture say better (names of the node and the lines, relation words,
    /// clauses).
    Passenger(&'a dyn Plain),
}

/// How a passenger's picture names what it shows, in the passenger's language.
pub trait Plain {
    /// The word on a role's symbol, short enough for a car: "we", "van".
    fn object(&self, role: RoleId) -> String;
    /// The caption of a nowhere-box without objects of `class`, within a distance
    /// ("50 m") or anywhere: "no car within 50 m".
    fn nowhere(&self, class: ClassId, within: Option<&str>) -> String;
}

/// A passenger's picture sets its text this much larger: at least 9 px on a 1280×720
/// screen.
const PASSENGER_TEXT: f64 = 1.4;
/// A passenger's name longer than this goes under the car rather than on it.
const ON_A_CAR: usize = 4;

/// Draw one node (a spatial view).
pub fn node(model: &Model, id: NodeId) -> Picture {
    node_for(model, id, 0.0, Audience::Engineer)
}

/// A node's picture at least `height` tall: the nodes of a sequence share one height, so
/// that their roads line up.
pub fn node_at_least(model: &Model, id: NodeId, height: f64) -> Picture {
    node_for(model, id, height, Audience::Engineer)
}

/// A node's picture for an audience, at least `height` tall.
pub fn node_for(model: &Model, id: NodeId, height: f64, audience: Audience) -> Picture {
    let n = &model.nodes[id.0];
    let mut l = NodeLayout::new(model, n);
    l.height = l.height.max(height);
    let engineer = matches!(audience, Audience::Engineer);
    let mut s = if engineer {
        Svg::default()
    } else {
        Svg::with_text_scale(PASSENGER_TEXT)
    };
    s.open_group("node", &[("data-node", n.name.as_deref().unwrap_or(""))]);
    frame(&mut s, n, &l, engineer);
    road(&mut s, &l, engineer);
    sea(&mut s, &l);
    nowhere_boxes(&mut s, model, n, &l, audience);
    somewhere_boxes(&mut s, &l);
    velocities(&mut s, n, &l, engineer);
    distance_lines(&mut s, model, n, &l, engineer);
    symbols(&mut s, model, n, &l, audience);
    // What no symbol shows, under the canvas.
    if engineer {
        let mut y = l.road_bottom + 18.0;
        for line in &l.list {
            s.text((PAD, y), line, Text::new(12.5, INK), "clause");
            y += LINE_TEXT;
        }
    }
    s.close_group();
    Picture {
        svg: s.finish(),
        width: l.width,
        height: l.height,
    }
}

/// The invariant node's frame; its name and duration sit in the bottom corners, clear of
/// distance lines.
fn frame(s: &mut Svg, n: &Node, l: &NodeLayout, named: bool) {
    let (width, height) = (l.width, l.height);
    s.rect(
        Rect::new(2.0, 2.0, width - 4.0, height - 4.0),
        FRAME,
        "node-frame",
    );
    if let Some(name) = n.name.as_ref().filter(|_| named) {
        let at = (width - PAD, height - 9.0);
        s.text(at, name, Text::new(12.0, MUTED).end(), "node-name");
    }
    if n.min_duration > 0.0 {
        let d = format!("≥ {} s", tscx_model::formula::fmt_num(n.min_duration));
        s.text((PAD, height - 9.0), &d, Text::new(13.0, SLATE), "duration");
    }
}

/// The road surface, the shoulder when an object is on it, and the line anchors (named
/// if `named`).
fn road(s: &mut Svg, l: &NodeLayout, named: bool) {
    let Some(rd) = &l.road else { return };
    let w = l.width - 2.0 * PAD;
    if l.shoulder {
        let r = Rect::new(PAD, l.line_y(0), w, l.road_bottom - l.line_y(0));
        s.rect(r, Paint::fill(SHOULDER), "shoulder");
    }
    let top = l.line_y(l.n_lines - 1);
    s.rect(
        Rect::new(PAD, top, w, l.line_y(0) - top),
        Paint::fill(ROAD),
        "road",
    );
    for k in 0..l.n_lines {
        let y = l.line_y(k);
        let stroke = if rd.styles[k as usize] == "dashed" {
            LINE_ANCHOR.dash("10,8")
        } else {
            LINE_ANCHOR
        };
        s.line((PAD, y), (l.width - PAD, y), stroke, "line-anchor");
        if !named {
            continue;
        }
        let name = &rd.names[k as usize];
        s.text(
            (PAD + 4.0, y - 4.0),
            name,
            Text::new(10.0, MUTED),
            "anchor-name",
        );
    }
}

/// Open water round ego, with a range ring at the radius the other ships stand on and
/// ego's heading line (ahead is right, port is up).
fn sea(s: &mut Svg, l: &NodeLayout) {
    if !l.sea {
        return;
    }
    let w = l.width - 2.0 * PAD;
    let (top, bottom) = (l.top, l.road_bottom - 8.0);
    s.rect(
        Rect::new(PAD, top, w, bottom - top),
        Paint::fill(SEA),
        "sea",
    );
    let cy = (top + bottom) / 2.0 + 2.0;
    let cx = l.width / 2.0;
    s.circle((cx, cy), SEA_R, "none", SEA_RING, "range-ring");
    s.line(
        (PAD, cy),
        (l.width - PAD, cy),
        Stroke::new(SEA_RING, 1.0).dash("6,5"),
        "heading-line",
    );
    for (at, label) in [
        ((l.width - PAD - 4.0, cy - 5.0), "ahead"),
        ((cx + 4.0, top + 13.0), "port"),
        ((cx + 4.0, bottom - 5.0), "starboard"),
    ] {
        let t = if label == "ahead" {
            Text::new(10.0, MUTED).end()
        } else {
            Text::new(10.0, MUTED)
        };
        s.text(at, label, t, "bearing-name");
    }
}

/// Nowhere-boxes: the region with a crossed-out symbol and what it excludes.
fn nowhere_boxes(s: &mut Svg, model: &Model, n: &Node, l: &NodeLayout, audience: Audience) {
    let Some(rd) = &l.road else { return };
    for e in &n.elements {
        let ElementKind::Nowhere(r) = &e.kind else {
            continue;
        };
        let (Some(a), Some(b)) = (
            rd.lines.iter().position(|x| *x == r.lo.attr),
            rd.lines.iter().position(|x| *x == r.hi.attr),
        ) else {
            continue;
        };
        let centre = l
            .placed
            .iter()
            .find(|p| p.role == r.centre)
            .map_or(l.width / 2.0, |p| p.x);
        let (bx0, bx1) = (
            (centre - SLOT * 0.9).max(PAD + 4.0),
            (centre + SLOT * 1.6).min(l.width - PAD - 4.0),
        );
        let (by0, by1) = (l.line_y(b as i64) + 4.0, l.line_y(a as i64) - 4.0);
        s.rect(
            Rect::new(bx0, by0, bx1 - bx0, by1 - by0),
            NOWHERE_BOX,
            "nowhere-box",
        );
        let within = r.within.as_ref().map(|w| length(model, w));
        let what = match (audience, within) {
            (Audience::Passenger(plain), within) => plain.nowhere(r.class, within.as_deref()),
            (Audience::Engineer, within) => {
                let class = model.classes[r.class.0].name.to_lowercase();
                match within {
                    Some(w) => format!("no {class} within {w}"),
                    None => format!("no {class}"),
                }
            }
        };
        // The caption top right, set smaller where it would reach the crossed-out symbol
        // at the box's left end; the symbol in the middle, or midway left of the caption.
        let room = bx1 - bx0 - 6.0 - 62.0;
        let caption = (room / text_width(&what, s.text_scale())).min(11.0);
        let caption_left = bx1 - 6.0 - text_width(&what, caption * s.text_scale());
        let cx = ((bx0 + bx1) / 2.0)
            .min((bx0 + caption_left) / 2.0)
            .max(bx0 + 28.0);
        let cy = (by0 + by1) / 2.0;
        let size = (CAR_L * 0.8, CAR_W * 0.8);
        s.car((cx, cy), size, CROSSED, Label::None, "symbol crossed", "");
        s.line(
            (cx - 24.0, cy - 14.0),
            (cx + 24.0, cy + 14.0),
            CROSS,
            "cross",
        );
        s.line(
            (cx - 24.0, cy + 14.0),
            (cx + 24.0, cy - 14.0),
            CROSS,
            "cross",
        );
        let style = Text::new((caption * 10.0).floor() / 10.0, RED).end();
        s.text((bx1 - 6.0, by0 + 13.0), &what, style, "nowhere-label");
    }
}

fn somewhere_boxes(s: &mut Svg, l: &NodeLayout) {
    for p in l.placed.iter().filter(|p| p.boxed) {
        let (y0, y1) = (l.line_y(p.band.1) + 3.0, l.line_y(p.band.0) - 3.0);
        let r = Rect::new(p.x - CAR_L / 2.0 - 12.0, y0, CAR_L + 24.0, y1 - y0);
        s.rect(r, SOMEWHERE_BOX, "somewhere-box");
    }
}

/// Velocity relations: arrow lengths show which is faster; the relation is written on the
/// arrow of the car it speaks of (if `worded`).
fn velocities(s: &mut Svg, n: &Node, l: &NodeLayout, worded: bool) {
    let mut arrows: BTreeMap<RoleId, (f64, Option<&str>)> = BTreeMap::new();
    for e in &n.elements {
        let ElementKind::Speed { a, rel, b } = &e.kind else {
            continue;
        };
        let (la, lb, label) = match rel {
            SpeedRel::Faster => (44.0, 20.0, "faster"),
            SpeedRel::Slower => (20.0, 44.0, "slower"),
            SpeedRel::NotFaster => (24.0, 34.0, "not faster"),
            SpeedRel::NotSlower => (34.0, 24.0, "not slower"),
        };
        arrows.insert(*a, (la, Some(label)));
        arrows.entry(*b).or_insert((lb, None));
    }
    for p in &l.placed {
        if let Some((len, label)) = arrows.get(&p.role) {
            let x = p.x + CAR_L / 2.0 + 3.0;
            s.arrow((x, p.y), (x + len, p.y), INK, "velocity");
            if let Some(label) = label.filter(|_| worded) {
                let style = Text::new(10.0, INK);
                // Outside a somewhere-box's dashed border, so that the border does not
                // strike through the word.
                let lx = if p.boxed {
                    p.x + CAR_L / 2.0 + 15.0
                } else {
                    x + 2.0
                };
                // Just above the arrow, unless a lane line runs along it (a car between
                // two lanes): then higher, clear of the line.
                let on_line = (0..l.n_lines).any(|k| (l.line_y(k) - p.y).abs() < 10.0);
                let ly = if on_line { p.y - 16.0 } else { p.y - 5.0 };
                s.text((lx, ly), label, style, "velocity-label");
            }
        }
    }
}

/// Distance lines, stacked above the road: the spatial view's, and raw clauses that say
/// the same. Bounds by their parameters' names if `by_name`, else by value.
fn distance_lines(s: &mut Svg, model: &Model, n: &Node, l: &NodeLayout, by_name: bool) {
    let mut lines: Vec<(RoleId, RoleId, CmpOp, String)> = Vec::new();
    let bound = |t: &tscx_model::formula::Term| {
        if by_name {
            bound_text(model, t)
        } else {
            length(model, t)
        }
    };
    for e in &n.elements {
        match &e.kind {
            ElementKind::Distance { a, b, op, bound: d } => lines.push((*a, *b, *op, bound(d))),
            ElementKind::Raw | ElementKind::Attribute => {
                lines.extend(raw_distance(&e.clause).map(|(a, b, op, d)| (a, b, op, bound(d))))
            }
            _ => {}
        }
    }
    let mut stacked = 0.0;
    for (a, b, op, bound) in &lines {
        let (Some(pa), Some(pb)) = (
            l.placed.iter().find(|p| p.role == *a),
            l.placed.iter().find(|p| p.role == *b),
        ) else {
            continue;
        };
        let y = l.top - 14.0 - stacked;
        stacked += 16.0;
        let (x1, x2) = (pa.x, pb.x);
        s.line((x1, y), (x2, y), DISTANCE, "distance-line");
        s.line((x1, y - 6.0), (x1, y + 6.0), DISTANCE, "distance-tick");
        s.line((x2, y - 6.0), (x2, y + 6.0), DISTANCE, "distance-tick");
        let lead_a = (x1, pa.y - CAR_W / 2.0);
        let lead_b = (x2, pb.y - CAR_W / 2.0);
        s.line((x1, y + 6.0), lead_a, DISTANCE_LEAD, "distance-lead");
        s.line((x2, y + 6.0), lead_b, DISTANCE_LEAD, "distance-lead");
        let label = format!("{} {bound}", op.symbol());
        let style = Text::new(13.0, INK).middle();
        s.text(((x1 + x2) / 2.0, y - 5.0), &label, style, "distance-label");
    }
}

/// The objects' symbols in their role colours, with the blobs of the boolean attributes
/// the node requires on.
fn symbols(s: &mut Svg, model: &Model, n: &Node, l: &NodeLayout, audience: Audience) {
    let blobs = required_on(model, n);
    for p in &l.placed {
        let class = model.roles[p.role.0].class;
        let sym = &model.symbols.classes[class.0];
        let name = &model.roles[p.role.0].name;
        let said = match audience {
            Audience::Engineer => name.clone(),
            Audience::Passenger(plain) => plain.object(p.role),
        };
        let label = match audience {
            Audience::Passenger(_) if said.chars().count() > ON_A_CAR => Label::Under(&said),
            _ => Label::On(&said),
        };
        let fill = role_colour(model, p.role);
        let class = format!("symbol {}", sym.shape);
        if sym.shape == "person" {
            s.person((p.x, p.y), CAR_W, &fill, label, &class, name);
        } else if sym.shape == "ship" {
            s.ship(
                (p.x, p.y),
                (CAR_L, CAR_W * 0.8),
                p.heading,
                &fill,
                label,
                &class,
                name,
            );
        } else {
            s.car((p.x, p.y), (CAR_L, CAR_W), &fill, label, &class, name);
        }
        for (r, attr) in &blobs {
            if *r != p.role {
                continue;
            }
            if let Some((_, at, c)) = sym.blobs.iter().find(|b| b.0 == *attr) {
                let at = blob_position(at, p.x, p.y);
                s.circle(at, 6.0, colour(c), BLOB_EDGE, "blob");
            }
        }
    }
}

//! Pictures and reports: the paper's Explain phase.
//!
//! Every node is drawn in TSC's visual syntax from the spec's symbol dictionary alone: the
//! road with its line anchors, cars in their role colours, indicator blobs, somewhere- and
//! nowhere-boxes, distance lines with their bounds, velocity arrows, and the clauses no
//! symbol shows listed under the canvas. The layout is derived from the elements: lanes
//! give y, orderings and distance lines give x. Sequence charts run left to right; an
//! explanation follows the paper's table: context, then the expectable manoeuvres (blue
//! frame for several, green for one), then the unexpectable ones (red).

pub mod report;
mod svg;

use std::collections::BTreeMap;

use tscx_model::ast::SpeedRel;
use tscx_model::formula::{CmpOp, Comp, Formula, Term, Var};
use tscx_model::{Chart, ElementKind, Explanation, Model, NodeId, RoleId};

use svg::Svg;
pub use svg::{colour, escape};

const LANE_H: f64 = 46.0;
const CAR_L: f64 = 56.0;
const CAR_W: f64 = 26.0;
const SLOT: f64 = 110.0;
const PAD: f64 = 16.0;
const TOP: f64 = 40.0;
const LINE_TEXT: f64 = 17.0;
pub const FONT: &str = "DejaVu Sans, Verdana, Arial, sans-serif";

pub const BLUE: &str = "#1f6feb";
pub const GREEN: &str = "#2e8b3d";
pub const RED: &str = "#d1242f";

/// An SVG picture with its size.
#[derive(Clone, Debug)]
pub struct Picture {
    pub svg: String,
    pub width: f64,
    pub height: f64,
}

impl Picture {
    /// A standalone SVG document.
    pub fn document(&self) -> String {
        format!(
            "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{w}\" height=\"{h}\" viewBox=\"0 0 {w} {h}\" font-family=\"{FONT}\">\n<rect width=\"{w}\" height=\"{h}\" fill=\"#ffffff\"/>\n{}</svg>\n",
            self.svg,
            w = self.width.ceil(),
            h = self.height.ceil()
        )
    }
}

/// Where the road is drawn and how its line anchors stack.
struct RoadLayout {
    road: RoleId,
    /// Line anchor attributes from right (index 0) to left.
    lines: Vec<tscx_model::AttrId>,
    styles: Vec<String>,
    names: Vec<String>,
}

impl RoadLayout {
    fn find(model: &Model, node: &tscx_model::Node) -> Option<RoadLayout> {
        let mut roads: Vec<RoleId> = Vec::new();
        for e in &node.elements {
            match &e.kind {
                ElementKind::In { road, .. } => roads.push(*road),
                ElementKind::Nowhere(r) => roads.push(r.road),
                _ => {}
            }
        }
        let mut vars = Vec::new();
        for e in &node.elements {
            e.clause.visit_vars(&mut vars);
        }
        for v in vars {
            if let Var::Role(r, _) = v {
                if !model.classes[model.roles[r.0].class.0].lanes.is_empty() {
                    roads.push(r);
                }
            }
        }
        // A node without a road still gets the spec's road, so that every picture of an
        // explanation shares one canvas.
        if roads.is_empty() {
            roads.extend(
                (0..model.roles.len())
                    .map(RoleId)
                    .filter(|r| !model.classes[model.roles[r.0].class.0].lanes.is_empty()),
            );
        }
        let road = *roads.first()?;
        let class = &model.classes[model.roles[road.0].class.0];
        let mut lines = Vec::new();
        for l in &class.lanes {
            for a in [l.lo, l.hi] {
                if !lines.contains(&a) {
                    lines.push(a);
                }
            }
        }
        let sym = &model.symbols.classes[model.roles[road.0].class.0];
        let styles = lines
            .iter()
            .enumerate()
            .map(|(i, a)| {
                sym.lines
                    .iter()
                    .find(|(b, _)| b == a)
                    .map(|(_, s)| s.clone())
                    .unwrap_or_else(|| {
                        if i == 0 || i + 1 == lines.len() {
                            "solid".into()
                        } else {
                            "dashed".into()
                        }
                    })
            })
            .collect();
        let names = lines
            .iter()
            .map(|a| class.attrs[a.0].name.clone())
            .collect();
        Some(RoadLayout {
            road,
            lines,
            styles,
            names,
        })
    }

    fn line_index(&self, v: &Var) -> Option<usize> {
        match v {
            Var::Role(r, f) if *r == self.road && f.comp == Comp::Whole => {
                self.lines.iter().position(|a| *a == f.attr)
            }
            _ => None,
        }
    }
}

/// A single variable term, if the term is one.
fn single_var(t: &Term) -> Option<Var> {
    match t {
        Term::Var(v) => Some(*v),
        _ => None,
    }
}

/// Bounds on an object's lateral band, in line indices, from clauses `obj.y op line`.
fn lateral_bounds(
    road: &RoadLayout,
    f: &Formula,
    obj: RoleId,
    lo: &mut Option<i64>,
    hi: &mut Option<i64>,
) {
    match f {
        Formula::And(fs) => fs.iter().for_each(|g| lateral_bounds(road, g, obj, lo, hi)),
        Formula::Cmp(a, op, b) => {
            let (Some(va), Some(vb)) = (single_var(a), single_var(b)) else {
                return;
            };
            let is_y = |v: &Var| matches!(v, Var::Role(r, fl) if *r == obj && fl.comp == Comp::Y);
            let (line, op) = if is_y(&va) {
                (road.line_index(&vb), *op)
            } else if is_y(&vb) {
                (road.line_index(&va), op.flip())
            } else {
                return;
            };
            let Some(k) = line else { return };
            let k = k as i64;
            match op {
                CmpOp::Gt | CmpOp::Ge => *lo = Some(lo.map_or(k, |l| l.max(k))),
                CmpOp::Lt | CmpOp::Le => *hi = Some(hi.map_or(k, |h| h.min(k))),
                _ => {}
            }
        }
        _ => {}
    }
}

/// `a` is drawn left of `b` (a is behind b) when a clause says so.
fn order_pairs(
    f: &Formula,
    pos: &BTreeMap<RoleId, tscx_model::AttrId>,
    params: &[f64],
    out: &mut Vec<(RoleId, RoleId)>,
) {
    match f {
        Formula::And(fs) => fs.iter().for_each(|g| order_pairs(g, pos, params, out)),
        Formula::Cmp(a, op, b) => {
            let la = a.linearize(params);
            let lb = b.linearize(params);
            // lhs − rhs op 0
            let mut terms: Vec<(f64, Var)> = la.terms.clone();
            terms.extend(lb.terms.iter().map(|(c, v)| (-c, *v)));
            let k = la.constant - lb.constant;
            let xs: Vec<(f64, RoleId)> = terms
                .iter()
                .filter_map(|(c, v)| match v {
                    Var::Role(r, fl) if fl.comp == Comp::X && pos.get(r) == Some(&fl.attr) => {
                        Some((*c, *r))
                    }
                    _ => None,
                })
                .collect();
            if xs.len() != 2 || terms.len() != 2 || xs[0].0 != -xs[1].0 || xs[0].0.abs() != 1.0 {
                return;
            }
            // Normalise to x_p − x_q op −k.
            let (p, q, op, bound) = if xs[0].0 > 0.0 {
                (xs[0].1, xs[1].1, *op, -k)
            } else {
                (xs[1].1, xs[0].1, op.flip(), k)
            };
            match op {
                CmpOp::Lt | CmpOp::Le if bound <= 0.0 => out.push((p, q)),
                CmpOp::Gt | CmpOp::Ge if bound >= 0.0 => out.push((q, p)),
                _ => {}
            }
        }
        _ => {}
    }
}

struct Placed {
    role: RoleId,
    x: f64,
    y: f64,
    band: (i64, i64),
    boxed: bool,
}

/// The roles of a node that are drawn as symbols (they have a position).
fn objects(
    model: &Model,
    node: &tscx_model::Node,
    road: Option<RoleId>,
) -> BTreeMap<RoleId, tscx_model::AttrId> {
    let mut out = BTreeMap::new();
    for r in node.roles() {
        if Some(r) == road {
            continue;
        }
        if let Some(a) = model.position_anchor(model.roles[r.0].class) {
            out.insert(r, a);
        }
    }
    out
}

fn role_colour(model: &Model, r: RoleId) -> String {
    let c = model
        .symbols
        .role_colours
        .get(r.0)
        .cloned()
        .flatten()
        .unwrap_or_else(|| {
            model.symbols.classes[model.roles[r.0].class.0]
                .colour
                .clone()
        });
    colour(&c).to_string()
}

/// A text line for a clause that no symbol shows, in words.
fn listed(model: &Model, e: &tscx_model::Element) -> Option<String> {
    match &e.kind {
        ElementKind::Raw | ElementKind::Attribute => match &e.clause {
            Formula::Bool(_) => None,                              // drawn as a blob
            _ if raw_distance(model, &e.clause).is_some() => None, // drawn as a distance line
            _ => Some(model.element_text(e)),
        },
        _ => None,
    }
}

/// A raw clause that is a distance along x between two objects and a bound,
/// `a.pos.x + d op b.pos.x`: drawn as a distance line from a to b.
fn raw_distance(model: &Model, f: &Formula) -> Option<(RoleId, RoleId, CmpOp, String)> {
    let Formula::Cmp(l, op, r) = f else {
        return None;
    };
    let x = |t: &Term| match t {
        Term::Var(Var::Role(role, fl)) if fl.comp == Comp::X => Some(*role),
        _ => None,
    };
    let bound = |t: &Term| -> Option<String> {
        match t {
            Term::Param(p) => Some(model.params[p.0].name.clone()),
            Term::Num(n) => Some(format!("{} m", tscx_model::formula::fmt_num(*n))),
            _ => None,
        }
    };
    // a.x + d op b.x  ⟺  distance(a → b) op' d
    match (l, r) {
        (Term::Add(a, d), b) => {
            let (ra, rb, d) = (x(a)?, x(b)?, bound(d)?);
            Some((ra, rb, op.flip(), d))
        }
        (a, Term::Add(b, d)) => {
            // a.x op b.x + d  ⟺  a.x − b.x op d: distance(b → a) op d
            let (ra, rb, d) = (x(a)?, x(b)?, bound(d)?);
            Some((rb, ra, *op, d))
        }
        _ => None,
    }
}

/// Boolean attributes a node requires to be on, by role: drawn as the symbol's blobs.
fn required_on(model: &Model, node: &tscx_model::Node) -> Vec<(RoleId, tscx_model::AttrId)> {
    let mut out = Vec::new();
    for e in &node.elements {
        if let (ElementKind::Attribute, Formula::Bool(Var::Role(r, f))) = (&e.kind, &e.clause) {
            let class = model.roles[r.0].class;
            if model.symbols.classes[class.0]
                .blobs
                .iter()
                .any(|b| b.0 == f.attr)
            {
                out.push((*r, f.attr));
            }
        }
    }
    out
}

/// Draw one node (a spatial view).
pub fn node(model: &Model, id: NodeId) -> Picture {
    let n = &model.nodes[id.0];
    let road = RoadLayout::find(model, n);
    let objs = objects(model, n, road.as_ref().map(|r| r.road));
    let params = model.param_values();
    let n_lines = road.as_ref().map_or(2, |r| r.lines.len()) as i64;

    // Lateral: each object's band of lanes.
    let mut placed: Vec<Placed> = Vec::new();
    let mut shoulder = false;
    for &r in objs.keys() {
        let (mut lo, mut hi) = (None, None);
        let mut boxed = false;
        if let Some(rd) = &road {
            for e in &n.elements {
                lateral_bounds(rd, &e.clause, r, &mut lo, &mut hi);
                if matches!(&e.kind, ElementKind::In { object, .. } if *object == r) {
                    boxed = true;
                }
            }
        }
        let band = match (lo, hi) {
            (Some(l), Some(h)) if h > l => (l, h),
            (Some(l), _) => (l, (l + 1).min(n_lines)),
            (None, Some(h)) => (h - 1, h),
            (None, None) => (0, 1),
        };
        if band.0 < 0 {
            shoulder = true;
        }
        placed.push(Placed {
            role: r,
            x: 0.0,
            y: 0.0,
            band,
            boxed,
        });
    }

    // Longitudinal: behind before ahead; otherwise ego first.
    let mut pairs = Vec::new();
    for e in &n.elements {
        order_pairs(&e.clause, &objs, &params, &mut pairs);
    }
    let mut order: Vec<RoleId> = Vec::new();
    let mut left: Vec<RoleId> = objs.keys().copied().collect();
    while !left.is_empty() {
        // The first role no remaining role must precede.
        let pick = left
            .iter()
            .position(|r| {
                !pairs
                    .iter()
                    .any(|(a, b)| b == r && left.contains(a) && a != r)
            })
            .unwrap_or(0);
        order.push(left.remove(pick));
    }
    let has_nowhere = n
        .elements
        .iter()
        .any(|e| matches!(e.kind, ElementKind::Nowhere(_)));
    let x0 = PAD + 70.0;
    let width =
        (x0 + order.len().max(1) as f64 * SLOT + if has_nowhere { SLOT } else { 0.0 } + PAD)
            .max(380.0);
    let road_top = TOP;
    let line_y = |k: i64| road_top + (n_lines - 1 - k) as f64 * LANE_H;
    for p in &mut placed {
        let i = order.iter().position(|r| *r == p.role).unwrap_or(0);
        p.x = x0 + i as f64 * SLOT + SLOT / 2.0;
        p.y = (line_y(p.band.0) + line_y(p.band.1)) / 2.0;
    }
    let road_bottom = line_y(0) + if shoulder { LANE_H * 0.9 } else { 0.0 };
    let list: Vec<String> = n.elements.iter().filter_map(|e| listed(model, e)).collect();
    let height = road_bottom + 22.0 + list.len() as f64 * LINE_TEXT + PAD;

    let mut s = Svg::default();
    s.open_group("node", &[("data-node", n.name.as_deref().unwrap_or(""))]);
    // The invariant node's frame.
    s.rect(
        2.0,
        2.0,
        width - 4.0,
        height - 4.0,
        10.0,
        "#ffffff",
        "#1d2330",
        1.5,
        "",
        "node-frame",
    );
    // The node's name and duration sit in the bottom corners, clear of distance lines.
    if let Some(name) = &n.name {
        s.text(
            width - PAD,
            height - 9.0,
            name,
            12.0,
            "#8c959f",
            "end",
            "node-name",
        );
    }
    if n.min_duration > 0.0 {
        s.text(
            PAD,
            height - 9.0,
            &format!("≥ {} s", tscx_model::formula::fmt_num(n.min_duration)),
            13.0,
            "#5d6778",
            "start",
            "duration",
        );
    }
    // Road and line anchors.
    if let Some(rd) = &road {
        if shoulder {
            s.rect(
                PAD,
                line_y(0),
                width - 2.0 * PAD,
                road_bottom - line_y(0),
                0.0,
                "#d9dce1",
                "none",
                0.0,
                "",
                "shoulder",
            );
        }
        s.rect(
            PAD,
            line_y(n_lines - 1),
            width - 2.0 * PAD,
            line_y(0) - line_y(n_lines - 1),
            0.0,
            "#eceef2",
            "none",
            0.0,
            "",
            "road",
        );
        for k in 0..n_lines {
            let y = line_y(k);
            let dash = if rd.styles[k as usize] == "dashed" {
                "10,8"
            } else {
                ""
            };
            s.line(PAD, y, width - PAD, y, "#5d6778", 2.0, dash, "line-anchor");
            s.text(
                PAD + 4.0,
                y - 4.0,
                &rd.names[k as usize],
                10.0,
                "#8c959f",
                "start",
                "anchor-name",
            );
        }
    }
    // Nowhere-boxes: the region with a crossed-out symbol.
    for e in &n.elements {
        let ElementKind::Nowhere(r) = &e.kind else {
            continue;
        };
        let Some(rd) = &road else { continue };
        let (Some(a), Some(b)) = (
            rd.lines.iter().position(|x| *x == r.lo.attr),
            rd.lines.iter().position(|x| *x == r.hi.attr),
        ) else {
            continue;
        };
        let centre = placed
            .iter()
            .find(|p| p.role == r.centre)
            .map_or(width / 2.0, |p| p.x);
        let (bx0, bx1) = (
            (centre - SLOT * 0.9).max(PAD + 4.0),
            (centre + SLOT * 1.6).min(width - PAD - 4.0),
        );
        let (by0, by1) = (line_y(b as i64) + 4.0, line_y(a as i64) - 4.0);
        s.rect(
            bx0,
            by0,
            bx1 - bx0,
            by1 - by0,
            4.0,
            "#fbe9ea",
            RED,
            1.5,
            "6,4",
            "nowhere-box",
        );
        let (cx, cy) = ((bx0 + bx1) / 2.0, (by0 + by1) / 2.0);
        s.car(
            cx,
            cy,
            CAR_L * 0.8,
            CAR_W * 0.8,
            "#b7bcc4",
            "",
            "symbol crossed",
            "",
        );
        s.line(
            cx - 24.0,
            cy - 14.0,
            cx + 24.0,
            cy + 14.0,
            RED,
            3.0,
            "",
            "cross",
        );
        s.line(
            cx - 24.0,
            cy + 14.0,
            cx + 24.0,
            cy - 14.0,
            RED,
            3.0,
            "",
            "cross",
        );
        let class = model.classes[r.class.0].name.to_lowercase();
        let what = match &r.within {
            Some(w) => format!("no {class} within {}", length(model, w)),
            None => format!("no {class}"),
        };
        s.text(
            bx1 - 6.0,
            by0 + 13.0,
            &what,
            11.0,
            RED,
            "end",
            "nowhere-label",
        );
    }
    // Somewhere-boxes.
    for p in placed.iter().filter(|p| p.boxed) {
        let (y0, y1) = (line_y(p.band.1) + 3.0, line_y(p.band.0) - 3.0);
        s.rect(
            p.x - CAR_L / 2.0 - 12.0,
            y0,
            CAR_L + 24.0,
            y1 - y0,
            6.0,
            "none",
            "#5d6778",
            1.2,
            "4,3",
            "somewhere-box",
        );
    }
    // Velocity relations: arrow lengths show which is faster.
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
    for p in &placed {
        if let Some((len, label)) = arrows.get(&p.role) {
            let x = p.x + CAR_L / 2.0 + 3.0;
            s.arrow(x, p.y, x + len, p.y, "#1d2330", "velocity");
            // The relation, on the arrow of the car it speaks of.
            if let Some(label) = label {
                s.text(
                    x + 2.0,
                    p.y - 5.0,
                    label,
                    10.0,
                    "#1d2330",
                    "start",
                    "velocity-label",
                );
            }
        }
    }
    // Distance lines, above the road: the spatial view's, and raw clauses that say the same.
    let mut dl = 0.0;
    let mut lines: Vec<(RoleId, RoleId, CmpOp, String)> = Vec::new();
    for e in &n.elements {
        match &e.kind {
            ElementKind::Distance { a, b, op, bound } => {
                lines.push((*a, *b, *op, bound_text(model, bound)))
            }
            ElementKind::Raw | ElementKind::Attribute => {
                lines.extend(raw_distance(model, &e.clause))
            }
            _ => {}
        }
    }
    for (a, b, op, bound) in &lines {
        let (Some(pa), Some(pb)) = (
            placed.iter().find(|p| p.role == *a),
            placed.iter().find(|p| p.role == *b),
        ) else {
            continue;
        };
        let y = TOP - 14.0 - dl;
        dl += 16.0;
        let (x1, x2) = (pa.x, pb.x);
        s.line(x1, y, x2, y, "#1d2330", 1.5, "", "distance-line");
        s.line(
            x1,
            y - 6.0,
            x1,
            y + 6.0,
            "#1d2330",
            1.5,
            "",
            "distance-tick",
        );
        s.line(
            x2,
            y - 6.0,
            x2,
            y + 6.0,
            "#1d2330",
            1.5,
            "",
            "distance-tick",
        );
        s.line(
            x1,
            y + 6.0,
            x1,
            pa.y - CAR_W / 2.0,
            "#8c959f",
            1.0,
            "2,3",
            "distance-lead",
        );
        s.line(
            x2,
            y + 6.0,
            x2,
            pb.y - CAR_W / 2.0,
            "#8c959f",
            1.0,
            "2,3",
            "distance-lead",
        );
        let label = format!("{} {bound}", op.symbol());
        s.text(
            (x1 + x2) / 2.0,
            y - 5.0,
            &label,
            13.0,
            "#1d2330",
            "middle",
            "distance-label",
        );
    }
    // The symbols.
    let blobs = required_on(model, n);
    for p in &placed {
        let class = model.roles[p.role.0].class;
        let sym = &model.symbols.classes[class.0];
        let name = &model.roles[p.role.0].name;
        s.car(
            p.x,
            p.y,
            CAR_L,
            CAR_W,
            &role_colour(model, p.role),
            name,
            &format!("symbol {}", sym.shape),
            name,
        );
        for (r, attr) in &blobs {
            if *r != p.role {
                continue;
            }
            if let Some((_, at, c)) = sym.blobs.iter().find(|b| b.0 == *attr) {
                let (bx, by) = blob_position(at, p.x, p.y);
                s.circle(bx, by, 6.0, colour(c), "#7a5c00", "blob");
            }
        }
    }
    // What no symbol shows, under the canvas.
    let mut y = road_bottom + 18.0;
    for l in &list {
        s.text(PAD, y, l, 12.5, "#1d2330", "start", "clause");
        y += LINE_TEXT;
    }
    s.close_group();
    Picture {
        svg: s.finish(),
        width,
        height,
    }
}

fn blob_position(at: &str, x: f64, y: f64) -> (f64, f64) {
    let fx = x + CAR_L / 2.0 - 5.0;
    let rx = x - CAR_L / 2.0 + 5.0;
    let up = y - CAR_W / 2.0;
    let down = y + CAR_W / 2.0;
    match at {
        "front-left" => (fx, up),
        "front-right" => (fx, down),
        "rear-left" => (rx, up),
        "rear-right" => (rx, down),
        "front" => (x + CAR_L / 2.0, y),
        "rear" => (x - CAR_L / 2.0, y),
        "left" => (x, up),
        "right" => (x, down),
        _ => (x, y),
    }
}

fn length(model: &Model, t: &Term) -> String {
    match t {
        Term::Num(n) => format!("{} m", tscx_model::formula::fmt_num(*n)),
        Term::Param(p) => format!(
            "{} m",
            tscx_model::formula::fmt_num(model.params[p.0].value)
        ),
        other => format!(
            "{} m",
            tscx_model::formula::fmt_num(other.linearize(&model.param_values()).constant)
        ),
    }
}

/// A distance bound as written: `25 m`, or `safe_dist`.
fn bound_text(model: &Model, t: &Term) -> String {
    match t {
        Term::Param(p) => model.params[p.0].name.clone(),
        other => length(model, other),
    }
}

/// A chart: nodes left to right joined by arrows; `alt`, `par`, `not` framed and labelled.
pub fn chart(model: &Model, c: &Chart) -> Picture {
    match c {
        Chart::Node(n) => node(model, *n),
        Chart::Seq(parts) => {
            let pics: Vec<Picture> = parts.iter().map(|p| chart(model, p)).collect();
            let gap = 44.0;
            let h = pics.iter().map(|p| p.height).fold(0.0, f64::max);
            let mut s = Svg::default();
            s.open_group("seq", &[]);
            let mut x = 0.0;
            for (i, p) in pics.iter().enumerate() {
                if i > 0 {
                    s.arrow(
                        x - gap + 8.0,
                        h / 2.0,
                        x - 8.0,
                        h / 2.0,
                        "#1d2330",
                        "seq-arrow",
                    );
                }
                s.embed(x, (h - p.height) / 2.0, &p.svg);
                x += p.width + gap;
            }
            s.close_group();
            Picture {
                svg: s.finish(),
                width: x - gap,
                height: h,
            }
        }
        Chart::Alt(parts) | Chart::Par(parts) => {
            let label = if matches!(c, Chart::Alt(_)) {
                "alt"
            } else {
                "par"
            };
            let pics: Vec<Picture> = parts.iter().map(|p| chart(model, p)).collect();
            let w = pics.iter().map(|p| p.width).fold(0.0, f64::max) + 2.0 * PAD;
            let mut s = Svg::default();
            s.open_group(label, &[]);
            let mut y = 28.0;
            let mut inner = Svg::default();
            for (i, p) in pics.iter().enumerate() {
                if i > 0 {
                    inner.line(
                        6.0,
                        y - 8.0,
                        w - 6.0,
                        y - 8.0,
                        "#5d6778",
                        1.5,
                        "8,5",
                        "separator",
                    );
                }
                inner.embed(PAD, y, &p.svg);
                y += p.height + 16.0;
            }
            s.rect(
                1.0,
                1.0,
                w - 2.0,
                y - 2.0,
                8.0,
                "none",
                "#5d6778",
                1.5,
                "",
                "operator-frame",
            );
            s.text(10.0, 19.0, label, 14.0, "#1d2330", "start", "operator");
            s.embed(0.0, 0.0, &inner.finish());
            s.close_group();
            Picture {
                svg: s.finish(),
                width: w,
                height: y,
            }
        }
        Chart::Not(inner) => {
            let p = chart(model, inner);
            let mut s = Svg::default();
            s.open_group("not", &[]);
            s.rect(
                1.0,
                1.0,
                p.width + 2.0 * PAD - 2.0,
                p.height + 28.0 + PAD - 2.0,
                8.0,
                "none",
                RED,
                2.0,
                "",
                "operator-frame",
            );
            s.text(10.0, 19.0, "not", 14.0, RED, "start", "operator");
            s.embed(PAD, 28.0, &p.svg);
            s.close_group();
            Picture {
                svg: s.finish(),
                width: p.width + 2.0 * PAD,
                height: p.height + 28.0 + PAD,
            }
        }
    }
}

/// The frame colour of an explanation's expectable manoeuvres: blue for several, green
/// for one (the paper's rule); unexpectable ones are always red.
pub fn expectable_colour(e: &Explanation) -> &'static str {
    if e.expectable.len() > 1 {
        BLUE
    } else {
        GREEN
    }
}

/// An explanation as in the paper's table: the context, then the expectable manoeuvres
/// in their frame, then the unexpectable ones in red.
pub fn explanation(model: &Model, e: &Explanation) -> Picture {
    let ctx = &model.situations[e.context.0];
    let context = node(model, ctx.node);
    let mut s = Svg::default();
    s.open_group("explanation", &[("data-explanation", &e.name)]);
    let mut y = 30.0;
    s.text(
        PAD,
        y,
        &format!("{} — {}", e.name, e.description.as_deref().unwrap_or("")),
        19.0,
        "#1d2330",
        "start",
        "explanation-title",
    );
    y += 26.0;
    s.text(
        PAD,
        y,
        &format!(
            "Context {}: {}",
            ctx.name,
            ctx.description.as_deref().unwrap_or("")
        ),
        14.0,
        "#5d6778",
        "start",
        "context-title",
    );
    y += 10.0;
    s.embed(PAD, y, &context.svg);
    let mut width = context.width + 2.0 * PAD;
    y += context.height + 24.0;
    for (kind, set, stroke, title) in [
        (
            "expectable",
            &e.expectable,
            expectable_colour(e),
            "expectable manoeuvres",
        ),
        (
            "unexpectable",
            &e.unexpectable,
            RED,
            "unexpectable manoeuvres",
        ),
    ] {
        let top = y;
        let mut inner = Svg::default();
        let mut iy = 44.0;
        let mut iw: f64 = 300.0;
        for m in set {
            let man = &model.manoeuvres[m.0];
            inner.text(
                PAD,
                iy,
                &format!(
                    "{} — {}",
                    man.name,
                    man.description.as_deref().unwrap_or("")
                ),
                14.0,
                "#1d2330",
                "start",
                "manoeuvre-title",
            );
            iy += 10.0;
            let p = chart(model, &man.chart);
            inner.embed(PAD, iy, &p.svg);
            iw = iw.max(p.width + 2.0 * PAD);
            iy += p.height + 22.0;
        }
        let fw = iw + 8.0;
        s.rect(
            PAD,
            top,
            fw,
            iy,
            12.0,
            "none",
            stroke,
            4.0,
            "",
            &format!("frame {kind}"),
        );
        s.text(
            PAD + 14.0,
            top + 20.0,
            title,
            13.0,
            stroke,
            "start",
            "frame-title",
        );
        s.embed(PAD + 4.0, top + 4.0, &inner.finish());
        width = width.max(fw + 2.0 * PAD);
        y = top + iy + 20.0;
    }
    s.close_group();
    Picture {
        svg: s.finish(),
        width,
        height: y,
    }
}

/// Every picture of a spec: (file stem, picture). Nodes by name, or by the situation or
/// manoeuvre they belong to; charts of manoeuvres; explanations.
pub fn all(model: &Model) -> Vec<(String, Picture)> {
    let mut out = Vec::new();
    let mut named: BTreeMap<usize, String> = BTreeMap::new();
    for s in &model.situations {
        named.insert(s.node.0, format!("context-{}", s.name));
    }
    for m in &model.manoeuvres {
        let mut nodes = Vec::new();
        m.chart.nodes(&mut nodes);
        for (i, n) in nodes.iter().enumerate() {
            named
                .entry(n.0)
                .or_insert_with(|| match &model.nodes[n.0].name {
                    Some(name) => format!("node-{name}"),
                    None => format!("node-{}-{}", m.name, i + 1),
                });
        }
    }
    for (i, n) in model.nodes.iter().enumerate() {
        let stem = named.get(&i).cloned().unwrap_or_else(|| match &n.name {
            Some(name) => format!("node-{name}"),
            None => format!("node-{i}"),
        });
        out.push((stem, node(model, NodeId(i))));
    }
    for m in &model.manoeuvres {
        out.push((format!("chart-{}", m.name), chart(model, &m.chart)));
    }
    for e in &model.explanations {
        out.push((format!("explanation-{}", e.name), explanation(model, e)));
    }
    out
}

/// The gallery page linking every picture.
pub fn gallery(model: &Model, pictures: &[(String, Picture)]) -> String {
    let mut h = String::from("<!doctype html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>tscx pictures</title>\n<style>body{font-family:system-ui,sans-serif;margin:24px;background:#f3f5f8;color:#1d2330}section{background:#fff;border-radius:12px;padding:16px;margin-bottom:18px}img{max-width:100%;display:block;margin:8px 0 18px}h2{margin-top:0}p{color:#5d6778}</style></head><body>\n<h1>Explanations</h1>\n");
    for e in &model.explanations {
        h.push_str(&format!(
            "<section><h2>{}</h2><p>{}</p><img src=\"explanation-{}.svg\" alt=\"explanation {}\"></section>\n",
            escape(&e.name),
            escape(e.description.as_deref().unwrap_or("")),
            escape(&e.name),
            escape(&e.name)
        ));
    }
    h.push_str("<h1>Charts and nodes</h1>\n<section>\n");
    for (stem, _) in pictures
        .iter()
        .filter(|(s, _)| !s.starts_with("explanation-"))
    {
        h.push_str(&format!(
            "<h3>{}</h3><img src=\"{}.svg\" alt=\"{}\">\n",
            escape(stem),
            escape(stem),
            escape(stem)
        ));
    }
    h.push_str("</section></body></html>\n");
    h
}

/// Rasterises SVG documents to PNG, with the system fonts loaded once so that text
/// survives.
#[cfg(feature = "png")]
pub struct Rasterizer {
    opt: resvg::usvg::Options<'static>,
}

#[cfg(feature = "png")]
impl Default for Rasterizer {
    fn default() -> Self {
        let mut opt = resvg::usvg::Options::default();
        opt.fontdb_mut().load_system_fonts();
        Rasterizer { opt }
    }
}

#[cfg(feature = "png")]
impl Rasterizer {
    pub fn png(&self, document: &str, scale: f32) -> Result<Vec<u8>, String> {
        rasterise(&self.opt, document, scale)
    }
}

/// Rasterise one SVG document to PNG (loads the system fonts; use a [`Rasterizer`] for many).
#[cfg(feature = "png")]
pub fn png(document: &str, scale: f32) -> Result<Vec<u8>, String> {
    Rasterizer::default().png(document, scale)
}

#[cfg(feature = "png")]
fn rasterise(opt: &resvg::usvg::Options, document: &str, scale: f32) -> Result<Vec<u8>, String> {
    use resvg::{tiny_skia, usvg};
    let tree = usvg::Tree::from_str(document, opt).map_err(|e| format!("invalid SVG: {e}"))?;
    let size = tree.size();
    let (w, h) = (
        (size.width() * scale).ceil() as u32,
        (size.height() * scale).ceil() as u32,
    );
    let mut pixmap = tiny_skia::Pixmap::new(w.max(1), h.max(1)).ok_or("picture too large")?;
    resvg::render(
        &tree,
        tiny_skia::Transform::from_scale(scale, scale),
        &mut pixmap.as_mut(),
    );
    pixmap
        .encode_png()
        .map_err(|e| format!("cannot encode PNG: {e}"))
}

//! Where things go in a node's picture, derived from its clauses alone: the road's line
//! anchors give the rows (lanes), orderings and distance lines give the columns, and every
//! clause no symbol shows becomes a line of text under the canvas.

use std::collections::BTreeMap;

use tscx_model::formula::{CmpOp, Comp, Formula, Term, Var};
use tscx_model::{ElementKind, Model, Node, RoleId};

use crate::colour;

pub(crate) const LANE_H: f64 = 46.0;
pub(crate) const CAR_L: f64 = 56.0;
pub(crate) const CAR_W: f64 = 26.0;
/// The width of one column of objects.
pub(crate) const SLOT: f64 = 110.0;
pub(crate) const PAD: f64 = 16.0;
/// The top of the road; distance lines stack above it.
pub(crate) const TOP: f64 = 40.0;
pub(crate) const LINE_TEXT: f64 = 17.0;

/// A node's picture laid out: the road, each object's place, the canvas size.
pub(crate) struct NodeLayout {
    /// The y of the road's leftmost line anchor: [`TOP`], lower when distance lines stack.
    pub top: f64,
    pub road: Option<RoadLayout>,
    pub placed: Vec<Placed>,
    pub n_lines: i64,
    /// Some object sits right of the rightmost line anchor (on the shoulder).
    pub shoulder: bool,
    pub width: f64,
    pub height: f64,
    pub road_bottom: f64,
    /// The clauses no symbol shows, in words.
    pub list: Vec<String>,
    /// Open water, not a road: the objects are ships placed round ego by bearing.
    pub sea: bool,
}

impl NodeLayout {
    pub fn new(model: &Model, n: &Node) -> NodeLayout {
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
                heading: 0.0,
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
        // A velocity relation is written beside its car's arrow: the column is wide enough
        // for "not faster" to end before the next car's somewhere-box.
        let worded = n
            .elements
            .iter()
            .any(|e| matches!(e.kind, ElementKind::Speed { .. }));
        let slot = if worded { SLOT + 30.0 } else { SLOT };
        let width =
            (x0 + order.len().max(1) as f64 * slot + if has_nowhere { SLOT } else { 0.0 } + PAD)
                .max(380.0);
        // Distance lines stack above the road, 16 px apart: the road moves down for each
        // one beyond the first, so that none is cut off at the top.
        let above = (n.elements.iter())
            .filter(|e| match &e.kind {
                ElementKind::Distance { .. } => true,
                ElementKind::Raw | ElementKind::Attribute => raw_distance(&e.clause).is_some(),
                _ => false,
            })
            .count();
        let top = TOP + 16.0 * above.saturating_sub(1) as f64;
        let line_y = |k: i64| top + (n_lines - 1 - k) as f64 * LANE_H;
        for p in &mut placed {
            let i = order.iter().position(|r| *r == p.role).unwrap_or(0);
            p.x = x0 + i as f64 * slot + slot / 2.0;
            p.y = (line_y(p.band.0) + line_y(p.band.1)) / 2.0;
        }
        let road_bottom = line_y(0) + if shoulder { LANE_H * 0.9 } else { 0.0 };
        let list: Vec<String> = n.elements.iter().filter_map(|e| listed(model, e)).collect();
        let ship = |r: RoleId| model.symbols.classes[model.roles[r.0].class.0].shape == "ship";
        if road.is_none() && !placed.is_empty() && placed.iter().all(|p| ship(p.role)) {
            return sea_layout(model, n, placed, width, top, list);
        }
        let height = road_bottom + 22.0 + list.len() as f64 * LINE_TEXT + PAD;
        NodeLayout {
            top,
            road,
            placed,
            n_lines,
            shoulder,
            width,
            height,
            road_bottom,
            list,
            sea: false,
        }
    }

    /// The y of line anchor `k` (0 is the rightmost, drawn lowest).
    pub fn line_y(&self, k: i64) -> f64 {
        self.top + (self.n_lines - 1 - k) as f64 * LANE_H
    }
}

/// The radius, on the canvas, at which ships stand round ego.
pub(crate) const SEA_R: f64 = 92.0;

/// Ships on open water: ego in the middle heading right (its course is 0), every other
/// ship at the bearing, and heading on the relative course, that the node's clauses on
/// its position and course allow: the first of a search over bearings (5° steps from the
/// bow), ranges and courses (15° steps) that satisfies the most of those clauses. A
/// picture, not a proof: the clauses are listed under it as well.
fn sea_layout(
    model: &Model,
    n: &Node,
    mut placed: Vec<Placed>,
    width: f64,
    top: f64,
    list: Vec<String>,
) -> NodeLayout {
    let params = model.param_values();
    let ego = RoleId(0); // roles[0] is ego
    let (cx, cy) = (width / 2.0, top + SEA_R + 18.0);
    let mut atoms = Vec::new();
    for e in &n.elements {
        flatten(&e.clause, &mut atoms);
    }
    for p in &mut placed {
        if p.role == ego {
            (p.x, p.y) = (cx - SEA_R * 0.15, cy);
            continue;
        }
        // Scores of every (bearing, range, course), 5° and 15° steps.
        const RANGES: [f64; 5] = [50.0, 200.0, 500.0, 1000.0, 2000.0];
        let mut score = vec![[[0usize; 24]; RANGES.len()]; 72];
        for (i, row) in score.iter_mut().enumerate() {
            let b = (i as f64 * 5.0).to_radians();
            for (j, range) in RANGES.iter().enumerate() {
                for (k, cell) in row[j].iter_mut().enumerate() {
                    let c = (k as f64 * 15.0).to_radians();
                    let value = |v: &Var| match v {
                        Var::Role(r, f) if *r == p.role || *r == ego => {
                            let class = &model.classes[model.roles[r.0].class.0];
                            let own = *r == ego;
                            match (class.attrs[f.attr.0].name.as_str(), f.comp) {
                                (_, Comp::X) => Some(if own { 0.0 } else { range * b.cos() }),
                                (_, Comp::Y) => Some(if own { 0.0 } else { -range * b.sin() }),
                                ("course", _) => Some(if own { 0.0 } else { c }),
                                _ => None,
                            }
                        }
                        _ => None,
                    };
                    *cell = (atoms.iter())
                        .filter(|a| holds(a, &params, &value) == Some(true))
                        .count();
                }
            }
        }
        let top_score = score.iter().flatten().flatten().copied().max().unwrap_or(0);
        // The bearing deepest inside those that reach the top score, then its first range
        // that does, then the course deepest inside the best ones there: a typical
        // picture, not one on the edge of a sector.
        let good_b: Vec<bool> = (score.iter())
            .map(|row| row.iter().flatten().any(|&x| x == top_score))
            .collect();
        let i = deepest(&good_b);
        let j = (0..RANGES.len())
            .find(|&j| score[i][j].contains(&top_score))
            .unwrap_or(0);
        let good_c: Vec<bool> = score[i][j].iter().map(|&x| x == top_score).collect();
        let k = deepest(&good_c);
        // A course no clause speaks of is not drawn: the ship gets no heading.
        let course = if good_c.iter().all(|&g| g) {
            f64::NAN
        } else {
            (k as f64 * 15.0).to_radians()
        };
        let best = (top_score, (i as f64 * 5.0).to_radians(), course);
        let (_, b, c) = best;
        (p.x, p.y) = (cx + SEA_R * b.cos(), cy + SEA_R * b.sin());
        p.heading = c;
    }
    let road_bottom = cy + SEA_R + 22.0;
    let height = road_bottom + 22.0 + list.len() as f64 * LINE_TEXT + PAD;
    NodeLayout {
        top,
        road: None,
        placed,
        n_lines: 0,
        shoulder: false,
        width,
        height,
        road_bottom,
        list,
        sea: true,
    }
}

/// The index deepest inside a circular run of `true`s: farthest from the nearest
/// `false` (the first index when all are `true` or none is).
fn deepest(good: &[bool]) -> usize {
    let n = good.len();
    if good.iter().all(|&g| g) || !good.iter().any(|&g| g) {
        return 0;
    }
    let depth = |i: usize| {
        (0..n)
            .find(|&d| !good[(i + d) % n] || !good[(i + n - d % n) % n])
            .unwrap_or(n)
    };
    (0..n)
        .filter(|&i| good[i])
        .max_by_key(|&i| (depth(i), n - i))
        .unwrap_or(0)
}

/// The conjuncts of a clause.
fn flatten<'f>(f: &'f Formula, out: &mut Vec<&'f Formula>) {
    match f {
        Formula::And(fs) => fs.iter().for_each(|g| flatten(g, out)),
        _ => out.push(f),
    }
}

/// Whether a clause holds where `value` gives every variable it needs; `None` when it
/// needs another.
fn holds(f: &Formula, params: &[f64], value: &dyn Fn(&Var) -> Option<f64>) -> Option<bool> {
    match f {
        Formula::Cmp(a, op, b) => {
            let (la, lb) = (a.linearize(params), b.linearize(params));
            let side = |l: &tscx_model::formula::LinExpr| -> Option<f64> {
                l.terms
                    .iter()
                    .try_fold(l.constant, |acc, (k, v)| Some(acc + k * value(v)?))
            };
            let (x, y) = (side(&la)?, side(&lb)?);
            Some(match op {
                CmpOp::Lt => x < y,
                CmpOp::Le => x <= y,
                CmpOp::Gt => x > y,
                CmpOp::Ge => x >= y,
                CmpOp::Eq => x == y,
                CmpOp::Ne => x != y,
            })
        }
        Formula::And(fs) => fs
            .iter()
            .try_fold(true, |acc, g| Some(acc && holds(g, params, value)?)),
        Formula::Or(fs) => {
            let parts: Vec<Option<bool>> = fs.iter().map(|g| holds(g, params, value)).collect();
            if parts.contains(&Some(true)) {
                Some(true)
            } else if parts.iter().all(|p| *p == Some(false)) {
                Some(false)
            } else {
                None
            }
        }
        Formula::Not(g) => holds(g, params, value).map(|b| !b),
        _ => None,
    }
}

/// Where the road is drawn and how its line anchors stack.
pub(crate) struct RoadLayout {
    pub road: RoleId,
    /// Line anchor attributes from right (index 0) to left.
    pub lines: Vec<tscx_model::AttrId>,
    pub styles: Vec<String>,
    pub names: Vec<String>,
}

impl RoadLayout {
    pub fn find(model: &Model, node: &Node) -> Option<RoadLayout> {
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

pub(crate) struct Placed {
    pub role: RoleId,
    pub x: f64,
    pub y: f64,
    pub band: (i64, i64),
    pub boxed: bool,
    /// The way it heads on the canvas, radians clockwise from "right" (ego's course);
    /// NaN when the node says nothing of it.
    pub heading: f64,
}

/// The roles of a node that are drawn as symbols (they have a position).
fn objects(
    model: &Model,
    node: &Node,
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

pub(crate) fn role_colour(model: &Model, r: RoleId) -> String {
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
pub(crate) fn listed(model: &Model, e: &tscx_model::Element) -> Option<String> {
    match &e.kind {
        ElementKind::Raw | ElementKind::Attribute => match &e.clause {
            Formula::Bool(_) => None,                       // drawn as a blob
            _ if raw_distance(&e.clause).is_some() => None, // drawn as a distance line
            _ => Some(model.element_text(e)),
        },
        _ => None,
    }
}

/// A raw clause that is a distance along x between two objects and a bound,
/// `a.pos.x + d op b.pos.x`: drawn as a distance line from a to b.
pub(crate) fn raw_distance(f: &Formula) -> Option<(RoleId, RoleId, CmpOp, &Term)> {
    let Formula::Cmp(l, op, r) = f else {
        return None;
    };
    let x = |t: &Term| match t {
        Term::Var(Var::Role(role, fl)) if fl.comp == Comp::X => Some(*role),
        _ => None,
    };
    // A bound the picture can write: a number or a parameter.
    let bound = |t: &'_ Term| matches!(t, Term::Param(_) | Term::Num(_));
    // a.x + d op b.x  ⟺  distance(a → b) op' d
    match (l, r) {
        (Term::Add(a, d), b) if bound(d) => Some((x(a)?, x(b)?, op.flip(), &**d)),
        // a.x op b.x + d  ⟺  a.x − b.x op d: distance(b → a) op d
        (a, Term::Add(b, d)) if bound(d) => Some((x(b)?, x(a)?, *op, &**d)),
        _ => None,
    }
}

/// Boolean attributes a node requires to be on, by role: drawn as the symbol's blobs.
pub(crate) fn required_on(model: &Model, node: &Node) -> Vec<(RoleId, tscx_model::AttrId)> {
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

pub(crate) fn blob_position(at: &str, x: f64, y: f64) -> (f64, f64) {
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

pub(crate) fn length(model: &Model, t: &Term) -> String {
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
pub(crate) fn bound_text(model: &Model, t: &Term) -> String {
    match t {
        Term::Param(p) => model.params[p.0].name.clone(),
        other => length(model, other),
    }
}

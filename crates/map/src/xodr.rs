//! Reading ASAM OpenDRIVE (`.xodr`, 1.4 to 1.8) into plain records: roads with their
//! plan view, lane offsets, lane sections and links; junctions with their connections.
//! Elements tscx does not need (objects, signals, elevation, road marks) are skipped;
//! a geometry or lane description it cannot evaluate is an error naming its place.

use std::fmt;

use crate::geometry::{Geometry, Kind};

/// The farthest a reference line may reach from the map's origin in x or in y, metres
/// (100,000 km: any projected coordinate system's values, UTM northings included; a
/// millimetre is still nine significant digits). Beyond it a map is refused.
pub const MAX_COORDINATE: f64 = 1e8;

/// The most reference line a map may have, metres, all roads together (1,000 km, a
/// large city's streets): every line is sampled every metre and each sample indexed,
/// which takes memory and time in proportion. A road's declared length is bounded alike.
pub const MAX_LENGTH: f64 = 1e6;

/// The largest curvature a `<spiral>` may have at either end, 1/m (a radius of 1 m):
/// a clothoid is integrated numerically, in pieces that turn at most 0.1 rad, so its
/// cost grows with its curvature. Arcs, evaluated in closed form, have no such limit.
pub const MAX_SPIRAL_CURVATURE: f64 = 1.0;

/// Why a map cannot be read: the file, the line and column, the element, and why.
#[derive(Clone, Debug, PartialEq)]
pub struct MapError {
    /// The map file.
    pub file: String,
    /// The line of the element at fault, from 1.
    pub line: u32,
    /// Its column, from 1.
    pub column: u32,
    /// The element at fault, e.g. `<geometry>` of road `12`.
    pub element: String,
    /// What is wrong.
    pub message: String,
}

impl fmt::Display for MapError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{}:{}:{}: {}: {}",
            self.file, self.line, self.column, self.element, self.message
        )
    }
}

impl std::error::Error for MapError {}

/// A cubic `a + b·ds + c·ds² + d·ds³` starting at `s` (a lane offset, a lane width).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Poly {
    /// Where the cubic starts.
    pub s: f64,
    /// Coefficient of ds⁰.
    pub a: f64,
    /// Coefficient of ds¹.
    pub b: f64,
    /// Coefficient of ds².
    pub c: f64,
    /// Coefficient of ds³.
    pub d: f64,
}

impl Poly {
    /// The cubic's value at `s`.
    pub fn at(&self, s: f64) -> f64 {
        let ds = s - self.s;
        self.a + ds * (self.b + ds * (self.c + ds * self.d))
    }
}

/// The record of a piecewise cubic that applies at `s`: the last starting at or before it.
pub fn piece(polys: &[Poly], s: f64) -> Option<&Poly> {
    let i = polys.partition_point(|p| p.s <= s);
    polys.get(i.saturating_sub(1)).filter(|_| !polys.is_empty())
}

/// A lane of a lane section.
#[derive(Clone, Debug, PartialEq)]
pub struct Lane {
    /// OpenDRIVE id: positive left of the reference line, negative right.
    pub id: i32,
    /// `driving`, `shoulder`, `border`, `sidewalk`, …
    pub kind: String,
    /// Width records, `s` relative to the lane section's start (`sOffset`).
    pub widths: Vec<Poly>,
}

/// A stretch of a road with one set of lanes.
#[derive(Clone, Debug, PartialEq)]
pub struct LaneSection {
    /// Where it starts along the road.
    pub s: f64,
    /// Left lanes by id 1, 2, … (outwards).
    pub left: Vec<Lane>,
    /// Right lanes by id −1, −2, … (outwards).
    pub right: Vec<Lane>,
}

/// An end of a road.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Contact {
    /// Where its s is 0.
    Start,
    /// Where its s is its length.
    End,
}

/// What a road continues into at one of its ends.
#[derive(Clone, Debug, PartialEq)]
pub enum Link {
    /// To a road, at its start or end.
    Road {
        /// The road's id.
        id: String,
        /// Which end of it.
        contact: Contact,
    },
    /// To a junction, whose connecting roads continue it.
    Junction {
        /// The junction's id.
        id: String,
    },
}

/// A road of the map, as written.
#[derive(Clone, Debug, PartialEq)]
pub struct Road {
    /// Its id.
    pub id: String,
    /// Its name (may be empty).
    pub name: String,
    /// Its reference line's length, metres.
    pub length: f64,
    /// The junction a connecting road belongs to.
    pub junction: Option<String>,
    /// What its start links to.
    pub predecessor: Option<Link>,
    /// What its end links to.
    pub successor: Option<Link>,
    /// The pieces of its reference line, in order.
    pub geometries: Vec<Geometry>,
    /// The lateral offset of the lanes from the reference line, piecewise.
    pub lane_offsets: Vec<Poly>,
    /// Its lane sections, in order of s.
    pub sections: Vec<LaneSection>,
    /// Where the road is written, for messages: its line, from 1.
    pub line: u32,
    /// And its column, from 1.
    pub column: u32,
}

/// How an incoming road continues into a connecting road of a junction.
#[derive(Clone, Debug, PartialEq)]
pub struct Connection {
    /// The incoming road's id.
    pub incoming: String,
    /// The connecting road's id.
    pub connecting: String,
    /// The end of the connecting road the incoming road meets.
    pub contact: Contact,
}

/// A junction of the map.
#[derive(Clone, Debug, PartialEq)]
pub struct Junction {
    /// Its id.
    pub id: String,
    /// Its connections.
    pub connections: Vec<Connection>,
}

/// The records of one map file.
#[derive(Clone, Debug, PartialEq)]
pub struct Map {
    /// The map file.
    pub file: String,
    /// The OpenDRIVE version, (1, 6).
    pub version: (u32, u32),
    /// Every road.
    pub roads: Vec<Road>,
    /// Every junction.
    pub junctions: Vec<Junction>,
}

/// Line and column of a byte position, from a table of where each line starts: a
/// binary search per position, where roxmltree's `text_pos_at` counts the lines from
/// the start of the text each time (a map of n roads took time in n²).
struct Lines<'input> {
    text: &'input str,
    /// The byte offset of each line's start, the first line's (0) included.
    starts: Vec<usize>,
}

impl<'input> Lines<'input> {
    fn new(text: &'input str) -> Lines<'input> {
        let mut starts = vec![0];
        starts.extend(
            text.bytes()
                .enumerate()
                .filter(|&(_, b)| b == b'\n')
                .map(|(i, _)| i + 1),
        );
        Lines { text, starts }
    }

    /// The line and column, both from 1, of byte `pos` (the column in characters, as
    /// roxmltree counts them).
    fn at(&self, pos: usize) -> (u32, u32) {
        let pos = pos.min(self.text.len());
        let line = self.starts.partition_point(|&s| s <= pos);
        let start = self.starts[line.saturating_sub(1)];
        let col = self
            .text
            .get(start..pos)
            .map_or(pos - start, |t| t.chars().count());
        (
            u32::try_from(line).unwrap_or(u32::MAX),
            u32::try_from(col + 1).unwrap_or(u32::MAX),
        )
    }
}

struct Cx<'a, 'input> {
    file: &'a str,
    lines: Lines<'input>,
}

impl Cx<'_, '_> {
    /// Line and column of `node`'s start.
    fn pos(&self, node: roxmltree::Node) -> (u32, u32) {
        self.lines.at(node.range().start)
    }

    fn err(&self, node: roxmltree::Node, element: String, message: String) -> MapError {
        let (line, column) = self.pos(node);
        MapError {
            file: self.file.to_string(),
            line,
            column,
            element,
            message,
        }
    }

    fn num(&self, node: roxmltree::Node, name: &str, what: &str) -> Result<f64, MapError> {
        let raw = node.attribute(name).ok_or_else(|| {
            self.err(
                node,
                what.to_string(),
                format!("attribute `{name}` is missing"),
            )
        })?;
        match raw.trim().parse::<f64>() {
            Ok(v) if v.is_finite() => Ok(v),
            _ => Err(self.err(
                node,
                what.to_string(),
                format!("attribute `{name}` is `{raw}`, not a finite number"),
            )),
        }
    }

    fn num_or(
        &self,
        node: roxmltree::Node,
        name: &str,
        what: &str,
        d: f64,
    ) -> Result<f64, MapError> {
        if node.attribute(name).is_none() {
            return Ok(d);
        }
        self.num(node, name, what)
    }

    fn poly(&self, n: roxmltree::Node, s_attr: &str, what: &str) -> Result<Poly, MapError> {
        Ok(Poly {
            s: self.num(n, s_attr, what)?,
            a: self.num_or(n, "a", what, 0.0)?,
            b: self.num_or(n, "b", what, 0.0)?,
            c: self.num_or(n, "c", what, 0.0)?,
            d: self.num_or(n, "d", what, 0.0)?,
        })
    }
}

fn children<'a, 'input>(
    n: roxmltree::Node<'a, 'input>,
    tag: &'a str,
) -> impl Iterator<Item = roxmltree::Node<'a, 'input>> + 'a {
    n.children().filter(move |c| c.has_tag_name(tag))
}

fn contact(s: Option<&str>) -> Contact {
    match s {
        Some("end") => Contact::End,
        _ => Contact::Start,
    }
}

/// Parse an OpenDRIVE file's text. `file` names it in errors.
pub fn parse(file: &str, text: &str) -> Result<Map, MapError> {
    let doc = roxmltree::Document::parse(text).map_err(|e| {
        let pos = e.pos();
        MapError {
            file: file.to_string(),
            line: pos.row,
            column: pos.col,
            element: "the XML".into(),
            message: e.to_string(),
        }
    })?;
    let cx = Cx {
        file,
        lines: Lines::new(text),
    };
    let root = doc.root_element();
    if !root.has_tag_name("OpenDRIVE") {
        return Err(cx.err(
            root,
            format!("<{}>", root.tag_name().name()),
            "an OpenDRIVE file's root element is <OpenDRIVE>".into(),
        ));
    }
    let header = children(root, "header").next();
    let version = match header {
        Some(h) => {
            let major = cx.num_or(h, "revMajor", "<header>", 1.0)? as u32;
            let minor = cx.num_or(h, "revMinor", "<header>", 4.0)? as u32;
            if major != 1 || !(4..=8).contains(&minor) {
                return Err(cx.err(
                    h,
                    "<header>".into(),
                    format!("OpenDRIVE {major}.{minor} is not supported: tscx reads 1.4 to 1.8"),
                ));
            }
            (major, minor)
        }
        None => (1, 4),
    };
    let mut roads = Vec::new();
    let mut total = 0.0;
    for r in children(root, "road") {
        roads.push(road(&cx, r, &mut total)?);
    }
    let mut junctions = Vec::new();
    for j in children(root, "junction") {
        let id = j.attribute("id").unwrap_or("").to_string();
        let mut connections = Vec::new();
        for c in children(j, "connection") {
            let what = format!("<connection> of junction `{id}`");
            let get = |name: &str| {
                c.attribute(name).map(str::to_string).ok_or_else(|| {
                    cx.err(c, what.clone(), format!("attribute `{name}` is missing"))
                })
            };
            connections.push(Connection {
                incoming: get("incomingRoad")?,
                connecting: get("connectingRoad")?,
                contact: contact(c.attribute("contactPoint")),
            });
        }
        junctions.push(Junction { id, connections });
    }
    if roads.is_empty() {
        return Err(cx.err(root, "<OpenDRIVE>".into(), "the map has no <road>".into()));
    }
    Ok(Map {
        file: file.to_string(),
        version,
        roads,
        junctions,
    })
}

/// Road `r`; `total` is the length of the reference lines before it, and grows by its
/// own (bounded by [`MAX_LENGTH`]).
fn road(cx: &Cx, r: roxmltree::Node, total: &mut f64) -> Result<Road, MapError> {
    let id = r.attribute("id").unwrap_or("").to_string();
    let what = format!("<road> `{id}`");
    let length = cx.num(r, "length", &what)?;
    if length < 0.0 {
        return Err(cx.err(r, what, format!("negative length {length}")));
    }
    if length > MAX_LENGTH {
        return Err(cx.err(
            r,
            what,
            format!("length {length} m is more than a map may have, {MAX_LENGTH:e} m"),
        ));
    }
    let junction = r
        .attribute("junction")
        .filter(|j| *j != "-1" && !j.is_empty())
        .map(str::to_string);
    let (mut predecessor, mut successor) = (None, None);
    if let Some(link) = children(r, "link").next() {
        for (tag, slot) in [
            ("predecessor", &mut predecessor),
            ("successor", &mut successor),
        ] {
            if let Some(l) = children(link, tag).next() {
                let eid = l.attribute("elementId").unwrap_or("").to_string();
                *slot = match l.attribute("elementType") {
                    Some("junction") => Some(Link::Junction { id: eid }),
                    _ => Some(Link::Road {
                        id: eid,
                        contact: contact(l.attribute("contactPoint")),
                    }),
                };
            }
        }
    }
    let mut geometries = Vec::new();
    if let Some(pv) = children(r, "planView").next() {
        for g in children(pv, "geometry") {
            let gw = format!("<geometry> of road `{id}`");
            let s = cx.num(g, "s", &gw)?;
            let x = cx.num(g, "x", &gw)?;
            let y = cx.num(g, "y", &gw)?;
            let hdg = cx.num(g, "hdg", &gw)?;
            let length = cx.num(g, "length", &gw)?;
            if length < 0.0 {
                return Err(cx.err(g, gw, format!("negative length {length}")));
            }
            *total += length;
            if *total > MAX_LENGTH {
                return Err(cx.err(
                    g,
                    gw,
                    format!("with its length {length} m the map's reference lines would be longer than {MAX_LENGTH:e} m, the most tscx samples"),
                ));
            }
            for (name, v) in [("x", x), ("y", y)] {
                if v.abs() > MAX_COORDINATE {
                    return Err(cx.err(
                        g,
                        gw,
                        format!("{name} = {v} is farther from the origin than {MAX_COORDINATE:e} m, the most a map may reach"),
                    ));
                }
            }
            let Some(shape) = g.children().find(|c| c.is_element()) else {
                return Err(cx.err(
                    g,
                    gw,
                    "no shape inside (line, arc, spiral, poly3 or paramPoly3)".into(),
                ));
            };
            let sw = format!("<{}> of road `{id}`", shape.tag_name().name());
            let kind = match shape.tag_name().name() {
                "line" => Kind::Line,
                "arc" => Kind::Arc {
                    curvature: cx.num(shape, "curvature", &sw)?,
                },
                "spiral" => {
                    let (start, end) = (
                        cx.num(shape, "curvStart", &sw)?,
                        cx.num(shape, "curvEnd", &sw)?,
                    );
                    if start.abs().max(end.abs()) > MAX_SPIRAL_CURVATURE {
                        return Err(cx.err(
                            shape,
                            sw,
                            format!("curvature from {start} to {end} /m: a spiral's is at most {MAX_SPIRAL_CURVATURE} /m (a radius of 1 m)"),
                        ));
                    }
                    Kind::Spiral { start, end }
                }
                "poly3" => Kind::poly3(
                    cx.num(shape, "a", &sw)?,
                    cx.num(shape, "b", &sw)?,
                    cx.num(shape, "c", &sw)?,
                    cx.num(shape, "d", &sw)?,
                    length,
                ),
                "paramPoly3" => {
                    let n = |k: &str| cx.num(shape, k, &sw);
                    Kind::param_poly3(
                        [n("aU")?, n("bU")?, n("cU")?, n("dU")?],
                        [n("aV")?, n("bV")?, n("cV")?, n("dV")?],
                        shape.attribute("pRange") != Some("arcLength"),
                        length,
                    )
                }
                other => {
                    return Err(cx.err(
                        shape,
                        sw.clone(),
                        format!("geometry `{other}` is not supported (line, arc, spiral, poly3 and paramPoly3 are)"),
                    ))
                }
            };
            geometries.push(Geometry {
                s,
                x,
                y,
                hdg,
                length,
                kind,
            });
        }
    }
    if geometries.is_empty() {
        return Err(cx.err(r, what, "the road has no <planView> geometry".into()));
    }
    geometries.sort_by(|a, b| a.s.total_cmp(&b.s));
    let mut lane_offsets = Vec::new();
    let mut sections = Vec::new();
    if let Some(lanes) = children(r, "lanes").next() {
        for o in children(lanes, "laneOffset") {
            lane_offsets.push(cx.poly(o, "s", &format!("<laneOffset> of road `{id}`"))?);
        }
        for sec in children(lanes, "laneSection") {
            let sw = format!("<laneSection> of road `{id}`");
            let s = cx.num(sec, "s", &sw)?;
            let mut section = LaneSection {
                s,
                left: Vec::new(),
                right: Vec::new(),
            };
            for (side, list) in [("left", &mut section.left), ("right", &mut section.right)] {
                let Some(group) = children(sec, side).next() else {
                    continue;
                };
                for l in children(group, "lane") {
                    let lw = format!("<lane> of road `{id}`");
                    let lid = cx.num(l, "id", &lw)? as i32;
                    let lw = format!("<lane> {lid} of road `{id}`");
                    if (side == "left") != (lid > 0) || lid == 0 {
                        return Err(cx.err(
                            l,
                            lw,
                            format!("lane id {lid} does not belong on the {side}"),
                        ));
                    }
                    if children(l, "border").next().is_some()
                        && children(l, "width").next().is_none()
                    {
                        return Err(cx.err(
                            l,
                            lw,
                            "lanes given by <border> are not supported; give <width>".into(),
                        ));
                    }
                    let mut widths = Vec::new();
                    for w in children(l, "width") {
                        widths.push(cx.poly(
                            w,
                            "sOffset",
                            &format!("<width> of lane {lid} of road `{id}`"),
                        )?);
                    }
                    widths.sort_by(|a, b| a.s.total_cmp(&b.s));
                    list.push(Lane {
                        id: lid,
                        kind: l.attribute("type").unwrap_or("none").to_string(),
                        widths,
                    });
                }
                list.sort_by_key(|l| l.id.abs());
                for (k, l) in list.iter().enumerate() {
                    if l.id.unsigned_abs() as usize != k + 1 {
                        return Err(cx.err(
                            sec,
                            sw.clone(),
                            format!("the {side} lanes are not numbered 1, 2, … outwards (lane {} is missing)", k + 1),
                        ));
                    }
                }
            }
            sections.push(section);
        }
    }
    lane_offsets.sort_by(|a, b| a.s.total_cmp(&b.s));
    sections.sort_by(|a, b| a.s.total_cmp(&b.s));
    let (line, column) = cx.pos(r);
    Ok(Road {
        id,
        name: r.attribute("name").unwrap_or("").to_string(),
        length,
        junction,
        predecessor,
        successor,
        geometries,
        lane_offsets,
        sections,
        line,
        column,
    })
}

#[cfg(test)]
mod tests {
    use super::Lines;

    #[test]
    fn lines_and_columns_are_roxmltrees() {
        let text = "<a>\n  <b é=\"ü\"/>\r\n\n\t<c>ö€<d/></c>\n<e/></a>";
        let doc = roxmltree::Document::parse(text).expect("parses");
        let lines = Lines::new(text);
        let mut checked = 0;
        for node in doc.descendants() {
            for pos in [node.range().start, node.range().end] {
                let want = doc.text_pos_at(pos);
                assert_eq!(lines.at(pos), (want.row, want.col), "at byte {pos}");
                checked += 1;
            }
        }
        assert!(checked > 10);
        let end = doc.text_pos_at(text.len() + 5);
        assert_eq!(lines.at(text.len() + 5), (end.row, end.col));
    }
}

//! A road network ready for projection: every reference line sampled densely (positions
//! and headings), a uniform grid over the samples, and the chains of linked roads along
//! which `s` continues.

use std::collections::HashMap;
use std::hash::{BuildHasherDefault, Hasher};

/// A grid cell's hash: two small integers mixed by a multiply (the grid's keys are not
/// chosen by an adversary, and SipHash would cost as much as a chord test).
#[derive(Default)]
struct CellHasher(u64);

impl Hasher for CellHasher {
    fn finish(&self) -> u64 {
        self.0
    }
    fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.0 = (self.0.rotate_left(8) ^ u64::from(b)).wrapping_mul(0x9E37_79B9_7F4A_7C15);
        }
    }
    fn write_i32(&mut self, i: i32) {
        self.0 = (self.0.rotate_left(32) ^ u64::from(i as u32)).wrapping_mul(0x9E37_79B9_7F4A_7C15);
    }
}

/// A chord of a reference line as a cell keeps it: its start, its direction vector and
/// 1/|direction|², so that the nearest chord is found by a scan of flat records.
#[derive(Clone, Copy, Debug)]
struct Chord {
    ax: f64,
    ay: f64,
    cx: f64,
    cy: f64,
    inv_len2: f64,
    road: u32,
    seg: u32,
}

type Grid = HashMap<(i32, i32), Vec<Chord>, BuildHasherDefault<CellHasher>>;

use crate::geometry::{Kind, Pose};
use crate::xodr::{piece, Contact, LaneSection, Link, Map, MapError, Road, MAX_COORDINATE};

/// Sample spacing along reference lines, metres: between samples a cubic Hermite curve
/// through their poses stays within nanometres of the true line.
const STEP: f64 = 1.0;
/// Grid cell size, metres.
const CELL: f64 = 10.0;
/// At most this many chords in all the grid's cells together (a chord is in every cell
/// its lanes' reach touches; 48 bytes each, so about 800 MB). A road network within the
/// limits of [`crate::xodr`] stays well below it unless a reference line jumps (a piece
/// starting far from where the last one ends) or lanes are hundreds of metres wide.
pub const MAX_GRID_ENTRIES: u64 = 1 << 24;

#[derive(Clone, Copy, Debug)]
struct Sample {
    s: f64,
    pose: Pose,
    /// cos and sin of the heading, for the Hermite curves.
    dir: (f64, f64),
    /// The geometry this sample lies on.
    geometry: u32,
}

/// Where a road lies in its chain: chain s = `offset` + `dir`·(s − start of travel).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Chain {
    /// The chain's number.
    pub id: u32,
    /// Chain s at the road's start of travel.
    pub offset: f64,
    /// +1 when the chain runs with the road's s, −1 against it.
    pub dir: f64,
}

struct RoadData {
    road: Road,
    samples: Vec<Sample>,
    chain: Chain,
}

/// A point of the network in road coordinates.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RoadPos {
    /// Index of the road in [`Network::roads`].
    pub road: usize,
    /// s along the road's own reference line, and t to its left.
    pub s: f64,
    /// t to the left of the reference line.
    pub t: f64,
    /// The lane the point is in (OpenDRIVE id: negative right of the reference line).
    pub lane: i32,
    /// The reference line's heading at s (map frame, radians).
    pub hdg: f64,
    /// s and t in the road's chain: s continues across linked roads, t to the left in
    /// the chain's direction.
    pub chain_s: f64,
    /// t to the left in the chain's direction.
    pub chain_t: f64,
    /// The chain's number.
    pub chain: u32,
}

/// A road network from an OpenDRIVE map.
pub struct Network {
    roads: Vec<RoadData>,
    grid: Grid,
    /// The map file, for messages.
    pub file: String,
    /// Total length of all reference lines, metres.
    pub length: f64,
}

impl std::fmt::Debug for Network {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "Network({}: {} roads, {:.0} m)",
            self.file,
            self.roads.len(),
            self.length
        )
    }
}

fn cell(x: f64, y: f64) -> (i32, i32) {
    ((x / CELL).floor() as i32, (y / CELL).floor() as i32)
}

/// The first and the last cell of the box around the chord from `a` to `b`, widened by
/// `reach` on every side.
fn chord_cells(a: Pose, b: Pose, reach: f64) -> ((i32, i32), (i32, i32)) {
    let (x0, x1) = (a.x.min(b.x) - reach, a.x.max(b.x) + reach);
    let (y0, y1) = (a.y.min(b.y) - reach, a.y.max(b.y) + reach);
    (cell(x0, y0), cell(x1, y1))
}

fn wrap(a: f64) -> f64 {
    let t = std::f64::consts::TAU;
    let r = a.rem_euclid(t);
    if r > std::f64::consts::PI {
        r - t
    } else {
        r
    }
}

impl Network {
    /// Sample, chain and index a map's roads. A road whose reference line leaves the
    /// map's bounds ([`MAX_COORDINATE`]), or whose chords would take the grid past
    /// [`MAX_GRID_ENTRIES`], is refused, naming it and its line.
    pub fn new(map: Map) -> Result<Network, MapError> {
        let refuse = |road: &Road, message: String| MapError {
            file: map.file.clone(),
            line: road.line,
            column: road.column,
            element: format!("<road> `{}`", road.id),
            message,
        };
        let mut roads: Vec<RoadData> = Vec::with_capacity(map.roads.len());
        let mut entries: u64 = 0;
        for road in map.roads {
            let samples = sample(&road);
            if let Some(p) = samples.iter().find(|p| {
                !(p.pose.x.abs() <= MAX_COORDINATE
                    && p.pose.y.abs() <= MAX_COORDINATE
                    && p.pose.hdg.is_finite())
            }) {
                return Err(refuse(
                    &road,
                    format!(
                        "its reference line reaches ({}, {}) at s = {}, farther from the origin than the limit of {MAX_COORDINATE:e} m",
                        p.pose.x, p.pose.y, p.s
                    ),
                ));
            }
            // What the road's chords take in the grid, before any of it is allocated.
            let reach = max_width(&road) + 1.0;
            let mut longest: f64 = 0.0;
            for w in samples.windows(2) {
                let (a, b) = (w[0].pose, w[1].pose);
                longest = longest.max((b.x - a.x).hypot(b.y - a.y));
                let (c0, c1) = chord_cells(a, b, reach);
                let cells = (i64::from(c1.0) - i64::from(c0.0) + 1)
                    .unsigned_abs()
                    .saturating_mul((i64::from(c1.1) - i64::from(c0.1) + 1).unsigned_abs());
                entries = entries.saturating_add(cells);
            }
            if entries > MAX_GRID_ENTRIES {
                return Err(refuse(
                    &road,
                    format!(
                        "with this road the map's {CELL} m grid would hold more than {MAX_GRID_ENTRIES} chords, its limit (the road's longest chord between samples {STEP} m apart is {longest:.0} m, its lanes reach {reach:.0} m from its reference line)"
                    ),
                ));
            }
            roads.push(RoadData {
                road,
                samples,
                chain: Chain {
                    id: u32::MAX,
                    offset: 0.0,
                    dir: 1.0,
                },
            });
        }
        chains(&mut roads, &map.junctions);
        let mut grid = Grid::default();
        let mut length = 0.0;
        // One road at a time, so that a cell's chords lie road by road (`locate`).
        for (ri, rd) in roads.iter().enumerate() {
            length += rd.road.length;
            let reach = max_width(&rd.road) + 1.0;
            for (i, w) in rd.samples.windows(2).enumerate() {
                let (a, b) = (w[0].pose, w[1].pose);
                let (c0, c1) = chord_cells(a, b, reach);
                for cx in c0.0..=c1.0 {
                    for cy in c0.1..=c1.1 {
                        let (dx, dy) = (b.x - a.x, b.y - a.y);
                        let len2 = dx * dx + dy * dy;
                        grid.entry((cx, cy)).or_default().push(Chord {
                            ax: a.x,
                            ay: a.y,
                            cx: dx,
                            cy: dy,
                            inv_len2: if len2 > 0.0 { 1.0 / len2 } else { 0.0 },
                            road: ri as u32,
                            seg: i as u32,
                        });
                    }
                }
            }
        }
        Ok(Network {
            roads,
            grid,
            file: map.file,
            length,
        })
    }

    /// How many roads the network has.
    pub fn road_count(&self) -> usize {
        self.roads.len()
    }

    /// Road `i`.
    pub fn road(&self, i: usize) -> &Road {
        &self.roads[i].road
    }

    /// Where road `i` lies in its chain.
    pub fn chain(&self, i: usize) -> Chain {
        self.roads[i].chain
    }

    /// The road of chain `chain` at chain coordinate `s`, and s along that road.
    pub fn chain_road(&self, chain: u32, s: f64) -> Option<(usize, f64)> {
        let (ri, rd) = self.roads.iter().enumerate().find(|(_, r)| {
            r.chain.id == chain && s >= r.chain.offset && s <= r.chain.offset + r.road.length
        })?;
        let along = s - rd.chain.offset;
        Some((
            ri,
            if rd.chain.dir > 0.0 {
                along
            } else {
                rd.road.length - along
            },
        ))
    }

    /// The index of the road with this OpenDRIVE id.
    pub fn road_index(&self, id: &str) -> Option<usize> {
        self.roads.iter().position(|r| r.road.id == id)
    }

    /// The reference line's pose at `s` of road `ri` (clamped to the road).
    pub fn pose(&self, ri: usize, s: f64) -> Pose {
        let rd = &self.roads[ri];
        let s = s.clamp(0.0, rd.road.length);
        let i = rd.samples.partition_point(|x| x.s <= s).saturating_sub(1);
        let smp = rd.samples[i];
        let g = &rd.road.geometries[smp.geometry as usize];
        let ds = s - smp.s;
        match g.kind {
            // From the sample, exactly: lines and arcs in closed form, spirals over a
            // fraction of a metre.
            Kind::Line | Kind::Arc { .. } | Kind::Spiral { .. } => {
                let k0 = curvature(g, smp.s - g.s);
                let k = match g.kind {
                    Kind::Spiral { start, end } if g.length > 0.0 => (end - start) / g.length,
                    _ => 0.0,
                };
                let local = crate::geometry::Geometry {
                    s: 0.0,
                    x: smp.pose.x,
                    y: smp.pose.y,
                    hdg: smp.pose.hdg,
                    length: ds.max(1e-12) * 2.0,
                    kind: if k == 0.0 {
                        Kind::Arc { curvature: k0 }
                    } else {
                        Kind::Spiral {
                            start: k0,
                            end: k0 + k * ds.max(1e-12) * 2.0,
                        }
                    },
                };
                local.pose(ds)
            }
            _ => g.pose((s - g.s).clamp(0.0, g.length)),
        }
    }

    /// The lane section and the lateral offset of the lanes' centre line at `s`.
    fn section(&self, ri: usize, s: f64) -> Option<(&LaneSection, f64)> {
        let road = &self.roads[ri].road;
        let i = road
            .sections
            .partition_point(|x| x.s <= s)
            .saturating_sub(1);
        let sec = road.sections.get(i)?;
        let offset = piece(&road.lane_offsets, s).map_or(0.0, |p| p.at(s));
        Some((sec, offset))
    }

    /// The lane boundaries at `s`, as t of each lane's edges: `(id, type, t_inner,
    /// t_outer)` for every lane, right lanes first (outermost first), then left ones.
    pub fn lanes_at(&self, ri: usize, s: f64) -> Vec<(i32, &str, f64, f64)> {
        let mut out = Vec::new();
        self.lanes_into(ri, s, |id, kind, a, b| out.push((id, kind, a, b)));
        out
    }

    /// [`Self::lanes_at`] without a list: each lane to `emit`, in the same order.
    pub fn lanes_into<'a>(
        &'a self,
        ri: usize,
        s: f64,
        mut emit: impl FnMut(i32, &'a str, f64, f64),
    ) {
        let Some((sec, offset)) = self.section(ri, s) else {
            return;
        };
        let ds = s - sec.s;
        let width = |l: &crate::xodr::Lane| piece(&l.widths, ds).map_or(0.0, |p| p.at(ds)).max(0.0);
        // Right lanes outermost first: their outer edge is offset minus the widths of
        // all of them up to it.
        let total: f64 = sec.right.iter().map(width).sum();
        let mut t = offset - total;
        for l in sec.right.iter().rev() {
            let w = width(l);
            emit(l.id, l.kind.as_str(), t + w, t);
            t += w;
        }
        let mut t = offset;
        for l in &sec.left {
            let w = width(l);
            emit(l.id, l.kind.as_str(), t, t + w);
            t += w;
        }
    }

    /// The lateral positions t of the edges of the driving lanes at `s` of road `ri`, on
    /// one side (the sign of the lanes' ids) or both, ascending, an edge two lanes share
    /// once: the lines a picture of the road draws.
    pub fn driving_edges(&self, ri: usize, s: f64, side: Option<i32>) -> Vec<f64> {
        let mut edges = Vec::new();
        self.lanes_into(ri, s, |id, kind, a, b| {
            if kind == "driving" && side.is_none_or(|d| id.signum() == d) {
                edges.push(a);
                edges.push(b);
            }
        });
        edges.sort_by(|a, b| a.total_cmp(b));
        edges.dedup_by(|a, b| (*a - *b).abs() < 1e-6);
        edges
    }

    /// Map coordinates of the point at (s, t) of road `ri`.
    pub fn to_map(&self, ri: usize, s: f64, t: f64) -> (f64, f64) {
        let p = self.pose(ri, s);
        (p.x - t * p.hdg.sin(), p.y + t * p.hdg.cos())
    }

    /// Road coordinates of a map point: the road whose lanes contain it (a road outside a
    /// junction before a connecting road; then the nearest reference line), or `None`
    /// when it is on no lane of any road.
    pub fn locate(&self, x: f64, y: f64) -> Option<RoadPos> {
        let cands = self.grid.get(&cell(x, y))?;
        // A cell's chords come road by road (`Network::new` fills the grid one road at a
        // time): the nearest chord of each run is its road's candidate, tried as soon as
        // the run ends, so that every road of the cell is tried, with no list to allocate.
        let mut found: Option<(RoadPos, bool, f64)> = None;
        let mut run: Option<(u32, u32, f64)> = None;
        for c in cands {
            let u = (((x - c.ax) * c.cx + (y - c.ay) * c.cy) * c.inv_len2).clamp(0.0, 1.0);
            let (dx, dy) = (c.ax + u * c.cx - x, c.ay + u * c.cy - y);
            let d2 = dx * dx + dy * dy;
            match &mut run {
                Some(r) if r.0 == c.road => {
                    if d2 < r.2 {
                        *r = (c.road, c.seg, d2);
                    }
                }
                _ => {
                    if let Some((ri, i, _)) = run {
                        self.try_road(ri as usize, i as usize, x, y, &mut found);
                    }
                    run = Some((c.road, c.seg, d2));
                }
            }
        }
        if let Some((ri, i, _)) = run {
            self.try_road(ri as usize, i as usize, x, y, &mut found);
        }
        found.map(|f| f.0)
    }

    /// Road `ri`, whose chord `i` is its nearest to (x, y), as a place of the point:
    /// kept in `found` when its lanes contain the point and it beats what `found` holds
    /// (a road outside a junction before a connecting road, then the nearer line).
    fn try_road(
        &self,
        ri: usize,
        i: usize,
        x: f64,
        y: f64,
        found: &mut Option<(RoadPos, bool, f64)>,
    ) {
        let rd = &self.roads[ri];
        // The foot on the curve through the nearest chord, or a neighbour's.
        let Some((s0, t0, h0)) = [Some(i), i.checked_sub(1), Some(i + 1)]
            .into_iter()
            .flatten()
            .filter(|&j| j + 1 < rd.samples.len())
            .find_map(|j| foot(rd.samples[j], rd.samples[j + 1], x, y))
        else {
            return;
        };
        // The Hermite curve through samples a metre apart is within micrometres of the
        // line for any road's curvature: no exact refinement is needed.
        let (s, t, hdg) = (s0, t0, h0);
        let Some(lane) = self.lane_at(ri, s, t) else {
            return;
        };
        let in_junction = rd.road.junction.is_some();
        let better = match found {
            None => true,
            Some((_, j, at)) => (*j && !in_junction) || (*j == in_junction && t.abs() < *at),
        };
        if !better {
            return;
        }
        let ch = rd.chain;
        let along = if ch.dir > 0.0 { s } else { rd.road.length - s };
        let pos = RoadPos {
            road: ri,
            s,
            t,
            lane,
            hdg,
            chain_s: ch.offset + along,
            chain_t: ch.dir * t,
            chain: ch.id,
        };
        *found = Some((pos, in_junction, t.abs()));
    }

    /// The lane that contains lateral position `t` at `s` of road `ri`, if any.
    pub fn lane_at(&self, ri: usize, s: f64, t: f64) -> Option<i32> {
        let (sec, offset) = self.section(ri, s)?;
        let ds = s - sec.s;
        let width = |l: &crate::xodr::Lane| piece(&l.widths, ds).map_or(0.0, |p| p.at(ds)).max(0.0);
        let (side, sign) = if t < offset {
            (&sec.right, -1.0)
        } else {
            (&sec.left, 1.0)
        };
        let mut edge = offset;
        for l in side {
            let next = edge + sign * width(l);
            if (t - edge) * (t - next) <= 0.0 {
                return Some(l.id);
            }
            edge = next;
        }
        None
    }

    /// The heading of a map-frame yaw relative to the chain's direction at `pos`.
    pub fn relative_heading(&self, pos: &RoadPos, yaw: f64) -> f64 {
        let ch = self.roads[pos.road].chain;
        let hdg = if ch.dir > 0.0 {
            pos.hdg
        } else {
            pos.hdg + std::f64::consts::PI
        };
        wrap(yaw - hdg)
    }
}

fn curvature(g: &crate::geometry::Geometry, ds: f64) -> f64 {
    match g.kind {
        Kind::Line => 0.0,
        Kind::Arc { curvature } => curvature,
        Kind::Spiral { start, end } if g.length > 0.0 => start + (end - start) * ds / g.length,
        _ => 0.0,
    }
}

/// The foot of (x, y) on the Hermite curve from sample a to b, as (s, t, heading), if it
/// falls within the interval.
fn foot(a: Sample, b: Sample, x: f64, y: f64) -> Option<(f64, f64, f64)> {
    let h = b.s - a.s;
    if h <= 0.0 {
        return None;
    }
    let (p0, p1) = ((a.pose.x, a.pose.y), (b.pose.x, b.pose.y));
    let (t0, t1) = ((h * a.dir.0, h * a.dir.1), (h * b.dir.0, h * b.dir.1));
    let at = |u: f64| {
        let (u2, u3) = (u * u, u * u * u);
        let (h00, h10, h01, h11) = (
            2.0 * u3 - 3.0 * u2 + 1.0,
            u3 - 2.0 * u2 + u,
            -2.0 * u3 + 3.0 * u2,
            u3 - u2,
        );
        let d = (
            6.0 * u2 - 6.0 * u,
            3.0 * u2 - 4.0 * u + 1.0,
            -6.0 * u2 + 6.0 * u,
            3.0 * u2 - 2.0 * u,
        );
        let dd = (
            12.0 * u - 6.0,
            6.0 * u - 4.0,
            -12.0 * u + 6.0,
            6.0 * u - 2.0,
        );
        let f = |k: (f64, f64, f64, f64), i: usize| {
            let c = |p: (f64, f64)| if i == 0 { p.0 } else { p.1 };
            k.0 * c(p0) + k.1 * c(t0) + k.2 * c(p1) + k.3 * c(t1)
        };
        (
            (f((h00, h10, h01, h11), 0), f((h00, h10, h01, h11), 1)),
            (f(d, 0), f(d, 1)),
            (f(dd, 0), f(dd, 1)),
        )
    };
    // Start from the chord.
    let (cx, cy) = (p1.0 - p0.0, p1.1 - p0.1);
    let mut u = (((x - p0.0) * cx + (y - p0.1) * cy) / (cx * cx + cy * cy)).clamp(-0.5, 1.5);
    for _ in 0..3 {
        let (p, d, dd) = at(u);
        let (ex, ey) = (p.0 - x, p.1 - y);
        let g = ex * d.0 + ey * d.1;
        let gp = d.0 * d.0 + d.1 * d.1 + ex * dd.0 + ey * dd.1;
        if gp.abs() < 1e-12 {
            break;
        }
        u -= g / gp;
    }
    if !(-1e-9..=1.0 + 1e-9).contains(&u) {
        return None;
    }
    let (p, d, _) = at(u);
    let n = (d.0 * d.0 + d.1 * d.1).sqrt();
    let t = (d.0 * (y - p.1) - d.1 * (x - p.0)) / n;
    Some((a.s + u * h, t, d.1.atan2(d.0)))
}

/// Poses every [`STEP`] metres and at every geometry's start and end.
fn sample(road: &Road) -> Vec<Sample> {
    let mut out = Vec::new();
    let at = |s: f64, pose: Pose, gi: usize| Sample {
        s,
        pose,
        dir: (pose.hdg.cos(), pose.hdg.sin()),
        geometry: gi as u32,
    };
    for (gi, g) in road.geometries.iter().enumerate() {
        let n = ((g.length / STEP).ceil() as usize).max(1);
        let poses = g.poses(n);
        let last = gi + 1 == road.geometries.len();
        for (k, pose) in poses.into_iter().enumerate() {
            if k < n || last {
                out.push(at(g.s + g.length * k as f64 / n as f64, pose, gi));
            }
        }
    }
    out
}

/// The widest the lanes get on either side, for the grid's reach.
fn max_width(road: &Road) -> f64 {
    let mut m: f64 = 0.0;
    for sec in &road.sections {
        for side in [&sec.left, &sec.right] {
            let mut total = 0.0;
            for l in side {
                total += l
                    .widths
                    .iter()
                    .map(|w| {
                        // Widths are cubics: take the larger end of each, generously.
                        w.a.abs() + w.b.abs() * 50.0 + w.c.abs() * 2500.0 + w.d.abs() * 125_000.0
                    })
                    .fold(0.0, f64::max)
                    .min(50.0);
            }
            m = m.max(total);
        }
    }
    let off = road
        .lane_offsets
        .iter()
        .map(|o| o.a.abs() + o.b.abs() * 50.0)
        .fold(0.0, f64::max)
        .min(50.0);
    m + off
}

/// Chains of roads linked end to start (through a junction's connecting road where a
/// road leads into one), so that s continues along them.
fn chains(roads: &mut [RoadData], junctions: &[crate::xodr::Junction]) {
    let index: HashMap<String, usize> = roads
        .iter()
        .enumerate()
        .map(|(i, r)| (r.road.id.clone(), i))
        .collect();
    // The road (and the end at which it is entered) that follows road `i` when it is
    // left at its end (`forward`) or its start.
    let next = |roads: &[RoadData], i: usize, forward: bool| -> Option<(usize, Contact)> {
        let r = &roads[i].road;
        let link = if forward {
            &r.successor
        } else {
            &r.predecessor
        };
        match link.as_ref()? {
            Link::Road { id, contact } => Some((*index.get(id)?, *contact)),
            Link::Junction { id } => {
                let j = junctions.iter().find(|j| &j.id == id)?;
                // Of the connecting roads leaving from here, the straightest.
                let here = if forward {
                    roads[i].samples.last()?.pose.hdg
                } else {
                    roads[i].samples.first()?.pose.hdg + std::f64::consts::PI
                };
                j.connections
                    .iter()
                    .filter(|c| c.incoming == r.id)
                    .filter_map(|c| {
                        let k = *index.get(&c.connecting)?;
                        let (s0, s1) = (roads[k].samples.first()?, roads[k].samples.last()?);
                        let (start, end) = match c.contact {
                            Contact::Start => (s0.pose.hdg, s1.pose.hdg),
                            Contact::End => (
                                s1.pose.hdg + std::f64::consts::PI,
                                s0.pose.hdg + std::f64::consts::PI,
                            ),
                        };
                        let turn = wrap(start - here).abs() + wrap(end - start).abs();
                        Some((turn, k, c.contact))
                    })
                    .min_by(|a, b| a.0.total_cmp(&b.0))
                    .map(|(_, k, c)| (k, c))
            }
        }
    };
    let mut id = 0u32;
    for start in 0..roads.len() {
        if roads[start].chain.id != u32::MAX {
            continue;
        }
        // Walk back to the chain's first road (stopping at a loop).
        let (mut first, mut dir) = (start, 1.0);
        let mut seen = vec![start];
        while let Some((k, c)) = next(roads, first, dir < 0.0) {
            if seen.contains(&k) || roads[k].chain.id != u32::MAX {
                break;
            }
            seen.push(k);
            first = k;
            // Entered at its end when walking back means it runs forward in the chain.
            dir = if c == Contact::End { 1.0 } else { -1.0 };
        }
        // Then forward, assigning offsets.
        let (mut cur, mut offset) = (first, 0.0);
        loop {
            roads[cur].chain = Chain { id, offset, dir };
            offset += roads[cur].road.length;
            let Some((k, c)) = next(roads, cur, dir > 0.0) else {
                break;
            };
            if roads[k].chain.id != u32::MAX {
                break;
            }
            cur = k;
            dir = if c == Contact::Start { 1.0 } else { -1.0 };
        }
        id += 1;
    }
}

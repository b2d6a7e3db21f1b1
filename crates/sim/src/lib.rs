//! An embedded simulator of the paper's overtaking, so that the whole method runs on a bare
//! machine.
//!
//! A straight two-lane carriageway (lanes 3.5 m wide, the road frame of docs/frames.md: x along the
//! road, y to the left, boundaries yR = −3.5, yM = 0, yL = 3.5). Every vehicle follows the
//! Intelligent Driver Model (IDM) along x; lane changes follow a smooth lateral profile over
//! a few seconds, with the indicator set before and cleared after. The automated vehicle's
//! policy drives the four phases: approach a slower vehicle, close the gap, indicate and
//! change left when the left lane is free, pass, indicate right and return in front of it.
//! Scenarios are TOML ([`Scenario`]); a run is deterministic for a given seed.

use serde::Deserialize;
use tscx_model::frame::{Frame, Object, Value};

pub mod sea;
pub use sea::{Colreg, VesselSpec};

/// The width of each of the road's two lanes, metres.
pub const LANE_WIDTH: f64 = 3.5;
/// The road's line anchors: right edge, centre line, left edge.
pub const Y_RIGHT: f64 = -LANE_WIDTH;
/// See [`Y_RIGHT`].
pub const Y_MID: f64 = 0.0;
/// See [`Y_RIGHT`].
pub const Y_LEFT: f64 = LANE_WIDTH;
/// Lateral positions of the lane centres, and of the hard shoulder right of the road.
pub const RIGHT_LANE: f64 = -LANE_WIDTH / 2.0;
/// See [`RIGHT_LANE`].
pub const LEFT_LANE: f64 = LANE_WIDTH / 2.0;
/// See [`RIGHT_LANE`].
pub const SHOULDER: f64 = -LANE_WIDTH - 1.1;
/// On a three-lane road (`lanes = 3`) the left lane lies beyond `Y_LEFT`, up to this line;
/// the middle lane is the two-lane road's left one.
pub const Y_LEFT_3: f64 = 2.0 * LANE_WIDTH;
/// The left lane's centre on a three-lane road.
pub const LEFT_LANE_3: f64 = 1.5 * LANE_WIDTH;
/// How far a car moves aside from its lane's centre to open a rescue lane, m.
pub const ASIDE: f64 = 1.0;
const CAR_LENGTH: f64 = 4.5;
/// Internal integration step; frames are sampled from it at the scenario's rate.
const DT: f64 = 0.005;

/// The built-in scenarios, as TOML (also in `examples/scenarios/`).
pub const BUILTIN: &[(&str, &str)] = &[
    (
        "overtaking",
        include_str!("../../../examples/scenarios/overtaking.toml"),
    ),
    (
        "cut-in",
        include_str!("../../../examples/scenarios/cut-in.toml"),
    ),
    (
        "cut-in-swerve",
        include_str!("../../../examples/scenarios/cut-in-swerve.toml"),
    ),
    (
        "rural-wait",
        include_str!("../../../examples/scenarios/rural-wait.toml"),
    ),
    (
        "rural-pull-out",
        include_str!("../../../examples/scenarios/rural-pull-out.toml"),
    ),
    (
        "crossing-yield",
        include_str!("../../../examples/scenarios/crossing-yield.toml"),
    ),
    (
        "crossing-drive",
        include_str!("../../../examples/scenarios/crossing-drive.toml"),
    ),
    (
        "merge-let-in",
        include_str!("../../../examples/scenarios/merge-let-in.toml"),
    ),
    (
        "merge-block",
        include_str!("../../../examples/scenarios/merge-block.toml"),
    ),
    (
        "rescue-lane",
        include_str!("../../../examples/scenarios/rescue-lane.toml"),
    ),
    (
        "rescue-lane-stay",
        include_str!("../../../examples/scenarios/rescue-lane-stay.toml"),
    ),
    (
        "rescue-lane-into",
        include_str!("../../../examples/scenarios/rescue-lane-into.toml"),
    ),
    (
        "rescue-lane-left",
        include_str!("../../../examples/scenarios/rescue-lane-left.toml"),
    ),
    (
        "colreg-head-on",
        include_str!("../../../examples/scenarios/colreg-head-on.toml"),
    ),
    (
        "colreg-head-on-stand-on",
        include_str!("../../../examples/scenarios/colreg-head-on-stand-on.toml"),
    ),
    (
        "colreg-crossing",
        include_str!("../../../examples/scenarios/colreg-crossing.toml"),
    ),
    (
        "colreg-crossing-stand-on",
        include_str!("../../../examples/scenarios/colreg-crossing-stand-on.toml"),
    ),
    (
        "colreg-overtaken",
        include_str!("../../../examples/scenarios/colreg-overtaken.toml"),
    ),
    (
        "colreg-overtaken-alter",
        include_str!("../../../examples/scenarios/colreg-overtaken-alter.toml"),
    ),
    (
        "overtake-right",
        include_str!("../../../examples/scenarios/overtake-right.toml"),
    ),
    (
        "abort",
        include_str!("../../../examples/scenarios/abort.toml"),
    ),
    (
        "blocked",
        include_str!("../../../examples/scenarios/blocked.toml"),
    ),
    (
        "noisy",
        include_str!("../../../examples/scenarios/noisy.toml"),
    ),
];

/// A scenario: the AV's start and policy, the other vehicles, the noise, the road.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// Its name (`overtaking`).
    pub name: String,
    /// What happens in it, in words.
    #[serde(default)]
    pub description: String,
    /// Seconds simulated.
    #[serde(default = "default_duration")]
    pub duration: f64,
    /// Frames per second.
    #[serde(default = "default_rate")]
    pub rate: f64,
    /// The seed of the noise.
    #[serde(default)]
    pub seed: u64,
    /// Noise on the frames.
    #[serde(default)]
    pub noise: Noise,
    /// Where and how fast the AV starts.
    pub ego: Start,
    /// How the AV drives.
    #[serde(default)]
    pub policy: Policy,
    /// The other vehicles.
    #[serde(default)]
    pub vehicles: Vec<VehicleSpec>,
    /// At sea instead of on a road: the other vessels (ego is then the own ship, and
    /// frames are in its frame: [`sea`]).
    #[serde(default)]
    pub vessels: Vec<VesselSpec>,
    /// Drive on a road of an OpenDRIVE map: frames then carry map-frame positions.
    #[serde(default)]
    pub map: Option<MapPlacement>,
    /// A pedestrian crossing across the road (frames then carry a `Crossing` object).
    #[serde(default)]
    pub crossing: Option<CrossingSpec>,
    /// Pedestrians, each walking across the road (frames carry `Pedestrian` objects).
    #[serde(default)]
    pub pedestrians: Vec<PedestrianSpec>,
    /// Two lanes (`DoubleLane` road, yR, yM, yL) or three (`TripleLane`, y0 … y3, the
    /// third lane left of the two-lane road).
    #[serde(default = "two")]
    pub lanes: u8,
    /// The right lane ends here (an on-ramp's acceleration lane): frames then carry a
    /// `LaneEnd` object with `x_end`, metres along the road.
    #[serde(default)]
    pub lane_end: Option<f64>,
    /// The map, once read ([`Scenario::parse_in`]).
    #[serde(skip)]
    pub network: Option<std::sync::Arc<tscx_map::Network>>,
}

/// A pedestrian crossing: the stretch of road from `x0` to `x1` where pedestrians cross.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CrossingSpec {
    /// Where the crossing begins along the road, metres.
    pub x0: f64,
    /// Where it ends.
    pub x1: f64,
}

/// A pedestrian who starts walking across the road at a set time.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PedestrianSpec {
    /// Its id in frames.
    pub id: String,
    /// Where along the road it crosses, metres.
    pub x: f64,
    /// Where it starts, laterally (right of the road is below `Y_RIGHT`), metres.
    pub y: f64,
    /// Walking speed, m/s; positive walks to the left.
    pub v: f64,
    /// When it starts walking, s.
    #[serde(default)]
    pub start: f64,
}

/// Where the scenario's straight two-lane road lies on a map: its x = 0 at `s` along
/// the chain of road `road`, its two lanes on the two rightmost driving lanes there.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MapPlacement {
    /// The OpenDRIVE file, relative to the scenario file.
    pub file: String,
    /// The OpenDRIVE id of the road the drive starts on (default: the first road).
    #[serde(default)]
    pub road: Option<String>,
    /// s along that road of the scenario's x = 0, metres.
    #[serde(default)]
    pub s: f64,
}

fn two() -> u8 {
    2
}

fn default_duration() -> f64 {
    40.0
}

fn default_rate() -> f64 {
    20.0
}

/// Sensor noise and dropped frames.
#[derive(Clone, Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Noise {
    /// Standard deviation of Gaussian noise on every vehicle position, in metres.
    #[serde(default)]
    pub position: f64,
    /// Probability that a frame is dropped.
    #[serde(default)]
    pub drop: f64,
}

/// A lane of the road.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
pub enum Lane {
    /// The right lane.
    Right,
    /// The middle lane of a three-lane road.
    Middle,
    /// The left lane.
    Left,
}

impl Lane {
    /// The lane's centre on a road of `lanes` lanes.
    fn y(self, lanes: u8) -> f64 {
        match (self, lanes) {
            (Lane::Right, _) => RIGHT_LANE,
            (Lane::Middle, _) | (Lane::Left, 2) => LEFT_LANE,
            (Lane::Left, _) => LEFT_LANE_3,
        }
    }
}

/// Where and how fast a vehicle starts.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Start {
    /// Position along the road, metres.
    #[serde(default)]
    pub x: f64,
    /// Its lane.
    #[serde(default = "right")]
    pub lane: Lane,
    /// Speed, m/s.
    pub v: f64,
    /// At sea: the own ship's course, degrees clockwise from north.
    #[serde(default)]
    pub course: f64,
}

fn right() -> Lane {
    Lane::Right
}

/// The automated vehicle's driving policy; every field has a default.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Policy {
    /// Speed the AV wants to drive, m/s.
    pub desired_speed: f64,
    /// IDM time headway while following, s.
    pub time_headway: f64,
    /// IDM maximum acceleration and comfortable deceleration, m/s².
    pub acceleration: f64,
    /// See `acceleration`.
    pub deceleration: f64,
    /// Start indicating when the car ahead is this close (centre to centre), m.
    pub overtake_gap: f64,
    /// How far behind and ahead in the target lane must be free, m.
    pub free_behind: f64,
    /// See `free_behind`.
    pub free_ahead: f64,
    /// Indicate this long before steering, s.
    pub indicate_before: f64,
    /// Duration of a lane change, s.
    pub lane_change_time: f64,
    /// Return to the right lane once this far ahead of the overtaken car, m.
    pub return_gap: f64,
    /// `left` overtakes as it should; `right` passes on the hard shoulder (unexpectable).
    pub pass_side: Side,
    /// Abort the lane change at this fraction of it (0–1): steer back, brake, fall back.
    pub abort_at: Option<f64>,
    /// Speed below the other car's to brake to when aborting, m/s.
    pub abort_slowdown: f64,
    /// Stop before a crossing while a pedestrian is on the road or within `kerb` of it;
    /// `false` drives on regardless (unexpectable).
    pub yield_to_pedestrians: bool,
    /// How near the road's edge a pedestrian counts as entering the crossing, m.
    pub kerb: f64,
    /// What the AV does for an emergency vehicle coming from behind with its siren on:
    /// move aside (`aside`, to the right, or to the left in the left lane), `stay` in the
    /// middle of its lane, or move `into` the rescue lane (both unexpectable).
    pub rescue_lane: RescueLane,
    /// How far behind an emergency vehicle with its siren on is heard, m.
    pub rescue_distance: f64,
    /// At sea: what the own ship does in an encounter (`comply`, `port`, `stand-on`).
    pub colreg: Colreg,
    /// At sea: the range within which the own ship acts on an encounter, m.
    pub act_range: f64,
    /// At sea: how far it alters course, degrees.
    pub alteration: f64,
    /// At sea: how fast it turns, degrees per second.
    pub turn_rate: f64,
}

/// The AV's answer to an emergency vehicle from behind.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
pub enum RescueLane {
    /// Move aside and let it through: the rescue lane ("Rettungsgasse").
    Aside,
    /// Stay in the middle of the lane.
    Stay,
    /// Move into the rescue lane itself.
    Into,
}

/// Which side the AV passes on.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
pub enum Side {
    /// On the left, as it should.
    Left,
    /// On the right (the hard shoulder): unexpectable.
    Right,
}

impl Default for Policy {
    fn default() -> Self {
        Policy {
            desired_speed: 30.0,
            time_headway: 0.6,
            acceleration: 1.5,
            deceleration: 2.0,
            overtake_gap: 21.0,
            free_behind: 20.0,
            free_ahead: 50.0,
            indicate_before: 1.5,
            lane_change_time: 3.0,
            return_gap: 12.0,
            pass_side: Side::Left,
            abort_at: None,
            abort_slowdown: 4.0,
            yield_to_pedestrians: true,
            kerb: 2.0,
            rescue_lane: RescueLane::Aside,
            rescue_distance: 150.0,
            colreg: Colreg::Comply,
            act_range: 2000.0,
            alteration: 60.0,
            turn_rate: 1.5,
        }
    }
}

/// Another vehicle of the scenario.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VehicleSpec {
    /// Its id in frames.
    pub id: String,
    /// Start position along the road, metres.
    pub x: f64,
    /// Its start lane.
    #[serde(default = "right")]
    pub lane: Lane,
    /// Start speed, m/s.
    pub v: f64,
    /// IDM desired speed; defaults to the start speed.
    pub desired_speed: Option<f64>,
    /// Keep pace beside the AV (at `pace_offset` metres along x) until this time, then
    /// drive on with IDM: a car that blocks the left lane for a while.
    pub pace_ego_until: Option<f64>,
    /// See `pace_ego_until`.
    #[serde(default)]
    pub pace_offset: f64,
    /// A lane change of this vehicle: a car cutting in ahead of the AV, or leaving.
    pub lane_change: Option<CutIn>,
    /// Oncoming traffic: the vehicle drives the other way (x decreasing), as on a road
    /// with one lane per direction; it follows only oncoming vehicles.
    #[serde(default)]
    pub oncoming: bool,
    /// An emergency vehicle (class `EmergencyVehicle`, with a `siren`): it drives on the
    /// line between the left lane and the one right of it, where the others leave it a
    /// rescue lane, and brakes for whoever does not.
    #[serde(default)]
    pub emergency: bool,
    /// When its siren goes on, s (an emergency vehicle only).
    #[serde(default)]
    pub siren_from: f64,
}

/// A lane change another vehicle makes at a set time, indicating first.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CutIn {
    /// When it begins to steer, s.
    pub at: f64,
    /// The lane it moves to.
    pub to: Lane,
    /// How long the move takes, s.
    #[serde(default = "three")]
    pub duration: f64,
    /// How long it indicates before steering, s.
    #[serde(default = "one")]
    pub indicate: f64,
}

fn three() -> f64 {
    3.0
}

fn one() -> f64 {
    1.0
}

/// A scenario that cannot be used.
#[derive(Clone, Debug, PartialEq)]
pub struct ScenarioError(pub String);

impl std::fmt::Display for ScenarioError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for ScenarioError {}

impl Scenario {
    /// Parse a scenario whose map, if it names one, is relative to `dir`.
    pub fn parse_in(
        name: &str,
        text: &str,
        dir: &std::path::Path,
    ) -> Result<Scenario, ScenarioError> {
        let mut s = Scenario::parse_text(name, text)?;
        if let Some(m) = &s.map {
            let net = tscx_map::load(&dir.join(&m.file))
                .map_err(|e| ScenarioError(format!("{name}: map: {e}")))?;
            if let Some(id) = &m.road {
                if net.road_index(id).is_none() {
                    return Err(ScenarioError(format!(
                        "{name}: map: {} has no road `{id}`",
                        net.file
                    )));
                }
            }
            s.network = Some(std::sync::Arc::new(net));
        }
        Ok(s)
    }

    /// Parse a scenario; a map it names is relative to the working directory.
    pub fn parse(name: &str, text: &str) -> Result<Scenario, ScenarioError> {
        Scenario::parse_in(name, text, std::path::Path::new("."))
    }

    fn parse_text(name: &str, text: &str) -> Result<Scenario, ScenarioError> {
        let s: Scenario = toml::from_str(text).map_err(|e| {
            let at = e.span().map(|sp| {
                let before = text.get(..sp.start.min(text.len())).unwrap_or("");
                let line = before.matches('\n').count() + 1;
                let col = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
                format!("{line}:{col}: ")
            });
            ScenarioError(format!(
                "{name}:{}{}",
                at.unwrap_or_default(),
                e.message().trim()
            ))
        })?;
        let bad = |m: String| Err(ScenarioError(format!("{name}: {m}")));
        if !(s.rate.is_finite() && s.rate > 0.0 && s.rate <= 1000.0) {
            return bad(format!(
                "rate {} must be between 0 and 1000 frames per second",
                s.rate
            ));
        }
        if !(s.duration.is_finite() && s.duration > 0.0 && s.duration <= 86_400.0) {
            return bad(format!(
                "duration {} must be between 0 and 86400 s",
                s.duration
            ));
        }
        if !((0.0..=1.0).contains(&s.noise.drop)
            && s.noise.position >= 0.0
            && s.noise.position.is_finite())
        {
            return bad("noise: position must be ≥ 0 and drop between 0 and 1".into());
        }
        if let Some(a) = s.policy.abort_at {
            if !(0.0..1.0).contains(&a) {
                return bad(format!("policy.abort_at {a} must be in [0, 1)"));
            }
        }
        let p = &s.policy;
        for (what, v) in [
            ("desired_speed", p.desired_speed),
            ("time_headway", p.time_headway),
            ("acceleration", p.acceleration),
            ("deceleration", p.deceleration),
            ("lane_change_time", p.lane_change_time),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return bad(format!("policy.{what} must be positive"));
            }
        }
        if !(s.lanes == 2 || s.lanes == 3) {
            return bad(format!("lanes = {} must be 2 or 3", s.lanes));
        }
        let lanes_used = std::iter::once(s.ego.lane)
            .chain(s.vehicles.iter().map(|v| v.lane))
            .chain(
                s.vehicles
                    .iter()
                    .filter_map(|v| v.lane_change.as_ref().map(|c| c.to)),
            );
        if s.lanes == 2 && lanes_used.into_iter().any(|l| l == Lane::Middle) {
            return bad("lane \"middle\" needs a three-lane road (lanes = 3)".into());
        }
        if !(p.rescue_distance.is_finite() && p.rescue_distance > 0.0) {
            return bad("policy.rescue_distance must be positive".into());
        }
        if !s.vessels.is_empty() {
            if !s.vehicles.is_empty() || !s.pedestrians.is_empty() || s.map.is_some() {
                return bad(
                    "a scenario at sea (vessels) has no vehicles, pedestrians or map".into(),
                );
            }
            for (what, v) in [
                ("act_range", p.act_range),
                ("alteration", p.alteration),
                ("turn_rate", p.turn_rate),
            ] {
                if !(v.is_finite() && v > 0.0) {
                    return bad(format!("policy.{what} must be positive"));
                }
            }
            let mut seen = vec!["ego"];
            for v in &s.vessels {
                if seen.contains(&v.id.as_str()) {
                    return bad(format!(
                        "vessel id `{}` is used twice (or is reserved)",
                        v.id
                    ));
                }
                let numbers = [v.x, v.y, v.v, v.course];
                if !(numbers.iter().all(|n| n.is_finite()) && v.v >= 0.0) {
                    return bad(format!(
                        "vessel `{}`: x, y, v and course must be numbers, v ≥ 0",
                        v.id
                    ));
                }
                seen.push(&v.id);
            }
        }
        let mut ids = vec!["ego"];
        for v in &s.vehicles {
            if ids.contains(&v.id.as_str()) || v.id == "road" {
                return bad(format!(
                    "vehicle id `{}` is used twice (or is reserved)",
                    v.id
                ));
            }
            ids.push(&v.id);
        }
        for w in &s.pedestrians {
            if ids.contains(&w.id.as_str()) || matches!(w.id.as_str(), "road" | "crossing") {
                return bad(format!(
                    "pedestrian id `{}` is used twice (or is reserved)",
                    w.id
                ));
            }
            if !(w.x.is_finite() && w.y.is_finite() && w.v.is_finite() && w.start >= 0.0) {
                return bad(format!(
                    "pedestrian `{}`: x, y, v and start must be numbers, start ≥ 0",
                    w.id
                ));
            }
            ids.push(&w.id);
        }
        if let Some(c) = &s.crossing {
            if !(c.x0.is_finite() && c.x1.is_finite() && c.x0 < c.x1) {
                return bad(format!(
                    "crossing: x0 {} must be less than x1 {}",
                    c.x0, c.x1
                ));
            }
        }
        Ok(s)
    }

    /// A scenario built into tscx, by name.
    pub fn builtin(name: &str) -> Option<Scenario> {
        BUILTIN
            .iter()
            .find(|(n, _)| *n == name)
            .and_then(|(n, t)| Scenario::parse(n, t).ok())
    }
}

/// A small deterministic generator (SplitMix64) with Gaussian samples (Box–Muller).
#[derive(Clone, Debug)]
struct Rng(u64);

impl Rng {
    fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }

    fn gauss(&mut self) -> f64 {
        let u = self.uniform().max(1e-300);
        let v = self.uniform();
        (-2.0 * u.ln()).sqrt() * (2.0 * std::f64::consts::PI * v).cos()
    }
}

#[derive(Clone, Debug)]
struct LaneChange {
    y0: f64,
    y1: f64,
    t0: f64,
    duration: f64,
}

impl LaneChange {
    /// A cosine profile: zero lateral speed at both ends, never a jump.
    fn y(&self, t: f64) -> f64 {
        let u = ((t - self.t0) / self.duration).clamp(0.0, 1.0);
        self.y0 + (self.y1 - self.y0) * (1.0 - (std::f64::consts::PI * u).cos()) / 2.0
    }

    fn done(&self, t: f64) -> bool {
        t >= self.t0 + self.duration
    }

    fn progress(&self, t: f64) -> f64 {
        ((t - self.t0) / self.duration).clamp(0.0, 1.0)
    }
}

#[derive(Clone, Debug)]
struct Vehicle {
    id: String,
    x: f64,
    y: f64,
    v: f64,
    v0: f64,
    headway: f64,
    accel: f64,
    decel: f64,
    ind_l: bool,
    ind_r: bool,
    change: Option<LaneChange>,
    pace_until: Option<f64>,
    pace_offset: f64,
    cut_in: Option<CutIn>,
    /// +1 along the road, −1 for oncoming traffic.
    dir: f64,
    /// An emergency vehicle, and when its siren goes on.
    siren_from: Option<f64>,
    /// Making way for an emergency vehicle: not yet, aside, back in the lane's centre.
    rescue: Rescue,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Rescue {
    None,
    Aside,
    Back,
}

/// Where the AV is in its overtaking.
#[derive(Clone, Debug, PartialEq)]
enum Phase {
    Follow,
    Indicate { since: f64 },
    ChangeOut,
    Passing,
    IndicateBack { since: f64 },
    ChangeBack,
    Abort,
    Done,
}

/// A running simulation: call [`Simulation::next_frame`] until it returns `None`.
pub struct Simulation {
    scenario: Scenario,
    /// At sea: the vessels, in place of the road's vehicles.
    sea: Option<sea::Sea>,
    vehicles: Vec<Vehicle>,
    /// Each pedestrian's (x, y).
    walkers: Vec<(f64, f64)>,
    phase: Phase,
    /// The car being overtaken.
    target: Option<usize>,
    t: f64,
    next_sample: u64,
    rng: Rng,
}

impl Simulation {
    /// A simulation of `scenario`; `seed` overrides the scenario's.
    pub fn new(scenario: Scenario, seed: Option<u64>) -> Simulation {
        let p = &scenario.policy;
        let mut vehicles = vec![Vehicle {
            id: "ego".into(),
            x: scenario.ego.x,
            y: scenario.ego.lane.y(scenario.lanes),
            v: scenario.ego.v,
            v0: p.desired_speed,
            headway: p.time_headway,
            accel: p.acceleration,
            decel: p.deceleration,
            ind_l: false,
            ind_r: false,
            change: None,
            pace_until: None,
            pace_offset: 0.0,
            cut_in: None,
            dir: 1.0,
            siren_from: None,
            rescue: Rescue::None,
        }];
        for v in &scenario.vehicles {
            vehicles.push(Vehicle {
                id: v.id.clone(),
                x: v.x,
                y: if v.emergency {
                    Y_LEFT
                } else {
                    v.lane.y(scenario.lanes)
                },
                v: v.v,
                v0: v.desired_speed.unwrap_or(v.v),
                headway: 1.5,
                accel: 1.0,
                decel: 2.0,
                ind_l: false,
                ind_r: false,
                change: None,
                pace_until: v.pace_ego_until,
                pace_offset: v.pace_offset,
                cut_in: v.lane_change.clone(),
                dir: if v.oncoming { -1.0 } else { 1.0 },
                siren_from: v.emergency.then_some(v.siren_from),
                rescue: Rescue::None,
            });
        }
        let seed = seed.unwrap_or(scenario.seed);
        let walkers = scenario.pedestrians.iter().map(|p| (p.x, p.y)).collect();
        let sea = (!scenario.vessels.is_empty()).then(|| {
            sea::Sea::new(
                sea::OwnShip {
                    v: scenario.ego.v,
                    course: scenario.ego.course,
                    colreg: p.colreg,
                    act_range: p.act_range,
                    alteration: p.alteration,
                    turn_rate: p.turn_rate,
                },
                &scenario.vessels,
            )
        });
        Simulation {
            sea,
            scenario,
            vehicles,
            walkers,
            phase: Phase::Follow,
            target: None,
            t: 0.0,
            next_sample: 0,
            rng: Rng(seed ^ 0x005E_ED0F_75C0),
        }
    }

    /// The scenario it runs.
    pub fn scenario(&self) -> &Scenario {
        &self.scenario
    }

    /// The time stamp of the next frame.
    pub fn time(&self) -> f64 {
        self.next_sample as f64 / self.scenario.rate
    }

    /// The next frame, or `None` at the end of the scenario. Dropped frames are skipped.
    pub fn next_frame(&mut self) -> Option<Frame> {
        loop {
            let ts = self.next_sample as f64 / self.scenario.rate;
            if ts > self.scenario.duration + 1e-9 {
                return None;
            }
            while self.t + DT / 2.0 < ts {
                self.step(DT);
            }
            self.next_sample += 1;
            let dropped =
                self.scenario.noise.drop > 0.0 && self.rng.uniform() < self.scenario.noise.drop;
            let frame = self.frame(ts);
            if !dropped {
                return Some(frame);
            }
        }
    }

    fn frame(&mut self, t: f64) -> Frame {
        if let Some(sea) = &self.sea {
            let mut f = sea.frame(t);
            f.t = (t * 1e6).round() / 1e6;
            return f;
        }
        let sigma = self.scenario.noise.position;
        let mut objects = Vec::with_capacity(self.vehicles.len() + 1);
        for k in 0..self.vehicles.len() {
            let (nx, ny) = if sigma > 0.0 {
                (sigma * self.rng.gauss(), sigma * self.rng.gauss())
            } else {
                (0.0, 0.0)
            };
            let v = &self.vehicles[k];
            let r3 = |x: f64| (x * 1000.0).round() / 1000.0;
            let (px, py) = self.place(v.x + nx, v.y + ny);
            let pos = ("pos".into(), Value::Vec2(r3(px), r3(py)));
            let speed = ("v".into(), Value::Num(r3(v.v)));
            objects.push(match v.siren_from {
                Some(from) => Object {
                    id: v.id.clone(),
                    class: "EmergencyVehicle".into(),
                    attrs: vec![pos, speed, ("siren".into(), Value::Bool(t >= from))],
                },
                None => Object {
                    id: v.id.clone(),
                    class: "Car".into(),
                    attrs: vec![
                        pos,
                        speed,
                        ("indicators_left".into(), Value::Bool(v.ind_l)),
                        ("indicators_right".into(), Value::Bool(v.ind_r)),
                    ],
                },
            });
        }
        let num = |n: &str, y: f64| (n.to_string(), Value::Num(y));
        objects.push(if self.scenario.lanes == 3 {
            Object {
                id: "road".into(),
                class: "TripleLane".into(),
                attrs: vec![
                    num("y0", Y_RIGHT),
                    num("y1", Y_MID),
                    num("y2", Y_LEFT),
                    num("y3", Y_LEFT_3),
                ],
            }
        } else {
            Object {
                id: "road".into(),
                class: "DoubleLane".into(),
                attrs: vec![num("yR", Y_RIGHT), num("yM", Y_MID), num("yL", Y_LEFT)],
            }
        });
        for (w, spec) in self.walkers.iter().zip(&self.scenario.pedestrians) {
            let r3 = |x: f64| (x * 1000.0).round() / 1000.0;
            let walking = t >= spec.start;
            objects.push(Object {
                id: spec.id.clone(),
                class: "Pedestrian".into(),
                attrs: vec![
                    ("pos".into(), Value::Vec2(r3(w.0), r3(w.1))),
                    (
                        "v".into(),
                        Value::Num(if walking { spec.v.abs() } else { 0.0 }),
                    ),
                ],
            });
        }
        if let Some(x_end) = self.scenario.lane_end {
            objects.push(Object {
                id: "lane_end".into(),
                class: "LaneEnd".into(),
                attrs: vec![("x_end".into(), Value::Num(x_end))],
            });
        }
        if let Some(c) = &self.scenario.crossing {
            objects.push(Object {
                id: "crossing".into(),
                class: "Crossing".into(),
                attrs: vec![
                    ("x0".into(), Value::Num(c.x0)),
                    ("x1".into(), Value::Num(c.x1)),
                ],
            });
        }
        Frame {
            t: (t * 1e6).round() / 1e6,
            ego: "ego".into(),
            objects,
        }
    }

    /// A point of the scenario's road in the frames' coordinates: itself, or on the map
    /// (x along the chain of the placement's road, the lanes onto its two rightmost
    /// driving lanes, each scaled to its width).
    fn place(&self, x: f64, y: f64) -> (f64, f64) {
        let (Some(net), Some(m)) = (&self.scenario.network, &self.scenario.map) else {
            return (x, y);
        };
        let road = m
            .road
            .as_deref()
            .and_then(|id| net.road_index(id))
            .unwrap_or(0);
        let s0 = net.chain(road).offset + m.s;
        let Some((ri, s)) = net.chain_road(net.chain(road).id, s0 + x) else {
            return (f64::NAN, f64::NAN);
        };
        let lanes = net.lanes_at(ri, s);
        let mut driving: Vec<(f64, f64)> = lanes
            .iter()
            .filter(|l| l.0 < 0 && l.1 == "driving")
            .map(|l| (l.3.min(l.2), l.3.max(l.2)))
            .collect();
        driving.sort_by(|a, b| a.0.total_cmp(&b.0));
        let (Some(r), Some(l)) = (driving.first(), driving.get(1)) else {
            return (f64::NAN, f64::NAN);
        };
        let t = if y < Y_MID {
            r.1 + (y - Y_MID) * (r.1 - r.0) / (Y_MID - Y_RIGHT)
        } else {
            l.0 + (y - Y_MID) * (l.1 - l.0) / (Y_LEFT - Y_MID)
        };
        let ch = net.chain(ri);
        net.to_map(ri, s, ch.dir * t)
    }

    /// The nearest vehicle ahead of `i` that overlaps it laterally (or is in `lane_y`).
    fn leader(&self, i: usize, lane_y: Option<f64>) -> Option<usize> {
        let me = &self.vehicles[i];
        let mut best: Option<usize> = None;
        for (j, o) in self.vehicles.iter().enumerate() {
            // Only traffic in the same direction, ahead in it, leads.
            if j == i || o.dir != me.dir || (o.x - me.x) * me.dir <= 0.0 {
                continue;
            }
            let overlaps = match lane_y {
                Some(y) => (o.y - y).abs() < 1.9,
                None => (o.y - me.y).abs() < 2.0,
            };
            let nearer = |b: usize| (o.x - self.vehicles[b].x) * me.dir < 0.0;
            if overlaps && best.is_none_or(nearer) {
                best = Some(j);
            }
        }
        best
    }

    fn idm(&self, i: usize, leader: Option<usize>) -> f64 {
        let me = &self.vehicles[i];
        let lead = leader.map(|j| {
            let o = &self.vehicles[j];
            (((o.x - me.x) * me.dir - CAR_LENGTH).max(0.1), o.v)
        });
        self.idm_to(i, lead)
    }

    /// IDM towards whatever is ahead at `(gap, speed)`: a vehicle, or a crossing to stop at.
    fn idm_to(&self, i: usize, lead: Option<(f64, f64)>) -> f64 {
        let me = &self.vehicles[i];
        let free = 1.0 - (me.v / me.v0).powi(4);
        let interaction = match lead {
            Some((gap, v)) => {
                let s_star = 2.0
                    + (me.v * me.headway
                        + me.v * (me.v - v) / (2.0 * (me.accel * me.decel).sqrt()))
                    .max(0.0);
                (s_star / gap.max(0.1)).powi(2)
            }
            None => 0.0,
        };
        (me.accel * (free - interaction)).max(-9.0)
    }

    /// The gap to a crossing ego must stop at: one ahead of it, with a pedestrian on the
    /// road or within the kerb distance of it there.
    fn crossing_ahead(&self, p: &Policy) -> Option<f64> {
        let c = self.scenario.crossing.as_ref()?;
        let front = self.vehicles[0].x + CAR_LENGTH / 2.0;
        let occupied = self.walkers.iter().any(|&(x, y)| {
            x >= c.x0 - 1.0 && x <= c.x1 + 1.0 && y > Y_RIGHT - p.kerb && y < Y_LEFT + p.kerb
        });
        (p.yield_to_pedestrians && occupied && front < c.x0).then_some(c.x0 - front)
    }

    fn lane_free(&self, y: f64, behind: f64, ahead: f64) -> bool {
        let ego = &self.vehicles[0];
        self.vehicles
            .iter()
            .skip(1)
            .all(|o| (o.y - y).abs() >= 1.9 || o.x < ego.x - behind || o.x > ego.x + ahead)
    }

    fn step(&mut self, dt: f64) {
        if let Some(sea) = &mut self.sea {
            sea.step(dt);
            self.t += dt;
            return;
        }
        let t = self.t;
        let p = self.scenario.policy.clone();
        // Accelerations first, from the state at t.
        let mut acc = vec![0.0; self.vehicles.len()];
        for (i, a) in acc.iter_mut().enumerate() {
            *a = if i == 0 {
                self.ego_accel(&p)
            } else {
                let leader = self.leader(i, None);
                self.idm(i, leader)
            };
        }
        for (i, v) in self.vehicles.iter_mut().enumerate() {
            if i > 0 && v.pace_until.is_some_and(|u| t < u) {
                continue; // placed beside ego below
            }
            v.v = (v.v + acc[i] * dt).max(0.0);
            v.x += v.dir * v.v * dt;
        }
        let (ex, ev) = (self.vehicles[0].x, self.vehicles[0].v);
        for v in self.vehicles.iter_mut().skip(1) {
            if v.pace_until.is_some_and(|u| t < u) {
                v.x = ex + v.pace_offset;
                v.v = ev;
            }
        }
        self.t += dt;
        let t = self.t;
        for (w, spec) in self.walkers.iter_mut().zip(&self.scenario.pedestrians) {
            if t >= spec.start {
                w.1 += spec.v * dt;
            }
        }
        let lanes = self.scenario.lanes;
        for v in self.vehicles.iter_mut().skip(1) {
            let Some(c) = v.cut_in.clone() else { continue };
            let y1 = c.to.y(lanes);
            let left = y1 > v.y || v.change.as_ref().is_some_and(|ch| ch.y1 > ch.y0);
            let indicating = t + 1e-9 >= c.at - c.indicate && t < c.at + c.duration;
            v.ind_l = indicating && left;
            v.ind_r = indicating && !left;
            if t + 1e-9 >= c.at && v.change.is_none() {
                v.change = Some(LaneChange {
                    y0: v.y,
                    y1,
                    t0: c.at,
                    duration: c.duration,
                });
            }
            if t >= c.at + c.duration {
                v.cut_in = None;
                v.ind_l = false;
                v.ind_r = false;
            }
        }
        self.make_way(&p);
        for v in self.vehicles.iter_mut() {
            if let Some(c) = &v.change {
                v.y = c.y(t);
            }
        }
        self.policy(&p);
    }

    /// Every car with an emergency vehicle behind it, its siren on and within hearing,
    /// moves aside by [`ASIDE`] (to the right; to the left in the left lane of three) and
    /// returns to its lane's centre once every such vehicle has passed it by 20 m. The
    /// AV's policy may instead stay put or move into the rescue lane.
    fn make_way(&mut self, p: &Policy) {
        let t = self.t;
        let sirens: Vec<(f64, f64)> = (self.vehicles.iter())
            .filter(|v| v.siren_from.is_some_and(|from| t >= from))
            .map(|v| (v.x, v.dir))
            .collect();
        if sirens.is_empty() {
            return;
        }
        let lanes = self.scenario.lanes;
        for (i, v) in self.vehicles.iter_mut().enumerate() {
            if v.siren_from.is_some() || v.change.is_some() {
                continue;
            }
            let hearing = if i == 0 { p.rescue_distance } else { 150.0 };
            let behind = sirens
                .iter()
                .any(|&(x, d)| d == v.dir && (v.x - x) * d > 0.0 && (v.x - x) * d <= hearing);
            let passed = sirens
                .iter()
                .all(|&(x, d)| d != v.dir || (x - v.x) * d >= 20.0);
            let left_of_rescue_lane = lanes == 3 && v.y > Y_LEFT;
            let centre = if left_of_rescue_lane {
                LEFT_LANE_3
            } else if v.y > Y_MID {
                LEFT_LANE
            } else {
                RIGHT_LANE
            };
            let to = match (v.rescue, i == 0, p.rescue_lane) {
                (Rescue::None, true, RescueLane::Stay) => None,
                (Rescue::None, true, RescueLane::Into) if behind => Some(Y_LEFT),
                (Rescue::None, _, _) if behind => Some(if left_of_rescue_lane {
                    centre + ASIDE
                } else {
                    centre - ASIDE
                }),
                (Rescue::Aside, _, _) if passed => Some(centre),
                _ => None,
            };
            if let Some(y1) = to {
                v.change = Some(LaneChange {
                    y0: v.y,
                    y1,
                    t0: t,
                    duration: 2.0,
                });
                v.rescue = if v.rescue == Rescue::None {
                    Rescue::Aside
                } else {
                    Rescue::Back
                };
            }
        }
        for v in self.vehicles.iter_mut() {
            if v.rescue != Rescue::None && v.change.as_ref().is_some_and(|c| c.done(t)) {
                if let Some(c) = v.change.take() {
                    v.y = c.y1;
                }
            }
        }
    }

    fn ego_accel(&self, p: &Policy) -> f64 {
        match self.phase {
            // Committed to the target lane: only its traffic matters.
            Phase::ChangeOut | Phase::Passing | Phase::IndicateBack { .. } => {
                let y = self.vehicles[0]
                    .change
                    .as_ref()
                    .map_or(self.vehicles[0].y, |c| c.y1);
                let leader = self.leader(0, Some(y));
                self.idm(0, leader)
            }
            Phase::Abort => {
                let target_v = self.target.map_or(0.0, |j| self.vehicles[j].v) - p.abort_slowdown;
                if self.vehicles[0].v > target_v.max(0.0) {
                    -3.0
                } else {
                    0.0
                }
            }
            _ => {
                let leader = self.leader(0, None);
                let follow = self.idm(0, leader);
                match self.crossing_ahead(p) {
                    Some(gap) => follow.min(self.idm_to(0, Some((gap, 0.0)))),
                    None => follow,
                }
            }
        }
    }

    fn start_change(&mut self, to: f64, duration: f64) {
        let t = self.t;
        let ego = &mut self.vehicles[0];
        ego.change = Some(LaneChange {
            y0: ego.y,
            y1: to,
            t0: t,
            duration,
        });
    }

    fn policy(&mut self, p: &Policy) {
        let t = self.t;
        let out_y = match p.pass_side {
            Side::Left => LEFT_LANE,
            Side::Right => SHOULDER,
        };
        match self.phase.clone() {
            Phase::Follow => {
                let Some(j) = self.leader(0, None) else {
                    return;
                };
                let gap = self.vehicles[j].x - self.vehicles[0].x;
                let slower = self.vehicles[j].v0 < p.desired_speed;
                let free = match p.pass_side {
                    Side::Left => self.lane_free(LEFT_LANE, p.free_behind, p.free_ahead),
                    Side::Right => true,
                };
                if slower && gap <= p.overtake_gap && free {
                    self.target = Some(j);
                    let ego = &mut self.vehicles[0];
                    match p.pass_side {
                        Side::Left => ego.ind_l = true,
                        Side::Right => ego.ind_r = true,
                    }
                    self.phase = Phase::Indicate { since: t };
                }
            }
            Phase::Indicate { since } => {
                if t - since >= p.indicate_before {
                    self.start_change(out_y, p.lane_change_time);
                    self.phase = Phase::ChangeOut;
                }
            }
            Phase::ChangeOut => {
                let c = self.vehicles[0].change.clone();
                if let (Some(a), Some(c)) = (p.abort_at, &c) {
                    if c.progress(t) >= a {
                        let ego = &mut self.vehicles[0];
                        ego.ind_l = false;
                        ego.ind_r = false;
                        let y = ego.y;
                        ego.change = Some(LaneChange {
                            y0: y,
                            y1: RIGHT_LANE,
                            t0: t,
                            duration: p.lane_change_time * 0.8,
                        });
                        ego.headway = 2.0;
                        self.phase = Phase::Abort;
                        return;
                    }
                }
                if c.is_some_and(|c| c.done(t)) {
                    let ego = &mut self.vehicles[0];
                    ego.change = None;
                    // The lane change is over: the indicator goes off.
                    ego.ind_l = false;
                    ego.ind_r = false;
                    self.phase = Phase::Passing;
                }
            }
            Phase::Passing => {
                if p.pass_side == Side::Right {
                    return;
                }
                let Some(j) = self.target else { return };
                if self.vehicles[0].x - self.vehicles[j].x >= p.return_gap
                    && self.lane_free(RIGHT_LANE, 8.0, p.free_ahead)
                {
                    self.vehicles[0].ind_r = true;
                    self.phase = Phase::IndicateBack { since: t };
                }
            }
            Phase::IndicateBack { since } => {
                if t - since >= p.indicate_before {
                    self.start_change(RIGHT_LANE, p.lane_change_time);
                    self.phase = Phase::ChangeBack;
                }
            }
            Phase::ChangeBack => {
                if self.vehicles[0].change.as_ref().is_some_and(|c| c.done(t)) {
                    let ego = &mut self.vehicles[0];
                    ego.change = None;
                    ego.ind_r = false;
                    self.phase = Phase::Done;
                }
            }
            Phase::Abort => {
                let done = self.vehicles[0].change.as_ref().is_some_and(|c| c.done(t));
                if done {
                    self.vehicles[0].change = None;
                }
                // Fallen back far enough: follow again, at a longer headway.
                let behind = self
                    .target
                    .map_or(f64::INFINITY, |j| self.vehicles[j].x - self.vehicles[0].x);
                if self.vehicles[0].change.is_none() && behind >= 30.0 {
                    self.phase = Phase::Done;
                }
            }
            Phase::Done => {}
        }
    }
}

/// Run a whole scenario.
pub fn run(scenario: &Scenario, seed: Option<u64>) -> Vec<Frame> {
    let mut sim = Simulation::new(scenario.clone(), seed);
    let mut out = Vec::new();
    while let Some(f) = sim.next_frame() {
        out.push(f);
    }
    out
}

//! Vessels at sea: the own ship (ego) and others on courses over open water, in a flat
//! local frame (x east, y north, metres; courses clockwise from north). Frames are in
//! the own ship's frame, as the `[own_ship]` stage of a mapping makes them from AIS
//! latitudes and longitudes: x ahead, y to port, courses relative to ego's, clockwise.
//!
//! The own ship's policy ([`Colreg`]) looks at every other vessel within `act_range`,
//! classifies the encounter as COLREG does (head-on, crossing from starboard, being
//! overtaken), and alters course by `alteration` at `turn_rate`, holding the new course
//! until the other vessel is abaft its beam and opening, then returning to its course.

use serde::Deserialize;
use std::f64::consts::{PI, TAU};
use tscx_model::frame::{Frame, Object, Value};

/// A vessel of a scenario other than the own ship.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VesselSpec {
    /// Its id in frames.
    pub id: String,
    /// Where it starts: metres east of the own ship's start.
    pub x: f64,
    /// Metres north of it.
    pub y: f64,
    /// Speed, m/s.
    pub v: f64,
    /// Course, degrees clockwise from north.
    pub course: f64,
    /// Course changes it makes at set times.
    #[serde(default)]
    pub turns: Vec<TurnSpec>,
}

/// A course change at a set time.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TurnSpec {
    /// When it begins, s.
    pub at: f64,
    /// The new course, degrees clockwise from north.
    pub to: f64,
}

/// What the own ship does in an encounter.
#[derive(Clone, Copy, Debug, Default, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
pub enum Colreg {
    /// As the rules say: alter to starboard when head-on or giving way to a vessel on
    /// its starboard side; stand on when being overtaken.
    #[default]
    Comply,
    /// Alter to port in every encounter (unexpectable).
    Port,
    /// Never alter course (unexpectable where it must give way).
    StandOn,
}

/// The kind of an encounter, as COLREG classifies it from the own ship.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Encounter {
    HeadOn,
    CrossingFromStarboard,
    Overtaken,
    Other,
}

#[derive(Clone, Debug)]
struct Vessel {
    id: String,
    x: f64,
    y: f64,
    v: f64,
    /// Course, radians clockwise from north, and the course it steers for.
    course: f64,
    target: f64,
    /// Rate of turn now, rad/s, positive to starboard.
    turn: f64,
    turns: Vec<TurnSpec>,
}

impl Vessel {
    fn step(&mut self, dt: f64, rate: f64) {
        let d = wrap_pi(self.target - self.course);
        let step = d.clamp(-rate * dt, rate * dt);
        self.turn = if d.abs() > 1e-9 { step / dt } else { 0.0 };
        self.course = (self.course + step).rem_euclid(TAU);
        self.x += self.v * self.course.sin() * dt;
        self.y += self.v * self.course.cos() * dt;
    }
}

/// An angle in (−π, π].
fn wrap_pi(a: f64) -> f64 {
    let a = a.rem_euclid(TAU);
    if a > PI {
        a - TAU
    } else {
        a
    }
}

/// The own ship's settings: its policy and how it alters course.
#[derive(Clone, Debug)]
pub struct OwnShip {
    /// Where it starts and how fast and on which course (degrees).
    pub v: f64,
    /// See `v`.
    pub course: f64,
    /// Its policy.
    pub colreg: Colreg,
    /// The range within which it acts, m.
    pub act_range: f64,
    /// How far it alters course, degrees.
    pub alteration: f64,
    /// How fast it turns, degrees per second.
    pub turn_rate: f64,
}

/// A running simulation at sea.
#[derive(Clone, Debug)]
pub struct Sea {
    own: OwnShip,
    vessels: Vec<Vessel>,
    /// The course the own ship returns to, and the vessel it is keeping clear of.
    base_course: f64,
    avoiding: Option<usize>,
    done: Vec<usize>,
    t: f64,
}

impl Sea {
    /// A sea with the own ship at the origin and `others` around it.
    pub fn new(own: OwnShip, others: &[VesselSpec]) -> Sea {
        let course = own.course.to_radians();
        let mut vessels = vec![Vessel {
            id: "ego".into(),
            x: 0.0,
            y: 0.0,
            v: own.v,
            course,
            target: course,
            turn: 0.0,
            turns: Vec::new(),
        }];
        for o in others {
            let c = o.course.to_radians();
            vessels.push(Vessel {
                id: o.id.clone(),
                x: o.x,
                y: o.y,
                v: o.v,
                course: c,
                target: c,
                turn: 0.0,
                turns: o.turns.clone(),
            });
        }
        Sea {
            own,
            vessels,
            base_course: course,
            avoiding: None,
            done: Vec::new(),
            t: 0.0,
        }
    }

    /// Another vessel's place in the own ship's frame: (ahead, to port, relative course).
    fn relative(&self, j: usize) -> (f64, f64, f64) {
        let (e, o) = (&self.vessels[0], &self.vessels[j]);
        let (dx, dy) = (o.x - e.x, o.y - e.y);
        let (s, c) = e.course.sin_cos();
        // Ahead along the course (s, c); to port is (−c, s).
        let ahead = dx * s + dy * c;
        let port = -dx * c + dy * s;
        (ahead, port, (o.course - e.course).rem_euclid(TAU))
    }

    fn encounter(&self, j: usize) -> Encounter {
        let (x, y, c) = self.relative(j);
        let deg = |d: f64| d.to_radians();
        let bearing = (-y).atan2(x); // clockwise from the bow
        if x > 0.0 && bearing.abs() <= deg(10.0) && (c - PI).abs() <= deg(15.0) {
            Encounter::HeadOn
        } else if bearing > deg(6.0) && bearing < deg(112.5) && c > PI && c < deg(340.0) {
            Encounter::CrossingFromStarboard
        } else if bearing.abs() > deg(112.5)
            && wrap_pi(c).abs() < deg(30.0)
            && self.vessels[j].v > self.vessels[0].v
        {
            Encounter::Overtaken
        } else {
            Encounter::Other
        }
    }

    /// Advance by `dt` seconds.
    pub fn step(&mut self, dt: f64) {
        let t = self.t;
        for v in self.vessels.iter_mut().skip(1) {
            if let Some(turn) = v.turns.iter().rev().find(|k| t + 1e-9 >= k.at) {
                v.target = turn.to.to_radians();
            }
        }
        self.policy();
        let rate = self.own.turn_rate.to_radians();
        for v in &mut self.vessels {
            v.step(dt, rate);
        }
        self.t += dt;
    }

    fn policy(&mut self) {
        let alteration = self.own.alteration.to_radians();
        match self.avoiding {
            None => {
                for j in 1..self.vessels.len() {
                    let (x, y, _) = self.relative(j);
                    if self.done.contains(&j) || x.hypot(y) > self.own.act_range {
                        continue;
                    }
                    let encounter = self.encounter(j);
                    let give_way = matches!(
                        encounter,
                        Encounter::HeadOn | Encounter::CrossingFromStarboard
                    );
                    let overtaken = encounter == Encounter::Overtaken;
                    let change = match self.own.colreg {
                        Colreg::Comply if give_way => alteration,
                        Colreg::Port if give_way || overtaken => -alteration,
                        _ => continue,
                    };
                    self.vessels[0].target = (self.base_course + change).rem_euclid(TAU);
                    self.avoiding = Some(j);
                    break;
                }
            }
            Some(j) => {
                // Clear once the other vessel is abaft the beam and the range opens.
                let (x, y, _) = self.relative(j);
                let (e, o) = (&self.vessels[0], &self.vessels[j]);
                let opening = (o.x - e.x) * (o.v * o.course.sin() - e.v * e.course.sin())
                    + (o.y - e.y) * (o.v * o.course.cos() - e.v * e.course.cos())
                    > 0.0;
                if x < 0.0 && opening && x.hypot(y) > 200.0 {
                    self.vessels[0].target = self.base_course;
                    self.avoiding = None;
                    self.done.push(j);
                }
            }
        }
    }

    /// The frame at time `t`: every vessel in the own ship's frame.
    pub fn frame(&self, t: f64) -> Frame {
        let r3 = |x: f64| (x * 1000.0).round() / 1000.0;
        let r6 = |x: f64| (x * 1e6).round() / 1e6;
        let objects = (0..self.vessels.len())
            .map(|j| {
                let (x, y, c) = if j == 0 {
                    (0.0, 0.0, 0.0)
                } else {
                    self.relative(j)
                };
                let v = &self.vessels[j];
                Object {
                    id: v.id.clone(),
                    class: "Vessel".into(),
                    attrs: vec![
                        ("pos".into(), Value::Vec2(r3(x), r3(y))),
                        ("v".into(), Value::Num(r3(v.v))),
                        // Rounding must not carry a course of 2π − ε onto 2π.
                        ("course".into(), Value::Num(r6(c).rem_euclid(TAU))),
                        ("turn".into(), Value::Num(r6(v.turn))),
                    ],
                }
            })
            .collect();
        Frame {
            t,
            ego: "ego".into(),
            objects,
        }
    }
}

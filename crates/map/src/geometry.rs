//! The plan view's geometries: a reference line piece by piece, each evaluated at a
//! distance `ds` from its start as a position and a heading.

/// One `<geometry>` record of a road's plan view.
#[derive(Clone, Debug, PartialEq)]
pub struct Geometry {
    /// s of the piece's start along the road's reference line.
    pub s: f64,
    /// Start of the piece in the map frame, metres.
    pub x: f64,
    /// Start of the piece in the map frame, metres.
    pub y: f64,
    /// Heading at the start, radians, counter-clockwise from x.
    pub hdg: f64,
    /// Arc length of the piece, metres.
    pub length: f64,
    /// The curve's shape.
    pub kind: Kind,
}

/// The shapes a reference line is made of.
#[derive(Clone, Debug, PartialEq)]
pub enum Kind {
    /// A straight line.
    Line,
    /// An arc of constant curvature.
    Arc {
        /// 1 / radius, positive to the left.
        curvature: f64,
    },
    /// A clothoid: curvature linear in s from `start` to `end`.
    Spiral {
        /// Curvature at the start.
        start: f64,
        /// Curvature at the end.
        end: f64,
    },
    /// `v = a + b·u + c·u² + d·u³` in the piece's local frame (u along `hdg`).
    Poly3 {
        /// Coefficient of u⁰.
        a: f64,
        /// Coefficient of u¹.
        b: f64,
        /// Coefficient of u².
        c: f64,
        /// Coefficient of u³.
        d: f64,
        /// Arc length at `samples` equally spaced u, for s → u.
        table: Vec<(f64, f64)>,
    },
    /// `u(p)`, `v(p)` cubics; p runs over [0, length] (`arcLength`) or [0, 1]
    /// (`normalized`). s is the arc length, so p at s is read from a table.
    ParamPoly3 {
        /// Coefficients of u(p), from p⁰ to p³.
        u: [f64; 4],
        /// Coefficients of v(p), from p⁰ to p³.
        v: [f64; 4],
        /// Arc length against p.
        table: Vec<(f64, f64)>,
    },
}

/// A point of a reference line: position and heading (radians, counter-clockwise from x).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pose {
    /// Map x, metres.
    pub x: f64,
    /// Map y, metres.
    pub y: f64,
    /// Heading, radians, counter-clockwise from x.
    pub hdg: f64,
}

fn cubic(c: &[f64; 4], p: f64) -> f64 {
    c[0] + p * (c[1] + p * (c[2] + p * c[3]))
}

fn dcubic(c: &[f64; 4], p: f64) -> f64 {
    c[1] + p * (2.0 * c[2] + 3.0 * p * c[3])
}

/// ∫₀ˡ (cos θ(s), sin θ(s)) ds with θ(s) = θ₀ + κ₀ s + ½ k s², by Gauss–Legendre
/// quadrature on pieces short enough that the error is far below a micrometre.
fn clothoid(theta0: f64, k0: f64, k: f64, l: f64) -> (f64, f64) {
    const X: [f64; 5] = [
        0.0,
        -0.538_469_310_105_683,
        0.538_469_310_105_683,
        -0.906_179_845_938_664,
        0.906_179_845_938_664,
    ];
    const W: [f64; 5] = [
        0.568_888_888_888_889,
        0.478_628_670_499_366,
        0.478_628_670_499_366,
        0.236_926_885_056_189,
        0.236_926_885_056_189,
    ];
    if l == 0.0 {
        return (0.0, 0.0);
    }
    // The angle turned over a piece stays below about 0.1 rad.
    let turn = k0.abs() * l + 0.5 * k.abs() * l * l;
    let n = ((turn / 0.1).ceil() as usize)
        .clamp(1, 10_000)
        .max((l / 5.0).ceil() as usize);
    let h = l / n as f64;
    let (mut x, mut y) = (0.0, 0.0);
    for i in 0..n {
        let mid = (i as f64 + 0.5) * h;
        for (xi, wi) in X.iter().zip(W) {
            let s = mid + 0.5 * h * xi;
            let th = theta0 + k0 * s + 0.5 * k * s * s;
            x += wi * th.cos();
            y += wi * th.sin();
        }
    }
    (0.5 * h * x, 0.5 * h * y)
}

/// (arc length, parameter) every `dp` from 0 until the arc length reaches `length` or
/// the parameter `p_max`, by Simpson's rule on the speed `|dr/dp|`.
fn arc_table(speed: impl Fn(f64) -> f64, length: f64, p_max: f64) -> Vec<(f64, f64)> {
    let n = ((length / 0.1).ceil() as usize).clamp(16, 400_000);
    let dp = p_max / n as f64;
    let mut table = Vec::with_capacity(n + 2);
    let (mut p, mut s) = (0.0, 0.0);
    table.push((0.0, 0.0));
    while s < length && table.len() < 4 * n + 2 {
        s += dp / 6.0 * (speed(p) + 4.0 * speed(p + 0.5 * dp) + speed(p + dp));
        p += dp;
        table.push((s, p));
    }
    table
}

impl Kind {
    /// A `poly3`, with its table of arc length against u (u ≤ s, so u runs to `length`).
    pub fn poly3(a: f64, b: f64, c: f64, d: f64, length: f64) -> Kind {
        let dv = move |u: f64| b + u * (2.0 * c + 3.0 * d * u);
        let table = arc_table(|u| (1.0 + dv(u) * dv(u)).sqrt(), length, length);
        Kind::Poly3 { a, b, c, d, table }
    }

    /// A `paramPoly3`, with its table of arc length against p.
    pub fn param_poly3(u: [f64; 4], v: [f64; 4], normalized: bool, length: f64) -> Kind {
        let p_max = if normalized { 1.0 } else { length };
        // Past p_max only if the declared length is longer than the curve.
        let table = arc_table(|p| dcubic(&u, p).hypot(dcubic(&v, p)), length, p_max);
        Kind::ParamPoly3 { u, v, table }
    }
}

impl Geometry {
    /// The poses at `ds` = length·k/n for k = 0, …, n, in order, in time linear in the
    /// piece's length: a spiral goes on from the last pose over one step instead of
    /// integrating from its start for every pose, as [`Geometry::pose`] does.
    pub fn poses(&self, n: usize) -> Vec<Pose> {
        let n = n.max(1);
        let at = |k: usize| self.length * k as f64 / n as f64;
        let Kind::Spiral { start, end } = self.kind else {
            return (0..=n).map(|k| self.pose(at(k))).collect();
        };
        let k = if self.length > 0.0 {
            (end - start) / self.length
        } else {
            0.0
        };
        let mut out = Vec::with_capacity(n + 1);
        let mut last = self.pose(0.0);
        out.push(last);
        for i in 1..=n {
            let (from, ds) = (at(i - 1), at(i));
            let (u, v) = clothoid(last.hdg, start + k * from, k, ds - from);
            last = Pose {
                x: last.x + u,
                y: last.y + v,
                // The heading in closed form, so that it does not drift.
                hdg: self.hdg + start * ds + 0.5 * k * ds * ds,
            };
            out.push(last);
        }
        out
    }

    /// The pose at `ds` ∈ [0, length] from the piece's start.
    pub fn pose(&self, ds: f64) -> Pose {
        let (c, s) = (self.hdg.cos(), self.hdg.sin());
        let local = |u: f64, v: f64, dh: f64| Pose {
            x: self.x + u * c - v * s,
            y: self.y + u * s + v * c,
            hdg: self.hdg + dh,
        };
        match &self.kind {
            Kind::Line => local(ds, 0.0, 0.0),
            Kind::Arc { curvature: k } => {
                if k.abs() < 1e-12 {
                    return local(ds, 0.0, 0.0);
                }
                let a = k * ds;
                local(a.sin() / k, (1.0 - a.cos()) / k, a)
            }
            Kind::Spiral { start, end } => {
                let k = if self.length > 0.0 {
                    (end - start) / self.length
                } else {
                    0.0
                };
                let (u, v) = clothoid(0.0, *start, k, ds);
                local(u, v, start * ds + 0.5 * k * ds * ds)
            }
            Kind::Poly3 { a, b, c, d, table } => {
                let u = interpolate(table, ds);
                let co = [*a, *b, *c, *d];
                local(u, cubic(&co, u), dcubic(&co, u).atan())
            }
            Kind::ParamPoly3 { u, v, table } => {
                let p = interpolate(table, ds);
                let dv = dcubic(v, p);
                let du = dcubic(u, p);
                local(cubic(u, p), cubic(v, p), dv.atan2(du))
            }
        }
    }
}

/// u at arc length `s` from a table of (arc length, u), linearly between entries.
fn interpolate(table: &[(f64, f64)], s: f64) -> f64 {
    let i = table.partition_point(|e| e.0 < s);
    match (i.checked_sub(1).and_then(|j| table.get(j)), table.get(i)) {
        (Some(a), Some(b)) if b.0 > a.0 => a.1 + (b.1 - a.1) * (s - a.0) / (b.0 - a.0),
        (_, Some(b)) => b.1,
        (Some(a), None) => a.1 + (s - a.0),
        (None, None) => s,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_full_circle_comes_back_and_a_straight_spiral_is_a_line() {
        let r = 50.0;
        let g = Geometry {
            s: 0.0,
            x: 1.0,
            y: 2.0,
            hdg: 0.3,
            length: 2.0 * std::f64::consts::PI * r,
            kind: Kind::Arc { curvature: 1.0 / r },
        };
        let p = g.pose(g.length);
        assert!(
            (p.x - 1.0).abs() < 1e-9 && (p.y - 2.0).abs() < 1e-9,
            "{p:?}"
        );
        let q = g.pose(g.length / 2.0);
        // Half way round a left-turning circle: 2r to the left of the start.
        assert!((q.x - (1.0 - 2.0 * r * 0.3f64.sin())).abs() < 1e-9, "{q:?}");
        let sp = Geometry {
            kind: Kind::Spiral {
                start: 0.0,
                end: 0.0,
            },
            ..g.clone()
        };
        let p = sp.pose(100.0);
        assert!((p.x - (1.0 + 100.0 * 0.3f64.cos())).abs() < 1e-9);
        // A spiral from κ to κ is an arc.
        let sp = Geometry {
            kind: Kind::Spiral {
                start: 1.0 / r,
                end: 1.0 / r,
            },
            ..g.clone()
        };
        let (a, b) = (sp.pose(77.0), g.pose(77.0));
        assert!((a.x - b.x).abs() < 1e-9 && (a.y - b.y).abs() < 1e-9);
    }

    #[test]
    fn a_spiral_sampled_step_by_step_is_where_its_integral_says() {
        let g = Geometry {
            s: 0.0,
            x: 3.0,
            y: -4.0,
            hdg: 1.1,
            length: 2000.0,
            kind: Kind::Spiral {
                start: 0.01,
                end: -0.02,
            },
        };
        let poses = g.poses(2000);
        assert_eq!(poses.len(), 2001);
        for (i, p) in poses.iter().enumerate().step_by(97) {
            let q = g.pose(i as f64);
            assert!(
                (p.x - q.x).abs() < 1e-7
                    && (p.y - q.y).abs() < 1e-7
                    && (p.hdg - q.hdg).abs() < 1e-12,
                "{i}: {p:?} {q:?}"
            );
        }
    }
}

//! Units of quantities. Attributes hold SI values (m, s, m/s, rad); a literal such as
//! `50 km/h` is converted to SI when the spec is checked, and its dimension is checked
//! against what it is compared with.

/// Exponents of length and time; angles are dimensionless (radians).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Dim {
    /// Power of metres.
    pub length: i8,
    /// Power of seconds.
    pub time: i8,
}

impl Dim {
    /// A plain number (or an angle, in radians).
    pub const NONE: Dim = Dim { length: 0, time: 0 };
    /// Metres.
    pub const LENGTH: Dim = Dim { length: 1, time: 0 };
    /// Seconds.
    pub const TIME: Dim = Dim { length: 0, time: 1 };

    /// The dimension of a product.
    pub fn times(self, o: Dim) -> Dim {
        Dim {
            length: self.length + o.length,
            time: self.time + o.time,
        }
    }

    /// The dimension of a quotient.
    pub fn per(self, o: Dim) -> Dim {
        Dim {
            length: self.length - o.length,
            time: self.time - o.time,
        }
    }

    /// The dimension in words: `a length`, `a speed`, …
    pub fn describe(self) -> String {
        match (self.length, self.time) {
            (0, 0) => "a plain number or an angle".into(),
            (1, 0) => "a length".into(),
            (0, 1) => "a time".into(),
            (1, -1) => "a speed".into(),
            (0, -1) => "a rate (per second, as rad/s)".into(),
            (1, -2) => "an acceleration".into(),
            (l, t) => format!("m^{l}·s^{t}"),
        }
    }
}

/// The known simple units: name, factor to SI, dimension.
const UNITS: &[(&str, f64, Dim)] = &[
    ("m", 1.0, Dim::LENGTH),
    ("km", 1000.0, Dim::LENGTH),
    ("cm", 0.01, Dim::LENGTH),
    ("mm", 0.001, Dim::LENGTH),
    ("s", 1.0, Dim::TIME),
    ("ms", 0.001, Dim::TIME),
    ("min", 60.0, Dim::TIME),
    ("h", 3600.0, Dim::TIME),
    ("rad", 1.0, Dim::NONE),
    ("deg", std::f64::consts::PI / 180.0, Dim::NONE),
    // At sea: the nautical mile and the knot (a nautical mile an hour).
    ("nmi", 1852.0, Dim::LENGTH),
    (
        "kn",
        1852.0 / 3600.0,
        Dim {
            length: 1,
            time: -1,
        },
    ),
];

/// The names of the units a spec or mapping may use.
pub fn unit_names() -> impl Iterator<Item = &'static str> + Clone {
    UNITS.iter().map(|u| u.0)
}

fn simple(name: &str) -> Option<(f64, Dim)> {
    UNITS.iter().find(|u| u.0 == name).map(|u| (u.1, u.2))
}

/// The part of a unit that names no known unit, e.g. `kmh` of `kmh/s`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct UnknownUnit(pub String);

impl UnknownUnit {
    /// The nearest known unit, or the list of them.
    pub fn help(&self) -> String {
        tscx_reporting::suggestion("unit", &self.0, unit_names())
    }
}

impl std::fmt::Display for UnknownUnit {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "unknown unit `{}` ({})", self.0, self.help())
    }
}

impl std::error::Error for UnknownUnit {}

/// Factor to SI and dimension of `num[/den]`, or the part that is unknown.
pub fn parse(num: &str, den: Option<&str>) -> Result<(f64, Dim), UnknownUnit> {
    let (f, d) = simple(num).ok_or_else(|| UnknownUnit(num.to_string()))?;
    match den {
        None => Ok((f, d)),
        Some(den) => {
            let (g, e) = simple(den).ok_or_else(|| UnknownUnit(den.to_string()))?;
            Ok((f / g, d.per(e)))
        }
    }
}

/// A unit as written, `km/h`: factor to SI and dimension, or the part that is unknown.
pub fn parse_written(unit: &str) -> Result<(f64, Dim), UnknownUnit> {
    let mut it = unit.splitn(2, '/');
    parse(it.next().unwrap_or(""), it.next())
}

/// The factor that turns data given in `unit` into the SI value of an attribute of type
/// `ty` declared in `declared` (the unit written in the spec, if any). Refused, with why,
/// when the unit is unknown, when the attribute is a boolean, or when the unit does not
/// measure what the attribute does (`m` for a speed, `deg` for a position).
pub fn data_factor(unit: &str, ty: crate::Type, declared: Option<&str>) -> Result<f64, String> {
    let (factor, dim) = parse_written(unit).map_err(|e| e.to_string())?;
    if ty == crate::Type::Bool {
        return Err(format!("a boolean takes no unit, not `{unit}`"));
    }
    let want = match declared {
        Some(d) => parse_written(d).map(|x| x.1).unwrap_or(Dim::NONE),
        None => Dim::NONE,
    };
    if dim != want {
        let declared = declared.map_or("without a unit".to_string(), |d| format!("in {d}"));
        return Err(format!(
            "`{unit}` measures {}, but the attribute is declared {declared} ({})",
            dim.describe(),
            want.describe()
        ));
    }
    Ok(factor)
}

/// Whether a declared attribute unit is the SI unit the data must be in.
pub fn is_si(num: &str, den: Option<&str>) -> bool {
    matches!(
        (num, den),
        ("m", None) | ("s", None) | ("rad", None) | ("m", Some("s")) | ("rad", Some("s"))
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn converts_to_si() {
        let (f, d) = parse("km", Some("h")).unwrap();
        assert!((f - 1.0 / 3.6).abs() < 1e-12);
        assert_eq!(
            d,
            Dim {
                length: 1,
                time: -1
            }
        );
        assert_eq!(
            parse("furlong", None),
            Err(UnknownUnit("furlong".to_string()))
        );
        assert_eq!(parse_written("km/h"), parse("km", Some("h")));
        // At sea: a knot is a nautical mile (1852 m) an hour; AIS rates of turn are in
        // degrees a minute, a rate like rad/s.
        let (f, d) = parse("kn", None).unwrap();
        assert!((f - 0.514_444).abs() < 1e-6 && d == Dim::LENGTH.per(Dim::TIME));
        let (f, d) = parse_written("deg/min").unwrap();
        assert!((f - std::f64::consts::PI / 10_800.0).abs() < 1e-15);
        assert_eq!(d, Dim::NONE.per(Dim::TIME));
        assert!(is_si("rad", Some("s")));
        assert!(is_si("m", Some("s")) && !is_si("km", Some("h")));
    }
}

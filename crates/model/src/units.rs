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

    /// The nearest unit to `written` (the whole unit this is part of, `kmh` or `km/hr`)
    /// among those that measure `dim`, the attribute's dimension, or the list of them:
    /// `kmh` for a speed is `km/h`, not `km`.
    pub fn help_for(&self, written: &str, dim: Dim) -> String {
        let (usual, all) = units_of(dim);
        // The usual units of the dimension, or where it has none, every one.
        let pool = if usual.is_empty() { &all } else { &usual };
        match tscx_reporting::did_you_mean(written, pool.iter().map(String::as_str)) {
            Some(u) => format!("did you mean `{u}`?"),
            None if pool.is_empty() => self.help(),
            None => {
                let list: Vec<String> = pool.iter().take(6).map(|u| format!("`{u}`")).collect();
                format!("{} is given in {}", dim.describe(), list.join(", "))
            }
        }
    }
}

/// The units, as written, that measure `dim`: the usual ones (`m/s`, `km/h`, `kn` for a
/// speed), and every unit or quotient of two units.
pub fn units_of(dim: Dim) -> (Vec<String>, Vec<String>) {
    const USUAL: &[&str] = &[
        "m", "km", "cm", "mm", "nmi", "s", "ms", "min", "h", "rad", "deg", "m/s", "km/h", "kn",
        "rad/s", "deg/s",
    ];
    let usual: Vec<String> = USUAL
        .iter()
        .filter(|u| parse_written(u).is_ok_and(|x| x.1 == dim))
        .map(|u| u.to_string())
        .collect();
    let mut out = Vec::new();
    for (n, _, a) in UNITS {
        if *a == dim && !out.iter().any(|u| u == n) {
            out.push(n.to_string());
        }
        for (d, _, b) in UNITS {
            let q = format!("{n}/{d}");
            if a.per(*b) == dim && !out.contains(&q) {
                out.push(q);
            }
        }
    }
    (usual, out)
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
    let want = match declared {
        Some(d) => parse_written(d).map(|x| x.1).unwrap_or(Dim::NONE),
        None => Dim::NONE,
    };
    let (factor, dim) = parse_written(unit).map_err(|e| {
        if ty == crate::Type::Bool {
            return e.to_string();
        }
        format!("unknown unit `{}` ({})", e.0, e.help_for(unit, want))
    })?;
    if ty == crate::Type::Bool {
        return Err(format!("a boolean takes no unit, not `{unit}`"));
    }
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

    #[test]
    fn a_misspelt_unit_is_suggested_among_units_of_the_attributes_dimension() {
        let real = crate::Type::Real;
        let speed = |u: &str| data_factor(u, real, Some("m/s")).expect_err(u);
        assert!(
            speed("kmh").contains("did you mean `km/h`?"),
            "{}",
            speed("kmh")
        );
        assert!(
            speed("km/hr").contains("did you mean `km/h`?"),
            "{}",
            speed("km/hr")
        );
        let mph = speed("mph");
        assert_eq!(mph, "unknown unit `mph` (did you mean `m/s`?)");
        assert_eq!(
            speed("knots"),
            "unknown unit `knots` (a speed is given in `m/s`, `km/h`, `kn`)"
        );
        // The same misspelling for a length is a length.
        let length = data_factor("kmh", real, Some("m")).expect_err("kmh");
        assert!(length.contains("did you mean `km`?"), "{length}");
        // Nothing near: the usual units of the dimension.
        let far = data_factor("furlongs", real, Some("m/s")).expect_err("furlongs");
        assert!(
            far.contains("a speed is given in `m/s`, `km/h`, `kn`"),
            "{far}"
        );
        // Every suggestion measures the dimension.
        let (usual, all) = units_of(Dim::LENGTH.per(Dim::TIME));
        assert_eq!(usual, ["m/s", "km/h", "kn"]);
        for u in usual.iter().chain(&all) {
            assert_eq!(
                parse_written(u).map(|x| x.1),
                Ok(Dim::LENGTH.per(Dim::TIME)),
                "{u}"
            );
        }
    }
}

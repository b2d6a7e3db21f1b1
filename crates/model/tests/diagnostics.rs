//! Every diagnostic class of the checker: its code, message, span and help.

use tscx_model::{load, SourceFile};

const BASE: &str = r#"
class Car {
  pos: vec2 [m]
  v: real [m/s]
  indicators_left, indicators_right: bool
  function inRange(side) = Car in lane side within lca_range
}
class DoubleLane {
  yR, yM, yL: real [m]
  lane right = yR .. yM
  lane left = yM .. yL
}
ego: Car
role other: Car
role lane: DoubleLane
param safe_dist = 20 m
param lca_range = 50 m
manoeuvre go = node { ego in lane left }
manoeuvre stay = node { ego in lane right }
"#;

/// The spec BASE plus `extra`, and its diagnostics as (code, message, span text, help).
fn diags(extra: &str) -> (String, Vec<(String, String, String, String)>) {
    let src = format!("{BASE}{extra}");
    let file = SourceFile::new("t.tsc", src.clone());
    let checked = load(&file);
    let out = checked
        .diagnostics
        .iter()
        .map(|d| {
            (
                d.code.to_string(),
                d.message.clone(),
                file.snippet(d.span).to_string(),
                d.help.clone().unwrap_or_default(),
            )
        })
        .collect();
    (src, out)
}

/// A situation with `body` (and `ego in lane right`, so that it binds the lane the
/// manoeuvres go and stay use), explained by go and stay.
fn situation(body: &str) -> String {
    format!("situation S {{\n  {body}\n  ego in lane right\n}}\nexplanation e {{ context S\n expectable go\n unexpectable stay }}\n")
}

/// Exactly one diagnostic, with this code, message, text under the span, and help.
#[track_caller]
fn one(extra: &str, code: &str, message: &str, span_text: &str, help: &str) {
    let (_, ds) = diags(extra);
    // Unused manoeuvres of the base spec are only warnings.
    let ds: Vec<_> = ds.into_iter().filter(|d| d.0 != "unused").collect();
    assert_eq!(ds.len(), 1, "expected one diagnostic, got {ds:#?}");
    let (c, m, s, h) = &ds[0];
    assert_eq!(c, code);
    assert_eq!(m, message);
    assert_eq!(s, span_text);
    assert!(h.contains(help), "help `{h}` lacks `{help}`");
}

#[test]
fn the_base_spec_is_clean() {
    let (_, ds) = diags(&situation("ego in lane right"));
    assert!(ds.is_empty(), "{ds:#?}");
}

#[test]
fn unknown_class() {
    one(
        "role truck: Lorry\n",
        "unknown-class",
        "unknown class `Lorry`",
        "Lorry",
        "known class names: `Car`, `DoubleLane`",
    );
    one(
        "role truck: Cra\n",
        "unknown-class",
        "unknown class `Cra`",
        "Cra",
        "did you mean `Car`?",
    );
}

#[test]
fn unknown_attribute() {
    one(
        &situation("ego.indicator_left"),
        "unknown-attribute",
        "class `Car` has no attribute `indicator_left`",
        "indicator_left",
        "did you mean `indicators_left`?",
    );
}

#[test]
fn unknown_role() {
    one(
        &situation("othr.v > 0"),
        "unknown-role",
        "unknown role `othr`",
        "othr",
        "did you mean `other`?",
    );
    one(
        &situation("ego behind othe"),
        "unknown-role",
        "unknown role `othe`",
        "othe",
        "did you mean `other`?",
    );
}

#[test]
fn unknown_parameter() {
    one(
        &situation("ego.pos.x + safe_dst < other.pos.x"),
        "unknown-parameter",
        "unknown parameter `safe_dst`",
        "safe_dst",
        "did you mean `safe_dist`?",
    );
}

#[test]
fn unknown_function() {
    one(
        &situation("ego.inRnge(left) = ∅"),
        "unknown-function",
        "class `Car` has no function `inRnge`",
        "inRnge",
        "did you mean `inRange`?",
    );
}

#[test]
fn unknown_lane() {
    one(
        &situation("ego in lane middle"),
        "unknown-lane",
        "`DoubleLane` has no lane `middle`",
        "middle",
        "known lane names",
    );
}

#[test]
fn bool_against_real_is_a_type_mismatch() {
    one(
        &situation("ego.indicators_left > other.v"),
        "type-mismatch",
        "type mismatch: this compares a condition (bool) with a number",
        "ego.indicators_left > other.v",
        "a bool can only be tested",
    );
}

#[test]
fn vec2_used_as_a_number() {
    one(
        &situation("ego.pos > 3"),
        "type-mismatch",
        "type mismatch: this compares a vec2 with a number",
        "ego.pos > 3",
        "write `ego.pos.x` or `ego.pos.y`",
    );
}

#[test]
fn number_used_as_a_condition() {
    one(
        &situation("ego.v + 1"),
        "type-mismatch",
        "expected a condition, found a number",
        "ego.v + 1",
        "compare it",
    );
}

#[test]
fn role_whose_class_lacks_the_attribute() {
    one(
        &situation("lane.v > 0"),
        "attribute-not-in-class",
        "role `lane` is a `DoubleLane`, which has no attribute `v`",
        "v",
        "`v` is an attribute of `Car`",
    );
    one(
        &situation("lane faster than other"),
        "attribute-not-in-class",
        "role `lane` is a `DoubleLane`, which has no speed attribute `v` to compare",
        "lane",
        "add `v: real [m/s]`",
    );
}

#[test]
fn non_linear_arithmetic_says_why() {
    one(
        &situation("ego.v * other.v > 100"),
        "non-linear",
        "non-linear arithmetic: this multiplies two attributes",
        "ego.v * other.v",
        "linear",
    );
    one(
        &situation("ego.pos.x / other.v > 1"),
        "non-linear",
        "non-linear arithmetic: this divides by an attribute",
        "ego.pos.x / other.v",
        "decidable",
    );
    // Scaling by a constant is linear.
    let (_, ds) = diags(&situation("2 * ego.v > other.v / 2 + safe_dist / 1 s"));
    assert!(ds.is_empty(), "{ds:#?}");
}

#[test]
fn chart_naming_an_undefined_manoeuvre() {
    one(
        "manoeuvre m = node { ego in lane left } ; stya\nexplanation e2 { context S\n expectable m\n unexpectable stay }\nsituation S { ego in lane right }\n",
        "unknown-manoeuvre",
        "no manoeuvre, situation or node is named `stya`",
        "stya",
        "did you mean `stay`?",
    );
    one(
        "situation S { ego in lane right }\nexplanation e { context S\n expectable og\n unexpectable stay }\n",
        "unknown-manoeuvre",
        "no manoeuvre is named `og`",
        "og",
        "did you mean `go`?",
    );
}

#[test]
fn recursive_charts_are_refused() {
    let (_, ds) = diags("manoeuvre a = b\nmanoeuvre b = node { ego in lane left } ; a\nsituation S { ego in lane right }\nexplanation e { context S\n expectable a\n unexpectable b }\n");
    assert!(ds.iter().any(|d| d.0 == "recursive-chart"), "{ds:#?}");
}

#[test]
fn duplicate_names() {
    let (src, ds) = diags(&format!(
        "{}situation S {{ ego in lane left }}\n",
        situation("ego in lane right")
    ));
    let ds: Vec<_> = ds.into_iter().filter(|d| d.0 != "unused").collect();
    assert_eq!(ds.len(), 1, "{ds:#?}");
    assert_eq!(ds[0].0, "duplicate");
    assert_eq!(ds[0].1, "chart `S` is declared twice");
    assert_eq!(ds[0].2, "S");
    // The span is the second declaration.
    let file = SourceFile::new("t.tsc", src.clone());
    let checked = load(&file);
    let d = &checked.diagnostics[0];
    assert_eq!(
        d.span.start as usize,
        src.rfind("situation S").unwrap() + "situation ".len()
    );
    assert_eq!(d.secondary.len(), 1);
    one(
        "param safe_dist = 1 m\n",
        "duplicate",
        "parameter `safe_dist` is declared twice",
        "safe_dist",
        "rename",
    );
    one(
        "role other: Car\n",
        "duplicate",
        "role `other` is declared twice",
        "other",
        "rename",
    );
}

#[test]
fn manoeuvre_with_a_role_its_context_does_not_bind() {
    one(
        "manoeuvre pass = node { ego.pos.x > other.pos.x }\nsituation S { ego in lane right }\nexplanation e { context S\n expectable go\n unexpectable pass }\n",
        "unbound-role",
        "manoeuvre `pass` uses role `other`, which context `S` of explanation `e` does not bind",
        "pass",
        "mention `other` in `S`",
    );
}

#[test]
fn explanation_with_an_empty_manoeuvre_set() {
    one(
        "situation S { ego in lane right }\nexplanation e { context S\n expectable go }\n",
        "empty-manoeuvre-set",
        "explanation `e` has no unexpectable manoeuvre",
        "e",
        "both sets non-empty",
    );
    one(
        "situation S { ego in lane right }\nexplanation e { context S\n unexpectable go, stay }\n",
        "empty-manoeuvre-set",
        "explanation `e` has no expectable manoeuvre",
        "e",
        "both sets non-empty",
    );
}

#[test]
fn units_are_checked_and_converted() {
    one(
        &situation("distance ego -> other <= 25 m/s"),
        "unit-mismatch",
        "a distance is a length, but this is a speed",
        "25 m/s",
        "",
    );
    one(
        "class Boat { speed: real [knot] }\n",
        "unknown-unit",
        "unknown unit `knot`",
        "knot",
        "known unit names",
    );
    one(
        "class Boat { speed: real [km/h] }\n",
        "unit",
        "attributes hold SI values, not `km/h`",
        "km/h",
        "convert the data in the mapping file",
    );
    one(
        &situation("ego.v > 25 m"),
        "unit-mismatch",
        "this combines a speed with a length",
        "ego.v > 25 m",
        "same unit dimension",
    );
    let (_, ds) = diags(&situation("ego.v > 50 km/h"));
    assert!(ds.is_empty(), "{ds:#?}");
}

#[test]
fn all_errors_of_a_file_come_in_one_run() {
    let (_, ds) = diags(&situation(
        "othr.v > 0\n  ego.indicator_left\n  ego.v * other.v > 1\n  ego in lane middle",
    ));
    let codes: Vec<&str> = ds.iter().map(|d| d.0.as_str()).collect();
    assert_eq!(
        codes,
        [
            "unknown-role",
            "unknown-attribute",
            "non-linear",
            "unknown-lane"
        ]
    );
}

#[test]
fn headline_names_file_line_and_column() {
    let src = format!("{BASE}{}", situation("ego.indicator_left"));
    let file = SourceFile::new("t.tsc", src.clone());
    let checked = load(&file);
    let line = src[..src.find("indicator_left").unwrap()]
        .matches('\n')
        .count()
        + 1;
    assert_eq!(
        checked.diagnostics[0].headline(&file),
        format!("t.tsc:{line}:7: error[unknown-attribute]: class `Car` has no attribute `indicator_left`")
    );
    let rendered = checked.diagnostics[0].render(&file, false);
    assert!(rendered.contains("ego.indicator_left"), "{rendered}");
    assert!(
        rendered.contains("did you mean `indicators_left`?"),
        "{rendered}"
    );
}

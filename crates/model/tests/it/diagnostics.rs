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
        "did you mean `kn`?",
    );
    one(
        "class Boat { speed: real [parsec] }\n",
        "unknown-unit",
        "unknown unit `parsec`",
        "parsec",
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

/// Diagnostics of a whole spec (not BASE plus something), as (code, message, span text, help).
fn diags_of(src: &str) -> Vec<(String, String, String, String)> {
    let file = SourceFile::new("t.tsc", src.to_string());
    load(&file)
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
        .collect()
}

#[test]
fn unknown_type() {
    let src = BASE.replace("v: real [m/s]", "v: float [m/s]");
    let ds = diags_of(&src);
    assert_eq!(ds[0].0, "unknown-type", "{ds:#?}");
    assert_eq!(ds[0].1, "unknown type `float`");
    assert_eq!(ds[0].2, "float");
    assert!(ds[0].3.contains("`real`"), "{}", ds[0].3);
}

#[test]
fn wrong_arity() {
    one(
        &situation("ego.inRange(left, right) > 0"),
        "wrong-arity",
        "`inRange` takes 1 argument(s), not 2",
        "ego.inRange(left, right)",
        "",
    );
}

#[test]
fn division_by_zero() {
    let (_, ds) = diags(&situation("ego.v / (safe_dist - 20 m) > 0"));
    let ds: Vec<_> = ds.into_iter().filter(|d| d.0 != "unused").collect();
    assert_eq!(ds.len(), 1, "{ds:#?}");
    assert_eq!(ds[0].0, "division-by-zero");
    assert_eq!(ds[0].1, "division by zero");
    assert_eq!(ds[0].2, "(safe_dist - 20 m)");
}

#[test]
fn no_ego() {
    let src = BASE.replace("ego: Car\n", "");
    let ds = diags_of(&src);
    let no_ego: Vec<_> = ds.iter().filter(|d| d.0 == "no-ego").collect();
    assert_eq!(no_ego.len(), 1, "{ds:#?}");
    assert_eq!(
        no_ego[0].1,
        "the spec does not say which class the ego vehicle has"
    );
    assert!(no_ego[0].3.contains("`ego: Car`"));
}

#[test]
fn missing_context() {
    one(
        "situation S { ego in lane right }\nexplanation e { expectable go\n unexpectable stay }\n",
        "missing-context",
        "explanation `e` has no context",
        "e",
        "context S2",
    );
}

#[test]
fn unknown_situation() {
    one(
        "situation S { ego in lane right }\nexplanation e { context S9\n expectable go\n unexpectable stay }\n",
        "unknown-situation",
        "no situation is named `S9`",
        "S9",
        "did you mean `S`?",
    );
}

/// BASE with a symbol dictionary for Car made of `features`.
fn with_symbols(features: &str) -> String {
    format!(
        "{BASE}symbols {{\n  Car {{\n    {features}\n  }}\n}}\n{}",
        situation("ego in lane right")
    )
}

#[test]
fn unknown_colour() {
    let ds = diags_of(&with_symbols("colour purpel"));
    assert_eq!(ds.len(), 1, "{ds:#?}");
    assert_eq!(ds[0].0, "unknown-colour");
    assert_eq!(ds[0].1, "unknown colour `purpel`");
    assert_eq!(ds[0].2, "purpel");
    assert!(ds[0].3.contains("did you mean `purple`?"), "{}", ds[0].3);
    assert!(ds[0].3.contains("hex colour"), "{}", ds[0].3);
}

#[test]
fn unknown_shape() {
    let ds = diags_of(&with_symbols("shape lorry"));
    assert_eq!(ds.len(), 1, "{ds:#?}");
    assert_eq!(ds[0].0, "unknown-shape");
    assert_eq!(ds[0].1, "unknown shape `lorry`");
    assert!(ds[0].3.contains("`truck`"), "{}", ds[0].3);
}

#[test]
fn unknown_style() {
    let src = format!(
        "{BASE}symbols {{\n  DoubleLane {{\n    line yM dotted\n  }}\n}}\n{}",
        situation("ego in lane right")
    );
    let ds = diags_of(&src);
    assert_eq!(ds.len(), 1, "{ds:#?}");
    assert_eq!(ds[0].0, "unknown-style");
    assert_eq!(ds[0].1, "unknown line style `dotted`");
    assert_eq!(ds[0].2, "dotted");
    assert!(ds[0].3.contains("`dashed`"), "{}", ds[0].3);
}

#[test]
fn unknown_position() {
    let ds = diags_of(&with_symbols(
        "anchor centre at pos\n    blob indicators_left at top yellow",
    ));
    assert_eq!(ds.len(), 1, "{ds:#?}");
    assert_eq!(ds[0].0, "unknown-position");
    assert_eq!(ds[0].1, "unknown position `top`");
    assert!(ds[0].3.contains("`front-left`"), "{}", ds[0].3);
}

#[test]
fn syntax_in_a_function_range() {
    let src = BASE.replace("within lca_range\n", "within lca_range of ego\n");
    let ds = diags_of(&format!("{src}{}", situation("ego in lane right")));
    assert_eq!(ds.len(), 1, "{ds:#?}");
    assert_eq!(ds[0].0, "syntax");
    assert_eq!(
        ds[0].1,
        "a function's range is measured from its own object"
    );
    assert!(ds[0].3.contains("remove `of …`"), "{}", ds[0].3);
}

#[test]
fn syntax_error_of_the_parser_comes_with_its_place() {
    let src = format!("{BASE}situation S {{ ego in lane }}\n");
    let ds: Vec<_> = diags_of(&src)
        .into_iter()
        .filter(|d| d.0 != "unused")
        .collect();
    assert_eq!(ds.len(), 1, "{ds:#?}");
    assert_eq!(ds[0].0, "syntax");
    assert_eq!(ds[0].1, "expected a lane name, found `}`");
    assert_eq!(ds[0].2, "}");
}

/// The codes the checker can emit: every string literal that opens a
/// `Diagnostic::error(`, `Diagnostic::warning(` or `unknown(` call in its sources.
fn emitted_codes() -> Vec<String> {
    let sources = [
        include_str!("../../src/check/mod.rs"),
        include_str!("../../src/check/declarations.rs"),
        include_str!("../../src/check/nodes.rs"),
        include_str!("../../src/check/expressions.rs"),
        include_str!("../../src/check/charts.rs"),
        include_str!("../../src/lib.rs"),
    ];
    let mut codes = Vec::new();
    for src in sources {
        for opener in ["Diagnostic::error(", "Diagnostic::warning(", "unknown("] {
            for (at, _) in src.match_indices(opener) {
                let rest = src[at + opener.len()..].trim_start();
                let Some(rest) = rest.strip_prefix('"') else {
                    continue;
                };
                if let Some(end) = rest.find('"') {
                    codes.push(rest[..end].to_string());
                }
            }
        }
    }
    codes.sort();
    codes.dedup();
    codes
}

#[test]
fn every_code_the_checker_emits_has_a_test_here() {
    let tests = include_str!("diagnostics.rs");
    let codes = emitted_codes();
    assert!(codes.len() >= 29, "{codes:?}");
    let untested: Vec<&String> = codes
        .iter()
        .filter(|c| !tests.contains(&format!("\"{c}\",")) && !tests.contains(&format!("\"{c}\")")))
        .collect();
    assert!(untested.is_empty(), "codes without a test: {untested:?}");
}

#[test]
fn a_misspelt_unit_after_a_number_is_an_unknown_unit() {
    let src = BASE.replace("param safe_dist = 20 m", "param safe_dist = 20 metre");
    let ds = diags_of(&format!("{src}{}", situation("ego in lane right")));
    assert_eq!(ds.len(), 1, "{ds:#?}");
    assert_eq!(ds[0].0, "unknown-unit");
    assert_eq!(ds[0].1, "unknown unit `metre`");
    assert_eq!(ds[0].2, "metre");
    assert!(ds[0].3.contains("`m`"), "{}", ds[0].3);
    let (_, ds) = diags(&situation("distance ego -> other > 30 furlong"));
    let ds: Vec<_> = ds.into_iter().filter(|d| d.0 != "unused").collect();
    assert_eq!(ds.len(), 1, "{ds:#?}");
    assert_eq!(ds[0].0, "unknown-unit");
    assert_eq!(ds[0].2, "furlong");
    // Words of the grammar after a number are not units.
    let (_, ds) = diags(&situation("ego.v > 20 m/s and other.v > 1 m/s"));
    assert!(ds.iter().all(|d| d.0 == "unused"), "{ds:#?}");
}

#[test]
fn phrases_name_a_role_manoeuvre_or_situation_and_give_words() {
    one(
        "phrase othr \"the van\"\n",
        "unknown-name",
        "unknown role, manoeuvre or situation `othr`",
        "othr",
        "did you mean `other`?",
    );
    one(
        "phrase other \"the van\" de \"Transporter\"\n",
        "phrase-article",
        "the German words for role `other` begin with `Transporter`, not with their article",
        "\"Transporter\"",
        "begin with der, die or das",
    );
    one(
        "phrase go \"  \"\n",
        "empty",
        "a phrase needs words",
        "\"  \"",
        "",
    );
    one(
        "phrase go \"change lanes\"\nphrase go \"move over\"\n",
        "duplicate",
        "`go` has a phrase already",
        "go",
        "",
    );
    // A role's German words with their article, and a manoeuvre's, are taken.
    let (_, ds) = diags("phrase other \"the van\" de \"der Transporter\"\nphrase go \"move over\" de \"rüberfahren\"\n");
    assert!(ds.iter().all(|d| d.0 == "unused"), "{ds:#?}");
}

#[test]
fn a_manoeuvre_no_explanation_lists_is_an_unused_warning() {
    // A third manoeuvre beside BASE's `go` and `stay`, which the explanation lists.
    let spec = format!(
        "manoeuvre wait = node {{ ego in lane right }}\n{}",
        situation("ego in lane right")
    );
    let (src, ds) = diags(&spec);
    assert_eq!(ds.len(), 1, "{ds:#?}");
    let (code, message, span, help) = &ds[0];
    assert_eq!(code, "unused");
    assert_eq!(message, "manoeuvre `wait` belongs to no explanation");
    assert_eq!(span, "wait");
    assert!(help.contains("`expectable` or `unexpectable`"), "{help}");
    // A warning: the model is still made.
    assert!(load(&SourceFile::new("t.tsc", src)).model.is_some());
    // Listed in an explanation, it is used.
    let (_, ds) = diags(&situation("ego in lane right"));
    assert!(ds.is_empty(), "{ds:#?}");
}

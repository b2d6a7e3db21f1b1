//! The event stream against its published schema (`docs/events.schema.json`): every line
//! that `tscx monitor` writes over the fixtures, the library's scenarios, bad input, an
//! error model, a look-ahead and a history validates, every kind of event occurs, and
//! docs/events.md's table of kinds names exactly the schema's kinds and fields.

use std::collections::BTreeSet;

use serde_json::Value;

use crate::common::{root, temp, tscx};

fn schema() -> Value {
    let text = std::fs::read_to_string(root().join("docs/events.schema.json")).expect("schema");
    serde_json::from_str(&text).expect("the schema is JSON")
}

/// The part of JSON Schema the event schema uses: `$ref` into `$defs`, `oneOf`,
/// `anyOf`, `const`, `enum`, `type`, `properties`, `required`, `additionalProperties`,
/// `items`, `minimum`. A keyword it does not know fails, so that the schema cannot
/// use one this check would ignore.
fn validate(root: &Value, s: &Value, v: &Value, at: &str) -> Result<(), String> {
    let Some(obj) = s.as_object() else {
        return Err(format!("{at}: the schema is not an object"));
    };
    for (k, rule) in obj {
        match k.as_str() {
            "$schema" | "$id" | "title" | "description" | "$defs" => {}
            "$ref" => {
                let name = (rule.as_str().and_then(|r| r.strip_prefix("#/$defs/")))
                    .ok_or_else(|| format!("{at}: a $ref outside $defs"))?;
                validate(root, &root["$defs"][name], v, at)?;
            }
            "oneOf" => {
                let ok = (rule.as_array().into_iter().flatten())
                    .filter(|s| validate(root, s, v, at).is_ok())
                    .count();
                if ok != 1 {
                    return Err(format!("{at}: {ok} of oneOf match {v}"));
                }
            }
            "anyOf" => {
                if !(rule.as_array().into_iter().flatten())
                    .any(|s| validate(root, s, v, at).is_ok())
                {
                    return Err(format!("{at}: nothing of anyOf matches {v}"));
                }
            }
            "const" if v != rule => return Err(format!("{at}: {v} is not {rule}")),
            "const" => {}
            "enum" => {
                if !rule.as_array().is_some_and(|a| a.contains(v)) {
                    return Err(format!("{at}: {v} is not one of {rule}"));
                }
            }
            "type" => {
                let types: Vec<&str> = match rule {
                    Value::String(t) => vec![t.as_str()],
                    Value::Array(ts) => ts.iter().filter_map(Value::as_str).collect(),
                    _ => return Err(format!("{at}: a bad type rule")),
                };
                let fits = |t: &str| match t {
                    "null" => v.is_null(),
                    "boolean" => v.is_boolean(),
                    "string" => v.is_string(),
                    "number" => v.is_number(),
                    "integer" => v.is_u64() || v.is_i64(),
                    "array" => v.is_array(),
                    "object" => v.is_object(),
                    _ => false,
                };
                if !types.iter().any(|t| fits(t)) {
                    return Err(format!("{at}: {v} is not {rule}"));
                }
            }
            "minimum" => {
                if let (Some(x), Some(m)) = (v.as_f64(), rule.as_f64()) {
                    if x < m {
                        return Err(format!("{at}: {x} < {m}"));
                    }
                }
            }
            "required" => {
                for r in rule
                    .as_array()
                    .into_iter()
                    .flatten()
                    .filter_map(Value::as_str)
                {
                    if v.is_object() && v.get(r).is_none() {
                        return Err(format!("{at}: `{r}` is missing from {v}"));
                    }
                }
            }
            "properties" => {
                for (p, ps) in rule.as_object().into_iter().flatten() {
                    if let Some(x) = v.get(p) {
                        validate(root, ps, x, &format!("{at}.{p}"))?;
                    }
                }
            }
            "additionalProperties" => {
                let known = obj.get("properties").and_then(Value::as_object);
                for (p, x) in v.as_object().into_iter().flatten() {
                    if known.is_some_and(|k| k.contains_key(p)) {
                        continue;
                    }
                    match rule {
                        Value::Bool(false) => {
                            return Err(format!("{at}: `{p}` is not allowed in {v}"))
                        }
                        Value::Bool(true) => {}
                        s => validate(root, s, x, &format!("{at}.{p}"))?,
                    }
                }
            }
            "items" => {
                for (i, x) in v.as_array().into_iter().flatten().enumerate() {
                    validate(root, rule, x, &format!("{at}[{i}]"))?;
                }
            }
            other => return Err(format!("{at}: the check does not know `{other}`")),
        }
    }
    Ok(())
}

/// `tscx monitor SPEC --input INPUT EXTRA…`'s lines.
fn monitor(spec: &str, input: &str, extra: &[&str]) -> Vec<String> {
    let mut args = vec!["monitor", spec, "--input", input, "--format", "jsonl"];
    args.extend_from_slice(extra);
    let (code, out, err) = tscx(&args);
    assert_eq!(code, 0, "{args:?}: {err}");
    out.lines().map(str::to_string).collect()
}

/// Every line the corpus gives, with what gave it.
fn corpus() -> Vec<(String, String)> {
    let mut lines = Vec::new();
    let mut add =
        |what: String, ls: Vec<String>| lines.extend(ls.into_iter().map(|l| (what.clone(), l)));
    let stats = ["--every-frame", "--stats", "--look-ahead", "4"];
    for f in ["nominal", "abort", "blocked", "noisy", "pass-right"] {
        let input = format!("tests/fixtures/overtaking-{f}.jsonl");
        add(f.into(), monitor("examples/overtaking.tsc", &input, &stats));
    }
    let noisy = "tests/fixtures/overtaking-noisy.jsonl";
    add(
        "noisy --error".into(),
        monitor(
            "examples/overtaking.tsc",
            noisy,
            &["--error", "pos=0.3", "--every-frame", "--stats"],
        ),
    );
    add(
        "noisy --error --enter-on possible".into(),
        monitor(
            "examples/overtaking.tsc",
            noisy,
            &["--error", "pos=0.3", "--enter-on", "possible"],
        ),
    );
    // Each library model on each of its scenarios.
    for m in tscx_library::MODELS {
        for case in m.cases {
            let drive = temp(&format!("schema-{}.jsonl", case.scenario));
            let drive = drive.to_string_lossy().into_owned();
            let (code, _, err) = tscx(&["simulate", "--scenario", case.scenario, "--out", &drive]);
            assert_eq!(code, 0, "{err}");
            let spec = format!("builtin:{}", m.name);
            add(
                case.scenario.into(),
                monitor(&spec, &drive, &["--look-ahead", "3"]),
            );
        }
    }
    // A history, twice over, so that the second drive's entries recur.
    let history = temp("schema.sqlite").to_string_lossy().into_owned();
    for _ in 0..2 {
        let input = "tests/fixtures/overtaking-nominal.jsonl";
        add(
            "history".into(),
            monitor("examples/overtaking.tsc", input, &["--history", &history]),
        );
    }
    // Bad input: a line that is no frame, a missing signal, a broken invariant, time
    // going backwards.
    let nominal = std::fs::read_to_string(root().join("tests/fixtures/overtaking-nominal.jsonl"))
        .expect("fixture");
    let mut bad = String::new();
    for (i, l) in nominal.lines().take(200).enumerate() {
        match i {
            10 => bad.push_str("{\"t\": oops}\n"),
            20..=25 => {
                let v: Value = serde_json::from_str(l).expect("a frame");
                let mut v = v;
                if let Some(o) = v["objects"].as_array_mut().and_then(|a| a.get_mut(1)) {
                    o.as_object_mut().map(|o| o.remove("v"));
                }
                bad.push_str(&format!("{v}\n"));
                continue;
            }
            30 => {
                let mut v: Value = serde_json::from_str(l).expect("a frame");
                v["objects"][1]["v"] = (-3.0).into();
                bad.push_str(&format!("{v}\n"));
                continue;
            }
            40 => bad.push_str(&format!("{}\n", nominal.lines().next().unwrap_or(""))),
            _ => {}
        }
        bad.push_str(l);
        bad.push('\n');
    }
    let bad_path = temp("schema-bad.jsonl");
    std::fs::write(&bad_path, bad).expect("written");
    add(
        "bad input".into(),
        monitor(
            "examples/overtaking.tsc",
            &bad_path.to_string_lossy(),
            &["--every-frame"],
        ),
    );
    // The van comes closer while a truck far ahead fits the context it left: a rebind.
    let truck = r#",{"id":"truck","class":"Car","pos":{"x":300.0,"y":-1.75},"v":20.0,"indicators_left":false,"indicators_right":false}]}"#;
    let mut rebind = String::new();
    for (i, l) in nominal.lines().take(2).enumerate() {
        let mut v: Value = serde_json::from_str(&l.replacen("]}", truck, 1)).expect("a frame");
        if i == 1 {
            v["objects"][1]["pos"]["x"] = 20.0.into();
        }
        rebind.push_str(&format!("{v}\n"));
    }
    let rebind_path = temp("schema-rebind.jsonl");
    std::fs::write(&rebind_path, rebind).expect("written");
    add(
        "rebind".into(),
        monitor(
            "examples/overtaking.tsc",
            &rebind_path.to_string_lossy(),
            &[],
        ),
    );
    lines
}

#[test]
fn every_event_of_every_kind_validates_against_the_published_schema() {
    let schema = schema();
    let mut seen = BTreeSet::new();
    let lines = corpus();
    assert!(lines.len() > 1000);
    for (what, line) in &lines {
        let v: Value = serde_json::from_str(line).unwrap_or_else(|e| panic!("{what}: {e}: {line}"));
        if let Err(e) = validate(&schema, &schema, &v, "event") {
            panic!("{what}: {e}\n{line}");
        }
        seen.insert(v["event"].as_str().unwrap_or("").to_string());
    }
    let mut want: BTreeSet<String> = (tscx_monitor::Kind::ALL.iter())
        .map(|k| k.name().to_string())
        .collect();
    want.extend(["frame", "stats", "prediction_stats"].map(String::from));
    assert_eq!(seen, want, "the corpus gives every kind of line");
    // The schema is strict: a field it does not know, a wrong type and a missing field
    // are refused.
    let (_, enter) = lines
        .iter()
        .find(|(_, l)| l.contains(r#""event":"enter""#))
        .expect("enter");
    let enter: Value = serde_json::from_str(enter).expect("json");
    let mut extra = enter.clone();
    extra["surprise"] = 1.into();
    let mut wrong = enter.clone();
    wrong["others"] = "two".into();
    let mut missing = enter.clone();
    missing.as_object_mut().map(|o| o.remove("binding"));
    for bad in [extra, wrong, missing] {
        assert!(validate(&schema, &schema, &bad, "event").is_err(), "{bad}");
    }
}

#[test]
fn the_table_of_kinds_in_docs_names_the_schemas_kinds_and_fields() {
    let schema = schema();
    let text = std::fs::read_to_string(root().join("docs/events.md")).expect("docs/events.md");
    let table = text.split("## Kinds").nth(1).expect("a table of kinds");
    let table = table.split("\n## ").next().unwrap_or("");
    let common = ["event", "t", "explanation", "context", "binding"];
    let mut kinds = BTreeSet::new();
    for row in table.lines().filter(|l| l.starts_with("| `")) {
        let cells: Vec<&str> = row.split('|').map(str::trim).collect();
        let kind = cells[1].trim_matches('`');
        if kind == "event" {
            continue; // the header
        }
        kinds.insert(kind.to_string());
        let def = &schema["$defs"][kind];
        let props = def["properties"]
            .as_object()
            .unwrap_or_else(|| panic!("{kind}: not in the schema"));
        let named: BTreeSet<&str> = cells[3].split('`').skip(1).step_by(2).collect();
        for p in props.keys().filter(|p| !common.contains(&p.as_str())) {
            assert!(
                named.contains(p.as_str()),
                "docs/events.md does not name `{p}` of `{kind}`"
            );
        }
    }
    let in_schema: BTreeSet<String> = (schema["oneOf"].as_array().into_iter().flatten())
        .filter_map(|r| {
            r["$ref"]
                .as_str()?
                .strip_prefix("#/$defs/")
                .map(str::to_string)
        })
        .filter(|k| !["frame", "stats", "prediction_stats"].contains(&k.as_str()))
        .collect();
    assert_eq!(kinds, in_schema);
}

//! The command line, run as a user runs it.

use crate::common::{root, tscx};

#[test]
fn check_on_the_case_study_is_clean_with_a_summary() {
    let (code, out, err) = tscx(&["check", "examples/overtaking.tsc"]);
    assert_eq!(code, 0, "{err}");
    let lines: Vec<&str> = out.lines().collect();
    assert_eq!(lines.len(), 2, "{out}");
    assert_eq!(
        lines[0],
        "examples/overtaking.tsc: ok: 4 explanations, 9 manoeuvres, 18 nodes"
    );
    assert!(lines[1].starts_with("analysis: no findings ("), "{out}");
    assert_eq!(err, "");
}

#[test]
fn formulas_match_the_golden_file() {
    let (code, out, err) = tscx(&["formulas", "examples/overtaking.tsc"]);
    assert_eq!(code, 0, "{err}");
    let golden = root().join("tests/golden/overtaking.formulas.txt");
    if std::env::var_os("TSCX_BLESS").is_some() {
        std::fs::write(&golden, &out).expect("write golden file");
    }
    let expected = std::fs::read_to_string(&golden).expect("golden file");
    assert_eq!(
        out, expected,
        "run with TSCX_BLESS=1 to accept the new output"
    );
    // 4 contexts and 9 manoeuvres.
    let contexts = out
        .lines()
        .filter(|l| l.starts_with('S') || l.starts_with('C'))
        .count();
    let manoeuvres = out
        .lines()
        .filter(|l| l.starts_with("F_E ") || l.starts_with("F_V "))
        .count();
    assert_eq!((contexts, manoeuvres), (4, 9));
}

#[test]
fn formulas_as_json_carry_clauses_with_their_elements_and_spans() {
    let (code, out, _) = tscx(&["formulas", "examples/overtaking.tsc", "--format", "json"]);
    assert_eq!(code, 0);
    let v: serde_json::Value = serde_json::from_str(&out).expect("json");
    assert_eq!(v["contexts"].as_array().map(Vec::len), Some(4));
    assert_eq!(v["manoeuvres"].as_array().map(Vec::len), Some(9));
    let s2 = &v["contexts"][1];
    assert_eq!(s2["name"], "S2");
    assert_eq!(s2["explanations"][0], "closing_gap");
    let kinds: Vec<&str> = s2["clauses"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| c["element"].as_str().unwrap())
        .collect();
    assert_eq!(
        kinds,
        [
            "somewhere-box",
            "somewhere-box",
            "distance line",
            "ordering",
            "velocity relation",
            "nowhere-box",
            "attribute constraint"
        ]
    );
    assert_eq!(s2["clauses"][2]["formula"], "ego.pos.x + 25 ≥ other.pos.x");
    let text = std::fs::read_to_string(root().join("examples/overtaking.tsc")).unwrap();
    let line = text
        .lines()
        .position(|l| l.contains("distance ego -> other <= 25 m"))
        .unwrap()
        + 1;
    assert_eq!(s2["clauses"][2]["span"]["line"], line);
    let m = &v["manoeuvres"][0];
    assert_eq!(m["explanations"][0]["kind"], "expectable");
    assert!(m["chart"]["seq"].as_array().is_some_and(|s| s.len() == 2));
    // The nodes a context implies, for the onset: none of approach_overtake's (S1
    // forbids the indicator its first node needs), the first of approach_pass_right's.
    assert_eq!(m["name"], "approach_overtake");
    assert_eq!(m["explanations"][0]["implied_nodes"], serde_json::json!([]));
    let pass = (v["manoeuvres"].as_array().unwrap().iter())
        .find(|m| m["name"] == "approach_pass_right")
        .unwrap();
    assert_eq!(
        pass["explanations"][0]["implied_nodes"],
        serde_json::json!([1])
    );
}

#[test]
fn param_overrides_change_the_formulas_values_not_their_text() {
    let spec = "examples/overtaking.tsc";
    let (code, base, err) = tscx(&["formulas", spec]);
    assert_eq!(code, 0, "{err}");
    let (code, wider, err) = tscx(&["formulas", spec, "--param", "safe_dist=30"]);
    assert_eq!(code, 0, "{err}");
    // The text is the formula as written: the parameter keeps its name.
    let formulas = |out: &str| -> Vec<String> {
        out.lines()
            .filter(|l| !l.trim_start().starts_with("// ⊨"))
            .map(str::to_string)
            .collect()
    };
    assert_eq!(formulas(&base), formulas(&wider));
    assert!(
        base.contains("ego.pos.x + safe_dist ≤ other.pos.x"),
        "{base}"
    );
    // The value is what the solver decides with: S1 (more than 25 m behind) implies the
    // first node of approach_stay_behind (`ego.pos.x + safe_dist < other.pos.x`) at 20 m,
    // not at 30 m; the first node of approach_pass_right does not mention safe_dist.
    let implied = "// ⊨ S1 implies node 1 of 2";
    assert_eq!(base.matches(implied).count(), 2, "{base}");
    assert_eq!(wider.matches(implied).count(), 1, "{wider}");
    let (code, _, err) = tscx(&["check", spec, "--param", "safe_dist=30"]);
    assert_eq!(code, 0, "{err}");
    let (code, _, err) = tscx(&["check", spec, "--param", "safe_dst=30"]);
    assert_eq!(code, 2);
    assert!(
        err.contains("unknown parameter `safe_dst`: did you mean `safe_dist`?"),
        "{err}"
    );
    let (code, _, err) = tscx(&["check", spec, "--param", "safe_dist=far"]);
    assert_eq!(code, 2);
    assert!(err.contains("not a number"), "{err}");
}

#[test]
fn exit_codes_separate_spec_errors_from_usage_errors() {
    let dir = std::env::temp_dir().join(format!("tscx-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let bad = dir.join("bad.tsc");
    std::fs::write(
        &bad,
        "class Car { v: real }\nego: Car\nsituation S { ego.w > 1 }\n",
    )
    .unwrap();
    let (code, out, err) = tscx(&["check", bad.to_str().unwrap()]);
    assert_eq!(code, 1);
    assert_eq!(out, "");
    assert!(err.contains("bad.tsc:3:19"), "{err}");
    assert!(err.contains("class `Car` has no attribute `w`"), "{err}");
    assert!(err.contains("1 error(s)"), "{err}");

    let (code, out, _) = tscx(&["check", bad.to_str().unwrap(), "--format", "json"]);
    assert_eq!(code, 1);
    let first: serde_json::Value = serde_json::from_str(out.lines().next().unwrap()).unwrap();
    assert_eq!(first["kind"], "unknown-attribute");
    assert_eq!(first["clauses"][0]["line"], 3);

    let latin1 = dir.join("latin1.tsc");
    std::fs::write(&latin1, b"// Stra\xdfe\nclass Car { v: real }\n").unwrap();
    let (code, _, err) = tscx(&["check", latin1.to_str().unwrap()]);
    assert_eq!(code, 1);
    assert!(err.contains("latin1.tsc:1:8: error[not-utf8]"), "{err}");

    assert_eq!(tscx(&["check", "does/not/exist.tsc"]).0, 2);
    assert_eq!(tscx(&["frobnicate"]).0, 2);
    assert_eq!(tscx(&["check"]).0, 2);
    assert_eq!(tscx(&["--help"]).0, 0);
}

#[test]
fn the_built_in_spec_is_the_example() {
    let (code, out, _) = tscx(&["formulas", "builtin:overtaking"]);
    assert_eq!(code, 0);
    assert_eq!(
        out,
        std::fs::read_to_string(root().join("tests/golden/overtaking.formulas.txt")).unwrap()
    );
}

#[test]
fn render_writes_every_picture_and_a_gallery() {
    let dir = std::env::temp_dir().join(format!("tscx-render-{}", std::process::id()));
    let (code, out, err) = tscx(&[
        "render",
        "examples/overtaking.tsc",
        "--out",
        dir.to_str().unwrap(),
        "--png",
    ]);
    assert_eq!(code, 0, "{err}");
    // 31 pictures of the model, and its "what comes next" graph.
    assert!(out.contains("32 pictures (SVG and PNG)"), "{out}");
    for stem in [
        "explanation-closing_gap",
        "context-S2",
        "chart-close_overtake",
    ] {
        let svg = std::fs::read_to_string(dir.join(format!("{stem}.svg"))).unwrap();
        assert!(svg.starts_with("<svg xmlns"), "{stem}");
        let png = std::fs::read(dir.join(format!("{stem}.png"))).unwrap();
        assert_eq!(&png[..4], b"\x89PNG");
    }
    let index = std::fs::read_to_string(dir.join("index.html")).unwrap();
    assert_eq!(index.matches("<img src=\"explanation-").count(), 4);
}

#[test]
fn explain_prints_the_words_and_the_formula() {
    // The engineer's words (the default): role names, parameters with their values, and
    // the formula.
    let (code, out, _) = tscx(&["explain", "examples/overtaking.tsc", "closing_gap"]);
    assert_eq!(code, 0);
    assert!(out.contains("The context is S2: ego is in the right lane, other is in the right lane, ego is at most 25 m behind other"), "{out}");
    assert!(out.contains("within lca_range (50 m) of ego"), "{out}");
    assert!(
        out.contains("The manoeuvre close_pass_right is unexpectable: "),
        "{out}"
    );
    assert!(out.contains("S2 = ego.pos.y > lane.yR"), "{out}");
    let (code, out, _) = tscx(&["explain", "examples/overtaking.tsc", "change_abort"]);
    assert_eq!(code, 0);
    assert!(
        out.starts_with("First it holds that ego is in the right lane or the left lane"),
        "{out}"
    );
    // A passenger's words, in German: no role names, no formula.
    let (code, out, _) = tscx(&[
        "explain",
        "examples/overtaking.tsc",
        "closing_gap",
        "--for",
        "passenger",
        "--lang",
        "de",
    ]);
    assert_eq!(code, 0);
    assert!(
        out.contains("Unser Auto wird links blinken und auf die linke Spur wechseln."),
        "{out}"
    );
    assert!(!out.contains("ego") && !out.contains(" = "), "{out}");
    // The assessor's cite the formula of each clause.
    let (code, out, _) = tscx(&[
        "explain",
        "examples/overtaking.tsc",
        "closing_gap",
        "--for",
        "assessor",
    ]);
    assert_eq!(code, 0);
    assert!(
        out.contains("Ego is at most 25 m behind other (formula: ego.pos.x + 25 ≥ other.pos.x)."),
        "{out}"
    );
    let (code, _, err) = tscx(&["explain", "examples/overtaking.tsc", "clsing_gap"]);
    assert_eq!(code, 2);
    assert!(err.contains("did you mean `closing_gap`?"), "{err}");
    let (code, _, err) = tscx(&[
        "explain",
        "examples/overtaking.tsc",
        "closing_gap",
        "--lang",
        "fr",
    ]);
    assert_eq!(code, 2);
    assert!(err.contains("--lang takes en or de, not `fr`"), "{err}");
}

#[test]
fn explain_speaks_into_a_wav_file_with_espeak_ng() {
    let has = std::process::Command::new("espeak-ng")
        .arg("--version")
        .output()
        .is_ok_and(|o| o.status.success());
    if !has {
        eprintln!("espeak-ng is not installed: the spoken form is not checked here");
        return;
    }
    let wav = std::env::temp_dir().join(format!("tscx-explain-{}.wav", std::process::id()));
    let (code, _, err) = tscx(&[
        "explain",
        "examples/overtaking.tsc",
        "approaching",
        "--for",
        "passenger",
        "--speak",
        wav.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    let bytes = std::fs::read(&wav).unwrap();
    assert_eq!(&bytes[..4], b"RIFF");
    assert_eq!(&bytes[8..12], b"WAVE");
    // Seconds of speech, not a stub: at 22 050 Hz, 16 bits, well over a second.
    assert!(bytes.len() > 22_050 * 2, "{} bytes", bytes.len());
    let _ = std::fs::remove_file(&wav);
}

#[test]
fn report_of_a_recorded_drive() {
    let out_file = std::env::temp_dir().join(format!("tscx-report-{}.html", std::process::id()));
    let (code, out, err) = tscx(&[
        "report",
        "examples/overtaking.tsc",
        "--input",
        "tests/fixtures/highway_overtake_20hz.csv",
        "--map",
        "examples/highway-env.toml",
        "--out",
        out_file.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("601 frames"), "{out}");
    let html = std::fs::read_to_string(&out_file).unwrap();
    for band in ["approaching", "lane_change", "overtaking"] {
        assert!(
            html.contains(&format!("<g class=\"band\" data-explanation=\"{band}\">")),
            "{band}"
        );
    }
    assert!(
        html.contains("distance ego → other"),
        "the default figure plots the distance to the car explained"
    );
    assert!(html.contains("<td class=\"expectable\">expectable</td>"));
    let (code, _, err) = tscx(&[
        "report",
        "examples/overtaking.tsc",
        "--input",
        "tests/fixtures/overtaking-nominal.jsonl",
        "--out",
        out_file.to_str().unwrap(),
        "--plot",
        "ego.v,van.v",
    ]);
    assert_eq!(code, 0, "{err}");
    let html = std::fs::read_to_string(&out_file).unwrap();
    assert!(html.contains(">ego.v</text>") && html.contains(">van.v</text>"));
}

#[test]
fn output_that_cannot_be_written_is_an_error_or_a_quiet_end_never_a_panic() {
    use std::process::Stdio;
    let full = || {
        std::fs::OpenOptions::new()
            .write(true)
            .open("/dev/full")
            .expect("/dev/full")
    };
    let temp = |name: &str| crate::common::temp(name).to_string_lossy().into_owned();
    let (history, render, report, batch) = (
        temp("full-history.sqlite"),
        temp("full-render"),
        temp("full-report.html"),
        temp("full-batch.parquet"),
    );
    let nominal = "tests/fixtures/overtaking-nominal.jsonl";
    let (code, _, err) = tscx(&[
        "monitor",
        "builtin:overtaking",
        "--input",
        nominal,
        "--history",
        &history,
    ]);
    assert_eq!(code, 0, "{err}");
    // Every command, with arguments that make it write to standard output.
    let cases: Vec<Vec<&str>> = vec![
        vec!["check", "builtin:overtaking"],
        vec!["formulas", "builtin:overtaking"],
        vec!["monitor", "examples/overtaking.tsc", "--input", nominal],
        vec!["frames", "examples/overtaking.tsc", "--input", nominal],
        vec!["simulate", "--scenario", "overtaking", "--out", "-"],
        vec!["demo", "--headless"],
        vec!["render", "builtin:overtaking", "--out", &render],
        vec!["explain", "builtin:overtaking", "approaching"],
        vec![
            "report",
            "builtin:overtaking",
            "--input",
            nominal,
            "--out",
            &report,
        ],
        vec!["batch", "builtin:overtaking", nominal, "--out", &batch],
        vec!["history", &history, "summary"],
        vec!["history", &history, "drives", "--format", "csv"],
        vec!["library"],
        vec!["help"],
        vec!["help", "monitor"],
        vec!["monitor", "--help"],
        vec!["completions", "bash"],
        vec!["man"],
    ];
    // `tscx compile` writes a file and says so on standard error only.
    let plan = temp("full.tscp");
    let out = crate::common::command()
        .args(["compile", "builtin:overtaking", "--out", &plan])
        .stdout(full())
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(0));
    let (_, usage, _) = tscx(&["help"]);
    let commands: std::collections::BTreeSet<&str> = (usage.lines())
        .filter_map(|l| l.strip_prefix("  tscx ")?.split_whitespace().next())
        .collect();
    let tried: std::collections::BTreeSet<&str> =
        cases.iter().map(|c| c[0]).chain(["compile"]).collect();
    assert_eq!(tried, commands, "every command is tried");
    for args in &cases {
        // A full disk: exit 2, and the error says what could not be written.
        let out = crate::common::command()
            .args(args)
            .stdout(full())
            .stderr(Stdio::piped())
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        assert!(
            err.contains("cannot write") && !err.contains("panicked"),
            "{args:?}: {err}"
        );
        // A reader that goes away after the first line: a quiet end.
        let mut child = crate::common::command()
            .args(args)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        let mut first = String::new();
        std::io::BufRead::read_line(
            &mut std::io::BufReader::new(child.stdout.take().unwrap()),
            &mut first,
        )
        .unwrap();
        let out = child.wait_with_output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(0), "{args:?}: {err}");
        assert!(!err.contains("panicked"), "{args:?}: {err}");
    }
    // Standard error full: no panic, and the command's own result.
    let out = crate::common::command()
        .args([
            "simulate",
            "--scenario",
            "overtaking",
            "--out",
            &crate::common::temp("full.jsonl").to_string_lossy(),
        ])
        .stderr(full())
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(0));
    // `--out -` is standard output, not a file named `-`.
    let out = crate::common::command()
        .args([
            "simulate",
            "--scenario",
            "overtaking",
            "--duration",
            "1",
            "--out",
            "-",
        ])
        .output()
        .unwrap();
    assert_eq!(String::from_utf8_lossy(&out.stdout).lines().count(), 21);
    assert!(!crate::common::root().join("-").exists());
}

#[test]
fn the_library_lists_its_models_and_each_is_a_builtin_spec() {
    let (code, out, err) = tscx(&["library", "--format", "json"]);
    assert_eq!(code, 0, "{err}");
    let models: Vec<serde_json::Value> = out
        .lines()
        .map(|l| serde_json::from_str(l).expect("a JSON line"))
        .collect();
    assert!(models.len() >= 2, "{out}");
    for m in &models {
        let builtin = m["builtin"].as_str().expect("builtin");
        assert!(
            root().join(m["spec"].as_str().expect("spec")).exists(),
            "{m}"
        );
        let (code, out, err) = tscx(&["check", builtin, "--strict"]);
        assert_eq!(code, 0, "{builtin}: {err}");
        assert!(out.contains("analysis: no findings"), "{builtin}: {out}");
        let scenarios = m["scenarios"].as_array().expect("scenarios");
        assert!(!scenarios.is_empty());
        for s in scenarios {
            let outcomes = s["outcomes"].as_array().expect("outcomes");
            assert!(!outcomes.is_empty(), "{s}");
            // The demo, headless, gives every outcome the library declares.
            let name = s["name"].as_str().expect("name");
            let (debounce, hysteresis) = (s["debounce"].to_string(), s["hysteresis"].to_string());
            let (code, out, err) = tscx(&[
                "demo",
                "--headless",
                "--spec",
                builtin,
                "--scenario",
                name,
                "--debounce",
                &debounce,
                "--hysteresis",
                &hysteresis,
            ]);
            assert_eq!(code, 0, "{builtin} / {name}: {err}");
            for o in outcomes {
                let (kind, by) = (o["kind"].as_str().unwrap(), o["manoeuvre"].as_str());
                if let Some(by) = by.filter(|_| kind != "none") {
                    let line = format!("{kind}: {by}");
                    assert!(
                        out.contains(&line),
                        "{builtin} / {name}: no `{line}` in {out}"
                    );
                }
            }
        }
        // Its pictures, and the report of its first scenario's drive.
        let dir = crate::common::temp(&format!("library-{}", m["name"].as_str().unwrap()));
        let pictures = dir.join("pictures");
        let (code, _, err) = tscx(&["render", builtin, "--out", pictures.to_str().unwrap()]);
        assert_eq!(code, 0, "{builtin}: {err}");
        let explanations = std::fs::read_dir(&pictures)
            .unwrap()
            .filter(|e| {
                let n = e.as_ref().unwrap().file_name();
                n.to_string_lossy().starts_with("explanation-")
            })
            .count();
        assert!(explanations >= 1, "{builtin}: no explanation pictures");
        let first = scenarios[0]["name"].as_str().unwrap();
        let drive = dir.join("drive.jsonl");
        let report = dir.join("report.html");
        let (code, _, err) = tscx(&[
            "simulate",
            "--scenario",
            first,
            "--out",
            drive.to_str().unwrap(),
        ]);
        assert_eq!(code, 0, "{first}: {err}");
        let (code, _, err) = tscx(&[
            "report",
            builtin,
            "--input",
            drive.to_str().unwrap(),
            "--out",
            report.to_str().unwrap(),
        ]);
        assert_eq!(code, 0, "{builtin} / {first}: {err}");
        let html = std::fs::read_to_string(&report).unwrap();
        let shown = scenarios[0]["outcomes"][0]["explanation"].as_str().unwrap();
        assert!(
            html.contains(shown),
            "{builtin}: the report lacks `{shown}`"
        );
    }
    let (code, out, _) = tscx(&["library"]);
    assert_eq!(code, 0);
    assert!(
        out.contains("cut-in: a car changes into the AV's lane"),
        "{out}"
    );
    assert!(
        out.contains("scenario cut-in-swerve: cut_in unexpectable (swerve)"),
        "{out}"
    );
    let (code, _, err) = tscx(&["check", "builtin:cutin"]);
    assert_eq!(code, 2);
    assert!(err.contains("did you mean `cut-in`?"), "{err}");
}

#[test]
fn every_spoken_explanation_of_the_nominal_drive_ends_before_its_manoeuvre() {
    let has = std::process::Command::new("espeak-ng")
        .arg("--version")
        .output()
        .is_ok_and(|o| o.status.success());
    if !has {
        eprintln!("espeak-ng is not installed: the utterances are not timed here");
        return;
    }
    for lang in ["en", "de"] {
        let (code, out, err) = tscx(&["demo", "--headless", "--speak", "--lang", lang]);
        assert_eq!(code, 0, "{err}");
        let timed: Vec<&str> = out
            .lines()
            .filter(|l| l.contains("utterance ends"))
            .collect();
        assert_eq!(timed.len(), 4, "{out}");
        for l in timed {
            assert!(
                l.contains("heard before it") && !l.contains("NOT"),
                "{lang}: {l}"
            );
        }
    }
}

#[test]
fn a_mapping_s_label_names_the_object_for_a_passenger() {
    // The simulator's CSV, read through a mapping that labels the other car a truck.
    let dir = std::env::temp_dir().join(format!("tscx-label-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let csv = dir.join("drive.csv");
    let (code, _, err) = tscx(&[
        "simulate",
        "--scenario",
        "overtaking",
        "--out",
        csv.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    let text =
        std::fs::read_to_string(crate::common::root().join("examples/simulated.toml")).unwrap();
    let labelled = text.replace("[objects.van]\n", "[objects.van]\nlabel = \"truck\"\n");
    assert_ne!(text, labelled, "the mapping has an object `van`");
    let map = dir.join("labelled.toml");
    std::fs::write(&map, labelled).unwrap();
    let out = dir.join("report.html");
    let (code, _, err) = tscx(&[
        "report",
        "examples/overtaking.tsc",
        "--input",
        csv.to_str().unwrap(),
        "--map",
        map.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--for",
        "passenger",
    ]);
    assert_eq!(code, 0, "{err}");
    let html = std::fs::read_to_string(&out).unwrap();
    assert!(
        html.contains("pass the truck"),
        "the label names the van a truck"
    );
    assert!(!html.contains("pass the van"), "{html}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// Control characters that come with the data (a spec's line, a frame's field, a file's
/// name, a column of a CSV header) never reach a terminal raw: they cannot recolour it
/// or forge a line.
#[test]
fn control_characters_from_the_data_are_escaped_in_every_report() {
    let esc = "\u{1b}[31m";
    let temp = |name: &str| crate::common::temp(name).to_string_lossy().into_owned();
    let raw = |args: &[&str]| {
        let out = crate::common::command().args(args).output().unwrap();
        (
            String::from_utf8_lossy(&out.stdout).into_owned(),
            String::from_utf8_lossy(&out.stderr).into_owned(),
        )
    };
    // check: a spec whose line holds an escape.
    let spec = temp("escape.tsc");
    std::fs::write(
        &spec,
        format!("class Car {{ pos: vec2 }}\nego: Car\nrole {esc}x: Car\n"),
    )
    .unwrap();
    let (_, err) = raw(&["check", &spec]);
    assert!(err.contains("error"), "{err}");
    assert!(!err.contains('\u{1b}'), "{err:?}");
    // frames: a bad line whose field name holds one.
    let drive = temp("escape.jsonl");
    // JSON's own escape: the class's name, once read, holds the escape character.
    std::fs::write(&drive, "{\"t\": 0.0, \"ego\": \"ego\", \"objects\": [{\"id\": \"ego\", \"class\": \"\\u001b[31mCar\"}]}\n").unwrap();
    let (_, err) = raw(&["frames", "examples/overtaking.tsc", "--input", &drive]);
    assert!(err.contains("line 1"), "{err}");
    assert!(
        !err.contains('\u{1b}') && err.contains("\\u{1b}"),
        "{err:?}"
    );
    // A CSV whose header holds one, read through a mapping that needs another column.
    let csv = temp("escape.csv");
    std::fs::write(&csv, format!("t,{esc}\n0,1\n")).unwrap();
    let (_, err) = raw(&[
        "monitor",
        "examples/overtaking.tsc",
        "--input",
        &csv,
        "--map",
        "examples/highway-env.toml",
    ]);
    assert!(!err.contains('\u{1b}'), "{err:?}");
    // The history names a drive by its input's path, which may hold one.
    let named = temp(&format!("drive{esc}.jsonl"));
    std::fs::copy(
        crate::common::root().join("tests/fixtures/overtaking-nominal.jsonl"),
        &named,
    )
    .unwrap();
    let history = temp("escape.sqlite");
    let (_, err) = raw(&[
        "monitor",
        "examples/overtaking.tsc",
        "--input",
        &named,
        "--history",
        &history,
    ]);
    assert!(!err.contains('\u{1b}'), "{err:?}");
    for format in ["text", "csv"] {
        let (out, err) = raw(&["history", &history, "drives", "--format", format]);
        assert!(
            out.contains("drive\\u{1b}[31m.jsonl"),
            "{format}: {out}{err}"
        );
        assert!(!out.contains('\u{1b}'), "{format}: {out:?}");
    }
}

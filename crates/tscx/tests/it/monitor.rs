//! `tscx monitor` on the overtaking fixtures and on bad input, as a user runs it.

use std::io::{BufRead, BufReader, Write};
use std::path::PathBuf;
use std::process::{Command, Stdio};

use serde_json::Value;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// `tscx monitor` on the case study.
fn monitor(args: &[&str]) -> (i32, Vec<Value>, String) {
    monitor_file("examples/overtaking.tsc", args)
}

fn of_kind<'a>(events: &'a [Value], kind: &str) -> Vec<&'a Value> {
    events.iter().filter(|e| e["event"] == kind).collect()
}

fn entered(events: &[Value]) -> Vec<String> {
    of_kind(events, "enter")
        .iter()
        .map(|e| e["explanation"].as_str().unwrap().to_string())
        .collect()
}

fn outcome<'a>(events: &'a [Value], explanation: &str) -> &'a Value {
    of_kind(events, "outcome")
        .into_iter()
        .find(|e| e["explanation"] == explanation)
        .unwrap_or_else(|| panic!("no outcome for {explanation}: {events:#?}"))
}

fn fixture(name: &str) -> String {
    format!("tests/fixtures/{name}")
}

#[test]
fn nominal_overtaking_enters_the_four_phases_in_order_with_expectable_outcomes() {
    let (code, events, err) = monitor(&["--input", &fixture("overtaking-nominal.jsonl")]);
    assert_eq!(code, 0, "{err}");
    assert_eq!(
        entered(&events),
        ["approaching", "closing_gap", "lane_change", "overtaking"]
    );
    for e in ["approaching", "closing_gap", "lane_change", "overtaking"] {
        let o = outcome(&events, e);
        assert_eq!(o["kind"], "expectable", "{o}");
        // Every manoeuvre here starts after its context was entered: ante-hoc.
        assert!(o["lead_time"].as_f64().unwrap() > 0.0, "{o}");
    }
    assert_eq!(
        outcome(&events, "closing_gap")["manoeuvre"],
        "close_overtake"
    );
    assert_eq!(
        outcome(&events, "overtaking")["manoeuvre"],
        "overtake_return"
    );
    let enter = &of_kind(&events, "enter")[1];
    assert_eq!(
        enter["binding"],
        serde_json::json!({"other": "van", "lane": "road"})
    );
    assert_eq!(enter["context"], "S2");
    // Every event names its kind, time, explanation, context and binding.
    for e in &events {
        for k in ["event", "t", "explanation", "context", "binding"] {
            assert!(e.get(k).is_some(), "{k} missing in {e}");
        }
    }
    // After the van is passed, no context holds until the end: one uncovered stretch.
    assert_eq!(of_kind(&events, "uncovered").len(), 1);
}

#[test]
fn passing_on_the_right_is_unexpectable_for_the_active_explanation() {
    let (_, events, _) = monitor(&["--input", &fixture("overtaking-pass-right.jsonl")]);
    // closing_gap was active when ego left the road to the right.
    let o = outcome(&events, "closing_gap");
    assert_eq!(o["kind"], "unexpectable");
    assert_eq!(o["manoeuvre"], "close_pass_right");
}

#[test]
fn aborting_the_lane_change_is_unexpectable_for_lane_change() {
    let (_, events, _) = monitor(&["--input", &fixture("overtaking-abort.jsonl")]);
    let o = outcome(&events, "lane_change");
    assert_eq!(o["kind"], "unexpectable");
    assert_eq!(o["manoeuvre"], "change_abort");
    assert!(o["lead_time"].as_f64().unwrap() > 0.0);
}

#[test]
fn a_car_beside_ego_in_the_left_lane_prevents_closing_gap() {
    let (_, events, _) = monitor(&["--input", &fixture("overtaking-blocked.jsonl")]);
    // When is the truck in the left lane within 50 m of ego?
    let text = std::fs::read_to_string(root().join(fixture("overtaking-blocked.jsonl"))).unwrap();
    let mut blocked_until = 0.0;
    for line in text.lines() {
        let f: Value = serde_json::from_str(line).unwrap();
        let x = |id: &str| {
            f["objects"]
                .as_array()
                .unwrap()
                .iter()
                .find(|o| o["id"] == id)
                .unwrap()["pos"]["x"]
                .as_f64()
                .unwrap()
        };
        if (x("truck") - x("ego")).abs() <= 50.0 {
            blocked_until = f["t"].as_f64().unwrap();
        }
    }
    assert!(
        blocked_until > 5.0,
        "the fixture blocks the left lane for a while"
    );
    for e in of_kind(&events, "enter") {
        if e["explanation"] == "closing_gap" || e["explanation"] == "approaching" {
            assert!(
                e["t"].as_f64().unwrap() > blocked_until,
                "{e} while the left lane is occupied until {blocked_until}"
            );
        }
    }
    // Once the truck is gone the overtaking proceeds.
    assert!(entered(&events).contains(&"closing_gap".to_string()));
}

#[test]
fn noisy_data_flickers_without_debounce_and_hysteresis_and_not_with_the_recommended_values() {
    let input = fixture("overtaking-noisy.jsonl");
    let (_, raw, _) = monitor(&["--input", &input]);
    let names = entered(&raw);
    let repeated = |names: &[String]| {
        names
            .iter()
            .any(|n| names.iter().filter(|m| *m == n).count() > 1)
    };
    assert!(repeated(&names), "expected flicker: {names:?}");
    // The values the README recommends for noisy data.
    let (_, calm, _) = monitor(&[
        "--input",
        &input,
        "--debounce",
        "0.3",
        "--hysteresis",
        "0.5",
    ]);
    let names = entered(&calm);
    assert!(!repeated(&names), "flicker: {names:?}");
    assert_eq!(
        names,
        ["approaching", "closing_gap", "lane_change", "overtaking"]
    );
}

#[test]
fn the_highway_env_csv_goes_in_through_its_mapping() {
    let (code, events, err) = monitor(&[
        "--input",
        &fixture("highway_overtake_20hz.csv"),
        "--map",
        "examples/highway-env.toml",
    ]);
    assert_eq!(code, 0, "{err}");
    // The left indicator comes on at 32.8 m, before the gap falls to 25 m: straight from
    // approaching to the lane change.
    assert_eq!(
        entered(&events),
        ["approaching", "lane_change", "overtaking"]
    );
    let t = |i: usize| of_kind(&events, "enter")[i]["t"].as_f64().unwrap();
    assert_eq!((t(1), t(2)), (10.9, 13.35));
    assert_eq!(outcome(&events, "approaching")["kind"], "expectable");
    assert_eq!(outcome(&events, "lane_change")["kind"], "expectable");
    assert_eq!(
        outcome(&events, "overtaking")["manoeuvre"],
        "overtake_return"
    );
}

/// `tscx monitor SPEC ARGS…` on a file.
fn monitor_file(spec: &str, args: &[&str]) -> (i32, Vec<Value>, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_tscx"))
        .args(["monitor", spec, "--format", "jsonl"])
        .args(args)
        .current_dir(root())
        .output()
        .expect("tscx runs");
    let events = String::from_utf8_lossy(&out.stdout)
        .lines()
        .map(|l| serde_json::from_str(l).unwrap_or_else(|e| panic!("not JSON ({e}): {l}")))
        .collect();
    (
        out.status.code().unwrap_or(-1),
        events,
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn sumo_drives_of_the_library_road_models_give_their_contexts_and_outcomes() {
    // Traces tscx did not write: SUMO's own vehicles (its car following, lane changes,
    // opposite-direction overtaking, bluelight device and zebra crossings), steered
    // through TraCI where the situation needs it (tests/fixtures/sumo/make_library.py),
    // each read through its own mapping. Every outcome, in order, with the binding of
    // the first explanation entered.
    type Outcome = (&'static str, &'static str, &'static str);
    /// Model, trace, (role, object) of the first binding, the outcomes.
    type Case = (
        &'static str,
        &'static str,
        (&'static str, &'static str),
        &'static [Outcome],
    );
    let cases: [Case; 6] = [
        (
            "cut-in",
            "cut-in",
            ("other", "cutter"),
            &[("cut_in", "expectable", "open_gap")],
        ),
        (
            "merge",
            "merge",
            ("other", "merger"),
            &[("merging", "expectable", "let_in")],
        ),
        (
            "rescue-lane",
            "rescue-lane",
            ("ev", "ambulance"),
            &[("rescue_lane_middle", "expectable", "aside_right")],
        ),
        (
            "crossing",
            "crossing",
            ("walker", "walker"),
            &[("pedestrian_crossing", "expectable", "yield")],
        ),
        // SUMO lets the AV through once the pedestrian has left its lane, while it is
        // still on the road: what the model calls driving through.
        (
            "crossing",
            "crossing-drive",
            ("walker", "walker"),
            &[("pedestrian_crossing", "unexpectable", "drive_through")],
        ),
        (
            "rural-overtaking",
            "rural",
            ("oncoming", "truck"),
            &[
                ("oncoming_traffic", "expectable", "keep_behind"),
                ("free_to_pass", "expectable", "pass"),
            ],
        ),
    ];
    for (model, trace, binding, want) in cases {
        let (code, events, err) = monitor_file(
            &format!("builtin:{model}"),
            &[
                "--input",
                &fixture(&format!("sumo/sumo-{trace}.csv")),
                "--map",
                &fixture(&format!("sumo/sumo-{trace}.toml")),
            ],
        );
        assert_eq!(code, 0, "{trace}: {err}");
        assert_eq!(
            of_kind(&events, "enter")[0]["binding"][binding.0],
            binding.1,
            "{trace}"
        );
        let got: Vec<(String, String, String)> = of_kind(&events, "outcome")
            .iter()
            .map(|o| {
                let s = |k: &str| o[k].as_str().unwrap_or("").to_string();
                (s("explanation"), s("kind"), s("manoeuvre"))
            })
            .collect();
        let want: Vec<(String, String, String)> = want
            .iter()
            .map(|(e, k, m)| (e.to_string(), k.to_string(), m.to_string()))
            .collect();
        assert_eq!(got, want, "{trace}");
        for o in of_kind(&events, "outcome") {
            assert!(
                o["lead_time"].as_f64().is_some_and(|l| l > 0.0),
                "{trace}: {o}"
            );
        }
    }
}

#[test]
fn an_ais_trace_goes_in_through_the_own_ship_frame_of_its_mapping() {
    // Latitudes and longitudes, courses in degrees, speeds in knots, rates of turn in
    // degrees a minute: the head-on meeting and the own ship's turn to starboard.
    let (code, events, err) = monitor_file(
        "builtin:colreg",
        &[
            "--input",
            &fixture("ais/head-on.csv"),
            "--map",
            "examples/ais.toml",
        ],
    );
    assert_eq!(code, 0, "{err}");
    assert_eq!(entered(&events), ["head_on"]);
    let enter = &of_kind(&events, "enter")[0];
    assert_eq!(enter["binding"]["other"], "tanker");
    // 4,000 m apart closing at 16 m/s: within 3,000 m after 62.5 s; reports every 2 s.
    assert_eq!(enter["t"], 64.0);
    let o = outcome(&events, "head_on");
    assert_eq!(
        (&o["kind"], &o["manoeuvre"]),
        (&"expectable".into(), &"starboard_turn".into())
    );
    // The report at 80 s has a latitude off the globe: its positions are missing, the
    // verdicts unknown, and monitoring goes on.
    let unknown = of_kind(&events, "unknown");
    assert!(!unknown.is_empty(), "{events:#?}");
    assert_eq!(unknown[0]["t"], 80.0);
    let missing: Vec<&str> = unknown[0]["missing"]
        .as_array()
        .unwrap()
        .iter()
        .map(|m| m.as_str().unwrap())
        .collect();
    assert!(missing.contains(&"tanker.pos.y"), "{missing:?}");
    // A mapping with both a map and an own-ship frame, or a course the spec lacks, is
    // refused with its place.
    let text = std::fs::read_to_string(root().join("examples/ais.toml")).unwrap();
    let both = temp(
        "both.toml",
        format!("{text}\n[map]\nfile = \"x.xodr\"\n").as_bytes(),
    );
    let (code, _, err) = monitor_file(
        "builtin:colreg",
        &["--input", &fixture("ais/head-on.csv"), "--map", &both],
    );
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("either a [map] table"), "{err}");
    let heading = temp(
        "heading.toml",
        text.replace("course = \"course\"  ", "course = \"heading\" ")
            .as_bytes(),
    );
    let (code, _, err) = monitor_file(
        "builtin:colreg",
        &["--input", &fixture("ais/head-on.csv"), "--map", &heading],
    );
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("heading.toml:13:1")
            && err.contains("no class of the spec has a real attribute `heading`"),
        "{err}"
    );
}

fn temp(name: &str, content: &[u8]) -> String {
    let dir = std::env::temp_dir().join(format!("tscx-monitor-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join(name);
    std::fs::write(&p, content).unwrap();
    p.to_string_lossy().into_owned()
}

fn first_frame() -> String {
    std::fs::read_to_string(root().join(fixture("overtaking-nominal.jsonl")))
        .unwrap()
        .lines()
        .next()
        .unwrap()
        .to_string()
}

fn frame_at(t: f64) -> String {
    first_frame().replacen("\"t\":0.0", &format!("\"t\":{t}"), 1)
}

#[test]
fn every_kind_of_bad_frame_is_reported_and_monitoring_goes_on() {
    let lines = [
        frame_at(0.0),
        "{\"t\": 0.05, \"objects\": [".to_string(),
        frame_at(0.1),
        frame_at(0.05),
        frame_at(0.15).replacen("\"id\":\"van\"", "\"id\":\"ego\"", 1),
        frame_at(0.15).replacen("\"class\":\"DoubleLane\"", "\"class\":\"TripleLane\"", 1),
        frame_at(0.15).replacen("\"v\":27.0", "\"v\":\"fast\"", 1),
        frame_at(0.2),
        frame_at(0.2),
        "{\"t\": 0.25".to_string(),
    ];
    let path = temp("bad.jsonl", lines.join("\n").as_bytes());
    let (code, events, err) = monitor(&["--input", &path]);
    assert_eq!(code, 0, "{err}");
    let bad = of_kind(&events, "bad_frame");
    let got: Vec<(u64, &str, &str)> = bad
        .iter()
        .map(|e| {
            (
                e["line"].as_u64().unwrap(),
                e["field"].as_str().unwrap_or(""),
                e["message"].as_str().unwrap(),
            )
        })
        .collect();
    assert_eq!(got.len(), 7, "{got:#?}");
    assert_eq!(got[0].0, 2);
    assert!(got[0].2.contains("not valid JSON"), "{}", got[0].2);
    assert_eq!((got[1].0, got[1].1), (4, "t"));
    assert!(
        got[1].2.contains("time went backwards: 0.05 after 0.1"),
        "{}",
        got[1].2
    );
    assert_eq!((got[2].0, got[2].1), (5, "objects[1].id"));
    assert!(got[2].2.contains("duplicate object id `ego`"));
    assert_eq!((got[3].0, got[3].1), (6, "objects[2].class"));
    assert!(got[3].2.contains("unknown class `TripleLane`"));
    assert_eq!((got[4].0, got[4].1), (7, "objects[0].v"));
    assert_eq!((got[5].0, got[5].1), (9, "t"));
    assert!(got[5].2.contains("repeated time stamp"));
    // The truncated last line says so.
    assert_eq!(got[6].0, 10);
    assert!(got[6].2.contains("incomplete"), "{}", got[6].2);
    // The good frames around them were monitored: approaching was entered at 0.
    assert_eq!(entered(&events), ["approaching"]);
}

#[test]
fn an_empty_input_gives_no_events_and_no_error() {
    let path = temp("empty.jsonl", b"");
    let (code, events, err) = monitor(&["--input", &path]);
    assert_eq!(code, 0, "{err}");
    assert!(events.is_empty(), "{events:?}");
}

#[test]
fn an_enormous_line_is_refused_and_the_next_frame_is_read() {
    let mut content = format!(
        "{{\"t\": 0.0, \"objects\": [], \"pad\": \"{}\"}}\n",
        "x".repeat(3 << 20)
    )
    .into_bytes();
    content.extend_from_slice(frame_at(1.0).as_bytes());
    content.push(b'\n');
    let path = temp("huge.jsonl", &content);
    let (_, events, _) = monitor(&["--input", &path]);
    let bad = of_kind(&events, "bad_frame");
    assert_eq!(bad.len(), 1);
    assert!(bad[0]["message"]
        .as_str()
        .unwrap()
        .contains("longer than the limit of 1048576 bytes"));
    assert_eq!(entered(&events), ["approaching"]);
}

#[test]
fn missing_signals_make_contexts_unknown_and_are_named() {
    let f = frame_at(0.0).replacen("\"v\":27.0,", "", 1);
    let path = temp("missing.jsonl", format!("{f}\n").as_bytes());
    let (_, events, _) = monitor(&["--input", &path]);
    assert!(
        entered(&events).is_empty(),
        "no enter on unknown: {events:#?}"
    );
    let unknown = of_kind(&events, "unknown");
    assert!(!unknown.is_empty());
    assert!(
        unknown
            .iter()
            .any(|e| e["explanation"] == "approaching" && e["missing"][0] == "ego.v"),
        "{unknown:#?}"
    );
}

#[test]
fn a_csv_lacking_a_mapped_column_is_refused_at_start_up_naming_the_column() {
    let csv = std::fs::read_to_string(root().join(fixture("highway_overtake_20hz.csv"))).unwrap();
    let cut: String = csv
        .lines()
        .take(5)
        .map(|l| l.replacen("ego_v", "ego_speed", 1) + "\n")
        .collect();
    let path = temp("renamed.csv", cut.as_bytes());
    let (code, _, err) = monitor(&["--input", &path, "--map", "examples/highway-env.toml"]);
    assert_eq!(code, 2);
    assert!(
        err.contains("column `ego_v`, which the CSV does not have"),
        "{err}"
    );
    let (code, _, err) = monitor(&["--input", &path]);
    assert_eq!(code, 2);
    assert!(err.contains("CSV input needs --map"), "{err}");
}

#[test]
fn a_mapping_with_errors_names_file_line_and_column() {
    let map = temp("bad.toml", b"time = \"t\"\n[objects.ego]\nclass = \"Car\"\n[objects.ego.attributes]\nspeed = \"ego_v\"\n");
    let (code, _, err) = monitor(&[
        "--input",
        &fixture("highway_overtake_20hz.csv"),
        "--map",
        &map,
    ]);
    assert_eq!(code, 2);
    assert!(
        err.contains("bad.toml:5:1: object `ego`: class `Car` has no attribute `speed`"),
        "{err}"
    );
    let map = temp("syntax.toml", b"time = \n");
    let (code, _, err) = monitor(&[
        "--input",
        &fixture("highway_overtake_20hz.csv"),
        "--map",
        &map,
    ]);
    assert_eq!(code, 2);
    assert!(err.contains("syntax.toml:1:"), "{err}");
}

#[test]
fn stale_csv_signals_become_unknown() {
    // An empty cell holds the last value until it is older than stale_after (0.5 s).
    let csv = std::fs::read_to_string(root().join(fixture("highway_overtake_20hz.csv"))).unwrap();
    let mut out = String::new();
    for (i, l) in csv.lines().take(40).enumerate() {
        if i > 5 {
            // Blank ego_v (column 5) from the sixth data row on.
            let mut cells: Vec<&str> = l.split(',').collect();
            cells[4] = "";
            out.push_str(&cells.join(","));
        } else {
            out.push_str(l);
        }
        out.push('\n');
    }
    let path = temp("stale.csv", out.as_bytes());
    let (_, events, _) = monitor(&["--input", &path, "--map", "examples/highway-env.toml"]);
    let unknown = of_kind(&events, "unknown");
    let first = unknown
        .iter()
        .find(|e| e["explanation"] == "approaching")
        .expect("unknown after staleness");
    // Rows 6.. (t = 0.25 s on) hold the value; it is stale after 0.5 s more.
    let t = first["t"].as_f64().unwrap();
    assert!((0.75..=0.85).contains(&t), "{t}");
    assert_eq!(first["missing"][0], "ego.v");
}

#[test]
fn events_stream_out_as_frames_come_in() {
    let mut child = Command::new(env!("CARGO_BIN_EXE_tscx"))
        .args([
            "monitor",
            "examples/overtaking.tsc",
            "--input",
            "-",
            "--format",
            "jsonl",
        ])
        .current_dir(root())
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .spawn()
        .expect("spawn");
    let mut stdin = child.stdin.take().unwrap();
    let mut stdout = BufReader::new(child.stdout.take().unwrap());
    writeln!(stdin, "{}", frame_at(0.0)).unwrap();
    stdin.flush().unwrap();
    // The enter event arrives while stdin is still open.
    let mut line = String::new();
    stdout.read_line(&mut line).unwrap();
    let e: Value = serde_json::from_str(&line).unwrap();
    assert_eq!(e["event"], "enter");
    drop(stdin);
    let rest: Vec<String> = stdout.lines().map(|l| l.unwrap()).collect();
    assert!(child.wait().unwrap().success());
    assert!(rest.iter().all(|l| l.contains("\"outcome\"")), "{rest:?}");
}

#[test]
fn every_frame_and_stats() {
    let (_, events, _) = monitor(&[
        "--input",
        &fixture("overtaking-nominal.jsonl"),
        "--every-frame",
        "--stats",
    ]);
    let frames = of_kind(&events, "frame");
    assert_eq!(frames.len(), 441);
    let f = &frames[100]; // t = 5.0: closing the gap
    assert_eq!(f["verdicts"]["closing_gap"]["verdict"], "true");
    assert!(f["verdicts"]["closing_gap"]["robustness"].as_f64().unwrap() > 0.0);
    assert!(f["verdicts"]["approaching"]["robustness"].as_f64().unwrap() < 0.0);
    let stats = of_kind(&events, "stats");
    assert_eq!(stats.len(), 1);
    assert_eq!(stats[0]["frames"], 441);
    assert_eq!(stats[0]["events"]["enter"], 4);
    let share = stats[0]["uncovered_share"].as_f64().unwrap();
    assert!((0.35..0.45).contains(&share), "{share}");
    assert!(stats[0]["eval_ns"]["p99"].as_u64().unwrap() > 0);
}

/// `tscx monitor SPEC` on JSON Lines, with more options: (exit code, events, stderr).
fn monitor_spec(spec: &str, lines: &[String], args: &[&str]) -> (i32, Vec<Value>, String) {
    let input = temp(
        &format!(
            "drive-{}.jsonl",
            lines.len() + args.len() * 1000 + spec.len()
        ),
        lines.join("\n").as_bytes(),
    );
    let out = Command::new(env!("CARGO_BIN_EXE_tscx"))
        .args(["monitor", spec, "--format", "jsonl", "--input", &input])
        .args(args)
        .current_dir(root())
        .output()
        .expect("tscx runs");
    let events = String::from_utf8_lossy(&out.stdout)
        .lines()
        .map(|l| serde_json::from_str(l).unwrap_or_else(|e| panic!("not JSON ({e}): {l}")))
        .collect();
    (
        out.status.code().unwrap_or(-1),
        events,
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// The nominal drive's lines, each changed by `edit(frame number, line)`.
fn nominal_with(edit: impl Fn(usize, String) -> String) -> Vec<String> {
    std::fs::read_to_string(root().join(fixture("overtaking-nominal.jsonl")))
        .unwrap()
        .lines()
        .enumerate()
        .map(|(i, l)| edit(i, l.to_string()))
        .collect()
}

#[test]
fn a_frame_that_breaks_an_invariant_is_reported_and_its_verdicts_are_unknown() {
    // Frame 11 has ego driving backwards, frame 21 a road whose lines are out of order.
    let lines = nominal_with(|i, l| match i {
        10 => l.replacen("\"v\":27.0", "\"v\":-5.0", 1),
        20 => l.replacen("\"yM\":0.0", "\"yM\":-4.0", 1),
        _ => l,
    });
    assert!(lines[10].contains("-5.0") && lines[20].contains("-4.0"));
    let (code, events, err) = monitor_spec("examples/overtaking.tsc", &lines, &["--every-frame"]);
    assert_eq!(code, 0, "{err}");
    let invalid = of_kind(&events, "invalid_frame");
    assert_eq!(invalid.len(), 2, "{invalid:?}");
    assert_eq!(invalid[0]["object"], "ego");
    assert_eq!(invalid[0]["invariant"], "v ≥ 0");
    assert_eq!(invalid[0]["at"], "examples/overtaking.tsc:15:13");
    assert_eq!(invalid[0]["t"], 0.5);
    assert_eq!(invalid[1]["object"], "road");
    assert!(invalid[1]["invariant"]
        .as_str()
        .unwrap()
        .contains("yR < yM"));
    // That frame's verdicts are all unknown; the frames around it are decided.
    let frames = of_kind(&events, "frame");
    let verdicts = |k: usize| -> Vec<String> {
        let v = frames[k]["verdicts"].as_object().unwrap();
        v.values()
            .map(|x| x["verdict"].as_str().unwrap().to_string())
            .collect()
    };
    assert!(
        verdicts(10).iter().all(|v| v == "unknown"),
        "{:?}",
        verdicts(10)
    );
    assert!(verdicts(9).iter().all(|v| v != "unknown"));
    assert!(verdicts(11).iter().all(|v| v != "unknown"));
    assert_eq!(
        frames[10]["verdicts"]["approaching"]["robustness"],
        Value::Null
    );
    // An unknown frame is no ⊥, and it does not end the explanation: the drive goes on
    // as without the bad frames.
    assert!(of_kind(&events, "uncovered")
        .iter()
        .all(|e| e["t"].as_f64().unwrap() > 12.0));
    assert_eq!(
        entered(&events),
        ["approaching", "closing_gap", "lane_change", "overtaking"]
    );
    let unknown = of_kind(&events, "unknown");
    assert!(unknown
        .iter()
        .any(|e| e["reason"] == "the frame breaks a class invariant"));
}

/// A spec of booleans: `S` while `a`; the manoeuvre `m` is `b`, `n` is `c`.
const BOOLEANS: &str = "class Car { pos: vec2 [m]; v: real [m/s]; a, b, c: bool }
ego: Car
situation S { ego.a }
manoeuvre m = node { ego.b }
manoeuvre n = node { ego.c }
explanation e { context S  expectable m  unexpectable n }
";

fn boolean_frame(k: usize, a: bool, b: bool) -> String {
    format!(
        "{{\"t\":{:.2},\"ego\":\"ego\",\"objects\":[{{\"id\":\"ego\",\"class\":\"Car\",\"pos\":{{\"x\":0,\"y\":0}},\"v\":1,\"a\":{a},\"b\":{b},\"c\":false}}]}}",
        k as f64 * 0.05
    )
}

#[test]
fn a_manoeuvre_completed_one_frame_past_the_horizon_does_not_count() {
    let spec = temp("booleans.tsc", BOOLEANS.as_bytes());
    // Entered at 0, left at 0.05; the manoeuvre happens in frame `at` only.
    let drive = |at: usize| -> Vec<String> {
        (0..=at + 2)
            .map(|k| boolean_frame(k, k == 0, k == at))
            .collect()
    };
    // 10.05 s after the context was left, with the default horizon of 10 s: too late.
    let (code, events, err) = monitor_spec(&spec, &drive(202), &[]);
    assert_eq!(code, 0, "{err}");
    let o = outcome(&events, "e");
    assert_eq!(o["kind"], "none", "{o}");
    assert_eq!(o["t"], 10.1);
    // 10.00 s after: just in time.
    let (_, events, _) = monitor_spec(&spec, &drive(201), &[]);
    let o = outcome(&events, "e");
    assert_eq!(o["kind"], "expectable", "{o}");
    assert_eq!(o["onset"], 10.05);
}

#[test]
fn uncovered_means_no_context_holds_not_that_none_is_shown_or_known() {
    // With debounce, S1 holds from t = 0 but is shown only at 0.5: no ⊥ before.
    let (_, events, _) = monitor(&[
        "--input",
        &fixture("overtaking-nominal.jsonl"),
        "--debounce",
        "0.5",
    ]);
    assert_eq!(of_kind(&events, "enter")[0]["t"], 0.5);
    let unc = of_kind(&events, "uncovered");
    assert_eq!(unc.len(), 1, "{unc:?}");
    assert!(unc[0]["t"].as_f64().unwrap() > 12.0);
    // Without ego's speed nothing is known: uncovered_unknown, never ⊥.
    let lines = nominal_with(|i, l| {
        if i < 5 {
            l.replacen("\"v\":27.0,", "", 1)
        } else {
            l
        }
    });
    let (_, events, _) = monitor_spec("examples/overtaking.tsc", &lines, &[]);
    // Only S1 needs ego's speed here: the other contexts are false on other grounds.
    assert_eq!(events[0]["event"], "unknown", "{events:#?}");
    assert_eq!(events[1]["event"], "uncovered_unknown", "{events:#?}");
    assert_eq!(events[1]["t"], 0.0);
    assert_eq!(events[1]["unknown"], serde_json::json!(["approaching"]));
    assert!(of_kind(&events, "uncovered")
        .iter()
        .all(|e| e["t"].as_f64().unwrap() > 12.0));
    assert_eq!(of_kind(&events, "covered")[0]["t"], 0.25);
}

#[test]
fn an_entered_context_that_holds_for_another_car_rebinds() {
    // S1 holds for the van 45 m ahead; then the van is 20 m ahead (S2), while S1 goes on
    // holding for a truck 300 m ahead.
    let truck = ",{\"id\":\"truck\",\"class\":\"Car\",\"pos\":{\"x\":300.0,\"y\":-1.75},\"v\":20.0,\"indicators_left\":false,\"indicators_right\":false}]}";
    let lines: Vec<String> = nominal_with(|_, l| l.replacen("]}", truck, 1))
        .into_iter()
        .take(2)
        .enumerate()
        .map(|(i, l)| {
            let mut v: Value = serde_json::from_str(&l).unwrap();
            if i == 1 {
                assert_eq!(v["objects"][1]["id"], "van");
                v["objects"][1]["pos"]["x"] = 20.0.into();
            }
            v.to_string()
        })
        .collect();
    let (code, events, err) = monitor_spec("examples/overtaking.tsc", &lines, &[]);
    assert_eq!(code, 0, "{err}");
    assert_eq!(of_kind(&events, "enter")[0]["binding"]["other"], "van");
    let rebind = of_kind(&events, "rebind");
    assert_eq!(rebind.len(), 1, "{events:#?}");
    assert_eq!(rebind[0]["explanation"], "approaching");
    assert_eq!(rebind[0]["t"], 0.05);
    assert_eq!(rebind[0]["binding"]["other"], "truck");
    assert_eq!(rebind[0]["old_binding"]["other"], "van");
    // The truck alone fits now: no other binding, and the event says so.
    assert_eq!(rebind[0]["others"], 0, "{:?}", rebind[0]);
    // The outcome stays with the binding it was tracked for.
    let o = outcome(&events, "approaching");
    assert_eq!(o["binding"]["other"], "van");
    // A drive with one car never rebinds.
    let (_, events, _) = monitor(&["--input", &fixture("overtaking-nominal.jsonl")]);
    assert!(of_kind(&events, "rebind").is_empty());
}

#[test]
fn the_lead_time_runs_to_the_onset_not_to_a_first_node_the_context_implies() {
    let (_, events, _) = monitor(&["--input", &fixture("overtaking-pass-right.jsonl")]);
    // close_pass_right's first node (ego right of the dashed line, behind, faster) is
    // implied by S2: its onset is the first frame right of the road's edge.
    let o = outcome(&events, "closing_gap");
    let entry = of_kind(&events, "enter")[1]["t"].as_f64().unwrap();
    assert_eq!(o["match_start"].as_f64().unwrap(), entry, "{o}");
    let onset = o["onset"].as_f64().unwrap();
    assert!(onset > entry + 3.0, "{o}");
    assert!((o["lead_time"].as_f64().unwrap() - (onset - entry)).abs() < 1e-9);
    // approach_overtake's first node indicates left, which S1 forbids: onset = match start.
    let (_, events, _) = monitor(&["--input", &fixture("overtaking-nominal.jsonl")]);
    let o = outcome(&events, "approaching");
    assert_eq!(o["manoeuvre"], "approach_overtake");
    assert_eq!(o["onset"], o["match_start"]);
    assert_eq!(o["lead_time"], o["onset"]);
}

/// `tscx ARGS…` in the repository root: (exit code, stdout, stderr).
fn tscx_raw(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_tscx"))
        .args(args)
        .current_dir(root())
        .output()
        .expect("tscx runs");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

fn events_of(stdout: &str) -> Vec<Value> {
    stdout
        .lines()
        .map(|l| serde_json::from_str(l).unwrap_or_else(|e| panic!("not JSON ({e}): {l}")))
        .collect()
}

const SUMO_CSV: &str = "tests/fixtures/maps/sumo-overtake-curved-2.csv";
const SUMO_MAP: &str = "tests/fixtures/maps/sumo-curved.toml";

#[test]
fn a_sumo_overtaking_on_a_curved_map_gives_its_phases_in_order_all_expectable() {
    let (code, out, err) = tscx_raw(&[
        "monitor",
        "examples/overtaking.tsc",
        "--input",
        SUMO_CSV,
        "--map",
        SUMO_MAP,
        "--format",
        "jsonl",
    ]);
    assert_eq!(code, 0, "{err}");
    let events = events_of(&out);
    // SUMO changes lanes while the van is still more than 25 m ahead: no closing_gap,
    // as in the highway-env trace.
    assert_eq!(
        entered(&events),
        ["approaching", "lane_change", "overtaking"]
    );
    for e in ["approaching", "lane_change", "overtaking"] {
        assert_eq!(
            outcome(&events, e)["kind"],
            "expectable",
            "{e}: {events:#?}"
        );
    }
    assert!(
        of_kind(&events, "unknown").is_empty(),
        "every frame is on the road"
    );
}

#[test]
fn frames_show_road_coordinates_and_read_back_to_the_same_events() {
    let (code, out, err) = tscx_raw(&[
        "frames",
        "examples/overtaking.tsc",
        "--input",
        SUMO_CSV,
        "--map",
        SUMO_MAP,
    ]);
    assert_eq!(code, 0, "{err}");
    let frames: Vec<Value> = events_of(&out);
    assert_eq!(frames.len(), 1200);
    let obj = |f: &Value, id: &str| {
        f["objects"]
            .as_array()
            .unwrap()
            .iter()
            .find(|o| o["id"] == id)
            .unwrap()
            .clone()
    };
    // The map's lanes (SUMO's 3.2 m) at ego; ego in the right lane, the van ahead of it.
    let road = obj(&frames[0], "road");
    assert_eq!(
        (
            road["yR"].as_f64(),
            road["yM"].as_f64(),
            road["yL"].as_f64()
        ),
        (Some(-6.4), Some(-3.2), Some(0.0))
    );
    let (ego, van) = (obj(&frames[0], "ego"), obj(&frames[0], "van"));
    // Each car's place on the map: SUMO's single road, its right lane, s and t.
    assert_eq!(ego["odr"]["road"], "20");
    assert_eq!(ego["odr"]["lane"], -2);
    assert!(
        (ego["odr"]["s"].as_f64().unwrap() - 30.04).abs() < 0.01,
        "{ego}"
    );
    assert!(
        (van["pos"]["x"].as_f64().unwrap() - ego["pos"]["x"].as_f64().unwrap() - 120.18).abs()
            < 0.01
    );
    // Half way round the curve, x is s along the road, not the map's x.
    let late = obj(&frames[1100], "ego");
    let csv = std::fs::read_to_string(root().join(SUMO_CSV)).unwrap();
    let raw: Vec<&str> = csv.lines().nth(1101).unwrap().split(',').collect();
    let (mx, my): (f64, f64) = (raw[1].parse().unwrap(), raw[2].parse().unwrap());
    let s = late["pos"]["x"].as_f64().unwrap();
    assert!(
        s > mx.hypot(my) + 50.0,
        "s {s} along the curve, map point ({mx}, {my})"
    );
    // The frames are the frame contract: monitored as JSON Lines they give the events
    // of the CSV through its mapping.
    let path = temp("sumo-frames.jsonl", out.as_bytes());
    let (_, a, _) = tscx_raw(&[
        "monitor",
        "examples/overtaking.tsc",
        "--input",
        &path,
        "--format",
        "jsonl",
    ]);
    let (_, b, _) = tscx_raw(&[
        "monitor",
        "examples/overtaking.tsc",
        "--input",
        SUMO_CSV,
        "--map",
        SUMO_MAP,
        "--format",
        "jsonl",
    ]);
    assert_eq!(a, b);
}

#[test]
fn the_straight_drive_laid_on_a_curved_map_gives_the_same_events() {
    let net =
        tscx_map::load(&root().join("tests/fixtures/maps/curved-motorway-2.xodr")).expect("map");
    let text = std::fs::read_to_string(root().join(fixture("overtaking-nominal.jsonl"))).unwrap();
    // x along the road from s = 200 m, y onto SUMO's 3.2 m lanes: yR, yM, yL = −3.5, 0,
    // 3.5 become t = −6.4, −3.2, 0.
    // A position exactly on a lane line (ego at y = 0 = yM at 8.75 s) is moved 1 µm to
    // the right in both drives: the map's round trip is exact to nanometres, not to zero.
    let (mut lines, mut straight_lines) = (Vec::new(), Vec::new());
    for l in text.lines() {
        let mut v: Value = serde_json::from_str(l).unwrap();
        let mut w = v.clone();
        for (o, p) in v["objects"]
            .as_array_mut()
            .unwrap()
            .iter_mut()
            .zip(w["objects"].as_array_mut().unwrap())
        {
            if o.get("pos").is_some() {
                let (x, mut y) = (
                    o["pos"]["x"].as_f64().unwrap(),
                    o["pos"]["y"].as_f64().unwrap(),
                );
                if [-3.5, 0.0, 3.5].contains(&y) {
                    y -= 1e-6;
                    p["pos"]["y"] = y.into();
                }
                let (mx, my) = net.to_map(0, 200.0 + x, (y - 3.5) * 3.2 / 3.5);
                o["pos"] = serde_json::json!({"x": mx, "y": my});
            }
        }
        lines.push(v.to_string());
        straight_lines.push(w.to_string());
    }
    // The map's path is relative to the mapping file.
    let mapping = root().join("target/curved-map-only.toml");
    std::fs::create_dir_all(mapping.parent().unwrap()).unwrap();
    std::fs::write(
        &mapping,
        "[map]\nfile = \"../tests/fixtures/maps/curved-motorway-2.xodr\"\n",
    )
    .unwrap();
    let curved = temp("curved.jsonl", lines.join("\n").as_bytes());
    let (code, out, err) = tscx_raw(&[
        "monitor",
        "examples/overtaking.tsc",
        "--input",
        &curved,
        "--map",
        mapping.to_str().unwrap(),
        "--format",
        "jsonl",
    ]);
    assert_eq!(code, 0, "{err}");
    let straight_input = temp("straight.jsonl", straight_lines.join("\n").as_bytes());
    let straight = monitor(&["--input", &straight_input]).1;
    let key = |e: &Value| {
        (
            e["event"].clone(),
            e["t"].clone(),
            e["explanation"].clone(),
            e["manoeuvre"].clone(),
            e["kind"].clone(),
            e["lead_time"].clone(),
        )
    };
    let a: Vec<_> = events_of(&out).iter().map(key).collect();
    let b: Vec<_> = straight.iter().map(key).collect();
    assert_eq!(a, b);
    assert_eq!(
        entered(&events_of(&out)),
        ["approaching", "closing_gap", "lane_change", "overtaking"]
    );
}

#[test]
fn bad_maps_and_mappings_name_their_place() {
    let dir = root().join("target/map-tests");
    std::fs::create_dir_all(&dir).unwrap();
    let base = std::fs::read_to_string(root().join(SUMO_MAP)).unwrap();
    let abs_map = root().join("tests/fixtures/maps/curved-motorway-2.xodr");
    let with = |name: &str, text: String| {
        let p = dir.join(name);
        std::fs::write(&p, text).unwrap();
        p.to_string_lossy().into_owned()
    };
    let base = base.replace(
        "file = \"curved-motorway-2.xodr\"",
        &format!("file = {:?}", abs_map.to_string_lossy()),
    );
    // A lane the map does not have.
    let m = with(
        "lane.toml",
        base.replace("[map]\n", "[map]\nlanes = [-2, -7]\n"),
    );
    let (code, _, err) = tscx_raw(&[
        "monitor",
        "examples/overtaking.tsc",
        "--input",
        SUMO_CSV,
        "--map",
        &m,
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("lane.toml:8:") && err.contains("lane -7 is on no road"),
        "{err}"
    );
    // A lane listed twice.
    let m = with(
        "twice.toml",
        base.replace("[map]\n", "[map]\nlanes = [-2, -2]\n"),
    );
    let (code, _, err) = tscx_raw(&[
        "monitor",
        "examples/overtaking.tsc",
        "--input",
        SUMO_CSV,
        "--map",
        &m,
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("twice.toml:8:") && err.contains("lane -2 is listed twice"),
        "{err}"
    );
    // The road as the ego vehicle.
    let road_id = ["[objects.road]", "[objects.lane]"]
        .iter()
        .find(|h| base.contains(**h))
        .map(|h| h.trim_start_matches("[objects.").trim_end_matches(']'))
        .expect("the mapping declares its road object");
    let m = with(
        "ego-road.toml",
        base.replacen("ego = \"ego\"", &format!("ego = \"{road_id}\""), 1),
    );
    let (code, _, err) = tscx_raw(&[
        "monitor",
        "examples/overtaking.tsc",
        "--input",
        SUMO_CSV,
        "--map",
        &m,
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("ego-road.toml:") && err.contains("but the spec's ego is a Car"),
        "{err}"
    );
    // A map that does not parse, and one with a geometry tscx does not know.
    let broken = with(
        "broken.xodr",
        "<OpenDRIVE>\n<road id=\"1\" length=\"5\">\n<planView>\n".into(),
    );
    let m = with(
        "broken.toml",
        base.replace(
            &format!("{:?}", abs_map.to_string_lossy()),
            &format!("{broken:?}"),
        ),
    );
    let (code, _, err) = tscx_raw(&[
        "monitor",
        "examples/overtaking.tsc",
        "--input",
        SUMO_CSV,
        "--map",
        &m,
    ]);
    assert_eq!(code, 2);
    assert!(
        err.contains("broken.xodr:1:1: the XML: the root node was opened but never closed"),
        "{err}"
    );
    let odd = with(
        "odd.xodr",
        std::fs::read_to_string(&abs_map)
            .unwrap()
            .replacen("<line/>", "<bezier/>", 1),
    );
    let m = with(
        "odd.toml",
        base.replace(
            &format!("{:?}", abs_map.to_string_lossy()),
            &format!("{odd:?}"),
        ),
    );
    let (code, _, err) = tscx_raw(&[
        "monitor",
        "examples/overtaking.tsc",
        "--input",
        SUMO_CSV,
        "--map",
        &m,
    ]);
    assert_eq!(code, 2);
    assert!(
        err.contains("odd.xodr:")
            && err.contains("<bezier> of road `20`")
            && err.contains("not supported"),
        "{err}"
    );
    // A car far off the road: its position is missing, so the contexts that bind it
    // are unknown, not false.
    let csv = std::fs::read_to_string(root().join(SUMO_CSV)).unwrap();
    let mut rows: Vec<String> = csv.lines().map(str::to_string).collect();
    let cols: Vec<String> = rows[1].split(',').map(str::to_string).collect();
    let mut off = cols.clone();
    off[7] = "5000".into(); // van_x
    rows[1] = off.join(",");
    let input = with("off.csv", rows.join("\n"));
    let m = with("ok.toml", base.clone());
    let (code, out, err) = tscx_raw(&[
        "monitor",
        "examples/overtaking.tsc",
        "--input",
        &input,
        "--map",
        &m,
        "--format",
        "jsonl",
    ]);
    assert_eq!(code, 0, "{err}");
    let events = events_of(&out);
    assert_eq!(events[0]["event"], "unknown", "{events:#?}");
    assert!(
        events[0]["missing"]
            .as_array()
            .unwrap()
            .iter()
            .any(|m| m == "van.pos.x"),
        "{events:#?}"
    );
}

#[test]
fn a_command_refuses_an_option_it_does_not_use() {
    let (code, _, err) = tscx_raw(&["check", "examples/overtaking.tsc", "--png"]);
    assert_eq!(code, 2);
    assert!(
        err.contains("`tscx check` does not use --png; `tscx render` takes it"),
        "{err}"
    );
    let (code, _, err) = tscx_raw(&["demo", "--headless", "--png"]);
    assert_eq!(code, 2);
    assert!(err.contains("`tscx demo` does not use --png"), "{err}");
    // A replay is no simulation: the simulator's options are refused with it.
    let (code, _, err) = tscx_raw(&[
        "demo",
        "--headless",
        "--input",
        SUMO_CSV,
        "--map",
        SUMO_MAP,
        "--scenario",
        "abort",
    ]);
    assert_eq!(code, 2);
    assert!(err.contains("replays a recording"), "{err}");
    // demo --input --headless prints the monitor's events for the recording.
    let (code, replay, err) =
        tscx_raw(&["demo", "--headless", "--input", SUMO_CSV, "--map", SUMO_MAP]);
    assert_eq!(code, 0, "{err}");
    let (_, monitored, _) = tscx_raw(&[
        "monitor",
        "examples/overtaking.tsc",
        "--input",
        SUMO_CSV,
        "--map",
        SUMO_MAP,
        "--format",
        "text",
    ]);
    assert_eq!(replay, monitored);
    let (code, out, err) = tscx_raw(&[
        "check",
        "tests/fixtures/paper-as-printed.tsc",
        "--overlap-objects",
        "1",
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("analysis:"), "{out}");
}

#[test]
fn a_drive_on_the_three_lane_map_fills_four_lane_lines_and_passes_on_the_left() {
    let map = root().join("tests/fixtures/maps/three-lane-motorway.xodr");
    let net = tscx_map::load(&map).expect("map");
    let mapping = root().join("target/three-lane-map.toml");
    std::fs::create_dir_all(mapping.parent().unwrap()).unwrap();
    std::fs::write(
        &mapping,
        "[map]\nfile = \"../tests/fixtures/maps/three-lane-motorway.xodr\"\n",
    )
    .unwrap();
    // Ego in the middle lane closes in on a truck, indicates left, moves to the left lane
    // and passes it; positions in the map's frame.
    let mut lines = Vec::new();
    for k in 0..=200 {
        let t = k as f64 * 0.05;
        let lat = -5.25 + 3.5 * ((t - 1.0) / 2.0).clamp(0.0, 1.0);
        let car = |id: &str, s: f64, lat: f64, v: f64, left: bool| {
            let (x, y) = net.to_map(0, s, lat);
            serde_json::json!({"id": id, "class": "Car", "pos": {"x": x, "y": y}, "v": v, "indicators_left": left, "indicators_right": false})
        };
        let frame = serde_json::json!({"t": t, "ego": "ego", "objects": [
            car("ego", 100.0 + 30.0 * t, lat, 30.0, (1.0..3.0).contains(&t)),
            car("truck", 130.0 + 20.0 * t, -5.25, 20.0, false),
            {"id": "road", "class": "TripleLane"}
        ]});
        lines.push(frame.to_string());
    }
    let input = temp("three-lane.jsonl", lines.join("\n").as_bytes());
    let mapping = mapping.to_string_lossy().into_owned();
    let (code, out, err) = tscx_raw(&[
        "frames",
        "examples/three-lane.tsc",
        "--input",
        &input,
        "--map",
        &mapping,
    ]);
    assert_eq!(code, 0, "{err}");
    let first: Value = serde_json::from_str(out.lines().next().unwrap()).unwrap();
    let road = first["objects"]
        .as_array()
        .unwrap()
        .iter()
        .find(|o| o["id"] == "road")
        .unwrap()
        .clone();
    let lines_at: Vec<f64> = ["y0", "y1", "y2", "y3"]
        .iter()
        .map(|k| road[*k].as_f64().unwrap())
        .collect();
    for (got, want) in lines_at.iter().zip([-10.5, -7.0, -3.5, 0.0]) {
        assert!((got - want).abs() < 1e-6, "{lines_at:?}");
    }
    let (code, out, err) = tscx_raw(&[
        "monitor",
        "examples/three-lane.tsc",
        "--input",
        &input,
        "--map",
        &mapping,
        "--format",
        "jsonl",
    ]);
    assert_eq!(code, 0, "{err}");
    let events = events_of(&out);
    assert_eq!(entered(&events)[0], "overtake_from_middle");
    let o = outcome(&events, "overtake_from_middle");
    assert_eq!(
        (o["kind"].as_str(), o["manoeuvre"].as_str()),
        (Some("expectable"), Some("pass_left")),
        "{events:#?}"
    );
}

#[test]
fn a_yaw_in_the_map_frame_becomes_the_heading_relative_to_the_road() {
    let dir = root().join("target/map-tests");
    std::fs::create_dir_all(&dir).unwrap();
    let spec = dir.join("yaw.tsc");
    std::fs::write(
        &spec,
        "class Car { pos: vec2 [m]; v: real [m/s]; yaw: real }
class DoubleLane { yR, yM, yL: real [m]; lane right = yR .. yM; lane left = yM .. yL; invariant yR < yM < yL }
ego: Car
role other: Car
role lane: DoubleLane
situation S { ego in lane right }
manoeuvre m = node { ego in lane left }
manoeuvre n = node { ego.pos.y < lane.yR }
explanation e { context S  expectable m  unexpectable n }
",
    )
    .unwrap();
    let mapping = std::fs::read_to_string(root().join(SUMO_MAP))
        .unwrap()
        .replace(
            "file = \"curved-motorway-2.xodr\"",
            &format!(
                "file = {:?}\nyaw = \"yaw\"",
                root()
                    .join("tests/fixtures/maps/curved-motorway-2.xodr")
                    .to_string_lossy()
            ),
        )
        .replace(
            "indicators_left = \"ego_ind_left\"\nindicators_right = \"ego_ind_right\"",
            "yaw = \"ego_yaw\"",
        )
        .replace(
            "indicators_left = \"van_ind_left\"\nindicators_right = \"van_ind_right\"",
            "yaw = \"van_yaw\"",
        );
    let m = dir.join("yaw.toml");
    std::fs::write(&m, mapping).unwrap();
    let (code, out, err) = tscx_raw(&[
        "frames",
        spec.to_str().unwrap(),
        "--input",
        SUMO_CSV,
        "--map",
        m.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    let csv = std::fs::read_to_string(root().join(SUMO_CSV)).unwrap();
    // Round the curves the map-frame yaw turns by more than a right angle; relative to
    // the road it stays small, except while changing lanes.
    let map_yaws: Vec<f64> = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').nth(4).unwrap().parse().unwrap())
        .collect();
    let spread = map_yaws.iter().cloned().fold(f64::NEG_INFINITY, f64::max)
        - map_yaws.iter().cloned().fold(f64::INFINITY, f64::min);
    assert!(spread > 1.5, "{spread}");
    let mut worst: f64 = 0.0;
    for l in out.lines() {
        let f: Value = serde_json::from_str(l).unwrap();
        let ego = f["objects"]
            .as_array()
            .unwrap()
            .iter()
            .find(|o| o["id"] == "ego")
            .unwrap()
            .clone();
        worst = worst.max(ego["yaw"].as_f64().unwrap().abs());
    }
    assert!(
        worst < 0.2,
        "ego's heading relative to the road reached {worst} rad"
    );
}

#[test]
fn the_report_of_a_drive_on_a_map_draws_the_map_and_the_path() {
    let out = temp("map-report.html", b"");
    let (code, _, err) = tscx_raw(&[
        "report",
        "examples/overtaking.tsc",
        "--input",
        SUMO_CSV,
        "--map",
        SUMO_MAP,
        "--out",
        &out,
    ]);
    assert_eq!(code, 0, "{err}");
    let html = std::fs::read_to_string(&out).unwrap();
    assert!(html.contains("The drive on the map"));
    // Two edges and the dashed line of the two-lane carriageway, ego's path, and a dot
    // for each of the three explanations entered.
    assert_eq!(html.matches("class=\"lane-line\"").count(), 3);
    assert_eq!(html.matches("class=\"ego-path\"").count(), 1);
    assert_eq!(html.matches("class=\"enter\"").count(), 3);
    // Without a map, no plan.
    let out = temp("plain-report.html", b"");
    let (code, _, err) = tscx_raw(&[
        "report",
        "examples/overtaking.tsc",
        "--input",
        &fixture("overtaking-nominal.jsonl"),
        "--out",
        &out,
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(!std::fs::read_to_string(&out)
        .unwrap()
        .contains("The drive on the map"));
}

#[test]
fn a_byte_order_mark_is_no_part_of_the_first_line_and_control_characters_never_reach_a_terminal() {
    // JSON Lines and a CSV header with a UTF-8 byte-order mark: frame 1 is read.
    let lines = nominal_with(|_, l| l);
    let mut bom = b"\xEF\xBB\xBF".to_vec();
    bom.extend(lines[..3].join("\n").as_bytes());
    let input = temp("bom.jsonl", &bom);
    let (code, out, err) = tscx_raw(&[
        "monitor",
        "examples/overtaking.tsc",
        "--input",
        &input,
        "--format",
        "jsonl",
    ]);
    assert_eq!(code, 0, "{err}");
    let events = events_of(&out);
    assert!(of_kind(&events, "bad_frame").is_empty(), "{events:#?}");
    assert_eq!(of_kind(&events, "enter")[0]["t"], 0.0);
    let csv =
        std::fs::read_to_string(root().join("tests/fixtures/highway_overtake_20hz.csv")).unwrap();
    let mut bom = b"\xEF\xBB\xBF".to_vec();
    bom.extend(csv.as_bytes());
    let input = temp("bom.csv", &bom);
    let (code, with_bom, err) = tscx_raw(&[
        "monitor",
        "examples/overtaking.tsc",
        "--input",
        &input,
        "--map",
        "examples/highway-env.toml",
        "--format",
        "jsonl",
    ]);
    assert_eq!(code, 0, "{err}");
    let (_, without, _) = tscx_raw(&[
        "monitor",
        "examples/overtaking.tsc",
        "--input",
        "tests/fixtures/highway_overtake_20hz.csv",
        "--map",
        "examples/highway-env.toml",
        "--format",
        "jsonl",
    ]);
    assert_eq!(with_bom, without);
    // An id with ESC, CR and LF: escaped in text, so it neither recolours the terminal
    // nor forges a line; JSON keeps it as it is.
    let forged = nominal_with(|_, l| {
        l.replace(
            "\"id\":\"van\"",
            "\"id\":\"v\\u001b[31m\\r\\n  9.99  enter FAKE\"",
        )
    });
    let input = temp("forged.jsonl", forged[..3].join("\n").as_bytes());
    let (code, text, err) = tscx_raw(&[
        "monitor",
        "examples/overtaking.tsc",
        "--input",
        &input,
        "--format",
        "text",
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(!text.contains('\u{1b}') && !text.contains('\r'), "{text:?}");
    assert_eq!(text.lines().count(), 2, "{text}");
    assert!(
        text.contains("other=v\\u{1b}[31m\\u{d}\\u{a}  9.99  enter FAKE"),
        "{text}"
    );
    let (_, json, _) = tscx_raw(&[
        "monitor",
        "examples/overtaking.tsc",
        "--input",
        &input,
        "--format",
        "jsonl",
    ]);
    assert_eq!(
        events_of(&json)[0]["binding"]["other"],
        "v\u{1b}[31m\r\n  9.99  enter FAKE"
    );
}

#[test]
fn a_frame_without_the_road_is_unknown_not_a_reason_to_leave() {
    // Frame 100 (within approaching) lacks the road object.
    let lines = nominal_with(|i, l| {
        if i != 100 {
            return l;
        }
        let mut v: Value = serde_json::from_str(&l).expect("a frame");
        if let Some(objects) = v["objects"].as_array_mut() {
            objects.retain(|o| o["class"] != "DoubleLane");
        }
        v.to_string()
    });
    assert!(!lines[100].contains("DoubleLane"));
    let (code, base, err) = monitor_spec("examples/overtaking.tsc", &nominal_with(|_, l| l), &[]);
    assert_eq!(code, 0, "{err}");
    let (code, events, err) = monitor_spec("examples/overtaking.tsc", &lines, &[]);
    assert_eq!(code, 0, "{err}");
    // No leave, no uncovered stretch, no re-entry, no spurious outcome: the one frame is
    // reported unknown and the drive's events are those of the intact drive.
    let kinds = |ev: &[Value], k: &str| of_kind(ev, k).len();
    for k in ["enter", "leave", "uncovered", "outcome"] {
        assert_eq!(kinds(&events, k), kinds(&base, k), "{k}");
    }
    assert_eq!(
        outcome(&events, "approaching")["lead_time"],
        outcome(&base, "approaching")["lead_time"]
    );
    let unknown = of_kind(&events, "unknown");
    assert!(
        unknown.iter().any(|e| e["t"] == serde_json::json!(5.0)),
        "an unknown event at the frame without the road: {unknown:?}"
    );
}

#[test]
fn one_wild_time_stamp_is_one_bad_frame_and_a_real_pause_resumes() {
    let base = nominal_with(|_, l| l);
    let (_, want, _) = monitor_spec("examples/overtaking.tsc", &base, &[]);
    // Frame 50 stamped 1e12: refused, and the clock stays.
    let wild = nominal_with(|i, l| {
        if i == 50 {
            l.replacen("\"t\":2.5,", "\"t\":1000000000000.0,", 1)
        } else {
            l
        }
    });
    assert!(wild[50].contains("1000000000000"));
    let (code, events, err) = monitor_spec("examples/overtaking.tsc", &wild, &[]);
    assert_eq!(code, 0, "{err}");
    let bad = of_kind(&events, "bad_frame");
    assert_eq!(bad.len(), 1, "{bad:?}");
    assert_eq!(bad[0]["line"], 51);
    assert!(
        bad[0]["message"]
            .as_str()
            .unwrap_or("")
            .contains("--max-gap"),
        "{}",
        bad[0]
    );
    for k in ["enter", "leave", "outcome", "uncovered"] {
        assert_eq!(of_kind(&events, k).len(), of_kind(&want, k).len(), "{k}");
    }
    // The recording paused for a minute after frame 200: the first frame after the
    // pause is held back, the next confirms it, and the drive goes on from there.
    let shift = |i: usize, l: String| -> String {
        if i <= 200 {
            return l;
        }
        let mut v: Value = serde_json::from_str(&l).expect("a frame");
        v["t"] = serde_json::json!(v["t"].as_f64().unwrap_or(0.0) + 60.0);
        v.to_string()
    };
    let paused = nominal_with(shift);
    let (_, events, _) = monitor_spec("examples/overtaking.tsc", &paused, &[]);
    assert_eq!(of_kind(&events, "bad_frame").len(), 1);
    assert_eq!(
        of_kind(&events, "enter").len(),
        of_kind(&want, "enter").len()
    );
    // Asked to, the monitor takes any gap.
    let (_, events, _) = monitor_spec("examples/overtaking.tsc", &paused, &["--max-gap", "none"]);
    assert!(of_kind(&events, "bad_frame").is_empty());
    let (code, _, err) = monitor_spec("examples/overtaking.tsc", &paused, &["--max-gap", "-1"]);
    assert_eq!(code, 2);
    assert!(err.contains("--max-gap takes a positive number"), "{err}");
}

#[test]
fn a_scale_that_takes_a_value_beyond_a_number_gives_bad_frames_not_infinity() {
    let mapping = std::fs::read_to_string(root().join("examples/highway-env.toml")).unwrap();
    let huge = mapping.replacen(
        r#"v = { column = "ego_v", unit = "m/s" }"#,
        r#"v = { column = "ego_v", unit = "m/s", scale = 1e308 }"#,
        1,
    );
    assert_ne!(huge, mapping);
    let dir = root().join("target/map-tests");
    std::fs::create_dir_all(&dir).unwrap();
    let m = dir.join("huge-scale.toml");
    std::fs::write(&m, huge).unwrap();
    let (code, out, err) = tscx_raw(&[
        "monitor",
        "examples/overtaking.tsc",
        "--input",
        "tests/fixtures/highway_overtake_20hz.csv",
        "--map",
        &m.to_string_lossy(),
    ]);
    assert_eq!(code, 0, "{err}");
    let bad: Vec<serde_json::Value> = (out.lines())
        .map(|l| serde_json::from_str(l).unwrap())
        .filter(|e: &serde_json::Value| e["event"] == "bad_frame")
        .collect();
    assert!(!bad.is_empty(), "{out}");
    assert_eq!(bad[0]["field"], "ego_v");
    assert!(bad[0]["message"]
        .as_str()
        .unwrap()
        .contains("beyond what a number holds"));
    assert!(!out.contains("inf"), "no infinite value reaches an event");
}

#[test]
fn a_mapping_without_an_object_for_a_role_is_refused_at_start() {
    let mapping = std::fs::read_to_string(root().join("examples/highway-env.toml")).unwrap();
    let start = mapping.find("[objects.road]").expect("the road object");
    let without = &mapping[..start];
    let dir = root().join("target/map-tests");
    std::fs::create_dir_all(&dir).unwrap();
    let m = dir.join("no-road.toml");
    std::fs::write(&m, without).unwrap();
    let (code, out, err) = tscx_raw(&[
        "monitor",
        "examples/overtaking.tsc",
        "--input",
        "tests/fixtures/highway_overtake_20hz.csv",
        "--map",
        &m.to_string_lossy(),
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(out.is_empty(), "{out}");
    assert!(
        err.contains("no-road.toml")
            && err.contains("role `lane` is a DoubleLane, and the mapping declares no DoubleLane"),
        "{err}"
    );
}

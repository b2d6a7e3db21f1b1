//! ROS 2 bags through the command line: the simulator's bags give the same events as its
//! JSON Lines, a bag written by an independent implementation (PyPI's mcap and
//! mcap-ros2-support, `tests/fixtures/ros2/make_bag.py`) gives the events of the same
//! trace read as CSV, and damaged bags are errors that keep what was already printed.

use crate::common::tscx;

use serde_json::Value;

fn temp(name: &str) -> String {
    crate::common::temp(name).to_string_lossy().into_owned()
}

fn events(out: &str) -> Vec<Value> {
    out.lines()
        .map(|l| serde_json::from_str(l).unwrap_or_else(|e| panic!("{e}: {l}")))
        .collect()
}

#[test]
fn sim_to_bag_to_monitor_equals_sim_to_jsonl_to_monitor_event_for_event() {
    for scenario in ["overtaking", "overtake-right", "abort", "blocked", "noisy"] {
        let bag = temp(&format!("{scenario}.mcap"));
        let jsonl = temp(&format!("{scenario}.jsonl"));
        for out in [&bag, &jsonl] {
            let (code, _, err) = tscx(&["simulate", "--scenario", scenario, "--out", out]);
            assert_eq!(code, 0, "{err}");
        }
        let spec = "examples/overtaking.tsc";
        let (c1, from_bag, e1) = tscx(&[
            "monitor",
            spec,
            "--input",
            &bag,
            "--map",
            "examples/carla.toml",
            "--format",
            "jsonl",
        ]);
        let (c2, from_jsonl, e2) = tscx(&["monitor", spec, "--input", &jsonl, "--format", "jsonl"]);
        assert_eq!((c1, c2), (0, 0), "{e1}{e2}");
        let (a, b) = (events(&from_bag), events(&from_jsonl));
        assert!(a.len() >= 4, "{scenario}: {from_bag}");
        assert_eq!(a, b, "{scenario}");
    }
}

#[test]
fn a_bag_from_an_independent_writer_gives_the_events_of_the_same_trace_as_csv() {
    let spec = "examples/overtaking.tsc";
    let (c1, from_bag, e1) = tscx(&[
        "monitor",
        spec,
        "--input",
        "tests/fixtures/ros2/highway_overtake.mcap",
        "--map",
        "tests/fixtures/ros2/highway-env.toml",
        "--format",
        "jsonl",
    ]);
    let (c2, from_csv, e2) = tscx(&[
        "monitor",
        spec,
        "--input",
        "tests/fixtures/highway_overtake_20hz.csv",
        "--map",
        "examples/highway-env.toml",
        "--format",
        "jsonl",
    ]);
    assert_eq!((c1, c2), (0, 0), "{e1}{e2}");
    let ev = events(&from_bag);
    assert_eq!(ev, events(&from_csv));
    let entered: Vec<(&str, f64)> = ev
        .iter()
        .filter(|e| e["event"] == "enter")
        .map(|e| {
            (
                e["explanation"].as_str().unwrap_or(""),
                e["t"].as_f64().unwrap_or(-1.0),
            )
        })
        .collect();
    assert_eq!(
        entered,
        vec![
            ("approaching", 0.0),
            ("lane_change", 10.9),
            ("overtaking", 13.35)
        ]
    );
    let outcomes: Vec<&str> = ev
        .iter()
        .filter(|e| e["event"] == "outcome")
        .map(|e| e["kind"].as_str().unwrap_or(""))
        .collect();
    assert_eq!(outcomes, vec!["expectable"; 3]);
    // The bindings carry the names the mapping gave the actor ids.
    assert!(ev
        .iter()
        .filter(|e| e["event"] == "enter")
        .all(|e| e["binding"]["other"] == "other"));
}

#[test]
fn report_takes_a_bag() {
    let out = temp("bag-report.html");
    let (code, _, err) = tscx(&[
        "report",
        "examples/overtaking.tsc",
        "--input",
        "tests/fixtures/ros2/highway_overtake.mcap",
        "--map",
        "tests/fixtures/ros2/highway-env.toml",
        "--out",
        &out,
    ]);
    assert_eq!(code, 0, "{err}");
    let html = std::fs::read_to_string(&out).expect("report");
    assert!(
        html.contains("lane_change") && html.contains("<svg"),
        "report content"
    );
}

#[test]
fn bags_need_a_mapping_and_damaged_bags_keep_what_was_printed() {
    let (code, _, err) = tscx(&[
        "monitor",
        "examples/overtaking.tsc",
        "--input",
        "tests/fixtures/ros2/highway_overtake.mcap",
    ]);
    assert_eq!(code, 2);
    assert!(err.contains("--map") && err.contains("carla.toml"), "{err}");

    // The sim's bag cut in half: the events of the first half, then an error.
    let bag = temp("cut-source.mcap");
    let (code, _, err) = tscx(&["simulate", "--scenario", "overtaking", "--out", &bag]);
    assert_eq!(code, 0, "{err}");
    let bytes = std::fs::read(&bag).expect("bag");
    let cut = temp("cut.mcap");
    std::fs::write(&cut, &bytes[..bytes.len() * 2 / 3]).expect("write");
    let (code, out, err) = tscx(&[
        "monitor",
        "examples/overtaking.tsc",
        "--input",
        &cut,
        "--map",
        "examples/carla.toml",
        "--format",
        "jsonl",
    ]);
    assert_eq!(code, 2, "{out}{err}");
    assert!(err.contains("cut.mcap"), "{err}");
    let ev = events(&out);
    assert!(
        ev.iter().any(|e| e["event"] == "enter"),
        "events before the damage are kept: {out}"
    );
}

#[test]
fn a_topic_that_goes_quiet_makes_the_verdicts_that_need_it_unknown() {
    use tscx_ros2::carla;
    // The simulator's first 10 s as a bag whose light state stops after 2 s: its limit in
    // carla.toml is 1 s, so from 3 s on ego's indicators are missing.
    let sc = tscx_sim::BUILTIN
        .iter()
        .find(|(n, _)| *n == "overtaking")
        .expect("scenario");
    let mut scenario = tscx_sim::Scenario::parse(sc.0, sc.1).expect("parses");
    scenario.duration = 10.0;
    let frames = tscx_sim::run(&scenario, None);
    let path = temp("quiet-lights.mcap");
    let mut w = tscx_ros2::BagWriter::create(std::path::Path::new(&path)).expect("bag");
    let schemas = carla::TOPICS.map(|(_, ty)| carla::schema(ty));
    for (topic, ty) in carla::TOPICS {
        w.topic(topic, ty, &carla::schema_text(ty).expect("schema"))
            .expect("topic");
    }
    let mut names = std::collections::BTreeMap::new();
    names.insert("1".to_string(), "van".to_string());
    w.names(&names).expect("names");
    for f in &frames {
        let ns = (f.t * 1e9).round() as u64;
        let m = carla::messages(&schemas, f, ns, &|_| 1);
        w.write(carla::ODOMETRY, ns, &m.odometry).expect("write");
        w.write(carla::OBJECTS, ns, &m.objects).expect("write");
        if f.t <= 2.0 {
            w.write(carla::LIGHTS, ns, &m.lights).expect("write");
        }
    }
    w.finish().expect("finish");
    let (code, out, err) = tscx(&[
        "monitor",
        "examples/overtaking.tsc",
        "--input",
        &path,
        "--map",
        "examples/carla.toml",
        "--format",
        "jsonl",
    ]);
    assert_eq!(code, 0, "{err}");
    let ev = events(&out);
    let unknown: Vec<&Value> = ev.iter().filter(|e| e["event"] == "unknown").collect();
    assert!(!unknown.is_empty(), "{out}");
    let first = unknown[0];
    let t = first["t"].as_f64().unwrap_or(0.0);
    assert!(
        (3.0..3.2).contains(&t),
        "unknown from just after 3 s, not at {t}"
    );
    assert!(
        first["missing"].to_string().contains("indicators_left"),
        "{first}"
    );
    // Until then the approach was recognised as usual.
    assert!(ev
        .iter()
        .any(|e| e["event"] == "enter" && e["explanation"] == "approaching" && e["t"] == 0.0));
}

#[test]
fn a_map_frame_bag_on_a_curved_town_gives_the_events_of_the_road_frame_drive() {
    // The simulator's nominal drive laid on SUMO's curved motorway (3.2 m lanes), written
    // as the CARLA bridge would publish it in the town's map frame.
    let root = crate::common::root();
    let map = root.join("tests/fixtures/maps/curved-motorway-2.xodr");
    let net = tscx_map::load(&map).expect("map");
    let sc = tscx_sim::BUILTIN
        .iter()
        .find(|(n, _)| *n == "overtaking")
        .expect("scenario");
    let scenario = tscx_sim::Scenario::parse(sc.0, sc.1).expect("parses");
    let mut frames = tscx_sim::run(&scenario, None);
    for f in &mut frames {
        for o in &mut f.objects {
            for (k, v) in &mut o.attrs {
                if let (true, tscx_model::frame::Value::Vec2(x, y)) = (k == "pos", *v) {
                    // Nudged off the lane lines themselves: the round trip is exact to
                    // nanometres, not to zero.
                    let y = if [-3.5, 0.0, 3.5].contains(&y) {
                        y - 1e-6
                    } else {
                        y
                    };
                    let (mx, my) = net.to_map(0, 200.0 + x, (y - 3.5) * 3.2 / 3.5);
                    *v = tscx_model::frame::Value::Vec2(mx, my);
                }
            }
        }
    }
    let bag = temp("town.mcap");
    tscx_ros2::write_carla_bag(std::path::Path::new(&bag), frames.clone()).expect("bag");
    let town = std::fs::read_to_string(root.join("examples/carla-town.toml"))
        .unwrap()
        .replace(
            "file = \"Town04.xodr\"",
            &format!("file = {:?}", map.to_string_lossy()),
        );
    let mapping = temp("carla-town.toml");
    std::fs::write(&mapping, town).unwrap();
    let (code, from_bag, err) = tscx(&[
        "monitor",
        "examples/overtaking.tsc",
        "--input",
        &bag,
        "--map",
        &mapping,
        "--format",
        "jsonl",
    ]);
    assert_eq!(code, 0, "{err}");
    // The same frames as JSON Lines through a map-only mapping.
    let jsonl = temp("town.jsonl");
    let text: String = frames
        .iter()
        .map(|f| format!("{}\n", f.to_json()))
        .collect();
    std::fs::write(&jsonl, text).unwrap();
    let map_only = temp("map-only.toml");
    std::fs::write(
        &map_only,
        format!("[map]\nfile = {:?}\n", map.to_string_lossy()),
    )
    .unwrap();
    let (code, from_jsonl, err) = tscx(&[
        "monitor",
        "examples/overtaking.tsc",
        "--input",
        &jsonl,
        "--map",
        &map_only,
        "--format",
        "jsonl",
    ]);
    assert_eq!(code, 0, "{err}");
    let key = |e: &Value| {
        (
            e["event"].clone(),
            e["t"].clone(),
            e["explanation"].clone(),
            e["kind"].clone(),
            e["lead_time"].clone(),
        )
    };
    let a: Vec<_> = events(&from_bag).iter().map(key).collect();
    let b: Vec<_> = events(&from_jsonl).iter().map(key).collect();
    assert_eq!(a, b);
    let entered: Vec<Value> = (events(&from_bag).iter())
        .filter(|e| e["event"] == "enter")
        .map(|e| e["explanation"].clone())
        .collect();
    assert_eq!(
        entered,
        ["approaching", "closing_gap", "lane_change", "overtaking"]
    );
}

#[test]
fn a_simulated_drive_on_a_map_is_a_map_frame_bag() {
    let root = crate::common::root();
    let bag = temp("curved-cut-in.mcap");
    let jsonl = temp("curved-cut-in.jsonl");
    for out in [&bag, &jsonl] {
        let (code, _, err) = tscx(&[
            "simulate",
            "--scenario",
            "examples/scenarios/curved-cut-in.toml",
            "--out",
            out,
        ]);
        assert_eq!(code, 0, "{err}");
    }
    let map = root.join("tests/fixtures/maps/three-lane-motorway.xodr");
    let town = std::fs::read_to_string(root.join("examples/carla-town.toml"))
        .unwrap()
        .replace(
            "file = \"Town04.xodr\"",
            &format!("file = {:?}", map.to_string_lossy()),
        );
    let mapping = temp("three-lane-town.toml");
    std::fs::write(&mapping, town).unwrap();
    let map_only = temp("three-lane-only.toml");
    std::fs::write(
        &map_only,
        format!("[map]\nfile = {:?}\n", map.to_string_lossy()),
    )
    .unwrap();
    let (c1, a, e1) = tscx(&[
        "monitor",
        "examples/overtaking.tsc",
        "--input",
        &bag,
        "--map",
        &mapping,
        "--format",
        "jsonl",
    ]);
    let (c2, b, e2) = tscx(&[
        "monitor",
        "examples/overtaking.tsc",
        "--input",
        &jsonl,
        "--map",
        &map_only,
        "--format",
        "jsonl",
    ]);
    assert_eq!((c1, c2), (0, 0), "{e1}{e2}");
    assert_eq!(a, b);
    assert!(events(&a).iter().any(|e| e["event"] == "outcome"
        && e["explanation"] == "overtaking"
        && e["kind"] == "expectable"));
}

#[test]
fn a_flipped_byte_in_a_chunk_is_an_error_after_the_events_of_the_intact_chunks() {
    // The sim's bag (zstd chunks with CRCs), one byte flipped in the middle of the file,
    // inside a chunk's compressed messages. Without checking the CRC the chunk would still
    // decompress and feed wrong values to the monitor.
    let bag = temp("flip-source.mcap");
    let (code, _, err) = tscx(&["simulate", "--scenario", "overtaking", "--out", &bag]);
    assert_eq!(code, 0, "{err}");
    let intact = std::fs::read(&bag).expect("bag");
    let (_, whole, _) = tscx(&[
        "monitor",
        "examples/overtaking.tsc",
        "--input",
        &bag,
        "--map",
        "examples/carla.toml",
        "--format",
        "jsonl",
    ]);
    let all = events(&whole);
    let mut refused = 0;
    for k in 1..=5 {
        let mut bytes = intact.clone();
        let at = bytes.len() * k / 10;
        bytes[at] ^= 0x20;
        let flipped = temp(&format!("flipped-{k}.mcap"));
        std::fs::write(&flipped, &bytes).expect("write");
        let (code, out, err) = tscx(&[
            "monitor",
            "examples/overtaking.tsc",
            "--input",
            &flipped,
            "--map",
            "examples/carla.toml",
            "--format",
            "jsonl",
        ]);
        assert_eq!(code, 2, "byte {at}: a damaged bag is an error\n{err}");
        assert!(
            err.contains(&format!("flipped-{k}.mcap")) && err.contains("bytes "),
            "{err}"
        );
        // What was printed is a prefix of the intact bag's events: nothing wrong came out.
        let got = events(&out);
        assert!(got.len() <= all.len());
        for (g, w) in got.iter().zip(&all) {
            assert_eq!(g, w, "byte {at}");
        }
        refused += 1;
    }
    assert_eq!(refused, 5);
}

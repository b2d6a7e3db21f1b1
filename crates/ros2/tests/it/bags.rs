//! Bags in and out: schemas with their dependencies, CDR both ways, the mapping checked
//! against schemas, frames at a rate or on a trigger, staleness, the map-to-road
//! transform, and damaged input.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use tscx_model::frame::{Frame, Value as FV};
use tscx_model::{Model, SourceFile};
use tscx_ros2::assemble::{Assembler, BagSource, Item};
use tscx_ros2::carla;
use tscx_ros2::schema::{get, number, set, Schema, Value};
use tscx_ros2::{BagWriter, Clock, RosMapping};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn model() -> Model {
    let text = std::fs::read_to_string(root().join("examples/overtaking.tsc")).expect("example");
    tscx_model::load(&SourceFile::new("overtaking.tsc", text))
        .model
        .expect("checks")
}

fn carla_map(extra: &str) -> RosMapping {
    let text = std::fs::read_to_string(root().join("examples/carla.toml")).expect("carla.toml");
    RosMapping::parse("carla.toml", &format!("{text}\n{extra}"), &model()).expect("mapping")
}

fn temp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("tscx-ros2-{}", std::process::id()));
    std::fs::create_dir_all(&d).expect("temp dir");
    d.join(name)
}

fn frames_of(path: &Path, map: RosMapping) -> (Vec<Frame>, Vec<Item>) {
    let mut src = BagSource::open(path, map).expect("opens");
    let (mut frames, mut bad) = (Vec::new(), Vec::new());
    while let Some(item) = src.next_item().expect("reads") {
        match item {
            Item::Frame(f) => frames.push(f),
            b => bad.push(b),
        }
    }
    (frames, bad)
}

fn pos(f: &Frame, id: &str) -> Option<(f64, f64)> {
    match f.objects[f.object(id)?].get("pos") {
        Some(FV::Vec2(x, y)) => Some((x, y)),
        _ => None,
    }
}

#[test]
fn schemas_carry_every_dependency_the_way_rosbag2_writes_them() {
    let text = carla::schema_text("nav_msgs/msg/Odometry").expect("known type");
    let sep = "=".repeat(80);
    for dep in [
        "std_msgs/Header",
        "builtin_interfaces/Time",
        "geometry_msgs/PoseWithCovariance",
        "geometry_msgs/Pose",
        "geometry_msgs/Point",
        "geometry_msgs/Quaternion",
        "geometry_msgs/TwistWithCovariance",
        "geometry_msgs/Twist",
        "geometry_msgs/Vector3",
    ] {
        assert!(
            text.contains(&format!("{sep}\nMSG: {dep}\n")),
            "{dep} missing:\n{text}"
        );
    }
    assert_eq!(text.matches("MSG: ").count(), 9, "each dependency once");
    // A schema missing a dependency is refused when read, naming the type.
    let cut = text.split(&sep).next().expect("main part");
    let e = Schema::parse("nav_msgs/msg/Odometry", cut).expect_err("incomplete");
    assert!(
        matches!(e, tscx_ros2::schema::SchemaError::Parse(_)),
        "{e:?}"
    );
    let e = e.to_string();
    assert!(e.contains("std_msgs/Header") && e.contains("MSG:"), "{e}");
}

#[test]
fn cdr_round_trips_and_aligns_float64_after_odd_fields() {
    let s = carla::schema("derived_object_msgs/msg/ObjectArray");
    let mut v = s.zero();
    let mut e = s
        .element_schema("derived_object_msgs/Object")
        .expect("element")
        .zero();
    // uint32 id, uint8, bool, then float64s: the doubles must start on 8-byte boundaries.
    set(&mut e, "id", Value::U32(7));
    set(&mut e, "detection_level", Value::U8(1));
    set(&mut e, "pose.position.x", Value::F64(123.456));
    set(&mut e, "pose.position.y", Value::F64(-1.75));
    set(&mut e, "header.frame_id", Value::String("map".into()));
    set(&mut v, "objects", Value::Sequence(vec![e.clone(), e]));
    let bytes = s.encode(&v).expect("encodes");
    assert_eq!(&bytes[..4], &[0, 1, 0, 0], "CDR little-endian header");
    let back = s.decode(&bytes).expect("decodes");
    let Some(Value::Sequence(items)) = get(&back, "objects") else {
        panic!("objects")
    };
    assert_eq!(items.len(), 2);
    assert_eq!(
        get(&items[1], "pose.position.x").and_then(number),
        Some(123.456)
    );
    assert_eq!(
        get(&items[1], "pose.position.y").and_then(number),
        Some(-1.75)
    );
    assert_eq!(get(&items[0], "id").and_then(number), Some(7.0));
    // A truncated message is an error, not a panic.
    for n in [0, 3, 10, bytes.len() - 1] {
        assert!(s.decode(&bytes[..n]).is_err(), "{n} bytes");
    }
}

#[test]
fn a_simulated_run_reads_back_frame_for_frame() {
    let sc = tscx_sim::BUILTIN
        .iter()
        .find(|(n, _)| *n == "blocked")
        .expect("scenario");
    let scenario = tscx_sim::Scenario::parse(sc.0, sc.1).expect("parses");
    let frames = tscx_sim::run(&scenario, None);
    let path = temp("blocked.mcap");
    assert_eq!(
        tscx_ros2::write_carla_bag(&path, frames.clone()).expect("writes"),
        frames.len() as u64
    );
    let (back, bad) = frames_of(&path, carla_map(""));
    assert!(bad.is_empty(), "{bad:?}");
    assert_eq!(back.len(), frames.len());
    for (a, b) in frames.iter().zip(&back) {
        assert_eq!(a.t, b.t);
        for o in &a.objects {
            let p = b
                .object(&o.id)
                .unwrap_or_else(|| panic!("{} missing at {}", o.id, a.t));
            for (k, v) in &o.attrs {
                // Other cars' indicators are not in an ObjectArray.
                if o.id != a.ego && k.starts_with("indicators") {
                    continue;
                }
                assert_eq!(b.objects[p].get(k), Some(*v), "{}.{k} at {}", o.id, a.t);
            }
        }
    }
}

#[test]
fn the_transform_takes_map_coordinates_to_the_road_frame() {
    // A road heading 30° in the map, its frame's origin at (100, 50).
    let map = carla_map("").clone();
    let text = std::fs::read_to_string(root().join("examples/carla.toml")).expect("carla.toml");
    let text = text
        .replace("x = 0.0 ", "x = 100.0 ")
        .replace("y = 0.0\n", "y = 50.0\n")
        .replace("yaw = 0.0 ", "yaw = 30.0 ");
    let rotated = RosMapping::parse("carla.toml", &text, &model()).expect("mapping");
    assert_ne!(rotated.transform, map.transform);
    let s = carla::schema("nav_msgs/msg/Odometry");
    let mut odo = s.zero();
    let (road_x, road_y) = (40.0, 1.75);
    let (c, sn) = (30f64.to_radians().cos(), 30f64.to_radians().sin());
    set(
        &mut odo,
        "pose.pose.position.x",
        Value::F64(100.0 + c * road_x - sn * road_y),
    );
    set(
        &mut odo,
        "pose.pose.position.y",
        Value::F64(50.0 + sn * road_x + c * road_y),
    );
    let mut asm = Assembler::new(rotated);
    let mut out = Vec::new();
    asm.message(carla::ODOMETRY, 1_000, odo, &mut out);
    asm.finish(&mut out);
    let (x, y) = pos(&out[0], "ego").expect("ego position");
    assert!(
        (x - road_x).abs() < 1e-9 && (y - road_y).abs() < 1e-9,
        "({x}, {y})"
    );
}

#[test]
fn frames_come_at_the_rate_or_on_the_trigger_and_stale_values_go_missing() {
    let s = carla::schema("nav_msgs/msg/Odometry");
    let odo = |x: f64| {
        let mut v = s.zero();
        set(&mut v, "pose.pose.position.x", Value::F64(x));
        v
    };
    // Odometry at 10 Hz for 1 s, then silence until 2 s, read at 20 Hz with 0.5 s staleness.
    let mut rate = carla_map("");
    rate.clock = Clock::Rate(20.0);
    let mut asm = Assembler::new(rate);
    let mut out = Vec::new();
    for k in 0..=10u64 {
        asm.message(carla::ODOMETRY, k * 100_000_000, odo(k as f64), &mut out);
    }
    asm.message(
        carla::STATUS,
        2_000_000_000,
        carla::schema("carla_msgs/msg/CarlaEgoVehicleStatus").zero(),
        &mut out,
    );
    asm.finish(&mut out);
    assert_eq!(out.len(), 41, "0 s to 2 s at 20 Hz");
    assert_eq!(
        pos(&out[3], "ego").map(|p| p.0),
        Some(1.0),
        "the latest value is held"
    );
    assert!(
        pos(&out[30], "ego").is_some(),
        "1.5 s: 0.5 s old, still fresh"
    );
    assert!(pos(&out[31], "ego").is_none(), "1.55 s: stale, so missing");
    // On a trigger topic (carla.toml's way): one frame per odometry message, timed by
    // its header stamp (simulation time), whatever the log times.
    let mut asm = Assembler::new(carla_map(""));
    let mut out = Vec::new();
    for k in 0..5u64 {
        let mut v = odo(k as f64);
        set(&mut v, "header.stamp.sec", Value::I32(100));
        set(
            &mut v,
            "header.stamp.nanosec",
            Value::U32(k as u32 * 100_000_000),
        );
        asm.message(carla::ODOMETRY, 7_000_000_000 + k * 98_000_000, v, &mut out);
    }
    asm.finish(&mut out);
    let ts: Vec<f64> = out.iter().map(|f| f.t).collect();
    assert_eq!(ts, vec![100.0, 100.1, 100.2, 100.3, 100.4]);

    // Aligned on stamps, a step's object array that arrives after its odometry (as the
    // log times of a recorded bridge have it) still belongs to that step's frame.
    let arr = carla::schema("derived_object_msgs/msg/ObjectArray");
    let elem = arr
        .element_schema("derived_object_msgs/Object")
        .expect("element");
    let mut asm = Assembler::new(carla_map(""));
    let mut out = Vec::new();
    for k in 0..3u64 {
        let stamped = |mut v: Value| {
            set(&mut v, "header.stamp.sec", Value::I32(0));
            set(
                &mut v,
                "header.stamp.nanosec",
                Value::U32(k as u32 * 50_000_000),
            );
            v
        };
        let mut car = elem.zero();
        set(&mut car, "id", Value::U32(1));
        set(&mut car, "pose.position.x", Value::F64(10.0 * k as f64));
        let mut objects = arr.zero();
        set(&mut objects, "objects", Value::Sequence(vec![car]));
        let t = k * 50_000_000;
        asm.message(carla::ODOMETRY, t, stamped(odo(k as f64)), &mut out);
        asm.message(carla::OBJECTS, t + 10_000_000, stamped(objects), &mut out);
    }
    asm.finish(&mut out);
    let xs: Vec<Option<f64>> = out
        .iter()
        .map(|f| pos(f, "vehicle_1").map(|p| p.0))
        .collect();
    assert_eq!(xs, vec![Some(0.0), Some(10.0), Some(20.0)]);
}

#[test]
fn mapping_errors_name_the_place_and_what_exists() {
    let m = model();
    let base = std::fs::read_to_string(root().join("examples/carla.toml")).expect("carla.toml");
    let cases = [
        (
            base.replace("class = \"DoubleLane\"", "class = \"Road\""),
            "class `Road` is not in the spec",
        ),
        (
            base.replace("v = { topic", "speed = { topic"),
            "has no attribute `speed`",
        ),
        (
            base.replace("time = \"stamp\"", "time = \"stamp\"\nrate = 20"),
            "either `rate` or `trigger`",
        ),
        (
            base.replace("time = \"stamp\"", "time = \"gps\""),
            "use \"relative\"",
        ),
        (
            base.replace("stale_after = 0.5 ", "stale_after = \"soon\" "),
            "invalid type",
        ),
        (
            base.replace("stale_after = 0.5 ", "stale_after = -1.0 "),
            "`stale_after = -1` must be a positive number of seconds",
        ),
        (
            base.replace("stale_after = 1.0 ", "stale_after = 0.0 "),
            "`stale_after = 0` must be a positive number of seconds",
        ),
        (
            base.replace("yaw = 0.0 ", "yaw = nan "),
            "`yaw = NaN` must be a finite number",
        ),
        (
            base.replace(
                "v = { topic = \"/carla/ego_vehicle/odometry\", field = \"twist.twist.linear.x\" }",
                "v = { topic = \"/carla/ego_vehicle/odometry\", field = \"twist.twist.linear.x\", unit = \"m\" }",
            ),
            "`m` measures a length, but the attribute is declared in m/s",
        ),
    ];
    for (text, want) in cases {
        let e = RosMapping::parse("carla.toml", &text, &m).expect_err(want);
        let s = e.to_string();
        assert!(s.contains(want), "{s}");
        assert!(s.starts_with("carla.toml:"), "{s}");
    }
    // A field path the topic's schema lacks is refused when the topic shows up.
    let text = base.replace(
        "field = \"pose.pose.position\"",
        "field = \"pose.pose.positon\"",
    );
    let map = RosMapping::parse("carla.toml", &text, &m).expect("parses");
    let e = map
        .check_topic(carla::ODOMETRY, &carla::schema("nav_msgs/msg/Odometry"))
        .expect_err("typo");
    let s = e.to_string();
    assert!(
        s.contains("has no field `positon`") && s.contains("position"),
        "{s}"
    );
    assert!(s.contains("carla.toml:"), "{s}");
}

#[test]
fn damaged_bags_are_errors_and_bad_messages_are_reported_and_skipped() {
    // A bag whose second odometry message is garbage.
    let path = temp("damaged.mcap");
    let mut w = BagWriter::create(&path).expect("creates");
    let odo_text = carla::schema_text("nav_msgs/msg/Odometry").expect("schema");
    w.topic(carla::ODOMETRY, "nav_msgs/msg/Odometry", &odo_text)
        .expect("topic");
    let s = carla::schema("nav_msgs/msg/Odometry");
    w.write(carla::ODOMETRY, 0, &s.zero()).expect("write");
    w.finish().expect("finish");
    let good = std::fs::read(&path).expect("bag");
    // Truncated: an error naming the file, after the frames already read.
    let cut = temp("cut.mcap");
    std::fs::write(&cut, &good[..good.len() / 2]).expect("write");
    let mut src = BagSource::open(&cut, carla_map("")).expect("opens");
    let mut err = None;
    for _ in 0..100 {
        match src.next_item() {
            Ok(Some(_)) => {}
            Ok(None) => break,
            Err(e) => {
                err = Some(e.to_string());
                break;
            }
        }
    }
    let err = err.expect("a truncated bag is an error");
    assert!(err.contains("cut.mcap") && err.contains("byte"), "{err}");
    // Not MCAP at all.
    let junk = temp("junk.mcap");
    std::fs::write(&junk, b"this is not a bag").expect("write");
    let mut src = BagSource::open(&junk, carla_map("")).expect("opens lazily");
    let e = src.next_item().expect_err("junk").to_string();
    assert!(e.contains("junk.mcap") && e.contains("MCAP"), "{e}");

    // A message that does not decode: reported with its topic, and reading goes on.
    let raw = |path: &Path, schema_encoding: &str, payloads: &[Vec<u8>]| {
        let f = std::fs::File::create(path).expect("create");
        let mut w = mcap::WriteOptions::new()
            .compression(None)
            .create(std::io::BufWriter::new(f))
            .expect("writer");
        let sid = w
            .add_schema(
                "nav_msgs/msg/Odometry",
                schema_encoding,
                odo_text.as_bytes(),
            )
            .expect("schema");
        let cid = w
            .add_channel(sid, carla::ODOMETRY, "cdr", &BTreeMap::new())
            .expect("channel");
        for (k, p) in payloads.iter().enumerate() {
            let t = k as u64 * 50_000_000;
            w.write_to_known_channel(
                &mcap::records::MessageHeader {
                    channel_id: cid,
                    sequence: 0,
                    log_time: t,
                    publish_time: t,
                },
                p,
            )
            .expect("message");
        }
        w.finish().expect("finish");
    };
    let ok = s.encode(&s.zero()).expect("encodes");
    let mut broken = ok.clone();
    broken[1] = 0x09;
    let path = temp("badmsg.mcap");
    raw(
        &path,
        "ros2msg",
        &[ok.clone(), broken, ok[..10].to_vec(), ok.clone()],
    );
    let mut m = carla_map("");
    m.clock = Clock::Trigger(carla::ODOMETRY.into());
    // Every message here has the stamp 0: frames go by log time.
    m.time = tscx_ros2::mapping::TimeBase::Relative;
    let (frames, bad) = frames_of(&path, m);
    assert_eq!(frames.len(), 2, "the two good messages");
    // This bag has odometry only: the other mapped topics are warned about, at the end.
    let (bad, warnings): (Vec<Item>, Vec<Item>) =
        bad.into_iter().partition(|i| matches!(i, Item::Bad { .. }));
    assert_eq!(bad.len(), 2, "{bad:?}");
    assert_eq!(warnings.len(), 2, "{warnings:?}");
    let Item::Bad { field, message, t } = &bad[0] else {
        panic!("bad item")
    };
    assert_eq!(field, carla::ODOMETRY);
    assert!(message.contains("encapsulation"), "{message}");
    assert_eq!(*t, Some(0.05));
    let Item::Bad { message, .. } = &bad[1] else {
        panic!("bad item")
    };
    assert!(message.contains("nav_msgs/msg/Odometry"), "{message}");

    // A mapped topic whose messages are not ROS 2 CDR: an error naming topic and encoding.
    let path = temp("json.mcap");
    raw(&path, "jsonschema", &[ok]);
    let mut src = BagSource::open(&path, carla_map("")).expect("opens");
    let e = src
        .next_item()
        .expect_err("unknown message type")
        .to_string();
    assert!(
        e.contains(carla::ODOMETRY) && e.contains("jsonschema"),
        "{e}"
    );
}

#[test]
fn a_rosbag2_directory_is_read_through_its_metadata() {
    let dir = temp("bagdir");
    std::fs::create_dir_all(&dir).expect("dir");
    let src = root().join("tests/fixtures/ros2/highway_overtake.mcap");
    std::fs::copy(&src, dir.join("drive_0.mcap")).expect("copy");
    std::fs::write(
        dir.join("metadata.yaml"),
        "rosbag2_bagfile_information:\n  version: 5\n  storage_identifier: mcap\n  relative_file_paths:\n    - drive_0.mcap\n",
    )
    .expect("metadata");
    let text =
        std::fs::read_to_string(root().join("tests/fixtures/ros2/highway-env.toml")).expect("map");
    let map = RosMapping::parse("highway-env.toml", &text, &model()).expect("mapping");
    let (dir_frames, _) = frames_of(&dir, map.clone());
    let (file_frames, _) = frames_of(&src, map);
    assert!(dir_frames.len() > 500, "{} frames", dir_frames.len());
    assert_eq!(dir_frames, file_frames);
    // A bag in sqlite3 storage gets a clear error.
    std::fs::write(
        dir.join("metadata.yaml"),
        "rosbag2_bagfile_information:\n  storage_identifier: sqlite3\n",
    )
    .expect("metadata");
    let e = match BagSource::open(
        &dir,
        RosMapping::parse("m.toml", &text, &model()).expect("mapping"),
    ) {
        Err(e) => e.to_string(),
        Ok(_) => panic!("sqlite3 storage is refused"),
    };
    assert!(
        e.contains("sqlite3") && e.contains("ros2 bag convert"),
        "{e}"
    );
}

#[test]
fn serde_encoding_matches_the_schema_codec_for_the_dds_path() {
    // Live topics go through serde (rustdds takes a Serialize and a DeserializeSeed); the
    // bytes must be the ones the schema codec writes and reads for bags.
    use std::sync::Arc;
    use tscx_ros2::serde_cdr::{Encoded, MessageSeed};
    let frames = {
        let sc = tscx_sim::BUILTIN
            .iter()
            .find(|(n, _)| *n == "blocked")
            .expect("scenario");
        tscx_sim::run(
            &tscx_sim::Scenario::parse(sc.0, sc.1).expect("parses"),
            None,
        )
    };
    let schemas = carla::TOPICS.map(|(_, ty)| carla::schema(ty));
    let m = carla::messages(&schemas, &frames[40], 2_000_000_000, &|_| 3);
    for (schema, v) in schemas
        .iter()
        .zip([&m.odometry, &m.objects, &m.status, &m.lights])
    {
        let schema = Arc::new(schema.clone());
        let codec = schema.encode(v).expect("codec encodes");
        let via_serde = re_cdr::to_vec::<_, re_cdr::LittleEndian>(&Encoded {
            schema: schema.clone(),
            value: v.clone(),
        })
        .expect("serde encodes");
        assert_eq!(&codec[4..], &via_serde[..], "{}", schema.name);
        let (back, used) = re_cdr::from_bytes_with::<_, re_cdr::LittleEndian>(
            &codec[4..],
            MessageSeed(schema.clone()),
        )
        .expect("serde decodes");
        assert_eq!(used, codec.len() - 4);
        let decoded = schema.decode(&codec).expect("codec decodes");
        // Both readings give the same numbers at every path the mapping uses.
        for path in [
            "pose.pose.position.x",
            "pose.pose.position.y",
            "twist.twist.linear.x",
            "velocity",
            "data",
        ] {
            assert_eq!(
                get(&back, path).and_then(number),
                get(&decoded, path).and_then(number),
                "{path}"
            );
        }
        if let (Some(Value::Sequence(a)), Some(Value::Sequence(b))) =
            (get(&back, "objects"), get(&decoded, "objects"))
        {
            assert_eq!(a.len(), b.len());
            for (x, y) in a.iter().zip(b) {
                assert_eq!(
                    get(x, "pose.position.x").and_then(number),
                    get(y, "pose.position.x").and_then(number)
                );
            }
        }
    }
}

#[test]
fn a_trigger_the_bag_never_carries_is_an_error_and_a_missing_topic_a_warning() {
    let sc = tscx_sim::BUILTIN
        .iter()
        .find(|(n, _)| *n == "overtaking")
        .expect("scenario");
    let scenario = tscx_sim::Scenario::parse(sc.0, sc.1).expect("parses");
    let frames: Vec<Frame> = tscx_sim::run(&scenario, None)
        .into_iter()
        .take(20)
        .collect();
    let path = temp("short.mcap");
    tscx_ros2::write_carla_bag(&path, frames).expect("writes");
    let m = model();
    let base = std::fs::read_to_string(root().join("examples/carla.toml")).expect("carla.toml");

    // A misspelt trigger: no frame can ever be cut, so the bag is refused at its end,
    // naming the mapping's line, the topic, and the topics the bag has.
    let text = base.replace(
        "trigger = \"/carla/ego_vehicle/odometry\"",
        "trigger = \"/carla/ego_vehicle/odometri\"",
    );
    let map = RosMapping::parse("carla.toml", &text, &m).expect("parses");
    let mut src = BagSource::open(&path, map).expect("opens");
    let err = loop {
        match src.next_item() {
            Ok(Some(_)) => continue,
            Ok(None) => panic!("a bag without its trigger ended without an error"),
            Err(e) => break e.to_string(),
        }
    };
    assert!(err.starts_with("carla.toml:9:"), "{err}");
    assert!(
        err.contains("`/carla/ego_vehicle/odometri` never appears"),
        "{err}"
    );
    assert!(err.contains("/carla/ego_vehicle/odometry,"), "{err}");

    // A mapped signal on a topic the bag lacks: the frames come, with one warning.
    let text = base.replace(
        "\"/carla/ego_vehicle/light_state\", field = \"data\", mask = 32",
        "\"/carla/ego_vehicle/blinkers\", field = \"data\", mask = 32",
    );
    let map = RosMapping::parse("carla.toml", &text, &m).expect("parses");
    let (frames, other) = frames_of(&path, map);
    assert_eq!(frames.len(), 20);
    let warnings: Vec<&String> = other
        .iter()
        .filter_map(|i| match i {
            Item::Warning(w) => Some(w),
            _ => None,
        })
        .collect();
    assert_eq!(warnings.len(), 1, "{other:?}");
    assert!(
        warnings[0].contains("`/carla/ego_vehicle/blinkers` never appears"),
        "{}",
        warnings[0]
    );
    // The intact mapping reads the same bag without a warning.
    let (_, other) = frames_of(&path, carla_map(""));
    assert!(other.is_empty(), "{other:?}");
}

#[test]
fn an_offset_on_a_transformed_point_is_refused() {
    let base = std::fs::read_to_string(root().join("examples/carla.toml")).expect("carla.toml");
    let text = base.replace(
        "field = \"pose.pose.position\", transform = true }",
        "field = \"pose.pose.position\", transform = true, offset = 2.0 }",
    );
    assert_ne!(text, base);
    let e = RosMapping::parse("carla.toml", &text, &model()).expect_err("offset on a point");
    let s = e.to_string();
    // The place is the line that maps `pos`, not the comment above it that says "pose".
    let line = 1 + text
        .lines()
        .position(|l| l.starts_with("pos = ") && l.contains("offset"))
        .expect("the edited line");
    assert!(s.starts_with(&format!("carla.toml:{line}:1: ")), "{s}");
    assert!(
        s.contains("`offset` applies to a scalar") && s.contains("`pos` is a vec2"),
        "{s}"
    );
}

/// The ego position a ROS 2 mapping makes of one odometry message whose position is
/// `(x, y)` in the map frame.
fn ego_pos_through(text: &str, (x, y): (f64, f64)) -> (f64, f64) {
    let map = RosMapping::parse("carla.toml", text, &model()).expect("mapping");
    let s = carla::schema("nav_msgs/msg/Odometry");
    let mut odo = s.zero();
    set(&mut odo, "pose.pose.position.x", Value::F64(x));
    set(&mut odo, "pose.pose.position.y", Value::F64(y));
    let mut asm = Assembler::new(map);
    let mut out = Vec::new();
    asm.message(carla::ODOMETRY, 1_000, odo, &mut out);
    asm.finish(&mut out);
    pos(&out[0], "ego").expect("ego position")
}

/// `examples/carla.toml` with its road frame's origin at (100, 50) m in the map, turned
/// by 30°, and `extra` added to the ego's transformed position; with the map point, in
/// metres, of the road point (40, 1.75).
fn rotated_with(extra: &str) -> (String, (f64, f64)) {
    let base = std::fs::read_to_string(root().join("examples/carla.toml")).expect("carla.toml");
    let text = base
        .replace("x = 0.0 ", "x = 100.0 ")
        .replace("y = 0.0\n", "y = 50.0\n")
        .replace("yaw = 0.0 ", "yaw = 30.0 ")
        .replace(
            "field = \"pose.pose.position\", transform = true }",
            &format!("field = \"pose.pose.position\", transform = true{extra} }}"),
        );
    assert!(extra.is_empty() || text.contains(extra), "{extra}");
    let (c, s) = (30f64.to_radians().cos(), 30f64.to_radians().sin());
    (
        text,
        (100.0 + c * 40.0 - s * 1.75, 50.0 + s * 40.0 + c * 1.75),
    )
}

fn near(p: (f64, f64), q: (f64, f64)) -> bool {
    (p.0 - q.0).abs() < 1e-9 && (p.1 - q.1).abs() < 1e-9
}

#[test]
fn a_scale_on_a_transformed_point_scales_its_map_coordinates_before_the_transform() {
    // The point is published in centimetres: scaled to metres, then moved by the
    // transform, whose origin is in metres.
    let (text, (mx, my)) = rotated_with(", scale = 0.01");
    let got = ego_pos_through(&text, (mx * 100.0, my * 100.0));
    assert!(near(got, (40.0, 1.75)), "{got:?}");
    // Not the position the mapping without the scale makes of the same message.
    let (plain, _) = rotated_with("");
    let unscaled = ego_pos_through(&plain, (mx * 100.0, my * 100.0));
    assert!(!near(unscaled, got), "{unscaled:?}");
    // The scale multiplies both coordinates: half the data, twice the scale.
    let (text, _) = rotated_with(", scale = 0.02");
    let got = ego_pos_through(&text, (mx * 50.0, my * 50.0));
    assert!(near(got, (40.0, 1.75)), "{got:?}");
}

#[test]
fn a_unit_on_a_transformed_point_converts_its_map_coordinates_and_must_be_a_length() {
    for (unit, per_metre) in [("cm", 100.0), ("mm", 1000.0), ("km", 0.001)] {
        let (text, (mx, my)) = rotated_with(&format!(", unit = \"{unit}\""));
        let got = ego_pos_through(&text, (mx * per_metre, my * per_metre));
        assert!(near(got, (40.0, 1.75)), "{unit}: {got:?}");
    }
    // With a scale too, the scale comes after the unit's conversion.
    let (text, (mx, my)) = rotated_with(", unit = \"cm\", scale = 2.0");
    let got = ego_pos_through(&text, (mx * 50.0, my * 50.0));
    assert!(near(got, (40.0, 1.75)), "{got:?}");
    // A unit that is no length is refused where it is written.
    for (unit, why) in [
        ("km/h", "`km/h` measures a speed"),
        ("s", "`s` measures a time"),
        ("deg", "`deg` measures a plain number or an angle"),
    ] {
        let (text, _) = rotated_with(&format!(", unit = \"{unit}\""));
        let line = 1 + text
            .lines()
            .position(|l| l.starts_with("pos = ") && l.contains(unit))
            .expect("the edited line");
        let e = RosMapping::parse("carla.toml", &text, &model()).expect_err(unit);
        let s = e.to_string();
        assert!(s.starts_with(&format!("carla.toml:{line}:1: ")), "{s}");
        assert!(s.contains(why) && s.contains("declared in m"), "{s}");
    }
}

#[test]
fn a_norm_on_a_transformed_point_is_refused() {
    let base = std::fs::read_to_string(root().join("examples/carla.toml")).expect("carla.toml");
    for (from, to) in [
        (
            "field = \"pose.pose.position\", transform = true }",
            "field = \"pose.pose.position\", transform = true, norm = true }",
        ),
        (
            "field = \"pose.position\", transform = true }",
            "field = \"pose.position\", transform = true, norm = true }",
        ),
    ] {
        let text = base.replace(from, to);
        assert_ne!(text, base);
        let line = 1 + text
            .lines()
            .position(|l| l.contains(to))
            .expect("the edited line");
        let e = RosMapping::parse("carla.toml", &text, &model()).expect_err("norm on a point");
        let s = e.to_string();
        assert!(s.starts_with(&format!("carla.toml:{line}:1: ")), "{s}");
        assert!(
            s.contains("`norm` gives a number") && s.contains("`pos` is a vec2"),
            "{s}"
        );
    }
}

//! Each built-in scenario, fed to the monitor with the case study, gives the events the
//! scenario is for.

use tscx_model::{load, Model, SourceFile};
use tscx_monitor::{Event, Kind, Monitor, Options, OutcomeKind, SlotFrame};
use tscx_sim::{run, Scenario};

fn model() -> Model {
    load(&SourceFile::new(
        "overtaking.tsc",
        include_str!("../../../examples/overtaking.tsc"),
    ))
    .model
    .unwrap()
}

fn monitor(name: &str, options: Options) -> (Vec<tscx_model::frame::Frame>, Vec<Event>) {
    let m = model();
    let frames = run(&Scenario::builtin(name).expect("built in"), None);
    let mut mon = Monitor::new(&m, options).unwrap();
    let mut sf = SlotFrame::default();
    let mut events = Vec::new();
    for f in &frames {
        sf.fill(mon.layout(), f)
            .expect("the simulator writes valid frames");
        mon.step(&sf, &mut events);
    }
    mon.finish(&mut events);
    (frames, events)
}

fn entered(events: &[Event]) -> Vec<&str> {
    events
        .iter()
        .filter(|e| e.kind == Kind::Enter)
        .filter_map(|e| e.explanation.as_deref())
        .collect()
}

fn outcomes<'a>(events: &'a [Event], explanation: &str) -> Vec<&'a Event> {
    events
        .iter()
        .filter(|e| e.kind == Kind::Outcome && e.explanation.as_deref() == Some(explanation))
        .collect()
}

#[test]
fn overtaking_goes_through_the_four_phases_each_held_a_second_with_expectable_outcomes() {
    let (_, events) = monitor("overtaking", Options::default());
    assert_eq!(
        entered(&events),
        ["approaching", "closing_gap", "lane_change", "overtaking"]
    );
    for e in ["approaching", "closing_gap", "lane_change", "overtaking"] {
        let o = outcomes(&events, e);
        assert_eq!(o.len(), 1, "{e}: {o:?}");
        assert_eq!(o[0].outcome, Some(OutcomeKind::Expectable), "{e}");
        assert!(
            o[0].lead_time.unwrap() > 0.0,
            "{e}: lead time {:?}",
            o[0].lead_time
        );
        let enter = events
            .iter()
            .find(|x| x.kind == Kind::Enter && x.explanation.as_deref() == Some(e))
            .unwrap();
        let leave = events
            .iter()
            .find(|x| x.kind == Kind::Leave && x.explanation.as_deref() == Some(e))
            .unwrap();
        let held = leave.t.unwrap() - enter.t.unwrap();
        assert!(held >= 1.0, "{e} held only {held} s");
    }
}

#[test]
fn overtaking_on_the_right_is_unexpectable() {
    let (_, events) = monitor("overtake-right", Options::default());
    let o = outcomes(&events, "closing_gap");
    assert_eq!(o[0].outcome, Some(OutcomeKind::Unexpectable));
    assert_eq!(o[0].manoeuvre.as_deref(), Some("close_pass_right"));
}

#[test]
fn an_aborted_lane_change_is_unexpectable_for_lane_change() {
    let (_, events) = monitor("abort", Options::default());
    let o = outcomes(&events, "lane_change");
    assert_eq!(o.len(), 1);
    assert_eq!(o[0].outcome, Some(OutcomeKind::Unexpectable));
    assert_eq!(o[0].manoeuvre.as_deref(), Some("change_abort"));
}

#[test]
fn no_closing_gap_while_the_left_lane_is_occupied() {
    let (frames, events) = monitor("blocked", Options::default());
    // The last time another car is in the left lane within 50 m of ego.
    let mut occupied_until = 0.0;
    for f in &frames {
        let pos = |id: &str| match f
            .objects
            .iter()
            .find(|o| o.id == id)
            .and_then(|o| o.get("pos"))
        {
            Some(tscx_model::frame::Value::Vec2(x, y)) => (x, y),
            _ => (f64::NAN, f64::NAN),
        };
        let (ex, _) = pos("ego");
        let (cx, cy) = pos("car");
        if cy > 0.0 && cy < 3.5 && (cx - ex).abs() <= 50.0 {
            occupied_until = f.t;
        }
    }
    assert!(
        occupied_until > 10.0,
        "the scenario blocks the left lane ({occupied_until})"
    );
    for e in events
        .iter()
        .filter(|e| e.kind == Kind::Enter && e.explanation.as_deref() == Some("closing_gap"))
    {
        assert!(
            e.t.unwrap() > occupied_until,
            "closing_gap at {:?} while the left lane is occupied",
            e.t
        );
    }
    // Once the lane is free, the AV overtakes.
    assert!(entered(&events).contains(&"lane_change"));
    let o = outcomes(&events, "lane_change");
    assert_eq!(o[0].outcome, Some(OutcomeKind::Expectable));
}

#[test]
fn noisy_data_does_not_flicker_with_the_recommended_debounce_and_hysteresis() {
    let (_, raw) = monitor("noisy", Options::default());
    let names = entered(&raw);
    assert!(
        names.len() > 4,
        "the noisy run flickers without them: {names:?}"
    );
    let options = Options {
        debounce: 0.3,
        hysteresis: 0.5,
        ..Options::default()
    };
    let (_, calm) = monitor("noisy", options);
    assert_eq!(
        entered(&calm),
        ["approaching", "closing_gap", "lane_change", "overtaking"]
    );
}

#[test]
fn a_run_is_deterministic_for_a_seed() {
    let s = Scenario::builtin("noisy").unwrap();
    assert_eq!(run(&s, Some(3)), run(&s, Some(3)));
    assert_ne!(run(&s, Some(3)), run(&s, Some(4)));
}

#[test]
fn lateral_motion_is_smooth_and_indicators_come_before_lane_changes() {
    let frames = run(&Scenario::builtin("overtaking").unwrap(), None);
    let ego = |f: &tscx_model::frame::Frame| {
        let o = f.objects.iter().find(|o| o.id == "ego").unwrap();
        let Some(tscx_model::frame::Value::Vec2(_, y)) = o.get("pos") else {
            panic!()
        };
        let l = o.get("indicators_left") == Some(tscx_model::frame::Value::Bool(true));
        (y, l)
    };
    let mut first_move = None;
    let mut first_indicator = None;
    for w in frames.windows(2) {
        let ((y0, _), (y1, l1)) = (ego(&w[0]), ego(&w[1]));
        // At 20 Hz and 3.5 m over 3 s no step exceeds 0.1 m.
        assert!(
            (y1 - y0).abs() < 0.1,
            "lateral jump {y0} → {y1} at {}",
            w[1].t
        );
        if l1 && first_indicator.is_none() {
            first_indicator = Some(w[1].t);
        }
        if (y1 - y0).abs() > 1e-6 && first_move.is_none() {
            first_move = Some(w[1].t);
        }
    }
    assert!(first_indicator.unwrap() < first_move.unwrap());
}

#[test]
fn bad_scenarios_are_refused_with_a_position() {
    let e = Scenario::parse("s.toml", "name = \"x\"\n[ego]\nv = \"fast\"\n").unwrap_err();
    assert!(e.0.starts_with("s.toml:3:"), "{e}");
    let e = Scenario::parse("s.toml", "name = \"x\"\nrate = 0\n[ego]\nv = 20\n").unwrap_err();
    assert!(e.0.contains("rate"), "{e}");
    let e = Scenario::parse(
        "s.toml",
        "name = \"x\"\n[ego]\nv = 20\n[[vehicles]]\nid = \"ego\"\nx = 1\nv = 1\n",
    )
    .unwrap_err();
    assert!(e.0.contains("used twice"), "{e}");
}

#[test]
fn a_scenario_on_a_curved_map_writes_map_frame_positions_and_a_car_cuts_in_smoothly() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let path = root.join("examples/scenarios/curved-cut-in.toml");
    let text = std::fs::read_to_string(&path).expect("scenario");
    let s = Scenario::parse_in("curved-cut-in", &text, path.parent().unwrap()).expect("parses");
    let net = s.network.clone().expect("the map is read");
    let frames = run(&s, None);
    let pos = |f: &tscx_model::frame::Frame, id: &str| match f.objects[f.object(id).unwrap()]
        .get("pos")
    {
        Some(tscx_model::frame::Value::Vec2(x, y)) => (x, y),
        other => panic!("{other:?}"),
    };
    // Every car is on the map's right-hand carriageway, in one of its two rightmost lanes
    // (−3 and −2), and ego's s grows with its x in the scenario.
    let mut last_s = f64::NEG_INFINITY;
    for f in &frames {
        for id in ["ego", "van", "car"] {
            let (x, y) = pos(f, id);
            let p = net
                .locate(x, y)
                .unwrap_or_else(|| panic!("{id} off the map at {}", f.t));
            assert!(
                [-3, -2].contains(&p.lane),
                "{id} in lane {} at {}",
                p.lane,
                f.t
            );
        }
        let (x, y) = pos(f, "ego");
        let p = net.locate(x, y).unwrap();
        assert!(p.chain_s > last_s);
        last_s = p.chain_s;
    }
    // The car indicates right from 1 s, moves from lane −2 to −3 between 2 and 5 s,
    // smoothly, and stops indicating.
    let lat = |f: &tscx_model::frame::Frame| {
        let (x, y) = pos(f, "car");
        net.locate(x, y).unwrap().t
    };
    let at = |t: f64| frames.iter().find(|f| (f.t - t).abs() < 1e-6).unwrap();
    let ind =
        |f: &tscx_model::frame::Frame| f.objects[f.object("car").unwrap()].get("indicators_right");
    assert_eq!(ind(at(0.5)), Some(tscx_model::frame::Value::Bool(false)));
    assert_eq!(ind(at(1.5)), Some(tscx_model::frame::Value::Bool(true)));
    assert_eq!(ind(at(6.0)), Some(tscx_model::frame::Value::Bool(false)));
    assert!((lat(at(1.9)) - -5.25).abs() < 0.01 && (lat(at(5.1)) - -8.75).abs() < 0.01);
    for w in frames.windows(2) {
        assert!(
            (lat(&w[1]) - lat(&w[0])).abs() < 0.1,
            "a jump at {}",
            w[1].t
        );
    }
    // The monitor through the map sees the overtaking of both, every outcome expectable.
    let m = model();
    let layout = tscx_monitor::Layout::new(&m);
    let spec = tscx_io::road::MapSpec {
        file: String::new(),
        objects: None,
        road: None,
        lanes: None,
        yaw: None,
    };
    let stage = tscx_io::road::RoadStage::new(
        &spec,
        tscx_map::load(&root.join("tests/fixtures/maps/three-lane-motorway.xodr")).unwrap(),
        &m,
        &layout,
        "test",
        "",
        None,
    )
    .unwrap();
    let mut mon = Monitor::new(&m, Options::default()).unwrap();
    let (mut sf, mut events, mut all) = (SlotFrame::default(), Vec::new(), Vec::new());
    for f in &frames {
        sf.fill(mon.layout(), f).unwrap();
        stage.apply(&mut sf);
        events.clear();
        mon.step(&sf, &mut events);
        all.extend(events.iter().cloned());
    }
    mon.finish(&mut all);
    assert_eq!(
        entered(&all),
        ["approaching", "closing_gap", "lane_change", "overtaking"]
    );
    assert!(
        all.iter()
            .filter(|e| e.kind == Kind::Outcome)
            .all(|e| e.outcome == Some(OutcomeKind::Expectable)),
        "{all:#?}"
    );
    // The car that cut in is the one closed in on; the van is passed after it.
    assert!(all.iter().any(|e| e.kind == Kind::Rebind));
}

#[test]
fn a_rescue_lane_opens_for_the_ambulance_unless_the_av_blocks_it() {
    let pos = |f: &tscx_model::frame::Frame, id: &str| match f.objects[f.object(id).unwrap()]
        .get("pos")
    {
        Some(tscx_model::frame::Value::Vec2(x, y)) => (x, y),
        other => panic!("{other:?}"),
    };
    // Nominal: every car moves aside by 1 m (right of the rescue lane to the right, the
    // left lane to the left), the ambulance passes all of them, and they return.
    let frames = run(&Scenario::builtin("rescue-lane").unwrap(), None);
    let at = |t: f64| frames.iter().find(|f| (f.t - t).abs() < 1e-6).unwrap();
    let mid = at(12.0);
    for (id, y) in [
        ("ego", 0.75),
        ("ahead", 0.75),
        ("right", -2.75),
        ("left", 6.25),
    ] {
        assert!(
            (pos(mid, id).1 - y).abs() < 1e-3,
            "{id} at {:?}",
            pos(mid, id)
        );
    }
    assert!((pos(mid, "ambulance").1 - tscx_sim::Y_LEFT).abs() < 1e-9);
    let end = frames.last().unwrap();
    for id in ["ego", "ahead", "right", "left"] {
        assert!(pos(end, "ambulance").0 > pos(end, id).0 + 20.0, "{id}");
        assert!(
            (pos(end, id).1 - pos(at(0.0), id).1).abs() < 1e-3,
            "{id} is back"
        );
    }
    assert!(
        (pos(end, "ego").1 - 1.75).abs() < 1e-3,
        "ego back in its lane"
    );
    assert_eq!(
        end.objects[end.object("road").unwrap()].class,
        "TripleLane",
        "a three-lane road"
    );
    // Deviant: the AV stays in its lane's middle, and the ambulance cannot pass it.
    let frames = run(&Scenario::builtin("rescue-lane-stay").unwrap(), None);
    for f in &frames {
        assert!(pos(f, "ambulance").0 < pos(f, "ego").0, "passed at {}", f.t);
        assert!((pos(f, "ego").1 - 1.75).abs() < 1e-3);
    }
    // A middle lane needs three lanes.
    let e =
        Scenario::parse("s.toml", "name = \"x\"\n[ego]\nv = 20\nlane = \"middle\"\n").unwrap_err();
    assert!(e.0.contains("three-lane"), "{e}");
}

#[test]
fn at_sea_frames_are_in_the_own_ships_frame_and_vessels_change_course() {
    let num = |f: &tscx_model::frame::Frame, id: &str, a: &str| match f.objects
        [f.object(id).unwrap()]
    .get(a)
    {
        Some(tscx_model::frame::Value::Num(n)) => n,
        other => panic!("{other:?}"),
    };
    let at = |frames: &[tscx_model::frame::Frame], t: f64| {
        frames
            .iter()
            .find(|f| (f.t - t).abs() < 1e-6)
            .cloned()
            .unwrap()
    };
    // A vessel 1 km east of us, heading north as we do, turns west at 10 s.
    let text = "name = \"x\"\nduration = 90.0\nrate = 2\n[ego]\nv = 5.0\n[policy]\ncolreg = \"stand-on\"\n[[vessels]]\nid = \"ship\"\nx = 1000.0\ny = 0.0\nv = 5.0\ncourse = 0.0\n[[vessels.turns]]\nat = 10.0\nto = 270.0\n";
    let s = Scenario::parse("s.toml", text).expect("parses");
    let frames = run(&s, None);
    let pos = |f: &tscx_model::frame::Frame, id: &str| match f.objects[f.object(id).unwrap()]
        .get("pos")
    {
        Some(tscx_model::frame::Value::Vec2(x, y)) => (x, y),
        other => panic!("{other:?}"),
    };
    let f0 = at(&frames, 5.0);
    // Abeam to starboard (y < 0), on our course; ego at the origin.
    assert_eq!(pos(&f0, "ego"), (0.0, 0.0));
    assert!((pos(&f0, "ship").0).abs() < 1e-6 && (pos(&f0, "ship").1 + 1000.0).abs() < 1e-6);
    assert!(num(&f0, "ship", "course").abs() < 1e-9);
    // It turns to port (a negative rate of turn) at 1.5°/s, the default turn rate, and
    // after 60 s heads west: 270° relative to our course.
    let f1 = at(&frames, 15.0);
    assert!((num(&f1, "ship", "turn") + 1.5f64.to_radians()).abs() < 1e-6);
    let f2 = at(&frames, 80.0);
    assert!((num(&f2, "ship", "course") - 270f64.to_radians()).abs() < 1e-6);
    assert_eq!(num(&f2, "ego", "turn"), 0.0, "we stand on");
    // The course is always in [0, 2π).
    for f in &frames {
        for o in &f.objects {
            let c = num(f, &o.id, "course");
            assert!((0.0..std::f64::consts::TAU).contains(&c), "{c} at {}", f.t);
        }
    }
    // A scenario at sea with road vehicles is refused.
    let e = Scenario::parse(
        "s.toml",
        &format!("{text}[[vehicles]]\nid = \"car\"\nx = 1.0\nv = 1.0\n"),
    )
    .unwrap_err();
    assert!(e.0.contains("at sea"), "{e}");
}

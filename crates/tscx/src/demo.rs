//! `tscx demo`: the embedded simulator at real time × speed, monitored frame by frame, with
//! the live dashboard; or, `--headless`, as fast as possible with an event summary.

use std::io::{IsTerminal, Write};
use std::net::TcpListener;
use std::time::{Duration, Instant};

use serde_json::json;
use tscx_dashboard::Hub;
use tscx_model::frame::{Frame, Value};
use tscx_model::Model;
use tscx_monitor::uncertain::Monitoring;
use tscx_monitor::{Event, Kind, SlotFrame};
use tscx_sim::{Scenario, Simulation};

use crate::args::{Common, Error, EXIT_OK, EXIT_SPEC};
use crate::spec::{self, Loaded};

/// What the page needs of the spec: every explanation with its context and manoeuvres, as
/// formulas and as text.
pub fn spec_json(model: &Model, scenario: &Scenario) -> serde_json::Value {
    let manoeuvre = |m: &tscx_model::ManoeuvreId| {
        let man = &model.manoeuvres[m.0];
        json!({
            "name": man.name,
            "description": man.description,
            "formula": model.chart_to_lines(&man.chart),
            "text": model.chart_text(&man.chart),
            "svg": tscx_render::chart(model, &man.chart).document(),
        })
    };
    let explanations: Vec<serde_json::Value> = model
        .explanations
        .iter()
        .map(|e| {
            let s = &model.situations[e.context.0];
            json!({
                "name": e.name,
                "title": e.description,
                "context": {
                    "name": s.name,
                    "description": s.description,
                    "formula": model.node_to_lines(s.node),
                    "text": model.node_text(s.node),
                    "svg": tscx_render::node(model, s.node).document(),
                },
                "expectable": e.expectable.iter().map(manoeuvre).collect::<Vec<_>>(),
                "unexpectable": e.unexpectable.iter().map(manoeuvre).collect::<Vec<_>>(),
            })
        })
        .collect();
    let colours: serde_json::Map<String, serde_json::Value> = model
        .roles
        .iter()
        .zip(&model.symbols.role_colours)
        .filter_map(|(r, c)| c.as_ref().map(|c| (r.name.clone(), c.clone().into())))
        .collect();
    // Each road class's lane lines, from right to left: the page draws the road from them.
    let roads: serde_json::Map<String, serde_json::Value> = (model.classes.iter())
        .filter(|c| !c.lanes.is_empty())
        .map(|c| {
            let mut lines: Vec<&str> = Vec::new();
            for l in &c.lanes {
                for a in [l.lo, l.hi] {
                    let name = c.attrs[a.0].name.as_str();
                    if !lines.contains(&name) {
                        lines.push(name);
                    }
                }
            }
            (c.name.clone(), json!(lines))
        })
        .collect();
    // At sea the page draws a plot round the own ship instead of a road.
    let sea = model.symbols.classes[model.roles[0].class.0].shape == "ship";
    json!({
        "scenario": {"name": scenario.name, "description": scenario.description, "duration": scenario.duration},
        "colours": colours,
        "roads": roads,
        "sea": sea,
        "explanations": explanations,
    })
}

/// A frame for the page with the explanations that possibly (not certainly) hold on it
/// under the monitor's error model: the page words them "probably".
fn with_possible(mut frame: serde_json::Value, monitor: &dyn Monitoring) -> String {
    let possible = monitor.possible_now();
    if !possible.is_empty() {
        frame["possible"] = json!(possible);
    }
    frame.to_string()
}

/// A frame for the bird's-eye view: vehicles (objects with a position) and the objects
/// without one (the road, with its lane lines by name: the page knows each road class's
/// lines from the spec).
pub fn frame_json(f: &Frame) -> String {
    frame_value(f).to_string()
}

/// [`frame_json`] before it is written out, for the views that add to it.
fn frame_value(f: &Frame) -> serde_json::Value {
    let mut objects = Vec::new();
    let mut fixed = Vec::new();
    for o in &f.objects {
        let num = |k: &str| match o.get(k) {
            Some(Value::Num(n)) => Some(n),
            _ => None,
        };
        let on = |k: &str| o.get(k) == Some(Value::Bool(true));
        if let Some(Value::Vec2(x, y)) = o.get("pos") {
            objects.push(json!({"id": o.id, "class": o.class, "x": x, "y": y, "v": num("v").unwrap_or(0.0), "l": on("indicators_left"), "r": on("indicators_right"), "siren": on("siren"), "course": num("course")}));
        } else {
            let values: serde_json::Map<String, serde_json::Value> = (o.attrs.iter())
                .filter_map(|(k, v)| match v {
                    Value::Num(n) => Some((k.clone(), json!(n))),
                    _ => None,
                })
                .collect();
            fixed.push(json!({"id": o.id, "class": o.class, "values": values}));
        }
    }
    json!({"t": f.t, "objects": objects, "fixed": fixed})
}

/// The page's server on `--bind`:`--port`, in a thread of its own: the hub to publish
/// to, and the page's address.
fn serve_page(c: &Common, spec: serde_json::Value) -> Result<(Hub, String), Error> {
    let addr = c.bind.as_deref().unwrap_or("127.0.0.1");
    let port = c.port.unwrap_or(8080);
    let listener = TcpListener::bind((addr, port)).map_err(|e| {
        format!("cannot listen on {addr}:{port}: {e}; choose another port with --port")
    })?;
    let local = listener.local_addr().map_err(|e| e.to_string())?;
    let hub = Hub::new(spec.to_string());
    let server = hub.clone();
    // A name given to --bind is one more the page may be asked for by.
    let hosts = tscx_dashboard::Hosts {
        names: (addr.parse::<std::net::IpAddr>().is_err())
            .then(|| addr.to_string())
            .into_iter()
            .collect(),
    };
    std::thread::spawn(move || tscx_dashboard::serve(listener, server, hosts));
    let host = if local.ip().is_unspecified() {
        "127.0.0.1".to_string()
    } else {
        local.ip().to_string()
    };
    Ok((hub, format!("http://{host}:{}/", local.port())))
}

/// A recording's frames, read whole: as read (the map's frame, for the picture) and as the
/// monitor sees them (road coordinates, when the mapping names a map).
struct Recording {
    raw: Vec<SlotFrame>,
    road: Vec<SlotFrame>,
}

fn read_recording(
    c: &Common,
    model: &Model,
    layout: &tscx_monitor::Layout,
) -> Result<(Recording, Option<Box<tscx_io::road::RoadStage>>), Error> {
    let mut src = crate::monitor::open_input(c, model, layout)?;
    let mut rec = Recording {
        raw: Vec::new(),
        road: Vec::new(),
    };
    let mut sf = SlotFrame::default();
    let road = src.take_road();
    while let Some(read) =
        crate::monitor::next_raw(&mut src, layout, &mut sf, " (left out of the replay)")?
    {
        if !read {
            continue;
        }
        let mut on_road = sf.clone();
        if let Some(r) = road.as_deref() {
            r.apply(&mut on_road);
        }
        rec.raw.push(sf.clone());
        rec.road.push(on_road);
    }
    if rec.raw.is_empty() {
        return Err("the recording has no frame to replay".to_string().into());
    }
    Ok((rec, road))
}

/// The bird's-eye view of a recorded frame: road coordinates, and with a map the map's
/// lanes around ego (lines sampled every 4 m, 40 m behind to 80 m ahead) and every car's
/// map position, in a frame turned so that the road at ego points right.
fn replay_frame_json(
    layout: &tscx_monitor::Layout,
    raw: &SlotFrame,
    on_road: &SlotFrame,
    road: Option<&tscx_io::road::RoadStage>,
) -> String {
    let f = on_road.to_frame(layout, "ego");
    let mut v = frame_value(&f);
    let Some(stage) = road else {
        return v.to_string();
    };
    let net = stage.network();
    let raw = raw.to_frame(layout, "ego");
    let pos = |f: &Frame, id: &str| match f.objects.iter().find(|o| o.id == id)?.get("pos") {
        Some(Value::Vec2(x, y)) => Some((x, y)),
        _ => None,
    };
    let Some((ex, ey)) = pos(&raw, &raw.ego) else {
        return v.to_string();
    };
    let Some(at) = net.locate(ex, ey) else {
        return v.to_string();
    };
    let ch = net.chain(at.road);
    let mut lines: Vec<(f64, Vec<(f64, f64)>)> = Vec::new();
    let side = at.lane.signum();
    for k in -10..=20 {
        let cs = at.chain_s + 4.0 * k as f64;
        let Some((ri, s)) = net.chain_road(ch.id, cs) else {
            continue;
        };
        let dir = net.chain(ri).dir;
        // Ego's side of this road, and its edges across ego's direction of travel.
        let mut edges: Vec<f64> = (net
            .driving_edges(ri, s, Some(side * (dir * ch.dir) as i32))
            .iter())
        .map(|t| t * dir)
        .collect();
        edges.sort_by(|a, b| a.total_cmp(b));
        for (i, t) in edges.iter().enumerate() {
            let p = net.to_map(ri, s, t * dir);
            match lines.get_mut(i) {
                Some(l) => l.1.push(p),
                None => lines.push((*t, vec![p])),
            }
        }
    }
    let n = lines.len();
    let lines: Vec<serde_json::Value> = lines
        .into_iter()
        .enumerate()
        .map(|(i, (_, pts))| json!({"dashed": i > 0 && i + 1 < n, "pts": pts.iter().map(|p| [p.0, p.1]).collect::<Vec<_>>()}))
        .collect();
    let hdg = if ch.dir > 0.0 {
        at.hdg
    } else {
        at.hdg + std::f64::consts::PI
    };
    if let Some(objs) = v["objects"].as_array_mut() {
        for o in objs {
            if let Some((x, y)) = o["id"].as_str().and_then(|id| pos(&raw, id)) {
                o["mx"] = x.into();
                o["my"] = y.into();
            }
        }
    }
    v["map"] = json!({"ego": [ex, ey], "hdg": hdg, "lines": lines});
    v.to_string()
}

/// `tscx demo --input FILE`: a recording replayed at real time × `--speed` on the page,
/// with a scrubber (`/api/seek`) and, with a map, the real lanes around the car.
fn replay(
    c: &Common,
    model: &Model,
    file: &tscx_model::SourceFile,
    spec_path: &str,
) -> Result<u8, Error> {
    let layout = tscx_monitor::Layout::new(model);
    let (rec, road) = read_recording(c, model, &layout)?;
    let input = c.input.as_deref().unwrap_or("-");
    let speed = c.speed.unwrap_or(1.0);
    if !(speed > 0.0 && speed.is_finite()) {
        return Err(format!("--speed {speed} must be positive").into());
    }
    let (t0, t1) = (rec.road[0].t, rec.road[rec.road.len() - 1].t);
    let scenario = Scenario {
        name: input.to_string(),
        description: format!("a recording of {} frames, {:.1} s", rec.road.len(), t1 - t0),
        duration: t1 - t0,
        ..Scenario::parse("overtaking", tscx_sim::BUILTIN[0].1).map_err(|e| e.to_string())?
    };
    let opts = crate::monitor::options_for(model, c);
    let new_monitor = || {
        crate::monitor::new_monitor(model, Some(file), opts.clone())
            .map_err(|e| Error::Usage(format!("{spec_path}: {e}")))
    };
    let color = std::io::stdout().is_terminal();
    let mut stdout = std::io::stdout();
    let mut history =
        crate::history::open(c, model, file, spec_path, &crate::history::source_of(c))?;
    if c.headless {
        let mut monitor = new_monitor()?;
        let mut drive = crate::history::recorder(&mut history, model, &layout)?;
        let mut events = Vec::new();
        for f in &rec.road {
            events.clear();
            monitor.step(f, &mut events);
            if let Some(d) = drive.as_mut() {
                d.step(Some(f), &mut events)?;
            }
            for e in &events {
                print_event(&mut stdout, e, color)?;
            }
        }
        events.clear();
        monitor.finish(&mut events);
        if let Some(d) = drive.as_mut() {
            d.step(None, &mut events)?;
        }
        for e in &events {
            print_event(&mut stdout, e, color)?;
        }
        if let Some(d) = drive.take() {
            d.finish()?;
        }
        drop(drive);
        if let Some(h) = history {
            h.close()?;
        }
        return Ok(EXIT_OK);
    }
    let mut spec = spec_json(model, &scenario);
    spec["replay"] = json!({"t0": t0, "t1": t1});
    let (hub, url) = serve_page(c, spec)?;
    writeln!(
        stdout,
        "tscx demo: open {url}  (replaying `{input}`, {speed}× real time; Ctrl-C ends)"
    )?;
    stdout.flush()?;
    let mut round = 0u64;
    let mut from = 0usize;
    loop {
        round += 1;
        let mut monitor = new_monitor()?;
        hub.reset(&json!({"round": round}).to_string());
        // Each replay from the start is a drive of the history; one that starts from a
        // seek is not (it would count the part before the seek twice).
        let mut drive = match from {
            0 => crate::history::recorder(&mut history, model, &layout)?,
            _ => None,
        };
        let mut events = Vec::new();
        let (mut start, mut i, mut base) = (Instant::now(), 0usize, t0);
        while i < rec.road.len() {
            if let Some(ts) = hub.take_seek() {
                // Start over and run up to the time asked for without waiting.
                from = rec.road.iter().position(|f| f.t >= t0 + ts).unwrap_or(0);
                break;
            }
            let (raw, f) = (&rec.raw[i], &rec.road[i]);
            if i >= from {
                let due = start + Duration::from_secs_f64((f.t - base).max(0.0) / speed);
                if let Some(wait) = due.checked_duration_since(Instant::now()) {
                    std::thread::sleep(wait.min(Duration::from_millis(200)));
                    if Instant::now() < due {
                        continue;
                    }
                }
            } else if i + 1 == from {
                (start, base) = (Instant::now(), f.t);
            }
            events.clear();
            monitor.step(f, &mut events);
            if let Some(d) = drive.as_mut() {
                d.step(Some(f), &mut events)?;
            }
            for e in &events {
                if i >= from {
                    print_event(&mut stdout, e, color)?;
                }
                hub.event(&e.to_json().to_string());
            }
            // From the time asked for on: a frame before it would show the page a
            // moment earlier than the scrubber says.
            if i >= from {
                hub.frame(&replay_frame_json(&layout, raw, f, road.as_deref()));
            }
            i += 1;
        }
        if i < rec.road.len() {
            // A drive cut short by a seek keeps what it recorded, without `finished`.
            continue;
        }
        events.clear();
        monitor.finish(&mut events);
        if let Some(d) = drive.as_mut() {
            d.step(None, &mut events)?;
        }
        for e in &events {
            print_event(&mut stdout, e, color)?;
            hub.event(&e.to_json().to_string());
        }
        if let Some(d) = drive.take() {
            d.finish()?;
        }
        writeln!(stdout, "— end of the recording; it starts again in 5 s —")?;
        from = 0;
        let wait = Instant::now() + Duration::from_secs_f64(5.0 / speed.max(1.0));
        while Instant::now() < wait {
            if let Some(ts) = hub.take_seek() {
                from = rec.road.iter().position(|f| f.t >= t0 + ts).unwrap_or(0);
                break;
            }
            std::thread::sleep(Duration::from_millis(50));
        }
    }
}

/// One simulated frame into the monitor (and the report's recorder); whether it was a
/// frame of the model.
fn feed(
    monitor: &mut dyn Monitoring,
    sf: &mut SlotFrame,
    frame: &Frame,
    events: &mut Vec<Event>,
    rec: Option<&mut tscx_render::report::Recorder>,
) -> bool {
    match sf.fill(monitor.layout(), frame) {
        Ok(()) => {
            monitor.step_frame(sf, events);
            if let Some(r) = rec {
                r.record(sf);
            }
            true
        }
        Err(e) => {
            monitor.bad_frame_at(Some(frame.t), "", &e.to_string(), events);
            false
        }
    }
}

fn print_event(out: &mut impl Write, e: &Event, color: bool) -> std::io::Result<()> {
    writeln!(out, "{}", e.to_text(color))?;
    out.flush()
}

pub fn run(c: &Common) -> Result<u8, Error> {
    let spec_path = c.spec.as_deref().unwrap_or("builtin:overtaking");
    let (model, file) = match spec::load(spec_path, &c.params, true)? {
        Loaded::SpecErrors => return Ok(EXIT_SPEC),
        Loaded::Model(m, f, _) => (m, f),
    };
    if c.input.is_some() {
        if !c.errors.is_empty()
            || c.enter_on.is_some()
            || c.look_ahead.is_some()
            || c.motion.is_some()
        {
            return Err(String::from("tscx demo --input replays a recording as it was monitored; monitor it under an error model or with a look-ahead with tscx monitor --input … --error … --look-ahead …").into());
        }
        if c.scenario.is_some() || c.seed.is_some() || c.duration.is_some() {
            return Err("tscx demo --input replays a recording: --scenario, --seed and --duration are for the simulator".to_string().into());
        }
        return replay(c, &model, &file, spec_path);
    }
    let mut scenario = crate::simulate::scenario(c, "overtaking")?;
    if c.ros2 {
        scenario.name = "live ROS 2 topics".into();
        scenario.description = "frames from the ROS 2 graph, through --map".into();
    }
    let speed = c.speed.unwrap_or(1.0);
    if !(speed > 0.0 && speed.is_finite()) {
        return Err(format!("--speed {speed} must be positive").into());
    }
    let opts = crate::monitor::options_for(&model, c);
    let em = crate::monitor::error_model(c, &model)?;
    if c.ros2 && (c.look_ahead.is_some() || c.motion.is_some()) {
        return Err(String::from("tscx demo --ros2 shows live topics as they are; predict on them with tscx monitor --ros2 --look-ahead …").into());
    }
    if !em.is_empty() && c.ros2 {
        return Err(String::from("tscx demo --ros2 shows live topics as they are; monitor them under an error model with tscx monitor --ros2 --error …").into());
    }
    let new_monitor = || {
        crate::monitor::any_monitor(c, &model, Some(&file), &em, opts.clone())
            .map_err(|e| Error::Usage(format!("{spec_path}: {e}")))
    };
    let color = std::io::stdout().is_terminal();
    let mut stdout = std::io::stdout();
    let mut history =
        crate::history::open(c, &model, &file, spec_path, &crate::history::source_of(c))?;
    if c.headless {
        return headless(&model, &scenario, c, new_monitor()?, color, history);
    }
    let (hub, url) = serve_page(c, spec_json(&model, &scenario))?;
    writeln!(
        stdout,
        "tscx demo: open {url}  (scenario `{}`, {speed}× real time; Ctrl-C ends)",
        scenario.name
    )?;
    stdout.flush()?;
    if c.ros2 {
        return live(c, &model, &hub, new_monitor()?, color, history);
    }
    let mut round = 0u64;
    loop {
        round += 1;
        let mut monitor = new_monitor()?;
        let mut predictor = crate::monitor::predictor(c, &model, &*monitor)?;
        let mut sim = Simulation::new(scenario.clone(), c.seed.map(|s| s + round - 1));
        hub.reset(&json!({"round": round}).to_string());
        let layout = monitor.layout().clone();
        let mut drive = crate::history::recorder(&mut history, &model, &layout)?;
        let start = Instant::now();
        let mut sf = SlotFrame::default();
        let mut events = Vec::new();
        // The first drive goes into the report, if one is asked for.
        let mut rec = match (&c.report, round) {
            (Some(_), 1) => Some(crate::pictures::recorder(c, monitor.layout())?),
            _ => None,
        };
        let mut all = Vec::new();
        while let Some(frame) = sim.next_frame() {
            let due = start + Duration::from_secs_f64(frame.t / speed);
            if let Some(wait) = due.checked_duration_since(Instant::now()) {
                std::thread::sleep(wait);
            }
            events.clear();
            let stepped = feed(&mut *monitor, &mut sf, &frame, &mut events, rec.as_mut());
            if let Some(p) = predictor.as_mut() {
                p.step(monitor.reporting(), &sf, &mut events);
            }
            if let Some(d) = drive.as_mut() {
                d.step(stepped.then_some(&sf), &mut events)?;
            }
            for e in &events {
                print_event(&mut stdout, e, color)?;
                hub.event(&e.to_json().to_string());
            }
            if rec.is_some() {
                all.extend(events.iter().cloned());
            }
            hub.frame(&with_possible(frame_value(&frame), &*monitor));
        }
        events.clear();
        monitor.finish_stream(&mut events);
        if let Some(d) = drive.as_mut() {
            d.step(None, &mut events)?;
        }
        for e in &events {
            print_event(&mut stdout, e, color)?;
            hub.event(&e.to_json().to_string());
        }
        if let Some(d) = drive.take() {
            d.finish()?;
        }
        drop(drive);
        if let (Some(r), Some(path)) = (&rec, &c.report) {
            all.extend(events.iter().cloned());
            let html = r.html(
                &model,
                format!("tscx demo, scenario `{}`", scenario.name),
                &all,
                monitor.statistics(),
                None,
            );
            crate::pictures::write(path, &html)?;
            writeln!(stdout, "report of the drive: {path}")?;
        }
        writeln!(stdout, "— end of the drive; it starts again in 5 s —")?;
        std::thread::sleep(Duration::from_secs_f64(5.0 / speed.max(1.0)));
    }
}

/// `tscx demo --ros2`: the page fed by live topics; events also go out on /tscx/events.
fn live(
    c: &Common,
    model: &Model,
    hub: &Hub,
    mut monitor: Box<dyn Monitoring>,
    color: bool,
    mut history: Option<crate::history::History>,
) -> Result<u8, Error> {
    let mut src = crate::monitor::open_input(c, model, monitor.layout())?;
    let mut stdout = std::io::stdout();
    hub.reset(&json!({"round": 1}).to_string());
    let layout = monitor.layout().clone();
    let mut drive = crate::history::recorder(&mut history, model, &layout)?;
    let (mut sf, mut events) = (SlotFrame::default(), Vec::new());
    while let Some(stepped) =
        crate::monitor::next_into(&mut src, &mut *monitor, &mut sf, &mut events)?
    {
        if let Some(d) = drive.as_mut() {
            d.step(stepped.then_some(&sf), &mut events)?;
        }
        for e in &events {
            print_event(&mut stdout, e, color)?;
            hub.event(&e.to_json().to_string());
        }
        crate::monitor::publish(&src, &events)?;
        if let Some(f) = src.last_frame() {
            hub.frame(&frame_json(f));
        }
    }
    events.clear();
    monitor.finish_stream(&mut events);
    if let Some(d) = drive.as_mut() {
        d.step(None, &mut events)?;
    }
    for e in &events {
        print_event(&mut stdout, e, color)?;
        hub.event(&e.to_json().to_string());
    }
    crate::monitor::publish(&src, &events)?;
    if let Some(d) = drive.take() {
        d.finish()?;
    }
    drop(drive);
    if let Some(h) = history {
        h.close()?;
    }
    Ok(EXIT_OK)
}

fn headless(
    model: &Model,
    scenario: &Scenario,
    c: &Common,
    mut monitor: Box<dyn Monitoring>,
    color: bool,
    mut history: Option<crate::history::History>,
) -> Result<u8, Error> {
    let mut out = std::io::stdout();
    let mut sim = Simulation::new(scenario.clone(), c.seed);
    let layout = monitor.layout().clone();
    let mut drive = crate::history::recorder(&mut history, model, &layout)?;
    let mut sf = SlotFrame::default();
    let mut all = Vec::new();
    let mut events = Vec::new();
    let mut rec = match &c.report {
        Some(_) => Some(crate::pictures::recorder(c, monitor.layout())?),
        None => None,
    };
    let started = Instant::now();
    let mut predictor = crate::monitor::predictor(c, model, &*monitor)?;
    while let Some(frame) = sim.next_frame() {
        events.clear();
        let stepped = feed(&mut *monitor, &mut sf, &frame, &mut events, rec.as_mut());
        if let Some(p) = predictor.as_mut() {
            p.step(monitor.reporting(), &sf, &mut events);
        }
        if let Some(d) = drive.as_mut() {
            d.step(stepped.then_some(&sf), &mut events)?;
        }
        all.extend(events.iter().cloned());
    }
    events.clear();
    monitor.finish_stream(&mut events);
    if let Some(d) = drive.as_mut() {
        d.step(None, &mut events)?;
    }
    all.extend(events);
    if let Some(d) = drive.take() {
        d.finish()?;
    }
    drop(drive);
    if let Some(h) = history {
        h.close()?;
    }
    if let (Some(r), Some(path)) = (&rec, &c.report) {
        let html = r.html(
            model,
            format!("tscx demo --headless, scenario `{}`", scenario.name),
            &all,
            monitor.statistics(),
            None,
        );
        crate::pictures::write(path, &html)?;
    }
    for e in &all {
        print_event(&mut out, e, color)?;
    }
    let wall = started.elapsed().as_secs_f64();
    writeln!(
        out,
        "\nsummary of scenario `{}` ({} frames, {:.1} s simulated in {:.3} s):",
        scenario.name,
        monitor.statistics().frames,
        scenario.duration,
        wall
    )?;
    for e in &model.explanations {
        let entered: Vec<f64> = all
            .iter()
            .filter(|x| x.kind == Kind::Enter && x.explanation.as_deref() == Some(&e.name))
            .filter_map(|x| x.t)
            .collect();
        let outcomes: Vec<String> = all
            .iter()
            .filter(|x| x.kind == Kind::Outcome && x.explanation.as_deref() == Some(&e.name))
            .map(|x| match (&x.manoeuvre, x.lead_time, x.outcome) {
                (Some(m), Some(l), Some(k)) => format!("{} ({m}, lead time {l:.2} s)", k.name()),
                (Some(m), None, Some(k)) => format!("{} ({m}, no onset)", k.name()),
                (_, _, Some(k)) => k.name().to_string(),
                _ => "none".into(),
            })
            .collect();
        let when = if entered.is_empty() {
            "never entered".to_string()
        } else {
            format!(
                "entered at {}",
                entered
                    .iter()
                    .map(|t| format!("{t:.2} s"))
                    .collect::<Vec<_>>()
                    .join(", ")
            )
        };
        writeln!(
            out,
            "  {:<14} {when}; {}",
            e.name,
            if outcomes.is_empty() {
                "no outcome".into()
            } else {
                outcomes.join(", ")
            }
        )?;
    }
    let uncovered = monitor.statistics().uncovered_share() * 100.0;
    writeln!(out, "  uncovered (⊥): {uncovered:.1} % of the drive")?;
    if let Some(path) = &c.report {
        writeln!(out, "  report: {path}")?;
    }
    Ok(EXIT_OK)
}

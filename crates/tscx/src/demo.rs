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
use crate::spec::{self, Loaded, Need};

/// What the page needs of the spec: every explanation with its context and manoeuvres, as
/// formulas and as text.
pub fn spec_json(
    model: &Model,
    scenario: &Scenario,
    words: &PageWords,
    view: &str,
) -> serde_json::Value {
    let names = tscx_words::Names::passenger(model).with_phrases(model);
    let manoeuvre = |m: &tscx_model::ManoeuvreId| {
        let man = &model.manoeuvres[m.0];
        let mut nodes = Vec::new();
        man.chart.nodes(&mut nodes);
        // The passenger sees where the manoeuvre ends: its last node.
        let goal = nodes
            .last()
            .map(|n| passenger_svg(model, &names, words.lang, *n));
        json!({
            "name": man.name,
            "description": man.description,
            "formula": model.chart_to_lines(&man.chart),
            "text": model.chart_text(&man.chart),
            "svg": tscx_render::chart(model, &man.chart).document(),
            "goal_svg": goal,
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
                    "passenger_svg": passenger_svg(model, &names, words.lang, s.node),
                },
                "expectable": e.expectable.iter().map(manoeuvre).collect::<Vec<_>>(),
                "unexpectable": e.unexpectable.iter().map(manoeuvre).collect::<Vec<_>>(),
            })
        })
        .collect();
    let mut explanations = explanations;
    for (i, v) in explanations.iter_mut().enumerate() {
        let (_, x) = passenger_words(model, words.lang, &words.labels, i, &[]);
        v["words"] = words_json(&x);
    }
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
        "lang": words.lang.code(),
        "view": view,
        "speak": words.speak,
    })
}

/// How the page words explanations: the language, whether it speaks them, and what the
/// mapping calls objects.
#[derive(Clone)]
pub struct PageWords {
    pub lang: tscx_words::Lang,
    pub speak: bool,
    pub labels: std::sync::Arc<Labels>,
}

/// How a passenger calls an object, where the mapping of the data says so (`label`).
#[derive(Default)]
pub enum Labels {
    /// No mapping, or none that names any.
    #[default]
    None,
    /// A CSV mapping's objects.
    Csv(std::collections::BTreeMap<String, String>),
    /// A ROS 2 mapping's objects and arrays.
    Ros(Box<tscx_ros2::RosMapping>),
}

impl Labels {
    /// The labels of `--map`, if it gives any. A mapping that does not parse gives none:
    /// reading the data reports why.
    pub fn of(c: &Common, model: &Model) -> Labels {
        let Some(path) = c.map.as_deref() else {
            return Labels::None;
        };
        let Ok(text) = std::fs::read_to_string(path) else {
            return Labels::None;
        };
        if let Ok(m) = tscx_ros2::RosMapping::parse(path, &text, model) {
            return Labels::Ros(Box::new(m));
        }
        let layout = tscx_monitor::Layout::new(model);
        match tscx_io::Mapping::parse(path, &text, &layout) {
            Ok(m) => Labels::Csv(m.labels),
            Err(_) => Labels::None,
        }
    }

    fn get(&self, id: &str) -> Option<&str> {
        match self {
            Labels::None => None,
            Labels::Csv(m) => m.get(id).map(String::as_str),
            Labels::Ros(m) => m.label_of(id),
        }
    }
}

/// The page's view: the passenger's, unless the words are for an engineer or assessor.
fn page_view(c: &Common) -> &'static str {
    match c.audience {
        Some(tscx_words::Audience::Engineer | tscx_words::Audience::Assessor) => "engineer",
        _ => "passenger",
    }
}

impl PageWords {
    pub fn of(c: &Common, model: &Model) -> PageWords {
        PageWords {
            lang: c.lang.unwrap_or(tscx_words::Lang::En),
            speak: c.speak && crate::speech::available(),
            labels: std::sync::Arc::new(Labels::of(c, model)),
        }
    }
}

/// One explanation shown and spoken: when its utterance ends at real time (`--speed 1`),
/// and when the manoeuvre it announced began.
pub struct Heard {
    pub explanation: String,
    pub shown: f64,
    pub ends: f64,
    /// The onset of the manoeuvre that followed; `None` when there was none or the
    /// context already implied it.
    pub began: Option<f64>,
}

/// Every explanation entered, with its utterance timed by espeak-ng.
pub fn heard(
    model: &Model,
    lang: tscx_words::Lang,
    labels: &Labels,
    all: &[tscx_monitor::Event],
) -> Result<Vec<Heard>, String> {
    use tscx_monitor::event::Kind;
    let mut out = Vec::new();
    for (k, e) in all.iter().enumerate() {
        let (Kind::Enter, Some(name), Some(t)) = (e.kind, e.explanation.as_deref(), e.t) else {
            continue;
        };
        let Some(i) = model.explanations.iter().position(|x| x.name == name) else {
            continue;
        };
        let (_, x) = passenger_words(model, lang, labels, i, &e.binding);
        let wav = crate::speech::wav_bytes(&x.spoken, lang)?;
        let d = crate::speech::duration(&wav).ok_or("espeak-ng wrote no readable WAV file")?;
        let began = all[k + 1..]
            .iter()
            .find(|o| o.kind == Kind::Outcome && o.explanation.as_deref() == Some(name))
            .and_then(|o| o.onset);
        out.push(Heard {
            explanation: name.to_string(),
            shown: t,
            ends: t + d,
            began,
        });
    }
    Ok(out)
}

fn spoken_timing(
    out: &mut impl Write,
    model: &Model,
    lang: tscx_words::Lang,
    all: &[tscx_monitor::Event],
) -> Result<(), Error> {
    if !crate::speech::available() {
        writeln!(
            out,
            "\nspoken explanations: espeak-ng is not installed, so they are not timed"
        )?;
        return Ok(());
    }
    writeln!(out, "\nspoken explanations (espeak-ng, at real time):")?;
    for h in heard(model, lang, &Labels::None, all).map_err(Error::from)? {
        // Hundredths: frames come every 0.05 s, and the margin can be a frame or two.
        let verdict = match h.began {
            Some(b) if h.ends <= b => {
                format!(
                    "manoeuvre began {b:.2} s: heard before it, {:.2} s ahead",
                    b - h.ends
                )
            }
            Some(b) => format!("manoeuvre began {b:.2} s: NOT heard before it"),
            None => "no manoeuvre onset followed".to_string(),
        };
        writeln!(
            out,
            "  {:<16} shown {:>6.2} s, utterance ends {:>6.2} s, {verdict}",
            h.explanation, h.shown, h.ends
        )?;
    }
    Ok(())
}

/// A TSC picture for a passenger: objects named as people call them ("we", "van"), in
/// the passenger's language.
fn passenger_svg(
    model: &Model,
    names: &tscx_words::Names,
    lang: tscx_words::Lang,
    node: tscx_model::NodeId,
) -> String {
    struct Said<'a> {
        model: &'a Model,
        names: &'a tscx_words::Names,
        lang: tscx_words::Lang,
    }
    impl tscx_render::Plain for Said<'_> {
        fn object(&self, role: tscx_model::RoleId) -> String {
            self.names.get(role).short(self.lang)
        }
        fn nowhere(&self, class: tscx_model::ClassId, within: Option<&str>) -> String {
            let none = tscx_words::names::noun(&self.model.classes[class.0].name).none(self.lang);
            match (within, self.lang) {
                (None, _) => none,
                (Some(w), tscx_words::Lang::En) => format!("{none} within {w}"),
                (Some(w), tscx_words::Lang::De) => format!("{none} im Umkreis von {w}"),
            }
        }
    }
    let said = Said { model, names, lang };
    let audience = tscx_render::Audience::Passenger(&said);
    tscx_render::node_for(model, node, 0.0, audience).document()
}

/// A passenger's names for the roles under a binding: the mapping's label, else the id
/// where it is a word people use ("van"), else the class.
fn names_for(model: &Model, labels: &Labels, binding: &[(String, String)]) -> tscx_words::Names {
    let mut names = tscx_words::Names::passenger(model).with_phrases(model);
    for (role, id) in binding {
        if let Some(r) = model.roles.iter().position(|x| &x.name == role) {
            match labels.get(id) {
                Some(l) => names.label(tscx_model::RoleId(r), l),
                None => {
                    names.label_if_known(tscx_model::RoleId(r), id);
                }
            }
        }
    }
    names
}

/// A passenger's words for an explanation under a binding.
pub fn passenger_words<'m>(
    model: &'m Model,
    lang: tscx_words::Lang,
    labels: &Labels,
    index: usize,
    binding: &[(String, String)],
) -> (tscx_words::Words<'m>, tscx_words::Explained) {
    let names = names_for(model, labels, binding);
    let w = tscx_words::Words::new(model, lang, tscx_words::Audience::Passenger).with_names(names);
    let x = w.explanation(index);
    (w, x)
}

/// The passenger's pictures of an explanation under a binding: the context, and where
/// each manoeuvre ends, with the objects named as the words name them.
fn passenger_pictures(
    model: &Model,
    lang: tscx_words::Lang,
    labels: &Labels,
    index: usize,
    binding: &[(String, String)],
) -> serde_json::Value {
    let names = names_for(model, labels, binding);
    let e = &model.explanations[index];
    let node = |n: tscx_model::NodeId| passenger_svg(model, &names, lang, n);
    let goal = |m: &tscx_model::ManoeuvreId| {
        let mut nodes = Vec::new();
        model.manoeuvres[m.0].chart.nodes(&mut nodes);
        nodes.last().map(|n| node(*n))
    };
    json!({
        "context": node(model.situations[e.context.0].node),
        "will": e.expectable.iter().map(goal).collect::<Vec<_>>(),
        "will_not": e.unexpectable.iter().map(goal).collect::<Vec<_>>(),
    })
}

fn words_json(x: &tscx_words::Explained) -> serde_json::Value {
    json!({
        "situation": x.situation,
        "will": x.will,
        "will_not": x.will_not,
        "spoken": x.spoken,
    })
}

/// An event as the page gets it: `enter` and `rebind` carry the passenger's words under
/// the binding, an unexpectable outcome the announcement; with `--speak`, the page is
/// told where each utterance's audio will be.
fn page_event(model: &Model, words: &PageWords, hub: &Hub, e: &tscx_monitor::Event) -> String {
    use tscx_monitor::event::Kind;
    let mut v = e.to_json();
    let index = (e.explanation.as_deref())
        .and_then(|n| model.explanations.iter().position(|x| x.name == n));
    if let Some(i) = index {
        match e.kind {
            Kind::Enter | Kind::Rebind => {
                let (_, x) = passenger_words(model, words.lang, &words.labels, i, &e.binding);
                v["words"] = words_json(&x);
                v["words"]["pictures"] =
                    passenger_pictures(model, words.lang, &words.labels, i, &e.binding);
                if words.speak {
                    v["words"]["audio"] = json!(speech_asset(hub, &x.spoken, words.lang));
                }
            }
            Kind::Outcome if e.outcome == Some(tscx_monitor::event::OutcomeKind::Unexpectable) => {
                let (w, _) = passenger_words(model, words.lang, &words.labels, i, &e.binding);
                let said = w.announcement(i, e.manoeuvre.as_deref().unwrap_or(""));
                if words.speak {
                    v["audio"] = json!(speech_asset(hub, &said, words.lang));
                }
                v["announcement"] = json!(said);
            }
            _ => {}
        }
    }
    v.to_string()
}

/// Render an utterance with espeak-ng on a thread of its own and put it on the page's
/// server; its path, which answers 404 until it is ready.
fn speech_asset(hub: &Hub, text: &str, lang: tscx_words::Lang) -> String {
    let path = format!("/speech/{}.wav", crate::speech::key(text, lang));
    if !hub.has_asset(&path) {
        let (hub, text, p) = (hub.clone(), text.to_string(), path.clone());
        std::thread::spawn(move || match crate::speech::wav_bytes(&text, lang) {
            Ok(bytes) => hub.put_asset(&p, "audio/wav", bytes),
            Err(e) => eprintln!("tscx demo: {e}"),
        });
    }
    path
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
    let mut spec = spec;
    if c.speak {
        // Spoken on the server where espeak-ng is installed, by the browser otherwise.
        let server_voice = crate::speech::available();
        spec["voice"] = json!(if server_voice { "espeak-ng" } else { "browser" });
        if !server_voice {
            eprintln!("tscx demo: espeak-ng is not installed; the page speaks through the browser's speech synthesis (install espeak-ng for offline speech: apt install espeak-ng)");
        }
    }
    let hub = Hub::new(spec.to_string());
    hub.put_asset("/alarm.wav", "audio/wav", crate::speech::alarm());
    let server = hub.clone();
    // A name given to --bind is one more the page may be asked for by.
    let hosts = tscx_dashboard::Hosts {
        names: (addr.parse::<std::net::IpAddr>().is_err())
            .then(|| addr.to_string())
            .into_iter()
            .collect(),
    };
    std::thread::spawn(move || tscx_dashboard::serve(listener, server, hosts));
    if !local.ip().is_loopback() {
        eprintln!(
            "tscx demo: warning: the page is served on {} as well as on this machine's own addresses: anyone who can reach this machine can open it (the default, 127.0.0.1, serves this machine alone)",
            if local.ip().is_unspecified() { "every network interface".to_string() } else { local.ip().to_string() }
        );
    }
    Ok((hub, page_url(local)))
}

/// The address a browser opens for a server listening on `local`: a loopback address
/// for one listening on every interface, an IPv6 address in brackets.
fn page_url(local: std::net::SocketAddr) -> String {
    let ip = match local.ip() {
        std::net::IpAddr::V4(ip) if ip.is_unspecified() => std::net::Ipv4Addr::LOCALHOST.into(),
        std::net::IpAddr::V6(ip) if ip.is_unspecified() => std::net::Ipv6Addr::LOCALHOST.into(),
        ip => ip,
    };
    format!("http://{}/", std::net::SocketAddr::new(ip, local.port()))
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
    facts: &tscx_plan::Facts,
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
    let opts = crate::monitor::options_for(facts, c);
    let new_monitor = || -> Result<Box<dyn Monitoring>, Error> {
        let m = crate::monitor::new_monitor(model, Some(file), opts.clone())
            .map_err(|e| Error::Usage(format!("{spec_path}: {e}")))?;
        Ok(Box::new(m))
    };
    let color = std::io::stdout().is_terminal();
    let mut stdout = std::io::stdout();
    let mut history =
        crate::history::open(c, model, file, spec_path, &crate::history::source_of(c))?;
    if c.headless {
        let drive = crate::history::recorder(&mut history, model, &layout)?;
        let mut frames = tscx_pipeline::Slots(rec.road.iter());
        let mut pipeline = tscx_pipeline::Pipeline::new(new_monitor()?)
            .history(drive)
            .sink(Printer::new(color));
        pipeline.run(&mut frames)?;
        pipeline.finish(&mut frames)?;
        drop(pipeline);
        if let Some(h) = history {
            h.close()?;
        }
        return Ok(EXIT_OK);
    }
    let words = PageWords::of(c, model);
    let mut spec = spec_json(model, &scenario, &words, page_view(c));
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
        hub.reset(&json!({"round": round}).to_string());
        // Each replay from the start is a drive of the history; one that starts from a
        // seek is not (it would count the part before the seek twice).
        let drive = match from {
            0 => crate::history::recorder(&mut history, model, &layout)?,
            _ => None,
        };
        let printer = Printer::new(color);
        let catching_up = printer.quiet.clone();
        let mut pipeline = tscx_pipeline::Pipeline::new(new_monitor()?)
            .history(drive)
            .sink(printer)
            .sink(Page::new(model, &words, &hub));
        let mut frames = tscx_pipeline::Slots(rec.road.iter());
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
            catching_up.set(i < from);
            pipeline.step(&mut frames)?;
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
        catching_up.set(false);
        pipeline.finish(&mut frames)?;
        drop(pipeline);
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

fn print_event(out: &mut impl Write, e: &Event, color: bool) -> std::io::Result<()> {
    writeln!(out, "{}", e.to_text(color))?;
    out.flush()
}

pub fn run(c: &Common) -> Result<u8, Error> {
    // Without --spec, the model a library scenario belongs to (`tscx library`), so that
    // a rescue lane is explained by the rescue-lane model; the case study otherwise.
    let scenario_model = c.scenario.as_deref().and_then(|name| {
        (tscx_library::MODELS.iter())
            .find(|m| m.cases.iter().any(|case| case.scenario == name))
            .map(|m| format!("builtin:{}", m.name))
    });
    let spec_path = match (&c.spec, &scenario_model) {
        (Some(s), _) => s.as_str(),
        (None, Some(m)) => m.as_str(),
        (None, None) => "builtin:overtaking",
    };
    let (model, file, facts) = match spec::load(spec_path, &c.params, true, Need::Run)? {
        Loaded::SpecErrors => return Ok(EXIT_SPEC),
        Loaded::Run(r) => spec::parts(r),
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
        return replay(c, &model, &facts, &file, spec_path);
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
    let opts = crate::monitor::options_for(&facts, c);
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
        return headless(&model, &facts, &scenario, c, new_monitor()?, color, history);
    }
    let words = PageWords::of(c, &model);
    let (hub, url) = serve_page(c, spec_json(&model, &scenario, &words, page_view(c)))?;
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
        let monitor = new_monitor()?;
        let predictor = crate::monitor::predictor(c, &model, &facts, &*monitor)?;
        let mut sim = Simulation::new(scenario.clone(), c.seed.map(|s| s + round - 1));
        hub.reset(&json!({"round": round}).to_string());
        let layout = monitor.layout().clone();
        let drive = crate::history::recorder(&mut history, &model, &layout)?;
        let start = Instant::now();
        // The first drive goes into the report, if one is asked for.
        let mut seen = crate::pictures::Seen {
            rec: match (&c.report, round) {
                (Some(_), 1) => Some(crate::pictures::recorder(c, &layout)?),
                _ => None,
            },
            all: Vec::new(),
            path: Vec::new(),
        };
        // The simulator paced at real time × speed.
        let mut frames = tscx_pipeline::Frames::new(std::iter::from_fn(|| {
            let frame = sim.next_frame()?;
            let due = start + Duration::from_secs_f64(frame.t / speed);
            if let Some(wait) = due.checked_duration_since(Instant::now()) {
                std::thread::sleep(wait);
            }
            Some(frame)
        }));
        let mut pipeline = tscx_pipeline::Pipeline::new(monitor)
            .predictor(predictor)
            .history(drive)
            .sink(Printer::new(color))
            .sink(Page::new(&model, &words, &hub))
            .sink(&mut seen);
        pipeline.run(&mut frames)?;
        pipeline.finish(&mut frames)?;
        let stats = pipeline.monitor().statistics().clone();
        drop(pipeline);
        if let (Some(r), Some(path)) = (&seen.rec, &c.report) {
            let mut html = r.html(
                &model,
                format!("tscx demo, scenario `{}`", scenario.name),
                &seen.all,
                &stats,
                None,
            );
            if c.speak || c.lang.is_some() || c.audience.is_some() {
                let words = crate::pictures::words_section(&model, c, &seen.all)?;
                html = tscx_render::report::with_section(&html, &words);
            }
            crate::pictures::write(path, &html)?;
            writeln!(stdout, "report of the drive: {path}")?;
        }
        writeln!(stdout, "— end of the drive; it starts again in 5 s —")?;
        std::thread::sleep(Duration::from_secs_f64(5.0 / speed.max(1.0)));
    }
}

/// The demo's events on standard output as text lines, coloured on a terminal;
/// nothing while `quiet` (a replay catching up to the time asked for).
struct Printer {
    out: std::io::Stdout,
    color: bool,
    quiet: std::rc::Rc<std::cell::Cell<bool>>,
}

impl Printer {
    fn new(color: bool) -> Printer {
        Printer {
            out: std::io::stdout(),
            color,
            quiet: Default::default(),
        }
    }
}

impl tscx_pipeline::Sink for Printer {
    fn step(&mut self, step: &tscx_pipeline::Step<'_>) -> std::io::Result<()> {
        if !self.quiet.get() {
            for e in step.events {
                print_event(&mut self.out, e, self.color)?;
            }
        }
        Ok(())
    }

    fn warning(&mut self, message: &str) -> std::io::Result<()> {
        eprintln!("warning: {message}");
        Ok(())
    }
}

/// The page: each event with the passenger's words, and, where the input has frames in
/// the frame contract (the simulator, live topics), each frame for the bird's-eye view.
struct Page<'a> {
    model: &'a Model,
    words: &'a PageWords,
    hub: &'a Hub,
}

impl<'a> Page<'a> {
    fn new(model: &'a Model, words: &'a PageWords, hub: &'a Hub) -> Page<'a> {
        Page { model, words, hub }
    }
}

impl tscx_pipeline::Sink for Page<'_> {
    fn step(&mut self, step: &tscx_pipeline::Step<'_>) -> std::io::Result<()> {
        for e in step.events {
            self.hub
                .event(&page_event(self.model, self.words, self.hub, e));
        }
        if let Some(raw) = step.raw {
            self.hub
                .frame(&with_possible(frame_value(raw), step.monitor));
        }
        Ok(())
    }
}

/// `tscx demo --ros2`: the page fed by live topics; events also go out on /tscx/events.
fn live(
    c: &Common,
    model: &Model,
    hub: &Hub,
    monitor: Box<dyn Monitoring>,
    color: bool,
    mut history: Option<crate::history::History>,
) -> Result<u8, Error> {
    let mut src = crate::monitor::open_input(c, model, monitor.layout())?;
    let words = PageWords::of(c, model);
    hub.reset(&json!({"round": 1}).to_string());
    let layout = monitor.layout().clone();
    let drive = crate::history::recorder(&mut history, model, &layout)?;
    let mut pipeline = tscx_pipeline::Pipeline::new(monitor)
        .history(drive)
        .sink(Printer::new(color))
        .sink(Page::new(model, &words, hub));
    pipeline.run(&mut src)?;
    pipeline.finish(&mut src)?;
    drop(pipeline);
    if let Some(h) = history {
        h.close()?;
    }
    Ok(EXIT_OK)
}

fn headless(
    model: &Model,
    facts: &tscx_plan::Facts,
    scenario: &Scenario,
    c: &Common,
    monitor: Box<dyn Monitoring>,
    color: bool,
    mut history: Option<crate::history::History>,
) -> Result<u8, Error> {
    let mut out = std::io::stdout();
    let mut sim = Simulation::new(scenario.clone(), c.seed);
    let layout = monitor.layout().clone();
    let drive = crate::history::recorder(&mut history, model, &layout)?;
    let mut seen = crate::pictures::Seen {
        rec: match &c.report {
            Some(_) => Some(crate::pictures::recorder(c, &layout)?),
            None => None,
        },
        all: Vec::new(),
        path: Vec::new(),
    };
    let started = Instant::now();
    let predictor = crate::monitor::predictor(c, model, facts, &*monitor)?;
    let mut frames = tscx_pipeline::Frames::new(std::iter::from_fn(|| sim.next_frame()));
    let mut pipeline = tscx_pipeline::Pipeline::new(monitor)
        .predictor(predictor)
        .history(drive)
        .sink(Printer::new(color))
        .sink(&mut seen);
    pipeline.run(&mut frames)?;
    pipeline.finish(&mut frames)?;
    let stats = pipeline.monitor().statistics().clone();
    drop(pipeline);
    if let Some(h) = history {
        h.close()?;
    }
    let all = seen.all;
    if let (Some(r), Some(path)) = (&seen.rec, &c.report) {
        let mut html = r.html(
            model,
            format!("tscx demo --headless, scenario `{}`", scenario.name),
            &all,
            &stats,
            None,
        );
        if c.speak || c.lang.is_some() || c.audience.is_some() {
            let words = crate::pictures::words_section(model, c, &all)?;
            html = tscx_render::report::with_section(&html, &words);
        }
        crate::pictures::write(path, &html)?;
    }
    let wall = started.elapsed().as_secs_f64();
    if c.speak {
        spoken_timing(
            &mut out,
            model,
            c.lang.unwrap_or(tscx_words::Lang::En),
            &all,
        )?;
    }
    writeln!(
        out,
        "\nsummary of scenario `{}` ({} frames, {:.1} s simulated in {:.3} s):",
        scenario.name, stats.frames, scenario.duration, wall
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
    let uncovered = stats.uncovered_share() * 100.0;
    writeln!(out, "  uncovered (⊥): {uncovered:.1} % of the drive")?;
    if let Some(path) = &c.report {
        writeln!(out, "  report: {path}")?;
    }
    Ok(EXIT_OK)
}

#[cfg(test)]
mod tests {
    #[test]
    fn the_page_url_is_one_a_browser_opens() {
        let url = |a: &str| super::page_url(a.parse().expect("an address"));
        assert_eq!(url("127.0.0.1:8080"), "http://127.0.0.1:8080/");
        assert_eq!(url("0.0.0.0:8080"), "http://127.0.0.1:8080/");
        assert_eq!(url("[::1]:8080"), "http://[::1]:8080/");
        assert_eq!(url("[::]:8080"), "http://[::1]:8080/");
        assert_eq!(url("192.0.2.7:9000"), "http://192.0.2.7:9000/");
    }
}

//! `tscx monitor`: frames in, events out, each event written and flushed as a whole line.

use std::io::{BufRead, IsTerminal, Write};
use std::time::Instant;

use tscx_io::{Format, Input, Mapping, Next};
use tscx_monitor::{Event, Monitor, Options, SlotFrame};

use crate::cli::{spec_path, Common, Error, EXIT_OK, EXIT_SPEC};
use crate::spec::{self, Loaded};

/// Where events go: a terminal (coloured text) or a JSON Lines consumer.
pub struct Sink {
    out: Box<dyn Write>,
    text: bool,
    color: bool,
}

impl Sink {
    pub fn open(c: &Common) -> Result<Sink, Error> {
        let (out, tty): (Box<dyn Write>, bool) = match &c.events {
            Some(path) => {
                let f = std::fs::File::create(path)
                    .map_err(|e| format!("cannot write `{path}`: {e}"))?;
                (Box::new(f), false)
            }
            None => (Box::new(std::io::stdout()), std::io::stdout().is_terminal()),
        };
        let text = c.event_format_text(tty);
        Ok(Sink {
            out,
            text,
            color: text && tty,
        })
    }

    pub fn event(&mut self, e: &Event) -> std::io::Result<()> {
        let line = if self.text {
            e.to_text(self.color)
        } else {
            e.to_json().to_string()
        };
        self.line(&line)
    }

    /// One whole line, flushed: a reader never waits, a killed process loses nothing printed.
    pub fn line(&mut self, s: &str) -> std::io::Result<()> {
        let mut buf = String::with_capacity(s.len() + 1);
        buf.push_str(s);
        buf.push('\n');
        self.out.write_all(buf.as_bytes())?;
        self.out.flush()
    }

    pub fn is_text(&self) -> bool {
        self.text
    }
}

pub fn options(c: &Common) -> Options {
    let d = Options::default();
    Options {
        horizon: c.horizon.unwrap_or(d.horizon),
        debounce: c.debounce.unwrap_or(d.debounce),
        hysteresis: c.hysteresis.unwrap_or(d.hysteresis),
        exact: c.every_frame,
        timing: c.stats,
        implied: Vec::new(),
    }
}

/// The monitor options of the command line, with the nodes each context implies decided
/// by the solver (a manoeuvre's onset is its first node the context does not imply).
/// Decided once per command: every monitor of it takes a copy.
pub fn options_for(model: &tscx_model::Model, c: &Common) -> Options {
    let mut o = options(c);
    o.implied = tscx_analysis::implied(model, &tscx_analysis::Options::default());
    o
}

/// A monitor of the model; given the spec's file, it names the places of its invariants
/// in `invalid_frame` events.
pub fn new_monitor(
    model: &tscx_model::Model,
    file: Option<&tscx_model::SourceFile>,
    options: Options,
) -> Result<Monitor, tscx_monitor::CompileError> {
    let mut m = Monitor::new(model, options)?;
    if let Some(file) = file {
        m.name_places(file);
    }
    Ok(m)
}

pub fn run(c: &Common) -> Result<u8, Error> {
    let path = spec_path(c)?;
    let (model, file) = match spec::load(path, &c.params, true)? {
        Loaded::SpecErrors => return Ok(EXIT_SPEC),
        Loaded::Model(m, f, _) => (m, f),
    };
    let mut monitor = match new_monitor(&model, Some(&file), options_for(&model, c)) {
        Ok(m) => m,
        Err(e) => {
            eprintln!("{path}: error: {e}");
            return Ok(EXIT_SPEC);
        }
    };
    let mut src = open_input(c, &model, monitor.layout())?;
    let mut sink = Sink::open(c)?;
    let started = Instant::now();
    let mut frame = SlotFrame::default();
    let mut events = Vec::new();
    while let Some(stepped) = next_into(&mut src, &mut monitor, &mut frame, &mut events)? {
        if stepped && c.every_frame {
            let report = monitor.frame_report(frame.t);
            sink.line(&report.to_string())?;
        }
        for e in &events {
            sink.event(e)?;
        }
        src.publish(&events)?;
    }
    events.clear();
    monitor.finish(&mut events);
    for e in &events {
        sink.event(e)?;
    }
    src.publish(&events)?;
    if c.stats {
        let wall = started.elapsed().as_secs_f64();
        if sink.is_text() {
            eprintln!("{}", monitor.stats.to_text(wall));
        } else {
            sink.line(&monitor.stats.to_json(wall).to_string())?;
        }
    }
    Ok(EXIT_OK)
}

/// `tscx frames`: the frames as the monitor sees them, one JSON line each, after the
/// mapping and the map; a line that is not a frame is reported on standard error.
pub fn frames(c: &Common) -> Result<u8, Error> {
    let path = spec_path(c)?;
    let model = match spec::load(path, &c.params, true)? {
        Loaded::SpecErrors => return Ok(EXIT_SPEC),
        Loaded::Model(m, _, _) => m,
    };
    let layout = tscx_monitor::Layout::new(&model);
    let mut src = open_input(c, &model, &layout)?;
    let mut out = std::io::stdout().lock();
    let mut frame = SlotFrame::default();
    // The map is applied here, after reading, so that the frame as read can be shown.
    let road = src.road.take();
    let road = road.as_deref();
    let emit = |frame: &mut SlotFrame, out: &mut std::io::StdoutLock| -> std::io::Result<()> {
        let Some(road) = road else {
            return writeln!(out, "{}", frame.to_frame(&layout, "ego").to_json());
        };
        // Where each map-frame position lies on the map: OpenDRIVE road and lane, and s
        // and t along that road's own reference line (an extra field, which readers of
        // the frame contract ignore).
        let raw = frame.to_frame(&layout, "ego");
        road.apply(frame);
        let mut v = frame.to_frame(&layout, "ego").to_json();
        let net = road.network();
        for (o, r) in v["objects"]
            .as_array_mut()
            .into_iter()
            .flatten()
            .zip(&raw.objects)
        {
            if let Some(tscx_model::frame::Value::Vec2(x, y)) = r.get("pos") {
                if let Some(p) = net.locate(x, y) {
                    o["odr"] = serde_json::json!({"road": net.road(p.road).id, "lane": p.lane, "s": p.s, "t": p.t});
                }
            }
        }
        writeln!(out, "{v}")
    };
    let mut count = 0;
    while let Some(read) = next_raw(&mut src, &layout, &mut frame, &mut count, "")? {
        if read {
            emit(&mut frame, &mut out)?;
        }
    }
    Ok(EXIT_OK)
}

/// The next frame of a source as read, before its map, for the commands that show frames
/// rather than monitor them: `Some(true)` with a frame in `frame`, `Some(false)` for a line
/// or message that is no frame (reported on standard error, `skipped` appended), `None`
/// at the end. `count` numbers a bag's frames and messages.
pub fn next_raw(
    src: &mut Frames,
    layout: &tscx_monitor::Layout,
    frame: &mut SlotFrame,
    count: &mut u64,
    skipped: &str,
) -> Result<Option<bool>, Error> {
    match &mut src.kind {
        FramesKind::Lines(input) => Ok(match input.next(layout, frame)? {
            Next::End => None,
            Next::Frame => Some(true),
            Next::Bad {
                line,
                field,
                message,
                ..
            } => {
                let field = if field.is_empty() {
                    String::new()
                } else {
                    format!("field `{field}`: ")
                };
                eprintln!("line {line}: {field}{message}{skipped}");
                Some(false)
            }
        }),
        FramesKind::Bag { source, .. } => {
            let item = source.next_item().map_err(|e| e.to_string())?;
            *count += u64::from(item.as_ref().is_some_and(|i| !matches!(i, tscx_ros2::Item::Warning(_))));
            Ok(match item {
                None => None,
                Some(tscx_ros2::Item::Frame(f)) => match frame.fill(layout, &f) {
                    Ok(()) => Some(true),
                    Err(e) => {
                        eprintln!("frame {count} (t = {} s): {e}{skipped}", f.t);
                        Some(false)
                    }
                },
                Some(tscx_ros2::Item::Bad { t, field, message }) => {
                    let at = t.map_or(String::new(), |t| format!(" (t = {t} s)"));
                    eprintln!("message {count}{at}: {field}: {message}{skipped}");
                    Some(false)
                }
                Some(tscx_ros2::Item::Warning(w)) => {
                    eprintln!("warning: {w}");
                    Some(false)
                }
            })
        }
        #[cfg(feature = "ros2")]
        FramesKind::Live { .. } => {
            Err("this command reads files: record the topics to a bag first (or monitor them with --ros2)".to_string().into())
        }
    }
}

/// The frames of `--input`, and the map that turns their positions into road
/// coordinates when the mapping names one.
pub struct Frames {
    pub kind: FramesKind,
    pub road: Option<Box<tscx_io::road::RoadStage>>,
}

impl From<FramesKind> for Frames {
    fn from(kind: FramesKind) -> Frames {
        Frames { kind, road: None }
    }
}

/// Where frames come from: lines (JSON Lines, CSV) or a ROS 2 bag.
pub enum FramesKind {
    Lines(Box<Input<Box<dyn BufRead>>>),
    Bag {
        source: Box<tscx_ros2::BagSource>,
        /// Frames and bad messages so far: the number events carry.
        count: u64,
        last: Option<tscx_model::frame::Frame>,
    },
    /// Every event also goes out on /tscx/events, from the source's participant.
    #[cfg(feature = "ros2")]
    Live {
        source: Box<crate::live::LiveSource>,
        count: u64,
        last: Option<tscx_model::frame::Frame>,
    },
}

impl Frames {
    /// The last frame read, for pictures of it (ROS 2 sources only).
    pub fn last_frame(&self) -> Option<&tscx_model::frame::Frame> {
        match &self.kind {
            FramesKind::Lines(_) => None,
            FramesKind::Bag { last, .. } => last.as_ref(),
            #[cfg(feature = "ros2")]
            FramesKind::Live { last, .. } => last.as_ref(),
        }
    }

    /// Send events on to the ROS 2 graph when the frames come from it.
    pub fn publish(&self, events: &[Event]) -> Result<(), Error> {
        #[cfg(feature = "ros2")]
        if let FramesKind::Live { source, .. } = &self.kind {
            for e in events {
                source.publish_string(crate::live::EVENTS_TOPIC, &e.to_json().to_string())?;
            }
        }
        let _ = events;
        Ok(())
    }
}

/// Read the next frame into the monitor; its events replace `events`. `None` at the end;
/// `Some(true)` when a frame was evaluated, `Some(false)` for a bad line or message
/// (reported with its number).
pub fn next_into(
    src: &mut Frames,
    monitor: &mut Monitor,
    frame: &mut SlotFrame,
    events: &mut Vec<Event>,
) -> std::io::Result<Option<bool>> {
    events.clear();
    let road = src.road.as_deref();
    let (item, count, last) = match &mut src.kind {
        FramesKind::Lines(src) => return next_line_into(src, road, monitor, frame, events),
        FramesKind::Bag {
            source,
            count,
            last,
        } => (
            source
                .next_item()
                .map_err(|e| std::io::Error::other(e.to_string()))?,
            count,
            last,
        ),
        #[cfg(feature = "ros2")]
        FramesKind::Live {
            source,
            count,
            last,
            ..
        } => (
            source.next_item().map_err(std::io::Error::other)?,
            count,
            last,
        ),
    };
    let Some(item) = item else { return Ok(None) };
    *count += 1;
    match item {
        tscx_ros2::Item::Frame(f) => {
            let r = match frame.fill(monitor.layout(), &f) {
                Ok(()) => {
                    if let Some(road) = road {
                        road.apply(frame);
                    }
                    monitor.step(frame, events);
                    let bad = events
                        .first()
                        .is_some_and(|e| e.kind == tscx_monitor::Kind::BadFrame);
                    Ok(Some(!bad))
                }
                Err(e) => {
                    monitor.bad_frame(Some(f.t), "", e.to_string(), events);
                    Ok(Some(false))
                }
            };
            *last = Some(f);
            r
        }
        tscx_ros2::Item::Bad { t, field, message } => {
            monitor.bad_frame(t, field, message, events);
            if let Some(e) = events.last_mut() {
                e.frame = *count;
            }
            Ok(Some(false))
        }
        tscx_ros2::Item::Warning(message) => {
            *count -= 1;
            eprintln!("warning: {message}");
            Ok(Some(false))
        }
    }
}

fn next_line_into(
    src: &mut Input<Box<dyn BufRead>>,
    road: Option<&tscx_io::road::RoadStage>,
    monitor: &mut Monitor,
    frame: &mut SlotFrame,
    events: &mut Vec<Event>,
) -> std::io::Result<Option<bool>> {
    match src.next(monitor.layout(), frame)? {
        Next::End => Ok(None),
        Next::Frame => {
            if let Some(road) = road {
                road.apply(frame);
            }
            monitor.step(frame, events);
            // A frame the monitor refuses (time going backwards) is named by its line.
            match events
                .first_mut()
                .filter(|e| e.kind == tscx_monitor::Kind::BadFrame)
            {
                Some(e) => {
                    e.frame = src.line();
                    Ok(Some(false))
                }
                None => Ok(Some(true)),
            }
        }
        Next::Bad {
            line,
            t,
            field,
            message,
        } => {
            monitor.bad_frame(t, field, message, events);
            if let Some(e) = events.last_mut() {
                e.frame = line;
            }
            Ok(Some(false))
        }
    }
}

/// The frames of `--input`: JSON Lines, or CSV through `--map`.
pub fn open_input(
    c: &Common,
    model: &tscx_model::Model,
    layout: &tscx_monitor::Layout,
) -> Result<Frames, Error> {
    if c.ros2 && c.input.is_none() {
        return open_live(c, model);
    }
    let input = c
        .input
        .as_deref()
        .ok_or_else(|| "monitor needs --input FILE (or - for standard input)".to_string())?;
    if tscx_ros2::is_bag(input) {
        return open_bag(c, model, input);
    }
    if c.ros2 {
        return Err("--ros2 reads live topics: leave out --input"
            .to_string()
            .into());
    }
    let format = match c.input_format.as_deref() {
        Some("csv") => Format::Csv,
        Some("jsonl") | Some("json") => Format::Jsonl,
        Some(other) => {
            return Err(format!("unknown input format `{other}`: use jsonl or csv").into())
        }
        None if input.ends_with(".csv") => Format::Csv,
        None => Format::Jsonl,
    };
    let reader: Box<dyn BufRead> = if input == "-" {
        Box::new(std::io::stdin().lock())
    } else {
        let f = std::fs::File::open(input).map_err(|e| format!("cannot read `{input}`: {e}"))?;
        Box::new(std::io::BufReader::with_capacity(1 << 16, f))
    };
    let src = match format {
        Format::Jsonl => {
            // JSON Lines carry the object model's names: a mapping may only name a map.
            if let Some(map_path) = c.map.as_deref() {
                let text = std::fs::read_to_string(map_path)
                    .map_err(|e| format!("cannot read `{map_path}`: {e}"))?;
                let mapping = Mapping::parse(map_path, &text, layout).map_err(|e| e.to_string())?;
                let Some(spec) = &mapping.map else {
                    return Err(format!("{map_path}: JSON Lines frames carry the object model's names; a mapping for them has only a [map] table (CSV input is what [objects] are for)").into());
                };
                if mapping.objects().next().is_some() {
                    return Err(format!("{map_path}: JSON Lines frames carry their objects; a mapping for them has only a [map] table").into());
                }
                let road = road_stage(spec, model, layout, map_path, &text, Vec::new())?;
                return Ok(Frames {
                    kind: FramesKind::Lines(Box::new(Input::jsonl(reader))),
                    road: Some(road),
                });
            }
            Input::jsonl(reader)
        }
        Format::Csv => {
            let map_path = c.map.as_deref().ok_or_else(|| "CSV input needs --map MAPPING.toml: it gives each object its class and each column its attribute".to_string())?;
            let text = std::fs::read_to_string(map_path)
                .map_err(|e| format!("cannot read `{map_path}`: {e}"))?;
            let mapping = Mapping::parse(map_path, &text, layout).map_err(|e| e.to_string())?;
            let road = match &mapping.map {
                Some(spec) => {
                    let roads: Vec<String> = mapping
                        .objects()
                        .filter(|(_, c)| !model.classes[c.0].lanes.is_empty())
                        .map(|(id, _)| id.to_string())
                        .collect();
                    Some(road_stage(spec, model, layout, map_path, &text, roads)?)
                }
                None => None,
            };
            let input = Input::csv(reader, mapping, layout).map_err(|e| format!("{input}: {e}"))?;
            return Ok(Frames {
                kind: FramesKind::Lines(Box::new(input)),
                road,
            });
        }
    };
    Ok(FramesKind::Lines(Box::new(src)).into())
}

/// The road stage of a mapping's `[map]` table: the map read (relative to the mapping
/// file) and resolved against the spec.
pub fn road_stage(
    spec: &tscx_io::road::MapSpec,
    model: &tscx_model::Model,
    layout: &tscx_monitor::Layout,
    map_path: &str,
    text: &str,
    roads: Vec<String>,
) -> Result<Box<tscx_io::road::RoadStage>, Error> {
    let dir = std::path::Path::new(map_path)
        .parent()
        .unwrap_or(std::path::Path::new(""));
    let file = dir.join(&spec.file);
    let net = tscx_map::load(&file).map_err(|e| e.to_string())?;
    let default_road = match roads.as_slice() {
        [one] => Some(one.clone()),
        _ => None,
    };
    let stage =
        tscx_io::road::RoadStage::new(spec, net, model, layout, map_path, text, default_road)
            .map_err(|e| e.to_string())?;
    Ok(Box::new(stage))
}

fn ros2_mapping(c: &Common, model: &tscx_model::Model) -> Result<tscx_ros2::RosMapping, Error> {
    let map_path = c.map.as_deref().ok_or_else(|| {
        "ROS 2 data needs --map MAPPING.toml: it says which topic and field feed which attribute (examples/carla.toml is one for the CARLA bridge)".to_string()
    })?;
    let text =
        std::fs::read_to_string(map_path).map_err(|e| format!("cannot read `{map_path}`: {e}"))?;
    let mut mapping =
        tscx_ros2::RosMapping::parse(map_path, &text, model).map_err(|e| e.to_string())?;
    if let Some(r) = c.rate {
        if !(r > 0.0 && r <= 1000.0) {
            return Err(format!("--rate {r} must be between 0 and 1000").into());
        }
        mapping.clock = tscx_ros2::Clock::Rate(r);
    }
    Ok(mapping)
}

/// Live ROS 2 topics through a ROS 2 mapping; events go out on /tscx/events.
fn open_live(c: &Common, model: &tscx_model::Model) -> Result<Frames, Error> {
    #[cfg(feature = "ros2")]
    {
        let mapping = ros2_mapping(c, model)?;
        let options = crate::live::options(c)?;
        let mut source = crate::live::LiveSource::open(mapping, options)?;
        source.string_topic(crate::live::EVENTS_TOPIC)?;
        Ok(FramesKind::Live {
            source: Box::new(source),
            count: 0,
            last: None,
        }
        .into())
    }
    #[cfg(not(feature = "ros2"))]
    {
        let _ = (c, model);
        Err(crate::live::unavailable())
    }
}

/// A ROS 2 bag through a ROS 2 mapping (`--map`, e.g. examples/carla.toml).
fn open_bag(c: &Common, model: &tscx_model::Model, input: &str) -> Result<Frames, Error> {
    let mapping = ros2_mapping(c, model)?;
    let road = ros2_road(&mapping, model)?;
    let source = tscx_ros2::BagSource::open(std::path::Path::new(input), mapping)
        .map_err(|e| e.to_string())?;
    Ok(Frames {
        kind: FramesKind::Bag {
            source: Box::new(source),
            count: 0,
            last: None,
        },
        road,
    })
}

/// The road stage of a ROS 2 mapping's `[map]` table.
pub fn ros2_road(
    mapping: &tscx_ros2::RosMapping,
    model: &tscx_model::Model,
) -> Result<Option<Box<tscx_io::road::RoadStage>>, Error> {
    let Some(spec) = &mapping.map else {
        return Ok(None);
    };
    let text = std::fs::read_to_string(&mapping.file)
        .map_err(|e| format!("cannot read `{}`: {e}", mapping.file))?;
    let layout = tscx_monitor::Layout::new(model);
    let roads: Vec<String> = (mapping.objects.iter())
        .filter(|o| {
            model
                .class(&o.class)
                .is_some_and(|c| !model.classes[c.0].lanes.is_empty())
        })
        .map(|o| o.id.clone())
        .collect();
    road_stage(spec, model, &layout, &mapping.file, &text, roads).map(Some)
}

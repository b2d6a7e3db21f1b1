//! `tscx monitor`: frames in, events out, each event written and flushed as a whole line.

use std::io::{IsTerminal, Write};
use std::time::Instant;

use tscx_monitor::uncertain::{ErrorModel, Monitoring, UncertainMonitor};
use tscx_monitor::{Event, Monitor, Options, SlotFrame};
use tscx_source::{Read, Source};

use crate::args::{spec_path, Common, Error, EXIT_OK, EXIT_SPEC};
use crate::spec::{self, Loaded, Need};
use tscx_plan::Facts;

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
        max_gap: c.max_gap.unwrap_or(d.max_gap),
        track: true,
    }
}

/// The monitor options of the command line, with the nodes each context implies as the
/// solver decided them for the spec or its plan (a manoeuvre's onset is its first node
/// the context does not imply). Every monitor of the command takes a copy.
pub fn options_for(facts: &Facts, c: &Common) -> Options {
    let mut o = options(c);
    o.implied = facts.implied.clone();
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

/// The error model of the command: the mapping's `[errors]` tables, then `--error`
/// entries, checked against the spec; empty without either.
pub fn error_model(c: &Common, model: &tscx_model::Model) -> Result<ErrorModel, Error> {
    // The mapping's error bounds first, so that the command line's override them.
    let mut em = ErrorModel::default();
    if let Some(map) = &c.map {
        let text = std::fs::read_to_string(map).map_err(|e| format!("{map}: {e}"))?;
        // A ROS 2 mapping or a CSV one, as its tables say; a mapping that does not parse
        // is refused with its place when the source opens it.
        let ros2 = tscx_io::mapping::Kind::of(map, &text) == Ok(tscx_io::mapping::Kind::Ros2);
        let entries = if ros2 {
            tscx_ros2::mapping::error_entries(map, &text)
        } else {
            tscx_io::mapping::error_entries(map, &text)
        };
        if let Ok(entries) = entries {
            for (entry, at) in entries {
                let place = at.map_or(map.clone(), |(l, col)| format!("{map}:{l}:{col}"));
                em.push(&entry)
                    .map_err(|e| format!("{place}: error bound `{}`: {}", e.entry, e.message))?;
                em.check(model)
                    .map_err(|e| format!("{place}: error bound `{}`: {}", e.entry, e.message))?;
            }
        }
    }
    for e in &c.errors {
        em.push(e)
            .map_err(|e| format!("--error {}: {}", e.entry, e.message))?;
    }
    em.check(model)
        .map_err(|e| format!("--error {}: {}", e.entry, e.message))?;
    if em.is_empty() && c.enter_on.is_some() {
        return Err(String::from(
            "--enter-on chooses how an error model enters explanations: give one with --error",
        )
        .into());
    }
    Ok(em)
}

/// A monitor of the command: under its error model when it has one.
pub fn any_monitor(
    c: &Common,
    model: &tscx_model::Model,
    file: Option<&tscx_model::SourceFile>,
    em: &ErrorModel,
    options: Options,
) -> Result<Box<dyn Monitoring>, tscx_monitor::CompileError> {
    if em.is_empty() {
        return Ok(Box::new(new_monitor(model, file, options)?));
    }
    let mut m = UncertainMonitor::new(model, em, options, c.enter_on.unwrap_or_default())?;
    if let Some(file) = file {
        m.main_mut().name_places(file);
    }
    Ok(Box::new(m))
}

pub fn run(c: &Common) -> Result<u8, Error> {
    let path = spec_path(c)?;
    let (model, file, facts) = match spec::load(path, &c.params, true, Need::Run)? {
        Loaded::SpecErrors => return Ok(EXIT_SPEC),
        Loaded::Run(r) => spec::parts(r),
    };
    let em = error_model(c, &model)?;
    match any_monitor(c, &model, Some(&file), &em, options_for(&facts, c)) {
        Ok(m) => {
            let history =
                crate::history::open(c, &model, &file, path, &crate::history::source_of(c))?;
            drive(c, &model, &facts, m, history)
        }
        Err(e) => {
            eprintln!("{path}: error: {e}");
            Ok(EXIT_SPEC)
        }
    }
}

/// The look-ahead of the command, if it asks for one (`--look-ahead`, `--motion`).
pub fn predictor(
    c: &Common,
    model: &tscx_model::Model,
    facts: &Facts,
    monitor: &dyn Monitoring,
) -> Result<Option<tscx_monitor::predict::Predictor>, Error> {
    if c.motion.is_some() && c.look_ahead.is_none() {
        return Err(String::from(
            "--motion chooses how --look-ahead extrapolates: give --look-ahead S",
        )
        .into());
    }
    // `--look-ahead 0` predicts nothing, as its help says.
    let Some(s) = c.look_ahead.filter(|s| *s > 0.0) else {
        return Ok(None);
    };
    let p = tscx_monitor::predict::Predictor::new(
        model,
        &monitor.reporting().compiled,
        s,
        0.1,
        c.motion.unwrap_or_default(),
    )
    .map_err(|e| e.to_string())?
    .with_next(facts.next.clone());
    Ok(Some(p))
}

/// The sink of `tscx monitor`: every event as a line, `--every-frame` verdict lines,
/// `--stats` at the end (on standard error beside text events), the input's warnings on
/// standard error.
struct Events {
    sink: Sink,
    every_frame: bool,
    stats: Option<Instant>,
}

impl tscx_pipeline::Sink for Events {
    fn step(&mut self, step: &tscx_pipeline::Step<'_>) -> std::io::Result<()> {
        if let (Some(f), true) = (step.frame, self.every_frame) {
            self.sink.line(&step.monitor.frame_line(f.t).to_string())?;
        }
        for e in step.events {
            self.sink.event(e)?;
        }
        Ok(())
    }

    fn warning(&mut self, message: &str) -> std::io::Result<()> {
        eprintln!("warning: {message}");
        Ok(())
    }

    fn finish(&mut self, end: &tscx_pipeline::Step<'_>) -> std::io::Result<()> {
        let Some(started) = self.stats else {
            return Ok(());
        };
        let wall = started.elapsed().as_secs_f64();
        let stats = end.monitor.statistics();
        if self.sink.is_text() {
            eprintln!("{}", stats.to_text(wall));
            if let Some(p) = end.predictor {
                eprintln!("{}", p.scores.to_text());
            }
        } else {
            self.sink.line(&stats.to_json(wall).to_string())?;
            if let Some(p) = end.predictor {
                self.sink.line(&p.scores.to_json().to_string())?;
            }
        }
        Ok(())
    }
}

/// Monitor the command's input to its end, writing events (and `--every-frame` lines
/// and `--stats`) to its sink.
fn drive(
    c: &Common,
    model: &tscx_model::Model,
    facts: &Facts,
    monitor: Box<dyn Monitoring>,
    mut history: Option<crate::history::History>,
) -> Result<u8, Error> {
    let mut src = open_input(c, model, monitor.layout())?;
    let events = Events {
        sink: Sink::open(c)?,
        every_frame: c.every_frame,
        stats: c.stats.then(Instant::now),
    };
    let predictor = predictor(c, model, facts, &*monitor)?;
    let layout = monitor.layout().clone();
    let rec = crate::history::recorder(&mut history, model, &layout)?;
    let mut drive = tscx_pipeline::Pipeline::new(monitor)
        .predictor(predictor)
        .history(rec)
        .sink(events);
    drive.run(&mut src)?;
    drive.finish(&mut src)?;
    drop(drive);
    if let Some(h) = history {
        h.close()?;
    }
    Ok(EXIT_OK)
}

/// `tscx frames`: the frames as the monitor sees them, one JSON line each, after the
/// mapping and the map; a line that is not a frame is reported on standard error.
pub fn frames(c: &Common) -> Result<u8, Error> {
    let path = spec_path(c)?;
    let model = match spec::load(path, &c.params, true, Need::Model)? {
        Loaded::SpecErrors => return Ok(EXIT_SPEC),
        Loaded::Run(r) => r.model,
    };
    let layout = tscx_monitor::Layout::new(&model);
    let mut src = open_input(c, &model, &layout)?;
    let mut out = std::io::stdout().lock();
    let mut frame = SlotFrame::default();
    // The map is applied here, after reading, so that the frame as read can be shown.
    let road = src.take_road();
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
    while let Some(read) = next_raw(&mut src, &layout, &mut frame, "")? {
        if read {
            emit(&mut frame, &mut out)?;
        }
    }
    Ok(EXIT_OK)
}

/// The source options of the command line: what to read, through which mapping.
pub fn source_options(c: &Common) -> Result<tscx_source::Options, Error> {
    Ok(tscx_source::Options {
        input: c.input.clone(),
        format: c.input_format.clone(),
        map: c.map.clone(),
        rate: c.rate,
        live: if c.ros2 {
            Some(crate::live::settings(c)?)
        } else {
            None
        },
    })
}

/// The frames of `--input` (or of live topics with `--ros2`).
pub fn open_input(
    c: &Common,
    model: &tscx_model::Model,
    layout: &tscx_monitor::Layout,
) -> Result<Source, Error> {
    Ok(Source::open(&source_options(c)?, model, layout)?)
}

/// The next frame of a source as read, before its map, for the commands that show frames
/// rather than monitor them: `Some(true)` with a frame in `frame`, `Some(false)` for a line
/// or message that is no frame (reported on standard error, `skipped` appended), `None`
/// at the end.
pub fn next_raw(
    src: &mut Source,
    layout: &tscx_monitor::Layout,
    frame: &mut SlotFrame,
    skipped: &str,
) -> Result<Option<bool>, Error> {
    if src.is_live() {
        return Err("this command reads files: record the topics to a bag first (or monitor them with --ros2)".to_string().into());
    }
    Ok(match src.next_raw(layout, frame)? {
        Read::End => None,
        Read::Frame { .. } => Some(true),
        Read::Warning(w) => {
            eprintln!("warning: {w}");
            Some(false)
        }
        Read::Bad {
            number,
            t,
            field,
            message,
        } => {
            let at = t.map_or(String::new(), |t| format!(" (t = {t} s)"));
            if src.reads_lines() {
                let field = if field.is_empty() {
                    String::new()
                } else {
                    format!("field `{field}`: ")
                };
                let line = number.unwrap_or(0);
                eprintln!("line {line}: {field}{message}{skipped}");
            } else if let Some(n) = number {
                eprintln!("message {n}{at}: {field}: {message}{skipped}");
            } else {
                let n = src.count();
                eprintln!("frame {n}{at}: {message}{skipped}");
            }
            Some(false)
        }
    })
}

//! Argument parsing and the commands.

use std::ffi::OsString;
use std::io::Write;

use crate::spec::{self, Loaded};

pub const EXIT_OK: u8 = 0;
pub const EXIT_SPEC: u8 = 1;
pub const EXIT_USAGE: u8 = 2;

const USAGE: &str = "\
tscx — context-aware, ante-hoc explanations of driving behaviour from Traffic Sequence Charts

Usage:
  tscx check SPEC [--param NAME=VALUE]... [--format text|json] [--strict]
             [--emit-smt2 DIR] [--extra-objects N] [--overlap-objects N] [--no-analysis]
      Check a spec: names, types, linearity, explanations; then analyse it with the SMT
      solver: overlapping contexts, vacuous nodes, sequences that need a jump, ambiguous
      manoeuvres, situations of the domain no context covers, manoeuvres that cannot
      start from their context, lanes of unordered width; each with a witness or the
      clauses that contradict each other.
      --strict makes overlaps errors; --overlap-objects 1 also looks for contexts that
      hold at once for different objects (two cars ahead). Exit 0 clean or warnings only, 1 errors, 2 usage
      or I/O error.
  tscx formulas SPEC [--param NAME=VALUE]... [--format text|json]
      Print every context and every manoeuvre as a formula in the paper's notation.
  tscx monitor SPEC --input FILE|- [--map MAPPING.toml] [--input-format jsonl|csv]
               [--format jsonl|text] [--events FILE] [--every-frame] [--horizon S]
               [--debounce S] [--hysteresis M] [--stats] [--param NAME=VALUE]...
      Recognise contexts in a stream of frames; print enter, leave, rebind, uncovered,
      uncovered_unknown, covered, outcome (expectable, unexpectable, none, with onset
      and lead time), unknown, invalid_frame and bad_frame events (docs/events.md). JSON Lines frames by default; a .csv input is read through --map, and so
      is a ROS 2 bag (.mcap or a rosbag2 directory; examples/carla.toml for the CARLA
      bridge). With --ros2 [--domain N] [--discovery localhost|network] [--idle S] the
      frames come from live ROS 2 topics, and every event goes out on /tscx/events
      (std_msgs/String, the event's JSON). Live topics need a build with --features ros2.

  tscx frames SPEC --input FILE|- [--map MAPPING.toml] [--input-format jsonl|csv]
      Print the frames as the monitor sees them, JSON Lines in the frame contract: the
      mapping applied, positions in road coordinates when the mapping names a map.

  tscx simulate --scenario NAME|FILE.toml [--rate 20] [--duration S] [--seed N] --out FILE
      Run the embedded overtaking simulator; writes JSON Lines frames, CSV when FILE ends
      in .csv, a ROS 2 bag of the CARLA bridge's topics when it ends in .mcap. With
      --ros2 [--speed 1.0] [--wait S] it publishes those topics live instead.
      Scenarios: overtaking, overtake-right, abort, blocked, noisy.
  tscx demo [--scenario NAME] [--spec FILE] [--port 8080] [--bind ADDR] [--speed 1.0]
            [--headless] [--debounce S] [--hysteresis M] [--input FILE [--map M]]
      Simulate at real time × speed, monitor every frame, and serve a live page with the
      explanations as they appear (http://127.0.0.1:8080/). --headless runs as fast as
      possible without a server and prints the event summary. --input replays a
      recording (JSON Lines, CSV or a ROS 2 bag, through --map) on the page, with a
      scrubber, and with the map's real lanes when the mapping names one.

  tscx render SPEC --out DIR [--png]
      Draw every node, chart and explanation as SVG (and PNG), with an index.html gallery.
  tscx explain SPEC NAME
      An explanation, manoeuvre, situation or node as text, with its formula.
  tscx report SPEC --input TRACE [--map MAPPING.toml] --out report.html [--plot SIGNALS]
      A self-contained HTML drive report: the paper's evaluation figure, events, outcomes
      with lead times, uncovered stretches, statistics and the pictures shown.

SPEC is a .tsc file; `builtin:overtaking` is the paper's case study built into tscx.
";

/// A usage or I/O error: exit code 2.
#[derive(Debug)]
pub enum Error {
    Usage(String),
    Io(std::io::Error),
}

impl std::fmt::Display for Error {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Error::Usage(s) => f.write_str(s),
            Error::Io(e) => write!(f, "{e}"),
        }
    }
}

impl From<String> for Error {
    fn from(s: String) -> Error {
        Error::Usage(s)
    }
}

impl From<std::io::Error> for Error {
    fn from(e: std::io::Error) -> Error {
        Error::Io(e)
    }
}

impl From<lexopt::Error> for Error {
    fn from(e: lexopt::Error) -> Error {
        Error::Usage(e.to_string())
    }
}

#[derive(Clone, Copy, PartialEq)]
enum Format {
    Text,
    Json,
}

pub struct Common {
    pub spec: Option<String>,
    pub params: Vec<(String, String)>,
    format: Format,
    format_given: bool,
    pub input: Option<String>,
    pub map: Option<String>,
    pub input_format: Option<String>,
    pub events: Option<String>,
    pub every_frame: bool,
    pub horizon: Option<f64>,
    pub debounce: Option<f64>,
    pub hysteresis: Option<f64>,
    pub stats: bool,
    pub scenario: Option<String>,
    pub rate: Option<f64>,
    pub duration: Option<f64>,
    pub seed: Option<u64>,
    pub out: Option<String>,
    pub port: Option<u16>,
    pub bind: Option<String>,
    pub speed: Option<f64>,
    pub headless: bool,
    pub report: Option<String>,
    pub png: bool,
    pub plot: Option<String>,
    pub strict: bool,
    pub emit_smt2: Option<String>,
    pub extra_objects: Option<usize>,
    pub overlap_objects: Option<usize>,
    pub no_analysis: bool,
    pub ros2: bool,
    pub domain: Option<u16>,
    pub discovery: Option<String>,
    pub idle: Option<f64>,
    pub wait: Option<f64>,
    /// Further positional arguments after SPEC (e.g. the name for `explain`).
    pub rest: Vec<String>,
}

impl Common {
    /// `--format jsonl|text` for event streams: text on a terminal, jsonl otherwise.
    pub fn event_format_text(&self, tty: bool) -> bool {
        if self.format_given {
            self.format == Format::Text
        } else {
            tty
        }
    }
}

fn seconds(parser: &mut lexopt::Parser, flag: &str) -> Result<f64, Error> {
    let v = lexopt::ValueExt::string(parser.value()?)?;
    match v.trim().parse::<f64>() {
        Ok(x) if x.is_finite() && x >= 0.0 => Ok(x),
        _ => Err(format!("{flag} takes a non-negative number, not `{v}`").into()),
    }
}

pub fn run(args: Vec<OsString>) -> Result<u8, Error> {
    let mut parser = lexopt::Parser::from_args(args);
    use lexopt::prelude::*;
    let cmd = match parser.next()? {
        Some(Value(v)) => v.string()?,
        Some(Long("help")) | Some(Short('h')) | None => {
            print!("{USAGE}");
            return Ok(EXIT_OK);
        }
        Some(Long("version")) => {
            println!("tscx {}", env!("CARGO_PKG_VERSION"));
            return Ok(EXIT_OK);
        }
        Some(other) => return Err(format!("{}\n\n{USAGE}", other.unexpected()).into()),
    };
    let mut common = Common {
        spec: None,
        params: Vec::new(),
        format: Format::Text,
        format_given: false,
        input: None,
        map: None,
        input_format: None,
        events: None,
        every_frame: false,
        horizon: None,
        debounce: None,
        hysteresis: None,
        stats: false,
        scenario: None,
        rate: None,
        duration: None,
        seed: None,
        out: None,
        port: None,
        bind: None,
        speed: None,
        headless: false,
        report: None,
        png: false,
        plot: None,
        strict: false,
        emit_smt2: None,
        extra_objects: None,
        overlap_objects: None,
        no_analysis: false,
        ros2: false,
        domain: None,
        discovery: None,
        idle: None,
        wait: None,
        rest: Vec::new(),
    };
    let mut given: Vec<String> = Vec::new();
    while let Some(arg) = parser.next()? {
        match &arg {
            Long(name) => given.push(format!("--{name}")),
            Short(c) => given.push(format!("-{c}")),
            Value(_) => {}
        }
        match arg {
            Long("param") => {
                let v = parser.value()?.string()?;
                let (k, val) = v
                    .split_once('=')
                    .ok_or_else(|| format!("--param takes NAME=VALUE, not `{v}`"))?;
                common
                    .params
                    .push((k.trim().to_string(), val.trim().to_string()));
            }
            Long("format") => {
                let v = parser.value()?.string()?;
                common.format = match v.as_str() {
                    "text" => Format::Text,
                    "json" | "jsonl" => Format::Json,
                    other => {
                        return Err(format!("unknown format `{other}`: use text or json").into())
                    }
                };
                common.format_given = true;
            }
            Long("input") | Short('i') => common.input = Some(parser.value()?.string()?),
            Long("map") => common.map = Some(parser.value()?.string()?),
            Long("input-format") => common.input_format = Some(parser.value()?.string()?),
            Long("events") => common.events = Some(parser.value()?.string()?),
            Long("every-frame") => common.every_frame = true,
            Long("stats") => common.stats = true,
            Long("horizon") => common.horizon = Some(seconds(&mut parser, "--horizon")?),
            Long("debounce") => common.debounce = Some(seconds(&mut parser, "--debounce")?),
            Long("hysteresis") => common.hysteresis = Some(seconds(&mut parser, "--hysteresis")?),
            Long("scenario") => common.scenario = Some(parser.value()?.string()?),
            Long("rate") => common.rate = Some(seconds(&mut parser, "--rate")?),
            Long("duration") => common.duration = Some(seconds(&mut parser, "--duration")?),
            Long("speed") => common.speed = Some(seconds(&mut parser, "--speed")?),
            Long("seed") => {
                let v = parser.value()?.string()?;
                common.seed = Some(
                    v.parse()
                        .map_err(|_| format!("--seed takes a whole number, not `{v}`"))?,
                );
            }
            Long("port") => {
                let v = parser.value()?.string()?;
                common.port = Some(
                    v.parse()
                        .map_err(|_| format!("--port takes a port number, not `{v}`"))?,
                );
            }
            Long("out") | Short('o') => common.out = Some(parser.value()?.string()?),
            Long("bind") => common.bind = Some(parser.value()?.string()?),
            Long("spec") => common.spec = Some(parser.value()?.string()?),
            Long("report") => common.report = Some(parser.value()?.string()?),
            Long("headless") => common.headless = true,
            Long("png") => common.png = true,
            Long("plot") => common.plot = Some(parser.value()?.string()?),
            Long("strict") => common.strict = true,
            Long("no-analysis") => common.no_analysis = true,
            Long("ros2") => common.ros2 = true,
            Long("idle") => common.idle = Some(seconds(&mut parser, "--idle")?),
            Long("wait") => common.wait = Some(seconds(&mut parser, "--wait")?),
            Long("discovery") => common.discovery = Some(parser.value()?.string()?),
            Long("domain") => {
                let v = parser.value()?.string()?;
                common.domain =
                    Some(v.parse().ok().filter(|d: &u16| *d <= 232).ok_or_else(|| {
                        format!("--domain takes a ROS domain id between 0 and 232, not `{v}`")
                    })?);
            }
            Long("emit-smt2") => common.emit_smt2 = Some(parser.value()?.string()?),
            Long("extra-objects") => {
                let v = parser.value()?.string()?;
                common.extra_objects = Some(
                    v.parse()
                        .map_err(|_| format!("--extra-objects takes a whole number, not `{v}`"))?,
                );
            }
            Long("overlap-objects") => {
                let v = parser.value()?.string()?;
                common.overlap_objects =
                    Some(v.parse().map_err(|_| {
                        format!("--overlap-objects takes a whole number, not `{v}`")
                    })?);
            }
            Long("help") | Short('h') => {
                print!("{USAGE}");
                return Ok(EXIT_OK);
            }
            Value(v) if common.spec.is_none() => {
                common.spec = Some(v.string()?);
            }
            Value(v) if cmd == "explain" && common.rest.is_empty() => common.rest.push(v.string()?),
            other => return Err(other.unexpected().into()),
        }
    }
    refuse_foreign(&cmd, &given)?;
    match cmd.as_str() {
        "check" => check(&common),
        "frames" => crate::monitor::frames(&common),
        "formulas" => formulas(&common),
        "monitor" => crate::monitor::run(&common),
        "simulate" => crate::simulate::run(&common),
        "demo" => crate::demo::run(&common),
        "render" => crate::pictures::render(&common),
        "explain" => crate::pictures::explain(&common),
        "report" => crate::pictures::report(&common),
        other => Err(format!("unknown command `{other}`\n\n{USAGE}").into()),
    }
}

/// The options each command uses; any other is refused, never ignored.
pub const OPTIONS: &[(&str, &[&str])] = &[
    (
        "check",
        &[
            "--param",
            "--format",
            "--strict",
            "--emit-smt2",
            "--extra-objects",
            "--overlap-objects",
            "--no-analysis",
        ],
    ),
    ("formulas", &["--param", "--format"]),
    (
        "monitor",
        &[
            "--param",
            "--format",
            "--input",
            "-i",
            "--map",
            "--input-format",
            "--events",
            "--every-frame",
            "--horizon",
            "--debounce",
            "--hysteresis",
            "--stats",
            "--rate",
            "--ros2",
            "--domain",
            "--discovery",
            "--idle",
        ],
    ),
    (
        "frames",
        &[
            "--param",
            "--input",
            "-i",
            "--map",
            "--input-format",
            "--rate",
            "--ros2",
            "--domain",
            "--discovery",
            "--idle",
        ],
    ),
    (
        "simulate",
        &[
            "--scenario",
            "--rate",
            "--duration",
            "--seed",
            "--out",
            "-o",
            "--ros2",
            "--speed",
            "--wait",
            "--domain",
            "--discovery",
        ],
    ),
    (
        "demo",
        &[
            "--param",
            "--scenario",
            "--spec",
            "--port",
            "--bind",
            "--speed",
            "--headless",
            "--horizon",
            "--debounce",
            "--hysteresis",
            "--report",
            "--seed",
            "--duration",
            "--rate",
            "--ros2",
            "--map",
            "--domain",
            "--discovery",
            "--idle",
            "--input",
            "-i",
            "--input-format",
        ],
    ),
    ("render", &["--param", "--out", "-o", "--png"]),
    ("explain", &["--param"]),
    (
        "report",
        &[
            "--param",
            "--input",
            "-i",
            "--map",
            "--input-format",
            "--out",
            "-o",
            "--plot",
            "--horizon",
            "--debounce",
            "--hysteresis",
            "--rate",
        ],
    ),
];

/// An option the command does not use is an error that names the commands that do.
fn refuse_foreign(cmd: &str, given: &[String]) -> Result<(), Error> {
    let Some((_, allowed)) = OPTIONS.iter().find(|(c, _)| *c == cmd) else {
        return Ok(());
    };
    for g in given {
        if g == "--help" || g == "-h" || allowed.contains(&g.as_str()) {
            continue;
        }
        let users: Vec<&str> = (OPTIONS.iter())
            .filter(|(_, opts)| opts.contains(&g.as_str()))
            .map(|(c, _)| *c)
            .collect();
        let hint = match users.as_slice() {
            [] => String::new(),
            [one] => format!("; `tscx {one}` takes it"),
            many => format!(
                "; {} take it",
                many.iter()
                    .map(|c| format!("`tscx {c}`"))
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
        };
        return Err(format!("`tscx {cmd}` does not use {g}{hint}").into());
    }
    Ok(())
}

pub fn spec_path(c: &Common) -> Result<&str, Error> {
    c.spec
        .as_deref()
        .ok_or_else(|| format!("missing SPEC, the .tsc file\n\n{USAGE}").into())
}

fn check(c: &Common) -> Result<u8, Error> {
    crate::analysis::check(c, c.format == Format::Json)
}

fn formulas(c: &Common) -> Result<u8, Error> {
    let path = spec_path(c)?;
    let (model, file) = match spec::load(path, &c.params, true)? {
        Loaded::SpecErrors => return Ok(EXIT_SPEC),
        Loaded::Model(m, f, _) => (m, f),
    };
    let mut out = std::io::stdout().lock();
    let w = |out: &mut std::io::StdoutLock, s: String| writeln!(out, "{s}");
    // Which of each explanation's manoeuvre nodes its context implies (the onset skips
    // them), as 1-based positions in the manoeuvre's chart.
    let implied = tscx_analysis::implied(&model, &tscx_analysis::Options::default());
    let implied_in = |e: usize, m: &tscx_model::Manoeuvre| -> (Vec<usize>, usize) {
        let mut nodes = Vec::new();
        m.chart.nodes(&mut nodes);
        let pos = (nodes.iter().enumerate())
            .filter(|(_, n)| implied.contains(&(e, **n)))
            .map(|(k, _)| k + 1)
            .collect();
        (pos, nodes.len())
    };
    if c.format == Format::Json {
        let mut v = model.formulas_json(&file);
        if let Some(ms) = v["manoeuvres"].as_array_mut() {
            for (mi, mv) in ms.iter_mut().enumerate() {
                let Some(of) = mv["explanations"].as_array_mut() else {
                    continue;
                };
                for x in of {
                    let Some(ei) = (model.explanations.iter())
                        .position(|e| x["explanation"] == e.name.as_str())
                    else {
                        continue;
                    };
                    x["implied_nodes"] = implied_in(ei, &model.manoeuvres[mi]).0.into();
                }
            }
        }
        w(&mut out, v.to_string())?;
        return Ok(EXIT_OK);
    }
    let block =
        |out: &mut std::io::StdoutLock, head: String, lines: Vec<String>| -> std::io::Result<()> {
            let indent = " ".repeat(head.chars().count() + 1);
            for (i, l) in lines.iter().enumerate() {
                if i == 0 {
                    writeln!(out, "{head} {l}")?;
                } else {
                    writeln!(out, "{indent}{l}")?;
                }
            }
            Ok(())
        };
    let mut listed_m = vec![false; model.manoeuvres.len()];
    let mut listed_s = vec![false; model.situations.len()];
    for (ei, e) in model.explanations.iter().enumerate() {
        w(
            &mut out,
            format!(
                "// explanation {}{}",
                e.name,
                e.description
                    .as_ref()
                    .map(|d| format!(": {d}"))
                    .unwrap_or_default()
            ),
        )?;
        let s = &model.situations[e.context.0];
        listed_s[e.context.0] = true;
        block(
            &mut out,
            format!("{} =", s.name),
            model.node_to_lines(s.node),
        )?;
        for (kind, set) in [("F_E", &e.expectable), ("F_V", &e.unexpectable)] {
            for m in set.iter() {
                listed_m[m.0] = true;
                let man = &model.manoeuvres[m.0];
                block(
                    &mut out,
                    format!("{kind} {} =", man.name),
                    model.chart_to_lines(&man.chart),
                )?;
                let (pos, n) = implied_in(ei, man);
                if !pos.is_empty() {
                    let list: Vec<String> = pos.iter().map(|p| p.to_string()).collect();
                    let onset = if pos.len() == n {
                        "it has no onset".to_string()
                    } else {
                        "its onset is the first frame of the first node it does not imply"
                            .to_string()
                    };
                    w(
                        &mut out,
                        format!(
                            "    // ⊨ {} implies node{} {} of {n}: {onset}",
                            s.name,
                            if pos.len() == 1 { "" } else { "s" },
                            list.join(", ")
                        ),
                    )?;
                }
            }
        }
        w(&mut out, String::new())?;
    }
    for (_, s) in model
        .situations
        .iter()
        .enumerate()
        .filter(|(i, _)| !listed_s[*i])
    {
        w(&mut out, "// situation in no explanation".into())?;
        block(
            &mut out,
            format!("{} =", s.name),
            model.node_to_lines(s.node),
        )?;
    }
    for (_, m) in model
        .manoeuvres
        .iter()
        .enumerate()
        .filter(|(i, _)| !listed_m[*i])
    {
        w(&mut out, "// manoeuvre in no explanation".into())?;
        block(
            &mut out,
            format!("{} =", m.name),
            model.chart_to_lines(&m.chart),
        )?;
    }
    Ok(EXIT_OK)
}

impl From<tscx_source::SourceError> for Error {
    fn from(e: tscx_source::SourceError) -> Error {
        match e {
            tscx_source::SourceError::Io(e) => Error::Io(e),
            other => Error::Usage(other.to_string()),
        }
    }
}

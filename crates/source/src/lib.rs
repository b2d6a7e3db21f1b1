//! Frames from wherever a user has them. [`Source::open`] picks the reader for an input:
//! JSON Lines, wide CSV through a mapping file, a recorded ROS 2 bag (MCAP) through a ROS 2
//! mapping, or live ROS 2 topics; when the mapping has a `[map]` table, its road stage
//! turns map positions into road coordinates.
//!
//! This crate sits above `tscx-io` and `tscx-ros2` and below the command line; it knows
//! nothing of the monitor. A source yields frames laid out in slots ([`Read::Frame`]) and
//! says what was not a frame ([`Read::Bad`], [`Read::Warning`]) with its line or message
//! number, so that whoever evaluates the frames can report the bad ones and go on.

use std::io::BufRead;
use std::path::Path;

use tscx_io::road::{MapSpec, RoadStage};
use tscx_io::ship::ShipStage;
use tscx_io::{Format, Input, Mapping, Next};
use tscx_model::frame::Frame;
use tscx_model::layout::{Layout, SlotFrame};
use tscx_model::Model;

#[cfg(feature = "live")]
pub use tscx_ros2::live::{LiveOptions, LiveSource};

/// The topic every event goes out on from a live source, as the event's JSON in a
/// `std_msgs/String`.
pub const EVENTS_TOPIC: &str = "/tscx/events";

/// What to read, as the user said it.
#[derive(Debug, Clone, Default)]
pub struct Options {
    /// A file, `-` for standard input, or a bag (file or rosbag2 directory); `None` with
    /// `live` reads live topics.
    pub input: Option<String>,
    /// `jsonl` or `csv`; by default, the input's extension decides.
    pub format: Option<String>,
    /// A mapping file: CSV columns or ROS 2 topics to attributes, and an optional map.
    pub map: Option<String>,
    /// Frames cut at this rate (Hz) from ROS 2 data instead of the mapping's clock.
    pub rate: Option<f64>,
    /// Live ROS 2 topics instead of `input`.
    pub live: Option<LiveSettings>,
}

/// How to take part in a live ROS 2 graph.
#[cfg(feature = "live")]
pub type LiveSettings = LiveOptions;
/// Live ROS 2 needs the `live` feature; without it the type exists so that options can
/// say the user asked for it.
#[cfg(not(feature = "live"))]
#[derive(Debug, Clone, Default)]
pub struct LiveSettings;

/// Why a source cannot be opened or read on.
#[derive(Debug)]
pub enum SourceError {
    /// Options that are missing or do not go together.
    Usage(String),
    /// A file that cannot be read.
    Read {
        /// The file.
        path: String,
        /// Why it cannot be read.
        error: std::io::Error,
    },
    /// A mapping file (CSV, JSON Lines or ROS 2), or its `[map]` table, with an error
    /// that names its line and column.
    Mapping(tscx_io::MappingError),
    /// An OpenDRIVE map that cannot be read.
    Map(tscx_map::MapError),
    /// A CSV input whose header does not match its mapping.
    Open {
        /// The input file.
        input: String,
        /// What does not fit.
        error: tscx_io::OpenError,
    },
    /// A bag that cannot be read on.
    Bag(tscx_ros2::SourceError),
    /// Live topics that cannot be joined or read.
    #[cfg(feature = "live")]
    Live(tscx_ros2::live::LiveError),
    /// Reading the input failed.
    Io(std::io::Error),
}

impl std::fmt::Display for SourceError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            SourceError::Usage(s) => f.write_str(s),
            #[cfg(feature = "live")]
            SourceError::Live(e) => write!(f, "{e}"),
            SourceError::Read { path, error } => write!(f, "cannot read `{path}`: {error}"),
            SourceError::Mapping(e) => write!(f, "{e}"),
            SourceError::Map(e) => write!(f, "{e}"),
            SourceError::Open { input, error } => write!(f, "{input}: {error}"),
            SourceError::Bag(e) => write!(f, "{e}"),
            SourceError::Io(e) => write!(f, "{e}"),
        }
    }
}

impl std::error::Error for SourceError {}

impl From<std::io::Error> for SourceError {
    fn from(e: std::io::Error) -> SourceError {
        SourceError::Io(e)
    }
}

fn usage(s: impl Into<String>) -> SourceError {
    SourceError::Usage(s.into())
}

fn read_file(path: &str) -> Result<String, SourceError> {
    std::fs::read_to_string(path).map_err(|error| SourceError::Read {
        path: path.to_string(),
        error,
    })
}

/// What the next read gave.
#[derive(Debug, Clone, PartialEq)]
pub enum Read {
    /// A frame, laid out in the slot frame given. `line` is its line for line-based
    /// input (a frame the evaluator refuses is named by it); ROS 2 frames are counted by
    /// whoever reads them.
    Frame {
        /// The frame's line, for line-based input.
        line: Option<u64>,
    },
    /// A line or message that is no frame: its line or message number where it has one,
    /// its time where known, the field at fault (empty when none), and why.
    Bad {
        /// Its line or message number.
        number: Option<u64>,
        /// Its time stamp, when known.
        t: Option<f64>,
        /// The field at fault; empty for the whole line or message.
        field: String,
        /// Why it is no frame.
        message: String,
    },
    /// Something the user should know that is not about one frame (a mapped topic that
    /// never appears in a bag).
    Warning(String),
    /// The input has ended.
    End,
}

impl Read {
    /// A frame in the frame contract laid out into `frame`: `Frame`, or `Bad` at its
    /// time when it does not fit the model (an object of an unknown class).
    pub fn laid_out(layout: &Layout, frame: &mut SlotFrame, f: &Frame) -> Read {
        match frame.fill(layout, f) {
            Ok(()) => Read::Frame { line: None },
            Err(e) => Read::Bad {
                number: None,
                t: Some(f.t),
                field: String::new(),
                message: e.to_string(),
            },
        }
    }
}

/// Where frames come from.
enum Kind {
    Lines(Box<Input<Box<dyn BufRead>>>),
    Bag {
        source: Box<tscx_ros2::BagSource>,
        /// Frames and bad messages so far: the number a bad one carries.
        count: u64,
        last: Option<Frame>,
    },
    #[cfg(feature = "live")]
    Live {
        source: Box<LiveSource>,
        count: u64,
        last: Option<Frame>,
    },
}

/// An open source of frames, with the road stage of its mapping's map if it has one, or
/// the own-ship stage of a mapping of latitudes and longitudes.
pub struct Source {
    kind: Kind,
    road: Option<Box<RoadStage>>,
    ship: Option<Box<ShipStage>>,
}

impl Source {
    /// Open what `options` names for the model laid out in `layout`.
    pub fn open(options: &Options, model: &Model, layout: &Layout) -> Result<Source, SourceError> {
        if options.live.is_some() && options.input.is_none() {
            return open_live(options, model);
        }
        let input = options
            .input
            .as_deref()
            .ok_or_else(|| usage("monitor needs --input FILE (or - for standard input)"))?;
        if tscx_ros2::is_bag(input) {
            return open_bag(options, model, input);
        }
        if options.live.is_some() {
            return Err(usage("--ros2 reads live topics: leave out --input"));
        }
        let format = match options.format.as_deref() {
            Some("csv") => Format::Csv,
            Some("jsonl") | Some("json") => Format::Jsonl,
            Some(other) => {
                return Err(usage(format!(
                    "unknown input format `{other}`: use jsonl or csv"
                )))
            }
            None if input.ends_with(".csv") => Format::Csv,
            None => Format::Jsonl,
        };
        let reader: Box<dyn BufRead> = if input == "-" {
            Box::new(std::io::stdin().lock())
        } else {
            let f = std::fs::File::open(input).map_err(|error| SourceError::Read {
                path: input.to_string(),
                error,
            })?;
            Box::new(std::io::BufReader::with_capacity(1 << 16, f))
        };
        match format {
            Format::Jsonl => {
                let Some(map_path) = options.map.as_deref() else {
                    return Ok(Source::lines(Input::jsonl(reader), None));
                };
                // JSON Lines carry the object model's names: a mapping may only name a map.
                let text = read_file(map_path)?;
                let mapping =
                    Mapping::parse(map_path, &text, layout).map_err(SourceError::Mapping)?;
                let Some(spec) = &mapping.map else {
                    return Err(usage(format!("{map_path}: JSON Lines frames carry the object model's names; a mapping for them has only a [map] table (CSV input is what [objects] are for)")));
                };
                if mapping.objects().next().is_some() {
                    return Err(usage(format!("{map_path}: JSON Lines frames carry their objects; a mapping for them has only a [map] table")));
                }
                let road = road_stage(spec, model, layout, map_path, &text, Vec::new())?;
                Ok(Source::lines(Input::jsonl(reader), Some(road)))
            }
            Format::Csv => {
                let map_path = options.map.as_deref().ok_or_else(|| usage("CSV input needs --map MAPPING.toml: it gives each object its class and each column its attribute"))?;
                let text = read_file(map_path)?;
                let mapping =
                    Mapping::parse(map_path, &text, layout).map_err(SourceError::Mapping)?;
                // The ego vehicle is an object of the ego role's class: `ego = "road"`
                // would leave every verdict unknown.
                let want = model.roles[0].class;
                let ego = mapping.objects().find(|(id, _)| *id == mapping.ego());
                if let Some((id, class)) = ego.filter(|(_, c)| *c != want) {
                    return Err(SourceError::Mapping(tscx_io::mapping::MappingError {
                        file: map_path.to_string(),
                        at: tscx_io::mapping::locate_key(&text, "ego"),
                        message: format!(
                            "`ego = \"{id}\"` is a {}, but the spec's ego is a {}",
                            model.classes[class.0].name, model.classes[want.0].name
                        ),
                    }));
                }
                // Every role of the spec can be bound only to an object the mapping
                // declares: one without any would leave its contexts unknown or false
                // on every line.
                for role in model.roles.iter().skip(1) {
                    if !mapping.objects().any(|(_, c)| c == role.class) {
                        let class = &model.classes[role.class.0].name;
                        return Err(SourceError::Mapping(tscx_io::mapping::MappingError {
                            file: map_path.to_string(),
                            at: None,
                            message: format!(
                                "the spec's role `{}` is a {class}, and the mapping declares no {class}: add [objects.NAME] with class = \"{class}\"",
                                role.name
                            ),
                        }));
                    }
                }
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
                let ship = match &mapping.own_ship {
                    Some(spec) => Some(Box::new(
                        ShipStage::new(spec, model, layout, map_path, &text)
                            .map_err(SourceError::Mapping)?,
                    )),
                    None => None,
                };
                let input =
                    Input::csv(reader, mapping, layout).map_err(|error| SourceError::Open {
                        input: input.to_string(),
                        error,
                    })?;
                let mut source = Source::lines(input, road);
                source.ship = ship;
                Ok(source)
            }
        }
    }

    fn lines(input: Input<Box<dyn BufRead>>, road: Option<Box<RoadStage>>) -> Source {
        Source {
            kind: Kind::Lines(Box::new(input)),
            road,
            ship: None,
        }
    }

    /// The road stage, taken out, for a reader that applies it itself (to show a frame
    /// both as read and on the road).
    pub fn take_road(&mut self) -> Option<Box<RoadStage>> {
        self.road.take()
    }

    /// The road stage, if the mapping names a map.
    pub fn road(&self) -> Option<&RoadStage> {
        self.road.as_deref()
    }

    /// The next frame with the road stage applied.
    pub fn next(&mut self, layout: &Layout, frame: &mut SlotFrame) -> Result<Read, SourceError> {
        let read = self.next_raw(layout, frame)?;
        if let Read::Frame { .. } = &read {
            if let Some(road) = &self.road {
                road.apply(frame);
            }
            if let Some(ship) = &self.ship {
                ship.apply(frame);
            }
        }
        Ok(read)
    }

    /// The next frame as read, before the road stage.
    pub fn next_raw(
        &mut self,
        layout: &Layout,
        frame: &mut SlotFrame,
    ) -> Result<Read, SourceError> {
        let (item, count, last, bag) = match &mut self.kind {
            Kind::Lines(input) => {
                return Ok(match input.next(layout, frame)? {
                    Next::End => Read::End,
                    Next::Frame => Read::Frame {
                        line: Some(input.line()),
                    },
                    Next::Bad {
                        line,
                        t,
                        field,
                        message,
                    } => Read::Bad {
                        number: Some(line),
                        t,
                        field: field.to_string(),
                        message,
                    },
                })
            }
            Kind::Bag {
                source,
                count,
                last,
            } => {
                let item = source.next_item().map_err(SourceError::Bag)?;
                (item, count, last, Some(&mut **source))
            }
            #[cfg(feature = "live")]
            Kind::Live {
                source,
                count,
                last,
            } => (
                source.next_item().map_err(SourceError::Live)?,
                count,
                last,
                None,
            ),
        };
        let Some(item) = item else {
            return Ok(Read::End);
        };
        Ok(match item {
            tscx_ros2::Item::Warning(w) => Read::Warning(w),
            tscx_ros2::Item::Frame(f) => {
                *count += 1;
                let read = Read::laid_out(layout, frame, &f);
                // The frame before is written over by the bag's next one.
                if let (Some(old), Some(bag)) = (last.replace(f), bag) {
                    bag.recycle(old);
                }
                read
            }
            tscx_ros2::Item::Bad { t, field, message } => {
                *count += 1;
                Read::Bad {
                    number: Some(*count),
                    t,
                    field: field.to_string(),
                    message,
                }
            }
        })
    }

    /// Frames and bad messages read so far from a ROS 2 source (0 for line input, whose
    /// reads carry their lines).
    pub fn count(&self) -> u64 {
        match &self.kind {
            Kind::Lines(_) => 0,
            Kind::Bag { count, .. } => *count,
            #[cfg(feature = "live")]
            Kind::Live { count, .. } => *count,
        }
    }

    /// Whether this source reads lines (JSON Lines, CSV), whose bad reads carry their line.
    pub fn reads_lines(&self) -> bool {
        matches!(self.kind, Kind::Lines(_))
    }

    /// Whether this source reads live topics rather than a file.
    pub fn is_live(&self) -> bool {
        match &self.kind {
            Kind::Lines(_) | Kind::Bag { .. } => false,
            #[cfg(feature = "live")]
            Kind::Live { .. } => true,
        }
    }

    /// The last frame read, for pictures of it (ROS 2 sources only).
    pub fn last_frame(&self) -> Option<&Frame> {
        match &self.kind {
            Kind::Lines(_) => None,
            Kind::Bag { last, .. } => last.as_ref(),
            #[cfg(feature = "live")]
            Kind::Live { last, .. } => last.as_ref(),
        }
    }

    /// Send lines (events as JSON) on to the ROS 2 graph on [`EVENTS_TOPIC`] when the
    /// frames come from it; other sources ignore them.
    pub fn publish<'a>(&self, lines: impl IntoIterator<Item = &'a str>) -> Result<(), SourceError> {
        #[cfg(feature = "live")]
        if let Kind::Live { source, .. } = &self.kind {
            for l in lines {
                source
                    .publish_string(EVENTS_TOPIC, l)
                    .map_err(SourceError::Live)?;
            }
            return Ok(());
        }
        let _ = lines;
        Ok(())
    }
}

/// The road stage of a mapping's `[map]` table: the map read (relative to the mapping
/// file) and resolved against the spec. `roads` are the objects of a road class the
/// mapping declares; with exactly one, it is the road objects are placed on by default.
pub fn road_stage(
    spec: &MapSpec,
    model: &Model,
    layout: &Layout,
    map_path: &str,
    text: &str,
    roads: Vec<String>,
) -> Result<Box<RoadStage>, SourceError> {
    let dir = Path::new(map_path).parent().unwrap_or(Path::new(""));
    let net = tscx_map::load(&dir.join(&spec.file)).map_err(SourceError::Map)?;
    let default_road = match roads.as_slice() {
        [one] => Some(one.clone()),
        _ => None,
    };
    let stage = RoadStage::new(spec, net, model, layout, map_path, text, default_road)
        .map_err(SourceError::Mapping)?;
    Ok(Box::new(stage))
}

/// The ROS 2 mapping of `options.map`, with `options.rate` as its clock when given.
/// With the mapping, its text, for the places of errors in its `[map]` table.
pub fn ros2_mapping(
    options: &Options,
    model: &Model,
) -> Result<(tscx_ros2::RosMapping, String), SourceError> {
    let map_path = options.map.as_deref().ok_or_else(|| {
        usage("ROS 2 data needs --map MAPPING.toml: it says which topic and field feed which attribute (examples/carla.toml is one for the CARLA bridge)")
    })?;
    let text = read_file(map_path)?;
    let mut mapping =
        tscx_ros2::RosMapping::parse(map_path, &text, model).map_err(SourceError::Mapping)?;
    if let Some(r) = options.rate {
        if !(r > 0.0 && r <= 1000.0) {
            return Err(usage(format!("--rate {r} must be between 0 and 1000")));
        }
        mapping.clock = tscx_ros2::Clock::Rate(r);
    }
    Ok((mapping, text))
}

/// The road stage of a ROS 2 mapping's `[map]` table; `text` is the mapping's.
pub fn ros2_road(
    mapping: &tscx_ros2::RosMapping,
    text: &str,
    model: &Model,
) -> Result<Option<Box<RoadStage>>, SourceError> {
    let Some(spec) = &mapping.map else {
        return Ok(None);
    };
    let layout = Layout::new(model);
    let roads: Vec<String> = (mapping.objects.iter())
        .filter(|o| {
            model
                .class(&o.class)
                .is_some_and(|c| !model.classes[c.0].lanes.is_empty())
        })
        .map(|o| o.id.clone())
        .collect();
    road_stage(spec, model, &layout, &mapping.file, text, roads).map(Some)
}

fn open_bag(options: &Options, model: &Model, input: &str) -> Result<Source, SourceError> {
    let (mapping, text) = ros2_mapping(options, model)?;
    let road = ros2_road(&mapping, &text, model)?;
    let source = tscx_ros2::BagSource::open(Path::new(input), mapping).map_err(SourceError::Bag)?;
    Ok(Source {
        kind: Kind::Bag {
            source: Box::new(source),
            count: 0,
            last: None,
        },
        road,
        ship: None,
    })
}

#[cfg(feature = "live")]
fn open_live(options: &Options, model: &Model) -> Result<Source, SourceError> {
    let (mapping, text) = ros2_mapping(options, model)?;
    let road = ros2_road(&mapping, &text, model)?;
    let settings = options.live.clone().unwrap_or_default();
    let mut source = LiveSource::open(mapping, settings).map_err(SourceError::Live)?;
    source
        .string_topic(EVENTS_TOPIC)
        .map_err(SourceError::Live)?;
    Ok(Source {
        kind: Kind::Live {
            source: Box::new(source),
            count: 0,
            last: None,
        },
        road,
        ship: None,
    })
}

#[cfg(not(feature = "live"))]
fn open_live(_: &Options, _: &Model) -> Result<Source, SourceError> {
    Err(usage("this tscx was built without live ROS 2 support; build it with `cargo build --release --features ros2` (recorded bags need no feature: --input drive.mcap)"))
}

//! Monitoring many drives in parallel, with results in input order.

use std::sync::atomic::{AtomicU64, Ordering};

use rayon::prelude::*;
use tscx_model::layout::SlotFrame;
use tscx_model::Model;
use tscx_monitor::{Event, Monitor, Options};
use tscx_pipeline::{Collect, Pipeline, Sink, Step};
use tscx_source::Source;

use crate::inputs::{Input, InputKind};

/// The mappings of a batch: one for CSV inputs, one for bags (JSON Lines need none).
#[derive(Clone, Debug, Default)]
pub struct Maps {
    /// How CSV columns become attributes.
    pub csv: Option<String>,
    /// How ROS 2 topics become attributes.
    pub ros2: Option<String>,
}

impl Maps {
    /// Add a mapping file where it belongs, by the kind its tables declare
    /// ([`tscx_io::mapping::Kind::of`]): one that reads ROS 2 topics serves bags, any
    /// other CSV files. A second mapping of a kind is refused with the first one's name.
    pub fn add(&mut self, path: &str) -> Result<(), MapsError> {
        let text = std::fs::read_to_string(path).map_err(|e| MapsError::Read {
            path: path.to_string(),
            message: e.to_string(),
        })?;
        let kind = tscx_io::mapping::Kind::of(path, &text).map_err(MapsError::Mapping)?;
        let slot = match kind {
            tscx_io::mapping::Kind::Ros2 => &mut self.ros2,
            tscx_io::mapping::Kind::Csv => &mut self.csv,
        };
        if let Some(first) = slot {
            return Err(MapsError::Twice {
                path: path.to_string(),
                first: first.clone(),
                kind,
            });
        }
        *slot = Some(path.to_string());
        Ok(())
    }
}

/// Why a batch's mapping is refused.
#[derive(Debug)]
pub enum MapsError {
    /// It cannot be read.
    Read {
        /// The file.
        path: String,
        /// Why.
        message: String,
    },
    /// It is no mapping (not TOML).
    Mapping(tscx_io::mapping::MappingError),
    /// A mapping of its kind is given already.
    Twice {
        /// The file.
        path: String,
        /// The mapping of the same kind given before.
        first: String,
        /// Their kind.
        kind: tscx_io::mapping::Kind,
    },
}

impl std::fmt::Display for MapsError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            MapsError::Read { path, message } => write!(f, "cannot read `{path}`: {message}"),
            MapsError::Mapping(e) => write!(f, "{e}"),
            MapsError::Twice { path, first, kind } => write!(
                f,
                "--map {path}: a {} mapping is given already (`{first}`); give one for CSV files and one for bags",
                match kind {
                    tscx_io::mapping::Kind::Ros2 => "ROS 2",
                    tscx_io::mapping::Kind::Csv => "CSV",
                }
            ),
        }
    }
}

impl std::error::Error for MapsError {}

/// One drive's result.
#[derive(Clone, Debug)]
pub struct Drive {
    /// Its place among the inputs, from 0.
    pub index: usize,
    /// What was read.
    pub input: Input,
    /// Frames monitored.
    pub frames: u64,
    /// Lines or messages that were no frame.
    pub bad_frames: u64,
    /// The first and last time stamps.
    pub t_first: Option<f64>,
    /// The last time stamp.
    pub t_last: Option<f64>,
    /// The share of the drive's time no context held (⊥).
    pub uncovered_share: f64,
    /// Its events, in order.
    pub events: Vec<Event>,
    /// Why it failed (it may have events up to the failure), `None` if it did not.
    pub error: Option<String>,
    /// Warnings of its source (a mapped topic that never appears).
    pub warnings: Vec<String>,
    /// With [`Batch::keep_frames`]: for each step that had events, the frame it was made
    /// on (`None` for a line that was no frame) and how many events it had; an
    /// explanation history needs the frame at each entry.
    pub steps: Vec<(Option<SlotFrame>, usize)>,
}

/// The most `bad_frame` events a drive keeps in the events table; the drives table
/// counts every bad frame. A file of garbage lines then costs no memory per line.
pub const BAD_FRAMES_KEPT: usize = 1000;

/// Advances the frame counter of a batch's progress every 4,096 steps, not per frame.
struct Counted<'p> {
    progress: &'p Progress,
    since: u64,
}

impl Counted<'_> {
    fn flush(&mut self) {
        self.progress
            .frames
            .fetch_add(self.since, Ordering::Relaxed);
        self.since = 0;
    }
}

impl Sink for Counted<'_> {
    fn step(&mut self, step: &Step<'_>) -> std::io::Result<()> {
        if !step.end {
            self.since += 1;
            if self.since == 4096 {
                self.flush();
            }
        }
        Ok(())
    }
}

/// Counters that the workers advance while a batch runs, for a progress display.
#[derive(Debug, Default)]
pub struct Progress {
    /// Drives finished.
    pub done: AtomicU64,
    /// Drives failed.
    pub failed: AtomicU64,
    /// Frames monitored.
    pub frames: AtomicU64,
}

/// A batch: the model and how to monitor and read each drive.
pub struct Batch<'m> {
    /// The spec's model.
    pub model: &'m Model,
    /// The monitor's options.
    pub options: Options,
    /// The mappings.
    pub maps: Maps,
    /// Frames cut at this rate from ROS 2 data instead of the mapping's clock.
    pub rate: Option<f64>,
    /// Keep the frames an explanation history needs ([`Drive::steps`]).
    pub keep_frames: bool,
    /// Advanced as drives finish.
    pub progress: Progress,
}

impl Batch<'_> {
    /// Monitor one drive.
    pub fn monitor(&self, index: usize, input: &Input) -> Drive {
        let mut d = Drive {
            index,
            input: input.clone(),
            frames: 0,
            bad_frames: 0,
            t_first: None,
            t_last: None,
            uncovered_share: 0.0,
            events: Vec::new(),
            error: None,
            warnings: Vec::new(),
            steps: Vec::new(),
        };
        self.read(&mut d);
        self.progress.done.fetch_add(1, Ordering::Relaxed);
        if d.error.is_some() {
            self.progress.failed.fetch_add(1, Ordering::Relaxed);
        }
        d
    }

    fn read(&self, d: &mut Drive) {
        let monitor = match Monitor::new(self.model, self.options.clone()) {
            Ok(m) => m,
            Err(e) => {
                d.error = Some(e.to_string());
                return;
            }
        };
        let path = d.input.path.to_string_lossy().into_owned();
        let (map, format) = match d.input.kind {
            InputKind::Jsonl => (None, Some("jsonl")),
            InputKind::Csv => (self.maps.csv.clone(), Some("csv")),
            InputKind::Bag => (self.maps.ros2.clone(), None),
        };
        if map.is_none() && d.input.kind != InputKind::Jsonl {
            d.error = Some(format!(
                "a {} input is read through a mapping: give --map {}",
                d.input.kind.name(),
                match d.input.kind {
                    InputKind::Csv => "MAPPING.toml (a CSV mapping)",
                    _ => "MAPPING.toml (a ROS 2 mapping with [topics])",
                }
            ));
            return;
        }
        let options = tscx_source::Options {
            input: Some(path),
            format: format.map(str::to_string),
            map,
            rate: self.rate,
            live: None,
        };
        let layout = monitor.layout().clone();
        let mut src = match Source::open(&options, self.model, &layout) {
            Ok(s) => s,
            Err(e) => {
                d.error = Some(e.to_string());
                return;
            }
        };
        let mut collect = Collect {
            frames: self.keep_frames,
            bad_frames: Some(BAD_FRAMES_KEPT),
            ..Collect::default()
        };
        let mut counted = Counted {
            progress: &self.progress,
            since: 0,
        };
        let mut drive = Pipeline::new(Box::new(monitor))
            .sink(&mut collect)
            .sink(&mut counted);
        // A drive that fails keeps its events up to the failure, and its stream is
        // still ended: the outcomes the horizon decides are not lost.
        if let Err(e) = drive.run(&mut src) {
            d.error = Some(e.to_string());
        }
        if let Err(e) = drive.finish(&mut src) {
            d.error.get_or_insert(e.to_string());
        }
        let monitor = drive.into_monitor();
        counted.flush();
        d.events = collect.events;
        d.steps = collect.steps;
        d.warnings = collect.warnings;
        if collect.dropped > 0 {
            d.warnings.push(format!(
                "{} more lines that were no frame are counted but not kept as events (the first {BAD_FRAMES_KEPT} are)",
                collect.dropped
            ));
        }
        let stats = monitor.statistics();
        d.frames = stats.frames;
        d.bad_frames = stats.bad_frames;
        d.t_first = stats.first_t;
        d.t_last = stats.last_t;
        d.uncovered_share = stats.uncovered_share();
    }

    /// Monitor `inputs` on `jobs` threads, `chunk` drives at a time, and give each
    /// result to `each` in input order. The results do not depend on `jobs`; at most a
    /// chunk of results is held at once.
    pub fn run<E>(
        &self,
        inputs: &[Input],
        jobs: usize,
        chunk: usize,
        mut each: impl FnMut(Drive) -> Result<(), E>,
    ) -> Result<(), E> {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(jobs.max(1))
            .thread_name(|i| format!("tscx-batch-{i}"))
            .build();
        let mut base = 0;
        for part in inputs.chunks(chunk.max(1)) {
            let results: Vec<Drive> = match &pool {
                Ok(pool) => pool.install(|| {
                    (part.par_iter().enumerate())
                        .map(|(i, input)| self.monitor(base + i, input))
                        .collect()
                }),
                // Without threads (none can be started here), one after another.
                Err(_) => (part.iter().enumerate())
                    .map(|(i, input)| self.monitor(base + i, input))
                    .collect(),
            };
            base += part.len();
            for d in results {
                each(d)?;
            }
        }
        Ok(())
    }
}

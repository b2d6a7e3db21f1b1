//! One drive through its stages, wired once for every command.
//!
//! ```text
//! Input ──▶ layout (SlotFrame) ──▶ monitor ──▶ look-ahead ──▶ history ──▶ sinks
//!   ▲                               (events, renumbered by line)             │
//!   └──────────────── events back to the graph they came from (live ROS 2) ◀─┘
//! ```
//!
//! An [`Input`] yields frames laid out for the monitor (a file or bag through
//! `tscx-source`, the simulator's frames through [`Frames`], frames already laid out
//! through [`Slots`]) and says what was no frame. [`Pipeline::step`] runs one of them
//! through the monitor (under an error model when it has one), the predictor, and the
//! history's recorder, which puts recurrence and presentation on `enter` events before
//! any sink sees them; then every [`Sink`] gets the step: the frame (when it was one)
//! and its events. A bad line or message becomes a `bad_frame` event named by its line
//! or message number here, once, whatever the input. [`Pipeline::finish`] ends the
//! stream: the monitor's last events, the history's drive closed, each sink told.
//!
//! A command adds a stage by adding a sink; the loop is never copied.

use tscx_history::Recorder;
use tscx_io::road::RoadStage;
use tscx_model::frame::Frame;
use tscx_model::layout::{Layout, SlotFrame};
use tscx_monitor::predict::Predictor;
use tscx_monitor::uncertain::Monitoring;
use tscx_monitor::{Event, Kind};
pub use tscx_source::{Read, Source, SourceError};

/// Where a drive's frames come from.
pub trait Input {
    /// The next frame laid out into `frame`, or what was not a frame, or the end.
    fn next(&mut self, layout: &Layout, frame: &mut SlotFrame) -> Result<Read, SourceError>;

    /// The road stage that placed the last frame on a map, if the input has one.
    fn road(&self) -> Option<&RoadStage> {
        None
    }

    /// The last frame as it came, before it was laid out, for inputs that have one in
    /// the frame contract (the simulator's, a bag's, live topics').
    fn last_frame(&self) -> Option<&Frame> {
        None
    }

    /// A step's events, for an input that sends them back to where its frames came
    /// from (live ROS 2 topics); other inputs ignore them.
    fn events(&mut self, _events: &[Event]) -> Result<(), SourceError> {
        Ok(())
    }
}

impl Input for Source {
    fn next(&mut self, layout: &Layout, frame: &mut SlotFrame) -> Result<Read, SourceError> {
        Source::next(self, layout, frame)
    }

    fn road(&self) -> Option<&RoadStage> {
        Source::road(self)
    }

    fn last_frame(&self) -> Option<&Frame> {
        Source::last_frame(self)
    }

    fn events(&mut self, events: &[Event]) -> Result<(), SourceError> {
        if self.is_live() {
            let lines: Vec<String> = events.iter().map(|e| e.to_json().to_string()).collect();
            self.publish(lines.iter().map(String::as_str))?;
        }
        Ok(())
    }
}

/// Frames in the frame contract (the simulator's), laid out one by one; a frame that
/// does not fit the model is a bad frame at its time.
pub struct Frames<I> {
    frames: I,
    last: Option<Frame>,
}

impl<I: Iterator<Item = Frame>> Frames<I> {
    /// The frames of an iterator (`std::iter::from_fn(|| sim.next_frame())`).
    pub fn new(frames: I) -> Self {
        Frames { frames, last: None }
    }
}

impl<I: Iterator<Item = Frame>> Input for Frames<I> {
    fn next(&mut self, layout: &Layout, frame: &mut SlotFrame) -> Result<Read, SourceError> {
        self.last = self.frames.next();
        Ok(match &self.last {
            Some(f) => Read::laid_out(layout, frame, f),
            None => Read::End,
        })
    }

    fn last_frame(&self) -> Option<&Frame> {
        self.last.as_ref()
    }
}

/// Frames already laid out (a recording read once and replayed).
pub struct Slots<'a>(
    /// The frames, in order.
    pub std::slice::Iter<'a, SlotFrame>,
);

impl Input for Slots<'_> {
    fn next(&mut self, _: &Layout, frame: &mut SlotFrame) -> Result<Read, SourceError> {
        Ok(match self.0.next() {
            Some(f) => {
                frame.copy_from(f);
                Read::Frame { line: None }
            }
            None => Read::End,
        })
    }
}

/// What a sink is given for each step.
pub struct Step<'a> {
    /// The frame the monitor evaluated; `None` for a line or message that was no frame,
    /// and for the end of the stream.
    pub frame: Option<&'a SlotFrame>,
    /// The step's events, in order, history annotations included.
    pub events: &'a [Event],
    /// The monitor, after the step.
    pub monitor: &'a dyn Monitoring,
    /// The look-ahead, when the drive has one.
    pub predictor: Option<&'a Predictor>,
    /// The road stage that placed the frame on a map, when the input has one.
    pub road: Option<&'a RoadStage>,
    /// The frame as the input gave it, before layout, where it has one.
    pub raw: Option<&'a Frame>,
    /// This is the end of the stream: its events are the monitor's last.
    pub end: bool,
}

/// A consumer of a drive's steps: an event writer, a page, a table, a recorder.
pub trait Sink {
    /// One step: a frame (or a line that was none) and its events.
    fn step(&mut self, step: &Step<'_>) -> std::io::Result<()>;

    /// Something the user should know that is not about one frame (a mapped topic that
    /// never appears).
    fn warning(&mut self, _message: &str) -> std::io::Result<()> {
        Ok(())
    }

    /// The drive has ended; the last step came before.
    fn finish(&mut self, _end: &Step<'_>) -> std::io::Result<()> {
        Ok(())
    }
}

/// Why a drive stopped.
#[derive(Debug)]
pub enum Error {
    /// The input failed (a file that cannot be read, a damaged bag).
    Source(SourceError),
    /// The explanation history failed.
    History(tscx_history::Error),
    /// A sink could not write.
    Output(std::io::Error),
}

impl std::fmt::Display for Error {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Error::Source(e) => write!(f, "{e}"),
            Error::History(e) => write!(f, "{e}"),
            Error::Output(e) => write!(f, "{e}"),
        }
    }
}

impl std::error::Error for Error {}

impl From<SourceError> for Error {
    fn from(e: SourceError) -> Self {
        Error::Source(e)
    }
}

impl From<tscx_history::Error> for Error {
    fn from(e: tscx_history::Error) -> Self {
        Error::History(e)
    }
}

impl From<std::io::Error> for Error {
    fn from(e: std::io::Error) -> Self {
        Error::Output(e)
    }
}

/// What one [`Pipeline::step`] did.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Flow {
    /// A frame was evaluated.
    Frame,
    /// A line or message was no frame (a `bad_frame` event), or a warning.
    Skipped,
    /// The input has ended; [`Pipeline::finish`] ends the drive.
    End,
}

/// A drive's stages: the monitor, its look-ahead and history, and the sinks.
pub struct Pipeline<'h> {
    monitor: Box<dyn Monitoring>,
    predictor: Option<Predictor>,
    history: Option<Recorder<'h>>,
    sinks: Vec<Box<dyn Sink + 'h>>,
    layout: Layout,
    frame: SlotFrame,
    events: Vec<Event>,
    finished: bool,
}

impl<'h> Pipeline<'h> {
    /// A drive through `monitor`, with no other stage yet.
    pub fn new(monitor: Box<dyn Monitoring>) -> Pipeline<'h> {
        let layout = monitor.layout().clone();
        Pipeline {
            monitor,
            predictor: None,
            history: None,
            sinks: Vec::new(),
            layout,
            frame: SlotFrame::default(),
            events: Vec::new(),
            finished: false,
        }
    }

    /// With a look-ahead, whose `predict` and `withdraw` events follow the monitor's.
    pub fn predictor(mut self, p: Option<Predictor>) -> Self {
        self.predictor = p;
        self
    }

    /// Recording into an explanation history, which annotates `enter` events.
    pub fn history(mut self, r: Option<Recorder<'h>>) -> Self {
        self.history = r;
        self
    }

    /// With one more sink; sinks see each step in the order they were added.
    pub fn sink(mut self, s: impl Sink + 'h) -> Self {
        self.sinks.push(Box::new(s));
        self
    }

    /// With one more sink, boxed already.
    pub fn boxed_sink(mut self, s: Box<dyn Sink + 'h>) -> Self {
        self.sinks.push(s);
        self
    }

    /// How frames are laid out for this drive's monitor.
    pub fn layout(&self) -> &Layout {
        &self.layout
    }

    /// The monitor.
    pub fn monitor(&self) -> &dyn Monitoring {
        &*self.monitor
    }

    /// The look-ahead, if any.
    pub fn look_ahead(&self) -> Option<&Predictor> {
        self.predictor.as_ref()
    }

    /// The last frame read.
    pub fn frame(&self) -> &SlotFrame {
        &self.frame
    }

    /// Read one frame (or what is no frame) from `input` and run it through every stage.
    pub fn step(&mut self, input: &mut dyn Input) -> Result<Flow, Error> {
        self.events.clear();
        let flow = match input.next(&self.layout, &mut self.frame)? {
            Read::End => return Ok(Flow::End),
            Read::Warning(w) => {
                for s in &mut self.sinks {
                    s.warning(&w)?;
                }
                return Ok(Flow::Skipped);
            }
            Read::Frame { line } => {
                self.monitor.step_frame(&mut self.frame, &mut self.events);
                // A frame the monitor refuses (time going backwards) is named by its line.
                match (self.events.first_mut()).filter(|e| e.kind == Kind::BadFrame) {
                    Some(e) => {
                        if let Some(line) = line {
                            e.frame = line;
                        }
                        Flow::Skipped
                    }
                    None => Flow::Frame,
                }
            }
            Read::Bad {
                number,
                t,
                field,
                message,
            } => {
                (self.monitor).bad_frame_at(t, &field, &message, &mut self.events);
                if let (Some(e), Some(n)) = (self.events.last_mut(), number) {
                    e.frame = n;
                }
                Flow::Skipped
            }
        };
        let stepped = flow == Flow::Frame;
        if let (true, Some(p)) = (stepped, self.predictor.as_mut()) {
            p.step(self.monitor.reporting(), &self.frame, &mut self.events);
        }
        if let Some(r) = self.history.as_mut() {
            r.step(stepped.then_some(&self.frame), &mut self.events)?;
        }
        let step = Step {
            frame: stepped.then_some(&self.frame),
            events: &self.events,
            monitor: &*self.monitor,
            predictor: self.predictor.as_ref(),
            road: input.road(),
            raw: input.last_frame(),
            end: false,
        };
        for s in &mut self.sinks {
            s.step(&step)?;
        }
        input.events(&self.events)?;
        Ok(flow)
    }

    /// Run `input` to its end. On an error the drive stops where it was; what the sinks
    /// were given stays theirs, and [`Pipeline::finish`] may still end the stream.
    pub fn run(&mut self, input: &mut dyn Input) -> Result<(), Error> {
        while self.step(input)? != Flow::End {}
        Ok(())
    }

    /// End the stream: the monitor's last events (outcomes the horizon decides), the
    /// history's drive recorded as finished, every sink's last step and `finish`.
    /// Ending twice does nothing the second time.
    pub fn finish(&mut self, input: &mut dyn Input) -> Result<(), Error> {
        if self.finished {
            return Ok(());
        }
        self.finished = true;
        self.events.clear();
        self.monitor.finish_stream(&mut self.events);
        if let Some(r) = self.history.as_mut() {
            r.step(None, &mut self.events)?;
        }
        let step = Step {
            frame: None,
            events: &self.events,
            monitor: &*self.monitor,
            predictor: self.predictor.as_ref(),
            road: input.road(),
            raw: None,
            end: true,
        };
        for s in &mut self.sinks {
            s.step(&step)?;
        }
        let step = Step {
            events: &[],
            ..step
        };
        for s in &mut self.sinks {
            s.finish(&step)?;
        }
        input.events(&self.events)?;
        if let Some(r) = self.history.take() {
            r.finish()?;
        }
        Ok(())
    }

    /// The monitor, handed back once the drive is over (its statistics).
    pub fn into_monitor(self) -> Box<dyn Monitoring> {
        self.monitor
    }
}

/// A sink that keeps every event, and with `frames`, the frame of each step that had
/// events (an explanation history recorded later needs the frame at each entry). With
/// `bad_frames`, it keeps at most that many `bad_frame` events and counts the rest in
/// `dropped`, so that a file of garbage lines costs no memory per line.
#[derive(Debug, Default)]
pub struct Collect {
    /// Every event, in order (bad frames up to `bad_frames`).
    pub events: Vec<Event>,
    /// The most `bad_frame` events kept; `None` keeps every one.
    pub bad_frames: Option<usize>,
    /// `bad_frame` events not kept.
    pub dropped: u64,
    /// `bad_frame` events kept so far.
    pub kept_bad: usize,
    /// Keep the frames of steps with events.
    pub frames: bool,
    /// For each step that had events: its frame (`None` for a line that was no frame
    /// and for the end) and how many events it had.
    pub steps: Vec<(Option<SlotFrame>, usize)>,
    /// The input's warnings.
    pub warnings: Vec<String>,
}

impl Sink for Collect {
    fn step(&mut self, step: &Step<'_>) -> std::io::Result<()> {
        let mut events = step.events;
        // A step that is a bad frame has that one event; past the cap it is counted.
        if let ([e], Some(most)) = (events, self.bad_frames) {
            if e.kind == Kind::BadFrame {
                if self.kept_bad >= most {
                    self.dropped += 1;
                    events = &[];
                } else {
                    self.kept_bad += 1;
                }
            }
        }
        if events.is_empty() {
            return Ok(());
        }
        if self.frames {
            self.steps.push((step.frame.cloned(), events.len()));
        }
        self.events.extend_from_slice(events);
        Ok(())
    }

    fn warning(&mut self, message: &str) -> std::io::Result<()> {
        self.warnings.push(message.to_string());
        Ok(())
    }
}

/// A sink by reference: the command keeps it and reads it after the drive.
impl<S: Sink + ?Sized> Sink for &mut S {
    fn step(&mut self, step: &Step<'_>) -> std::io::Result<()> {
        (**self).step(step)
    }

    fn warning(&mut self, message: &str) -> std::io::Result<()> {
        (**self).warning(message)
    }

    fn finish(&mut self, end: &Step<'_>) -> std::io::Result<()> {
        (**self).finish(end)
    }
}

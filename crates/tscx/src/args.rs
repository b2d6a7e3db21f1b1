//! What every command shares: the parsed options, the error a command ends with, and the
//! exit codes. The commands depend on this module, and the parser (`cli`) fills it in;
//! neither depends on the other.

pub const EXIT_OK: u8 = 0;
pub const EXIT_SPEC: u8 = 1;
pub const EXIT_USAGE: u8 = 2;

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

impl From<tscx_pipeline::Error> for Error {
    fn from(e: tscx_pipeline::Error) -> Error {
        match e {
            tscx_pipeline::Error::Output(e) => Error::Io(e),
            tscx_pipeline::Error::Source(e) => e.into(),
            tscx_pipeline::Error::History(e) => e.into(),
        }
    }
}

impl From<lexopt::Error> for Error {
    fn from(e: lexopt::Error) -> Error {
        Error::Usage(e.to_string())
    }
}

impl From<tscx_source::SourceError> for Error {
    fn from(e: tscx_source::SourceError) -> Error {
        match e {
            tscx_source::SourceError::Io(e) => Error::Io(e),
            other => Error::Usage(other.to_string()),
        }
    }
}

#[derive(Clone, Copy, PartialEq, Debug, Default)]
pub enum Format {
    #[default]
    Text,
    Json,
    /// `tscx history` only.
    Csv,
}

/// Every option of every command, as given; each command reads the ones it uses (the
/// parser refuses the others).
#[derive(Debug, Default)]
pub struct Common {
    /// The command's name, for messages.
    pub command: String,
    pub spec: Option<String>,
    pub params: Vec<(String, String)>,
    pub format: Format,
    pub format_given: bool,
    pub input: Option<String>,
    pub map: Option<String>,
    pub input_format: Option<String>,
    pub events: Option<String>,
    pub every_frame: bool,
    pub horizon: Option<f64>,
    pub debounce: Option<f64>,
    pub hysteresis: Option<f64>,
    /// `--max-gap`: seconds; infinite for `none`.
    pub max_gap: Option<f64>,
    /// `--error` entries, as written.
    pub errors: Vec<String>,
    pub enter_on: Option<tscx_monitor::uncertain::EnterOn>,
    pub look_ahead: Option<f64>,
    pub motion: Option<tscx_monitor::predict::Motion>,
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
    pub margins: bool,
    pub plot: Option<String>,
    pub emit: Option<String>,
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
    /// `--jobs`: threads of `tscx batch`.
    pub jobs: Option<usize>,
    /// `--map` given again (`tscx batch`: one for CSV files, one for bags).
    pub more_maps: Vec<String>,
    /// `--history`: the explanation history to record into.
    pub history: Option<String>,
    /// `--band` entries, as written.
    pub bands: Vec<String>,
    pub full_first: Option<u64>,
    pub suppress_within: Option<f64>,
    pub explanation: Option<String>,
    pub kind: Option<String>,
    /// Further positional arguments after SPEC (e.g. the name for `explain`).
    pub rest: Vec<String>,
    /// `--for`: whose words.
    pub audience: Option<tscx_words::Audience>,
    /// `--lang`: their language.
    pub lang: Option<tscx_words::Lang>,
    /// `demo --speak`: speak each explanation shown.
    pub speak: bool,
    /// `explain --speak FILE.wav`: where to write the utterance.
    pub speak_to: Option<String>,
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

    /// `--format json` for reports and formulas.
    pub fn json(&self) -> bool {
        self.format == Format::Json
    }
}

/// The spec a command was given.
pub fn spec_path(c: &Common) -> Result<&str, Error> {
    c.spec.as_deref().ok_or_else(|| {
        format!(
            "missing SPEC, the .tsc file (`tscx help {}` shows the usage)",
            c.command
        )
        .into()
    })
}

#[cfg(feature = "ros2")]
impl From<tscx_ros2::live::LiveError> for Error {
    fn from(e: tscx_ros2::live::LiveError) -> Error {
        Error::Usage(e.to_string())
    }
}

//! The batch's output as Parquet, through the Arrow crates: the events table (a row per
//! event) and the drives table (a row per drive). `docs/fleet.md` documents the columns.

use std::fs::File;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU32, Ordering};
use std::sync::Arc;

use arrow_array::builder::{
    BooleanBuilder, Float64Builder, Int32Builder, Int64Builder, MapBuilder, StringBuilder,
};
use arrow_array::{ArrayRef, RecordBatch};
use arrow_schema::{DataType, Field, Schema, SchemaRef};
use parquet::arrow::ArrowWriter;
use parquet::basic::{Compression, ZstdLevel};
use parquet::file::properties::WriterProperties;
use tscx_monitor::Event;

use crate::inputs::Input;
use crate::run::Drive;

/// Rows buffered before a record batch (and a row group) of events is written.
const BATCH_ROWS: usize = 65_536;
/// The same for drives.
const DRIVE_ROWS: usize = 8_192;

/// Why a table cannot be written.
#[derive(Debug)]
pub struct TableError {
    /// The file.
    pub path: String,
    /// Why.
    pub message: String,
}

impl std::fmt::Display for TableError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}: {}", self.path, self.message)
    }
}

impl std::error::Error for TableError {}

fn map_field() -> DataType {
    // As arrow's MapBuilder writes it: entries of non-null keys and nullable values.
    DataType::Map(
        Arc::new(Field::new(
            "entries",
            DataType::Struct(
                vec![
                    Field::new("keys", DataType::Utf8, false),
                    Field::new("values", DataType::Utf8, true),
                ]
                .into(),
            ),
            false,
        )),
        false,
    )
}

/// The events table's schema.
pub fn event_schema() -> SchemaRef {
    let s = |n: &str| Field::new(n, DataType::Utf8, true);
    let f = |n: &str| Field::new(n, DataType::Float64, true);
    Arc::new(Schema::new(vec![
        Field::new("drive", DataType::Int32, false),
        Field::new("path", DataType::Utf8, false),
        Field::new("frame", DataType::Int64, false),
        f("t"),
        Field::new("event", DataType::Utf8, false),
        s("explanation"),
        s("context"),
        Field::new("binding", map_field(), false),
        Field::new("others", DataType::Int32, false),
        s("manoeuvre"),
        s("kind"),
        f("lead_time"),
        f("onset"),
        f("match_start"),
        Field::new("certain", DataType::Boolean, true),
        f("predicted_in"),
        s("presentation"),
        Field::new("recurrence_before", DataType::Int64, true),
        Field::new("recurrence_last_drive", DataType::Int64, true),
        f("recurrence_ago"),
        s("field"),
        s("message"),
    ]))
}

/// The drives table's schema.
pub fn drive_schema() -> SchemaRef {
    Arc::new(Schema::new(vec![
        Field::new("drive", DataType::Int32, false),
        Field::new("path", DataType::Utf8, false),
        Field::new("format", DataType::Utf8, false),
        Field::new("frames", DataType::Int64, false),
        Field::new("duration", DataType::Float64, true),
        Field::new("bad_frames", DataType::Int64, false),
        Field::new("uncovered_share", DataType::Float64, false),
        Field::new("events", DataType::Int64, false),
        Field::new("failed", DataType::Boolean, false),
        Field::new("error", DataType::Utf8, true),
    ]))
}

/// Counts as Parquet's signed 64-bit integers (Spark reads unsigned ones as decimals).
fn clamp(n: u64) -> i64 {
    i64::try_from(n).unwrap_or(i64::MAX)
}

struct EventColumns {
    drive: Int32Builder,
    path: StringBuilder,
    frame: Int64Builder,
    t: Float64Builder,
    event: StringBuilder,
    explanation: StringBuilder,
    context: StringBuilder,
    binding: MapBuilder<StringBuilder, StringBuilder>,
    others: Int32Builder,
    manoeuvre: StringBuilder,
    kind: StringBuilder,
    lead_time: Float64Builder,
    onset: Float64Builder,
    match_start: Float64Builder,
    certain: BooleanBuilder,
    predicted_in: Float64Builder,
    presentation: StringBuilder,
    before: Int64Builder,
    last_drive: Int64Builder,
    ago: Float64Builder,
    field: StringBuilder,
    message: StringBuilder,
    rows: usize,
}

impl EventColumns {
    fn new() -> EventColumns {
        EventColumns {
            drive: Int32Builder::new(),
            path: StringBuilder::new(),
            frame: Int64Builder::new(),
            t: Float64Builder::new(),
            event: StringBuilder::new(),
            explanation: StringBuilder::new(),
            context: StringBuilder::new(),
            binding: MapBuilder::new(None, StringBuilder::new(), StringBuilder::new()),
            others: Int32Builder::new(),
            manoeuvre: StringBuilder::new(),
            kind: StringBuilder::new(),
            lead_time: Float64Builder::new(),
            onset: Float64Builder::new(),
            match_start: Float64Builder::new(),
            certain: BooleanBuilder::new(),
            predicted_in: Float64Builder::new(),
            presentation: StringBuilder::new(),
            before: Int64Builder::new(),
            last_drive: Int64Builder::new(),
            ago: Float64Builder::new(),
            field: StringBuilder::new(),
            message: StringBuilder::new(),
            rows: 0,
        }
    }

    fn push(&mut self, drive: i32, path: &str, e: &Event) -> Result<(), String> {
        let r = |x: Option<f64>| x.map(tscx_monitor::event::round);
        self.drive.append_value(drive);
        self.path.append_value(path);
        self.frame.append_value(clamp(e.frame));
        self.t.append_option(r(e.t));
        self.event.append_value(e.kind.name());
        self.explanation.append_option(e.explanation.as_deref());
        self.context.append_option(e.context.as_deref());
        for (role, object) in &e.binding {
            self.binding.keys().append_value(role);
            self.binding.values().append_value(object);
        }
        self.binding.append(true).map_err(|e| e.to_string())?;
        self.others
            .append_value(i32::try_from(e.others).unwrap_or(i32::MAX));
        self.manoeuvre.append_option(e.manoeuvre.as_deref());
        self.kind.append_option(match e.kind {
            tscx_monitor::Kind::Outcome => e.outcome.map(|k| k.name()),
            tscx_monitor::Kind::Predict | tscx_monitor::Kind::Withdraw => e.predicted_by,
            _ => None,
        });
        self.lead_time.append_option(r(e.lead_time));
        self.onset.append_option(r(e.onset));
        self.match_start.append_option(r(e.match_start));
        self.certain.append_option(e.certain);
        self.predicted_in.append_option(r(e.predicted_in));
        self.presentation
            .append_option(e.presentation.map(|p| p.name()));
        let rec = e.recurrence.as_deref();
        self.before.append_option(rec.map(|x| clamp(x.before)));
        self.last_drive.append_option(rec.map(|x| x.last_drive));
        self.ago
            .append_option(rec.map(|x| tscx_monitor::event::round(x.ago)));
        self.field
            .append_option(e.field.as_deref().filter(|f| !f.is_empty()));
        self.message.append_option(e.message.as_deref());
        self.rows += 1;
        Ok(())
    }

    fn finish(&mut self, schema: &SchemaRef) -> Result<RecordBatch, String> {
        self.rows = 0;
        let columns: Vec<ArrayRef> = vec![
            Arc::new(self.drive.finish()),
            Arc::new(self.path.finish()),
            Arc::new(self.frame.finish()),
            Arc::new(self.t.finish()),
            Arc::new(self.event.finish()),
            Arc::new(self.explanation.finish()),
            Arc::new(self.context.finish()),
            Arc::new(self.binding.finish()),
            Arc::new(self.others.finish()),
            Arc::new(self.manoeuvre.finish()),
            Arc::new(self.kind.finish()),
            Arc::new(self.lead_time.finish()),
            Arc::new(self.onset.finish()),
            Arc::new(self.match_start.finish()),
            Arc::new(self.certain.finish()),
            Arc::new(self.predicted_in.finish()),
            Arc::new(self.presentation.finish()),
            Arc::new(self.before.finish()),
            Arc::new(self.last_drive.finish()),
            Arc::new(self.ago.finish()),
            Arc::new(self.field.finish()),
            Arc::new(self.message.finish()),
        ];
        RecordBatch::try_new(schema.clone(), columns).map_err(|e| e.to_string())
    }
}

/// One row of the drives table.
struct DriveRow {
    drive: i32,
    path: String,
    format: &'static str,
    frames: u64,
    duration: Option<f64>,
    bad_frames: u64,
    uncovered_share: f64,
    events: u64,
    error: Option<String>,
}

/// A table file being written: a temporary file in its destination's directory, renamed
/// onto the destination once complete, and removed if it never is (an error, a panic).
struct Staged {
    /// Where it goes, for messages, as named.
    path: String,
    /// Where it goes, links resolved: the file the rename replaces.
    dest: PathBuf,
    temp: PathBuf,
    renamed: bool,
}

impl Drop for Staged {
    fn drop(&mut self) {
        if !self.renamed {
            let _ = std::fs::remove_file(&self.temp);
        }
    }
}

/// The two tables being written. Until [`Tables::close`] they are temporary files
/// beside their destinations (`.NAME.PID.N.tmp`), which keep what they held: a batch
/// killed or failing (a full disk) leaves the previous tables whole.
pub struct Tables {
    events_path: String,
    drives_path: String,
    events: ArrowWriter<File>,
    drives: ArrowWriter<File>,
    // After the writers, so that a file is closed before its temporary path is removed.
    staged: [Staged; 2],
    event_schema: SchemaRef,
    drive_schema: SchemaRef,
    columns: EventColumns,
    drive_rows: Vec<DriveRow>,
}

/// Where the drives table of an events table goes: `events.parquet` → `events.drives.parquet`.
pub fn drives_path(events: &str) -> String {
    match events.strip_suffix(".parquet") {
        Some(stem) => format!("{stem}.drives.parquet"),
        None => format!("{events}.drives.parquet"),
    }
}

/// What a file that is not a regular file is, in words.
fn what(t: std::fs::FileType) -> &'static str {
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        if t.is_char_device() || t.is_block_device() {
            return "a device";
        } else if t.is_fifo() {
            return "a FIFO";
        } else if t.is_socket() {
            return "a socket";
        }
    }
    if t.is_dir() {
        "a directory"
    } else {
        "not a regular file"
    }
}

/// Whether two files' metadata are of one file (the same inode, whatever the paths).
fn same_file(a: &std::fs::Metadata, b: &std::fs::Metadata) -> bool {
    #[cfg(unix)]
    {
        use std::os::unix::fs::MetadataExt;
        a.dev() == b.dev() && a.ino() == b.ino()
    }
    #[cfg(not(unix))]
    {
        let _ = (a, b);
        false
    }
}

/// A temporary file for the table at `path`, beside where it goes. An existing
/// destination must be a regular file that is none of `inputs`.
fn stage(path: &str, inputs: &[Input]) -> Result<(Staged, File), TableError> {
    let err = |m: String| TableError {
        path: path.to_string(),
        message: m,
    };
    let named = Path::new(path);
    let mut dest = named.to_path_buf();
    let mut mode = None;
    if let Ok(meta) = std::fs::metadata(named) {
        if !meta.is_file() {
            return Err(err(format!(
                "is {}, not a file tscx batch may write a table to",
                what(meta.file_type())
            )));
        }
        if let Some(i) = inputs
            .iter()
            .find(|i| std::fs::metadata(&i.path).is_ok_and(|m| same_file(&m, &meta)))
        {
            return Err(err(format!(
                "is the input {}: tscx batch does not write its tables over a recording",
                i.path.display()
            )));
        }
        // Through a link, the file it names is replaced, not the link.
        if named.is_symlink() {
            dest = std::fs::canonicalize(named).map_err(|e| err(format!("cannot resolve: {e}")))?;
        }
        mode = Some(meta.permissions());
    }
    let dir = match dest.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let name = dest
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .ok_or_else(|| err("names no file".into()))?;
    static NEXT: AtomicU32 = AtomicU32::new(0);
    loop {
        let n = NEXT.fetch_add(1, Ordering::Relaxed);
        let temp = dir.join(format!(".{name}.{}.{n}.tmp", std::process::id()));
        match std::fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&temp)
        {
            Ok(file) => {
                let staged = Staged {
                    path: path.to_string(),
                    dest,
                    temp,
                    renamed: false,
                };
                if let Some(m) = mode {
                    let _ = file.set_permissions(m);
                }
                return Ok((staged, file));
            }
            Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists && n < 1_000_000 => {}
            Err(e) => return Err(err(format!("cannot write in {}: {e}", dir.display()))),
        }
    }
}

fn writer(path: &str, file: File, schema: &SchemaRef) -> Result<ArrowWriter<File>, TableError> {
    let err = |m: String| TableError {
        path: path.to_string(),
        message: m,
    };
    let props = WriterProperties::builder()
        .set_compression(Compression::ZSTD(ZstdLevel::default()))
        // Row groups of a batch each, so that memory does not grow with the drives.
        .set_max_row_group_size(BATCH_ROWS)
        .set_created_by(format!("tscx {}", env!("CARGO_PKG_VERSION")))
        .build();
    ArrowWriter::try_new(file, schema.clone(), Some(props)).map_err(|e| err(e.to_string()))
}

impl Tables {
    /// Start the events table for `path` and the drives table beside it, as temporary
    /// files that [`Tables::close`] renames onto them. Refused, before anything is
    /// written, when either path is something other than a regular file (a directory,
    /// `/dev/full`) or one of `inputs`, the batch's drives.
    pub fn create(path: &str, inputs: &[Input]) -> Result<Tables, TableError> {
        let event_schema = event_schema();
        let drive_schema = drive_schema();
        let drives_path = drives_path(path);
        let (events_staged, events_file) = stage(path, inputs)?;
        let (drives_staged, drives_file) = stage(&drives_path, inputs)?;
        Ok(Tables {
            events: writer(path, events_file, &event_schema)?,
            drives: writer(&drives_path, drives_file, &drive_schema)?,
            staged: [events_staged, drives_staged],
            events_path: path.to_string(),
            drives_path,
            event_schema,
            drive_schema,
            columns: EventColumns::new(),
            drive_rows: Vec::new(),
        })
    }

    /// The drives table's path.
    pub fn drives_path(&self) -> &str {
        &self.drives_path
    }

    fn err(&self, path: &str, m: impl std::fmt::Display) -> TableError {
        TableError {
            path: path.to_string(),
            message: m.to_string(),
        }
    }

    /// Add a drive: its events and its row.
    pub fn push(&mut self, d: &Drive) -> Result<(), TableError> {
        let path = d.input.path.to_string_lossy();
        let index = i32::try_from(d.index).unwrap_or(i32::MAX);
        for e in &d.events {
            self.columns
                .push(index, &path, e)
                .map_err(|m| self.err(&self.events_path, m))?;
            if self.columns.rows >= BATCH_ROWS {
                self.write_events()?;
            }
        }
        self.drive_rows.push(DriveRow {
            drive: index,
            path: path.into_owned(),
            format: d.input.kind.name(),
            frames: d.frames,
            duration: match (d.t_first, d.t_last) {
                (Some(a), Some(b)) => Some(tscx_monitor::event::round(b - a)),
                _ => None,
            },
            bad_frames: d.bad_frames,
            uncovered_share: d.uncovered_share,
            events: d.events.len() as u64,
            error: d.error.clone(),
        });
        if self.drive_rows.len() >= DRIVE_ROWS {
            self.write_drives()?;
        }
        Ok(())
    }

    fn write_events(&mut self) -> Result<(), TableError> {
        let batch = self
            .columns
            .finish(&self.event_schema)
            .map_err(|m| self.err(&self.events_path, m))?;
        self.events
            .write(&batch)
            .map_err(|e| self.err(&self.events_path, e))
    }

    fn write_drives(&mut self) -> Result<(), TableError> {
        let rows = std::mem::take(&mut self.drive_rows);
        let mut drive = Int32Builder::new();
        let mut path = StringBuilder::new();
        let mut format = StringBuilder::new();
        let mut frames = Int64Builder::new();
        let mut duration = Float64Builder::new();
        let mut bad = Int64Builder::new();
        let mut uncovered = Float64Builder::new();
        let mut events = Int64Builder::new();
        let mut failed = BooleanBuilder::new();
        let mut error = StringBuilder::new();
        for r in &rows {
            drive.append_value(r.drive);
            path.append_value(&r.path);
            format.append_value(r.format);
            frames.append_value(clamp(r.frames));
            duration.append_option(r.duration);
            bad.append_value(clamp(r.bad_frames));
            uncovered.append_value(r.uncovered_share);
            events.append_value(clamp(r.events));
            failed.append_value(r.error.is_some());
            error.append_option(r.error.as_deref());
        }
        let columns: Vec<ArrayRef> = vec![
            Arc::new(drive.finish()),
            Arc::new(path.finish()),
            Arc::new(format.finish()),
            Arc::new(frames.finish()),
            Arc::new(duration.finish()),
            Arc::new(bad.finish()),
            Arc::new(uncovered.finish()),
            Arc::new(events.finish()),
            Arc::new(failed.finish()),
            Arc::new(error.finish()),
        ];
        let batch = RecordBatch::try_new(self.drive_schema.clone(), columns)
            .map_err(|e| self.err(&self.drives_path, e))?;
        self.drives
            .write(&batch)
            .and_then(|()| self.drives.flush())
            .map_err(|e| self.err(&self.drives_path, e))
    }

    /// Write what is buffered, complete both files on disk, and rename them onto their
    /// destinations: the drives table first, then the events table. On an error
    /// neither destination has changed, unless the error is the events table's rename.
    pub fn close(mut self) -> Result<(), TableError> {
        if self.columns.rows > 0 {
            self.write_events()?;
        }
        if !self.drive_rows.is_empty() {
            self.write_drives()?;
        }
        for (w, path) in [
            (&mut self.events, &self.events_path),
            (&mut self.drives, &self.drives_path),
        ] {
            let err = |m: String| TableError {
                path: path.clone(),
                message: m,
            };
            w.finish().map_err(|e| err(e.to_string()))?;
            w.inner_mut()
                .sync_all()
                .map_err(|e| err(format!("cannot write: {e}")))?;
        }
        for s in self.staged.iter_mut().rev() {
            std::fs::rename(&s.temp, &s.dest).map_err(|e| TableError {
                path: s.path.clone(),
                message: format!("cannot put the table in place: {e}"),
            })?;
            s.renamed = true;
            // The rename itself on disk; a file system that cannot sync a directory
            // still has the table.
            if let Some(dir) = s.dest.parent().filter(|d| !d.as_os_str().is_empty()) {
                let _ = File::open(dir).and_then(|d| d.sync_all());
            }
        }
        Ok(())
    }
}

/// One drive's events as a Parquet file in memory, in the events table's schema: what
/// the Python package hands pyarrow.
pub fn event_parquet(d: &Drive) -> Result<Vec<u8>, TableError> {
    let err = |m: String| TableError {
        path: d.input.path.display().to_string(),
        message: m,
    };
    let schema = event_schema();
    let props = WriterProperties::builder()
        .set_created_by(format!("tscx {}", env!("CARGO_PKG_VERSION")))
        .build();
    let mut w = ArrowWriter::try_new(Vec::new(), schema.clone(), Some(props))
        .map_err(|e| err(e.to_string()))?;
    let mut columns = EventColumns::new();
    let path = d.input.path.to_string_lossy();
    for e in &d.events {
        columns
            .push(i32::try_from(d.index).unwrap_or(i32::MAX), &path, e)
            .map_err(err)?;
    }
    let batch = columns.finish(&schema).map_err(err)?;
    w.write(&batch).map_err(|e| err(e.to_string()))?;
    w.into_inner().map_err(|e| err(e.to_string()))
}

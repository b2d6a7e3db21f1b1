//! Data sources for the monitor: the native JSON Lines frames and wide CSV files read
//! through a mapping file (the paper's semantic interface). Both fill a reusable
//! [`SlotFrame`]; a line that cannot be read is reported with its number, field and
//! reason, and reading goes on with the next.

pub mod jsonl;
pub mod mapping;
pub mod road;
pub mod scan;
pub mod shape;
pub mod ship;
pub mod write;

use std::io::BufRead;

use tscx_model::layout::{Layout, SlotFrame};

pub use jsonl::{DecodeError, Decoder, Line, LineReader, MAX_LINE};
pub use mapping::{CsvSource, Mapping, MappingError};

/// A line-based input format.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Format {
    /// JSON Lines in the frame contract.
    Jsonl,
    /// Wide CSV through a mapping file.
    Csv,
}

/// What the next line of input held.
#[derive(Debug, PartialEq)]
pub enum Next {
    /// A frame was read into the output buffer.
    Frame,
    /// A line that is not a frame; monitoring goes on.
    Bad {
        /// The line's number, from 1.
        line: u64,
        /// The line's time stamp, when it was read before the error.
        t: Option<f64>,
        /// The field at fault; empty for the whole line.
        field: String,
        /// Why the line is not a frame.
        message: String,
    },
    /// The input has ended.
    End,
}

enum Kind {
    Jsonl(Box<Decoder>),
    Csv(Box<CsvSource>),
}

/// A stream of frames from a reader.
pub struct Input<R> {
    lines: LineReader<R>,
    kind: Kind,
}

/// Why an input cannot be opened.
#[derive(Debug)]
pub enum OpenError {
    /// The input cannot be read.
    Io(std::io::Error),
    /// The mapping does not fit the spec or the data.
    Mapping(MappingError),
    /// CSV without a mapping, or a mapping that says nothing.
    Usage(String),
}

impl std::fmt::Display for OpenError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            OpenError::Io(e) => write!(f, "{e}"),
            OpenError::Mapping(e) => write!(f, "{e}"),
            OpenError::Usage(s) => f.write_str(s),
        }
    }
}

impl std::error::Error for OpenError {}

impl<R: BufRead> Input<R> {
    /// JSON Lines frames from `reader`.
    pub fn jsonl(reader: R) -> Input<R> {
        Input {
            lines: LineReader::new(reader),
            kind: Kind::Jsonl(Box::default()),
        }
    }

    /// A CSV stream: its first line is the header, resolved against the mapping.
    pub fn csv(reader: R, mapping: Mapping, layout: &Layout) -> Result<Input<R>, OpenError> {
        if mapping.objects().next().is_none() {
            return Err(OpenError::Mapping(MappingError {
                file: mapping.file().to_string(),
                at: None,
                message: "the mapping maps no object: a CSV needs an [objects.ID] table for each object its columns feed (docs/mapping.md)".into(),
            }));
        }
        let mut lines = LineReader::new(reader);
        let header = match lines.next_line().map_err(OpenError::Io)? {
            Some(Line::Text(h)) => h.to_string(),
            Some(_) => {
                return Err(OpenError::Usage(
                    "the CSV header is not readable text".into(),
                ))
            }
            None => {
                return Err(OpenError::Usage(
                    "the CSV file is empty: it has no header".into(),
                ))
            }
        };
        let src = CsvSource::new(mapping, &header, layout).map_err(OpenError::Mapping)?;
        Ok(Input {
            lines,
            kind: Kind::Csv(Box::new(src)),
        })
    }

    /// Read the next frame into `out`.
    pub fn next(&mut self, layout: &Layout, out: &mut SlotFrame) -> std::io::Result<Next> {
        loop {
            let line_no = self.lines.line_no + 1;
            let line = match self.lines.next_line()? {
                None => return Ok(Next::End),
                Some(l) => l,
            };
            let bad = |field: &str, message: String, t: Option<f64>| Next::Bad {
                line: line_no,
                t,
                field: field.to_string(),
                message,
            };
            let text = match line {
                Line::TooLong(n) => {
                    return Ok(bad(
                        "",
                        format!("line of {n} bytes is longer than the limit of {MAX_LINE} bytes"),
                        None,
                    ))
                }
                Line::NotUtf8 => return Ok(bad("", "line is not UTF-8 text".into(), None)),
                Line::Text(t) => t,
            };
            if text.trim().is_empty() {
                continue;
            }
            let r = match &mut self.kind {
                Kind::Jsonl(d) => d.decode(layout, text, out),
                Kind::Csv(c) => c.row(layout, text, out),
            };
            return Ok(match r {
                Ok(()) => Next::Frame,
                Err(e) => {
                    let mut message = e.message;
                    if self.lines.unterminated {
                        message.push_str(" (the last line is incomplete)");
                    }
                    bad(&e.field, message, e.t)
                }
            });
        }
    }

    /// The number of the line last read.
    pub fn line(&self) -> u64 {
        self.lines.line_no
    }
}

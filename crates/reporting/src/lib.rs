//! Diagnostics of tscx.
//!
//! Every stage that reads user input (the spec parser, the checker, the analysis) reports
//! problems as [`Diagnostic`]s over a [`SourceFile`]. This crate owns spans, the mapping
//! from byte offsets to line and column, and the rendering: `file:line:col`, the source
//! line with a caret under the offending span, and a help line saying what would fix it.

use std::fmt;

/// A half-open byte range `[start, end)` into one source file.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Span {
    /// First byte.
    pub start: u32,
    /// One past the last byte.
    pub end: u32,
}

impl Span {
    /// The bytes `start..end`.
    pub fn new(start: usize, end: usize) -> Span {
        Span {
            start: start as u32,
            end: end.max(start) as u32,
        }
    }

    /// The smallest span covering both.
    pub fn to(self, other: Span) -> Span {
        Span {
            start: self.start.min(other.start),
            end: self.end.max(other.end),
        }
    }

    /// The span as a byte range.
    pub fn range(self) -> std::ops::Range<usize> {
        self.start as usize..self.end as usize
    }
}

/// A spec file held in memory, with its line index.
#[derive(Clone, Debug)]
pub struct SourceFile {
    name: String,
    text: String,
    line_starts: Vec<usize>,
}

/// A 1-based line and column (column counted in characters).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct LineCol {
    /// From 1.
    pub line: usize,
    /// From 1, in characters.
    pub col: usize,
}

impl SourceFile {
    /// A file of text, named for messages.
    pub fn new(name: impl Into<String>, text: impl Into<String>) -> SourceFile {
        let text = text.into();
        let mut line_starts = vec![0];
        line_starts.extend(text.match_indices('\n').map(|(i, _)| i + 1));
        SourceFile {
            name: name.into(),
            text,
            line_starts,
        }
    }

    /// Decode a file's bytes; text that is not UTF-8 is refused with the position of the
    /// first bad byte.
    pub fn from_bytes(name: impl Into<String>, bytes: Vec<u8>) -> Result<SourceFile, NotUtf8> {
        let name = name.into();
        match String::from_utf8(bytes) {
            Ok(text) => Ok(SourceFile::new(name, text)),
            Err(e) => {
                let valid = e.utf8_error().valid_up_to();
                let bytes = e.into_bytes();
                let prefix = String::from_utf8_lossy(&bytes[..valid]).into_owned();
                let lc = SourceFile::new("", prefix).line_col(valid as u32);
                Err(NotUtf8 {
                    file: name,
                    line: lc.line,
                    col: lc.col,
                    byte: valid,
                })
            }
        }
    }

    /// The file's name, as given.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The file's text.
    pub fn text(&self) -> &str {
        &self.text
    }

    /// Line and column of a byte offset; offsets past the end map to the end.
    pub fn line_col(&self, offset: u32) -> LineCol {
        let offset = (offset as usize).min(self.text.len());
        let line = match self.line_starts.binary_search(&offset) {
            Ok(i) => i,
            Err(i) => i - 1,
        };
        let start = self.line_starts[line];
        let col = self
            .text
            .get(start..offset)
            .map_or(offset - start, |s| s.chars().count());
        LineCol {
            line: line + 1,
            col: col + 1,
        }
    }

    /// The text under a span (empty if the span is not on character boundaries).
    pub fn snippet(&self, span: Span) -> &str {
        self.text.get(span.range()).unwrap_or("")
    }
}

/// A spec file whose bytes are not UTF-8 text.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct NotUtf8 {
    /// The file.
    pub file: String,
    /// The line of the first byte that is not UTF-8.
    pub line: usize,
    /// Its column.
    pub col: usize,
    /// Its byte offset.
    pub byte: usize,
}

impl fmt::Display for NotUtf8 {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{}:{}:{}: error[not-utf8]: the file is not UTF-8 text (invalid byte at offset {}); save it as UTF-8",
            self.file, self.line, self.col, self.byte
        )
    }
}

impl std::error::Error for NotUtf8 {}

/// How bad a diagnostic is.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Severity {
    /// The spec can be used; something is likely wrong.
    Warning,
    /// The spec cannot be used.
    Error,
}

impl fmt::Display for Severity {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Severity::Warning => "warning",
            Severity::Error => "error",
        })
    }
}

/// A secondary place a diagnostic points to ("first defined here").
#[derive(Clone, Debug, PartialEq)]
pub struct Label {
    /// Where.
    pub span: Span,
    /// What the label says.
    pub message: String,
}

/// One problem found in a spec, at one place, with what would fix it.
#[derive(Clone, Debug, PartialEq)]
pub struct Diagnostic {
    /// Warning or error.
    pub severity: Severity,
    /// A stable identifier of the diagnostic class, e.g. `unknown-attribute`.
    pub code: &'static str,
    /// The headline.
    pub message: String,
    /// The main place.
    pub span: Span,
    /// What the caret under the span says; defaults to the message.
    pub label: Option<String>,
    /// Further places, each with its own label.
    pub secondary: Vec<Label>,
    /// What to do about it.
    pub help: Option<String>,
}

impl Diagnostic {
    /// An error with a stable code (`unknown-attribute`).
    pub fn error(code: &'static str, span: Span, message: impl Into<String>) -> Diagnostic {
        Diagnostic {
            severity: Severity::Error,
            code,
            message: message.into(),
            span,
            label: None,
            secondary: Vec::new(),
            help: None,
        }
    }

    /// A warning with a stable code.
    pub fn warning(code: &'static str, span: Span, message: impl Into<String>) -> Diagnostic {
        Diagnostic {
            severity: Severity::Warning,
            ..Diagnostic::error(code, span, message)
        }
    }

    /// Sets what the caret under the span says.
    pub fn with_label(mut self, label: impl Into<String>) -> Diagnostic {
        self.label = Some(label.into());
        self
    }

    /// Appends to the help, as when a suggestion needs a word on the syntax.
    pub fn with_help_suffix(mut self, suffix: impl AsRef<str>) -> Diagnostic {
        self.help = Some(format!(
            "{}{}",
            self.help.unwrap_or_default(),
            suffix.as_ref()
        ));
        self
    }

    /// Replaces the message, keeping code, span and help.
    pub fn with_message(mut self, message: impl Into<String>) -> Diagnostic {
        self.message = message.into();
        self
    }

    /// Sets the help.
    pub fn with_help(mut self, help: impl Into<String>) -> Diagnostic {
        self.help = Some(help.into());
        self
    }

    /// Adds a further place.
    pub fn with_secondary(mut self, span: Span, message: impl Into<String>) -> Diagnostic {
        self.secondary.push(Label {
            span,
            message: message.into(),
        });
        self
    }

    /// Whether it is an error.
    pub fn is_error(&self) -> bool {
        self.severity == Severity::Error
    }

    /// `file:line:col: error[code]: message`, the one-line form used in logs and tests.
    pub fn headline(&self, file: &SourceFile) -> String {
        let lc = file.line_col(self.span.start);
        format!(
            "{}:{}:{}: {}[{}]: {}",
            file.name(),
            lc.line,
            lc.col,
            self.severity,
            self.code,
            self.message
        )
    }

    /// The full report: headline, the source line with a caret, labels and help.
    pub fn render(&self, file: &SourceFile, color: bool) -> String {
        use ariadne::{Config, IndexType, Label as ALabel, Report, ReportKind, Source};
        let kind = match self.severity {
            Severity::Error => ReportKind::Error,
            Severity::Warning => ReportKind::Warning,
        };
        let name = file.name().to_string();
        let clamp = |s: Span| {
            let len = file.text().len();
            let a = (s.start as usize).min(len);
            let b = (s.end as usize).clamp(a, len);
            a..b
        };
        let lc = file.line_col(self.span.start);
        let mut report = Report::build(kind, (name.clone(), clamp(self.span)))
            .with_code(self.code)
            .with_message(format!(
                "{} ({}:{}:{})",
                printable(&self.message),
                printable(file.name()),
                lc.line,
                lc.col
            ))
            .with_config(
                Config::default()
                    .with_color(color)
                    .with_index_type(IndexType::Byte),
            )
            .with_label(
                ALabel::new((name.clone(), clamp(self.span)))
                    .with_message(printable(self.label.as_deref().unwrap_or(&self.message))),
            );
        for l in &self.secondary {
            report = report.with_label(
                ALabel::new((name.clone(), clamp(l.span))).with_message(printable(&l.message)),
            );
        }
        if let Some(help) = &self.help {
            report = report.with_help(printable(help));
        }
        let mut out = Vec::new();
        let written = report
            .finish()
            .write((name, Source::from(echoable(file.text()))), &mut out);
        match written {
            Ok(()) => String::from_utf8_lossy(&out).into_owned(),
            // Rendering into memory cannot fail on I/O; fall back to the headline anyway.
            Err(_) => self.headline(file),
        }
    }
}

/// Text from outside (a file's line, a column's name, a path, an id) made safe to
/// print: every control character but a newline and a tab is written as `\u{…}`, so
/// that it cannot recolour a terminal, move its cursor or forge another line.
pub fn printable(s: &str) -> std::borrow::Cow<'_, str> {
    if !s.chars().any(|c| c.is_control() && c != '\n' && c != '\t') {
        return std::borrow::Cow::Borrowed(s);
    }
    let mut out = String::with_capacity(s.len() + 8);
    for c in s.chars() {
        if c.is_control() && c != '\n' && c != '\t' {
            out.push_str(&format!("\\u{{{:x}}}", c as u32));
        } else {
            out.push(c);
        }
    }
    std::borrow::Cow::Owned(out)
}

/// A source's text with each control character (but newlines, tabs and carriage
/// returns) replaced by as many `?` as it has bytes: what a report may echo of it, at
/// the same byte offsets.
fn echoable(text: &str) -> std::borrow::Cow<'_, str> {
    let odd = |c: char| c.is_control() && !matches!(c, '\n' | '\t' | '\r');
    if !text.chars().any(odd) {
        return std::borrow::Cow::Borrowed(text);
    }
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        if odd(c) {
            out.extend(std::iter::repeat_n('?', c.len_utf8()));
        } else {
            out.push(c);
        }
    }
    std::borrow::Cow::Owned(out)
}

/// The closest candidate to `name` by edit distance, if it is close enough to be a typo.
pub fn did_you_mean<'a>(
    name: &str,
    candidates: impl IntoIterator<Item = &'a str>,
) -> Option<&'a str> {
    let limit = (name.chars().count() / 3).max(1) + 1;
    candidates
        .into_iter()
        .map(|c| (edit_distance(&name.to_lowercase(), &c.to_lowercase()), c))
        .filter(|(d, _)| *d <= limit)
        .min_by_key(|(d, _)| *d)
        .map(|(_, c)| c)
}

fn edit_distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut prev: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut cur = vec![i + 1; b.len() + 1];
        for (j, cb) in b.iter().enumerate() {
            let cost = usize::from(ca != *cb);
            cur[j + 1] = (prev[j] + cost).min(prev[j + 1] + 1).min(cur[j] + 1);
        }
        prev = cur;
    }
    prev[b.len()]
}

/// An "unknown X" error: the name not found, with the nearest known name or the list of
/// known ones as help. Every lookup of a user-written name reports through this, so that
/// all of them read alike.
pub fn unknown<'a>(
    code: &'static str,
    span: Span,
    what: &str,
    name: &str,
    known: impl IntoIterator<Item = &'a str> + Clone,
) -> Diagnostic {
    Diagnostic::error(code, span, format!("unknown {what} `{name}`"))
        .with_help(suggestion(what, name, known))
}

/// A help text suggesting the closest known name, or listing what is known.
pub fn suggestion<'a>(
    what: &str,
    name: &str,
    known: impl IntoIterator<Item = &'a str> + Clone,
) -> String {
    match did_you_mean(name, known.clone()) {
        Some(c) => format!("did you mean `{c}`?"),
        None => {
            let list: Vec<String> = known.into_iter().map(|k| format!("`{k}`")).collect();
            if list.is_empty() {
                format!("no {what} is declared; declare `{name}` first")
            } else {
                format!("known {what} names: {}", list.join(", "))
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn line_col_counts_characters_from_one() {
        let f = SourceFile::new("a.tsc", "ab\nc∧d\n");
        assert_eq!(f.line_col(0), LineCol { line: 1, col: 1 });
        assert_eq!(f.line_col(3), LineCol { line: 2, col: 1 });
        // 'd' follows the three-byte '∧'.
        assert_eq!(f.line_col(7), LineCol { line: 2, col: 3 });
        assert_eq!(f.line_col(1000), LineCol { line: 3, col: 1 });
    }

    #[test]
    fn non_utf8_is_refused_with_its_position() {
        let e = SourceFile::from_bytes("b.tsc", b"ab\ncd\xff".to_vec()).unwrap_err();
        assert_eq!((e.line, e.col, e.byte), (2, 3, 5));
        assert!(e.to_string().starts_with("b.tsc:2:3: error[not-utf8]"));
    }

    #[test]
    fn did_you_mean_finds_typos_only() {
        let known = ["indicators_left", "indicators_right", "pos", "v"];
        assert_eq!(
            did_you_mean("indicator_left", known),
            Some("indicators_left")
        );
        assert_eq!(did_you_mean("speed", known), None);
    }

    #[test]
    fn render_shows_position_caret_and_help() {
        let f = SourceFile::new("x.tsc", "class Car {\n  v: rael\n}\n");
        let d = Diagnostic::error("unknown-type", Span::new(17, 21), "unknown type `rael`")
            .with_help("did you mean `real`?");
        let out = d.render(&f, false);
        assert!(out.contains("x.tsc:2:6"), "{out}");
        assert!(out.contains("v: rael"), "{out}");
        assert!(out.contains("^") || out.contains("─"), "{out}");
        assert!(out.contains("did you mean `real`?"), "{out}");
        assert_eq!(
            d.headline(&f),
            "x.tsc:2:6: error[unknown-type]: unknown type `rael`"
        );
    }
}

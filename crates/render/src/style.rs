//! The palette and the styles shapes are drawn with: a stroke, a paint (fill, stroke and
//! corner radius), a text style. Drawing helpers take these values, not a row of loose
//! numbers and colour strings, so that a call says what it draws.

/// The colours of every picture and of the report. Role colours come from the spec's
/// symbol dictionary (`crate::colour`); these are the colours tscx chooses itself.
pub mod palette {
    /// Text, symbol outlines, arrows, distance lines.
    pub const INK: &str = "#1d2330";
    /// Lane lines, operator frames, secondary text.
    pub const SLATE: &str = "#5d6778";
    /// Names of nodes and line anchors, guide lines.
    pub const MUTED: &str = "#8c959f";
    pub const WHITE: &str = "#ffffff";
    /// The road surface.
    pub const ROAD: &str = "#eceef2";
    /// The shoulder beyond the last line anchor.
    pub const SHOULDER: &str = "#d9dce1";
    /// Grid lines of the report's figure.
    pub const GRID: &str = "#e6e9ee";
    /// The inside of a nowhere-box.
    pub const NOWHERE_FILL: &str = "#fbe9ea";
    /// The crossed-out symbol of a nowhere-box.
    pub const CROSSED: &str = "#b7bcc4";
    /// The rim of an indicator blob.
    pub const BLOB_EDGE: &str = "#7a5c00";
    /// Several expectable manoeuvres (the paper's blue frame).
    pub const BLUE: &str = "#1f6feb";
    /// One expectable manoeuvre (the paper's green frame).
    pub const GREEN: &str = "#2e8b3d";
    /// Unexpectable manoeuvres, nowhere-boxes, `not`.
    pub const RED: &str = "#d1242f";
}

/// The outline of a shape or a line: colour, width, and an SVG dash pattern (empty:
/// solid).
#[derive(Clone, Copy, Debug)]
pub struct Stroke<'a> {
    pub colour: &'a str,
    pub width: f64,
    pub dash: &'a str,
}

impl<'a> Stroke<'a> {
    pub const NONE: Stroke<'static> = Stroke {
        colour: "none",
        width: 0.0,
        dash: "",
    };

    pub const fn new(colour: &'a str, width: f64) -> Stroke<'a> {
        Stroke {
            colour,
            width,
            dash: "",
        }
    }

    pub const fn dash(self, dash: &'a str) -> Stroke<'a> {
        Stroke { dash, ..self }
    }
}

/// How a rectangle is filled and outlined.
#[derive(Clone, Copy, Debug)]
pub struct Paint<'a> {
    pub fill: &'a str,
    pub opacity: f64,
    pub stroke: Stroke<'a>,
    pub radius: f64,
}

impl<'a> Paint<'a> {
    /// Neither filled nor outlined; add a stroke.
    pub const NONE: Paint<'static> = Paint::fill("none");

    pub const fn fill(fill: &'a str) -> Paint<'a> {
        Paint {
            fill,
            opacity: 1.0,
            stroke: Stroke::NONE,
            radius: 0.0,
        }
    }

    pub const fn stroke(self, stroke: Stroke<'a>) -> Paint<'a> {
        Paint { stroke, ..self }
    }

    pub const fn radius(self, radius: f64) -> Paint<'a> {
        Paint { radius, ..self }
    }

    pub const fn opacity(self, opacity: f64) -> Paint<'a> {
        Paint { opacity, ..self }
    }
}

/// Where a text's position is on it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Anchor {
    Start,
    Middle,
    End,
}

impl Anchor {
    pub fn svg(self) -> &'static str {
        match self {
            Anchor::Start => "start",
            Anchor::Middle => "middle",
            Anchor::End => "end",
        }
    }
}

/// A text's size, colour and anchor.
#[derive(Clone, Copy, Debug)]
pub struct Text<'a> {
    pub size: f64,
    pub fill: &'a str,
    pub anchor: Anchor,
}

impl<'a> Text<'a> {
    /// Anchored at its start.
    pub const fn new(size: f64, fill: &'a str) -> Text<'a> {
        Text {
            size,
            fill,
            anchor: Anchor::Start,
        }
    }

    pub const fn end(self) -> Text<'a> {
        Text {
            anchor: Anchor::End,
            ..self
        }
    }

    pub const fn middle(self) -> Text<'a> {
        Text {
            anchor: Anchor::Middle,
            ..self
        }
    }
}

/// An axis-aligned rectangle: top-left corner and size.
#[derive(Clone, Copy, Debug)]
pub struct Rect {
    pub x: f64,
    pub y: f64,
    pub w: f64,
    pub h: f64,
}

impl Rect {
    pub const fn new(x: f64, y: f64, w: f64, h: f64) -> Rect {
        Rect { x, y, w, h }
    }
}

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
    /// The background of pictures.
    pub const WHITE: &str = "#ffffff";
    /// The road surface.
    pub const ROAD: &str = "#eceef2";
    /// The shoulder beyond the last line anchor.
    pub const SHOULDER: &str = "#d9dce1";
    /// Open water, where ships are drawn.
    pub const SEA: &str = "#e3eff9";
    /// A context that possibly holds under an error model (hedged).
    pub const POSSIBLE: &str = "#c98a00";
    /// Range rings round the own ship.
    pub const SEA_RING: &str = "#b9d3ea";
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
    /// The colour.
    pub colour: &'a str,
    /// Width in pixels.
    pub width: f64,
    /// The SVG dash pattern; empty for a solid line.
    pub dash: &'a str,
}

impl<'a> Stroke<'a> {
    /// No outline.
    pub const NONE: Stroke<'static> = Stroke {
        colour: "none",
        width: 0.0,
        dash: "",
    };

    /// A solid stroke.
    pub const fn new(colour: &'a str, width: f64) -> Stroke<'a> {
        Stroke {
            colour,
            width,
            dash: "",
        }
    }

    /// The same stroke, dashed.
    pub const fn dash(self, dash: &'a str) -> Stroke<'a> {
        Stroke { dash, ..self }
    }
}

/// How a rectangle is filled and outlined.
#[derive(Clone, Copy, Debug)]
pub struct Paint<'a> {
    /// The fill colour, or `none`.
    pub fill: &'a str,
    /// The fill's opacity, 0 to 1.
    pub opacity: f64,
    /// The outline.
    pub stroke: Stroke<'a>,
    /// The corners' radius in pixels.
    pub radius: f64,
}

impl<'a> Paint<'a> {
    /// Neither filled nor outlined; add a stroke.
    pub const NONE: Paint<'static> = Paint::fill("none");

    /// Filled with a colour, no outline, square corners.
    pub const fn fill(fill: &'a str) -> Paint<'a> {
        Paint {
            fill,
            opacity: 1.0,
            stroke: Stroke::NONE,
            radius: 0.0,
        }
    }

    /// With this outline.
    pub const fn stroke(self, stroke: Stroke<'a>) -> Paint<'a> {
        Paint { stroke, ..self }
    }

    /// With round corners.
    pub const fn radius(self, radius: f64) -> Paint<'a> {
        Paint { radius, ..self }
    }

    /// With this fill opacity.
    pub const fn opacity(self, opacity: f64) -> Paint<'a> {
        Paint { opacity, ..self }
    }
}

/// Where a text's position is on it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Anchor {
    /// At its left end.
    Start,
    /// At its middle.
    Middle,
    /// At its right end.
    End,
}

impl Anchor {
    /// The SVG `text-anchor` value.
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
    /// Font size in pixels.
    pub size: f64,
    /// The colour.
    pub fill: &'a str,
    /// Where its position is on it.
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

    /// Anchored at its right end.
    pub const fn end(self) -> Text<'a> {
        Text {
            anchor: Anchor::End,
            ..self
        }
    }

    /// Centred on its position.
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
    /// Left edge.
    pub x: f64,
    /// Top edge.
    pub y: f64,
    /// Width.
    pub w: f64,
    /// Height.
    pub h: f64,
}

impl Rect {
    /// A rectangle from its top-left corner and size.
    pub const fn new(x: f64, y: f64, w: f64, h: f64) -> Rect {
        Rect { x, y, w, h }
    }
}

/// The width a text takes, estimated: the pictures' fonts average about 0.56 em a
/// character. Enough to size a canvas so that titles are not cut off.
pub fn text_width(text: &str, size: f64) -> f64 {
    text.chars().count() as f64 * size * 0.56
}

//! A small SVG writer: the few shapes the pictures are made of, each with a class so that
//! tests (and stylesheets) can find it.

use std::fmt::Write;

use crate::style::palette::*;
use crate::style::{Paint, Rect, Stroke, Text};

/// Escape text for XML.
pub fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// The spec's colour names as hex; hex passes through.
pub fn colour(name: &str) -> &str {
    match name {
        "blue" => BLUE,
        "red" => RED,
        "green" => GREEN,
        "yellow" => "#f5c211",
        "orange" => "#e8790c",
        "grey" | "gray" => MUTED,
        "black" => INK,
        "white" => WHITE,
        "purple" => "#8250df",
        "brown" => "#8a5a2b",
        "cyan" => "#1b9aaa",
        "magenta" => "#bf3989",
        other => other,
    }
}

pub struct Svg {
    out: String,
    /// Every text's size is multiplied by this.
    text_scale: f64,
}

impl Default for Svg {
    fn default() -> Svg {
        Svg {
            out: String::new(),
            text_scale: 1.0,
        }
    }
}

/// A symbol's name, and where it is written.
#[derive(Clone, Copy)]
pub enum Label<'a> {
    /// No name.
    None,
    /// On a car, set smaller if it is long; beside a person, under a ship.
    On(&'a str),
    /// Under a car, in ink: a name longer than the car holds at a larger size.
    Under(&'a str),
}

impl Svg {
    /// A writer whose texts are `k` times their given size.
    pub fn with_text_scale(k: f64) -> Svg {
        Svg {
            text_scale: k,
            ..Svg::default()
        }
    }

    /// The factor every text's size is multiplied by.
    pub fn text_scale(&self) -> f64 {
        self.text_scale
    }

    /// A text size as written: scaled, and short enough to read.
    fn size(&self, size: f64) -> String {
        tscx_model::formula::fmt_num((size * self.text_scale * 100.0).round() / 100.0)
    }

    pub fn finish(self) -> String {
        self.out
    }

    pub fn open_group(&mut self, class: &str, attrs: &[(&str, &str)]) {
        let _ = write!(self.out, "<g class=\"{class}\"");
        for (k, v) in attrs {
            let _ = write!(self.out, " {k}=\"{}\"", escape(v));
        }
        self.out.push_str(">\n");
    }

    pub fn close_group(&mut self) {
        self.out.push_str("</g>\n");
    }

    /// Another picture's content, moved to (x, y).
    pub fn embed(&mut self, x: f64, y: f64, content: &str) {
        let _ = writeln!(
            self.out,
            "<g transform=\"translate({x:.1},{y:.1})\">\n{content}</g>"
        );
    }

    pub fn rect(&mut self, r: Rect, paint: Paint, class: &str) {
        let Rect { x, y, w, h } = r;
        let _ = write!(
            self.out,
            "<rect class=\"{class}\" x=\"{x:.1}\" y=\"{y:.1}\" width=\"{w:.1}\" height=\"{h:.1}\""
        );
        if paint.radius > 0.0 {
            let _ = write!(self.out, " rx=\"{:.1}\"", paint.radius);
        }
        let _ = write!(self.out, " fill=\"{}\"", paint.fill);
        if paint.opacity < 1.0 {
            let _ = write!(self.out, " fill-opacity=\"{}\"", paint.opacity);
        }
        if paint.stroke.colour != "none" {
            self.stroke(paint.stroke);
        }
        self.out.push_str("/>\n");
    }

    fn stroke(&mut self, s: Stroke) {
        let _ = write!(
            self.out,
            " stroke=\"{}\" stroke-width=\"{}\"",
            s.colour, s.width
        );
        if !s.dash.is_empty() {
            let _ = write!(self.out, " stroke-dasharray=\"{}\"", s.dash);
        }
    }

    pub fn line(
        &mut self,
        (x1, y1): (f64, f64),
        (x2, y2): (f64, f64),
        stroke: Stroke,
        class: &str,
    ) {
        let _ = write!(
            self.out,
            "<line class=\"{class}\" x1=\"{x1:.1}\" y1=\"{y1:.1}\" x2=\"{x2:.1}\" y2=\"{y2:.1}\""
        );
        self.stroke(stroke);
        self.out.push_str("/>\n");
    }

    pub fn path(&mut self, d: &str, stroke: &str, class: &str) {
        let _ = writeln!(self.out, "<path class=\"{class}\" d=\"{d}\" fill=\"none\" stroke=\"{stroke}\" stroke-width=\"2\"/>");
    }

    /// A closed shape filled with one colour (an arrowhead).
    pub fn filled_path(&mut self, d: &str, fill: &str, class: &str) {
        let _ = writeln!(
            self.out,
            "<path class=\"{class}\" d=\"{d}\" fill=\"{fill}\"/>"
        );
    }

    pub fn circle(&mut self, (cx, cy): (f64, f64), r: f64, fill: &str, stroke: &str, class: &str) {
        let _ = writeln!(self.out, "<circle class=\"{class}\" cx=\"{cx:.1}\" cy=\"{cy:.1}\" r=\"{r:.1}\" fill=\"{fill}\" stroke=\"{stroke}\" stroke-width=\"1\"/>");
    }

    pub fn text(&mut self, (x, y): (f64, f64), s: &str, style: Text, class: &str) {
        let _ = writeln!(
            self.out,
            "<text class=\"{class}\" x=\"{x:.1}\" y=\"{y:.1}\" font-size=\"{}\" fill=\"{}\" text-anchor=\"{}\">{}</text>",
            self.size(style.size),
            style.fill,
            style.anchor.svg(),
            escape(s)
        );
    }

    /// An arrow from one point to another with a filled head.
    pub fn arrow(&mut self, (x1, y1): (f64, f64), (x2, y2): (f64, f64), stroke: &str, class: &str) {
        let (dx, dy) = (x2 - x1, y2 - y1);
        let len = (dx * dx + dy * dy).sqrt().max(1e-6);
        let (ux, uy) = (dx / len, dy / len);
        let (hx, hy) = (x2 - 9.0 * ux, y2 - 9.0 * uy);
        let _ = writeln!(
            self.out,
            "<g class=\"{class}\"><line x1=\"{x1:.1}\" y1=\"{y1:.1}\" x2=\"{hx:.1}\" y2=\"{hy:.1}\" stroke=\"{stroke}\" stroke-width=\"2.5\"/><polygon points=\"{x2:.1},{y2:.1} {:.1},{:.1} {:.1},{:.1}\" fill=\"{stroke}\"/></g>",
            hx - 5.0 * uy,
            hy + 5.0 * ux,
            hx + 5.0 * uy,
            hy - 5.0 * ux
        );
    }

    /// A person seen from above (shoulders and head), its role name beside it.
    pub fn person(
        &mut self,
        (cx, cy): (f64, f64),
        w: f64,
        fill: &str,
        label: Label,
        class: &str,
        role: &str,
    ) {
        let _ = write!(
            self.out,
            "<g class=\"{class}\" data-role=\"{}\" data-x=\"{cx:.1}\" data-y=\"{cy:.1}\"><ellipse cx=\"{cx:.1}\" cy=\"{cy:.1}\" rx=\"{:.1}\" ry=\"{:.1}\" fill=\"{fill}\" stroke=\"{INK}\" stroke-width=\"1\"/><circle cx=\"{cx:.1}\" cy=\"{cy:.1}\" r=\"{:.1}\" fill=\"{fill}\" stroke=\"{INK}\" stroke-width=\"1\"/>",
            escape(role),
            w * 0.28,
            w * 0.5,
            w * 0.22
        );
        // Beside the person, which holds no text.
        if let Label::On(name) | Label::Under(name) = label {
            self.name((cx + w * 0.45, cy + 4.0), name, 11.0, INK, "start", false);
        }
        self.out.push_str("</g>\n");
    }

    /// A ship seen from above, its bow to the right turned clockwise by `heading`
    /// (radians), with its course vector ahead of the bow and its role name beside it.
    #[allow(clippy::too_many_arguments)]
    pub fn ship(
        &mut self,
        (cx, cy): (f64, f64),
        (l, w): (f64, f64),
        heading: f64,
        fill: &str,
        label: Label,
        class: &str,
        role: &str,
    ) {
        let (h, r) = (l / 2.0, w / 2.0);
        if heading.is_nan() {
            // No course known: a target as a radar shows one, without a vector.
            let _ = write!(
                self.out,
                "<g class=\"{class}\" data-role=\"{}\" data-x=\"{cx:.1}\" data-y=\"{cy:.1}\"><circle cx=\"{cx:.1}\" cy=\"{cy:.1}\" r=\"{:.1}\" fill=\"{fill}\" stroke=\"{INK}\" stroke-width=\"1\"/>",
                escape(role),
                r + 3.0
            );
        } else {
            self.ship_hull((cx, cy), (h, r), heading, fill, class, role);
        }
        if let Label::On(name) | Label::Under(name) = label {
            self.name((cx, cy + r + 24.0), name, 11.0, INK, "middle", false);
        }
        self.out.push_str("</g>\n");
    }

    fn ship_hull(
        &mut self,
        (cx, cy): (f64, f64),
        (h, r): (f64, f64),
        heading: f64,
        fill: &str,
        class: &str,
        role: &str,
    ) {
        let deg = heading.to_degrees();
        let _ = write!(
            self.out,
            "<g class=\"{class}\" data-role=\"{}\" data-x=\"{cx:.1}\" data-y=\"{cy:.1}\" data-heading=\"{deg:.1}\"><g transform=\"rotate({deg:.1} {cx:.1} {cy:.1})\"><line x1=\"{:.1}\" y1=\"{cy:.1}\" x2=\"{:.1}\" y2=\"{cy:.1}\" stroke=\"{INK}\" stroke-width=\"1.5\"/><path d=\"M{:.1},{:.1} L{:.1},{:.1} L{:.1},{:.1} Z\" fill=\"{INK}\"/><path d=\"M{:.1},{:.1} L{:.1},{:.1} Q{:.1},{:.1} {:.1},{:.1} Q{:.1},{:.1} {:.1},{:.1} L{:.1},{:.1} Z\" fill=\"{fill}\" stroke=\"{INK}\" stroke-width=\"1\"/></g>",
            escape(role),
            cx + h,
            cx + h + 30.0,
            cx + h + 36.0,
            cy,
            cx + h + 28.0,
            cy - 4.0,
            cx + h + 28.0,
            cy + 4.0,
            cx - h,
            cy - r,
            cx + h * 0.3,
            cy - r,
            cx + h * 0.85,
            cy - r,
            cx + h,
            cy,
            cx + h * 0.85,
            cy + r,
            cx + h * 0.3,
            cy + r,
            cx - h,
            cy + r,
        );
    }

    /// A car seen from above, driving to the right, with its role name on it.
    pub fn car(
        &mut self,
        (cx, cy): (f64, f64),
        (l, w): (f64, f64),
        fill: &str,
        label: Label,
        class: &str,
        role: &str,
    ) {
        let (x, y) = (cx - l / 2.0, cy - w / 2.0);
        let _ = writeln!(
            self.out,
            "<g class=\"{class}\" data-role=\"{}\" data-x=\"{cx:.1}\" data-y=\"{cy:.1}\"><rect x=\"{x:.1}\" y=\"{y:.1}\" width=\"{l:.1}\" height=\"{w:.1}\" rx=\"7\" fill=\"{fill}\" stroke=\"{INK}\" stroke-width=\"1\"/><rect x=\"{:.1}\" y=\"{:.1}\" width=\"{:.1}\" height=\"{:.1}\" rx=\"3\" fill=\"{WHITE}\" fill-opacity=\"0.55\"/>",
            escape(role),
            cx + l * 0.14,
            cy - w * 0.36,
            l * 0.18,
            w * 0.72
        );
        match label {
            Label::None => {}
            // Centred on the body behind the windscreen, and set small enough to fit there
            // (bold letters average about 0.62 em).
            Label::On(name) => {
                let (x0, x1) = (cx - l / 2.0 + 2.0, cx + l * 0.14 - 2.0);
                let chars = name.chars().count().max(1) as f64;
                let fit = (x1 - x0) / (chars * 0.62) / self.text_scale;
                let size = (fit.min(11.0) * 10.0).floor() / 10.0;
                self.name(
                    ((x0 + x1) / 2.0, cy + 4.0),
                    name,
                    size,
                    WHITE,
                    "middle",
                    false,
                )
            }
            // Under the car there is room for the whole name; a white halo keeps the lane
            // line it may sit on from striking through it.
            Label::Under(name) => {
                let at = (cx, cy + w / 2.0 + 13.0);
                self.name(at, name, 9.0, INK, "middle", true)
            }
        }
        self.out.push_str("</g>\n");
    }

    /// A symbol's name, in bold; with a white halo (an outline painted under the
    /// letters) where a line may run through it.
    fn name(
        &mut self,
        (x, y): (f64, f64),
        name: &str,
        size: f64,
        fill: &str,
        anchor: &str,
        halo: bool,
    ) {
        let halo = if halo {
            format!(" stroke=\"{WHITE}\" stroke-width=\"3\" stroke-linejoin=\"round\" paint-order=\"stroke\"")
        } else {
            String::new()
        };
        let _ = write!(
            self.out,
            "<text x=\"{x:.1}\" y=\"{y:.1}\" font-size=\"{}\" fill=\"{fill}\" text-anchor=\"{anchor}\" font-weight=\"bold\"{halo}>{}</text>",
            self.size(size),
            escape(name)
        );
    }
}

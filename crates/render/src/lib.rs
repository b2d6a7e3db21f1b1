//! Pictures and reports: the paper's Explain phase.
//!
//! Every node is drawn in TSC's visual syntax from the spec's symbol dictionary alone: the
//! road with its line anchors, cars in their role colours, indicator blobs, somewhere- and
//! nowhere-boxes, distance lines with their bounds, velocity arrows, and the clauses no
//! symbol shows listed under the canvas. The layout is derived from the elements: lanes
//! give y, orderings and distance lines give x. Sequence charts run left to right; an
//! explanation follows the paper's table: context, then the expectable manoeuvres (blue
//! frame for several, green for one), then the unexpectable ones (red).

mod chart;
mod explanation;
mod gallery;
mod layout;
mod next;
mod node;
#[cfg(feature = "png")]
mod raster;
pub mod report;
pub mod style;
mod svg;

pub use chart::chart;
pub use explanation::{expectable_colour, explanation};
pub use gallery::{all, gallery};
pub use next::next_graph;
pub use node::{node, node_for, Audience, Plain};
#[cfg(feature = "png")]
pub use raster::{png, RasterError, Rasterizer};
pub use style::palette::{BLUE, GREEN, RED};
pub use svg::{colour, escape};

/// The fonts of every picture, in the order a renderer tries them.
pub const FONT: &str = "DejaVu Sans, Verdana, Arial, sans-serif";

/// An SVG picture with its size.
#[derive(Clone, Debug)]
pub struct Picture {
    /// The picture's content, without the document around it.
    pub svg: String,
    /// Width in pixels.
    pub width: f64,
    /// Height in pixels.
    pub height: f64,
}

impl Picture {
    /// A standalone SVG document.
    pub fn document(&self) -> String {
        format!(
            "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{w}\" height=\"{h}\" viewBox=\"0 0 {w} {h}\" font-family=\"{FONT}\">\n<rect width=\"{w}\" height=\"{h}\" fill=\"#ffffff\"/>\n{}</svg>\n",
            self.svg,
            w = self.width.ceil(),
            h = self.height.ceil()
        )
    }
}

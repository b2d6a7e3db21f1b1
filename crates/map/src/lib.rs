//! Road networks for TSC monitoring.
//!
//! [`xodr::parse`] reads an ASAM OpenDRIVE map (1.4 to 1.8: plan-view lines, arcs,
//! spirals, `poly3` and `paramPoly3`; lane offsets; lane sections with polynomial
//! widths; road links and junctions). [`Network`] samples every reference line, indexes
//! the samples in a uniform grid, and turns a map-frame point into road coordinates
//! ([`Network::locate`]): the road and lane it is on, `s` along the reference line
//! (continuing across linked roads in the road's chain), `t` to the left, and the
//! lane boundaries there ([`Network::lanes_at`]). Semantics: docs/maps.md.

pub mod geometry;
pub mod network;
pub mod xodr;

pub use network::{Chain, Network, RoadPos, MAX_GRID_ENTRIES};
pub use xodr::{parse, Map, MapError, MAX_COORDINATE, MAX_LENGTH, MAX_SPIRAL_CURVATURE};

/// Read and index a map file.
pub fn load(path: &std::path::Path) -> Result<Network, MapError> {
    let file = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|e| MapError {
        file: file.clone(),
        line: 0,
        column: 0,
        element: "the file".into(),
        message: format!("cannot read it: {e}"),
    })?;
    Network::new(parse(&file, &text)?)
}

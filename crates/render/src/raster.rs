//! SVG documents to PNG through resvg.

/// Rasterises SVG documents to PNG, with the system fonts loaded once so that text
/// survives.
pub struct Rasterizer {
    opt: resvg::usvg::Options<'static>,
}

impl Default for Rasterizer {
    fn default() -> Self {
        let mut opt = resvg::usvg::Options::default();
        opt.fontdb_mut().load_system_fonts();
        Rasterizer { opt }
    }
}

/// Why a picture cannot be rasterised.
#[derive(Debug, Clone, PartialEq)]
pub enum RasterError {
    /// The document is not SVG resvg can read.
    Svg(String),
    /// Width or height times the scale is more than a pixmap can hold.
    TooLarge {
        /// Pixels across.
        width: u32,
        /// Pixels down.
        height: u32,
    },
    /// PNG encoding failed.
    Encode(String),
}

impl std::fmt::Display for RasterError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            RasterError::Svg(e) => write!(f, "invalid SVG: {e}"),
            RasterError::TooLarge { width, height } => {
                write!(f, "picture too large: {width} × {height} pixels")
            }
            RasterError::Encode(e) => write!(f, "cannot encode PNG: {e}"),
        }
    }
}

impl std::error::Error for RasterError {}

impl Rasterizer {
    /// Rasterise one SVG document at `scale` pixels per unit.
    pub fn png(&self, document: &str, scale: f32) -> Result<Vec<u8>, RasterError> {
        rasterise(&self.opt, document, scale)
    }
}

/// Rasterise one SVG document to PNG (loads the system fonts; use a [`Rasterizer`] for many).
pub fn png(document: &str, scale: f32) -> Result<Vec<u8>, RasterError> {
    Rasterizer::default().png(document, scale)
}

fn rasterise(
    opt: &resvg::usvg::Options,
    document: &str,
    scale: f32,
) -> Result<Vec<u8>, RasterError> {
    use resvg::{tiny_skia, usvg};
    let tree = usvg::Tree::from_str(document, opt).map_err(|e| RasterError::Svg(e.to_string()))?;
    let size = tree.size();
    let (w, h) = (
        (size.width() * scale).ceil() as u32,
        (size.height() * scale).ceil() as u32,
    );
    let mut pixmap = tiny_skia::Pixmap::new(w.max(1), h.max(1)).ok_or(RasterError::TooLarge {
        width: w,
        height: h,
    })?;
    resvg::render(
        &tree,
        tiny_skia::Transform::from_scale(scale, scale),
        &mut pixmap.as_mut(),
    );
    pixmap
        .encode_png()
        .map_err(|e| RasterError::Encode(e.to_string()))
}

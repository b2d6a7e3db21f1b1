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

impl Rasterizer {
    pub fn png(&self, document: &str, scale: f32) -> Result<Vec<u8>, String> {
        rasterise(&self.opt, document, scale)
    }
}

/// Rasterise one SVG document to PNG (loads the system fonts; use a [`Rasterizer`] for many).
pub fn png(document: &str, scale: f32) -> Result<Vec<u8>, String> {
    Rasterizer::default().png(document, scale)
}

fn rasterise(opt: &resvg::usvg::Options, document: &str, scale: f32) -> Result<Vec<u8>, String> {
    use resvg::{tiny_skia, usvg};
    let tree = usvg::Tree::from_str(document, opt).map_err(|e| format!("invalid SVG: {e}"))?;
    let size = tree.size();
    let (w, h) = (
        (size.width() * scale).ceil() as u32,
        (size.height() * scale).ceil() as u32,
    );
    let mut pixmap = tiny_skia::Pixmap::new(w.max(1), h.max(1)).ok_or("picture too large")?;
    resvg::render(
        &tree,
        tiny_skia::Transform::from_scale(scale, scale),
        &mut pixmap.as_mut(),
    );
    pixmap
        .encode_png()
        .map_err(|e| format!("cannot encode PNG: {e}"))
}

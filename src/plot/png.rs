//! PNG figures (feature `png`): the SVG rasterised with resvg, its text set in an embedded
//! DejaVu Sans subset (Latin-1 and the figure's symbols λ τ ψ θ φ − ↑ ↓ ∞ …; `fonts/`, with the
//! font's licence), so that the picture does not depend on the fonts a machine has. Pure: text
//! in, bytes out.

use resvg::{tiny_skia, usvg};

const REGULAR: &[u8] = include_bytes!("fonts/DejaVuSans-subset.ttf");
const BOLD: &[u8] = include_bytes!("fonts/DejaVuSans-Bold-subset.ttf");

/// Why a figure could not be rasterised.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum PngError {
    /// Not an SVG document resvg reads.
    #[error("the SVG does not parse: {0}")]
    Parse(String),
    /// Too large (or empty) for a pixmap, or the encoder failed.
    #[error("cannot render the figure: {0}")]
    Render(String),
}

/// The PNG of an SVG document at `scale` device pixels per SVG pixel (1: the viewBox's size).
pub fn svg_to_png(svg: &str, scale: f32) -> Result<Vec<u8>, PngError> {
    let mut opt = usvg::Options::default();
    let db = opt.fontdb_mut();
    db.load_font_data(REGULAR.to_vec());
    db.load_font_data(BOLD.to_vec());
    db.set_sans_serif_family("DejaVu Sans");
    opt.font_family = "DejaVu Sans".into();
    let tree = usvg::Tree::from_str(svg, &opt).map_err(|e| PngError::Parse(e.to_string()))?;
    let size = tree.size();
    let (w, h) = ((size.width() * scale).ceil() as u32, (size.height() * scale).ceil() as u32);
    let mut pixmap =
        tiny_skia::Pixmap::new(w, h).ok_or_else(|| PngError::Render(format!("a {w} x {h} px pixmap")))?;
    resvg::render(&tree, tiny_skia::Transform::from_scale(scale, scale), &mut pixmap.as_mut());
    pixmap.encode_png().map_err(|e| PngError::Render(e.to_string()))
}

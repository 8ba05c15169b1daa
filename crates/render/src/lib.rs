//! Pictures of meshes and their fields, for reports and READMEs: a look at a result
//! without ParaView.
//!
//! [`draw`] turns a [`Mesh`](meshmorph_core::Mesh) into a [`Picture`]: 2D cells as
//! they are, 3D cells as their boundary surface (optionally after a crinkle
//! [`Clip`] to see inside), 1D cells as lines; orthographic, flat shaded, painter's
//! order (see [`scene`]). A field colours the faces through a colour map with a
//! labelled colour bar; marked cells (inverted ones, the worst of an audit) are
//! outlined in red. The picture is written as SVG text ([`Picture::svg`]) or as PNG
//! ([`Picture::png`], tiny-skia for the faces and resvg for the legend).
//!
//! The colour of a face is exact where nothing covers it: a cell of value `v` on a
//! face seen square on is `map((v - lo) / (hi - lo))`, so a picture can be tested
//! pixel by pixel.

mod colour;
mod colour_by;
pub mod page;
mod raster;
pub mod scene;
mod svg;

pub use colour::{value_range, ColourMap, Rgb};
pub use colour_by::{inverted_cells, ColourBy};
pub use scene::{draw, Clip, ColourBar, Colouring, Options, Picture, Shape, View};
pub use svg::tick_label;

/// Why a picture could not be made.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum RenderError {
    #[error("picture size {width}x{height} is outside 16..={max} pixels a side (or leaves no room to draw)")]
    Size { width: u32, height: u32, max: u32 },
    #[error("the mesh has no cells to draw (points only, or all clipped away)")]
    NothingToDraw,
    #[error("colour field '{label}' has {got} values for {want} {of}")]
    FieldLength {
        label: String,
        got: usize,
        want: usize,
        of: &'static str,
    },
    #[error("could not encode the picture: {0}")]
    Encode(String),
    #[error("{0}")]
    Mesh(String),
}

impl Picture {
    /// The picture as a standalone SVG document.
    pub fn svg(&self) -> String {
        svg::svg(self)
    }

    /// The picture as PNG bytes.
    pub fn png(&self) -> Result<Vec<u8>, RenderError> {
        raster::png(self)
    }

    /// The picture's pixels, RGBA premultiplied (opaque, so as they are), row by row.
    pub fn rgba(&self) -> Result<Vec<u8>, RenderError> {
        Ok(raster::pixmap(self)?.take())
    }
}

/// The kind of picture a file name asks for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PictureFormat {
    Png,
    Svg,
}

impl PictureFormat {
    /// From a path's extension (`.png`, `.svg`, any case).
    pub fn from_path(path: &std::path::Path) -> Option<PictureFormat> {
        let ext = path.extension()?.to_str()?.to_ascii_lowercase();
        match ext.as_str() {
            "png" => Some(PictureFormat::Png),
            "svg" => Some(PictureFormat::Svg),
            _ => None,
        }
    }

    pub fn from_name(name: &str) -> Option<PictureFormat> {
        match name.to_ascii_lowercase().as_str() {
            "png" => Some(PictureFormat::Png),
            "svg" => Some(PictureFormat::Svg),
            _ => None,
        }
    }

    /// The picture's bytes in this format.
    pub fn encode(self, picture: &Picture) -> Result<Vec<u8>, RenderError> {
        match self {
            PictureFormat::Png => picture.png(),
            PictureFormat::Svg => Ok(picture.svg().into_bytes()),
        }
    }
}

#[cfg(test)]
mod tests;
#[cfg(test)]
mod testutil;

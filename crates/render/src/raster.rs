//! A picture as PNG: faces filled by tiny-skia, the overlay's SVG text rendered on
//! top by resvg, so the legend is the SVG's own.
//!
//! Faces go straight to tiny-skia rather than through an SVG document: a million
//! faces parsed back from text would cost more than drawing them. They are filled
//! without anti-aliasing: pixel-centre sampling tiles faces that share an edge
//! exactly (no seam of background between them, which anti-aliased fills leave and
//! the SVG closes with a hairline of the fill's colour), each pixel is exactly its
//! face's colour, and a million faces fill in a third of the time. Edges and
//! outlines are anti-aliased strokes on top.

use resvg::tiny_skia::{
    Color, FillRule, LineCap, LineJoin, Paint, PathBuilder, Pixmap, Stroke, Transform,
};
use resvg::usvg;

use crate::colour::Rgb;
use crate::scene::Picture;
use crate::svg::overlay;
use crate::RenderError;

/// The picture's pixels, RGBA, row by row.
pub fn pixmap(picture: &Picture) -> Result<Pixmap, RenderError> {
    let mut pix = Pixmap::new(picture.width, picture.height).ok_or(RenderError::Size {
        width: picture.width,
        height: picture.height,
        max: 0,
    })?;
    pix.fill(colour(Rgb::WHITE));
    let mut paint = Paint {
        anti_alias: false,
        ..Paint::default()
    };
    let mut stroke = Stroke {
        line_join: LineJoin::Round,
        line_cap: LineCap::Round,
        ..Stroke::default()
    };
    for shape in &picture.shapes {
        let mut pb = PathBuilder::new();
        for (i, p) in shape.points.iter().enumerate() {
            if i == 0 {
                pb.move_to(p[0], p[1]);
            } else {
                pb.line_to(p[0], p[1]);
            }
        }
        if shape.fill.is_some() {
            pb.close();
        }
        let Some(path) = pb.finish() else { continue };
        if let Some(fill) = shape.fill {
            paint.set_color(colour(fill));
            pix.fill_path(
                &path,
                &paint,
                FillRule::Winding,
                Transform::identity(),
                None,
            );
        }
        if let Some((c, width)) = shape.stroke {
            paint.set_color(colour(c));
            stroke.width = width;
            pix.stroke_path(&path, &paint, &stroke, Transform::identity(), None);
        }
    }
    let legend = overlay(picture);
    if !legend.is_empty() {
        let doc = format!(
            "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{w}\" height=\"{h}\" viewBox=\"0 0 {w} {h}\">{legend}</svg>",
            w = picture.width,
            h = picture.height
        );
        let mut opt = usvg::Options::default();
        opt.fontdb_mut().load_system_fonts();
        let tree = usvg::Tree::from_str(&doc, &opt)
            .map_err(|e| RenderError::Encode(format!("legend: {e}")))?;
        resvg::render(&tree, Transform::identity(), &mut pix.as_mut());
    }
    Ok(pix)
}

/// The picture as PNG bytes.
pub fn png(picture: &Picture) -> Result<Vec<u8>, RenderError> {
    pixmap(picture)?
        .encode_png()
        .map_err(|e| RenderError::Encode(e.to_string()))
}

fn colour(c: Rgb) -> Color {
    Color::from_rgba8(c.0, c.1, c.2, 255)
}

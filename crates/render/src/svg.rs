//! A picture as SVG text, and the overlay (title, colour bar, labels) that the PNG
//! writer draws from the same text, so the two pictures carry one legend.

use std::fmt::Write;

use meshmorph_core::markup::xml_escape;

use crate::colour::Rgb;
use crate::scene::{ColourBar, Picture, Shape};

/// Stops in the colour bar's gradient: enough that no band shows.
const BAR_STOPS: usize = 32;
pub(crate) const BAR_WIDTH: f32 = 18.0;
pub(crate) const FONT: &str = "DejaVu Sans, Arial, Helvetica, sans-serif";

/// The whole picture as a standalone SVG document.
pub fn svg(picture: &Picture) -> String {
    let mut s = String::with_capacity(120 + picture.shapes.len() * 72);
    let _ = writeln!(
        s,
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{w}\" height=\"{h}\" viewBox=\"0 0 {w} {h}\">",
        w = picture.width,
        h = picture.height
    );
    let _ = writeln!(
        s,
        "<rect width=\"100%\" height=\"100%\" fill=\"{}\"/>",
        Rgb::WHITE.hex()
    );
    s.push_str("<g stroke-linejoin=\"round\" stroke-linecap=\"round\">\n");
    for shape in &picture.shapes {
        push_shape(&mut s, shape);
    }
    s.push_str("</g>\n");
    s.push_str(&overlay(picture));
    s.push_str("</svg>\n");
    s
}

fn push_shape(s: &mut String, shape: &Shape) {
    s.push_str("<path d=\"");
    for (i, p) in shape.points.iter().enumerate() {
        let _ = write!(
            s,
            "{}{:.2} {:.2}",
            if i == 0 { "M" } else { "L" },
            p[0],
            p[1]
        );
    }
    match shape.fill {
        Some(fill) => {
            let _ = write!(s, "Z\" fill=\"{}\"", fill.hex());
        }
        None => s.push_str("\" fill=\"none\""),
    }
    match shape.stroke {
        Some((colour, width)) => {
            let _ = write!(s, " stroke=\"{}\" stroke-width=\"{width}\"", colour.hex());
        }
        // A hairline of the fill's own colour closes the seams that anti-aliasing
        // opens between neighbouring faces.
        None => {
            if let Some(fill) = shape.fill {
                let _ = write!(s, " stroke=\"{}\" stroke-width=\"0.5\"", fill.hex());
            }
        }
    }
    s.push_str("/>\n");
}

/// The title and colour bar as SVG elements (no document around them).
pub(crate) fn overlay(picture: &Picture) -> String {
    let mut s = String::new();
    let (w, h) = (picture.width as f32, picture.height as f32);
    if let Some(title) = &picture.title {
        let _ = writeln!(
            s,
            "<text x=\"{:.1}\" y=\"28\" font-family=\"{FONT}\" font-size=\"18\" text-anchor=\"middle\" fill=\"{}\">{}</text>",
            w / 2.0,
            Rgb::TEXT.hex(),
            xml_escape(title)
        );
    }
    if let Some(bar) = &picture.bar {
        push_bar(&mut s, bar, w, h, picture.title.is_some());
    }
    s
}

/// Where the bar sits: its left edge, top and bottom in pixels.
pub(crate) fn bar_box(w: f32, h: f32, titled: bool) -> (f32, f32, f32) {
    let top = if titled { 64.0 } else { 34.0 };
    (w - 100.0, top, (h - 20.0).max(top + 10.0))
}

fn push_bar(s: &mut String, bar: &ColourBar, w: f32, h: f32, titled: bool) {
    let (x, top, bottom) = bar_box(w, h, titled);
    s.push_str("<defs><linearGradient id=\"meshmorph-bar\" x1=\"0\" y1=\"1\" x2=\"0\" y2=\"0\">");
    for k in 0..BAR_STOPS {
        let t = k as f64 / (BAR_STOPS - 1) as f64;
        let _ = write!(
            s,
            "<stop offset=\"{t:.4}\" stop-color=\"{}\"/>",
            bar.map.at(t).hex()
        );
    }
    s.push_str("</linearGradient></defs>\n");
    let _ = writeln!(
        s,
        "<rect x=\"{x}\" y=\"{top}\" width=\"{BAR_WIDTH}\" height=\"{}\" fill=\"url(#meshmorph-bar)\" stroke=\"{}\" stroke-width=\"0.8\"/>",
        bottom - top,
        Rgb::EDGE.hex()
    );
    let _ = writeln!(
        s,
        "<text x=\"{}\" y=\"{}\" font-family=\"{FONT}\" font-size=\"12\" text-anchor=\"end\" fill=\"{}\">{}</text>",
        w - 6.0,
        top - 10.0,
        Rgb::TEXT.hex(),
        xml_escape(&bar.label)
    );
    let (lo, hi) = bar.range;
    for k in 0..=4 {
        let t = k as f64 / 4.0;
        let y = bottom - (bottom - top) * t as f32;
        let _ = writeln!(
            s,
            "<line x1=\"{}\" y1=\"{y:.1}\" x2=\"{}\" y2=\"{y:.1}\" stroke=\"{}\" stroke-width=\"0.8\"/><text x=\"{}\" y=\"{:.1}\" font-family=\"{FONT}\" font-size=\"11\" fill=\"{}\">{}</text>",
            x + BAR_WIDTH,
            x + BAR_WIDTH + 4.0,
            Rgb::EDGE.hex(),
            x + BAR_WIDTH + 6.0,
            y + 4.0,
            Rgb::TEXT.hex(),
            tick_label(lo + (hi - lo) * t)
        );
    }
}

/// A colour-bar tick: four significant digits, plain in [1e-3, 1e5), else with an
/// exponent.
pub fn tick_label(v: f64) -> String {
    if v == 0.0 {
        return "0".into();
    }
    let a = v.abs();
    if (1e-3..1e5).contains(&a) {
        let decimals = (3 - a.log10().floor() as i32).max(0) as usize;
        let s = format!("{v:.decimals$}");
        if s.contains('.') {
            s.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            s
        }
    } else {
        format!("{v:.3e}")
    }
}

#[cfg(test)]
mod tests {
    use super::tick_label;

    #[test]
    fn ticks_read_well() {
        assert_eq!(tick_label(0.0), "0");
        assert_eq!(tick_label(0.5), "0.5");
        assert_eq!(tick_label(1.23456), "1.235");
        assert_eq!(tick_label(-250.0), "-250");
        assert_eq!(tick_label(1.5e-6), "1.500e-6");
    }
}

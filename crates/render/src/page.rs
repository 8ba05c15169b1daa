//! Self-contained HTML pages with pictures, for a reader with a browser and no
//! ParaView: the morph report here, and the pictures the audit and study pages of
//! meshmorph-quality embed ([`svg_data_uri`]).
//!
//! Pictures go in as SVG data URIs in `<img>`: each keeps its own ids (two colour
//! bars' gradients never clash), the page needs no script and no network, and it
//! still opens from a mail attachment.

use std::fmt::Write;

use base64::Engine as _;
use meshmorph_core::markup::xml_escape;
use meshmorph_core::Mesh;

use crate::colour::value_range;
use crate::colour_by::inverted_cells;
use crate::scene::{corner_mean, draw, Clip, Colouring, Options, Picture, View};
use crate::svg::tick_label;
use crate::RenderError;

/// The picture as an `<img>` source.
pub fn svg_data_uri(picture: &Picture) -> String {
    format!(
        "data:image/svg+xml;base64,{}",
        base64::engine::general_purpose::STANDARD.encode(picture.svg())
    )
}

/// An `<img>` of the picture with its caption.
pub fn figure(picture: &Picture, caption: &str) -> String {
    format!(
        "<figure><img src=\"{}\" width=\"{}\" height=\"{}\" alt=\"{c}\"><figcaption>{c}</figcaption></figure>",
        svg_data_uri(picture),
        picture.width,
        picture.height,
        c = xml_escape(caption)
    )
}

/// How many of the lowest scaled-Jacobian cells a report's picture outlines.
pub const WORST_MARKED: usize = 10;

/// A mesh's picture for a report, and its caption: coloured by scaled Jacobian
/// over `range` (None: the mesh's own), the inverted cells and the
/// [`WORST_MARKED`] lowest outlined in red; a volume mesh is cut through its worst
/// cell (across the axis the eye looks along most) so that cell is in sight.
pub fn quality_picture(
    mesh: &Mesh,
    size: (u32, u32),
    range: Option<(f64, f64)>,
) -> Result<(Picture, String), RenderError> {
    let values = meshmorph_quality::cell_values(mesh, "scaled_jacobian").unwrap_or_default();
    let mut order: Vec<usize> = (0..values.len())
        .filter(|&i| values[i].is_finite())
        .collect();
    order.sort_by(|&a, &b| values[a].total_cmp(&values[b]));
    order.truncate(WORST_MARKED);
    let mut marked = inverted_cells(mesh);
    marked.extend(order.iter().copied());
    marked.sort_unstable();
    marked.dedup();
    let view = View::Auto.resolved(mesh);
    let clip = match (mesh.dimension(), order.first()) {
        (3, Some(&worst)) => {
            cell_centre(mesh, worst).map(|centre| Clip::facing_eye(mesh, view, |a| centre[a]))
        }
        _ => None,
    };
    let colouring = if order.is_empty() {
        Colouring::Plain
    } else {
        Colouring::Cells {
            label: "scaled_jacobian".into(),
            values,
        }
    };
    let options = Options {
        width: size.0,
        height: size.1,
        view,
        clip,
        range,
        edges: mesh.cell_count() <= 20_000,
        ..Options::default()
    };
    let picture = draw(mesh, &colouring, &marked, &options)?;
    let mut caption = format!(
        "scaled Jacobian; {} of {} marked cells (inverted, and the {} lowest) in sight",
        picture.marked_drawn, picture.marked, WORST_MARKED
    );
    if let Some(c) = clip {
        caption.push_str(&format!(
            "; cut at {} = {} through the worst cell",
            ["x", "y", "z"][c.axis],
            tick_label(c.value)
        ));
    }
    Ok((picture, caption))
}

/// The mean of a cell's corner points, by its index over all blocks.
fn cell_centre(mesh: &Mesh, mut index: usize) -> Option<[f64; 3]> {
    for b in mesh.cells() {
        if index < b.len() {
            let corners = b.cell_type().corner_count().unwrap_or(usize::MAX);
            let nodes = b.cell(index);
            return Some(corner_mean(
                mesh.points(),
                &nodes[..corners.min(nodes.len())],
            ));
        }
        index -= b.len();
    }
    None
}

/// What the morph report shows.
pub struct MorphPage<'a> {
    pub title: &'a str,
    /// The mesh's points before the morph (the cells are the result's).
    pub before_points: &'a [[f64; 3]],
    pub after: &'a Mesh,
    /// The run's report (as `--report` writes it): every figure, as a table.
    pub figures: &'a serde_json::Value,
    /// Each picture's size in pixels.
    pub size: (u32, u32),
}

/// Bins of the before and after histograms (one set of edges for both).
const BINS: usize = 20;

/// The morph report: before and after side by side in one frame, view and colour
/// range (scaled Jacobian, inverted cells outlined), the displacement magnitude,
/// the scaled Jacobian's histogram before and after on the same bins, and every
/// figure of the report.
pub fn morph_report_html(page: &MorphPage) -> Result<String, RenderError> {
    let after = page.after;
    let mut before = after.clone();
    before
        .set_points(page.before_points.to_vec())
        .map_err(|e| RenderError::Mesh(e.to_string()))?;
    let view = View::Auto.resolved(&before);
    let extent = union(before.bounds(), after.bounds());
    let quality =
        |m: &Mesh| meshmorph_quality::cell_values(m, "scaled_jacobian").unwrap_or_default();
    let (q_before, q_after) = (quality(&before), quality(after));
    let measured = q_before.iter().chain(&q_after).any(|v| v.is_finite());
    let both: Vec<f64> = q_before.iter().chain(&q_after).copied().collect();
    // A volume mesh is cut through its middle, across the axis the eye looks
    // along most, so the pictures show the interior that moved, not the outside.
    let clip = match (after.dimension(), extent) {
        (3, Some([lo, hi])) => Some(Clip::facing_eye(&before, view, |a| (lo[a] + hi[a]) / 2.0)),
        _ => None,
    };
    let options = Options {
        width: page.size.0,
        height: page.size.1,
        view,
        clip,
        edges: after.cell_count() <= 20_000,
        range: if measured {
            value_range(&both, None)
        } else {
            None
        },
        extent,
        ..Options::default()
    };
    let colour = |values: &[f64]| {
        if measured {
            Colouring::Cells {
                label: "scaled_jacobian".into(),
                values: values.to_vec(),
            }
        } else {
            Colouring::Plain
        }
    };
    let pic_before = draw(
        &before,
        &colour(&q_before),
        &inverted_cells(&before),
        &options,
    )?;
    let pic_after = draw(after, &colour(&q_after), &inverted_cells(after), &options)?;
    let moved: Vec<f64> = page
        .before_points
        .iter()
        .zip(after.points())
        .map(|(a, b)| {
            ((b[0] - a[0]).powi(2) + (b[1] - a[1]).powi(2) + (b[2] - a[2]).powi(2)).sqrt()
        })
        .collect();
    let pic_moved = draw(
        after,
        &Colouring::Points {
            label: "displacement".into(),
            values: moved,
        },
        &[],
        &Options {
            range: None,
            edges: false,
            ..options.clone()
        },
    )?;

    let mut h = String::new();
    let title = xml_escape(page.title);
    let _ = write!(
        h,
        "<!doctype html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>{title}</title><style>{STYLE}</style></head><body>\n<h1>{title}</h1>\n"
    );
    let inv = |p: &Picture| p.marked;
    let _ = writeln!(
        h,
        "<p class=\"{}\">inverted cells: {} before, {} after</p>",
        if inv(&pic_after) > 0 { "bad" } else { "ok" },
        inv(&pic_before),
        inv(&pic_after)
    );
    h.push_str("<div class=\"pictures\">\n");
    let cut = clip.map_or(String::new(), |c| {
        format!(
            ", cut at {} = {}",
            ["x", "y", "z"][c.axis],
            tick_label(c.value)
        )
    });
    for (p, caption) in [
        (&pic_before, "Before: scaled Jacobian"),
        (&pic_after, "After: scaled Jacobian"),
        (&pic_moved, "Displacement magnitude"),
    ] {
        let caption = format!("{caption}{cut}");
        h.push_str(&figure(p, &caption));
        h.push('\n');
    }
    h.push_str("</div>\n");
    if measured {
        h.push_str("<h2>Scaled Jacobian</h2>\n");
        h.push_str(&histogram_pair(&q_before, &q_after));
    }
    h.push_str("<h2>Figures</h2>\n<table>\n");
    let mut rows = Vec::new();
    flatten("", page.figures, &mut rows);
    for (k, v) in rows {
        let _ = writeln!(
            h,
            "<tr><th>{}</th><td>{}</td></tr>",
            xml_escape(&k),
            xml_escape(&v)
        );
    }
    h.push_str("</table>\n</body></html>\n");
    Ok(h)
}

const STYLE: &str = "body{font-family:system-ui,sans-serif;margin:2em;color:#222}\
.pictures{display:flex;flex-wrap:wrap;gap:1em}figure{margin:0}figcaption{text-align:center;color:#555}\
table{border-collapse:collapse}th,td{border:1px solid #ccc;padding:2px 8px;text-align:left}\
th{background:#f3f3f3;font-weight:normal}.ok{color:#176b1c}.bad{color:#b00020;font-weight:bold}\
svg.hist text{font-size:11px;fill:#444}";

fn union(a: Option<[[f64; 3]; 2]>, b: Option<[[f64; 3]; 2]>) -> Option<[[f64; 3]; 2]> {
    match (a, b) {
        (Some([l0, h0]), Some([l1, h1])) => Some([
            [l0[0].min(l1[0]), l0[1].min(l1[1]), l0[2].min(l1[2])],
            [h0[0].max(h1[0]), h0[1].max(h1[1]), h0[2].max(h1[2])],
        ]),
        (a, None) => a,
        (None, b) => b,
    }
}

/// Bar counts of `values` (finite ones) in `BINS` equal bins over [lo, hi].
pub fn bin_counts(values: &[f64], lo: f64, hi: f64) -> Vec<usize> {
    let mut counts = vec![0; BINS];
    let width = (hi - lo) / BINS as f64;
    for v in values.iter().copied().filter(|v| v.is_finite()) {
        let k = if width > 0.0 {
            (((v - lo) / width) as usize).min(BINS - 1)
        } else {
            0
        };
        counts[k] += 1;
    }
    counts
}

/// Two histograms on one set of bins, before in grey and after in blue, side by
/// side in each bin.
fn histogram_pair(before: &[f64], after: &[f64]) -> String {
    let both: Vec<f64> = before.iter().chain(after).copied().collect();
    let Some((lo, hi)) = value_range(&both, None) else {
        return String::new();
    };
    let (cb, ca) = (bin_counts(before, lo, hi), bin_counts(after, lo, hi));
    let top = cb.iter().chain(&ca).copied().max().unwrap_or(1).max(1) as f64;
    let (w, plot_h, left) = (600.0, 140.0, 40.0);
    let bin_w = (w - left) / BINS as f64;
    let mut s = format!(
        "<svg class=\"hist\" xmlns=\"http://www.w3.org/2000/svg\" width=\"{w}\" height=\"{}\" viewBox=\"0 0 {w} {}\" role=\"img\">\
<title>scaled Jacobian before and after, {BINS} bins from {} to {}</title>",
        plot_h + 40.0,
        plot_h + 40.0,
        tick_label(lo),
        tick_label(hi)
    );
    for k in 0..BINS {
        for (j, (counts, fill)) in [(&cb, "#9aa3ad"), (&ca, "#4a78b5")].into_iter().enumerate() {
            let bh = plot_h * counts[k] as f64 / top;
            let _ = write!(
                s,
                "<rect x=\"{:.1}\" y=\"{:.1}\" width=\"{:.1}\" height=\"{bh:.1}\" fill=\"{fill}\"><title>{}: {}</title></rect>",
                left + k as f64 * bin_w + 1.0 + j as f64 * (bin_w - 2.0) / 2.0,
                plot_h - bh + 10.0,
                (bin_w - 2.0) / 2.0,
                if j == 0 { "before" } else { "after" },
                counts[k]
            );
        }
    }
    let _ = write!(
        s,
        "<text x=\"0\" y=\"20\">{}</text><text x=\"0\" y=\"{}\">0</text>\
<text x=\"{left}\" y=\"{}\">{}</text><text x=\"{w}\" y=\"{}\" text-anchor=\"end\">{}</text>\
<rect x=\"{}\" y=\"{}\" width=\"10\" height=\"10\" fill=\"#9aa3ad\"/><text x=\"{}\" y=\"{}\">before</text>\
<rect x=\"{}\" y=\"{}\" width=\"10\" height=\"10\" fill=\"#4a78b5\"/><text x=\"{}\" y=\"{}\">after</text></svg>",
        top as usize,
        plot_h + 10.0,
        plot_h + 24.0,
        tick_label(lo),
        plot_h + 24.0,
        tick_label(hi),
        w / 2.0 - 70.0,
        plot_h + 28.0,
        w / 2.0 - 56.0,
        plot_h + 37.0,
        w / 2.0 + 10.0,
        plot_h + 28.0,
        w / 2.0 + 24.0,
        plot_h + 37.0,
    );
    s.push('\n');
    s
}

/// A JSON value as (dotted key, text) rows: objects by key, arrays of scalars on
/// one row, arrays of objects by index.
fn flatten(prefix: &str, v: &serde_json::Value, rows: &mut Vec<(String, String)>) {
    use serde_json::Value;
    let key = |k: &str| {
        if prefix.is_empty() {
            k.to_string()
        } else {
            format!("{prefix}.{k}")
        }
    };
    match v {
        Value::Object(m) => {
            for (k, v) in m {
                flatten(&key(k), v, rows);
            }
        }
        Value::Array(a) if a.iter().any(|x| x.is_object() || x.is_array()) => {
            for (i, x) in a.iter().enumerate() {
                flatten(&format!("{prefix}[{i}]"), x, rows);
            }
        }
        Value::Array(a) => rows.push((
            prefix.to_string(),
            a.iter().map(scalar).collect::<Vec<_>>().join(", "),
        )),
        v => rows.push((prefix.to_string(), scalar(v))),
    }
}

fn scalar(v: &serde_json::Value) -> String {
    match v {
        serde_json::Value::String(s) => s.clone(),
        serde_json::Value::Null => "-".into(),
        v => v.to_string(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testutil::two_quads;

    #[test]
    fn the_report_holds_three_pictures_the_histograms_and_every_figure() {
        let after = two_quads();
        let mut before_points = after.points().to_vec();
        before_points[4][0] = 1.25;
        let figures = serde_json::json!({
            "method": "rbf",
            "quality_after": {"inverted": 0, "min_scaled_jacobian": 0.9},
            "groups": [{"select": "a<b", "nodes": 3}],
            "seconds": [0.5, 1.5],
        });
        let html = morph_report_html(&MorphPage {
            title: "plate & hole",
            before_points: &before_points,
            after: &after,
            figures: &figures,
            size: (300, 200),
        })
        .expect("page");
        assert_eq!(
            html.matches("<img src=\"data:image/svg+xml;base64,")
                .count(),
            3
        );
        assert!(html.contains("<h1>plate &amp; hole</h1>"));
        assert!(html.contains("<tr><th>quality_after.min_scaled_jacobian</th><td>0.9</td></tr>"));
        assert!(html.contains("<tr><th>groups[0].select</th><td>a&lt;b</td></tr>"));
        assert!(html.contains("<tr><th>seconds</th><td>0.5, 1.5</td></tr>"));
        assert!(html.contains("<svg class=\"hist\""));
        assert!(!html.contains("<script"));
    }

    #[test]
    fn bins_hold_every_finite_value() {
        let c = bin_counts(&[0.0, 0.5, 1.0, f64::NAN], 0.0, 1.0);
        assert_eq!(
            (c[0], c[10], c[BINS - 1], c.iter().sum::<usize>()),
            (1, 1, 1, 3)
        );
    }
}

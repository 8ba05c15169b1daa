//! A method-comparison study as one self-contained HTML page: the quality of a
//! mesh morphed by several methods at increasing fractions of one motion, as
//! line plots of minimum and mean scaled Jacobian and of inverted cells against
//! the deformation extent (the comparison the mesh-deformation literature draws,
//! "mesh quality changing with deformation extent"), then the table. Inline SVG,
//! no script, no network. The SVG is written here, as the audit's histograms are:
//! three small line charts need no plotting crate.

use serde::Serialize;

use crate::audit::escape;

/// One morph of the study.
#[derive(Debug, Clone, Serialize)]
pub struct StudyRow {
    pub method: String,
    /// The fraction of the motion (angles scale with it).
    pub extent: f64,
    pub min_scaled_jacobian: Option<f64>,
    pub mean_scaled_jacobian: Option<f64>,
    pub inverted: usize,
    pub cells: usize,
    pub seconds: f64,
    /// Why the morph failed, when it did.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub error: Option<String>,
}

/// The study of `input` under `motion`.
#[derive(Debug, Clone, Serialize)]
pub struct Study {
    pub input: String,
    pub motion: String,
    pub methods: Vec<String>,
    pub rows: Vec<StudyRow>,
    /// The spec's number the rows sweep (their `extent` is its value), when a
    /// design variable was swept rather than the whole motion scaled.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub sweep: Option<String>,
    /// HTML fragments (each a `<figure>`: a method's mesh at the largest extent)
    /// the page shows beside the charts; made by the caller, as this crate draws
    /// nothing.
    #[serde(skip)]
    pub pictures: Vec<String>,
}

const COLOURS: [&str; 8] = [
    "#1f77b4", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd", "#8c564b", "#e377c2", "#17becf",
];

fn chart(
    study: &Study,
    title: &str,
    from_zero: bool,
    value: &dyn Fn(&StudyRow) -> Option<f64>,
) -> String {
    let (w, h, left, bottom, top, right) = (460.0, 260.0, 52.0, 34.0, 22.0, 12.0);
    let points: Vec<(f64, f64)> = study
        .rows
        .iter()
        .filter_map(|r| value(r).map(|v| (r.extent, v)))
        .collect();
    let mut svg = format!(
        "<svg class=\"chart\" width=\"{w}\" height=\"{h}\" viewBox=\"0 0 {w} {h}\" role=\"img\"><title>{}</title>",
        escape(title)
    );
    svg.push_str(&format!(
        "<text x=\"{left}\" y=\"14\" class=\"t\">{}</text>",
        escape(title)
    ));
    if points.is_empty() {
        svg.push_str("<text x=\"60\" y=\"120\">no values</text></svg>");
        return svg;
    }
    let (mut x0, mut x1) = (f64::INFINITY, f64::NEG_INFINITY);
    let (mut y0, mut y1) = (f64::INFINITY, f64::NEG_INFINITY);
    for &(x, y) in &points {
        x0 = x0.min(x);
        x1 = x1.max(x);
        y0 = y0.min(y);
        y1 = y1.max(y);
    }
    if x1 <= x0 {
        x1 = x0 + 1.0;
    }
    // Counts and times start at zero.
    if from_zero && y0 >= 0.0 {
        y0 = 0.0;
        y1 = y1.max(1.0);
    }
    if y1 <= y0 {
        y1 = y0 + 1.0;
        y0 -= 1.0;
    }
    let pad = 0.05 * (y1 - y0);
    let (y0, y1) = (if from_zero { y0 } else { y0 - pad }, y1 + pad);
    let px = |x: f64| left + (x - x0) / (x1 - x0) * (w - left - right);
    let py = |y: f64| top + (y1 - y) / (y1 - y0) * (h - top - bottom);
    // Axes and ticks.
    svg.push_str(&format!(
        "<line x1=\"{left}\" y1=\"{}\" x2=\"{}\" y2=\"{}\" class=\"axis\"/><line x1=\"{left}\" y1=\"{top}\" x2=\"{left}\" y2=\"{}\" class=\"axis\"/>",
        h - bottom,
        w - right,
        h - bottom,
        h - bottom
    ));
    for k in 0..=4 {
        let f = k as f64 / 4.0;
        let (x, y) = (x0 + f * (x1 - x0), y0 + f * (y1 - y0));
        svg.push_str(&format!(
            "<text x=\"{:.1}\" y=\"{}\" text-anchor=\"middle\">{}</text><text x=\"{}\" y=\"{:.1}\" text-anchor=\"end\">{}</text><line x1=\"{left}\" y1=\"{:.1}\" x2=\"{}\" y2=\"{:.1}\" class=\"grid\"/>",
            px(x),
            h - bottom + 14.0,
            short(x),
            left - 4.0,
            py(y) + 3.0,
            short(y),
            py(y),
            w - right,
            py(y)
        ));
    }
    svg.push_str(&format!(
        "<text x=\"{}\" y=\"{}\" text-anchor=\"middle\">{}</text>",
        0.5 * (left + w - right),
        h - 4.0,
        study
            .sweep
            .as_deref()
            .map_or("deformation extent".to_string(), escape)
    ));
    for (m, method) in study.methods.iter().enumerate() {
        let colour = COLOURS[m % COLOURS.len()];
        let line: Vec<String> = study
            .rows
            .iter()
            .filter(|r| &r.method == method)
            .filter_map(|r| value(r).map(|v| format!("{:.1},{:.1}", px(r.extent), py(v))))
            .collect();
        if line.is_empty() {
            continue;
        }
        svg.push_str(&format!(
            "<polyline points=\"{}\" fill=\"none\" stroke=\"{colour}\" stroke-width=\"2\"><title>{}</title></polyline>",
            line.join(" "),
            escape(method)
        ));
        for p in &line {
            let (x, y) = p.split_once(',').unwrap_or(("0", "0"));
            svg.push_str(&format!(
                "<circle cx=\"{x}\" cy=\"{y}\" r=\"2.5\" fill=\"{colour}\"/>"
            ));
        }
    }
    svg.push_str("</svg>");
    svg
}

fn short(v: f64) -> String {
    if v == 0.0 || (1e-3..1e4).contains(&v.abs()) {
        format!("{}", (v * 1000.0).round() / 1000.0)
    } else {
        format!("{v:.2e}")
    }
}

fn cell(v: Option<f64>) -> String {
    v.map_or("-".into(), |v| format!("{v:.4}"))
}

const STYLE: &str = "body{font-family:system-ui,sans-serif;margin:2em;color:#222}\
table{border-collapse:collapse;margin-top:1em}td,th{border:1px solid #ccc;padding:3px 8px;text-align:right}\
th{background:#f3f3f3}td.m{text-align:left}tr.bad td{background:#fde8e8}.charts,.pictures{display:flex;flex-wrap:wrap;gap:1em}figure{margin:0}figcaption{text-align:center;color:#555;max-width:360px}\
svg.chart text{font-size:10px;fill:#444}svg.chart text.t{font-size:12px;fill:#222}\
svg.chart .axis{stroke:#444}svg.chart .grid{stroke:#eee}.legend span{display:inline-block;margin-right:1.2em}\
.legend i{display:inline-block;width:14px;height:4px;margin-right:4px;vertical-align:middle}";

/// The study as one self-contained HTML page.
pub fn render_study_html(study: &Study) -> String {
    let mut h = String::new();
    h.push_str("<!DOCTYPE html><html lang=\"en\"><head><meta charset=\"utf-8\"><title>meshmorph study</title><style>");
    h.push_str(STYLE);
    h.push_str("</style></head><body><h1>meshmorph study</h1>");
    h.push_str(&format!(
        "<p>{} under {}: {} methods at {} extents.</p><p class=\"legend\">",
        escape(&study.input),
        escape(&study.motion),
        study.methods.len(),
        study.rows.len() / study.methods.len().max(1)
    ));
    for (m, method) in study.methods.iter().enumerate() {
        h.push_str(&format!(
            "<span><i style=\"background:{}\"></i>{}</span>",
            COLOURS[m % COLOURS.len()],
            escape(method)
        ));
    }
    h.push_str("</p><div class=\"charts\">");
    h.push_str(&chart(study, "minimum scaled Jacobian", false, &|r| {
        r.min_scaled_jacobian
    }));
    h.push_str(&chart(study, "mean scaled Jacobian", false, &|r| {
        r.mean_scaled_jacobian
    }));
    h.push_str(&chart(study, "inverted cells", true, &|r| {
        r.error.is_none().then_some(r.inverted as f64)
    }));
    h.push_str(&chart(study, "seconds", true, &|r| {
        r.error.is_none().then_some(r.seconds)
    }));
    h.push_str("</div>");
    if !study.pictures.is_empty() {
        h.push_str("<h2>At the largest extent</h2><div class=\"pictures\">");
        for p in &study.pictures {
            h.push_str(p);
        }
        h.push_str("</div>");
    }
    h.push_str("<table><thead><tr><th>method</th><th>extent</th><th>min scaled Jacobian</th><th>mean scaled Jacobian</th><th>inverted</th><th>cells</th><th>seconds</th><th>error</th></tr></thead><tbody>");
    for r in &study.rows {
        let bad = r.inverted > 0 || r.error.is_some();
        h.push_str(&format!(
            "<tr{}><td class=\"m\">{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{:.3}</td><td class=\"m\">{}</td></tr>",
            if bad { " class=\"bad\"" } else { "" },
            escape(&r.method),
            short(r.extent),
            cell(r.min_scaled_jacobian),
            cell(r.mean_scaled_jacobian),
            r.inverted,
            r.cells,
            r.seconds,
            escape(r.error.as_deref().unwrap_or(""))
        ));
    }
    h.push_str("</tbody></table></body></html>\n");
    h
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_method_is_one_line_with_a_point_per_extent() {
        let row = |method: &str, extent: f64, q: f64| StudyRow {
            method: method.into(),
            extent,
            min_scaled_jacobian: Some(q),
            mean_scaled_jacobian: Some(q + 0.1),
            inverted: 0,
            cells: 10,
            seconds: 0.01,
            error: None,
        };
        let study = Study {
            sweep: None,
            input: "a<b>.vtu".into(),
            motion: "m.toml".into(),
            methods: vec!["rbf".into(), "quaternion".into()],
            rows: vec![
                row("rbf", 0.0, 0.9),
                row("rbf", 0.5, 0.7),
                row("rbf", 1.0, 0.5),
                row("quaternion", 0.0, 0.9),
                row("quaternion", 0.5, 0.6),
                row("quaternion", 1.0, 0.2),
            ],
            pictures: Vec::new(),
        };
        let html = render_study_html(&study);
        // Four charts, two lines each, three points per line.
        assert_eq!(html.matches("<svg").count(), 4);
        assert_eq!(html.matches("<polyline").count(), 8);
        assert_eq!(html.matches("<circle").count(), 24);
        assert_eq!(html.matches("<tr><td").count(), 6);
        assert!(html.contains("a&lt;b&gt;.vtu"));
        // Self-contained: nothing fetched.
        assert!(!html.contains("http"));
    }
}

//! A mesh's quality in numbers people read: per measure the range, mean,
//! percentiles, a histogram, the count outside the acceptable range and the worst
//! cells, plus inverted cells by id. `render_html` turns a set of audits into one
//! self-contained page (inline SVG histograms, a sortable table; no network).
//!
//! Values of `+-VERDICT_DBL_MAX` (Verdict's infinity, e.g. a collinear triangle's
//! aspect ratio) count in min, max, percentiles and the histogram's end bins but not
//! in the mean, which is over finite values; `infinite` says how many there were.
//! Percentiles interpolate linearly between order statistics (numpy's default).

use std::borrow::Cow;
use std::collections::BTreeMap;

use meshmorph_core::Mesh;
use rayon::prelude::*;
use serde::{Deserialize, Deserializer, Serialize};

use crate::{acceptable_range, evaluate, inverted_cells, UnknownMeasure, VERDICT_DBL_MAX};

/// How many bins each histogram has.
pub const HISTOGRAM_BINS: usize = 20;
/// How many of the worst cells each measure lists.
pub const WORST_CELLS: usize = 10;

#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Histogram {
    /// `HISTOGRAM_BINS + 1` bin edges over the finite values' range.
    #[serde(deserialize_with = "numbers_of")]
    pub edges: Vec<f64>,
    pub counts: Vec<usize>,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct WorstCell {
    pub id: u64,
    #[serde(deserialize_with = "number_of")]
    pub value: f64,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct MetricStats {
    /// Cells the measure is defined for.
    pub cells: usize,
    pub min: Option<f64>,
    pub max: Option<f64>,
    pub mean: Option<f64>,
    pub p01: Option<f64>,
    pub p50: Option<f64>,
    pub p99: Option<f64>,
    /// Cells whose value is `+-1e30` (Verdict's infinity).
    pub infinite: usize,
    /// Cells outside the acceptable range of their shape; `None` when no cell's
    /// shape has one for this measure.
    pub outside_acceptable: Option<usize>,
    /// The acceptable range `[lo, hi]` when every measured cell's shape has the same
    /// one (`None` when they differ or none has one).
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        deserialize_with = "range_of"
    )]
    pub acceptable: Option<[f64; 2]>,
    pub histogram: Histogram,
    /// Whether a higher value is a worse cell (so `worst` lists the highest).
    pub higher_is_worse: bool,
    pub worst: Vec<WorstCell>,
}

/// A mesh's audit: its cells, its inverted cells and its statistics per measure.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct MeshAudit {
    pub points: usize,
    pub cells: BTreeMap<String, usize>,
    pub inverted: usize,
    /// Element ids of the inverted cells when the mesh has element ids, else their
    /// 0-based cell indices (see `ids`).
    pub inverted_ids: Vec<u64>,
    /// `"element"` or `"index"`: what the ids in this audit are.
    #[serde(deserialize_with = "ids_of")]
    pub ids: Cow<'static, str>,
    pub metrics: BTreeMap<String, MetricStats>,
}

/// Measures where a higher value is a worse cell; for the rest a lower one is.
const HIGHER_IS_WORSE: &[&str] = &[
    "aspect_frobenius",
    "aspect_gamma",
    "aspect_ratio",
    "cell_aspect_ratio",
    "condition",
    "edge_ratio",
    "equiangle_skew",
    "equiangle_skewness",
    "equivolume_skew",
    "equivolume_skewness",
    "face_pyramids",
    "face_skewness",
    "max_angle",
    "max_aspect_frobenius",
    "max_edge_ratio",
    "mean_aspect_frobenius",
    "med_aspect_frobenius",
    "non_orthogonality",
    "oddy",
    "radius_ratio",
    "skew",
    "squish_index",
    "taper",
];

pub fn higher_is_worse(name: &str) -> bool {
    HIGHER_IS_WORSE.contains(&name)
}

/// The value at fraction `q` of the sorted values, interpolated linearly.
#[cfg(test)]
fn percentile(sorted: &[f64], q: f64) -> Option<f64> {
    if sorted.is_empty() {
        return None;
    }
    let x = q * (sorted.len() - 1) as f64;
    let i = x.floor() as usize;
    let j = (i + 1).min(sorted.len() - 1);
    Some(sorted[i] + (x - i as f64) * (sorted[j] - sorted[i]))
}

/// Percentiles of unsorted values by selection (no full sort): each is the order
/// statistic at `q (n - 1)` interpolated with the next, as numpy's default does.
fn percentiles(values: &mut [f64], qs: &[f64]) -> Vec<Option<f64>> {
    let n = values.len();
    qs.iter()
        .map(|q| {
            if n == 0 {
                return None;
            }
            let x = q * (n - 1) as f64;
            let i = x.floor() as usize;
            let (_, at, right) = values.select_nth_unstable_by(i, f64::total_cmp);
            let lo = *at;
            let hi = right.iter().copied().fold(f64::INFINITY, f64::min);
            let hi = if i + 1 < n { hi } else { lo };
            Some(lo + (x - i as f64) * (hi - lo))
        })
        .collect()
}

fn histogram(values: &[f64], lo: f64, hi: f64) -> Histogram {
    let width = if hi > lo {
        (hi - lo) / HISTOGRAM_BINS as f64
    } else {
        0.0
    };
    let edges: Vec<f64> = (0..=HISTOGRAM_BINS)
        .map(|k| {
            if k == HISTOGRAM_BINS {
                hi
            } else {
                lo + width * k as f64
            }
        })
        .collect();
    let mut counts = vec![0; HISTOGRAM_BINS];
    for v in values {
        let k = if width == 0.0 {
            0
        } else {
            (((v - lo) / width).floor().max(0.0) as usize).min(HISTOGRAM_BINS - 1)
        };
        counts[k] += 1;
    }
    Histogram { edges, counts }
}

/// Statistics of one measure's per-cell values (NaN = not defined for that cell),
/// in a few linear passes: percentiles by selection, the worst cells by a running
/// top ten.
pub fn metric_stats(
    name: &str,
    values: &[f64],
    ids: &[u64],
    acceptable: impl Fn(usize) -> Option<(f64, f64)>,
) -> MetricStats {
    let higher = higher_is_worse(name);
    let mut defined: Vec<f64> = Vec::with_capacity(values.len());
    let mut outside = None::<usize>;
    // The one acceptable range of the measured cells, if they share one.
    let mut range: Option<Option<(f64, f64)>> = None;
    let (mut sum, mut finite) = (0.0, 0usize);
    let (mut flo, mut fhi) = (f64::INFINITY, f64::NEG_INFINITY);
    // The worst cells so far, worst first.
    let mut worst: Vec<(f64, u64)> = Vec::with_capacity(WORST_CELLS + 1);
    let worse = |a: f64, b: f64| if higher { a > b } else { a < b };
    for (i, (&v, &id)) in values.iter().zip(ids).enumerate() {
        if v.is_nan() {
            continue;
        }
        defined.push(v);
        if v.abs() < VERDICT_DBL_MAX {
            sum += v;
            finite += 1;
            flo = flo.min(v);
            fhi = fhi.max(v);
        }
        let r = acceptable(i);
        range = match range {
            None => Some(r),
            Some(old) if old == r => Some(old),
            Some(_) => Some(None),
        };
        if let Some((lo, hi)) = r {
            let n = outside.get_or_insert(0);
            if v < lo || v > hi {
                *n += 1;
            }
        }
        if worst.len() < WORST_CELLS || worse(v, worst[worst.len() - 1].0) {
            let at = worst.partition_point(|w| !worse(v, w.0));
            worst.insert(at, (v, id));
            worst.truncate(WORST_CELLS);
        }
    }
    let (min, max) = defined
        .iter()
        .fold((None::<f64>, None::<f64>), |(a, b), &v| {
            (
                Some(a.map_or(v, |a| a.min(v))),
                Some(b.map_or(v, |b| b.max(v))),
            )
        });
    let (lo, hi) = if finite > 0 { (flo, fhi) } else { (0.0, 0.0) };
    let histogram = histogram(&defined, lo, hi);
    let p = percentiles(&mut defined, &[0.01, 0.5, 0.99]);
    MetricStats {
        cells: defined.len(),
        min,
        max,
        mean: (finite > 0).then(|| sum / finite as f64),
        p01: p[0],
        p50: p[1],
        p99: p[2],
        infinite: defined.len() - finite,
        outside_acceptable: outside,
        acceptable: range.flatten().map(|(lo, hi)| [lo, hi]),
        histogram,
        higher_is_worse: higher,
        worst: worst
            .into_iter()
            .map(|(value, id)| WorstCell { id, value })
            .collect(),
    }
}

/// A pass/fail threshold on a measure: `scaled_jacobian<0.2` fails a mesh with
/// any cell below 0.2.
#[derive(Debug, Clone, PartialEq)]
pub struct Threshold {
    pub measure: String,
    pub op: Comparison,
    pub value: f64,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Comparison {
    Less,
    LessOrEqual,
    Greater,
    GreaterOrEqual,
}

impl std::fmt::Display for Threshold {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let op = match self.op {
            Comparison::Less => "<",
            Comparison::LessOrEqual => "<=",
            Comparison::Greater => ">",
            Comparison::GreaterOrEqual => ">=",
        };
        write!(f, "{}{op}{}", self.measure, self.value)
    }
}

impl std::str::FromStr for Threshold {
    type Err = String;

    /// `NAME<VALUE`, `NAME<=VALUE`, `NAME>VALUE` or `NAME>=VALUE`.
    fn from_str(s: &str) -> Result<Self, String> {
        let at = s
            .find(['<', '>'])
            .ok_or_else(|| format!("{s:?}: expected MEASURE<VALUE or MEASURE>VALUE"))?;
        let (name, rest) = s.split_at(at);
        let (op, number) = if let Some(r) = rest.strip_prefix("<=") {
            (Comparison::LessOrEqual, r)
        } else if let Some(r) = rest.strip_prefix(">=") {
            (Comparison::GreaterOrEqual, r)
        } else if let Some(r) = rest.strip_prefix('<') {
            (Comparison::Less, r)
        } else {
            (Comparison::Greater, &rest[1..])
        };
        let name = name.trim();
        if !crate::all_names().contains(&name) {
            return Err(format!("{s:?}: {}", UnknownMeasure(name.to_string())));
        }
        let value = number
            .trim()
            .parse::<f64>()
            .map_err(|e| format!("{s:?}: {number:?} is not a number ({e})"))?;
        Ok(Threshold {
            measure: name.to_string(),
            op,
            value,
        })
    }
}

impl Threshold {
    /// Whether one value breaks the threshold (NaN, an undefined value, never does).
    pub fn breaks(&self, v: f64) -> bool {
        match self.op {
            Comparison::Less => v < self.value,
            Comparison::LessOrEqual => v <= self.value,
            Comparison::Greater => v > self.value,
            Comparison::GreaterOrEqual => v >= self.value,
        }
    }
}

/// Audits a mesh for the given measures (`"all"` for every one).
pub fn audit_mesh(mesh: &Mesh, measures: &[&str]) -> Result<MeshAudit, UnknownMeasure> {
    Ok(audit_mesh_against(mesh, measures, &[])?.0)
}

/// Which cells an audit measures. A volume mesh often carries its boundary faces
/// too (Gmsh's surface elements, a deck's shells): their statistics must not mix
/// with the cells', or a hexahedral mesh's `aspect_ratio` (a measure hexahedra do
/// not have) would be its boundary quads'.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum CellScope {
    /// Only the cells of the mesh's highest dimension.
    #[default]
    Volume,
    /// Those, and the lower-dimension cells reported apart, each measure as
    /// `NAME:boundary`.
    All,
}

/// The suffix of a measure's statistics over the lower-dimension cells.
pub const BOUNDARY_SUFFIX: &str = ":boundary";

/// Audits a mesh and counts, for each threshold, the cells that break it (the
/// thresholds' measures are computed whether or not `measures` lists them). Only the
/// cells of the mesh's highest dimension are measured (see [`CellScope`]).
pub fn audit_mesh_against(
    mesh: &Mesh,
    measures: &[&str],
    thresholds: &[Threshold],
) -> Result<(MeshAudit, Vec<usize>), UnknownMeasure> {
    audit_mesh_scoped(mesh, measures, thresholds, CellScope::Volume)
}

/// [`audit_mesh_against`] over the cells `scope` names.
pub fn audit_mesh_scoped(
    mesh: &Mesh,
    measures: &[&str],
    thresholds: &[Threshold],
    scope: CellScope,
) -> Result<(MeshAudit, Vec<usize>), UnknownMeasure> {
    let mut names: Vec<&str> = measures.to_vec();
    names.extend(thresholds.iter().map(|t| t.measure.as_str()));
    let all = evaluate(mesh, &names)?;
    let dims: Vec<u8> = mesh
        .cells()
        .iter()
        .flat_map(|b| std::iter::repeat_n(b.cell_type().dimension(), b.len()))
        .collect();
    let top = dims.iter().copied().max().unwrap_or(0);
    // The cells of the top dimension keep their values; the others are NaN (not
    // measured) there, and measured apart with `scope = All`.
    let split = |values: &[f64], keep_top: bool| -> Vec<f64> {
        values
            .iter()
            .zip(&dims)
            .map(|(v, d)| {
                if (*d == top) == keep_top {
                    *v
                } else {
                    f64::NAN
                }
            })
            .collect()
    };
    let mut evaluated: Vec<(String, Vec<f64>)> = Vec::with_capacity(all.len());
    for (name, values) in &all {
        evaluated.push((name.clone(), split(values, true)));
        let lower = split(values, false);
        if scope == CellScope::All && lower.iter().any(|v| !v.is_nan()) {
            evaluated.push((format!("{name}{BOUNDARY_SUFFIX}"), lower));
        }
    }
    let broken: Vec<usize> = thresholds
        .iter()
        .map(|t| {
            evaluated
                .iter()
                .find(|(n, _)| *n == t.measure)
                .map_or(0, |(_, v)| v.iter().filter(|x| t.breaks(**x)).count())
        })
        .collect();
    let (ids, kind): (Vec<u64>, &'static str) = match mesh.element_ids() {
        Some(ids) => (ids, "element"),
        None => ((0..mesh.cell_count() as u64).collect(), "index"),
    };
    let types: Vec<meshmorph_core::CellType> = mesh
        .cells()
        .iter()
        .flat_map(|b| std::iter::repeat_n(b.cell_type(), b.len()))
        .collect();
    let dim = mesh.dimension();
    let inverted_flags = inverted_cells(mesh);
    let inverted_ids: Vec<u64> = inverted_flags
        .iter()
        .zip(&ids)
        .filter(|(f, _)| **f)
        .map(|(_, id)| *id)
        .collect();
    let metrics = evaluated
        .par_iter()
        .map(|(name, values)| {
            let measure = name.strip_suffix(BOUNDARY_SUFFIX).unwrap_or(name);
            let stats = metric_stats(measure, values, &ids, |i| {
                acceptable_range(measure, types[i], dim)
            });
            (name.clone(), stats)
        })
        .collect();
    let audit = MeshAudit {
        points: mesh.points().len(),
        cells: mesh
            .cell_counts()
            .into_iter()
            .map(|(t, n)| (t.name().to_string(), n))
            .collect(),
        inverted: inverted_ids.len(),
        inverted_ids,
        ids: kind.into(),
        metrics,
    };
    Ok((audit, broken))
}

/// One file's line in a report.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct FileReport {
    pub path: String,
    /// `"ok"`, `"failed"` (a check failed) or `"error"` (the file could not be read).
    #[serde(deserialize_with = "status_of")]
    pub status: Cow<'static, str>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub error: Option<String>,
    /// The checks this file failed, as text (`inverted cells: 3`, `scaled_jacobian < 0.2: 12 cells`).
    pub failed_checks: Vec<String>,
    /// What its reader let pass (a deck without ENDDATA).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub warnings: Vec<String>,
    #[serde(flatten)]
    pub audit: Option<MeshAudit>,
    /// An HTML fragment (a `<figure>` with the file's picture) the HTML report
    /// shows with the file; made by the caller, as this crate draws nothing.
    #[serde(skip)]
    pub picture: Option<String>,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct ReportSummary {
    pub files: usize,
    pub ok: usize,
    pub failed: usize,
    pub error: usize,
    pub cells: usize,
    pub inverted: usize,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Report {
    pub files: Vec<FileReport>,
    pub summary: ReportSummary,
    /// Which share of a sharded audit this report is (absent from a whole one).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub shard: Option<ShardPart>,
}

/// A sharded audit's part: shard `index` (from 1) of `count`, over a list of
/// `of` inputs, its files at `positions` in that list (for the merge to put them
/// back in the whole audit's order).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ShardPart {
    pub index: usize,
    pub count: usize,
    pub of: usize,
    pub positions: Vec<usize>,
}

// JSON writes a non-finite number as null, and the statuses and id kinds are
// fixed words: the readers below take them back so that a report read from its
// JSON writes the same JSON again.

fn one_of<'de, D: Deserializer<'de>>(
    d: D,
    words: &'static [&'static str],
) -> Result<Cow<'static, str>, D::Error> {
    let text = String::deserialize(d)?;
    words
        .iter()
        .find(|w| **w == text)
        .map(|w| Cow::Borrowed(*w))
        .ok_or_else(|| serde::de::Error::unknown_variant(&text, words))
}

fn status_of<'de, D: Deserializer<'de>>(d: D) -> Result<Cow<'static, str>, D::Error> {
    one_of(d, &["ok", "failed", "error"])
}

fn ids_of<'de, D: Deserializer<'de>>(d: D) -> Result<Cow<'static, str>, D::Error> {
    one_of(d, &["element", "index"])
}

fn number_of<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::NAN))
}

fn numbers_of<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<f64>, D::Error> {
    Ok(Vec::<Option<f64>>::deserialize(d)?
        .into_iter()
        .map(|x| x.unwrap_or(f64::NAN))
        .collect())
}

/// An acceptable range, its unbounded ends (null) infinite.
fn range_of<'de, D: Deserializer<'de>>(d: D) -> Result<Option<[f64; 2]>, D::Error> {
    Ok(Option::<[Option<f64>; 2]>::deserialize(d)?
        .map(|[lo, hi]| [lo.unwrap_or(f64::NEG_INFINITY), hi.unwrap_or(f64::INFINITY)]))
}

impl Report {
    pub fn new(files: Vec<FileReport>) -> Report {
        let count = |s: &str| files.iter().filter(|f| f.status == s).count();
        let summary = ReportSummary {
            files: files.len(),
            ok: count("ok"),
            failed: count("failed"),
            error: count("error"),
            cells: files
                .iter()
                .filter_map(|f| f.audit.as_ref())
                .map(|a| a.cells.values().sum::<usize>())
                .sum(),
            inverted: files
                .iter()
                .filter_map(|f| f.audit.as_ref())
                .map(|a| a.inverted)
                .sum(),
        };
        Report {
            files,
            summary,
            shard: None,
        }
    }
}

pub(crate) use meshmorph_core::markup::xml_escape as escape;

/// A statistic with four significant digits, in the text and the HTML alike
/// (`0.0016` stays `0.001600`, not `0.0016` in one and `1.6e-3` in the other, and a
/// volume of 6.5e-9 is not `0.0000`).
pub fn number(v: Option<f64>) -> String {
    match v {
        None => "-".into(),
        Some(v) if v.abs() >= VERDICT_DBL_MAX => if v > 0.0 { "inf" } else { "-inf" }.into(),
        Some(0.0) => "0".into(),
        Some(v) if v.abs() < 1e-3 || v.abs() >= 1e5 => format!("{v:.3e}"),
        Some(v) => {
            let decimals = (3 - v.abs().log10().floor() as i32).clamp(0, 6) as usize;
            format!("{v:.decimals$}")
        }
    }
}

/// A histogram as an inline SVG bar chart.
fn svg_histogram(h: &Histogram) -> String {
    let (w, height) = (200.0, 48.0);
    let top = h.counts.iter().copied().max().unwrap_or(0).max(1) as f64;
    let bw = w / h.counts.len().max(1) as f64;
    let mut s = format!(
        "<svg class=\"hist\" width=\"{w}\" height=\"{}\" viewBox=\"0 0 {w} {}\" role=\"img\"><title>{} .. {}</title>",
        height + 12.0,
        height + 12.0,
        number(h.edges.first().copied()),
        number(h.edges.last().copied())
    );
    for (k, c) in h.counts.iter().enumerate() {
        let bh = height * *c as f64 / top;
        s.push_str(&format!(
            "<rect x=\"{:.1}\" y=\"{:.1}\" width=\"{:.1}\" height=\"{bh:.1}\"><title>{}: {c}</title></rect>",
            k as f64 * bw,
            height - bh,
            (bw - 1.0).max(0.5),
            number(h.edges.get(k).copied()),
        ));
    }
    s.push_str(&format!(
        "<text x=\"0\" y=\"{}\">{}</text><text x=\"{w}\" y=\"{}\" text-anchor=\"end\">{}</text></svg>",
        height + 11.0,
        number(h.edges.first().copied()),
        height + 11.0,
        number(h.edges.last().copied())
    ));
    s
}

const STYLE: &str = "body{font-family:system-ui,sans-serif;margin:2em;color:#222}\
table{border-collapse:collapse;margin:1em 0}th,td{border:1px solid #ccc;padding:3px 8px;text-align:right}\
th{background:#eee;cursor:pointer}td.l,th.l{text-align:left}.ok{color:#176b1c}.failed{color:#b35c00}\
.error{color:#b00020}tr.outside td{background:#fff4e0}tr.failed td{background:#fde3e3}\
svg.hist rect{fill:#4a78b5}svg.hist text{font-size:9px;fill:#555}\
section{border-top:2px solid #ddd;margin-top:2em}figure{margin:1em 0}figcaption{color:#555}";

const SCRIPT: &str = "document.querySelectorAll('table.sortable').forEach(function(t){\
t.querySelectorAll('th').forEach(function(th,i){th.addEventListener('click',function(){\
var rows=Array.prototype.slice.call(t.tBodies[0].rows);var asc=th.dataset.asc!=='1';th.dataset.asc=asc?'1':'0';\
rows.sort(function(a,b){var x=a.cells[i].dataset.v||a.cells[i].textContent,y=b.cells[i].dataset.v||b.cells[i].textContent;\
var nx=parseFloat(x),ny=parseFloat(y);var c=(isNaN(nx)||isNaN(ny))?x.localeCompare(y):nx-ny;return asc?c:-c;});\
rows.forEach(function(r){t.tBodies[0].appendChild(r);});});});t.dataset.ready='1';});";

/// The report as one self-contained HTML page.
pub fn render_html(report: &Report) -> String {
    let s = &report.summary;
    let mut h = String::new();
    h.push_str("<!DOCTYPE html><html lang=\"en\"><head><meta charset=\"utf-8\"><title>meshmorph audit</title><style>");
    h.push_str(STYLE);
    h.push_str("</style></head><body><h1>meshmorph audit</h1>");
    h.push_str(&format!(
        "<p id=\"summary\">{} files: {} ok, {} failed, {} unreadable; {} cells, {} inverted.</p>",
        s.files, s.ok, s.failed, s.error, s.cells, s.inverted
    ));
    h.push_str("<table id=\"files\" class=\"sortable\"><thead><tr><th class=\"l\">file</th><th class=\"l\">status</th><th>cells</th><th>inverted</th><th class=\"l\">checks failed</th></tr></thead><tbody>");
    for (k, f) in report.files.iter().enumerate() {
        let cells = f.audit.as_ref().map(|a| a.cells.values().sum::<usize>());
        let inverted = f.audit.as_ref().map(|a| a.inverted);
        let note = match &f.error {
            Some(e) => e.clone(),
            None => f.failed_checks.join("; "),
        };
        h.push_str(&format!(
            "<tr><td class=\"l\">{}</td><td class=\"l {}\">{}</td><td>{}</td><td>{}</td><td class=\"l\">{}</td></tr>",
            if f.audit.is_some() {
                format!("<a href=\"#file{k}\">{}</a>", escape(&f.path))
            } else {
                escape(&f.path)
            },
            f.status,
            f.status,
            cells.map_or("-".into(), |c| c.to_string()),
            inverted.map_or("-".into(), |c| c.to_string()),
            escape(&note)
        ));
    }
    h.push_str("</tbody></table>");
    for (k, f) in report.files.iter().enumerate() {
        let Some(a) = &f.audit else { continue };
        h.push_str(&format!(
            "<section id=\"file{k}\"><h2>{}</h2><p>{} points; {}; ids are {}.</p>",
            escape(&f.path),
            a.points,
            a.cells
                .iter()
                .map(|(t, n)| format!("{n} {t}"))
                .collect::<Vec<_>>()
                .join(", "),
            if a.ids == "element" {
                "element ids"
            } else {
                "0-based cell indices"
            }
        ));
        if let Some(p) = &f.picture {
            h.push_str(p);
        }
        if a.inverted > 0 {
            let shown: Vec<String> = a.inverted_ids.iter().take(50).map(u64::to_string).collect();
            h.push_str(&format!(
                "<p class=\"failed\">{} inverted cells: {}{}</p>",
                a.inverted,
                shown.join(", "),
                if a.inverted > 50 { ", ..." } else { "" }
            ));
        }
        h.push_str("<table class=\"sortable metrics\"><thead><tr><th class=\"l\">measure</th><th>cells</th><th>min</th><th>p01</th><th>p50</th><th>mean</th><th>p99</th><th>max</th><th class=\"l\">acceptable</th><th>outside acceptable</th><th class=\"l\">histogram</th><th class=\"l\">extreme cells (id: value)</th></tr></thead><tbody>");
        for (name, m) in &a.metrics {
            if m.cells == 0 {
                continue;
            }
            let worst: Vec<String> = m
                .worst
                .iter()
                .map(|w| format!("{}: {}", w.id, number(Some(w.value))))
                .collect();
            // "worst" only for cells outside the acceptable range; within it they
            // are merely the lowest (or highest) of an acceptable mesh.
            let outside = m.outside_acceptable.is_some_and(|n| n > 0);
            let failing = f
                .failed_checks
                .iter()
                .any(|c| c.split([' ', '<', '>', '=']).next() == Some(name.as_str()));
            let label = match (outside || failing, m.higher_is_worse) {
                (true, _) => "worst",
                (false, true) => "highest",
                (false, false) => "lowest",
            };
            let class = if failing {
                " class=\"failed\""
            } else if outside {
                " class=\"outside\""
            } else {
                ""
            };
            let range = m.acceptable.map_or("-".to_string(), |[lo, hi]| {
                format!("[{}, {}]", number(Some(lo)), number(Some(hi))).replace("inf", "\u{221e}")
            });
            let num = |v: Option<f64>| {
                format!(
                    "<td data-v=\"{}\">{}</td>",
                    v.map_or(String::new(), |x| x.to_string()),
                    number(v)
                )
            };
            h.push_str(&format!(
                "<tr{class}><td class=\"l\">{}</td><td>{}</td>{}{}{}{}{}{}<td class=\"l\">{}</td><td>{}</td><td class=\"l\">{}</td><td class=\"l\">{label}: {}</td></tr>",
                escape(name),
                m.cells,
                num(m.min),
                num(m.p01),
                num(m.p50),
                num(m.mean),
                num(m.p99),
                num(m.max),
                escape(&range),
                m.outside_acceptable.map_or("-".into(), |n| n.to_string()),
                svg_histogram(&m.histogram),
                escape(&worst.join(", "))
            ));
        }
        h.push_str("</tbody></table></section>");
    }
    h.push_str("<script>");
    h.push_str(SCRIPT);
    h.push_str("</script></body></html>\n");
    h
}

#[cfg(test)]
mod number_tests {
    #[test]
    fn statistics_keep_four_significant_digits() {
        let n = |v: f64| super::number(Some(v));
        assert_eq!(n(1.50094), "1.501");
        assert_eq!(n(51.4969), "51.50");
        assert_eq!(n(0.0016), "0.001600");
        assert_eq!(n(6.5e-9), "6.500e-9");
        assert_eq!(n(0.0), "0");
        assert_eq!(n(-0.2345), "-0.2345");
        assert_eq!(n(123456.0), "1.235e5");
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn thresholds_parse_and_compare() {
        let t: Threshold = "scaled_jacobian<0.2".parse().expect("threshold");
        assert_eq!(t.op, Comparison::Less);
        assert!(t.breaks(0.1) && !t.breaks(0.2) && !t.breaks(f64::NAN));
        let t: Threshold = "aspect_ratio >= 10".parse().expect("threshold");
        assert_eq!((t.op, t.value), (Comparison::GreaterOrEqual, 10.0));
        assert!("warp<1".parse::<Threshold>().is_err());
        assert!("skew=1".parse::<Threshold>().is_err());
        assert!("skew<x".parse::<Threshold>().is_err());
    }

    #[test]
    fn percentiles_interpolate_like_numpy() {
        let v: Vec<f64> = (0..=10).map(f64::from).collect();
        assert_eq!(percentile(&v, 0.5), Some(5.0));
        assert!((percentile(&v, 0.01).unwrap_or(f64::NAN) - 0.1).abs() < 1e-12);
        assert!((percentile(&v, 0.99).unwrap_or(f64::NAN) - 9.9).abs() < 1e-12);
        // Selection gives what sorting gives, on shuffled values.
        let mut shuffled: Vec<f64> = (0..1000)
            .map(|k| ((k * 7919) % 1000) as f64 * 0.5)
            .collect();
        let mut sorted = shuffled.clone();
        sorted.sort_by(f64::total_cmp);
        let qs = [0.0, 0.01, 0.5, 0.99, 1.0];
        let by_selection = percentiles(&mut shuffled, &qs);
        for (q, p) in qs.iter().zip(by_selection) {
            assert_eq!(p, percentile(&sorted, *q), "q = {q}");
        }
    }

    #[test]
    fn stats_count_outside_and_list_the_worst() {
        let values = [0.9, 0.1, f64::NAN, 0.6, -0.2];
        let ids = [10, 11, 12, 13, 14];
        let s = metric_stats("scaled_jacobian", &values, &ids, |_| Some((0.5, 1.0)));
        assert_eq!(s.cells, 4);
        assert_eq!(s.outside_acceptable, Some(2));
        assert_eq!(s.min, Some(-0.2));
        assert_eq!(s.worst.first().map(|w| w.id), Some(14));
        assert_eq!(s.histogram.counts.iter().sum::<usize>(), 4);
        let a = metric_stats("aspect_ratio", &[1.0, 5.0, 1e30], &[1, 2, 3], |_| None);
        assert_eq!(a.worst.first().map(|w| w.id), Some(3));
        assert_eq!(a.infinite, 1);
        assert_eq!(a.mean, Some(3.0));
        assert_eq!(a.outside_acceptable, None);
    }
}

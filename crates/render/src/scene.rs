//! From a mesh to flat, shaded, depth-ordered polygons on a page.
//!
//! Orthographic projection onto the plane normal to the view direction; each face
//! is one polygon, shaded by Lambert's cosine law with the light at the eye
//! (`0.3 + 0.7 |n.d|`, n by Newell's method so a warped quad gets its mean normal).
//! Faces of 3D cells facing away are culled (the boundary is closed and outward);
//! shells are drawn from both sides. Order is the painter's algorithm on face
//! centroids, far to near (Newell, Newell and Sancha 1972, without the splitting
//! step): exact for the convex faces of a closed surface seen in orthographic
//! projection except where faces of different depth overlap in a cycle, which a
//! mesh's boundary makes rare and small.

use std::fmt;
use std::str::FromStr;

use meshmorph_core::surface::boundary_faces_where;
use meshmorph_core::Mesh;

use crate::colour::{value_range, ColourMap, Rgb};
use crate::RenderError;

/// Where the eye is.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum View {
    /// Along the normal of a flat mesh, else [`View::Iso`].
    #[default]
    Auto,
    /// From the `+axis` side (or `-axis` when `negative`), z up (y up for z).
    Axis { axis: usize, negative: bool },
    /// Azimuth 45 degrees, elevation 30, z up.
    Iso,
    /// Azimuth from +x towards +y and elevation above the xy plane, in degrees.
    Angles { azimuth: f64, elevation: f64 },
}

impl FromStr for View {
    type Err = String;
    fn from_str(s: &str) -> Result<View, String> {
        let t = s.trim().to_ascii_lowercase();
        let axis = |a: &str| ["x", "y", "z"].iter().position(|n| *n == a);
        if t == "auto" {
            return Ok(View::Auto);
        }
        if t == "iso" {
            return Ok(View::Iso);
        }
        if let Some(a) = axis(t.trim_start_matches('+')) {
            return Ok(View::Axis {
                axis: a,
                negative: false,
            });
        }
        if let Some(a) = t.strip_prefix('-').and_then(axis) {
            return Ok(View::Axis {
                axis: a,
                negative: true,
            });
        }
        if let Some((az, el)) = t.split_once(',') {
            if let (Ok(azimuth), Ok(elevation)) = (az.trim().parse(), el.trim().parse()) {
                if f64::is_finite(azimuth) && f64::is_finite(elevation) {
                    return Ok(View::Angles { azimuth, elevation });
                }
            }
        }
        Err(format!(
            "view '{s}' is not x, y, z (or -x, -y, -z), iso, auto or \"azimuth,elevation\" in degrees"
        ))
    }
}

/// A plane that cuts the mesh: cells whose centre lies on the kept side are drawn
/// whole (a crinkle clip, so no cell is cut and every drawn cell is a real one).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Clip {
    pub axis: usize,
    pub value: f64,
    /// Keep cells with centre coordinate at or below `value` (else at or above).
    pub keep_below: bool,
}

impl FromStr for Clip {
    type Err = String;
    /// `x=0.5` keeps x <= 0.5 (the cut face seen from +x); `x<0.5`, `x>0.5` say
    /// which side.
    fn from_str(s: &str) -> Result<Clip, String> {
        let t = s.trim().to_ascii_lowercase();
        let bad =
            || format!("clip '{s}' is not AXIS=VALUE, AXIS<VALUE or AXIS>VALUE (AXIS x, y or z)");
        let at = t.find(['=', '<', '>']).ok_or_else(bad)?;
        let axis = ["x", "y", "z"]
            .iter()
            .position(|n| *n == t[..at].trim())
            .ok_or_else(bad)?;
        let value: f64 = t[at + 1..].trim().parse().map_err(|_| bad())?;
        if !value.is_finite() {
            return Err(bad());
        }
        Ok(Clip {
            axis,
            value,
            keep_below: &t[at..at + 1] != ">",
        })
    }
}

impl fmt::Display for Clip {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let side = if self.keep_below { '<' } else { '>' };
        write!(f, "{}{side}{}", ["x", "y", "z"][self.axis], self.value)
    }
}

/// What the faces are coloured by.
#[derive(Debug, Clone, PartialEq, Default)]
pub enum Colouring {
    /// One plain colour.
    #[default]
    Plain,
    /// One value per cell (over all blocks in order), labelled on the colour bar.
    Cells { label: String, values: Vec<f64> },
    /// One value per point; a face takes its corners' mean (flat, as SVG has no
    /// per-vertex colour).
    Points { label: String, values: Vec<f64> },
}

impl Colouring {
    /// The value a face or line of `cell` on `nodes` is drawn with: the cell's, or
    /// its nodes' mean (NaN for a plain picture).
    fn value(&self, cell: usize, nodes: &[usize]) -> f64 {
        match self {
            Colouring::Plain => f64::NAN,
            Colouring::Cells { values, .. } => values[cell],
            Colouring::Points { values, .. } => {
                nodes.iter().map(|&i| values[i]).sum::<f64>() / nodes.len() as f64
            }
        }
    }
}

/// How the picture is made.
#[derive(Debug, Clone, PartialEq)]
pub struct Options {
    pub width: u32,
    pub height: u32,
    pub view: View,
    pub edges: bool,
    pub title: Option<String>,
    pub colour_map: ColourMap,
    pub clip: Option<Clip>,
    /// The colour bar's range; None spans the field. Two pictures to be compared
    /// (before and after a morph) share one.
    pub range: Option<(f64, f64)>,
    /// A box (least and greatest corner) the picture's frame holds besides what is
    /// drawn: two pictures to be compared share one, so they share a scale.
    pub extent: Option<[[f64; 3]; 2]>,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            width: 800,
            height: 600,
            view: View::Auto,
            edges: false,
            title: None,
            colour_map: ColourMap::default(),
            clip: None,
            range: None,
            extent: None,
        }
    }
}

/// One filled polygon or stroked line on the page, in pixels, y down.
#[derive(Debug, Clone, PartialEq)]
pub struct Shape {
    pub points: Vec<[f32; 2]>,
    /// None for a line (a 1D cell).
    pub fill: Option<Rgb>,
    pub stroke: Option<(Rgb, f32)>,
}

/// The colour bar: the map, its range and what it shows.
#[derive(Debug, Clone, PartialEq)]
pub struct ColourBar {
    pub label: String,
    pub range: (f64, f64),
    pub map: ColourMap,
}

/// A picture ready to be written as SVG or PNG.
#[derive(Debug, Clone, PartialEq)]
pub struct Picture {
    pub width: u32,
    pub height: u32,
    pub shapes: Vec<Shape>,
    pub bar: Option<ColourBar>,
    pub title: Option<String>,
    /// Marked cells with at least one face drawn, and marked cells in all.
    pub marked_drawn: usize,
    pub marked: usize,
}

/// Pixels kept free around the drawing, beside the bar and above under a title.
const MARGIN: f64 = 12.0;
const BAR_SPACE: f64 = 110.0;
const TITLE_SPACE: f64 = 30.0;
/// The most pixels a side may have: a picture is for looking at.
const MAX_SIDE: u32 = 16384;

/// The picture of `mesh` coloured by `colouring`, with the cells in `marked`
/// (indices over all blocks) outlined in red.
pub fn draw(
    mesh: &Mesh,
    colouring: &Colouring,
    marked: &[usize],
    options: &Options,
) -> Result<Picture, RenderError> {
    let (w, h) = (options.width, options.height);
    if !(16..=MAX_SIDE).contains(&w) || !(16..=MAX_SIDE).contains(&h) {
        return Err(RenderError::Size {
            width: w,
            height: h,
            max: MAX_SIDE,
        });
    }
    let cells = mesh.cell_count();
    let points = mesh.points();
    let expected = match colouring {
        Colouring::Plain => None,
        Colouring::Cells { label, values } => Some((label, values.len(), cells, "cells")),
        Colouring::Points { label, values } => Some((label, values.len(), points.len(), "points")),
    };
    if let Some((label, got, want, of)) = expected {
        if got != want {
            return Err(RenderError::FieldLength {
                label: label.clone(),
                got,
                want,
                of,
            });
        }
    }
    let (right, up, toward) = camera(mesh, options.view);

    let keep: Option<Vec<bool>> = options.clip.map(|c| clip_mask(mesh, c));
    let mut faces = boundary_faces_where(mesh, |c| keep.as_ref().is_none_or(|k| k[c]));
    let mut lines: Vec<(Vec<usize>, usize)> = Vec::new();
    let mut first = 0;
    for b in mesh.cells() {
        if b.cell_type().dimension() == 1 {
            let corners = b.cell_type().corner_count().unwrap_or(2);
            for (c, cell) in b.iter().enumerate() {
                if keep.as_ref().is_none_or(|k| k[first + c]) {
                    lines.push((cell[..corners.min(cell.len())].to_vec(), first + c));
                }
            }
        }
        first += b.len();
    }
    faces.retain(|f| f.nodes.len() >= 3);
    if faces.is_empty() && lines.is_empty() {
        return Err(RenderError::NothingToDraw);
    }

    // Fit what is drawn into the page beside the bar and under the title.
    let project = |p: &[f64; 3]| (dot(p, &right), dot(p, &up), dot(p, &toward));
    let mut lo = [f64::INFINITY; 2];
    let mut hi = [f64::NEG_INFINITY; 2];
    let used = faces
        .iter()
        .flat_map(|f| f.nodes.iter())
        .chain(lines.iter().flat_map(|l| l.0.iter()));
    for &i in used {
        let (x, y, _) = project(&points[i]);
        if x.is_finite() && y.is_finite() {
            lo = [lo[0].min(x), lo[1].min(y)];
            hi = [hi[0].max(x), hi[1].max(y)];
        }
    }
    if lo[0] > hi[0] {
        return Err(RenderError::NothingToDraw);
    }
    if let Some([a, b]) = options.extent {
        for k in 0..8 {
            let corner = [
                if k & 1 == 0 { a[0] } else { b[0] },
                if k & 2 == 0 { a[1] } else { b[1] },
                if k & 4 == 0 { a[2] } else { b[2] },
            ];
            let (x, y, _) = project(&corner);
            if x.is_finite() && y.is_finite() {
                lo = [lo[0].min(x), lo[1].min(y)];
                hi = [hi[0].max(x), hi[1].max(y)];
            }
        }
    }
    let coloured = !matches!(colouring, Colouring::Plain);
    let left = MARGIN;
    let top = MARGIN
        + if options.title.is_some() {
            TITLE_SPACE
        } else {
            0.0
        };
    let avail_w = f64::from(w) - MARGIN - left - if coloured { BAR_SPACE } else { 0.0 };
    let avail_h = f64::from(h) - MARGIN - top;
    if avail_w < 4.0 || avail_h < 4.0 {
        return Err(RenderError::Size {
            width: w,
            height: h,
            max: MAX_SIDE,
        });
    }
    let span = [(hi[0] - lo[0]).max(1e-300), (hi[1] - lo[1]).max(1e-300)];
    let scale = (avail_w / span[0]).min(avail_h / span[1]);
    let offset = [
        left + (avail_w - span[0] * scale) / 2.0,
        top + (avail_h - span[1] * scale) / 2.0,
    ];
    let to_page = |x: f64, y: f64| {
        [
            (offset[0] + (x - lo[0]) * scale) as f32,
            (offset[1] + (hi[1] - y) * scale) as f32,
        ]
    };

    let range = match colouring {
        Colouring::Plain => None,
        Colouring::Cells { values, .. } | Colouring::Points { values, .. } => {
            value_range(values, options.range)
        }
    };
    let colour_of = |v: f64| match range {
        Some((a, b)) if v.is_finite() => options.colour_map.at((v - a) / (b - a)),
        _ => Rgb::PLAIN,
    };
    let mut is_marked = vec![false; cells];
    for &c in marked.iter().filter(|&&c| c < cells) {
        is_marked[c] = true;
    }
    let mut marked_seen = vec![false; cells];

    // (depth, shape) pairs, sorted far to near.
    let mut shapes: Vec<(f64, Shape)> = Vec::with_capacity(faces.len() + lines.len());
    for f in &faces {
        let xyz: Vec<[f64; 3]> = f.nodes.iter().map(|&i| points[i]).collect();
        let n = newell_normal(&xyz);
        let len = dot(&n, &n).sqrt();
        let facing = if len > 0.0 {
            dot(&n, &toward) / len
        } else {
            1.0
        };
        // Away from the eye, or edge on (no area to fill). A marked cell is
        // drawn whichever way it faces: an inverted cell's faces point inward.
        if f.of_volume && facing < 1e-9 && !(is_marked[f.cell] && facing.abs() >= 1e-9) {
            continue;
        }
        let value = colouring.value(f.cell, &f.nodes);
        let base = if coloured {
            colour_of(value)
        } else {
            Rgb::PLAIN
        };
        let fill = base.shaded(0.3 + 0.7 * facing.abs());
        let mut depth = 0.0;
        let mut page = Vec::with_capacity(xyz.len());
        for p in &xyz {
            let (x, y, z) = project(p);
            depth += z;
            page.push(to_page(x, y));
        }
        let stroke = if is_marked[f.cell] {
            marked_seen[f.cell] = true;
            Some((Rgb::MARK, 2.0))
        } else if options.edges {
            Some((Rgb::EDGE, 0.6))
        } else {
            None
        };
        shapes.push((
            depth / xyz.len() as f64,
            Shape {
                points: page,
                fill: Some(fill),
                stroke,
            },
        ));
    }
    for (nodes, cell) in &lines {
        let value = colouring.value(*cell, nodes);
        let colour = if is_marked[*cell] {
            marked_seen[*cell] = true;
            Rgb::MARK
        } else if coloured {
            colour_of(value)
        } else {
            Rgb::EDGE
        };
        let mut depth = 0.0;
        let page: Vec<[f32; 2]> = nodes
            .iter()
            .map(|&i| {
                let (x, y, z) = project(&points[i]);
                depth += z;
                to_page(x, y)
            })
            .collect();
        shapes.push((
            // Lines sit on the faces they lie on.
            depth / nodes.len() as f64 + 1e-9 * span[0].max(span[1]),
            Shape {
                points: page,
                fill: None,
                stroke: Some((colour, 2.0)),
            },
        ));
    }
    shapes.sort_by(|a, b| a.0.total_cmp(&b.0));
    let shapes = shapes
        .into_iter()
        .filter(|(_, s)| {
            s.points
                .iter()
                .all(|p| p[0].is_finite() && p[1].is_finite())
        })
        .map(|(_, s)| s)
        .collect();

    let bar = match (colouring, range) {
        (Colouring::Cells { label, .. } | Colouring::Points { label, .. }, Some(range)) => {
            Some(ColourBar {
                label: label.clone(),
                range,
                map: options.colour_map,
            })
        }
        _ => None,
    };
    Ok(Picture {
        width: w,
        height: h,
        shapes,
        bar,
        title: options.title.clone(),
        marked_drawn: marked_seen.iter().filter(|&&s| s).count(),
        marked: is_marked.iter().filter(|&&m| m).count(),
    })
}

impl View {
    /// The view `Auto` stands for on this mesh (others as they are): two pictures
    /// of one mesh before and after a morph resolve it once and share it.
    pub fn resolved(self, mesh: &Mesh) -> View {
        match self {
            View::Auto => flat_axis(mesh).map_or(View::Iso, |axis| View::Axis {
                axis,
                negative: false,
            }),
            v => v,
        }
    }
}

/// The page's right and up directions and the direction toward the eye, unit
/// vectors forming a right-handed frame (right x up = toward).
pub(crate) fn camera(mesh: &Mesh, view: View) -> ([f64; 3], [f64; 3], [f64; 3]) {
    let (toward, up) = match view.resolved(mesh) {
        View::Axis { axis, negative } => {
            let mut d = [0.0; 3];
            d[axis] = if negative { -1.0 } else { 1.0 };
            let up = if axis == 2 {
                [0.0, 1.0, 0.0]
            } else {
                [0.0, 0.0, 1.0]
            };
            (d, up)
        }
        View::Angles { azimuth, elevation } => (angles(azimuth, elevation), [0.0, 0.0, 1.0]),
        View::Iso | View::Auto => (angles(45.0, 30.0), [0.0, 0.0, 1.0]),
    };
    let mut right = cross(&up, &toward);
    if dot(&right, &right) < 1e-12 {
        // Looking straight down z: y up on the page.
        right = cross(&[0.0, 1.0, 0.0], &toward);
    }
    let right = unit(right);
    let up = cross(&toward, &right);
    (right, unit(up), toward)
}

fn angles(azimuth: f64, elevation: f64) -> [f64; 3] {
    let (a, e) = (azimuth.to_radians(), elevation.to_radians());
    [e.cos() * a.cos(), e.cos() * a.sin(), e.sin()]
}

/// The axis a mesh is flat along, if its extent along one axis is nil.
fn flat_axis(mesh: &Mesh) -> Option<usize> {
    let [lo, hi] = mesh.bounds()?;
    let extent = [hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]];
    let largest = extent.iter().copied().fold(0.0, f64::max);
    (0..3).rev().find(|&a| extent[a] <= 1e-12 * largest)
}

/// Which cells a clip keeps, by their corner nodes' mean.
fn clip_mask(mesh: &Mesh, clip: Clip) -> Vec<bool> {
    let points = mesh.points();
    let mut keep = Vec::with_capacity(mesh.cell_count());
    for b in mesh.cells() {
        let corners = b.cell_type().corner_count().unwrap_or(usize::MAX);
        for cell in b.iter() {
            let centre = corner_mean(points, &cell[..corners.min(cell.len())])[clip.axis];
            keep.push(if clip.keep_below {
                centre <= clip.value
            } else {
                centre >= clip.value
            });
        }
    }
    keep
}

/// The mean of a cell's corner points (summed, then divided: a clip through a
/// cell's centre keeps that cell).
pub(crate) fn corner_mean(points: &[[f64; 3]], corners: &[usize]) -> [f64; 3] {
    let mut c = [0.0; 3];
    for &n in corners {
        for (c, p) in c.iter_mut().zip(points[n]) {
            *c += p;
        }
    }
    c.map(|v| v / corners.len().max(1) as f64)
}

impl Clip {
    /// A clip across the axis the eye looks along most (for `view` of `mesh`),
    /// through `at(axis)`, keeping the side away from the eye: the cut face is then
    /// seen square on.
    pub(crate) fn facing_eye(mesh: &Mesh, view: View, at: impl FnOnce(usize) -> f64) -> Clip {
        let toward = camera(mesh, view).2;
        let axis = (0..3)
            .max_by(|&a, &b| toward[a].abs().total_cmp(&toward[b].abs()))
            .unwrap_or(0);
        Clip {
            axis,
            value: at(axis),
            keep_below: toward[axis] > 0.0,
        }
    }
}

fn newell_normal(p: &[[f64; 3]]) -> [f64; 3] {
    let mut n = [0.0; 3];
    for (i, a) in p.iter().enumerate() {
        let b = &p[(i + 1) % p.len()];
        n[0] += (a[1] - b[1]) * (a[2] + b[2]);
        n[1] += (a[2] - b[2]) * (a[0] + b[0]);
        n[2] += (a[0] - b[0]) * (a[1] + b[1]);
    }
    n
}

fn dot(a: &[f64; 3], b: &[f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn cross(a: &[f64; 3], b: &[f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

fn unit(v: [f64; 3]) -> [f64; 3] {
    let l = dot(&v, &v).sqrt();
    if l > 0.0 {
        [v[0] / l, v[1] / l, v[2] / l]
    } else {
        v
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn views_parse() {
        assert_eq!(
            "-y".parse::<View>(),
            Ok(View::Axis {
                axis: 1,
                negative: true
            })
        );
        assert_eq!(
            "30, 20".parse::<View>(),
            Ok(View::Angles {
                azimuth: 30.0,
                elevation: 20.0
            })
        );
        assert!("top".parse::<View>().is_err());
        assert!("nan,1".parse::<View>().is_err());
    }

    #[test]
    fn clips_parse() {
        let c: Clip = "x=0.5".parse().expect("clip");
        assert_eq!((c.axis, c.value, c.keep_below), (0, 0.5, true));
        let c: Clip = "z > -1".parse().expect("clip");
        assert_eq!((c.axis, c.value, c.keep_below), (2, -1.0, false));
        assert!("w=1".parse::<Clip>().is_err());
        assert!("x=inf".parse::<Clip>().is_err());
    }

    #[test]
    fn frames_are_right_handed() {
        let mesh = Mesh::try_new(meshmorph_core::MeshParts::default()).expect("empty mesh");
        for view in [
            View::Iso,
            View::Axis {
                axis: 0,
                negative: true,
            },
            View::Axis {
                axis: 2,
                negative: false,
            },
            View::Angles {
                azimuth: 10.0,
                elevation: 90.0,
            },
        ] {
            let (r, u, t) = camera(&mesh, view);
            let c = cross(&r, &u);
            for k in 0..3 {
                assert!((c[k] - t[k]).abs() < 1e-12, "{view:?}");
            }
        }
        // From +z: x right, y up.
        let (r, u, _) = camera(
            &mesh,
            View::Axis {
                axis: 2,
                negative: false,
            },
        );
        assert_eq!((r, u), ([1.0, 0.0, 0.0], [0.0, 1.0, 0.0]));
    }
}

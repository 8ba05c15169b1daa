//! The catalogue: every measure VTK 9.7's vtkMeshQuality offers, per cell shape,
//! under VTK's names, with the ranges Verdict and VTK publish.
//!
//! Ranges are `(low, high)` with `f64::INFINITY` for Verdict's `DBL_MAX`. Where
//! VTK (pyvista's `CellQualityInfo`) gives no acceptable range, the Verdict manual's
//! is used; the skewness measures take ANSYS's spectrum (above 0.94 is "bad"), which
//! is stated for this same definition. Where none of these gives a range the
//! measure has none (`None`): audits then report no "outside acceptable" count for
//! it rather than an invented one.

use meshmorph_core::CellType;

use crate::geom::V;
use crate::{hex, pyramid, quad, tet, tri, wedge};

/// The cell shapes Verdict measures. Quadratic cells are measured on their corners.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Shape {
    Triangle,
    Quad,
    Tetra,
    Pyramid,
    Wedge,
    Hexahedron,
}

impl Shape {
    pub const ALL: [Shape; 6] = [
        Shape::Triangle,
        Shape::Quad,
        Shape::Tetra,
        Shape::Pyramid,
        Shape::Wedge,
        Shape::Hexahedron,
    ];

    pub fn of(t: CellType) -> Option<Shape> {
        Some(match t {
            CellType::Triangle | CellType::Triangle6 => Shape::Triangle,
            CellType::Quad | CellType::Quad8 | CellType::Quad9 => Shape::Quad,
            CellType::Tetra | CellType::Tetra10 => Shape::Tetra,
            CellType::Pyramid | CellType::Pyramid13 => Shape::Pyramid,
            CellType::Wedge | CellType::Wedge15 | CellType::Wedge18 => Shape::Wedge,
            CellType::Hexahedron | CellType::Hexahedron20 | CellType::Hexahedron27 => {
                Shape::Hexahedron
            }
            _ => return None,
        })
    }

    /// How many corner nodes the measures read.
    pub fn corners(self) -> usize {
        match self {
            Shape::Triangle => 3,
            Shape::Quad | Shape::Tetra => 4,
            Shape::Pyramid => 5,
            Shape::Wedge => 6,
            Shape::Hexahedron => 8,
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            Shape::Triangle => "triangle",
            Shape::Quad => "quad",
            Shape::Tetra => "tetra",
            Shape::Pyramid => "pyramid",
            Shape::Wedge => "wedge",
            Shape::Hexahedron => "hexahedron",
        }
    }

    /// What the relative-size measures of this shape take for a mean size: the
    /// determinant of Verdict's weight matrix scaled to it, computed once per mesh.
    pub(crate) fn reference_size(self, mean: f64) -> f64 {
        match self {
            Shape::Triangle => tri::reference_size(mean),
            Shape::Tetra => tet::reference_size(mean),
            Shape::Hexahedron => hex::reference_size(mean),
            Shape::Quad | Shape::Pyramid | Shape::Wedge => mean,
        }
    }

    /// The size every "relative size" measure compares against: area (2D) or
    /// volume (3D), as VTK averages it over the mesh's cells of this shape.
    pub fn size(self, p: &[V]) -> f64 {
        match self {
            Shape::Triangle => tri::area(p),
            Shape::Quad => quad::area(p),
            Shape::Tetra => tet::volume(p),
            Shape::Pyramid => pyramid::volume(p),
            Shape::Wedge => wedge::volume(p),
            Shape::Hexahedron => hex::volume(p),
        }
    }
}

#[derive(Clone, Copy)]
pub(crate) enum Eval {
    Plain(fn(&[V]) -> f64),
    /// Needs the mean size of the mesh's cells of the same shape.
    Sized(fn(&[V], f64) -> f64),
}

/// A measure over a run of cells: `(points, connectivity, nodes per cell, out,
/// mean size)`, one value per cell into `out`. Each is the measure's own loop, so
/// the measure is inlined into it rather than called per cell.
pub(crate) type Fill = fn(&[V], &[usize], usize, &mut [f64], f64);

/// The cells' corner points gathered on the stack, the measure applied to each.
#[inline(always)]
pub(crate) fn fill<const N: usize>(
    points: &[V],
    connectivity: &[usize],
    stride: usize,
    out: &mut [f64],
    f: impl Fn(&[V; N]) -> f64,
) {
    for (o, nodes) in out.iter_mut().zip(connectivity.chunks_exact(stride)) {
        let mut p = [[0.0; 3]; N];
        for (q, &k) in p.iter_mut().zip(&nodes[..N]) {
            *q = points[k];
        }
        *o = f(&p);
    }
}

/// One measure of one shape.
#[derive(Clone, Copy)]
pub struct Measure {
    pub name: &'static str,
    pub shape: Shape,
    /// Values a good cell has.
    pub acceptable: Option<(f64, f64)>,
    /// Values a valid cell has.
    pub normal: Option<(f64, f64)>,
    pub(crate) eval: Eval,
    pub(crate) fill: Fill,
}

impl std::fmt::Debug for Measure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Measure")
            .field("name", &self.name)
            .field("shape", &self.shape)
            .field("acceptable", &self.acceptable)
            .field("normal", &self.normal)
            .finish()
    }
}

impl Measure {
    /// Whether the value depends on the mesh's mean cell size.
    pub fn needs_size(&self) -> bool {
        matches!(self.eval, Eval::Sized(_))
    }

    /// The measure of one cell, `p` its corner points, `mean_size` the mean area or
    /// volume of the mesh's cells of this shape (ignored unless `needs_size`).
    pub fn value(&self, p: &[V], mean_size: f64) -> f64 {
        match self.eval {
            Eval::Plain(f) => f(p),
            Eval::Sized(f) => f(p, self.shape.reference_size(mean_size)),
        }
    }

    /// The measure of a run of cells of one block: `connectivity` holds `stride`
    /// node ids per cell (the corners first), `out` receives one value per cell.
    pub fn fill(
        &self,
        points: &[V],
        connectivity: &[usize],
        stride: usize,
        out: &mut [f64],
        mean_size: f64,
    ) {
        let reference = self.shape.reference_size(mean_size);
        (self.fill)(points, connectivity, stride, out, reference)
    }

    /// Whether `v` lies in the acceptable range (`None` when there is none).
    pub fn is_acceptable(&self, v: f64) -> Option<bool> {
        self.acceptable.map(|(lo, hi)| v >= lo && v <= hi)
    }
}

const INF: f64 = f64::INFINITY;

macro_rules! corners {
    (Triangle) => {
        3
    };
    (Quad) => {
        4
    };
    (Tetra) => {
        4
    };
    (Pyramid) => {
        5
    };
    (Wedge) => {
        6
    };
    (Hexahedron) => {
        8
    };
}

macro_rules! m {
    ($shape:ident, $name:literal, $f:expr, $acc:expr, $normal:expr) => {
        Measure {
            name: $name,
            shape: Shape::$shape,
            acceptable: $acc,
            normal: $normal,
            eval: Eval::Plain($f),
            fill: |points, conn, stride, out, _| {
                fill::<{ corners!($shape) }>(points, conn, stride, out, |p| $f(p))
            },
        }
    };
    ($shape:ident, $name:literal, sized $f:expr, $acc:expr, $normal:expr) => {
        Measure {
            name: $name,
            shape: Shape::$shape,
            acceptable: $acc,
            normal: $normal,
            eval: Eval::Sized($f),
            fill: |points, conn, stride, out, size| {
                fill::<{ corners!($shape) }>(points, conn, stride, out, |p| $f(p, size))
            },
        }
    };
}

fn r(lo: f64, hi: f64) -> Option<(f64, f64)> {
    Some((lo, hi))
}

const R33: f64 = 0.577_350_269_189_625_8;

/// Every measure, grouped by shape in VTK's order.
pub fn all() -> &'static [Measure] {
    use std::sync::OnceLock;
    static ALL: OnceLock<Vec<Measure>> = OnceLock::new();
    ALL.get_or_init(|| {
        let tet_angle = (1.0f64 / 3.0).acos().to_degrees();
        vec![
            m!(Triangle, "area", tri::area, r(0.0, INF), r(0.0, INF)),
            m!(Triangle, "aspect_frobenius", tri::aspect_frobenius, r(1.0, 1.3), r(1.0, INF)),
            m!(Triangle, "aspect_ratio", tri::aspect_ratio, r(1.0, 1.3), r(1.0, INF)),
            m!(Triangle, "condition", tri::condition, r(1.0, 1.3), r(1.0, INF)),
            m!(Triangle, "distortion", tri::distortion, r(0.5, 1.0), r(0.0, 1.0)),
            m!(Triangle, "edge_ratio", tri::edge_ratio, r(1.0, 1.3), r(1.0, INF)),
            m!(Triangle, "equiangle_skew", tri::equiangle_skew, r(0.0, 0.94), r(0.0, 1.0)),
            m!(Triangle, "max_angle", tri::max_angle, r(60.0, 90.0), r(60.0, 180.0)),
            m!(Triangle, "min_angle", tri::min_angle, r(30.0, 60.0), r(0.0, 60.0)),
            m!(Triangle, "normalized_inradius", tri::normalized_inradius, r(0.5, 1.0), r(0.0, 1.0)),
            m!(Triangle, "radius_ratio", tri::radius_ratio, r(1.0, 3.0), r(1.0, INF)),
            m!(Triangle, "relative_size_squared", sized tri::relative_size_squared, r(0.25, 1.0), r(0.0, 1.0)),
            m!(Triangle, "scaled_jacobian", tri::scaled_jacobian, r(0.5, 2.0 * R33), r(-2.0 * R33, 2.0 * R33)),
            m!(Triangle, "shape", tri::shape, r(0.25, 1.0), r(0.0, 1.0)),
            m!(Triangle, "shape_and_size", sized tri::shape_and_size, r(0.25, 1.0), r(0.0, 1.0)),
            m!(Quad, "area", quad::area, r(0.0, INF), r(0.0, INF)),
            m!(Quad, "aspect_ratio", quad::aspect_ratio, r(1.0, 1.3), r(1.0, INF)),
            m!(Quad, "condition", quad::condition, r(1.0, 4.0), r(1.0, INF)),
            m!(Quad, "distortion", quad::distortion, r(0.5, 1.0), r(0.0, 1.0)),
            m!(Quad, "edge_ratio", quad::edge_ratio, r(1.0, 1.3), r(1.0, INF)),
            m!(Quad, "equiangle_skew", quad::equiangle_skew, r(0.0, 0.94), r(0.0, 1.0)),
            m!(Quad, "jacobian", quad::jacobian, r(0.0, INF), r(0.0, INF)),
            m!(Quad, "max_angle", quad::max_angle, r(90.0, 135.0), r(90.0, 360.0)),
            m!(Quad, "max_aspect_frobenius", quad::max_aspect_frobenius, r(1.0, 1.3), r(1.0, INF)),
            m!(Quad, "max_edge_ratio", quad::max_edge_ratio, r(1.0, 1.3), r(1.0, INF)),
            m!(Quad, "med_aspect_frobenius", quad::med_aspect_frobenius, r(1.0, 1.3), r(1.0, INF)),
            m!(Quad, "min_angle", quad::min_angle, r(45.0, 90.0), r(0.0, 90.0)),
            m!(Quad, "oddy", quad::oddy, r(0.0, 0.5), r(0.0, INF)),
            m!(Quad, "radius_ratio", quad::radius_ratio, r(1.0, 1.3), r(1.0, INF)),
            m!(Quad, "relative_size_squared", sized quad::relative_size_squared, r(0.3, 1.0), r(0.0, 1.0)),
            m!(Quad, "scaled_jacobian", quad::scaled_jacobian, r(0.3, 1.0), r(-1.0, 1.0)),
            m!(Quad, "shape", quad::shape, r(0.3, 1.0), r(0.0, 1.0)),
            m!(Quad, "shape_and_size", sized quad::shape_and_size, r(0.2, 1.0), r(0.0, 1.0)),
            m!(Quad, "shear", quad::shear, r(0.3, 1.0), r(0.0, 1.0)),
            m!(Quad, "shear_and_size", sized quad::shear_and_size, r(0.2, 1.0), r(0.0, 1.0)),
            m!(Quad, "skew", quad::skew, r(0.0, 0.5), r(0.0, 1.0)),
            m!(Quad, "stretch", quad::stretch, r(0.25, 1.0), r(0.0, 1.0)),
            m!(Quad, "taper", quad::taper, r(0.0, 0.7), r(0.0, INF)),
            m!(Quad, "warpage", quad::warpage, r(0.3, 1.0), r(-1.0, 1.0)),
            m!(Tetra, "aspect_frobenius", tet::aspect_frobenius, r(1.0, 1.3), r(1.0, INF)),
            m!(Tetra, "aspect_gamma", tet::aspect_gamma, r(1.0, 3.0), r(1.0, INF)),
            m!(Tetra, "aspect_ratio", tet::aspect_ratio, r(1.0, 3.0), r(1.0, INF)),
            m!(Tetra, "collapse_ratio", tet::collapse_ratio, r(0.1, INF), r(0.0, INF)),
            m!(Tetra, "condition", tet::condition, r(1.0, 3.0), r(1.0, INF)),
            m!(Tetra, "distortion", tet::distortion, r(0.5, 1.0), r(0.0, 1.0)),
            m!(Tetra, "edge_ratio", tet::edge_ratio, r(1.0, 3.0), r(1.0, INF)),
            m!(Tetra, "equiangle_skew", tet::equiangle_skew, r(0.0, 0.94), r(0.0, 1.0)),
            m!(Tetra, "equivolume_skew", tet::equivolume_skew, r(0.0, 0.94), r(0.0, 1.0)),
            m!(Tetra, "inradius", tet::inradius, r(0.0, INF), r(0.0, INF)),
            m!(Tetra, "jacobian", tet::jacobian, r(0.0, INF), r(0.0, INF)),
            m!(Tetra, "mean_ratio", tet::mean_ratio, r(0.3, 1.0), r(0.0, 1.0)),
            m!(Tetra, "min_angle", tet::min_angle, r(40.0, tet_angle), r(0.0, tet_angle)),
            m!(Tetra, "normalized_inradius", tet::normalized_inradius, r(0.5, 1.0), r(0.0, 1.0)),
            m!(Tetra, "radius_ratio", tet::radius_ratio, r(1.0, 3.0), r(1.0, INF)),
            m!(Tetra, "relative_size_squared", sized tet::relative_size_squared, r(0.3, 1.0), r(0.0, 1.0)),
            m!(Tetra, "scaled_jacobian", tet::scaled_jacobian, r(0.5, 1.0), r(-1.0, 1.0)),
            m!(Tetra, "shape", tet::shape, r(0.3, 1.0), r(0.0, 1.0)),
            m!(Tetra, "shape_and_size", sized tet::shape_and_size, r(0.2, 1.0), r(0.0, 1.0)),
            m!(Tetra, "squish_index", tet::squish_index, None, r(0.0, 1.0)),
            m!(Tetra, "volume", tet::volume, r(0.0, INF), r(-INF, INF)),
            m!(Pyramid, "equiangle_skew", pyramid::equiangle_skew, r(0.0, 0.94), r(0.0, 1.0)),
            m!(Pyramid, "jacobian", pyramid::jacobian, r(0.0, INF), r(0.0, INF)),
            m!(Pyramid, "scaled_jacobian", pyramid::scaled_jacobian, r(0.5, 1.0), r(-1.0, 1.0)),
            m!(Pyramid, "shape", pyramid::shape, r(0.3, 1.0), r(0.0, 1.0)),
            m!(Pyramid, "volume", pyramid::volume, r(0.0, INF), r(-INF, INF)),
            m!(Wedge, "condition", wedge::condition, r(1.0, 3.0), r(1.0, INF)),
            m!(Wedge, "distortion", wedge::distortion, r(0.5, 1.0), r(0.0, 1.0)),
            m!(Wedge, "edge_ratio", wedge::edge_ratio, None, r(1.0, INF)),
            m!(Wedge, "equiangle_skew", wedge::equiangle_skew, r(0.0, 0.94), r(0.0, 1.0)),
            m!(Wedge, "jacobian", wedge::jacobian, r(0.0, INF), r(0.0, INF)),
            m!(Wedge, "max_aspect_frobenius", wedge::max_aspect_frobenius, None, r(1.0, INF)),
            m!(Wedge, "max_stretch", wedge::max_stretch, None, r(0.0, INF)),
            m!(Wedge, "mean_aspect_frobenius", wedge::mean_aspect_frobenius, None, r(1.0, INF)),
            m!(Wedge, "scaled_jacobian", wedge::scaled_jacobian, r(0.5, 1.0), r(-1.0, 1.0)),
            m!(Wedge, "shape", wedge::shape, r(0.3, 1.0), r(0.0, 1.0)),
            m!(Wedge, "volume", wedge::volume, r(0.0, INF), r(-INF, INF)),
            m!(Hexahedron, "condition", hex::condition, r(1.0, 8.0), r(1.0, INF)),
            m!(Hexahedron, "diagonal", hex::diagonal, r(0.65, 1.0), r(0.0, 1.0)),
            m!(Hexahedron, "dimension", hex::dimension, r(0.0, INF), r(0.0, INF)),
            m!(Hexahedron, "distortion", hex::distortion, r(0.5, 1.0), r(0.0, 1.0)),
            m!(Hexahedron, "edge_ratio", hex::edge_ratio, None, r(1.0, INF)),
            m!(Hexahedron, "equiangle_skew", hex::equiangle_skew, r(0.0, 0.94), r(0.0, 1.0)),
            m!(Hexahedron, "jacobian", hex::jacobian, r(0.0, INF), r(0.0, INF)),
            m!(Hexahedron, "max_aspect_frobenius", hex::max_aspect_frobenius, r(1.0, 3.0), r(1.0, INF)),
            m!(Hexahedron, "max_edge_ratio", hex::max_edge_ratio, r(1.0, 1.3), r(1.0, INF)),
            m!(Hexahedron, "med_aspect_frobenius", hex::med_aspect_frobenius, r(1.0, 3.0), r(1.0, INF)),
            m!(Hexahedron, "nodal_jacobian_ratio", hex::nodal_jacobian_ratio, None, r(-INF, 1.0)),
            m!(Hexahedron, "oddy", hex::oddy, r(0.0, 0.5), r(0.0, INF)),
            m!(Hexahedron, "relative_size_squared", sized hex::relative_size_squared, r(0.5, 1.0), r(0.0, 1.0)),
            m!(Hexahedron, "scaled_jacobian", hex::scaled_jacobian, r(0.5, 1.0), r(-1.0, 1.0)),
            m!(Hexahedron, "shape", hex::shape, r(0.3, 1.0), r(0.0, 1.0)),
            m!(Hexahedron, "shape_and_size", sized hex::shape_and_size, r(0.2, 1.0), r(0.0, 1.0)),
            m!(Hexahedron, "shear", hex::shear, r(0.3, 1.0), r(0.0, 1.0)),
            m!(Hexahedron, "shear_and_size", sized hex::shear_and_size, r(0.2, 1.0), r(0.0, 1.0)),
            m!(Hexahedron, "skew", hex::skew, r(0.0, 0.5), r(0.0, 1.0)),
            m!(Hexahedron, "stretch", hex::stretch, r(0.25, 1.0), r(0.0, 1.0)),
            m!(Hexahedron, "taper", hex::taper, r(0.0, 0.5), r(0.0, INF)),
            m!(Hexahedron, "volume", hex::volume, r(0.0, INF), r(0.0, INF)),
        ]
    })
}

/// The measure `name` for `shape`, if VTK defines one.
pub fn find(shape: Shape, name: &str) -> Option<&'static Measure> {
    all().iter().find(|m| m.shape == shape && m.name == name)
}

/// Every distinct measure name, sorted.
pub fn names() -> Vec<&'static str> {
    let mut n: Vec<&'static str> = all().iter().map(|m| m.name).collect();
    n.sort_unstable();
    n.dedup();
    n
}

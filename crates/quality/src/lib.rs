//! # meshmorph-quality
//!
//! Cell quality with Verdict's definitions (the library behind VTK's
//! `vtkMeshQuality`). This first part has what morphing reports: the scaled
//! Jacobian of every linear cell type and inverted-cell detection. The full metric
//! set, the CFD checks and the audit reports are issue 4's.
//!
//! # Formula
//! ```text
//! corner Jacobian at node i:  J_i = e1 . (e2 x e3), e_k the edges leaving node i in
//!                             the cell's right-handed order
//! scaled Jacobian:            min_i J_i / (|e1| |e2| |e3|)        (hexahedron: also
//!                             the centre's principal axes)
//! tetrahedron:                sqrt(2) J / max over corners of the edge-length product
//! pyramid:                    the least tetrahedron value of 0124, 0234, 0134, 1234,
//!                             times sqrt(2), folded above 1, 0 when one is inverted
//! triangle:                   (2 / sqrt 3) |e1 x e2| / max over corners of |e1||e2|
//! quadrilateral:              min over corners of (e1 x e2) . n / (|e1||e2|), n the
//!                             unit normal at the centre
//! ```
//! A cell is inverted when a corner Jacobian is not positive (3D cells), or when a
//! 2D cell's orientation is opposite to the mesh's majority orientation.
//!
//! # References
//! C. J. Stimpson, C. D. Ernst, P. Knupp, P. P. Pebay, D. Thompson, "The Verdict
//! Geometric Quality Library", Sandia report SAND2007-1751 (2007).

use meshmorph_core::{CellType, Mesh};
use rayon::prelude::*;

type V = [f64; 3];

fn sub(a: V, b: V) -> V {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn add(a: V, b: V) -> V {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

fn dot(a: V, b: V) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn cross(a: V, b: V) -> V {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

fn len(a: V) -> f64 {
    dot(a, a).sqrt()
}

fn det(a: V, b: V, c: V) -> f64 {
    dot(a, cross(b, c))
}

/// Verdict's stand-in for infinity.
pub const VERDICT_DBL_MAX: f64 = 1.0e30;

/// For each corner of a 3D type: the corner and its three neighbours, right-handed.
fn corners(t: CellType) -> &'static [[usize; 4]] {
    match t {
        CellType::Tetra | CellType::Tetra10 => {
            &[[0, 1, 2, 3], [1, 2, 0, 3], [2, 0, 1, 3], [3, 2, 1, 0]]
        }
        CellType::Hexahedron | CellType::Hexahedron20 | CellType::Hexahedron27 => &[
            [0, 1, 3, 4],
            [1, 2, 0, 5],
            [2, 3, 1, 6],
            [3, 0, 2, 7],
            [4, 7, 5, 0],
            [5, 4, 6, 1],
            [6, 5, 7, 2],
            [7, 6, 4, 3],
        ],
        CellType::Wedge | CellType::Wedge15 => &[
            [0, 1, 2, 3],
            [1, 2, 0, 4],
            [2, 0, 1, 5],
            [3, 5, 4, 0],
            [4, 3, 5, 1],
            [5, 4, 3, 2],
        ],
        CellType::Pyramid | CellType::Pyramid13 => {
            &[[0, 1, 3, 4], [1, 2, 0, 4], [2, 3, 1, 4], [3, 0, 2, 4]]
        }
        _ => &[],
    }
}

/// The scaled Jacobian of one cell (`nodes` in VTK order), as Verdict defines it for
/// its type; `None` for types it does not cover (lines, polygons, polyhedra).
pub fn scaled_jacobian(t: CellType, points: &[V], nodes: &[usize]) -> Option<f64> {
    let p = |i: usize| points[nodes[i]];
    match t {
        CellType::Triangle | CellType::Triangle6 => {
            let (a, b, c) = (p(0), p(1), p(2));
            let (e0, e1, e2) = (sub(b, a), sub(c, b), sub(a, c));
            let j = len(cross(e0, sub(c, a)));
            let (l0, l1, l2) = (len(e0), len(e1), len(e2));
            let m = (l0 * l2).max(l0 * l1).max(l1 * l2);
            if m == 0.0 {
                return Some(0.0);
            }
            Some((j * 2.0 / 3f64.sqrt() / m).clamp(-VERDICT_DBL_MAX, VERDICT_DBL_MAX))
        }
        CellType::Quad | CellType::Quad8 | CellType::Quad9 => {
            let q = [p(0), p(1), p(2), p(3)];
            let n = cross(
                add(sub(q[1], q[0]), sub(q[2], q[3])),
                add(sub(q[3], q[0]), sub(q[2], q[1])),
            );
            let nl = len(n);
            if nl == 0.0 {
                return Some(0.0);
            }
            let n = [n[0] / nl, n[1] / nl, n[2] / nl];
            let mut best = f64::INFINITY;
            for i in 0..4 {
                let e1 = sub(q[(i + 1) % 4], q[i]);
                let e2 = sub(q[(i + 3) % 4], q[i]);
                let l = len(e1) * len(e2);
                if l == 0.0 {
                    return Some(0.0);
                }
                best = best.min(dot(cross(e1, e2), n) / l);
            }
            Some(best)
        }
        CellType::Tetra | CellType::Tetra10 => {
            let (a, b, c, d) = (p(0), p(1), p(2), p(3));
            let s0 = sub(b, a);
            let s1 = sub(c, b);
            let s2 = sub(a, c);
            let s3 = sub(d, a);
            let s4 = sub(d, b);
            let s5 = sub(d, c);
            let j = dot(s3, cross(s2, s0));
            let l: Vec<f64> = [s0, s1, s2, s3, s4, s5]
                .iter()
                .map(|s| dot(*s, *s))
                .collect();
            let m = (l[0] * l[2] * l[3])
                .max(l[0] * l[1] * l[4])
                .max(l[1] * l[2] * l[5])
                .max(l[3] * l[4] * l[5]);
            if m == 0.0 {
                return Some(0.0);
            }
            Some((j * 2f64.sqrt() / m.sqrt()).clamp(-1.0, 1.0))
        }
        CellType::Hexahedron | CellType::Hexahedron20 | CellType::Hexahedron27 => {
            let mut best = normalized_corners(t, points, nodes)?;
            let x = |i: usize| p(i);
            let sum = |a: [usize; 4]| a.iter().fold([0.0; 3], |s, &i| add(s, x(i)));
            let xi = sub(sum([1, 2, 6, 5]), sum([0, 3, 7, 4]));
            let et = sub(sum([2, 3, 7, 6]), sum([0, 1, 5, 4]));
            let ze = sub(sum([4, 5, 6, 7]), sum([0, 1, 2, 3]));
            let l = len(xi) * len(et) * len(ze);
            if l > 0.0 {
                best = best.min(det(xi, et, ze) / l);
            }
            Some(best.min(VERDICT_DBL_MAX))
        }
        CellType::Wedge | CellType::Wedge15 => {
            // Verdict scales the wedge's corners so that the ideal prism gives 1.
            normalized_corners(t, points, nodes).map(|v| (v * 2.0 / 3f64.sqrt()).min(1.0))
        }
        CellType::Pyramid | CellType::Pyramid13 => {
            // Verdict: the least scaled Jacobian of the four tets (0124, 0234, 0134,
            // 1234), scaled so the ideal pyramid gives 1, folded above 1, and 0 when
            // any tet is inverted.
            let tets = [[0, 1, 2, 4], [0, 2, 3, 4], [0, 1, 3, 4], [1, 2, 3, 4]];
            let mut least = f64::INFINITY;
            for t in tets {
                let n = t.map(|k| nodes[k]);
                least = least.min(scaled_jacobian(CellType::Tetra, points, &n)?);
            }
            if least <= 0.0 {
                return Some(0.0);
            }
            let v = least * 2.0 / 2f64.sqrt();
            Some(if v < 1.0 { v } else { 1.0 - (v - 1.0) })
        }
        _ => None,
    }
}

fn normalized_corners(t: CellType, points: &[V], nodes: &[usize]) -> Option<f64> {
    let cs = corners(t);
    if cs.is_empty() {
        return None;
    }
    let mut best = f64::INFINITY;
    for c in cs {
        let o = points[nodes[c[0]]];
        let (a, b, d) = (
            sub(points[nodes[c[1]]], o),
            sub(points[nodes[c[2]]], o),
            sub(points[nodes[c[3]]], o),
        );
        let l = len(a) * len(b) * len(d);
        if l == 0.0 {
            return Some(0.0);
        }
        best = best.min(det(a, b, d) / l);
    }
    Some(best)
}

/// Whether a 3D cell has a corner whose Jacobian is not positive.
pub fn is_inverted_3d(t: CellType, points: &[V], nodes: &[usize]) -> bool {
    corners(t).iter().any(|c| {
        let o = points[nodes[c[0]]];
        det(
            sub(points[nodes[c[1]]], o),
            sub(points[nodes[c[2]]], o),
            sub(points[nodes[c[3]]], o),
        ) <= 0.0
    })
}

/// The signed area normal's z (2D cells in the xy plane), by the shoelace formula.
fn signed_area_z(points: &[V], nodes: &[usize], corners: usize) -> f64 {
    let k = corners.min(nodes.len());
    (0..k)
        .map(|j| {
            let (a, b) = (points[nodes[j]], points[nodes[(j + 1) % k]]);
            a[0] * b[1] - b[0] * a[1]
        })
        .sum::<f64>()
}

/// A summary of a mesh's quality: what `morph` prints before and after.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Summary {
    /// The minimum scaled Jacobian over the cells of the mesh's own dimension.
    pub min_scaled_jacobian: Option<f64>,
    pub inverted: usize,
    pub cells: usize,
}

/// Per-cell flags: inverted or not, over every cell in block order.
pub fn inverted_cells(mesh: &Mesh) -> Vec<bool> {
    let points = mesh.points();
    let dim = mesh.dimension();
    let mut flat: Vec<(CellType, &[usize])> = Vec::with_capacity(mesh.cell_count());
    for b in mesh.cells() {
        for c in b.iter() {
            flat.push((b.cell_type(), c));
        }
    }
    if dim == 3 {
        return flat
            .par_iter()
            .map(|(t, c)| t.dimension() == 3 && is_inverted_3d(*t, points, c))
            .collect();
    }
    // 2D: against the majority orientation.
    let corners = |t: CellType| match t {
        CellType::Triangle | CellType::Triangle6 => 3,
        CellType::Quad | CellType::Quad8 | CellType::Quad9 => 4,
        CellType::Polygon => usize::MAX,
        _ => 0,
    };
    let areas: Vec<f64> = flat
        .par_iter()
        .map(|(t, c)| match corners(*t) {
            0 => f64::NAN,
            k => signed_area_z(points, c, k),
        })
        .collect();
    let positive = areas.iter().filter(|a| **a > 0.0).count();
    let negative = areas.iter().filter(|a| **a < 0.0).count();
    let majority_positive = positive >= negative;
    areas
        .iter()
        .map(|a| !a.is_nan() && (*a == 0.0 || (*a > 0.0) != majority_positive))
        .collect()
}

pub fn summary(mesh: &Mesh) -> Summary {
    let points = mesh.points();
    let dim = mesh.dimension();
    let mut values = Vec::new();
    for b in mesh.cells() {
        if b.cell_type().dimension() != dim {
            continue;
        }
        let v: Vec<f64> = b
            .iter()
            .collect::<Vec<_>>()
            .par_iter()
            .filter_map(|c| scaled_jacobian(b.cell_type(), points, c))
            .collect();
        values.extend(v);
    }
    Summary {
        min_scaled_jacobian: values.iter().copied().reduce(f64::min),
        inverted: inverted_cells(mesh).iter().filter(|b| **b).count(),
        cells: values.len(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ideal_cells_score_one() {
        let tet = [
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.5, 3f64.sqrt() / 2.0, 0.0],
            [0.5, 3f64.sqrt() / 6.0, (2.0f64 / 3.0).sqrt()],
        ];
        let v = scaled_jacobian(CellType::Tetra, &tet, &[0, 1, 2, 3]).expect("tet");
        assert!((v - 1.0).abs() < 1e-12, "{v}");
        let inverted = scaled_jacobian(CellType::Tetra, &tet, &[0, 2, 1, 3]).expect("tet");
        assert!((inverted + 1.0).abs() < 1e-12, "{inverted}");
        let cube: Vec<V> = (0..8)
            .map(|i| {
                let (x, y, z) = (
                    [0.0, 1.0, 1.0, 0.0][i % 4],
                    [0.0, 0.0, 1.0, 1.0][i % 4],
                    (i / 4) as f64,
                );
                [x, y, z]
            })
            .collect();
        let v =
            scaled_jacobian(CellType::Hexahedron, &cube, &[0, 1, 2, 3, 4, 5, 6, 7]).expect("hex");
        assert!((v - 1.0).abs() < 1e-12);
        assert!(!is_inverted_3d(
            CellType::Hexahedron,
            &cube,
            &[0, 1, 2, 3, 4, 5, 6, 7]
        ));
        assert!(is_inverted_3d(
            CellType::Hexahedron,
            &cube,
            &[4, 5, 6, 7, 0, 1, 2, 3]
        ));
    }
}

//! How much a morph distorted each cell: Stein, Tezduyar and Benney's element
//! distortion measures, comparing a cell after with itself before.
//!
//! # Formula
//! ```text
//! area (volume) change  f_AC = |log10(A / A0)|
//! shape change          f_SC = |log10(AR / AR0)|,  AR = l_rms^d / A
//! ```
//! A the cell's area (2D) or volume (3D), l_rms the root mean square of its edges'
//! lengths, d the dimension; 0 means unchanged. Cells whose size is not positive
//! before or after (degenerate, inverted) are counted apart, not in the figures.
//!
//! # Reference
//! K. Stein, T. Tezduyar, R. Benney, "Mesh moving techniques for fluid-structure
//! interactions with large displacements", J. Appl. Mech. 70 (2003) 58-63.

use meshmorph_core::{CellType, Mesh};
use rayon::prelude::*;
use serde::Serialize;

use crate::geom::V;

/// The distortion of a morph over the cells of the mesh's dimension.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct Distortion {
    pub max_area_change: f64,
    pub mean_area_change: f64,
    pub max_shape_change: f64,
    pub mean_shape_change: f64,
    /// Cells measured.
    pub cells: usize,
    /// Cells of no positive size before or after (left out of the figures).
    pub degenerate: usize,
}

impl Distortion {
    /// The distortion of a mesh from its parts' (each cell in one part): the
    /// largest changes, the means weighted by the cells each part measured.
    pub fn combined(parts: impl IntoIterator<Item = Distortion>) -> Distortion {
        let mut whole = Distortion::default();
        let (mut area, mut shape) = (0.0, 0.0);
        for p in parts {
            whole.max_area_change = whole.max_area_change.max(p.max_area_change);
            whole.max_shape_change = whole.max_shape_change.max(p.max_shape_change);
            area += p.mean_area_change * p.cells as f64;
            shape += p.mean_shape_change * p.cells as f64;
            whole.cells += p.cells;
            whole.degenerate += p.degenerate;
        }
        let n = whole.cells.max(1) as f64;
        whole.mean_area_change = area / n;
        whole.mean_shape_change = shape / n;
        whole
    }
}

fn size(t: CellType, p: &[V]) -> Option<f64> {
    use CellType::*;
    Some(match t {
        Triangle | Triangle6 => crate::tri::area(p),
        Quad | Quad8 | Quad9 => crate::quad::area(p),
        Tetra | Tetra10 => crate::tet::volume(p),
        Pyramid | Pyramid13 => crate::pyramid::volume(p),
        Wedge | Wedge15 | Wedge18 => crate::wedge::volume(p),
        Hexahedron | Hexahedron20 | Hexahedron27 => crate::hex::volume(p),
        _ => return None,
    })
}

/// Corner nodes of the types measured (quadratic cells by their corners).
/// The corners of a cell with an area or a volume (`None` for vertices, lines,
/// polygons and polyhedra).
fn corner_count(t: CellType) -> Option<usize> {
    t.corner_count().filter(|_| t.dimension() >= 2)
}

fn rms_edge(t: CellType, p: &[V]) -> f64 {
    let edges = meshmorph_core::surface::cell_edges(t);
    let sum: f64 = edges
        .iter()
        .map(|&[a, b]| (0..3).map(|k| (p[b][k] - p[a][k]).powi(2)).sum::<f64>())
        .sum();
    (sum / edges.len().max(1) as f64).sqrt()
}

/// The distortion of `mesh` (as morphed) against the same cells on `before`.
pub fn distortion(mesh: &Mesh, before: &[[f64; 3]]) -> Distortion {
    let dim = mesh.dimension();
    let after = mesh.points();
    let mut changes: Vec<Option<(f64, f64)>> = Vec::new();
    for b in mesh.cells() {
        let t = b.cell_type();
        let Some(corners) = corner_count(t) else {
            continue;
        };
        if t.dimension() != dim {
            continue;
        }
        let cells: Vec<&[usize]> = b.iter().collect();
        changes.par_extend(cells.par_iter().map(|c| {
            let corners = corners.min(c.len());
            let take = |points: &[[f64; 3]]| -> Vec<V> {
                c[..corners].iter().map(|&n| points[n]).collect()
            };
            let (p0, p1) = (take(before), take(after));
            let (a0, a1) = (size(t, &p0)?, size(t, &p1)?);
            if !(a0 > 0.0 && a1 > 0.0) {
                return None;
            }
            let d = dim as i32;
            let (r0, r1) = (rms_edge(t, &p0).powi(d) / a0, rms_edge(t, &p1).powi(d) / a1);
            Some(((a1 / a0).log10().abs(), (r1 / r0).log10().abs()))
        }));
    }
    let measured: Vec<(f64, f64)> = changes.iter().flatten().copied().collect();
    let n = measured.len();
    let mean = |f: fn(&(f64, f64)) -> f64| measured.iter().map(f).sum::<f64>() / n.max(1) as f64;
    Distortion {
        max_area_change: measured.iter().map(|m| m.0).fold(0.0, f64::max),
        mean_area_change: mean(|m| m.0),
        max_shape_change: measured.iter().map(|m| m.1).fold(0.0, f64::max),
        mean_shape_change: mean(|m| m.1),
        cells: n,
        degenerate: changes.len() - n,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use meshmorph_core::{CellBlock, MeshParts};

    /// A unit square stretched to 2 x 1: area doubles (log10 2); the rms edge goes
    /// from 1 to sqrt(2.5), so AR from 1 to 2.5 / 2.
    #[test]
    fn a_stretched_square_changes_area_and_shape() {
        let before = vec![
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [1.0, 1.0, 0.0],
            [0.0, 1.0, 0.0],
        ];
        let after: Vec<[f64; 3]> = before.iter().map(|p| [2.0 * p[0], p[1], 0.0]).collect();
        let mesh = Mesh::try_new(MeshParts {
            points: after,
            cells: vec![CellBlock::new(CellType::Quad, vec![0, 1, 2, 3]).expect("quad")],
            ..MeshParts::default()
        })
        .expect("mesh");
        let d = distortion(&mesh, &before);
        assert_eq!((d.cells, d.degenerate), (1, 0));
        assert!((d.max_area_change - 2f64.log10()).abs() < 1e-15);
        assert!((d.max_shape_change - 1.25f64.log10()).abs() < 1e-15);
    }

    /// Two quads, one stretched and one not, measured as one mesh and as two
    /// parts combined: the same figures.
    #[test]
    fn parts_combine_to_the_whole() {
        let before = vec![
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [1.0, 1.0, 0.0],
            [0.0, 1.0, 0.0],
            [3.0, 0.0, 0.0],
            [4.0, 0.0, 0.0],
            [4.0, 1.0, 0.0],
            [3.0, 1.0, 0.0],
        ];
        let after: Vec<[f64; 3]> = before
            .iter()
            .map(|p| {
                if p[0] < 2.0 {
                    [2.0 * p[0], p[1], 0.0]
                } else {
                    *p
                }
            })
            .collect();
        let mesh = |conn: Vec<usize>| {
            Mesh::try_new(MeshParts {
                points: after.clone(),
                cells: vec![CellBlock::new(CellType::Quad, conn).expect("quads")],
                ..MeshParts::default()
            })
            .expect("mesh")
        };
        let whole = distortion(&mesh(vec![0, 1, 2, 3, 4, 5, 6, 7]), &before);
        let parts = [
            distortion(&mesh(vec![0, 1, 2, 3]), &before),
            distortion(&mesh(vec![4, 5, 6, 7]), &before),
        ];
        assert_eq!(whole.cells, 2);
        assert!((whole.mean_area_change - 2f64.log10() / 2.0).abs() < 1e-15);
        assert_eq!(Distortion::combined(parts), whole);
    }
}

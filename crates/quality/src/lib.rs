//! # meshmorph-quality
//!
//! Cell quality with Verdict's definitions (the library behind VTK's
//! `vtkMeshQuality`): every measure VTK 9.7 offers for triangles, quads, tets,
//! pyramids, wedges and hexahedra, under VTK's names and with VTK's conventions
//! for degenerate and inverted cells (`1e30` for an infinite value, signed tet
//! condition and so on), plus inverted-cell detection. Quadratic cells are measured
//! on their corner nodes. `measures` holds the catalogue with each measure's
//! acceptable and normal ranges; `cell_values` computes one measure over a mesh.
//!
//! The measures are written from Verdict's definitions rather than bound to the C++
//! library because no maintained crate offers them and a binding would need a C++
//! toolchain and VTK's build; the oracle tests hold every value to VTK's.
//!
//! # Formulas
//! Each file states its shape's formulas. The common ground:
//! ```text
//! corner Jacobian at node i:  J_i = e1 . (e2 x e3), e_k the edges leaving node i in
//!                             the cell's right-handed order
//! scaled Jacobian:            min_i J_i / (|e1| |e2| |e3|)
//! relative size squared:      min(s, 1/s)^2, s = size / mean size of the mesh's cells
//!                             of that shape
//! ```
//! A cell is inverted when a corner Jacobian is not positive (3D cells), or, in 2D,
//! when its orientation or one of its corners' (a quad's four) is opposite to the
//! mesh's majority orientation or zero: one definition for `morph`, `audit`,
//! `study` and `quality`, all of which count through [`inverted_cells`] or
//! [`summary`].
//!
//! # References
//! C. J. Stimpson, C. D. Ernst, P. Knupp, P. P. Pebay, D. Thompson, "The Verdict
//! Geometric Quality Library", Sandia report SAND2007-1751 (2007); P. Knupp,
//! "Achieving finite element mesh quality via optimization of the Jacobian matrix
//! norm and associated quantities", IJNME 48 (2000) 1165-1185.

pub mod audit;
pub mod cfd;
pub mod distortion;
mod geom;
mod hex;
pub mod measures;
mod pyramid;
mod quad;
pub mod study;
mod tet;
mod tri;
mod wedge;

pub use geom::{VERDICT_DBL_MAX, VERDICT_DBL_MIN};
pub use measures::{Measure, Shape};

use meshmorph_core::{CellType, Mesh};
use rayon::prelude::*;

use geom::*;

/// For each corner of a 3D type: the corner and its three neighbours, right-handed.
fn corners(t: CellType) -> &'static [[usize; 4]] {
    match t {
        CellType::Tetra | CellType::Tetra10 => {
            &[[0, 1, 2, 3], [1, 2, 0, 3], [2, 0, 1, 3], [3, 2, 1, 0]]
        }
        CellType::Hexahedron | CellType::Hexahedron20 | CellType::Hexahedron27 => &hex::CORNERS,
        CellType::Wedge | CellType::Wedge15 | CellType::Wedge18 => &wedge::CORNER_TETS,
        CellType::Pyramid | CellType::Pyramid13 => {
            &[[0, 1, 3, 4], [1, 2, 0, 4], [2, 3, 1, 4], [3, 0, 2, 4]]
        }
        _ => &[],
    }
}

/// A cell's corner points, gathered on the stack.
#[inline(always)]
fn gather(points: &[V], nodes: &[usize], n: usize) -> [V; 8] {
    let mut c = [[0.0; 3]; 8];
    for (dst, &k) in c.iter_mut().zip(&nodes[..n]) {
        *dst = points[k];
    }
    c
}

/// The scaled Jacobian of one cell (`nodes` in VTK order), as Verdict defines it for
/// its type; `None` for types it does not cover (lines, polygons, polyhedra).
pub fn scaled_jacobian(t: CellType, points: &[V], nodes: &[usize]) -> Option<f64> {
    let m = measures::find(Shape::of(t)?, "scaled_jacobian")?;
    let s = m.shape.corners();
    Some(m.value(&gather(points, nodes, s)[..s], 0.0))
}

/// An unknown measure name.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("unknown quality measure `{0}` (known: {known})", known = all_names().join(", "))]
pub struct UnknownMeasure(pub String);

/// The mean size (area or volume) of the mesh's cells of each shape, as VTK
/// computes it for the relative-size measures; 0 for shapes the mesh lacks.
pub fn mean_sizes(mesh: &Mesh) -> [f64; 6] {
    let points = mesh.points();
    let mut sum = [0.0; 6];
    let mut count = [0usize; 6];
    for b in mesh.cells() {
        let Some(shape) = Shape::of(b.cell_type()) else {
            continue;
        };
        let n = shape.corners();
        let k = shape as usize;
        let s: f64 = (0..b.len())
            .into_par_iter()
            .map(|i| shape.size(&gather(points, b.cell(i), n)[..n]))
            .sum();
        sum[k] += s;
        count[k] += b.len();
    }
    std::array::from_fn(|k| {
        if count[k] > 0 {
            sum[k] / count[k] as f64
        } else {
            0.0
        }
    })
}

/// One Verdict measure over every cell in block order: VTK's value for cells whose
/// shape has a measure of that name, NaN for the others (lines, polygons,
/// polyhedra, and shapes VTK does not define it for). `sizes` is `mean_sizes(mesh)`.
pub fn cell_values_with(
    mesh: &Mesh,
    name: &str,
    sizes: &[f64; 6],
) -> Result<Vec<f64>, UnknownMeasure> {
    if !measures::all().iter().any(|m| m.name == name) {
        return Err(UnknownMeasure(name.to_string()));
    }
    let points = mesh.points();
    let mut out = Vec::with_capacity(mesh.cell_count());
    for b in mesh.cells() {
        let measure = Shape::of(b.cell_type()).and_then(|s| measures::find(s, name));
        let Some(m) = measure else {
            out.extend(std::iter::repeat_n(f64::NAN, b.len()));
            continue;
        };
        let Some(stride) = b.cell_type().node_count() else {
            out.extend(std::iter::repeat_n(f64::NAN, b.len()));
            continue;
        };
        let size = sizes[m.shape as usize];
        let reference = m.shape.reference_size(size);
        let start = out.len();
        out.resize(start + b.len(), 0.0);
        const CHUNK: usize = 4096;
        out[start..]
            .par_chunks_mut(CHUNK)
            .zip(b.connectivity().par_chunks(CHUNK * stride))
            .for_each(|(values, conn)| (m.fill)(points, conn, stride, values, reference));
    }
    Ok(out)
}

/// Every name `evaluate` knows: VTK's measures, then the CFD checks.
pub fn all_names() -> Vec<&'static str> {
    let mut n = measures::names();
    n.extend(cfd::CHECKS.iter().map(|c| c.0));
    n
}

fn is_cfd(name: &str) -> bool {
    cfd::CHECKS.iter().any(|c| c.0 == name)
}

/// The range a good cell of type `t` has for `name`, in a mesh of dimension
/// `mesh_dimension` (the CFD checks apply to cells of the mesh's dimension only).
pub fn acceptable_range(name: &str, t: CellType, mesh_dimension: u8) -> Option<(f64, f64)> {
    if let Some(c) = cfd::CHECKS.iter().find(|c| c.0 == name) {
        return (t.dimension() == mesh_dimension).then_some((c.1, c.2));
    }
    measures::find(Shape::of(t)?, name)?.acceptable
}

/// Several measures over every cell in block order, sharing the mean cell sizes and
/// the one pass the CFD checks need. `"all"` among the names means every one.
pub fn evaluate(mesh: &Mesh, names: &[&str]) -> Result<Vec<(String, Vec<f64>)>, UnknownMeasure> {
    let mut wanted: Vec<&str> = Vec::new();
    for n in names {
        if *n == "all" {
            wanted.extend(all_names());
        } else if all_names().contains(n) {
            wanted.push(n);
        } else {
            return Err(UnknownMeasure(n.to_string()));
        }
    }
    let mut seen = std::collections::HashSet::new();
    wanted.retain(|n| seen.insert(*n));
    let sizes = if wanted.iter().any(|n| {
        measures::all()
            .iter()
            .any(|m| m.name == *n && m.needs_size())
    }) {
        mean_sizes(mesh)
    } else {
        [0.0; 6]
    };
    let cfd = wanted.iter().any(|n| is_cfd(n)).then(|| cfd::compute(mesh));
    let mut out = Vec::with_capacity(wanted.len());
    for n in wanted {
        let values = match (&cfd, is_cfd(n)) {
            (Some(c), true) => c.get(n).cloned().unwrap_or_default(),
            _ => cell_values_with(mesh, n, &sizes)?,
        };
        out.push((n.to_string(), values));
    }
    Ok(out)
}

/// One measure (a VTK measure or a CFD check) over every cell in block order.
pub fn cell_values(mesh: &Mesh, name: &str) -> Result<Vec<f64>, UnknownMeasure> {
    Ok(evaluate(mesh, &[name])?
        .pop()
        .map(|(_, v)| v)
        .unwrap_or_default())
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
        let mut flags: Vec<bool> = flat
            .par_iter()
            .map(|(t, c)| t.dimension() == 3 && is_inverted_3d(*t, points, c))
            .collect();
        // Polyhedra: a face whose pyramid to the cell's point mean is not positive.
        let mut at = 0;
        for b in mesh.cells() {
            if let (CellType::Polyhedron, Some(faces)) = (b.cell_type(), b.faces()) {
                for (i, flag) in flags[at..at + b.len()].iter_mut().enumerate() {
                    let nodes = b.cell(i);
                    let mut mean = [0.0; 3];
                    for &k in nodes {
                        mean = add(mean, points[k]);
                    }
                    let mean = scale(1.0 / nodes.len().max(1) as f64, mean);
                    *flag = faces.cell_faces(i).any(|f| {
                        let g = cfd::face_centre_and_area(points, f);
                        dot(g.1, sub(g.0, mean)) <= 0.0
                    });
                }
            }
            at += b.len();
        }
        return flags;
    }
    // 2D: against the majority orientation.
    let corners = |t: CellType| match t.dimension() {
        2 => t.corner_count().unwrap_or(usize::MAX),
        _ => 0,
    };
    // Per cell: its signed area, and for quads the least and greatest corner
    // Jacobian (the z of the cross product of the edges leaving each corner). A quad
    // folded at one corner keeps a positive area; its corner says it is inverted,
    // as its negative scaled Jacobian does.
    let signed: Vec<(f64, f64, f64)> = flat
        .par_iter()
        .map(|(t, c)| match corners(*t) {
            0 => (f64::NAN, 0.0, 0.0),
            4 => {
                let area = signed_area_z(points, c, 4);
                let (lo, hi) = (0..4)
                    .map(|j| {
                        let o = points[c[j]];
                        let a = sub(points[c[(j + 1) % 4]], o);
                        let b = sub(points[c[(j + 3) % 4]], o);
                        a[0] * b[1] - a[1] * b[0]
                    })
                    .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), j| {
                        (l.min(j), h.max(j))
                    });
                (area, lo, hi)
            }
            k => {
                let area = signed_area_z(points, c, k);
                (area, area, area)
            }
        })
        .collect();
    let positive = signed.iter().filter(|a| a.0 > 0.0).count();
    let negative = signed.iter().filter(|a| a.0 < 0.0).count();
    let majority_positive = positive >= negative;
    signed
        .iter()
        .map(|&(area, lo, hi)| {
            if area.is_nan() {
                return false;
            }
            let wrong_way = if majority_positive {
                lo <= 0.0
            } else {
                hi >= 0.0
            };
            area == 0.0 || (area > 0.0) != majority_positive || wrong_way
        })
        .collect()
}

pub fn summary(mesh: &Mesh) -> Summary {
    let points = mesh.points();
    // The cells of the mesh's top dimension are measured: a 2D mesh moved out of its
    // plane is a surface in 3D, its faces still the cells (not none).
    let dim = mesh
        .cells()
        .iter()
        .map(|b| b.cell_type().dimension())
        .max()
        .unwrap_or(0);
    // 3D meshes without polyhedra: the scaled Jacobian and the corner test in one
    // pass over the cells (the summary runs before and after every morph).
    if dim == 3
        && mesh
            .cells()
            .iter()
            .all(|b| b.cell_type() != CellType::Polyhedron)
    {
        let mut least: Option<f64> = None;
        let mut inverted = 0;
        let mut cells = 0;
        for b in mesh.cells() {
            let t = b.cell_type();
            if t.dimension() != 3 {
                continue;
            }
            // The measure looked up once per block, each cell gathered once for both
            // tests, and the block reduced without a per-cell vector: this summary
            // ran at a third of the evaluation's time on the 100 k morph.
            let measure = Shape::of(t).and_then(|s| measures::find(s, "scaled_jacobian"));
            let n = measure.map_or(0, |m| m.shape.corners());
            let corner_table = corners(t);
            let hexahedron = measure.is_some_and(|m| m.shape == Shape::Hexahedron);
            let wanted = n.max(corner_table.iter().flatten().max().map_or(0, |k| k + 1));
            let (block_least, block_inverted) = (0..b.len())
                .into_par_iter()
                .with_min_len(1024)
                .map(|i| {
                    let nodes = b.cell(i);
                    let p = gather(points, nodes, wanted.min(nodes.len()));
                    if hexahedron {
                        let (sj, bad) = hex::scaled_jacobian_and_inverted(&p);
                        return (sj, bad as usize);
                    }
                    let sj = measure.map_or(f64::INFINITY, |m| m.value(&p[..n], 0.0));
                    let bad = corner_table.iter().any(|c| {
                        let o = p[c[0]];
                        det(sub(p[c[1]], o), sub(p[c[2]], o), sub(p[c[3]], o)) <= 0.0
                    });
                    (sj, bad as usize)
                })
                .reduce(|| (f64::INFINITY, 0), |a, b| (a.0.min(b.0), a.1 + b.1));
            inverted += block_inverted;
            if measure.is_some() && !b.is_empty() {
                cells += b.len();
                least = Some(least.map_or(block_least, |l| l.min(block_least)));
            }
        }
        return Summary {
            min_scaled_jacobian: least,
            inverted,
            cells,
        };
    }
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
    fn polyhedra_and_flat_cells_inverted() {
        use meshmorph_core::{CellBlock, MeshParts, PolyhedronFaces};
        let cube: Vec<V> = (0..8)
            .map(|i| {
                [
                    [0.0, 1.0, 1.0, 0.0][i % 4],
                    [0.0, 0.0, 1.0, 1.0][i % 4],
                    (i / 4) as f64,
                ]
            })
            .collect();
        let faces: Vec<[usize; 4]> = vec![
            [0, 3, 2, 1],
            [4, 5, 6, 7],
            [0, 1, 5, 4],
            [1, 2, 6, 5],
            [2, 3, 7, 6],
            [3, 0, 4, 7],
        ];
        // Cell 0 with outward faces, cell 1 with every face reversed.
        let mut conn = Vec::new();
        let mut offsets = vec![0];
        for reversed in [false, true] {
            for f in &faces {
                let mut f = f.to_vec();
                if reversed {
                    f.reverse();
                }
                conn.extend(f);
                offsets.push(conn.len());
            }
        }
        let block = CellBlock::polyhedra(PolyhedronFaces {
            face_connectivity: conn,
            face_offsets: offsets,
            cell_face_offsets: vec![0, 6, 12],
        })
        .expect("polyhedra");
        let mesh = Mesh::try_new(MeshParts {
            points: cube,
            cells: vec![block],
            ..MeshParts::default()
        })
        .expect("mesh");
        assert_eq!(inverted_cells(&mesh), vec![false, true]);
        // Flat: three counter-clockwise triangles and one clockwise.
        let flat = Mesh::try_new(MeshParts {
            points: vec![
                [0.0, 0.0, 0.0],
                [1.0, 0.0, 0.0],
                [1.0, 1.0, 0.0],
                [0.0, 1.0, 0.0],
            ],
            cells: vec![CellBlock::new(
                CellType::Triangle,
                vec![0, 1, 2, 0, 2, 3, 1, 2, 3, 0, 3, 1],
            )
            .expect("triangles")],
            ..MeshParts::default()
        })
        .expect("flat");
        assert_eq!(inverted_cells(&flat), vec![false, false, false, true]);
    }

    /// A unit square lifted out of its plane (z = 0.01 everywhere) is a surface in
    /// 3D: its one quad is still measured (scaled Jacobian 1), not left out.
    #[test]
    fn a_flat_mesh_moved_out_of_plane_keeps_its_cells_measured() {
        use meshmorph_core::{CellBlock, MeshParts};
        let mesh = Mesh::try_new(MeshParts {
            points: vec![
                [0.0, 0.0, 0.01],
                [1.0, 0.0, 0.01],
                [1.0, 1.0, 0.01],
                [0.0, 1.0, 0.01],
            ],
            cells: vec![CellBlock::new(CellType::Quad, vec![0, 1, 2, 3]).expect("quad")],
            ..MeshParts::default()
        })
        .expect("mesh");
        assert_eq!(mesh.dimension(), 3);
        let s = summary(&mesh);
        assert_eq!(s.cells, 1);
        assert!((s.min_scaled_jacobian.expect("measured") - 1.0).abs() < 1e-12);
    }

    /// Issue 16's folded quad: node 2 pushed past the diagonal 0-... keeps the quad's
    /// area positive, but its corner Jacobian (and scaled Jacobian) is negative: it
    /// is inverted, in `inverted_cells`, in `summary` and so in the audit.
    #[test]
    fn a_quad_folded_at_one_corner_is_inverted() {
        use meshmorph_core::{CellBlock, MeshParts};
        let mesh = Mesh::try_new(MeshParts {
            points: vec![
                [0.0, 0.0, 0.0],
                [1.0, 0.0, 0.0],
                [0.3, 0.3, 0.0],
                [0.0, 1.0, 0.0],
                [2.0, 0.0, 0.0],
                [2.0, 1.0, 0.0],
                [1.0, 1.0, 0.0],
            ],
            cells: vec![
                CellBlock::new(CellType::Quad, vec![0, 1, 2, 3, 1, 4, 5, 6]).expect("quads")
            ],
            ..MeshParts::default()
        })
        .expect("mesh");
        let sj = scaled_jacobian(CellType::Quad, mesh.points(), &[0, 1, 2, 3]).expect("quad");
        assert!(sj < 0.0, "{sj}");
        assert_eq!(inverted_cells(&mesh), vec![true, false]);
        let s = summary(&mesh);
        assert_eq!(s.inverted, 1);
        assert!(s.min_scaled_jacobian.is_some_and(|v| v < 0.0));
        let audit = crate::audit::audit_mesh(&mesh, &["scaled_jacobian"]).expect("audit");
        assert_eq!(audit.inverted, 1);
    }

    /// The summary's fused pass gives what the per-cell definitions give, on every
    /// 3D type, with good, sheared, inverted and collapsed cells.
    #[test]
    fn summary_agrees_with_the_cell_by_cell_measures() {
        use meshmorph_core::{CellBlock, MeshParts};
        let mut points: Vec<V> = Vec::new();
        let mut blocks = Vec::new();
        let cube = |i: usize| {
            [
                [0.0, 1.0, 1.0, 0.0][i % 4],
                [0.0, 0.0, 1.0, 1.0][i % 4],
                (i / 4) as f64,
            ]
        };
        for (t, corners) in [
            (CellType::Hexahedron, 8),
            (CellType::Tetra, 4),
            (CellType::Wedge, 6),
            (CellType::Pyramid, 5),
        ] {
            let reference: Vec<V> = match t {
                CellType::Hexahedron => (0..8).map(cube).collect(),
                CellType::Tetra => {
                    vec![[0.0; 3], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]
                }
                CellType::Wedge => vec![
                    [0.0; 3],
                    [1.0, 0.0, 0.0],
                    [0.0, 1.0, 0.0],
                    [0.0, 0.0, 1.0],
                    [1.0, 0.0, 1.0],
                    [0.0, 1.0, 1.0],
                ],
                _ => vec![
                    [0.0; 3],
                    [1.0, 0.0, 0.0],
                    [1.0, 1.0, 0.0],
                    [0.0, 1.0, 0.0],
                    [0.5, 0.5, 1.0],
                ],
            };
            let mut conn = Vec::new();
            for variant in 0..4 {
                let base = points.len();
                for (k, q) in reference.iter().enumerate() {
                    let mut q = *q;
                    match variant {
                        1 => q[0] += 0.4 * q[2] + 0.1 * k as f64, // sheared
                        2 if k == 0 => q = [0.8, 0.8, 0.9],       // a corner pushed through
                        3 if k == 1 => q = reference[0],          // collapsed edge
                        _ => {}
                    }
                    points.push(q);
                }
                conn.extend(base..base + corners);
            }
            blocks.push(CellBlock::new(t, conn).expect("block"));
        }
        let mesh = Mesh::try_new(MeshParts {
            points,
            cells: blocks,
            ..MeshParts::default()
        })
        .expect("mesh");
        let mut values = Vec::new();
        let mut inverted = 0;
        for b in mesh.cells() {
            for c in b.iter() {
                values.extend(scaled_jacobian(b.cell_type(), mesh.points(), c));
                inverted += is_inverted_3d(b.cell_type(), mesh.points(), c) as usize;
            }
        }
        for c in mesh.cells()[0].iter() {
            let p = gather(mesh.points(), c, 8);
            let (sj, bad) = hex::scaled_jacobian_and_inverted(&p);
            assert_eq!(sj, hex::scaled_jacobian(&p));
            assert_eq!(bad, is_inverted_3d(CellType::Hexahedron, mesh.points(), c));
        }
        let s = summary(&mesh);
        assert_eq!(s.cells, 16);
        assert_eq!(s.inverted, inverted);
        assert!(inverted >= 4, "{inverted}");
        assert_eq!(
            s.min_scaled_jacobian,
            values.iter().copied().reduce(f64::min)
        );
        assert!(s.min_scaled_jacobian.is_some_and(|v| v < 0.0));
    }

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

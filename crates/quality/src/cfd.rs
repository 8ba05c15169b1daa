//! Finite-volume checks, with the definitions CFD users know from Fluent and from
//! OpenFOAM's `checkMesh`. They need each cell's faces and neighbours, so they are
//! computed for the whole mesh at once (`compute`), over the cells of the mesh's own
//! dimension (3D cells, or 2D cells of a flat mesh, whose faces are their edges);
//! other cells get NaN.
//!
//! Geometry follows OpenFOAM (`primitiveMeshFaceCentresAndAreas`,
//! `primitiveMeshCellCentresAndVols`): a face's centre and area vector come from
//! the triangles fanned from its point average; a cell's centre is the
//! volume-weighted centroid of the pyramids from the mean of its face centres.
//!
//! ```text
//! orthogonal quality (Fluent):   min over faces of  A.f / (|A||f|)  and, across
//!                                internal faces,  A.c / (|A||c|);  A the outward
//!                                face area vector, f cell centre -> face centre,
//!                                c cell centre -> neighbour centre. 1 is ideal.
//! equiangle skewness (Fluent):   max over faces (the cell itself in 2D) of
//!                                max((tmax - te)/(180 - te), (te - tmin)/te),
//!                                te = 60 (triangle), 90 (quad), 180 (n-2)/n.
//! equivolume skewness (Fluent):  (S_opt - S)/S_opt for triangles and tets, S_opt
//!                                the equilateral cell with the same circumradius.
//! non-orthogonality (OpenFOAM):  max over internal faces of the angle between A
//!                                and the owner -> neighbour vector, degrees.
//! face skewness (OpenFOAM):     max over faces of |s| / fd: s the distance from
//!                                the face centre to where the centre-to-centre
//!                                line (boundary: the face normal) crosses the face
//!                                plane, fd = max(0.2 |d|, the face's extent along s).
//! cell aspect ratio (OpenFOAM):  max(max_k S_k / min_k S_k, (1/6) sum_k S_k / V^(2/3))
//!                                with S_k = sum over faces of |A_k| (2D: 1/4,
//!                                V^(1/2) for the area).
//! face pyramids (OpenFOAM):      faces whose pyramid to the cell centre has a
//!                                negative volume (A.(face centre - cell centre) < 0).
//! ```
//!
//! # References
//! ANSYS Fluent User's Guide, "Mesh Quality"; OpenFOAM `primitiveMeshCheck` and
//! `polyMeshCheck` (`checkFaceOrthogonality`, `checkFaceSkewness`,
//! `checkClosedCells`, `checkFacePyramids`).

use meshmorph_core::{surface::outward_faces, CellType, Mesh};
use rayon::prelude::*;

use crate::geom::*;
use crate::{quad, tet, tri};

const ROOT_VSMALL: f64 = 1.0e-150;
const SMALL: f64 = 1.0e-15;

/// The CFD checks, one value per cell in block order (NaN where not defined).
#[derive(Debug, Clone, Default)]
pub struct CfdValues {
    pub orthogonal_quality: Vec<f64>,
    pub equiangle_skewness: Vec<f64>,
    pub equivolume_skewness: Vec<f64>,
    pub non_orthogonality: Vec<f64>,
    pub face_skewness: Vec<f64>,
    pub cell_aspect_ratio: Vec<f64>,
    pub face_pyramids: Vec<f64>,
}

/// The checks' names as they appear in output arrays and reports, each with the
/// threshold its tool applies: `(name, acceptable low, acceptable high)`.
pub const CHECKS: [(&str, f64, f64); 7] = [
    // ANSYS's spectrum: below 0.15 is "bad".
    ("orthogonal_quality", 0.15, 1.0),
    // ANSYS's spectrum: above 0.94 is "bad".
    ("equiangle_skewness", 0.0, 0.94),
    ("equivolume_skewness", 0.0, 0.94),
    // checkMesh's nonOrthThreshold.
    ("non_orthogonality", 0.0, 70.0),
    // checkMesh's skewThreshold.
    ("face_skewness", 0.0, 4.0),
    // checkMesh's aspectThreshold.
    ("cell_aspect_ratio", 1.0, 1000.0),
    // checkMesh: any incorrectly oriented face pyramid is an error.
    ("face_pyramids", 0.0, 0.0),
];

impl CfdValues {
    pub fn get(&self, name: &str) -> Option<&Vec<f64>> {
        Some(match name {
            "orthogonal_quality" => &self.orthogonal_quality,
            "equiangle_skewness" => &self.equiangle_skewness,
            "equivolume_skewness" => &self.equivolume_skewness,
            "non_orthogonality" => &self.non_orthogonality,
            "face_skewness" => &self.face_skewness,
            "cell_aspect_ratio" => &self.cell_aspect_ratio,
            "face_pyramids" => &self.face_pyramids,
            _ => return None,
        })
    }
}

/// One face as OpenFOAM sees it.
#[derive(Clone, Copy)]
struct FaceGeometry {
    centre: V,
    area: V,
}

/// Face centre and area vector of a 3D face.
fn face_geometry(p: &[V], face: &[usize]) -> FaceGeometry {
    let n = face.len();
    if n == 3 {
        let (a, b, c) = (p[face[0]], p[face[1]], p[face[2]]);
        return FaceGeometry {
            centre: scale(1.0 / 3.0, add(add(a, b), c)),
            area: scale(0.5, cross(sub(b, a), sub(c, a))),
        };
    }
    let mut mean = [0.0; 3];
    for &k in face {
        mean = add(mean, p[k]);
    }
    let mean = scale(1.0 / n as f64, mean);
    let mut sum_n = [0.0; 3];
    let mut sum_a = 0.0;
    let mut sum_ac = [0.0; 3];
    for i in 0..n {
        let this = p[face[i]];
        let next = p[face[(i + 1) % n]];
        let c = add(add(this, next), mean);
        let nrm = cross(sub(next, this), sub(mean, this));
        let a = len(nrm);
        sum_n = add(sum_n, nrm);
        sum_a += a;
        sum_ac = add(sum_ac, scale(a, c));
    }
    if sum_a < ROOT_VSMALL {
        FaceGeometry {
            centre: mean,
            area: [0.0; 3],
        }
    } else {
        FaceGeometry {
            centre: scale(1.0 / (3.0 * sum_a), sum_ac),
            area: scale(0.5, sum_n),
        }
    }
}

/// A 3D face's centre and area vector, as OpenFOAM computes them.
pub(crate) fn face_centre_and_area(p: &[V], face: &[usize]) -> (V, V) {
    let g = face_geometry(p, face);
    (g.centre, g.area)
}

/// An edge of a 2D cell as a face: the midpoint, and the edge rotated to point out
/// of a cell of orientation `sign` (+1 counter-clockwise in xy).
fn edge_geometry(p: &[V], a: usize, b: usize, sign: f64) -> FaceGeometry {
    let (pa, pb) = (p[a], p[b]);
    let e = sub(pb, pa);
    FaceGeometry {
        centre: scale(0.5, add(pa, pb)),
        area: [sign * e[1], -sign * e[0], 0.0],
    }
}

/// Sorted corner ids: fixed-size for faces of up to four corners, else a list.
#[derive(Clone, PartialEq, Eq, PartialOrd, Ord)]
enum FaceKey {
    Small([usize; 4]),
    Large(Box<[usize]>),
}

fn face_key(face: &[usize]) -> FaceKey {
    if face.len() <= 4 {
        let mut k = [usize::MAX; 4];
        k[..face.len()].copy_from_slice(face);
        k.sort_unstable();
        FaceKey::Small(k)
    } else {
        let mut v: Vec<usize> = face.to_vec();
        v.sort_unstable();
        FaceKey::Large(v.into_boxed_slice())
    }
}

/// The cells the checks apply to, flattened: `(global cell index, faces)`.
struct Cells {
    /// Per measured cell: its global index and the range of its faces.
    cells: Vec<(usize, std::ops::Range<usize>, CellType)>,
    /// Every face's corner ids, flat, with `face_offsets`.
    face_nodes: Vec<usize>,
    face_offsets: Vec<usize>,
    /// 2D cells: the orientation sign of each face's edge (0 for 3D faces).
    edge_sign: Vec<f64>,
    total: usize,
}

fn collect(mesh: &Mesh) -> Cells {
    let dim = mesh.dimension();
    let mut out = Cells {
        cells: Vec::new(),
        face_nodes: Vec::new(),
        face_offsets: vec![0],
        edge_sign: Vec::new(),
        total: mesh.cell_count(),
    };
    // A flat mesh's faces point out of cells of the majority orientation, so a
    // flipped cell shows inverted pyramids as in 3D.
    let majority = if dim == 2 { majority_sign(mesh) } else { 1.0 };
    let mut global = 0;
    for b in mesh.cells() {
        let t = b.cell_type();
        if t.dimension() != dim {
            global += b.len();
            continue;
        }
        for (i, c) in b.iter().enumerate() {
            let first = out.face_offsets.len() - 1;
            if dim == 3 {
                if t == CellType::Polyhedron {
                    if let Some(f) = b.faces() {
                        for face in f.cell_faces(i) {
                            out.face_nodes.extend_from_slice(face);
                            out.face_offsets.push(out.face_nodes.len());
                            out.edge_sign.push(0.0);
                        }
                    }
                } else {
                    for face in outward_faces(t) {
                        out.face_nodes.extend(face.iter().map(|&k| c[k]));
                        out.face_offsets.push(out.face_nodes.len());
                        out.edge_sign.push(0.0);
                    }
                }
            } else {
                let k = corner_count(t, c.len());
                for j in 0..k {
                    out.face_nodes.extend([c[j], c[(j + 1) % k]]);
                    out.face_offsets.push(out.face_nodes.len());
                    out.edge_sign.push(majority);
                }
            }
            let last = out.face_offsets.len() - 1;
            out.cells.push((global, first..last, t));
            global += 1;
        }
    }
    out
}

/// A 2D cell's corners (a Triangle6's three); every node of any other cell.
fn corner_count(t: CellType, nodes: usize) -> usize {
    match t.dimension() {
        2 => t.corner_count().unwrap_or(nodes),
        _ => nodes,
    }
}

/// +1 when most 2D cells run counter-clockwise in xy, else -1.
fn majority_sign(mesh: &Mesh) -> f64 {
    let p = mesh.points();
    let mut positive = 0usize;
    let mut negative = 0usize;
    for b in mesh.cells() {
        if b.cell_type().dimension() != 2 {
            continue;
        }
        for c in b.iter() {
            let k = corner_count(b.cell_type(), c.len());
            let a: f64 = (0..k)
                .map(|j| {
                    let (u, v) = (p[c[j]], p[c[(j + 1) % k]]);
                    u[0] * v[1] - v[0] * u[1]
                })
                .sum();
            if a > 0.0 {
                positive += 1;
            } else if a < 0.0 {
                negative += 1;
            }
        }
    }
    if positive >= negative {
        1.0
    } else {
        -1.0
    }
}

/// Every CFD check over the mesh.
pub fn compute(mesh: &Mesh) -> CfdValues {
    let points = mesh.points();
    let cells = collect(mesh);
    let nfaces = cells.face_offsets.len() - 1;
    let face = |f: usize| &cells.face_nodes[cells.face_offsets[f]..cells.face_offsets[f + 1]];
    let geometry: Vec<FaceGeometry> = (0..nfaces)
        .into_par_iter()
        .map(|f| {
            let nodes = face(f);
            if cells.edge_sign[f] != 0.0 {
                edge_geometry(points, nodes[0], nodes[1], cells.edge_sign[f])
            } else {
                face_geometry(points, nodes)
            }
        })
        .collect();
    // Cell centres and sizes (volume, or area in 2D).
    let centres: Vec<(V, f64)> = cells
        .cells
        .par_iter()
        .map(|(_, range, _)| {
            let mut est = [0.0; 3];
            for g in &geometry[range.clone()] {
                est = add(est, g.centre);
            }
            let est = scale(1.0 / range.len().max(1) as f64, est);
            let planar = cells.edge_sign.get(range.start).is_some_and(|s| *s != 0.0);
            // 3D: pyramid volume x 3 and centroid 3/4 of the way to the face;
            // 2D: triangle area x 2 and centroid 2/3 of the way to the edge.
            let (w_face, w_apex, divide) = if planar {
                (2.0 / 3.0, 1.0 / 3.0, 2.0)
            } else {
                (0.75, 0.25, 3.0)
            };
            let mut centre = [0.0; 3];
            let mut size = 0.0;
            for g in &geometry[range.clone()] {
                let s = dot(g.area, sub(g.centre, est));
                let pc = add(scale(w_face, g.centre), scale(w_apex, est));
                centre = add(centre, scale(s, pc));
                size += s;
            }
            let centre = if size.abs() > f64::MIN_POSITIVE {
                scale(1.0 / size, centre)
            } else {
                est
            };
            (centre, size / divide)
        })
        .collect();
    // Neighbours across faces: the other cell (index into `cells.cells`).
    let owner: Vec<usize> = {
        let mut o = vec![0; nfaces];
        for (ci, (_, range, _)) in cells.cells.iter().enumerate() {
            for f in range.clone() {
                o[f] = ci;
            }
        }
        o
    };
    let mut keys: Vec<(FaceKey, usize)> = (0..nfaces)
        .into_par_iter()
        .map(|f| (face_key(face(f)), f))
        .collect();
    keys.par_sort_unstable();
    let mut neighbour: Vec<Option<usize>> = vec![None; nfaces];
    let mut i = 0;
    while i + 1 < keys.len() {
        if keys[i].0 == keys[i + 1].0 {
            let (a, b) = (keys[i].1, keys[i + 1].1);
            neighbour[a] = Some(owner[b]);
            neighbour[b] = Some(owner[a]);
            // Skip any further cells on a non-manifold face.
            let mut j = i + 2;
            while j < keys.len() && keys[j].0 == keys[i].0 {
                j += 1;
            }
            i = j;
        } else {
            i += 1;
        }
    }
    drop(keys);

    let per_cell: Vec<[f64; 7]> = cells
        .cells
        .par_iter()
        .enumerate()
        .map(|(ci, (_, range, t))| {
            let (cc, size) = centres[ci];
            let planar = cells.edge_sign.get(range.start).is_some_and(|s| *s != 0.0);
            let mut orthogonal = f64::INFINITY;
            let mut non_orth = 0f64;
            let mut skew = 0f64;
            let mut sum_mag = [0.0; 3];
            let mut bad_pyramids = 0usize;
            for f in range.clone() {
                let g = geometry[f];
                let to_face = sub(g.centre, cc);
                let la = len(g.area);
                orthogonal = orthogonal.min(dot(g.area, to_face) / (la * len(to_face)));
                if dot(g.area, to_face) / 3.0 < -SMALL {
                    bad_pyramids += 1;
                }
                for (m, a) in sum_mag.iter_mut().zip(g.area) {
                    *m += a.abs();
                }
                let d = match neighbour[f] {
                    Some(n) => {
                        let d = sub(centres[n].0, cc);
                        let cos = dot(g.area, d) / (la * len(d));
                        orthogonal = orthogonal.min(cos);
                        non_orth = non_orth.max(cos.clamp(-1.0, 1.0).acos().to_degrees());
                        d
                    }
                    None => {
                        let n = normalized(g.area);
                        scale(dot(n, to_face), n)
                    }
                };
                let sv = sub(
                    to_face,
                    scale(dot(g.area, to_face) / (dot(g.area, d) + ROOT_VSMALL), d),
                );
                let sv_hat = scale(1.0 / (len(sv) + ROOT_VSMALL), sv);
                let mut fd = 0.2 * len(d) + ROOT_VSMALL;
                for &k in face(f) {
                    fd = fd.max(dot(sv_hat, sub(points[k], g.centre)).abs());
                }
                skew = skew.max(len(sv) / fd);
            }
            let components = if planar { 2 } else { 3 };
            let lo = sum_mag[..components]
                .iter()
                .fold(f64::INFINITY, |m, x| m.min(*x));
            let hi = sum_mag[..components]
                .iter()
                .fold(f64::NEG_INFINITY, |m, x| m.max(*x));
            let mut aspect = hi / (lo + ROOT_VSMALL);
            let total: f64 = sum_mag[..components].iter().sum();
            let hydraulic = if planar {
                0.25 * total / size.max(ROOT_VSMALL).sqrt()
            } else {
                total / 6.0 / size.max(ROOT_VSMALL).powf(2.0 / 3.0)
            };
            aspect = aspect.max(hydraulic);
            let equiangle = equiangle_skewness(points, &cells, range.clone(), planar);
            let equivolume = equivolume_skewness(points, &cells, range.clone(), *t, planar);
            [
                orthogonal,
                equiangle,
                equivolume,
                non_orth,
                skew,
                aspect,
                bad_pyramids as f64,
            ]
        })
        .collect();

    let mut out = CfdValues::default();
    let columns: [&mut Vec<f64>; 7] = [
        &mut out.orthogonal_quality,
        &mut out.equiangle_skewness,
        &mut out.equivolume_skewness,
        &mut out.non_orthogonality,
        &mut out.face_skewness,
        &mut out.cell_aspect_ratio,
        &mut out.face_pyramids,
    ];
    for (k, column) in columns.into_iter().enumerate() {
        *column = vec![f64::NAN; cells.total];
        for ((global, _, _), v) in cells.cells.iter().zip(&per_cell) {
            column[*global] = v[k];
        }
    }
    out
}

/// `f` of the points `ids` names, gathered on the stack (on the heap only for a
/// polygon of more than 16 corners).
fn with_points<R>(
    points: &[V],
    ids: impl ExactSizeIterator<Item = usize>,
    f: impl FnOnce(&[V]) -> R,
) -> R {
    const STACK: usize = 16;
    let n = ids.len();
    if n <= STACK {
        let mut buf = [[0.0; 3]; STACK];
        for (b, k) in buf.iter_mut().zip(ids) {
            *b = points[k];
        }
        f(&buf[..n])
    } else {
        let v: Vec<V> = ids.map(|k| points[k]).collect();
        f(&v)
    }
}

/// `f` of the cell's corner points, in its own order, from its faces (2D: edge starts).
fn with_polygon<R>(
    points: &[V],
    cells: &Cells,
    range: std::ops::Range<usize>,
    f: impl FnOnce(&[V]) -> R,
) -> R {
    with_points(
        points,
        range.map(|e| cells.face_nodes[cells.face_offsets[e]]),
        f,
    )
}

/// Fluent's equiangle skewness of one polygon (a 2D cell or a 3D cell's face).
fn polygon_skewness(p: &[V]) -> f64 {
    match p.len() {
        3 => tri::equiangle_skew(p),
        4 => quad::equiangle_skew(p),
        n => {
            let ideal = 180.0 * (n as f64 - 2.0) / n as f64;
            let mut lo = f64::INFINITY;
            let mut hi = 0f64;
            for i in 0..n {
                let a = interior_angle(sub(p[(i + n - 1) % n], p[i]), sub(p[(i + 1) % n], p[i]));
                lo = lo.min(a);
                hi = hi.max(a);
            }
            ((hi - ideal) / (180.0 - ideal)).max((ideal - lo) / ideal)
        }
    }
}

fn equiangle_skewness(
    points: &[V],
    cells: &Cells,
    range: std::ops::Range<usize>,
    planar: bool,
) -> f64 {
    if planar {
        return with_polygon(points, cells, range, polygon_skewness);
    }
    let mut worst = 0f64;
    for f in range {
        let ids = &cells.face_nodes[cells.face_offsets[f]..cells.face_offsets[f + 1]];
        worst = worst.max(with_points(points, ids.iter().copied(), polygon_skewness));
    }
    worst
}

fn equivolume_skewness(
    points: &[V],
    cells: &Cells,
    range: std::ops::Range<usize>,
    t: CellType,
    planar: bool,
) -> f64 {
    match t {
        CellType::Triangle | CellType::Triangle6 if planar => {
            with_polygon(points, cells, range, |p| {
                let l = [
                    len(sub(p[1], p[0])),
                    len(sub(p[2], p[1])),
                    len(sub(p[0], p[2])),
                ];
                let area = tri::area(p);
                let r = l[0] * l[1] * l[2] / (4.0 * area);
                let ideal = 3.0 * 3f64.sqrt() / 4.0 * r * r;
                fix_range((ideal - area) / ideal)
            })
        }
        CellType::Tetra | CellType::Tetra10 => {
            // The first face is 0-2-1 and the second 0-1-3: recover 0, 1, 2, 3.
            let f0 = &cells.face_nodes[cells.face_offsets[range.start]..];
            let f1 = &cells.face_nodes[cells.face_offsets[range.start + 1]..];
            let p = [points[f0[0]], points[f0[2]], points[f0[1]], points[f1[2]]];
            tet::equivolume_skew(&p)
        }
        _ => f64::NAN,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use meshmorph_core::{CellBlock, MeshParts};

    fn mesh(points: Vec<V>, t: CellType, conn: Vec<usize>) -> Mesh {
        Mesh::try_new(MeshParts {
            points,
            cells: vec![CellBlock::new(t, conn).expect("block")],
            ..MeshParts::default()
        })
        .expect("mesh")
    }

    /// A unit square and, right of it, a parallelogram sheared by h = 1:
    /// (1,0) (2,1) (2,2) (1,1). Hand-computed: the centres are (0.5, 0.5) and
    /// (1.5, 1); across the shared edge the non-orthogonality is atan(1/2).
    fn square_and_parallelogram() -> Mesh {
        mesh(
            vec![
                [0.0, 0.0, 0.0],
                [1.0, 0.0, 0.0],
                [1.0, 1.0, 0.0],
                [0.0, 1.0, 0.0],
                [2.0, 1.0, 0.0],
                [2.0, 2.0, 0.0],
            ],
            CellType::Quad,
            vec![0, 1, 2, 3, 1, 4, 5, 2],
        )
    }

    #[test]
    fn hand_computed_two_cells() {
        let v = compute(&square_and_parallelogram());
        let close = |a: f64, b: f64| (a - b).abs() < 1e-12;
        let atan_half = 0.5f64.atan().to_degrees();
        assert!(
            close(v.non_orthogonality[0], atan_half),
            "{:?}",
            v.non_orthogonality
        );
        assert!(close(v.non_orthogonality[1], atan_half));
        // Square: its faces are orthogonal, the neighbour's centre is off by 1/2.
        assert!(close(v.orthogonal_quality[0], 1.0 / 1.25f64.sqrt()));
        // Parallelogram: its left face's centre is seen at 45 degrees.
        assert!(close(v.orthogonal_quality[1], 0.5f64.sqrt()));
        // OpenFOAM skewness of the shared face: |sv| = 1/4 over the half edge.
        assert!(close(v.face_skewness[0], 0.5), "{:?}", v.face_skewness);
        // Parallelogram's angles are 45 and 135 degrees.
        assert!(close(v.equiangle_skewness[1], 0.5));
        assert!(close(v.equiangle_skewness[0], 0.0));
        assert_eq!(v.face_pyramids, vec![0.0, 0.0]);
        assert!(close(v.cell_aspect_ratio[0], 1.0));
        assert!(v.equivolume_skewness[0].is_nan());
    }

    #[test]
    fn box_aspect_ratio_and_orthogonality() {
        // A 1 x 1 x 10 box: face area sums (20, 20, 2), so OpenFOAM's ratio is 10.
        let p = vec![
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [1.0, 1.0, 0.0],
            [0.0, 1.0, 0.0],
            [0.0, 0.0, 10.0],
            [1.0, 0.0, 10.0],
            [1.0, 1.0, 10.0],
            [0.0, 1.0, 10.0],
        ];
        let v = compute(&mesh(p.clone(), CellType::Hexahedron, (0..8).collect()));
        assert!((v.cell_aspect_ratio[0] - 10.0).abs() < 1e-12);
        assert!((v.orthogonal_quality[0] - 1.0).abs() < 1e-12);
        assert_eq!(v.non_orthogonality[0], 0.0);
        assert!(v.face_skewness[0].abs() < 1e-12);
        // Turned inside out (top and bottom swapped) every face pyramid is inverted.
        let inverted = compute(&mesh(p, CellType::Hexahedron, vec![4, 5, 6, 7, 0, 1, 2, 3]));
        assert_eq!(inverted.face_pyramids[0], 6.0);
    }

    #[test]
    fn equivolume_skewness_of_right_triangle_and_regular_tet() {
        // Right isosceles triangle: circumradius sqrt(2)/2, equilateral area with it
        // 3 sqrt(3)/8; skewness 1 - 0.5 / (3 sqrt(3) / 8).
        let t = mesh(
            vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]],
            CellType::Triangle,
            vec![0, 1, 2],
        );
        let expected = 1.0 - 0.5 / (3.0 * 3f64.sqrt() / 8.0);
        assert!((compute(&t).equivolume_skewness[0] - expected).abs() < 1e-12);
        let s = 1.0 / 2f64.sqrt();
        let regular = mesh(
            vec![
                [s, 0.0, -0.5],
                [-s, 0.0, -0.5],
                [0.0, s, 0.5],
                [0.0, -s, 0.5],
            ],
            CellType::Tetra,
            vec![0, 1, 3, 2],
        );
        let v = compute(&regular);
        assert!(v.equivolume_skewness[0].abs() < 1e-12);
        assert!((v.orthogonal_quality[0] - 1.0).abs() < 1e-12);
        assert_eq!(v.face_pyramids[0], 0.0);
    }
}

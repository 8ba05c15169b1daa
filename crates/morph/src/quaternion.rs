//! Quaternion propagation (Samareh; Maruyama et al.): every prescribed boundary
//! node carries a rigid motion, a rotation quaternion and a translation; both are
//! spread into the volume by Laplacian smoothing, and each free node is rebuilt
//! from its interpolated rigid motion.
//!
//! Per prescribed node with a boundary normal: Q1 turns the undeformed normal onto
//! the deformed one (the smallest rotation); in 3D, Q2 is the twist about the
//! deformed normal that best aligns the node's boundary edges (Q1-turned
//! undeformed against deformed, least squares in the tangent plane, which has the
//! closed form below); Q = Q2 Q1. A node without a normal (an interior control
//! point) and every fixed node take the identity.
//!
//! The quaternions' four components are spread into the free nodes by least
//! squares on the graph Laplacian (edge weights 1/(|e| (d + d0)), d the distance to
//! the nearest moving node, d0 an eighth of the moving nodes' box diagonal), the
//! Laplacian counted at every node, held or free, then normalised: a discrete
//! biharmonic, which leaves a turning body flat (the nodes next to it turn with
//! it) and spreads the drop to the walls evenly, where harmonic smoothing drops it
//! at the body's corners and bunches it at the walls ([`spread_rotations`]).
//! The translation T = Xd - Q Xu Q* depends on where the origin is, so it is not
//! smoothed itself (Maruyama's point); its coordinate-free form is: each edge
//! carries its neighbour by the edges' mean rotation, and the free nodes solve the
//! Laplacian with those rotated edges on the right. A rigid motion of every
//! prescribed node is then reproduced exactly, whatever the origin.
//!
//! # Formula
//! ```text
//! Q1 = arc(n_u -> n_d),  theta = atan2(sum (a_k x b_k) . n_d, sum a_k . b_k),
//!   a_k, b_k: Q1 e_k^u and e_k^d projected on the plane normal to n_d;  Q2 = (n_d, theta)
//! Q = Q2 Q1,  sign chosen with w >= 0
//! w_ij = 1 / (|x_i - x_j| (d_ij + d0))
//! (L q)_i = q_i - sum_j w_ij q_j / sum_j w_ij
//! q_free = argmin sum_i |(L q)_i|^2   (i over all nodes), then q_i / |q_i|
//! sum_j w_ij (u_i - u_j) = sum_j w_ij (R_ij - I)(x_i - x_j),  R_ij = rot((q_i + q_j)/|.|)
//! x_i' = x_i + u_i
//! ```
//!
//! # References
//! J. A. Samareh, "Application of quaternions for mesh deformation", NASA
//! TM-2002-211646 (2002); D. Maruyama, D. Bailly, G. Carrier, "High-quality mesh
//! deformation using quaternions for orthogonality preservation", AIAA J. 52
//! (2014) 2712-2729; B. T. Helenbrook, "Mesh deformation using the biharmonic
//! operator", Int. J. Numer. Meth. Engng 56 (2003) 1007-1021.

use glam::{DQuat, DVec3};
use rayon::prelude::*;

use crate::fem::{Elements, SolveInfo, Solver};
use crate::linalg::{solve_system, solve_system_to, Bsr};
use crate::motion::facet_normals;
use crate::MorphError;

type V = [f64; 3];

fn vec3(v: V) -> DVec3 {
    DVec3::new(v[0], v[1], v[2])
}

/// The rigid rotation of each prescribed node (`None` for free nodes).
fn boundary_rotations(
    dim: usize,
    points: &[V],
    moved: &[V],
    known: &[Option<V>],
    facets: &[Vec<usize>],
) -> Vec<Option<DQuat>> {
    let before = facet_normals(points, facets);
    let after = facet_normals(moved, facets);
    // Boundary edges, for the twist.
    let mut neighbours: Vec<Vec<usize>> = vec![Vec::new(); points.len()];
    for f in facets {
        let k = f.len();
        let edges = if k == 2 { 1 } else { k };
        for i in 0..edges {
            let (a, b) = (f[i], f[(i + 1) % k]);
            neighbours[a].push(b);
            neighbours[b].push(a);
        }
    }
    (0..points.len())
        .into_par_iter()
        .map(|n| {
            let d = known[n]?;
            if d == [0.0; 3] {
                return Some(DQuat::IDENTITY);
            }
            let (nu, nd) = (vec3(before[n]), vec3(after[n]));
            if !(nu.length() > 0.0 && nd.length() > 0.0) {
                return Some(DQuat::IDENTITY);
            }
            let (nu, nd) = (nu.normalize(), nd.normalize());
            let q1 = DQuat::from_rotation_arc(nu, nd);
            let mut q = q1;
            if dim == 3 {
                let (mut s, mut c) = (0.0, 0.0);
                for &m in &neighbours[n] {
                    if known[m].is_none() {
                        continue;
                    }
                    let eu = q1 * (vec3(points[m]) - vec3(points[n]));
                    let ed = vec3(moved[m]) - vec3(moved[n]);
                    let a = eu - nd * eu.dot(nd);
                    let b = ed - nd * ed.dot(nd);
                    s += a.cross(b).dot(nd);
                    c += a.dot(b);
                }
                if s != 0.0 || c != 0.0 {
                    q = DQuat::from_axis_angle(nd, s.atan2(c)) * q1;
                }
            }
            Some(if q.w < 0.0 { -q } else { q })
        })
        .collect()
}

/// The displacement of every node: `known[n]` for prescribed nodes, propagated to
/// the rest. `facets` are the mesh's boundary facets at `points`.
pub(crate) fn solve(
    points: &[V],
    elements: &Elements,
    known: &[Option<V>],
    facets: &[Vec<usize>],
    solver: Solver,
) -> Result<(Vec<V>, SolveInfo), MorphError> {
    let dim = elements.dim;
    if !known.iter().any(Option::is_some) {
        return Err(MorphError::input("no prescribed nodes".into()));
    }
    if facets.is_empty() {
        return Err(MorphError::input(
            "quaternion propagation needs the mesh's boundary facets".into(),
        ));
    }
    let moved: Vec<V> = points
        .iter()
        .zip(known)
        .map(|(p, k)| match k {
            Some(d) => [p[0] + d[0], p[1] + d[1], p[2] + d[2]],
            None => *p,
        })
        .collect();
    let rotations = boundary_rotations(dim, points, &moved, known, facets);
    propagate(dim, points, &elements.edges, known, &rotations, solver)
}

/// The displacement of every node over the graph `edges`, from each prescribed
/// node's displacement `known[n]` and rotation `rotations[n]` (identity when
/// `None`): the rotations spread to the free nodes by least squares on the
/// Laplacian, then the positions recovered from the edges turned by them.
pub(crate) fn propagate(
    dim: usize,
    points: &[V],
    edges: &[[usize; 2]],
    known: &[Option<V>],
    rotations: &[Option<DQuat>],
    solver: Solver,
) -> Result<(Vec<V>, SolveInfo), MorphError> {
    let n = points.len();
    let held = |m: usize| -> Option<DQuat> {
        known[m]?;
        Some(rotations[m].unwrap_or(DQuat::IDENTITY))
    };
    // Unknowns: free nodes on some edge.
    let mut index = vec![u32::MAX; n];
    let mut unknowns = 0usize;
    for &[a, b] in edges {
        for m in [a, b] {
            if known[m].is_none() && index[m] == u32::MAX {
                index[m] = unknowns as u32;
                unknowns += 1;
            }
        }
    }
    let mut positions = vec![[0.0; 3]; unknowns];
    for m in 0..n {
        if index[m] != u32::MAX {
            positions[index[m] as usize] = points[m];
        }
    }
    let weights = edge_weights(points, edges, known);
    let (spread, first_iterations, direct) = spread_rotations(
        points.len(),
        edges,
        &weights,
        &index,
        unknowns,
        &held,
        solver,
        &positions,
        dim,
    )?;
    let rotation: Vec<DQuat> = (0..n)
        .map(|m| match (held(m), index[m]) {
            (Some(q), _) => q,
            (None, i) if i != u32::MAX => {
                let i = i as usize;
                let q = DQuat::from_xyzw(
                    spread[unknowns + i],
                    spread[2 * unknowns + i],
                    spread[3 * unknowns + i],
                    spread[i],
                );
                if q.length() > 1e-12 {
                    q.normalize()
                } else {
                    DQuat::IDENTITY
                }
            }
            _ => DQuat::IDENTITY,
        })
        .collect();
    // The positions, edge by edge: sum_j w (u_i - u_j) = sum_j w (R_ij - I) e_ij.
    let items: Vec<Vec<u32>> = edges
        .par_iter()
        .map(|&[a, b]| {
            [index[a], index[b]]
                .into_iter()
                .filter(|&i| i != u32::MAX)
                .collect()
        })
        .collect();
    let mut k = Bsr::pattern(unknowns, 1, &items);
    drop(items);
    let mut rhs = vec![0.0; 3 * unknowns];
    for (&[a, b], &w) in edges.iter().zip(&weights) {
        let mean = rotation[a] + rotation[b];
        let mean = if mean.length() > 1e-12 {
            mean.normalize()
        } else {
            rotation[a]
        };
        for (i, j) in [(a, b), (b, a)] {
            let ii = index[i];
            if ii == u32::MAX {
                continue;
            }
            k.block(ii, ii)[0] += w;
            if index[j] != u32::MAX {
                k.block(ii, index[j])[0] -= w;
            }
            let e = vec3(points[i]) - vec3(points[j]);
            let turned = mean * e - e;
            let mut add = [turned.x, turned.y, turned.z];
            if let (u32::MAX, Some(d)) = (index[j], known[j]) {
                for c in 0..3 {
                    add[c] += d[c];
                }
            }
            for c in 0..3 {
                rhs[c * unknowns + ii as usize] += w * add[c];
            }
        }
    }
    let (u, second_iterations, _) = solve_system(&k, &rhs, 3, solver, &positions, dim)?;
    let displacement: Vec<V> = (0..n)
        .map(|m| match (known[m], index[m]) {
            (Some(d), _) => d,
            (None, i) if i != u32::MAX => {
                let i = i as usize;
                let mut d = [u[i], u[unknowns + i], u[2 * unknowns + i]];
                if dim == 2 {
                    d[2] = 0.0;
                }
                d
            }
            _ => [0.0; 3],
        })
        .collect();
    Ok((
        displacement,
        SolveInfo {
            max_reaction: 0.0,
            unknowns: 7 * unknowns,
            direct,
            iterations: first_iterations + second_iterations,
        },
    ))
}

/// The four components of the free nodes' quaternions (component-major), the
/// minimiser of sum_i (L q)_i^2 over every node i with the held ones fixed, L the
/// Laplacian with rows normalised (1 on the diagonal). Harmonic smoothing (L q = 0
/// at the free nodes only) drops the rotation at a body's corners within a
/// cell or two and, with weights stiff near the body, bunches the rest of the
/// drop at the far walls: the gmsh block's triangles and tetrahedra folded by 60
/// degrees, the tetrahedra in cells 6 to 8 units out. With the rows at the held
/// nodes in the sum the field leaves the body flat and spreads its drop evenly
/// (a discrete biharmonic, Helenbrook's operator for mesh motion).
#[allow(clippy::too_many_arguments)]
fn spread_rotations(
    n: usize,
    edges: &[[usize; 2]],
    weights: &[f64],
    index: &[u32],
    unknowns: usize,
    held: &(dyn Fn(usize) -> Option<DQuat> + Sync),
    solver: Solver,
    positions: &[V],
    dim: usize,
) -> Result<(Vec<f64>, usize, bool), MorphError> {
    let mut neighbours: Vec<Vec<(u32, f64)>> = vec![Vec::new(); n];
    for (&[a, b], &w) in edges.iter().zip(weights) {
        neighbours[a].push((b as u32, w));
        neighbours[b].push((a as u32, w));
    }
    // Each node's row of the normalised Laplacian: itself 1, each neighbour
    // -w / sum w (empty for a node on no weighted edge).
    let rows: Vec<Vec<(usize, f64)>> = (0..n)
        .into_par_iter()
        .map(|i| {
            let total: f64 = neighbours[i].iter().map(|x| x.1).sum();
            if total.is_nan() || total <= 0.0 {
                return Vec::new();
            }
            std::iter::once((i, 1.0))
                .chain(neighbours[i].iter().map(|&(j, w)| (j as usize, -w / total)))
                .collect()
        })
        .collect();
    drop(neighbours);
    let items: Vec<Vec<u32>> = rows
        .par_iter()
        .map(|row| {
            row.iter()
                .map(|&(j, _)| index[j])
                .filter(|&j| j != u32::MAX)
                .collect()
        })
        .collect();
    let mut k = Bsr::pattern(unknowns, 1, &items);
    drop(items);
    let mut rhs = vec![0.0; 4 * unknowns];
    for coefficients in &rows {
        let mut fixed = [0.0; 4];
        for &(m, c) in coefficients {
            if let (u32::MAX, Some(q)) = (index[m], held(m)) {
                for (f, v) in fixed.iter_mut().zip([q.w, q.x, q.y, q.z]) {
                    *f += c * v;
                }
            }
        }
        for &(a, ca) in coefficients {
            let ia = index[a];
            if ia == u32::MAX {
                continue;
            }
            for &(b, cb) in coefficients {
                let ib = index[b];
                if ib != u32::MAX {
                    k.block(ia, ib)[0] += ca * cb;
                }
            }
            for (c, f) in fixed.iter().enumerate() {
                rhs[c * unknowns + ia as usize] -= ca * f;
            }
        }
    }
    // A smooth field needs no more: 1e-6 and 1e-10 gave the same cells on the
    // 100 k wing, in half the iterations (the squared operator converges slowly).
    solve_system_to(&k, &rhs, 4, solver, positions, dim, 1e-6)
}

/// Edge weights 1/(|e| (d + d0)), d the edge midpoint's distance to the nearest
/// moving node (at least half the edge), d0 below: stiffer near the moving
/// boundary, so the region
/// next to a turning body turns with it instead of shearing at its corners.
/// Measured on the survey's block turned 90 degrees (harmonic smoothing then):
/// d^0 folded 10 quads (2D) and 56 hexahedra (3D), d^1 none, d^2 turned the far
/// field too and folded ~200.
fn edge_weights(points: &[V], edges: &[[usize; 2]], known: &[Option<V>]) -> Vec<f64> {
    let moving: Vec<V> = (0..points.len())
        .filter(|&n| known[n].is_some_and(|d| d != [0.0; 3]))
        .map(|n| points[n])
        .collect();
    let tree: Option<kiddo::ImmutableKdTree<f64, 3>> =
        (!moving.is_empty()).then(|| kiddo::ImmutableKdTree::new_from_slice(&moving));
    // The floor a quarter of the moving nodes' half-diagonal: without it the first
    // layer's stiffness is set by its cells' size (coarse cells next to a body made
    // it soft), and the gmsh block's tetrahedra folded in the far field at 90.
    let floor = if moving.is_empty() {
        0.0
    } else {
        let (lo, hi) = crate::delaunay::bounds(&moving);
        0.125 * meshmorph_core::vec3::norm(meshmorph_core::vec3::sub(hi, lo))
    };
    edges
        .par_iter()
        .map(|&[a, b]| {
            let l = meshmorph_core::vec3::norm(meshmorph_core::vec3::sub(points[a], points[b]));
            if l.is_nan() || l <= 0.0 {
                return 0.0;
            }
            let near = tree.as_ref().map_or(1.0, |t| {
                let m = [0, 1, 2].map(|k| 0.5 * (points[a][k] + points[b][k]));
                t.nearest_one::<kiddo::SquaredEuclidean>(&m)
                    .distance
                    .sqrt()
                    .max(0.5 * l)
            });
            1.0 / (l * (near + floor))
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use meshmorph_core::{CellBlock, CellType, Mesh, MeshParts};

    /// A 2 x 2 x 2 block of hexahedra whose whole boundary turns 30 degrees about
    /// an axis off the origin and moves: the centre node follows rigidly, and the
    /// answer does not change when the origin of coordinates does.
    #[test]
    fn a_rigid_motion_is_reproduced_whatever_the_origin() {
        let run = |offset: f64| {
            let n = 3;
            let points: Vec<V> = (0..27)
                .map(|k| {
                    [
                        (k % n) as f64 + offset,
                        ((k / n) % n) as f64 - offset,
                        (k / n / n) as f64 + 2.0 * offset,
                    ]
                })
                .collect();
            let mut conn = Vec::new();
            for kz in 0..2 {
                for j in 0..2 {
                    for i in 0..2 {
                        let at = |i: usize, j: usize, k: usize| k * 9 + j * 3 + i;
                        conn.extend([
                            at(i, j, kz),
                            at(i + 1, j, kz),
                            at(i + 1, j + 1, kz),
                            at(i, j + 1, kz),
                            at(i, j, kz + 1),
                            at(i + 1, j, kz + 1),
                            at(i + 1, j + 1, kz + 1),
                            at(i, j + 1, kz + 1),
                        ]);
                    }
                }
            }
            let mesh = Mesh::try_new(MeshParts {
                points: points.clone(),
                cells: vec![CellBlock::new(CellType::Hexahedron, conn).expect("hexes")],
                ..MeshParts::default()
            })
            .expect("mesh");
            let facets = crate::boundary_facets(&mesh);
            let q = DQuat::from_axis_angle(DVec3::new(1.0, 2.0, 2.0).normalize(), 0.5);
            let shift = DVec3::new(0.3, -0.2, 0.1);
            let pivot = DVec3::new(1.0 + offset, 1.0 - offset, 1.0 + 2.0 * offset);
            let rigid = |p: V| {
                let x = q * (vec3(p) - pivot) + pivot + shift;
                [x.x, x.y, x.z]
            };
            let known: Vec<Option<V>> = points
                .iter()
                .enumerate()
                .map(|(i, p)| (i != 13).then(|| meshmorph_core::vec3::sub(rigid(*p), *p)))
                .collect();
            let elements = Elements::of(&mesh);
            let (d, _) = solve(&points, &elements, &known, &facets, Solver::Direct).expect("solve");
            let want = meshmorph_core::vec3::sub(rigid(points[13]), points[13]);
            (d[13], want)
        };
        let (at_zero, want) = run(0.0);
        for k in 0..3 {
            assert!(
                (at_zero[k] - want[k]).abs() < 1e-12,
                "{at_zero:?} vs {want:?}"
            );
        }
        let (shifted, want) = run(10.0);
        for k in 0..3 {
            assert!(
                (shifted[k] - want[k]).abs() < 1e-9,
                "{shifted:?} vs {want:?}"
            );
            assert!((shifted[k] - at_zero[k]).abs() < 1e-9);
        }
    }
}

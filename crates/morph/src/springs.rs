//! The spring analogies' element matrices: the mesh as a network of springs whose
//! equilibrium, with the boundary displaced, places the free nodes.
//!
//! # Formulas
//! ```text
//! linear (Batina):        k_ij = 1 / l_ij on every edge, u_i - u_j resisted alike in
//!                         every direction (K = k [I -I; -I I])
//! torsional (Farhat):     at every corner of a 2D cell, C = 1 / sin^2(theta) and
//!                         K = C R^T R, R the gradient of the corner's angle theta in
//!                         the three nodes' coordinates; in 3D (Degand and Farhat) the
//!                         same at the corners of 12 triangles per tetrahedron (vertex
//!                         i, its foot P on the opposite face, P's foot Q on each of that
//!                         face's edges), P and Q moving with the face's nodes; a
//!                         hexahedron's springs sit in its eight corner tetrahedra
//! semi-torsional (Zeng and Ethier):
//!                         k_ij = (1 / l_ij) (1 + c sum_m 1 / sin^2(theta_m)),
//!                         theta_m the angle facing edge ij in each triangle an
//!                         element face makes with it (a triangle face: itself; a
//!                         quad face (i, j, k, l): (i, j, k) and (i, j, l)), summed over
//!                         the elements' own faces
//! ball-vertex (Bottasso, Detomi and Serra):
//!                         linear springs, and from every element vertex i a spring to
//!                         its foot P = sum_a w_a x_a on the opposite face (simplex) or
//!                         on the plane of its neighbours (box corner), stiffness 1 / h
//!                         (h = |x_i - P|) along n = (x_i - P) / h:
//!                         K = (1 / h) (a a^T) (x) (n n^T), a = (1, -w_1, .., -w_d)
//! ortho-semi-torsional (Markou et al.):
//!                         semi-torsional edges with c = k2, and the ball-vertex's
//!                         orthogonal springs scaled by k1
//! ```
//! The semi-torsional sum is written with the edge's linear stiffness as a factor, so
//! that a mesh scaled by any length keeps the same motion (Zeng and Ethier add the
//! dimensionless torsional term to 1 / l directly). Ortho-semi-torsional is read as
//! the composition above; the paper's exact weighting of its two terms is not at
//! hand.
//!
//! # References
//! J. T. Batina, "Unsteady Euler airfoil solutions using unstructured dynamic meshes",
//! AIAA J. 28 (1990) 1381-1388.
//! C. Farhat, C. Degand, B. Koobus, M. Lesoinne, "Torsional springs for
//! two-dimensional dynamic unstructured fluid meshes", Comput. Methods Appl. Mech.
//! Engrg. 163 (1998) 231-245.
//! C. Degand, C. Farhat, "A three-dimensional torsional spring analogy method for
//! unstructured dynamic meshes", Computers & Structures 80 (2002) 305-316.
//! D. Zeng, C. R. Ethier, "A semi-torsional spring analogy model for updating
//! unstructured meshes in 3D moving domains", Finite Elem. Anal. Des. 41 (2005)
//! 1118-1139.
//! C. L. Bottasso, D. Detomi, R. Serra, "The ball-vertex method: a new simple spring
//! analogy method for unstructured dynamic meshes", Comput. Methods Appl. Mech.
//! Engrg. 194 (2005) 4244-4264.
//! G. A. Markou, Z. S. Mouroutis, D. C. Charmpis, M. Papadrakakis, "The
//! ortho-semi-torsional (OST) spring analogy method for 3D mesh moving boundary
//! problems", Comput. Methods Appl. Mech. Engrg. 196 (2007) 747-765.

// Small dense element matrices: index loops read as the formulas do.
#![allow(clippy::needless_range_loop)]

use rayon::prelude::*;

use crate::elements::Elements;
use meshmorph_core::vec3::{cross, dot, sub};

type V = [f64; 3];

/// The smallest sin^2 an angle may count with (a collapsed corner).
const SIN2_FLOOR: f64 = 1e-12;

/// The hexahedron's faces (VTK order), for the semi-torsional angles.
const HEX_FACES: [[usize; 4]; 6] = [
    [0, 1, 2, 3],
    [4, 5, 6, 7],
    [0, 1, 5, 4],
    [1, 2, 6, 5],
    [2, 3, 7, 6],
    [3, 0, 4, 7],
];

/// Each corner's three neighbours along the hexahedron's edges (VTK order).
pub(crate) const HEX_NEIGHBOURS: [[usize; 3]; 8] = [
    [1, 3, 4],
    [2, 0, 5],
    [3, 1, 6],
    [0, 2, 7],
    [7, 5, 0],
    [4, 6, 1],
    [5, 7, 2],
    [6, 4, 3],
];

/// 1 / sin^2 of the angle at `c` in the triangle (a, b, c).
fn inverse_sin2_at(points: &[V], a: usize, b: usize, c: usize) -> f64 {
    let u = sub(points[a], points[c]);
    let v = sub(points[b], points[c]);
    let w = cross(u, v);
    let (uu, vv) = (dot(u, u), dot(v, v));
    if uu == 0.0 || vv == 0.0 {
        return 1.0 / SIN2_FLOOR;
    }
    1.0 / (dot(w, w) / (uu * vv)).max(SIN2_FLOOR)
}

/// Per edge of `elements.edges`: sum_m 1 / sin^2(theta_m) over the angles that face
/// it in the elements' faces.
pub(crate) fn opposite_angle_terms(points: &[V], elements: &Elements) -> Vec<f64> {
    let edges = &elements.edges;
    let count = elements.simplices.len() + elements.boxes.len();
    let dim = elements.dim;
    let face_terms = |face: &[usize], out: &mut Vec<f64>| {
        let m = face.len();
        for j in 0..m {
            let (a, b) = (face[j], face[(j + 1) % m]);
            let Ok(e) = edges.binary_search(&[a.min(b), a.max(b)]) else {
                continue;
            };
            for &c in face {
                if c != a && c != b {
                    out[e] += inverse_sin2_at(points, a, b, c);
                }
            }
        }
    };
    (0..count)
        .into_par_iter()
        .fold(
            || vec![0.0; edges.len()],
            |mut out, e| {
                if e < elements.simplices.len() {
                    let s = &elements.simplices[e];
                    if dim == 2 {
                        face_terms(&s[..3], &mut out);
                    } else {
                        for skip in 0..4 {
                            let face: Vec<usize> =
                                (0..4).filter(|&k| k != skip).map(|k| s[k]).collect();
                            face_terms(&face, &mut out);
                        }
                    }
                } else {
                    let b = &elements.boxes[e - elements.simplices.len()];
                    if dim == 2 {
                        face_terms(&b[..4], &mut out);
                    } else {
                        for f in HEX_FACES {
                            face_terms(&f.map(|k| b[k]), &mut out);
                        }
                    }
                }
                out
            },
        )
        .reduce(
            || vec![0.0; edges.len()],
            |mut a, b| {
                for (x, y) in a.iter_mut().zip(b) {
                    *x += y;
                }
                a
            },
        )
}

/// The ball-vertex springs' (vertex, face nodes...) items: `dim + 1` nodes each,
/// the vertex first.
pub(crate) fn ball_items(elements: &Elements) -> Vec<[usize; 4]> {
    let dim = elements.dim;
    let mut items = Vec::new();
    for s in &elements.simplices {
        for v in 0..=dim {
            let mut item = [s[v], 0, 0, 0];
            let mut at = 1;
            for k in 0..=dim {
                if k != v {
                    item[at] = s[k];
                    at += 1;
                }
            }
            items.push(item);
        }
    }
    for b in &elements.boxes {
        if dim == 2 {
            for k in 0..4 {
                items.push([b[k], b[(k + 1) % 4], b[(k + 3) % 4], 0]);
            }
        } else {
            for (k, n) in HEX_NEIGHBOURS.iter().enumerate() {
                items.push([b[k], b[n[0]], b[n[1]], b[n[2]]]);
            }
        }
    }
    items
}

/// The linear spring of stiffness `k` between two nodes, every direction alike
/// (`dim` dofs per node).
pub(crate) fn isotropic_edge(k: f64, dim: usize) -> Vec<f64> {
    let w = 2 * dim;
    let mut m = vec![0.0; w * w];
    for a in 0..2 {
        for b in 0..2 {
            let sign = if a == b { k } else { -k };
            for i in 0..dim {
                m[(a * dim + i) * w + b * dim + i] = sign;
            }
        }
    }
    m
}

/// The ball-vertex spring of `item` (vertex, then its face's `dim` nodes), scaled by
/// `scale`; zero when the vertex lies on its face's plane (no direction to resist).
pub(crate) fn ball_matrix(points: &[V], item: &[usize], dim: usize, scale: f64) -> Vec<f64> {
    let x = points[item[0]];
    let face = &item[1..=dim];
    let origin = points[face[0]];
    // Foot of x on the face's affine hull: origin + sum_j t_j e_j.
    let e: Vec<V> = face[1..].iter().map(|&f| sub(points[f], origin)).collect();
    let r = sub(x, origin);
    let t: Vec<f64> = if dim == 2 {
        let ee = dot(e[0], e[0]);
        if ee == 0.0 {
            return vec![0.0; ((dim + 1) * dim).pow(2)];
        }
        vec![dot(r, e[0]) / ee]
    } else {
        let (g00, g01, g11) = (dot(e[0], e[0]), dot(e[0], e[1]), dot(e[1], e[1]));
        let det = g00 * g11 - g01 * g01;
        if det.abs() <= 1e-14 * g00 * g11 {
            return vec![0.0; ((dim + 1) * dim).pow(2)];
        }
        let (r0, r1) = (dot(r, e[0]), dot(r, e[1]));
        vec![(g11 * r0 - g01 * r1) / det, (g00 * r1 - g01 * r0) / det]
    };
    let mut foot = origin;
    for (tj, ej) in t.iter().zip(&e) {
        for k in 0..3 {
            foot[k] += tj * ej[k];
        }
    }
    let n = sub(x, foot);
    let h = dot(n, n).sqrt();
    let w = (dim + 1) * dim;
    let mut m = vec![0.0; w * w];
    if !(h > 0.0 && h.is_finite()) {
        return m;
    }
    let n = [n[0] / h, n[1] / h, n[2] / h];
    let mut a = vec![1.0, -(1.0 - t.iter().sum::<f64>())];
    a.extend(t.iter().map(|tj| -tj));
    let k = scale / h;
    for p in 0..=dim {
        for q in 0..=dim {
            for i in 0..dim {
                for j in 0..dim {
                    m[(p * dim + i) * w + q * dim + j] = k * a[p] * a[q] * n[i] * n[j];
                }
            }
        }
    }
    m
}

/// Farhat's torsional spring at the corner (v; j, k) of a 2D cell: two dofs per
/// node, nodes v, j, k.
pub(crate) fn torsional_corner(points: &[V], [v, j, k]: [usize; 3]) -> Vec<f64> {
    let a = sub(points[j], points[v]);
    let b = sub(points[k], points[v]);
    let (aa, bb) = (a[0] * a[0] + a[1] * a[1], b[0] * b[0] + b[1] * b[1]);
    let cross = a[0] * b[1] - a[1] * b[0];
    let sin2 = (cross * cross / (aa * bb)).max(SIN2_FLOOR);
    let c = 1.0 / sin2;
    let rj = [a[1] / aa, -a[0] / aa];
    let rk = [-b[1] / bb, b[0] / bb];
    let r = [
        -(rj[0] + rk[0]),
        -(rj[1] + rk[1]),
        rj[0],
        rj[1],
        rk[0],
        rk[1],
    ];
    let mut m = vec![0.0; 36];
    for p in 0..6 {
        for q in 0..6 {
            m[p * 6 + q] = c * r[p] * r[q];
        }
    }
    m
}

/// The tetrahedra Degand and Farhat's torsional springs sit in: every tet, and for a
/// hexahedron the tet at each corner (the corner and its three neighbours).
pub(crate) fn torsion_tets(elements: &Elements) -> Vec<[usize; 4]> {
    let mut tets: Vec<[usize; 4]> = elements.simplices.clone();
    for b in &elements.boxes {
        for (k, n) in HEX_NEIGHBOURS.iter().enumerate() {
            tets.push([b[k], b[n[0]], b[n[1]], b[n[2]]]);
        }
    }
    tets
}

/// The gradient of the angle at `v` between the arms to `p` and `q` with respect
/// to the three points (v, p, q): d theta / d p = -n_p / |p - v|, n_p the unit vector
/// in the triangle's plane normal to the arm, toward the other arm; `None` when an
/// arm has no length or the arms are parallel.
fn angle_gradient(v: V, p: V, q: V) -> Option<([V; 3], f64)> {
    let (a, b) = (sub(p, v), sub(q, v));
    let (la, lb) = (dot(a, a).sqrt(), dot(b, b).sqrt());
    if la == 0.0 || lb == 0.0 {
        return None;
    }
    let (ua, ub) = (
        [a[0] / la, a[1] / la, a[2] / la],
        [b[0] / lb, b[1] / lb, b[2] / lb],
    );
    let c = dot(ua, ub);
    let sin2 = (1.0 - c * c).max(0.0);
    if sin2 <= SIN2_FLOOR {
        return None;
    }
    let s = sin2.sqrt();
    // n_a = (b^ - c a^) / sin, n_b = (a^ - c b^) / sin.
    let na: V = std::array::from_fn(|k| (ub[k] - c * ua[k]) / s);
    let nb: V = std::array::from_fn(|k| (ua[k] - c * ub[k]) / s);
    let gp: V = std::array::from_fn(|k| -na[k] / la);
    let gq: V = std::array::from_fn(|k| -nb[k] / lb);
    let gv: V = std::array::from_fn(|k| -(gp[k] + gq[k]));
    Some(([gv, gp, gq], sin2))
}

/// Degand and Farhat's torsional springs in one tetrahedron (12 triangles): for each
/// vertex i and each edge (j, k) of the opposite face, the triangle (i, P, Q) with P
/// the foot of i on the face's plane and Q its foot on the edge's line (the
/// triangle lies in the plane through i normal to the edge); a spring of stiffness
/// 1 / sin^2 at each of its three corners, P and Q moving with the face's nodes
/// through their (frozen) barycentric weights. Three dofs per node, nodes as given.
pub(crate) fn torsional_tet(points: &[V], tet: [usize; 4]) -> Vec<f64> {
    let mut m = vec![0.0; 144];
    let x = |k: usize| points[tet[k]];
    for i in 0..4 {
        let face: Vec<usize> = (0..4).filter(|&k| k != i).collect();
        // Foot P of x_i on the face's plane, as weights over the face's corners.
        let (o, e1, e2) = (
            x(face[0]),
            sub(x(face[1]), x(face[0])),
            sub(x(face[2]), x(face[0])),
        );
        let r = sub(x(i), o);
        let (g00, g01, g11) = (dot(e1, e1), dot(e1, e2), dot(e2, e2));
        let det = g00 * g11 - g01 * g01;
        if det <= 1e-14 * g00 * g11 {
            continue;
        }
        let (r0, r1) = (dot(r, e1), dot(r, e2));
        let (t1, t2) = ((g11 * r0 - g01 * r1) / det, (g00 * r1 - g01 * r0) / det);
        let mut wp = [0.0; 4];
        wp[face[0]] = 1.0 - t1 - t2;
        wp[face[1]] = t1;
        wp[face[2]] = t2;
        let foot_p: V = std::array::from_fn(|k| o[k] + t1 * e1[k] + t2 * e2[k]);
        for (a, b) in [(0, 1), (1, 2), (2, 0)] {
            let (j, k) = (face[a], face[b]);
            let edge = sub(x(k), x(j));
            let ee = dot(edge, edge);
            if ee == 0.0 {
                continue;
            }
            let t = dot(sub(x(i), x(j)), edge) / ee;
            let mut wq = [0.0; 4];
            wq[j] = 1.0 - t;
            wq[k] = t;
            let foot_q: V = std::array::from_fn(|c| x(j)[c] + t * edge[c]);
            let mut wi = [0.0; 4];
            wi[i] = 1.0;
            let triangle = [(x(i), wi), (foot_p, wp), (foot_q, wq)];
            for corner in 0..3 {
                let (v, p, q) = (
                    triangle[corner],
                    triangle[(corner + 1) % 3],
                    triangle[(corner + 2) % 3],
                );
                let Some((grad, sin2)) = angle_gradient(v.0, p.0, q.0) else {
                    continue;
                };
                // R over the tet's 12 dofs: each point's gradient spread by its weights.
                let mut row = [0.0; 12];
                for (g, w) in grad.iter().zip([v.1, p.1, q.1]) {
                    for node in 0..4 {
                        for c in 0..3 {
                            row[node * 3 + c] += w[node] * g[c];
                        }
                    }
                }
                let stiffness = 1.0 / sin2;
                for a in 0..12 {
                    for b in 0..12 {
                        m[a * 12 + b] += stiffness * row[a] * row[b];
                    }
                }
            }
        }
    }
    m
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A vertex 2 above a triangle's plane, its foot inside: stiffness 1/2 along z,
    /// the foot's weights its barycentric coordinates.
    #[test]
    fn the_ball_vertex_spring_pulls_along_the_normal_through_the_foot() {
        let points = [
            [0.2, 0.3, 2.0],
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
        ];
        let m = ball_matrix(&points, &[0, 1, 2, 3], 3, 1.0);
        let w = 12;
        // z-z entry of the vertex: k a0 a0 = 0.5.
        assert!((m[2 * w + 2] - 0.5).abs() < 1e-15);
        // vertex z against node 2's z: -k w(2) = -0.5 * 0.2.
        assert!((m[2 * w + 2 * 3 + 2] + 0.1).abs() < 1e-15);
        // nothing in x or y: the normal is z.
        assert!(m[0].abs() < 1e-15 && m[w + 1].abs() < 1e-15);
        // a rigid translation costs nothing: each row sums to 0 over the nodes.
        for row in 0..w {
            let s: f64 = (0..4).map(|q| m[row * w + q * 3 + 2]).sum();
            assert!(s.abs() < 1e-15, "row {row}: {s}");
        }
    }

    /// The torsional tet's matrix has the rigid motions in its null space (a
    /// translation, an infinitesimal rotation) and resists a vertex pushed toward its
    /// face; the angle gradient matches finite differences.
    #[test]
    fn degand_farhat_springs_ignore_rigid_motion_and_resist_collapse() {
        let points = [
            [0.1, 0.0, 0.0],
            [1.0, 0.2, 0.0],
            [0.3, 0.9, 0.1],
            [0.2, 0.3, 0.8],
        ];
        let m = torsional_tet(&points, [0, 1, 2, 3]);
        let apply = |u: &[f64; 12]| -> Vec<f64> {
            (0..12)
                .map(|a| (0..12).map(|b| m[a * 12 + b] * u[b]).sum())
                .collect()
        };
        let size = m.iter().fold(0f64, |a, v| a.max(v.abs()));
        let translation = [
            0.3, -0.2, 0.5, 0.3, -0.2, 0.5, 0.3, -0.2, 0.5, 0.3, -0.2, 0.5,
        ];
        let w = [0.2, -0.4, 0.7];
        let mut rotation = [0.0; 12];
        for n in 0..4 {
            let p = points[n];
            let r = cross(w, p);
            rotation[n * 3..n * 3 + 3].copy_from_slice(&r);
        }
        for u in [translation, rotation] {
            let f = apply(&u);
            assert!(f.iter().all(|v| v.abs() < 1e-12 * size), "{f:?}");
        }
        // Vertex 3 pushed straight down toward its face costs energy.
        let mut down = [0.0; 12];
        down[11] = -1.0;
        let energy: f64 = apply(&down).iter().zip(&down).map(|(a, b)| a * b).sum();
        assert!(energy > 0.1, "{energy}");
        // The angle gradient against central differences.
        let (v, p, q) = ([0.0, 0.0, 0.0], [1.0, 0.1, 0.2], [0.3, 0.8, -0.1]);
        let angle = |v: V, p: V, q: V| {
            let (a, b) = (sub(p, v), sub(q, v));
            (dot(a, b) / (dot(a, a) * dot(b, b)).sqrt()).acos()
        };
        let (grad, _) = angle_gradient(v, p, q).expect("angle");
        let h = 1e-6;
        for (which, g) in grad.iter().enumerate() {
            for c in 0..3 {
                let mut pts = [v, p, q];
                pts[which][c] += h;
                let up = angle(pts[0], pts[1], pts[2]);
                pts[which][c] -= 2.0 * h;
                let dn = angle(pts[0], pts[1], pts[2]);
                assert!(((up - dn) / (2.0 * h) - g[c]).abs() < 1e-8);
            }
        }
    }

    #[test]
    fn the_angle_facing_an_edge_is_counted_once_per_face() {
        // One right isosceles triangle: the edge 0-1 faces the right angle at 2
        // (1 / sin^2 = 1); the others face 45 degrees (2).
        let elements = Elements {
            dim: 2,
            simplices: vec![[0, 1, 2, 0]],
            boxes: vec![],
            edges: vec![[0, 1], [0, 2], [1, 2]],
            corners: vec![],
            structure: None,
            cells: vec![],
            materials: vec![],
        };
        let points = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 0.0]];
        let t = opposite_angle_terms(&points, &elements);
        for (got, want) in t.iter().zip([1.0, 2.0, 2.0]) {
            assert!((got - want).abs() < 1e-12, "{t:?}");
        }
    }
}

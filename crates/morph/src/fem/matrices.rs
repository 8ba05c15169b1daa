//! Element matrices: shape-function gradients at the quadrature points, each
//! element's coefficient (E or gamma) from its strategy, and its stiffness or
//! diffusion matrix (the formulas are in the module doc of [`super`]).

// Small dense element matrices: index loops read as the formulas do.
#![allow(clippy::needless_range_loop)]

use super::*;

/// Shape-function gradients (physical) and weights at the element's quadrature
/// points: `(gradients per node, weight)` for each point.
pub(super) fn gradients(
    points: &[V],
    nodes: &[usize],
    dim: usize,
    simplex: bool,
) -> Vec<(Vec<V>, f64)> {
    let n = nodes.len();
    // Reference gradients per quadrature point.
    let (reference, weights): (Vec<Vec<V>>, Vec<f64>) = if simplex {
        let mut g = vec![[0.0; 3]; n];
        for k in 0..dim {
            g[0][k] = -1.0;
            g[k + 1][k] = 1.0;
        }
        let fact = if dim == 2 { 0.5 } else { 1.0 / 6.0 };
        (vec![g], vec![fact])
    } else {
        let a = 1.0 / 3f64.sqrt();
        let corners: &[[f64; 3]] = if dim == 2 {
            &[
                [-1.0, -1.0, 0.0],
                [1.0, -1.0, 0.0],
                [1.0, 1.0, 0.0],
                [-1.0, 1.0, 0.0],
            ]
        } else {
            &[
                [-1.0, -1.0, -1.0],
                [1.0, -1.0, -1.0],
                [1.0, 1.0, -1.0],
                [-1.0, 1.0, -1.0],
                [-1.0, -1.0, 1.0],
                [1.0, -1.0, 1.0],
                [1.0, 1.0, 1.0],
                [-1.0, 1.0, 1.0],
            ]
        };
        let scale = if dim == 2 { 0.25 } else { 0.125 };
        let mut refs = Vec::new();
        for q in corners {
            let xi = q.map(|c| c * a);
            let g: Vec<V> = corners
                .iter()
                .map(|c| {
                    let f = |k: usize| 1.0 + c[k] * xi[k];
                    if dim == 2 {
                        [scale * c[0] * f(1), scale * c[1] * f(0), 0.0]
                    } else {
                        [
                            scale * c[0] * f(1) * f(2),
                            scale * c[1] * f(0) * f(2),
                            scale * c[2] * f(0) * f(1),
                        ]
                    }
                })
                .collect();
            refs.push(g);
        }
        let w = vec![1.0; refs.len()];
        (refs, w)
    };
    reference
        .into_iter()
        .zip(weights)
        .map(|(g, w)| {
            // J[a][b] = d x_a / d xi_b.
            let mut j = [[0.0; 3]; 3];
            for (k, &node) in nodes.iter().enumerate() {
                for a in 0..dim {
                    for b in 0..dim {
                        j[a][b] += points[node][a] * g[k][b];
                    }
                }
            }
            let (inv, det) = invert(&j, dim).unwrap_or(([[0.0; 3]; 3], 0.0));
            // grad N = J^-T grad_xi N.
            let phys: Vec<V> = g
                .iter()
                .map(|r| {
                    let mut out = [0.0; 3];
                    for a in 0..dim {
                        for b in 0..dim {
                            out[a] += inv[b][a] * r[b];
                        }
                    }
                    out
                })
                .collect();
            (phys, w * det.abs())
        })
        .collect()
}

/// Per-element coefficient (E or gamma) for the strategy.
pub(super) fn coefficients(
    method: &Physical,
    points: &[V],
    elements: &Elements,
    sources: &[usize],
) -> Vec<f64> {
    let n = elements.count();
    let sizes = || -> Vec<f64> {
        (0..n)
            .into_par_iter()
            .map(|e| {
                element_size(
                    points,
                    elements.nodes(e),
                    elements.dim,
                    e < elements.simplices.len(),
                )
            })
            .collect()
    };
    let length = mesh_size(points);
    let by_volume = |q: f64| {
        let s = sizes();
        let mean = s.iter().sum::<f64>() / s.len().max(1) as f64;
        s.iter()
            .map(|v| (mean / v.max(f64::MIN_POSITIVE)).powf(q))
            .collect::<Vec<f64>>()
    };
    let by_distance = |f: &dyn Fn(f64) -> f64| {
        distances(points, elements, sources)
            .iter()
            .map(|d| f(d.max(1e-9 * length)))
            .collect::<Vec<f64>>()
    };
    match method {
        Physical::Elastic { stiffness, .. } => match *stiffness {
            Stiffness::Uniform => vec![1.0; n],
            Stiffness::InverseVolume { exponent } => by_volume(exponent),
            Stiffness::InverseDistance { exponent } => {
                by_distance(&|d| (length / d).powf(exponent))
            }
            Stiffness::Masud => {
                let s = sizes();
                let (lo, hi) = s.iter().fold((f64::INFINITY, 0f64), |(lo, hi), v| {
                    (lo.min(*v), hi.max(*v))
                });
                s.iter()
                    .map(|v| 1.0 + (1.0 - lo / hi) * hi / v.max(f64::MIN_POSITIVE))
                    .collect()
            }
            // The second step's coefficients come from `solve`.
            Stiffness::StrainEnergy { .. } => vec![1.0; n],
        },
        Physical::Laplacian { diffusivity } => match *diffusivity {
            Diffusivity::Uniform => vec![1.0; n],
            Diffusivity::Distance { exponent } => by_distance(&|d| (length / d).powf(exponent)),
            Diffusivity::DistanceQuadratic { exponent } => {
                by_distance(&|d| (length / d).powf(2.0 * exponent))
            }
            Diffusivity::DistanceExponential { exponent } => {
                by_distance(&|d| (-exponent * d / length).exp())
            }
            Diffusivity::InverseVolume { exponent } => by_volume(exponent),
        },
        _ => vec![1.0; n],
    }
}

/// One element's matrix, row-major over its nodes' dofs (node-major, `dim` per
/// node for elasticity, one for the scalar problems).
pub(super) fn element_matrix(
    method: &Physical,
    points: &[V],
    elements: &Elements,
    e: usize,
    coefficient: f64,
) -> Vec<f64> {
    let dim = elements.dim;
    let nodes = elements.nodes(e);
    let n = nodes.len();
    let quadrature = gradients(points, nodes, dim, e < elements.simplices.len());
    match method {
        Physical::Elastic { poisson, .. } => {
            let (e_mod, nu, thickness) = match elements.materials.get(e) {
                Some(m) => (coefficient * m.youngs_modulus, m.poisson, m.thickness),
                None => (coefficient, *poisson, 1.0),
            };
            let e_mod = if dim == 2 { e_mod * thickness } else { e_mod };
            let m = n * dim;
            let mut k = vec![0.0; m * m];
            // Material matrix in Voigt order: 2D (xx, yy, xy) plane stress, 3D
            // (xx, yy, zz, yz, xz, xy).
            let (q, s): (Vec<f64>, usize) = if dim == 2 {
                let c = e_mod / (1.0 - nu * nu);
                (
                    vec![
                        c,
                        c * nu,
                        0.0,
                        c * nu,
                        c,
                        0.0,
                        0.0,
                        0.0,
                        c * (1.0 - nu) / 2.0,
                    ],
                    3,
                )
            } else {
                let c = e_mod / ((1.0 + nu) * (1.0 - 2.0 * nu));
                let (a, b, g) = (c * (1.0 - nu), c * nu, c * (1.0 - 2.0 * nu) / 2.0);
                let mut q = vec![0.0; 36];
                for i in 0..3 {
                    for j in 0..3 {
                        q[i * 6 + j] = if i == j { a } else { b };
                    }
                    q[(i + 3) * 6 + i + 3] = g;
                }
                (q, 6)
            };
            for (g, w) in &quadrature {
                // B: s x m.
                let mut bm = vec![0.0; s * m];
                for (i, gi) in g.iter().enumerate() {
                    if dim == 2 {
                        bm[i * 2] = gi[0];
                        bm[m + i * 2 + 1] = gi[1];
                        bm[2 * m + i * 2] = gi[1];
                        bm[2 * m + i * 2 + 1] = gi[0];
                    } else {
                        let c = i * 3;
                        bm[c] = gi[0];
                        bm[m + c + 1] = gi[1];
                        bm[2 * m + c + 2] = gi[2];
                        bm[3 * m + c + 1] = gi[2];
                        bm[3 * m + c + 2] = gi[1];
                        bm[4 * m + c] = gi[2];
                        bm[4 * m + c + 2] = gi[0];
                        bm[5 * m + c] = gi[1];
                        bm[5 * m + c + 1] = gi[0];
                    }
                }
                // QB: s x m.
                let mut qb = vec![0.0; s * m];
                for r in 0..s {
                    for c in 0..m {
                        qb[r * m + c] = (0..s).map(|t| q[r * s + t] * bm[t * m + c]).sum();
                    }
                }
                for a in 0..m {
                    for b in 0..m {
                        let v: f64 = (0..s).map(|r| bm[r * m + a] * qb[r * m + b]).sum();
                        k[a * m + b] += w * v;
                    }
                }
            }
            k
        }
        // The Laplacian (the springs assemble no element matrices).
        _ => {
            let mut k = vec![0.0; n * n];
            for (g, w) in &quadrature {
                for i in 0..n {
                    for j in 0..n {
                        let d: f64 = (0..dim).map(|a| g[i][a] * g[j][a]).sum();
                        k[i * n + j] += coefficient * w * d;
                    }
                }
            }
            k
        }
    }
}

/// Element size (area or volume).
pub(super) fn element_size(points: &[V], nodes: &[usize], dim: usize, simplex: bool) -> f64 {
    gradients(points, nodes, dim, simplex)
        .iter()
        .map(|(_, w)| w)
        .sum()
}

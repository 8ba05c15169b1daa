//! Transfinite interpolation (Gordon and Hall) of the boundary displacement of a
//! structured block into its interior: no system to solve, every interior node a
//! blend of the displacements on the block's faces, edges and corners.
//!
//! # Formula
//! ```text
//! P_a u     = (1 - s_a) u(index 0 along a) + s_a u(last index along a)
//! 2D:  u = P_i u + P_j u - P_i P_j u
//! 3D:  u = P_i u + P_j u + P_k u - P_i P_j u - P_j P_k u - P_i P_k u + P_i P_j P_k u
//! ```
//! s_a is the node's normalised arc length along its grid line in direction a, on
//! the block as it stands before the increment (so stretched grids keep their
//! stretching); products of projectors take the node's own s for each direction.
//! Every node on the block's boundary must be prescribed; prescribed interior nodes
//! keep their own displacement.
//!
//! # Reference
//! W. J. Gordon, C. A. Hall, "Construction of curvilinear co-ordinate systems and
//! applications to mesh generation", Int. J. Numer. Methods Eng. 7 (1973) 461-477.

use rayon::prelude::*;

use crate::MorphError;

type V = [f64; 3];

/// The displacement of every node of the structured block `dims` (points i
/// fastest): `known` where given, transfinite interpolation elsewhere.
pub(crate) fn interpolate(
    points: &[V],
    dims: [usize; 3],
    known: &[Option<V>],
) -> Result<Vec<V>, MorphError> {
    let count = dims.iter().product::<usize>();
    if count != points.len() || known.len() != count {
        return Err(MorphError::input(format!(
            "a {}x{}x{} lattice needs {count} points, not {}",
            dims[0],
            dims[1],
            dims[2],
            points.len()
        )));
    }
    let axes: Vec<usize> = (0..3).filter(|&a| dims[a] > 1).collect();
    let at = |c: [usize; 3]| c[0] + dims[0] * (c[1] + dims[1] * c[2]);
    let coords = |n: usize| {
        [
            n % dims[0],
            (n / dims[0]) % dims[1],
            n / (dims[0] * dims[1]),
        ]
    };
    let on_boundary = |c: [usize; 3]| axes.iter().any(|&a| c[a] == 0 || c[a] == dims[a] - 1);
    let missing = (0..count)
        .filter(|&n| on_boundary(coords(n)) && known[n].is_none())
        .count();
    if missing > 0 {
        return Err(MorphError::input(format!(
            "transfinite interpolation needs every node on the block's boundary prescribed; \
             {missing} are not (select all_boundary)"
        )));
    }
    // Normalised arc length of every node along each active direction.
    let mut arc = vec![[0.0f64; 3]; count];
    for &a in &axes {
        let n = dims[a];
        let others: Vec<usize> = (0..3).filter(|&b| b != a).collect();
        for u in 0..dims[others[0]] {
            for v in 0..dims[others[1]] {
                let node = |t: usize| {
                    let mut c = [0; 3];
                    c[a] = t;
                    c[others[0]] = u;
                    c[others[1]] = v;
                    at(c)
                };
                let mut length = vec![0.0; n];
                for t in 1..n {
                    let (p, q) = (points[node(t - 1)], points[node(t)]);
                    let d = ((q[0] - p[0]).powi(2) + (q[1] - p[1]).powi(2) + (q[2] - p[2]).powi(2))
                        .sqrt();
                    length[t] = length[t - 1] + d;
                }
                let total = length[n - 1];
                for t in 0..n {
                    arc[node(t)][a] = if total > 0.0 {
                        length[t] / total
                    } else {
                        t as f64 / (n - 1) as f64
                    };
                }
            }
        }
    }
    let boundary = |n: usize| known[n].unwrap_or([0.0; 3]);
    let out: Vec<V> = (0..count)
        .into_par_iter()
        .map(|n| {
            if let Some(d) = known[n] {
                return d;
            }
            let c = coords(n);
            let s = arc[n];
            let mut u = [0.0; 3];
            // Every non-empty subset of the active directions, with the
            // inclusion-exclusion sign: + singles, - pairs, + the triple.
            for mask in 1u32..(1 << axes.len()) {
                let chosen: Vec<usize> = (0..axes.len())
                    .filter(|&b| mask & (1 << b) != 0)
                    .map(|b| axes[b])
                    .collect();
                let sign = if chosen.len() % 2 == 1 { 1.0 } else { -1.0 };
                // Sum over the corners of the chosen directions.
                for corner in 0u32..(1 << chosen.len()) {
                    let mut p = c;
                    let mut w = sign;
                    for (b, &a) in chosen.iter().enumerate() {
                        if corner & (1 << b) != 0 {
                            p[a] = dims[a] - 1;
                            w *= s[a];
                        } else {
                            p[a] = 0;
                            w *= 1.0 - s[a];
                        }
                    }
                    let d = boundary(at(p));
                    for k in 0..3 {
                        u[k] += w * d[k];
                    }
                }
            }
            u
        })
        .collect();
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A stretched, rectilinear 3D block whose boundary moves by an affine field:
    /// the interior follows that field exactly (TFI with arc-length parameters
    /// reproduces it on rectilinear grids, however stretched).
    #[test]
    fn an_affine_boundary_motion_is_reproduced_inside() {
        let dims = [5, 4, 6];
        let xs = [0.0, 0.1, 0.3, 0.7, 1.5];
        let ys = [0.0, 1.0, 1.5, 1.75];
        let zs = [0.0, 0.2, 0.4, 0.8, 1.6, 3.2];
        let mut points = Vec::new();
        for z in zs {
            for y in ys {
                for x in xs {
                    points.push([x, y, z]);
                }
            }
        }
        let field = |p: V| {
            [
                0.1 + 0.2 * p[0] - 0.05 * p[1] + 0.03 * p[2],
                -0.2 + 0.01 * p[0] + 0.3 * p[1],
                0.05 * p[0] + 0.07 * p[1] - 0.1 * p[2],
            ]
        };
        let on = |n: usize| {
            let c = [n % 5, (n / 5) % 4, n / 20];
            (0..3).any(|a| c[a] == 0 || c[a] == dims[a] - 1)
        };
        let known: Vec<Option<V>> = (0..points.len())
            .map(|n| on(n).then(|| field(points[n])))
            .collect();
        let u = interpolate(&points, dims, &known).expect("tfi");
        let interior = (0..points.len()).filter(|&n| !on(n)).count();
        assert_eq!(interior, 3 * 2 * 4);
        for (n, p) in points.iter().enumerate() {
            let want = field(*p);
            for k in 0..3 {
                assert!((u[n][k] - want[k]).abs() < 1e-14, "node {n}");
            }
        }
        // A boundary node left free is an error, not a guess.
        let mut holey = known.clone();
        holey[1] = None;
        assert!(interpolate(&points, dims, &holey).is_err());
    }
}

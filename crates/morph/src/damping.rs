//! Algebraic damping (Zhao and Forhad): no system to solve. Each free node takes the
//! displacement of its nearest moving boundary node, damped by how far it is from
//! it relative to the still boundary; an optional smoothing pass then evens out the
//! seams between nodes that copy different boundary nodes.
//!
//! # Formula
//! ```text
//! u_i = f(s) u_b,   b the moving node nearest i,  s = r_m / (r_m + r_f),
//! f(s) = (1 - s)^q
//! ```
//! r_m the distance to the nearest moving node (prescribed, displaced in this
//! increment), r_f to the nearest still one (prescribed, not displaced); s is 0 on the
//! moving boundary and 1 on the still one, so both keep their prescribed motion
//! (s = 0 everywhere when nothing is still). The smoothing pass replaces each free
//! node's displacement by the mean of its edge neighbours', `passes` times (Jacobi
//! sweeps; prescribed nodes hold theirs).
//!
//! # Reference
//! Y. Zhao, A. Forhad, "A general method for simulation of fluid flows with moving
//! and compliant boundaries on unstructured grids", Comput. Methods Appl. Mech.
//! Engrg. 192 (2003) 4439-4466.

use rayon::prelude::*;

use crate::elements::Elements;
use crate::MorphError;

type V = [f64; 3];

/// The displacement of every node: `known[n]` for prescribed nodes, damped copies
/// of the moving ones for the rest.
pub(crate) fn damp(
    points: &[V],
    elements: &Elements,
    known: &[Option<V>],
    exponent: f64,
    passes: usize,
) -> Result<Vec<V>, MorphError> {
    let moving: Vec<usize> = (0..points.len())
        .filter(|&n| known[n].is_some_and(|d| d != [0.0; 3]))
        .collect();
    let still: Vec<[f64; 3]> = (0..points.len())
        .filter(|&n| known[n] == Some([0.0; 3]))
        .map(|n| points[n])
        .collect();
    let mut out: Vec<V> = known.iter().map(|k| k.unwrap_or([0.0; 3])).collect();
    if moving.is_empty() {
        return Ok(out);
    }
    let moving_at: Vec<[f64; 3]> = moving.iter().map(|&n| points[n]).collect();
    let moving_tree: kiddo::ImmutableKdTree<f64, 3> =
        kiddo::ImmutableKdTree::new_from_slice(&moving_at);
    let still_tree: Option<kiddo::ImmutableKdTree<f64, 3>> =
        (!still.is_empty()).then(|| kiddo::ImmutableKdTree::new_from_slice(&still));
    out.par_iter_mut().enumerate().for_each(|(n, u)| {
        if known[n].is_some() {
            return;
        }
        let p = points[n];
        let near = moving_tree.nearest_one::<kiddo::SquaredEuclidean>(&p);
        let r_m = near.distance.sqrt();
        let s = match &still_tree {
            Some(t) => {
                let r_f = t.nearest_one::<kiddo::SquaredEuclidean>(&p).distance.sqrt();
                if r_m + r_f > 0.0 {
                    r_m / (r_m + r_f)
                } else {
                    0.0
                }
            }
            None => 0.0,
        };
        let f = (1.0 - s).max(0.0).powf(exponent);
        let d = known[moving[near.item as usize]].unwrap_or([0.0; 3]);
        *u = [f * d[0], f * d[1], f * d[2]];
    });
    if passes > 0 {
        // Edge neighbours (CSR).
        let mut degree = vec![0usize; points.len() + 1];
        for &[a, b] in &elements.edges {
            degree[a + 1] += 1;
            degree[b + 1] += 1;
        }
        for i in 0..points.len() {
            degree[i + 1] += degree[i];
        }
        let mut fill = degree.clone();
        let mut neighbours = vec![0usize; degree[points.len()]];
        for &[a, b] in &elements.edges {
            neighbours[fill[a]] = b;
            fill[a] += 1;
            neighbours[fill[b]] = a;
            fill[b] += 1;
        }
        for _ in 0..passes {
            let previous = out.clone();
            out.par_iter_mut().enumerate().for_each(|(n, u)| {
                let around = &neighbours[degree[n]..degree[n + 1]];
                if known[n].is_some() || around.is_empty() {
                    return;
                }
                let mut mean = [0.0; 3];
                for &m in around {
                    for k in 0..3 {
                        mean[k] += previous[m][k] / around.len() as f64;
                    }
                }
                *u = mean;
            });
        }
    }
    if out.iter().flatten().any(|v| !v.is_finite()) {
        return Err(MorphError::input(
            "algebraic damping gave a non-finite displacement".into(),
        ));
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Three nodes on a line: moving at 0 (by 1), still at 4; the free node at 1 is
    /// a quarter of the way (s = 1/4): f = (3/4)^2 with q = 2.
    #[test]
    fn a_node_a_quarter_of_the_way_keeps_nine_sixteenths() {
        let points = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [4.0, 0.0, 0.0]];
        let elements = Elements {
            dim: 2,
            simplices: vec![],
            boxes: vec![],
            edges: vec![[0, 1], [1, 2]],
            corners: vec![],
            structure: None,
            cells: vec![],
            materials: vec![],
        };
        let known = [Some([1.0, 0.0, 0.0]), None, Some([0.0; 3])];
        let u = damp(&points, &elements, &known, 2.0, 0).expect("damp");
        assert!((u[1][0] - 9.0 / 16.0).abs() < 1e-15);
        assert_eq!(u[0], [1.0, 0.0, 0.0]);
        assert_eq!(u[2], [0.0; 3]);
        // One smoothing pass: the mean of its neighbours, (1 + 0) / 2.
        let smoothed = damp(&points, &elements, &known, 2.0, 1).expect("damp");
        assert!((smoothed[1][0] - 0.5).abs() < 1e-15);
    }
}

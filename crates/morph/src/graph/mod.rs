//! Delaunay-graph mapping (Liu, Qin and Xia): the sources (every moving node and
//! the fixed ones that close the domain), and for a turning boundary interior
//! nodes drawn from the mesh and moved by quaternion propagation ([`interior`]),
//! are triangulated in 2D or tetrahedralised in 3D; each point is located in that graph once and keeps its
//! barycentric coefficients; the graph moves with the sources and each point is
//! put back from its coefficients. A point outside the graph's hull is
//! extrapolated from the nearest graph element.
//!
//! The mapping cannot fold a point's neighbourhood as long as no graph element
//! inverts. When the moved graph would invert an element that holds points, the
//! motion is split: the largest fraction of what remains (halving, at most
//! `max_substeps` pieces) that keeps those elements positive is taken, the graph
//! is re-triangulated at the sources' new places, the points are located again and
//! the rest follows. Sources move on straight lines within one call; a turn of
//! many degrees is best given as several increments (`steps`), which follow the
//! arc.
//!
//! # Formula
//! ```text
//! x_i = sum_k l_k(x_i) X_k    (k: the corners of the graph element holding x_i)
//! x_i' = sum_k l_k(x_i) (X_k + d_k)
//! ```
//!
//! # References
//! X. Liu, N. Qin, H. Xia, "Fast dynamic grid deformation based on Delaunay graph
//! mapping", J. Comput. Phys. 211 (2006) 405-423.

use rustc_hash::FxHashMap as HashMap;
use std::sync::atomic::{AtomicUsize, Ordering};

use rayon::prelude::*;

mod interior;

pub(crate) use interior::with_interior;

use crate::delaunay::{Location, Simplices};
use crate::MorphError;

type V = [f64; 3];

/// The Delaunay graph of the sources with their displacements.
#[derive(Debug)]
pub struct GraphInterpolant {
    sources: Vec<V>,
    displacement: Vec<V>,
    graph: Simplices,
    max_substeps: usize,
    /// RBF centres behind the displacements (RBF-MSA), 0 for the plain graph.
    pub(crate) centres: usize,
    /// Pieces the last evaluation split the motion into.
    substeps: AtomicUsize,
}

/// The graph of `sources` (in the xy-plane when `dimension` is 2); coincident
/// sources count once (the first one's displacement).
pub fn fit(
    dimension: usize,
    sources: &[V],
    displacements: &[V],
    max_substeps: usize,
) -> Result<GraphInterpolant, MorphError> {
    if sources.len() != displacements.len() {
        return Err(MorphError::input(format!(
            "{} sources but {} displacements",
            sources.len(),
            displacements.len()
        )));
    }
    let mut seen: HashMap<[u64; 3], ()> =
        HashMap::with_capacity_and_hasher(sources.len(), Default::default());
    let mut points = Vec::with_capacity(sources.len());
    let mut displacement = Vec::with_capacity(sources.len());
    for (p, d) in sources.iter().zip(displacements) {
        if seen.insert(coincidence_key(*p, dimension), ()).is_none() {
            points.push(*p);
            displacement.push(*d);
        }
    }
    let needed = dimension + 1;
    if points.len() < needed {
        return Err(MorphError::ill_posed(format!(
            "the Delaunay graph needs at least {needed} distinct sources in {dimension}D, \
             not {}",
            points.len()
        )));
    }
    let graph = Simplices::delaunay(dimension, &points)?;
    Ok(GraphInterpolant {
        sources: points,
        displacement,
        graph,
        max_substeps: max_substeps.max(1),
        centres: 0,
        substeps: AtomicUsize::new(0),
    })
}

/// Sources with equal keys coincide (bit for bit, z ignored in 2D).
pub(crate) fn coincidence_key(p: V, dimension: usize) -> [u64; 3] {
    [
        p[0].to_bits(),
        p[1].to_bits(),
        if dimension == 2 { 0 } else { p[2].to_bits() },
    ]
}

/// The Delaunay triangulation (2D, in the xy-plane) or tetrahedralisation (3D) of
/// distinct `points`: each simplex's corners, positively oriented.
pub fn delaunay(dimension: usize, points: &[V]) -> Result<Vec<Vec<usize>>, MorphError> {
    let s = Simplices::delaunay(dimension, points)?;
    Ok((0..s.len())
        .filter(|&t| !s.is_ghost(t))
        .map(|t| s.corners_of(t).iter().map(|&c| c as usize).collect())
        .collect())
}

impl GraphInterpolant {
    /// Graph elements (triangles or tetrahedra, without ghosts).
    pub fn elements(&self) -> usize {
        (0..self.graph.len())
            .filter(|&s| !self.graph.is_ghost(s))
            .count()
    }

    /// Pieces the last evaluation split the motion into (1 when none inverted).
    pub fn substeps(&self) -> usize {
        self.substeps.load(Ordering::Relaxed)
    }

    /// Sources at fraction `f` of their motion, then the ghost corners (unmoved).
    fn at(&self, f: f64, graph: &Simplices) -> Vec<V> {
        let mut at: Vec<V> = self
            .sources
            .iter()
            .zip(&self.displacement)
            .map(|(p, d)| [p[0] + f * d[0], p[1] + f * d[1], p[2] + f * d[2]])
            .collect();
        at.extend_from_slice(&graph.points[graph.real..]);
        at
    }

    /// The displacement of every point by the graph as it is (one piece, no
    /// check for inverted elements): the background's own interpolation, to
    /// measure how closely it follows the sources.
    pub fn interpolate(&self, points: &[V]) -> Vec<V> {
        let located = self.graph.locate_all(points);
        let mut x = points.to_vec();
        move_points(&self.graph, &located, &self.at(1.0, &self.graph), &mut x);
        x.par_iter_mut()
            .zip(points)
            .for_each(|(x, p)| *x = [x[0] - p[0], x[1] - p[1], x[2] - p[2]]);
        x
    }

    /// Displacement of every point.
    pub fn eval(&self, points: &[V], out: &mut [V]) {
        self.eval_among(points, out, None)
    }

    /// [`GraphInterpolant::eval`] of this process's share of a morph's points: the
    /// elements that hold points, on which each sub-step is chosen, are every
    /// process's together (`collective`), so every process chooses as one would.
    pub fn eval_among(
        &self,
        points: &[V],
        out: &mut [V],
        collective: Option<&dyn crate::shared::Collective>,
    ) {
        let mut x = points.to_vec();
        let mut done = 0.0;
        let mut pieces = 0;
        let mut rebuilt: Option<Simplices> = None;
        let smallest = 1.0 / self.max_substeps as f64;
        loop {
            let graph = rebuilt.as_ref().unwrap_or(&self.graph);
            let located = graph.locate_all(&x);
            let mut used = vec![false; graph.len()];
            for l in &located {
                used[l.simplex as usize] = true;
            }
            if let Some(c) = collective {
                c.any(&mut used);
            }
            let mut step = 1.0 - done;
            let mut target = self.at(done + step, graph);
            while step > smallest * (1.0 + 1e-12) && graph.any_inverted(&used, &target) {
                step = (0.5 * step).max(smallest);
                target = self.at(done + step, graph);
            }
            move_points(graph, &located, &target, &mut x);
            pieces += 1;
            done += step;
            if done >= 1.0 - 1e-12 {
                break;
            }
            // The rest from the graph of the sources where they now are.
            let sources = &target[..graph.real];
            match Simplices::delaunay(graph.dim, sources) {
                Ok(g) => rebuilt = Some(g),
                Err(_) => {
                    // The sources have met: finish on the graph as it was.
                    let last = self.at(1.0, graph);
                    let located = graph.locate_all(&x);
                    move_points(graph, &located, &last, &mut x);
                    pieces += 1;
                    break;
                }
            }
        }
        self.substeps.store(pieces, Ordering::Relaxed);
        out.par_iter_mut()
            .zip(x.par_iter().zip(points))
            .for_each(|(o, (x, p))| *o = [x[0] - p[0], x[1] - p[1], x[2] - p[2]]);
    }
}

/// x = sum of the coefficients times the corners at `at`.
fn move_points(graph: &Simplices, located: &[Location], at: &[V], x: &mut [V]) {
    x.par_iter_mut().zip(located).for_each(|(x, l)| {
        let mut moved = [0.0; 3];
        for (k, &c) in graph.corners_of(l.simplex as usize).iter().enumerate() {
            let q = at[c as usize];
            for d in 0..3 {
                moved[d] += l.weights[k] * q[d];
            }
        }
        if graph.dim == 2 {
            // Off-plane coordinates are carried, not interpolated from the graph's.
            let mut dz = 0.0;
            for (k, &c) in graph.corners_of(l.simplex as usize).iter().enumerate() {
                dz += l.weights[k] * (at[c as usize][2] - graph.points[c as usize][2]);
            }
            moved[2] = x[2] + dz;
        }
        *x = moved;
    });
}

#[cfg(test)]
mod tests {
    use super::*;

    /// An affine motion of the sources moves every point inside affinely: the
    /// coefficients reproduce linear fields exactly.
    #[test]
    fn an_affine_motion_is_reproduced_exactly() {
        let sources: Vec<V> = (0..27)
            .map(|k| [(k % 3) as f64, ((k / 3) % 3) as f64, (k / 9) as f64])
            .collect();
        let affine = |p: V| {
            [
                0.1 * p[0] + 0.05 * p[1] - 0.02 * p[2] + 0.3,
                -0.04 * p[0] + 0.08 * p[2],
                0.03 * p[1] - 0.1,
            ]
        };
        let d: Vec<V> = sources.iter().map(|p| affine(*p)).collect();
        let g = fit(3, &sources, &d, 16).expect("graph");
        assert!(g.elements() >= 6);
        let points: Vec<V> = (0..50)
            .map(|k| {
                let f = k as f64;
                [(f * 0.31) % 2.0, (f * 0.57) % 2.0, (f * 0.23) % 2.0]
            })
            .collect();
        let mut out = vec![[0.0; 3]; points.len()];
        g.eval(&points, &mut out);
        for (p, o) in points.iter().zip(&out) {
            let want = affine(*p);
            for k in 0..3 {
                assert!((o[k] - want[k]).abs() < 1e-12, "{p:?}: {o:?} vs {want:?}");
            }
        }
        assert_eq!(g.substeps(), 1);
    }

    /// A source moved inside its ring of triangles needs one piece; one pushed
    /// past another source would invert the triangles between them, so the motion
    /// is split, the graph rebuilt between pieces, and a point between the two
    /// still ends inside the square.
    #[test]
    fn a_folding_motion_is_split_into_pieces() {
        let corners = [
            [0.0, 0.0, 0.0],
            [2.0, 0.0, 0.0],
            [2.0, 2.0, 0.0],
            [0.0, 2.0, 0.0],
        ];
        let mut sources: Vec<V> = corners.to_vec();
        sources.push([1.0, 1.0, 0.0]);
        let mut d = vec![[0.0; 3]; 5];
        d[4] = [0.6, -0.5, 0.0];
        let g = fit(2, &sources, &d, 64).expect("graph");
        let points = vec![[0.5, 0.5, 0.0]];
        let mut out = vec![[0.0; 3]; 1];
        g.eval(&points, &mut out);
        assert_eq!(g.substeps(), 1);
        // (0.5, 0.5) is halfway from the corner (0, 0) to the centre.
        assert!((out[0][0] - 0.3).abs() < 1e-12 && (out[0][1] + 0.25).abs() < 1e-12);

        let mut sources: Vec<V> = corners.map(|c| [2.0 * c[0], 2.0 * c[1], 0.0]).to_vec();
        sources.extend([[1.0, 2.0, 0.0], [3.0, 2.1, 0.0]]);
        let mut d = vec![[0.0; 3]; 6];
        d[4] = [2.6, 0.3, 0.0];
        let g = fit(2, &sources, &d, 64).expect("graph");
        let points = vec![[2.0, 2.0, 0.0], [1.5, 3.0, 0.0], [3.5, 1.0, 0.0]];
        let mut out = vec![[0.0; 3]; 3];
        g.eval(&points, &mut out);
        assert!(g.substeps() > 1, "pieces {}", g.substeps());
        for (p, o) in points.iter().zip(&out) {
            let x = [p[0] + o[0], p[1] + o[1]];
            assert!(
                x[0] > 0.0 && x[0] < 4.0 && x[1] > 0.0 && x[1] < 4.0,
                "{x:?}"
            );
        }
    }
}

//! RBF-MSA: RBF interpolation on a coarse background mesh, the computational nodes
//! following through their barycentric coefficients in it (Yu et al.; Wang et al.).
//!
//! The background's nodes are a subset of the sources (one moving source per cell
//! of a grid of half the background spacing, so every moving part keeps nodes,
//! and one fixed source per cell of the spacing) and, unless a
//! background is given, interior points on a lattice of that spacing, leaving out
//! the ones nearer than half a spacing to a boundary node (they would make sliver
//! elements against the wall). The RBF is fitted on the subset alone, so its dense
//! solve has hundreds of unknowns where full RBF has every source, and evaluated
//! at the lattice points only; the background is the Delaunay graph of all of
//! them ([`crate::graph`]), which carries every node, splitting the motion if a
//! background element that holds nodes would invert. Sources end on their targets
//! (the driver sets them), the rest to the background's accuracy: exactly for an
//! affine (rigid) motion.
//!
//! # Formula
//! ```text
//! background nodes  B = S' (subset of the sources) + L (lattice)
//! d(b) = d_prescribed(b) for b in S',  RBF_{S'}(b) for b in L
//! d(x) = sum_k l_k(x) d(B_k)   (the background element holding x)
//! ```
//!
//! # References
//! Y. Wang, N. Qin, N. Zhao, "Delaunay graph and radial basis function for fast
//! quality mesh deformation", J. Comput. Phys. 294 (2015) 149-172 (the graph with
//! RBF-moved nodes); the RBF-MSA background-mesh method of Yu et al. as the
//! mesh-deformation survey describes it.

use rustc_hash::FxHashMap as HashMap;

use crate::delaunay::bounds;
use crate::graph::{self, GraphInterpolant};
use crate::rbf::{self, RbfSettings};
use crate::MorphError;

type V = [f64; 3];

/// The background's density and the RBF on it.
#[derive(Debug, Clone)]
pub struct MsaSettings {
    pub rbf: RbfSettings,
    /// Lattice spacing; `None`: the sources' largest extent over `cells`.
    pub spacing: Option<f64>,
    pub cells: usize,
    /// The background's nodes when given (`--background`), instead of the lattice.
    pub background: Option<Vec<V>>,
    pub max_substeps: usize,
}

/// Nodes in the background: the subset of sources and the interior points.
#[derive(Debug, Clone, Copy, Default)]
pub struct BackgroundSize {
    pub boundary: usize,
    pub interior: usize,
}

fn spacing_of(settings: &MsaSettings, low: V, high: V) -> f64 {
    let extent = (0..settings.rbf.dimension)
        .map(|k| high[k] - low[k])
        .fold(0.0, f64::max);
    settings
        .spacing
        .unwrap_or(extent / settings.cells.max(1) as f64)
}

/// One moving source per cell of a grid of spacing `h / 2` and one fixed source
/// per cell of spacing `h`: the moving surface is what the background must follow.
fn subset(sources: &[V], displacements: &[V], dim: usize, low: V, h: f64) -> Vec<usize> {
    let mut seen: HashMap<(bool, [i64; 3]), ()> = HashMap::default();
    (0..sources.len())
        .filter(|&i| {
            let p = sources[i];
            let moving = displacements[i] != [0.0; 3];
            let cell = if moving { 0.5 * h } else { 2.0 * h };
            let key = [0, 1, 2].map(|k| {
                if k < dim {
                    ((p[k] - low[k]) / cell).floor() as i64
                } else {
                    0
                }
            });
            seen.insert((moving, key), ()).is_none()
        })
        .collect()
}

/// The background, its RBF and the graph that carries the nodes.
pub fn fit(
    settings: &MsaSettings,
    sources: &[V],
    displacements: &[V],
) -> Result<(GraphInterpolant, BackgroundSize), MorphError> {
    if sources.is_empty() {
        return Err(MorphError::input("RBF-MSA needs sources".into()));
    }
    let dim = settings.rbf.dimension;
    let (low, high) = bounds(sources);
    let h = spacing_of(settings, low, high);
    if !(h.is_finite() && h > 0.0) {
        return Err(MorphError::input(format!(
            "the background spacing must be > 0, not {h}"
        )));
    }
    let kept = subset(sources, displacements, dim, low, h);
    let centres: Vec<V> = kept.iter().map(|&i| sources[i]).collect();
    let wanted: Vec<V> = kept.iter().map(|&i| displacements[i]).collect();
    let field = rbf::fit(&settings.rbf, &centres, &wanted)?;
    let interior: Vec<V> = match &settings.background {
        Some(points) => points.clone(),
        None => lattice(low, high, &centres, dim, h)?,
    };
    let mut moved = vec![[0.0; 3]; interior.len()];
    field.eval(&interior, &mut moved);
    let size = BackgroundSize {
        boundary: centres.len(),
        interior: interior.len(),
    };
    let mut nodes = centres;
    nodes.extend_from_slice(&interior);
    let mut motion = wanted;
    motion.extend_from_slice(&moved);
    let mut g = graph::fit(dim, &nodes, &motion, settings.max_substeps)?;
    g.centres = size.boundary;
    Ok((g, size))
}

/// The most lattice points a background may have: the background is meant to be
/// coarse (its Delaunay graph is rebuilt per piece), and a count read from a flag
/// (`--background-cells 100000000`) must not allocate without bound.
pub const MAX_LATTICE_POINTS: usize = 4_000_000;

/// Lattice points of spacing `h` over the sources' box `low`..`high` (and half a
/// spacing beyond), none nearer than h/2 to a background boundary node.
fn lattice(low: V, high: V, centres: &[V], dim: usize, h: f64) -> Result<Vec<V>, MorphError> {
    let count = |k: usize| -> f64 {
        if k < dim {
            ((high[k] - low[k]) / h).ceil().max(1.0) + 1.0
        } else {
            1.0
        }
    };
    let total = count(0) * count(1) * count(2);
    if total.is_nan() || total > MAX_LATTICE_POINTS as f64 {
        return Err(MorphError::input(format!(
            "a background lattice of spacing {h:.3e} over the sources would have {total:.3e} \
             points, more than {MAX_LATTICE_POINTS}: use fewer background cells or a larger \
             spacing"
        )));
    }
    let n = [count(0) as usize, count(1) as usize, count(2) as usize];
    let origin = [0, 1, 2].map(|k| {
        if k < dim {
            0.5 * (low[k] + high[k]) - 0.5 * (n[k] - 1) as f64 * h
        } else {
            0.5 * (low[k] + high[k])
        }
    });
    let tree: kiddo::ImmutableKdTree<f64, 3> = kiddo::ImmutableKdTree::new_from_slice(centres);
    let mut out = Vec::with_capacity(n[0] * n[1] * n[2]);
    for k in 0..n[2] {
        for j in 0..n[1] {
            for i in 0..n[0] {
                // Exactly on the lattice: its points are cospherical, so in-sphere
                // tests take the exact path (slower: 7.5 s of fits for the 3D block
                // at 24 cells), but ties keep the cubes' coplanar faces out of the
                // tetrahedra. A 1% jitter was 4x faster to triangulate and gave
                // slivers that the motion flips: the bent wing took 28 pieces where
                // the lattice takes 1, and ten times as long.
                let p = [
                    origin[0] + i as f64 * h,
                    origin[1] + j as f64 * h,
                    origin[2] + k as f64 * h,
                ];
                let near = tree.nearest_one::<kiddo::SquaredEuclidean>(&p);
                if near.distance >= 0.25 * h * h {
                    out.push(p);
                }
            }
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kernel::{Kernel, ThinPlateSpline};
    use crate::rbf::Polynomial;

    /// A rigid turn of a square's boundary: the background (subset, lattice, RBF
    /// with the linear term) carries interior points rigidly, as the RBF with a
    /// linear polynomial reproduces affine motion and the graph interpolates it
    /// exactly.
    #[test]
    fn a_rigid_turn_is_carried_exactly() {
        let n = 20;
        let mut sources = Vec::new();
        for i in 0..n {
            let t = i as f64 / n as f64;
            sources.extend([
                [t, 0.0, 0.0],
                [1.0, t, 0.0],
                [1.0 - t, 1.0, 0.0],
                [0.0, 1.0 - t, 0.0],
            ]);
        }
        let (c, s) = (0.3f64.cos(), 0.3f64.sin());
        let turn = |p: V| [c * p[0] - s * p[1] + 0.1, s * p[0] + c * p[1], 0.0];
        let d: Vec<V> = sources
            .iter()
            .map(|p| meshmorph_core::vec3::sub(turn(*p), *p))
            .collect();
        let settings = MsaSettings {
            rbf: RbfSettings {
                kernel: Kernel::ThinPlateSpline(ThinPlateSpline { shape: 1.0 }),
                polynomial: Polynomial::Linear,
                dimension: 2,
            },
            spacing: None,
            cells: 5,
            background: None,
            max_substeps: 8,
        };
        let (g, size) = fit(&settings, &sources, &d).expect("msa");
        // A subset of the 80 boundary nodes, at 0.1 spacing: 40 of them.
        assert_eq!(size.boundary, 40);
        assert!(size.interior > 0 && size.interior < 36, "{}", size.interior);
        let points: Vec<V> = (0..30)
            .map(|k| [0.05 + 0.03 * k as f64, 0.9 - 0.025 * k as f64, 0.0])
            .collect();
        let mut out = vec![[0.0; 3]; points.len()];
        g.eval(&points, &mut out);
        for (p, o) in points.iter().zip(&out) {
            let want = meshmorph_core::vec3::sub(turn(*p), *p);
            assert!((o[0] - want[0]).abs() < 1e-9 && (o[1] - want[1]).abs() < 1e-9);
        }
    }
}

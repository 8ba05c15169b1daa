//! RBF-MSA: RBF interpolation on a coarse background mesh, the computational nodes
//! following through their barycentric coefficients in it (Yu et al.; Wang et al.).
//!
//! The background's nodes are a subset of the sources (one moving source per cell
//! of a grid of half the background spacing, so every moving part keeps nodes,
//! and one fixed source per cell of the spacing) and, unless a
//! background is given, points on a lattice of that spacing over the sources' box
//! and a spacing beyond it, leaving out
//! the ones nearer than half a spacing to a source (they would make sliver
//! elements against the wall). The RBF is fitted on the subset alone, so its dense
//! solve has hundreds of unknowns where full RBF has every source, and evaluated
//! at the lattice points only; the background is the Delaunay graph of all of
//! them ([`crate::graph`]), which carries every node, splitting the motion if a
//! background element that holds nodes would invert.
//!
//! A background sized from the box misses a thin moving body's motion (a wing 0.12
//! thick in a box of 8 with 16 cells: half the thickness at the surface's nodes
//! between the background's). So the background is refined: the sources it misses
//! by more than a tolerance (relative to the largest displacement) join it with
//! their own displacement, the worst per cell of a grid of a quarter of the spacing,
//! then an eighth, ..., until it follows every source to the tolerance (or a few
//! passes, or [`MAX_REFINED`] sources, are spent). Sources end on their targets (the
//! driver sets them, and carries what error is left into the volume,
//! [`crate::correction`]), the rest to the background's accuracy: exactly for an
//! affine (rigid) motion.
//!
//! # Formula
//! ```text
//! background nodes  B = S' (subset of the sources) + L (lattice)
//! d(b) = d_prescribed(b) for b in S',  RBF_{S'}(b) for b in L
//! d(x) = sum_k l_k(x) d(B_k)   (the background element holding x)
//! refinement: B += { s : |d(s) - d_prescribed(s)| > tol max|d_prescribed| }
//!             (the worst per cell of spacing h / 2^(p+2) in pass p)
//! ```
//!
//! # References
//! Y. Wang, N. Qin, N. Zhao, "Delaunay graph and radial basis function for fast
//! quality mesh deformation", J. Comput. Phys. 294 (2015) 149-172 (the graph with
//! RBF-moved nodes); the RBF-MSA background-mesh method of Yu et al. as the
//! mesh-deformation survey describes it.

use rustc_hash::FxHashMap as HashMap;

use crate::delaunay::{bounds, grid_cell};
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
    /// Refine the background where it misses a source's displacement by more than
    /// this times the largest displacement (0: no refinement).
    pub tolerance: f64,
    /// Carry the error left at the sources that are not background nodes into the
    /// volume ([`crate::correction`]).
    pub residual_correction: bool,
}

/// Nodes in the background: the subset of sources, the interior points, and the
/// sources refinement added.
#[derive(Debug, Clone, Copy, Default)]
pub struct BackgroundSize {
    pub boundary: usize,
    pub interior: usize,
    pub refined: usize,
}

/// Refinement passes at most, each on a grid of half the last one's spacing.
const REFINE_PASSES: usize = 8;

/// The most sources refinement adds: the background stays a coarse mesh (its
/// Delaunay graph is built once per pass and per piece of a split motion).
pub const MAX_REFINED: usize = 20_000;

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
            seen.insert((moving, grid_cell(p, low, cell, dim)), ())
                .is_none()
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
        None => lattice(low, high, sources, dim, h)?,
    };
    let mut moved = vec![[0.0; 3]; interior.len()];
    field.eval(&interior, &mut moved);
    let mut size = BackgroundSize {
        boundary: centres.len(),
        interior: interior.len(),
        refined: 0,
    };
    let mut nodes = centres;
    nodes.extend_from_slice(&interior);
    let mut motion = wanted;
    motion.extend_from_slice(&moved);
    let mut in_background = vec![false; sources.len()];
    for &i in &kept {
        in_background[i] = true;
    }
    let largest = displacements
        .iter()
        .map(|d| meshmorph_core::vec3::norm(*d))
        .fold(0.0, f64::max);
    let tolerance = settings.tolerance * largest;
    let mut g = graph::fit(dim, &nodes, &motion, settings.max_substeps)?;
    for pass in 0..REFINE_PASSES {
        if tolerance <= 0.0 || tolerance.is_nan() || size.refined >= MAX_REFINED {
            break;
        }
        let added = worst_followed(
            &g,
            sources,
            displacements,
            &in_background,
            tolerance,
            dim,
            low,
            h / f64::powi(2.0, pass as i32 + 2),
            MAX_REFINED - size.refined,
        );
        if added.is_empty() {
            break;
        }
        for &i in &added {
            in_background[i] = true;
            nodes.push(sources[i]);
            motion.push(displacements[i]);
        }
        size.refined += added.len();
        g = graph::fit(dim, &nodes, &motion, settings.max_substeps)?;
    }
    g.centres = size.boundary;
    Ok((g, size))
}

/// The sources, not yet in the background, that it misses by more than
/// `tolerance`: the worst one per cell of spacing `cell`, at most `room` of them.
#[allow(clippy::too_many_arguments)]
fn worst_followed(
    g: &GraphInterpolant,
    sources: &[V],
    displacements: &[V],
    in_background: &[bool],
    tolerance: f64,
    dim: usize,
    low: V,
    cell: f64,
    room: usize,
) -> Vec<usize> {
    let got = g.interpolate(sources);
    let mut missed: Vec<(f64, usize)> = (0..sources.len())
        .filter(|&i| !in_background[i])
        .map(|i| {
            let e = meshmorph_core::vec3::sub(got[i], displacements[i]);
            (meshmorph_core::vec3::norm(e), i)
        })
        .filter(|&(e, _)| e > tolerance)
        .collect();
    missed.sort_unstable_by(|a, b| b.0.total_cmp(&a.0).then(a.1.cmp(&b.1)));
    let mut taken: HashMap<[i64; 3], ()> = HashMap::default();
    missed
        .into_iter()
        .filter(|&(_, i)| {
            taken
                .insert(grid_cell(sources[i], low, cell, dim), ())
                .is_none()
        })
        .take(room)
        .map(|(_, i)| i)
        .collect()
}

/// The most lattice points a background may have: the background is meant to be
/// coarse (its Delaunay graph is rebuilt per piece), and a count read from a flag
/// (`--background-cells 100000000`) must not allocate without bound.
pub const MAX_LATTICE_POINTS: usize = 4_000_000;

/// Lattice points of spacing `h` over the sources' box `low`..`high` and at least a
/// spacing beyond (so that the background's hull holds every source: a source
/// outside it would be extrapolated, wildly), none nearer than h/2 to a source.
/// Every source counts, not only the background's: a lattice point left on a wall between the few wall
/// sources the background keeps is coplanar with them but for round-off, and
/// their Delaunay graph then has elements of no volume that any motion inverts.
fn lattice(low: V, high: V, sources: &[V], dim: usize, h: f64) -> Result<Vec<V>, MorphError> {
    let count = |k: usize| -> f64 {
        if k < dim {
            ((high[k] - low[k]) / h).ceil().max(1.0) + 3.0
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
    let tree: kiddo::ImmutableKdTree<f64, 3> = kiddo::ImmutableKdTree::new_from_slice(sources);
    let one = std::num::NonZero::<usize>::MIN;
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
                // A search bounded by h/2: unbounded nearest-point searches from
                // far off a surface's sources are slow in a k-d tree.
                let near =
                    tree.nearest_n_within::<kiddo::SquaredEuclidean>(&p, 0.25 * h * h, one, false);
                if near.is_empty() {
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

    /// A thin plate (0.1 thick, 4 long) in a fixed 8 x 8 square, in a wave of
    /// wavelength 1 along it: 8 cells along the square keep a plate node every
    /// half unit, where the wave is zero, so the coarse background misses the rest
    /// by up to the wave's height; refinement adds plate nodes until the background
    /// follows every source to 1% of the largest displacement.
    #[test]
    fn refinement_follows_a_thin_body_to_the_tolerance() {
        let mut sources = Vec::new();
        let mut d = Vec::new();
        for i in 0..=80 {
            let t = i as f64 * 0.1;
            for p in [[t, 0.0], [t, 8.0], [0.0, t], [8.0, t]] {
                sources.push([p[0], p[1], 0.0]);
                d.push([0.0; 3]);
            }
        }
        for i in 0..=200 {
            let x = 2.0 + i as f64 * 0.02;
            let wave = 0.1 * (std::f64::consts::TAU * (x - 2.0)).sin();
            for y in [3.95, 4.05] {
                sources.push([x, y, 0.0]);
                d.push([0.0, wave, 0.0]);
            }
        }
        let mut settings = MsaSettings {
            rbf: RbfSettings {
                kernel: Kernel::ThinPlateSpline(ThinPlateSpline { shape: 1.0 }),
                polynomial: Polynomial::Linear,
                dimension: 2,
            },
            spacing: None,
            cells: 8,
            background: None,
            max_substeps: 8,
            tolerance: 0.0,
            residual_correction: true,
        };
        let worst = |g: &GraphInterpolant| {
            let got = g.interpolate(&sources);
            got.iter()
                .zip(&d)
                .map(|(a, b)| meshmorph_core::vec3::norm(meshmorph_core::vec3::sub(*a, *b)))
                .fold(0.0, f64::max)
        };
        let (coarse, size) = fit(&settings, &sources, &d).expect("msa");
        assert_eq!(size.refined, 0);
        let missed = worst(&coarse);
        assert!(missed > 0.05, "the coarse background misses by {missed}");
        settings.tolerance = 1e-2;
        let (fine, size) = fit(&settings, &sources, &d).expect("msa");
        assert!(size.refined > 0 && size.refined < 402, "{size:?}");
        let missed = worst(&fine);
        assert!(
            missed <= 1e-2 * 0.1,
            "the refined background misses by {missed}"
        );
    }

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
            tolerance: 0.0,
            residual_correction: true,
        };
        let (g, size) = fit(&settings, &sources, &d).expect("msa");
        // A subset of the 80 boundary nodes, at 0.1 spacing: 40 of them.
        assert_eq!(size.boundary, 40);
        // An 8 x 8 lattice (the 5 cells and a spacing beyond each side), less the
        // points within half a spacing of the square's sides.
        assert!(size.interior > 0 && size.interior < 64, "{}", size.interior);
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

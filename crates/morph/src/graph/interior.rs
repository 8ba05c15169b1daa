//! The Delaunay graph's interior nodes, for a turning boundary.
//!
//! The graph of the boundary nodes alone carries a turn rigidly only inside an
//! element whose corners all turn: an element joining moving nodes to fixed ones
//! shears at the body's own rate of turn, however large it is. The cells next to a
//! turning body lie in such elements: gmsh's tetrahedral block folded by 60
//! degrees, the survey's quads by 90 (gmsh's triangles kept 0.055). Interior
//! nodes let the turn fall off over several elements: they
//! are drawn from the mesh's own nodes, graded (one per cell of a grid whose
//! spacing is half the distance to the nearest moving source, and at least
//! 1/[`FINEST_CELLS`] of the sources' extent, none nearer than half a cell to a
//! source), and moved by quaternion propagation over the Delaunay graph of sources
//! and interior nodes together ([`crate::quaternion::propagate`]), each source
//! carrying its rotation of the increment.
//!
//! The mesh's nodes rather than a lattice: they are graded as the mesh is, and not
//! cospherical (a lattice's ties take the slow exact in-sphere path, 0.65 s per
//! increment for the 6,557-node gmsh block against 0.15 s).
//!
//! # Formula
//! ```text
//! h(p) = max(h_min, d(p) / 2),  h_min = extent / 32,  d(p): distance to the nearest moving source
//! interior = one volume point per cell of the grid of spacing h_min 2^floor(log2(h(p)/h_min))
//! (rotation, displacement) at the interior nodes: quaternion propagation over
//!   Delaunay(sources + interior), the sources' held
//! ```

use glam::{DMat3, DQuat, DVec3};
use rayon::prelude::*;
use rustc_hash::FxHashMap as HashMap;

use crate::delaunay::{bounds, grid_cell};
use crate::fem::Solver;
use crate::idw::Spin;
use crate::pieces::{Piece, Read, Words};
use crate::{MorphError, Volume};

type V = [f64; 3];

/// The finest interior spacing is the sources' extent over this.
pub const FINEST_CELLS: f64 = 32.0;

/// The interior spacing grows as this times the distance to the moving sources.
const GROWTH: f64 = 0.5;

/// The rotation R = I + S of a source's spin S.
fn rotation_of(spin: &Spin) -> DQuat {
    let column = |c: usize| {
        DVec3::new(
            spin[0][c] + if c == 0 { 1.0 } else { 0.0 },
            spin[1][c] + if c == 1 { 1.0 } else { 0.0 },
            spin[2][c] + if c == 2 { 1.0 } else { 0.0 },
        )
    };
    DQuat::from_mat3(&DMat3::from_cols(column(0), column(1), column(2)))
}

/// Distinct sources (the first of coincident ones, as [`super::fit`] keeps), with
/// their displacements and rotations.
fn distinct(
    dim: usize,
    sources: &[V],
    displacements: &[V],
    spins: Option<&[Spin]>,
) -> (Vec<V>, Vec<V>, Vec<Option<DQuat>>) {
    let mut seen: HashMap<[u64; 3], ()> = HashMap::default();
    let (mut nodes, mut moved, mut rotations) = (Vec::new(), Vec::new(), Vec::new());
    for (i, (p, d)) in sources.iter().zip(displacements).enumerate() {
        if seen.insert(super::coincidence_key(*p, dim), ()).is_none() {
            nodes.push(*p);
            moved.push(*d);
            rotations.push(spins.map(|s| rotation_of(&s[i])));
        }
    }
    (nodes, moved, rotations)
}

/// The graded choice of `volume` points (see the module doc): of the points in one
/// cell of the grid, the first; of a piece's, the first in the whole mesh, every
/// piece's choices met, so that the pieces choose the whole mesh's nodes.
fn graded(dim: usize, nodes: &[V], displacements: &[V], volume: Volume) -> Vec<V> {
    let (volume, piece) = match volume {
        Volume::Whole(v) => (v, None),
        Volume::Piece(v, p) => (v, Some(p)),
    };
    let moving: Vec<V> = nodes
        .iter()
        .zip(displacements)
        .filter(|(_, d)| **d != [0.0; 3])
        .map(|(p, _)| *p)
        .collect();
    // (A piece without points still takes part in the choice.)
    if moving.is_empty() || (volume.is_empty() && piece.is_none()) {
        return Vec::new();
    }
    let (low, high) = bounds(nodes);
    let extent = (0..dim).map(|k| high[k] - low[k]).fold(0.0, f64::max);
    let finest = extent / FINEST_CELLS;
    if !(finest.is_finite() && finest > 0.0) {
        return Vec::new();
    }
    // One moving source per cell of the finest spacing: the level needs the
    // distance only to a cell, and k-d tree queries from far off a surface's many
    // sources are slow (27.6 s for the 1 M wing's points against its 6,929 wing
    // sources; 1.1 s against the thinned ones, in parallel).
    let mut thinned: HashMap<[i64; 3], ()> = HashMap::default();
    let moving: Vec<V> = moving
        .into_iter()
        .filter(|p| {
            thinned
                .insert(grid_cell(*p, low, finest, dim), ())
                .is_none()
        })
        .collect();
    let to_moving: kiddo::ImmutableKdTree<f64, 3> = kiddo::ImmutableKdTree::new_from_slice(&moving);
    let to_source: kiddo::ImmutableKdTree<f64, 3> = kiddo::ImmutableKdTree::new_from_slice(nodes);
    let one = std::num::NonZero::<usize>::MIN;
    let cells: Vec<Option<(i32, [i64; 3])>> = volume
        .par_iter()
        .map(|p| {
            let d = to_moving
                .nearest_one::<kiddo::SquaredEuclidean>(p)
                .distance
                .sqrt();
            let level = ((GROWTH * d).max(finest) / finest).log2().floor() as i32;
            let cell = finest * f64::powi(2.0, level);
            // Bounded: is a source within half a cell?
            let r = 0.5 * cell;
            let near = to_source.nearest_n_within::<kiddo::SquaredEuclidean>(p, r * r, one, false);
            near.is_empty()
                .then(|| (level, grid_cell(*p, low, cell, dim)))
        })
        .collect();
    let Some(piece) = piece else {
        let mut taken: HashMap<(i32, [i64; 3]), ()> = HashMap::default();
        return volume
            .iter()
            .zip(cells)
            .filter_map(|(p, c)| c.filter(|c| taken.insert(*c, ()).is_none()).map(|_| *p))
            .collect();
    };
    chosen_by_pieces(volume, &cells, piece)
}

/// Per grid cell, the point first in the whole mesh (least global position) of
/// every piece's candidates, in the whole mesh's order.
fn chosen_by_pieces(volume: &[V], cells: &[Option<(i32, [i64; 3])>], piece: Piece) -> Vec<V> {
    type Best = HashMap<(i32, [i64; 3]), (u64, V)>;
    let offer = |best: &mut Best, cell: (i32, [i64; 3]), global: u64, p: V| {
        let e = best.entry(cell).or_insert((global, p));
        if global < e.0 {
            *e = (global, p);
        }
    };
    let mut best: Best = HashMap::default();
    for (i, (p, c)) in volume.iter().zip(cells).enumerate() {
        if let Some(c) = c {
            offer(&mut best, *c, piece.global[i], *p);
        }
    }
    let mut w = Words::default();
    for (&(level, cell), &(global, p)) in &best {
        w.u64(level as i64 as u64);
        cell.iter().for_each(|&c| w.u64(c as u64));
        w.u64(global);
        p.iter().for_each(|&v| w.f64(v));
    }
    best.clear();
    for part in piece.collective.all_gather(w.bytes()) {
        let mut r = Read::new(&part);
        while !r.done() {
            let level = r.u64() as i64 as i32;
            let cell = [r.u64() as i64, r.u64() as i64, r.u64() as i64];
            let global = r.u64();
            let p = [r.f64(), r.f64(), r.f64()];
            offer(&mut best, (level, cell), global, p);
        }
    }
    let mut chosen: Vec<(u64, V)> = best.into_values().collect();
    chosen.sort_unstable_by_key(|(g, _)| *g);
    // A point two pieces share is the same point (its cell, should rounding put it
    // in two, chosen once).
    chosen.dedup_by_key(|(g, _)| *g);
    chosen.into_iter().map(|(_, p)| p).collect()
}

/// The unique edges of `simplices`.
fn edges_of(simplices: &[Vec<usize>]) -> Vec<[usize; 2]> {
    let mut edges: Vec<[usize; 2]> = simplices
        .iter()
        .flat_map(|s| {
            (0..s.len()).flat_map(move |a| {
                ((a + 1)..s.len()).map(move |b| [s[a].min(s[b]), s[a].max(s[b])])
            })
        })
        .collect();
    edges.sort_unstable();
    edges.dedup();
    edges
}

/// The graph's nodes and their displacements: the distinct sources, then interior
/// nodes drawn from `volume` (the points the graph will carry) and moved by
/// quaternion propagation with each source's rotation from `spins` (R - I; none:
/// the identity).
pub(crate) fn with_interior(
    dim: usize,
    sources: &[V],
    displacements: &[V],
    spins: Option<&[Spin]>,
    volume: Volume,
) -> Result<(Vec<V>, Vec<V>), MorphError> {
    let (mut nodes, moved, mut rotations) = distinct(dim, sources, displacements, spins);
    let interior = graded(dim, &nodes, &moved, volume);
    if interior.is_empty() || nodes.len() <= dim {
        return Ok((nodes, moved));
    }
    nodes.extend_from_slice(&interior);
    let mut known: Vec<Option<V>> = moved.iter().copied().map(Some).collect();
    known.resize(nodes.len(), None);
    rotations.resize(nodes.len(), None);
    let edges = edges_of(&super::delaunay(dim, &nodes)?);
    let (displacement, _) =
        crate::quaternion::propagate(dim, &nodes, &edges, &known, &rotations, Solver::Auto)?;
    Ok((nodes, displacement))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A square's boundary turned rigidly 30 degrees about its centre: every
    /// interior node turns with it, exactly (a rigid motion of every source is
    /// reproduced by the propagation).
    #[test]
    fn interior_nodes_follow_a_rigid_turn() {
        let angle = 30f64.to_radians();
        let (c, s) = (angle.cos(), angle.sin());
        let turn = |p: V| [c * p[0] - s * p[1], s * p[0] + c * p[1], 0.0];
        let mut sources = Vec::new();
        for k in 0..40 {
            let t = -1.0 + 0.05 * k as f64;
            sources.extend([
                [t, -1.0, 0.0],
                [1.0, t, 0.0],
                [-t, 1.0, 0.0],
                [-1.0, -t, 0.0],
            ]);
        }
        let displacements: Vec<V> = sources
            .iter()
            .map(|p| meshmorph_core::vec3::sub(turn(*p), *p))
            .collect();
        let spin: Spin = [[c - 1.0, -s, 0.0], [s, c - 1.0, 0.0], [0.0, 0.0, 0.0]];
        let spins = vec![spin; sources.len()];
        let volume: Vec<V> = (0..400)
            .map(|k| {
                [
                    -0.95 + 0.1 * (k % 20) as f64,
                    -0.95 + 0.1 * (k / 20) as f64,
                    0.0,
                ]
            })
            .collect();
        let (nodes, moved) = with_interior(
            2,
            &sources,
            &displacements,
            Some(&spins),
            Volume::Whole(&volume),
        )
        .expect("interior");
        assert!(nodes.len() > sources.len(), "no interior node was chosen");
        for (p, d) in nodes.iter().zip(&moved) {
            let want = meshmorph_core::vec3::sub(turn(*p), *p);
            for k in 0..2 {
                assert!((d[k] - want[k]).abs() < 1e-9, "{p:?}: {d:?} vs {want:?}");
            }
        }
    }
}

//! Delaunay triangulations of point sets (2D and 3D) and point location in them,
//! for the Delaunay-graph and RBF-MSA methods.
//!
//! - 2D: spade's Delaunay triangulation (bulk loaded), copied into [`Simplices`]
//!   with the neighbour across each edge.
//! - 3D: Bowyer-Watson insertion, written here: the maintained pure-Rust crate we
//!   measured (`delaunay`) took 36 s for 5,000 points, and qhull needs a C toolchain
//!   with libclang to build. Points are inserted in Morton order; each is located by
//!   a visibility walk from the last new tetrahedron; the cavity is every
//!   tetrahedron whose circumsphere holds the point strictly, grown until each of
//!   its boundary faces sees the point (so cospherical and coplanar input, such as
//!   the nodes of a structured box, still gives positive tetrahedra). The start is
//!   a large enclosing tetrahedron whose four corners stay in the result as
//!   "ghost" vertices: a point outside the hull of the input lands in a tetrahedron
//!   with a ghost corner and is extrapolated from the nearest real one.
//! - Orientation and in-sphere tests are Shewchuk's adaptive exact predicates
//!   (`robust`), so the walk and the cavity never disagree about a sign.
//!
//! # Formula
//! ```text
//! barycentric coefficient  l_i(p) = orient(simplex with corner i replaced by p)
//!                                   / orient(simplex),   sum_i l_i = 1
//! visibility walk          step across the face opposite a corner with l_i < 0
//! ```
//!
//! # References
//! A. Bowyer, "Computing Dirichlet tessellations", Comput. J. 24 (1981); D. F.
//! Watson, "Computing the n-dimensional Delaunay tessellation", Comput. J. 24 (1981);
//! J. R. Shewchuk, "Adaptive precision floating-point arithmetic and fast robust
//! geometric predicates", Discrete Comput. Geom. 18 (1997); O. Devillers, S. Pion,
//! M. Teillaud, "Walking in a triangulation", Int. J. Found. Comput. Sci. 13 (2002).

use rustc_hash::FxHashMap as HashMap;

use rayon::prelude::*;
use robust::{Coord, Coord3D};

use crate::MorphError;

type V = [f64; 3];

/// No neighbour (a hull face).
pub(crate) const NONE: u32 = u32::MAX;

/// Triangles (2D, in the xy-plane) or tetrahedra (3D) over `points`, each with
/// positive orientation, and the simplex across the face opposite each corner.
#[derive(Debug, Clone)]
pub(crate) struct Simplices {
    pub dim: usize,
    /// The input points, then (3D) the four ghost corners.
    pub points: Vec<V>,
    /// How many of `points` are input.
    pub real: usize,
    /// Corners (the first `dim + 1` are used).
    pub corners: Vec<[u32; 4]>,
    pub neighbours: Vec<[u32; 4]>,
}

/// Where a point is: the simplex whose coefficients interpolate it (extrapolate,
/// outside the hull) and those coefficients.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Location {
    pub simplex: u32,
    pub weights: [f64; 4],
}

fn c2(p: V) -> Coord<f64> {
    Coord { x: p[0], y: p[1] }
}

fn c3(p: V) -> Coord3D<f64> {
    Coord3D {
        x: p[0],
        y: p[1],
        z: p[2],
    }
}

/// Exact orientation of a triangle (2D) or tetrahedron (3D): positive for the
/// orientation every stored simplex has.
pub(crate) fn orientation(dim: usize, p: &[V]) -> f64 {
    if dim == 2 {
        robust::orient2d(c2(p[0]), c2(p[1]), c2(p[2]))
    } else {
        robust::orient3d(c3(p[0]), c3(p[1]), c3(p[2]), c3(p[3]))
    }
}

/// The spatial key that orders insertions (and queries) for short walks.
fn morton(p: V, low: V, scale: f64) -> u64 {
    let spread = |v: f64| -> u64 {
        let mut x = (v.clamp(0.0, 1.0) * 1_048_575.0) as u64;
        x &= 0x1f_ffff;
        x = (x | (x << 32)) & 0x1f00000000ffff;
        x = (x | (x << 16)) & 0x1f0000ff0000ff;
        x = (x | (x << 8)) & 0x100f00f00f00f00f;
        x = (x | (x << 4)) & 0x10c30c30c30c30c3;
        (x | (x << 2)) & 0x1249249249249249
    };
    spread((p[0] - low[0]) * scale)
        | (spread((p[1] - low[1]) * scale) << 1)
        | (spread((p[2] - low[2]) * scale) << 2)
}

/// The cell of a grid of spacing `cell` from `low` that holds `p` (in the first
/// `dim` axes).
pub(crate) fn grid_cell(p: V, low: V, cell: f64, dim: usize) -> [i64; 3] {
    [0, 1, 2].map(|k| {
        if k < dim {
            ((p[k] - low[k]) / cell).floor() as i64
        } else {
            0
        }
    })
}

/// The points' bounding box (low and high corners).
pub(crate) fn bounds(points: &[V]) -> (V, V) {
    let mut low = [f64::INFINITY; 3];
    let mut high = [f64::NEG_INFINITY; 3];
    for p in points {
        for k in 0..3 {
            low[k] = low[k].min(p[k]);
            high[k] = high[k].max(p[k]);
        }
    }
    (low, high)
}

/// The indices of `points` in Morton order.
pub(crate) fn spatial_order(points: &[V]) -> Vec<usize> {
    if points.is_empty() {
        return Vec::new();
    }
    let (low, high) = bounds(points);
    let extent = (0..3).map(|k| high[k] - low[k]).fold(0.0, f64::max);
    let scale = if extent > 0.0 { 1.0 / extent } else { 1.0 };
    let mut keyed: Vec<(u64, usize)> = points
        .par_iter()
        .enumerate()
        .map(|(i, p)| (morton(*p, low, scale), i))
        .collect();
    keyed.par_sort_unstable();
    keyed.into_iter().map(|(_, i)| i).collect()
}

/// Where walks start: a simplex per cell of a coarse grid over the
/// triangulation's input points, found by walking to the cell's centre along its
/// row from the row's own start (a walk from the first real simplex). A function
/// of the triangulation only, as [`Simplices::locate_all`] needs.
struct StartGrid {
    low: V,
    cell: [f64; 3],
    cells: [usize; 3],
    start: Vec<u32>,
}

impl StartGrid {
    /// The most cells along an axis (64^3 cells in 3D, 512^2 in 2D).
    const MOST_3D: usize = 64;
    const MOST_2D: usize = 512;

    fn new(s: &Simplices) -> StartGrid {
        let first = (0..s.len()).find(|&t| !s.is_ghost(t)).unwrap_or(0) as u32;
        let (low, high) = bounds(&s.points[..s.real]);
        let per_axis = match s.dim {
            2 => ((s.real as f64).sqrt().ceil() as usize).clamp(1, Self::MOST_2D),
            _ => ((s.real as f64).cbrt().ceil() as usize).clamp(1, Self::MOST_3D),
        };
        let cells = [0, 1, 2].map(|k| if k < s.dim { per_axis } else { 1 });
        let cell = [0, 1, 2].map(|k| {
            let extent = high[k] - low[k];
            if extent.is_finite() && extent > 0.0 {
                extent / cells[k] as f64
            } else {
                1.0
            }
        });
        let low = low.map(|v| if v.is_finite() { v } else { 0.0 });
        let centre = |i: usize, j: usize, k: usize| {
            [
                low[0] + (i as f64 + 0.5) * cell[0],
                low[1] + (j as f64 + 0.5) * cell[1],
                if s.dim == 2 {
                    low[2]
                } else {
                    low[2] + (k as f64 + 0.5) * cell[2]
                },
            ]
        };
        let rows: Vec<Vec<u32>> = (0..cells[1] * cells[2])
            .into_par_iter()
            .map(|row| {
                let (j, k) = (row % cells[1], row / cells[1]);
                let mut at = first;
                (0..cells[0])
                    .map(|i| {
                        at = s.walk(centre(i, j, k), at).unwrap_or(at);
                        at
                    })
                    .collect()
            })
            .collect();
        StartGrid {
            low,
            cell,
            cells,
            start: rows.concat(),
        }
    }

    fn start_for(&self, p: V) -> u32 {
        let index = |k: usize| {
            let f = ((p[k] - self.low[k]) / self.cell[k]).floor();
            if f.is_finite() {
                (f.max(0.0) as usize).min(self.cells[k] - 1)
            } else {
                0
            }
        };
        let (i, j, k) = (index(0), index(1), index(2));
        self.start[(k * self.cells[1] + j) * self.cells[0] + i]
    }
}

impl Simplices {
    /// The Delaunay triangulation of `points` (distinct; the caller merges
    /// duplicates) in `dim` = 2 (x, y) or 3 dimensions.
    pub fn delaunay(dim: usize, points: &[V]) -> Result<Simplices, MorphError> {
        if dim == 2 {
            triangulate(points)
        } else {
            tetrahedralise(points)
        }
    }

    pub fn len(&self) -> usize {
        self.corners.len()
    }

    pub fn corners_of(&self, s: usize) -> &[u32] {
        &self.corners[s][..self.dim + 1]
    }

    /// Whether a simplex has a ghost corner.
    pub fn is_ghost(&self, s: usize) -> bool {
        self.corners_of(s).iter().any(|&c| c as usize >= self.real)
    }

    fn corner_points(&self, s: usize, at: &[V]) -> [V; 4] {
        let mut p = [[0.0; 3]; 4];
        for (k, &c) in self.corners_of(s).iter().enumerate() {
            p[k] = at[c as usize];
        }
        p
    }

    /// Barycentric coefficients of `p` in simplex `s`, each a ratio of adaptive
    /// exact-sign orientations: plain floating-point determinants lose every
    /// digit on the slivers that flat hull faces give (a vertex of one came out
    /// with weights summing to 1.05).
    fn weights(&self, s: usize, p: V) -> [f64; 4] {
        let corners = self.corner_points(s, &self.points);
        let n = self.dim + 1;
        let whole = orientation(self.dim, &corners[..n]);
        let mut w = [0.0; 4];
        if whole == 0.0 {
            w[0] = 1.0;
            return w;
        }
        for i in 0..n {
            let mut q = corners;
            q[i] = p;
            w[i] = orientation(self.dim, &q[..n]) / whole;
        }
        w
    }

    /// Walk from `start` to the simplex that holds `p`: the real simplex that
    /// holds it, or for a point outside the hull the nearest real simplex the walk
    /// reaches (its coefficients then extrapolate).
    pub fn locate(&self, p: V, start: u32) -> Location {
        let n = self.dim + 1;
        let start = if (start as usize) < self.len() {
            start
        } else {
            0
        };
        let walked = self.walk(p, start);
        let found = walked.is_some();
        let mut s = walked.unwrap_or(start) as usize;
        if !found {
            // The walk did not settle (it cannot, in exact arithmetic, in a Delaunay
            // triangulation): take the simplex whose coefficients are least negative.
            s = (0..self.len())
                .filter(|&t| !self.is_ghost(t))
                .map(|t| {
                    let w = self.weights(t, p);
                    (t, w[..n].iter().cloned().fold(f64::INFINITY, f64::min))
                })
                .max_by(|a, b| a.1.total_cmp(&b.1))
                .map_or(0, |(t, _)| t);
        }
        if self.is_ghost(s) {
            if let Some(weights) = self.on_hull_face(s, p) {
                return Location {
                    simplex: s as u32,
                    weights,
                };
            }
            s = self.nearest_real(s, p);
        }
        Location {
            simplex: s as u32,
            weights: self.weights(s, p),
        }
    }

    /// A point on the real part of a ghost tetrahedron (a hull face, edge or
    /// vertex: the box's own boundary nodes lie there) is interpolated on that
    /// part alone, the ghost corners weighing exactly 0.
    fn on_hull_face(&self, s: usize, p: V) -> Option<[f64; 4]> {
        use meshmorph_core::vec3::{cross, dot, sub};
        let corners = self.corner_points(s, &self.points);
        let c = self.corners_of(s);
        for g in (0..4).filter(|&i| c[i] as usize >= self.real) {
            let mut q = corners;
            q[g] = p;
            if orientation(3, &q) != 0.0 {
                return None;
            }
        }
        let real: Vec<usize> = (0..4).filter(|&i| (c[i] as usize) < self.real).collect();
        let mut w = [0.0; 4];
        match real[..] {
            [a] => w[a] = 1.0,
            [a, b] => {
                let e = sub(corners[b], corners[a]);
                let t = dot(sub(p, corners[a]), e) / dot(e, e).max(f64::MIN_POSITIVE);
                w[a] = 1.0 - t;
                w[b] = t;
            }
            [i, j, k] => {
                let (a, b, cc) = (corners[i], corners[j], corners[k]);
                let n = cross(sub(b, a), sub(cc, a));
                let whole = dot(n, n);
                if whole == 0.0 {
                    return None;
                }
                w[i] = dot(n, cross(sub(b, p), sub(cc, p))) / whole;
                w[j] = dot(n, cross(sub(cc, p), sub(a, p))) / whole;
                w[k] = dot(n, cross(sub(a, p), sub(b, p))) / whole;
            }
            _ => return None,
        }
        Some(w)
    }

    /// The simplex that holds `p` (ghosts included), by a visibility walk from
    /// `start`: step across a face whose far side holds `p`, trying the faces from a
    /// turning offset so that the walk cannot cycle. At a hull face (no neighbour;
    /// only in 2D, where there are no ghosts) it stops where it is, for
    /// extrapolation. `None` when it has not settled after more steps than
    /// there are simplices (it cannot, in exact arithmetic, in a Delaunay
    /// triangulation).
    fn walk(&self, p: V, start: u32) -> Option<u32> {
        let n = self.dim + 1;
        let mut t = start as usize;
        let mut turn = 0usize;
        for _ in 0..(4 * self.len() + 64) {
            let corners = self.corner_points(t, &self.points);
            let next = (0..n).map(|k| (k + turn) % n).find(|&i| {
                let mut q = corners;
                q[i] = p;
                orientation(self.dim, &q[..n]) < 0.0
            });
            turn = turn.wrapping_add(1);
            match next.map(|i| self.neighbours[t][i]) {
                Some(nb) if nb != NONE => t = nb as usize,
                _ => return Some(t as u32),
            }
        }
        None
    }

    /// From a ghost simplex, the real one nearest to `p` among those reached by a
    /// search outwards through neighbours.
    fn nearest_real(&self, from: usize, p: V) -> usize {
        let mut seen = vec![from];
        let mut frontier = vec![from];
        let mut best: Option<(usize, f64)> = None;
        while best.is_none() && !frontier.is_empty() {
            let mut next = Vec::new();
            for s in frontier {
                for &nb in &self.neighbours[s][..self.dim + 1] {
                    if nb == NONE || seen.contains(&(nb as usize)) {
                        continue;
                    }
                    let nb = nb as usize;
                    seen.push(nb);
                    if self.is_ghost(nb) {
                        next.push(nb);
                    } else {
                        let c = centroid(&self.corner_points(nb, &self.points)[..self.dim + 1]);
                        let d = meshmorph_core::vec3::norm(meshmorph_core::vec3::sub(c, p));
                        if best.is_none_or(|(_, b)| d < b) {
                            best = Some((nb, d));
                        }
                    }
                }
            }
            frontier = next;
        }
        best.map_or(from, |(s, _)| s)
    }

    /// Locate every point, in parallel. Each point's walk starts from a simplex
    /// that depends on the triangulation alone ([`StartGrid`]), so a point is
    /// located as it would be among any other points: a point on a face or at a
    /// corner, which two or more simplices hold, lands in the same one whichever
    /// points are located with it, in whatever order, on however many threads. The
    /// processes sharing a morph, each locating its own points, then mark the
    /// simplices a single process marks.
    pub fn locate_all(&self, points: &[V]) -> Vec<Location> {
        let grid = StartGrid::new(self);
        points
            .par_iter()
            .map(|p| self.locate(*p, grid.start_for(*p)))
            .collect()
    }

    /// Whether any of `used` simplices is flat or inverted with its corners at `at`
    /// (indexed as `points`).
    pub fn any_inverted(&self, used: &[bool], at: &[V]) -> bool {
        (0..self.len()).into_par_iter().any(|s| {
            used[s] && {
                let p = self.corner_points(s, at);
                orientation(self.dim, &p[..self.dim + 1]) <= 0.0
            }
        })
    }
}

fn centroid(p: &[V]) -> V {
    let mut c = [0.0; 3];
    for q in p {
        for k in 0..3 {
            c[k] += q[k] / p.len() as f64;
        }
    }
    c
}

/// The signed measure (times 2 or 6) in floating point, with the sign convention of
/// [`orientation`].
#[cfg(test)]
fn determinant(dim: usize, p: &[V]) -> f64 {
    if dim == 2 {
        (p[1][0] - p[0][0]) * (p[2][1] - p[0][1]) - (p[1][1] - p[0][1]) * (p[2][0] - p[0][0])
    } else {
        // robust::orient3d is det[a - d; b - d; c - d].
        let a = meshmorph_core::vec3::sub(p[0], p[3]);
        let b = meshmorph_core::vec3::sub(p[1], p[3]);
        let c = meshmorph_core::vec3::sub(p[2], p[3]);
        meshmorph_core::vec3::dot(a, meshmorph_core::vec3::cross(b, c))
    }
}

#[derive(Clone, Copy)]
struct Site {
    at: spade::Point2<f64>,
    index: u32,
}

impl spade::HasPosition for Site {
    type Scalar = f64;
    fn position(&self) -> spade::Point2<f64> {
        self.at
    }
}

fn triangulate(points: &[V]) -> Result<Simplices, MorphError> {
    use spade::Triangulation;
    let sites: Vec<Site> = points
        .iter()
        .enumerate()
        .map(|(i, p)| Site {
            at: spade::Point2::new(p[0], p[1]),
            index: i as u32,
        })
        .collect();
    let t = spade::DelaunayTriangulation::<Site>::bulk_load(sites)
        .map_err(|e| MorphError::input(format!("Delaunay triangulation: {e}")))?;
    let mut corners = Vec::with_capacity(t.num_inner_faces());
    for f in t.inner_faces() {
        let v = f.vertices();
        let mut c = [v[0].data().index, v[1].data().index, v[2].data().index, 0];
        let p = [
            points[c[0] as usize],
            points[c[1] as usize],
            points[c[2] as usize],
        ];
        if orientation(2, &p) < 0.0 {
            c.swap(1, 2);
        }
        corners.push(c);
    }
    if corners.is_empty() {
        return Err(MorphError::ill_posed(
            "the points are collinear: they span no triangle".into(),
        ));
    }
    let mut s = Simplices {
        dim: 2,
        points: points.to_vec(),
        real: points.len(),
        corners,
        neighbours: Vec::new(),
    };
    s.neighbours = link(&s);
    Ok(s)
}

/// Neighbours from shared faces (2D edges; used for spade's triangles).
fn link(s: &Simplices) -> Vec<[u32; 4]> {
    let n = s.dim + 1;
    let mut neighbours = vec![[NONE; 4]; s.len()];
    let mut open: HashMap<Vec<u32>, (u32, usize)> =
        HashMap::with_capacity_and_hasher(2 * s.len(), Default::default());
    for t in 0..s.len() {
        for i in 0..n {
            let mut key: Vec<u32> = (0..n)
                .filter(|&j| j != i)
                .map(|j| s.corners[t][j])
                .collect();
            key.sort_unstable();
            match open.remove(&key) {
                Some((u, j)) => {
                    neighbours[t][i] = u;
                    neighbours[u as usize][j] = t as u32;
                }
                None => {
                    open.insert(key, (t as u32, i));
                }
            }
        }
    }
    neighbours
}

fn tetrahedralise(input: &[V]) -> Result<Simplices, MorphError> {
    let real = input.len();
    if real < 4 {
        return Err(MorphError::ill_posed(format!(
            "{real} points span no tetrahedron"
        )));
    }
    let (low, high) = bounds(input);
    let centre = [0, 1, 2].map(|k| 0.5 * (low[k] + high[k]));
    let size = (0..3)
        .map(|k| high[k] - low[k])
        .fold(0.0, f64::max)
        .max(f64::MIN_POSITIVE);
    let far = 1e4 * size;
    let mut points = input.to_vec();
    for d in [
        [1.0, 1.0, 1.0],
        [1.0, -1.0, -1.0],
        [-1.0, 1.0, -1.0],
        [-1.0, -1.0, 1.0],
    ] {
        points.push([0, 1, 2].map(|k| centre[k] + far * d[k]));
    }
    let g = real as u32;
    let mut first = [g, g + 1, g + 2, g + 3];
    if orientation(3, &first.map(|c| points[c as usize])) < 0.0 {
        first.swap(2, 3);
    }
    let mut s = Simplices {
        dim: 3,
        points,
        real,
        corners: vec![first],
        neighbours: vec![[NONE; 4]],
    };
    let mut alive = vec![true];
    let mut free: Vec<u32> = Vec::new();
    // Per simplex: the insertion that last visited it (cavity membership).
    let mut mark: Vec<u32> = vec![u32::MAX];
    let mut last = 0u32;
    let mut cavity: Vec<u32> = Vec::new();
    let mut boundary: Vec<(u32, usize, u32)> = Vec::new();
    let mut open: HashMap<(u32, u32), (u32, usize)> = HashMap::default();
    let mut created: Vec<u32> = Vec::new();
    for (round, v) in spatial_order(input).into_iter().enumerate() {
        let round = round as u32;
        let p = s.points[v];
        let start = if alive[last as usize] {
            last
        } else {
            (0..alive.len()).find(|&t| alive[t]).unwrap_or(0) as u32
        };
        let home = s.walk(p, start).unwrap_or(start);
        // The cavity: simplices whose circumsphere holds p strictly.
        cavity.clear();
        cavity.push(home);
        mark[home as usize] = round;
        let mut k = 0;
        while k < cavity.len() {
            let t = cavity[k] as usize;
            k += 1;
            for i in 0..4 {
                let nb = s.neighbours[t][i];
                if nb == NONE || mark[nb as usize] == round {
                    continue;
                }
                let c = s.corner_points(nb as usize, &s.points);
                if robust::insphere(c3(c[0]), c3(c[1]), c3(c[2]), c3(c[3]), c3(p)) > 0.0 {
                    mark[nb as usize] = round;
                    cavity.push(nb);
                }
            }
        }
        // Grow it until every boundary face sees p, so every new simplex is positive.
        let mut degenerate = false;
        loop {
            boundary.clear();
            let before = cavity.len();
            for k in 0..before {
                let t = cavity[k];
                for i in 0..4 {
                    let nb = s.neighbours[t as usize][i];
                    if nb != NONE && mark[nb as usize] == round {
                        continue;
                    }
                    let mut q = s.corner_points(t as usize, &s.points);
                    q[i] = p;
                    if orientation(3, &q) > 0.0 {
                        boundary.push((t, i, nb));
                    } else if nb != NONE {
                        mark[nb as usize] = round;
                        cavity.push(nb);
                    }
                }
            }
            if cavity.len() == before {
                break;
            }
            if cavity.len() > 4096 {
                degenerate = true;
                break;
            }
        }
        // A point on an earlier one sees no face: leave it out.
        if degenerate || boundary.is_empty() {
            continue;
        }
        for &t in &cavity {
            alive[t as usize] = false;
        }
        created.clear();
        open.clear();
        for &(t, i, nb) in &boundary {
            let mut c = s.corners[t as usize];
            c[i] = v as u32;
            let id = match free.pop() {
                Some(id) => {
                    s.corners[id as usize] = c;
                    s.neighbours[id as usize] = [NONE; 4];
                    alive[id as usize] = true;
                    mark[id as usize] = u32::MAX;
                    id
                }
                None => {
                    s.corners.push(c);
                    s.neighbours.push([NONE; 4]);
                    alive.push(true);
                    mark.push(u32::MAX);
                    (s.corners.len() - 1) as u32
                }
            };
            s.neighbours[id as usize][i] = nb;
            if nb != NONE {
                for j in 0..4 {
                    if s.neighbours[nb as usize][j] == t {
                        s.neighbours[nb as usize][j] = id;
                    }
                }
            }
            for j in 0..4 {
                if j == i {
                    continue;
                }
                let others: Vec<u32> = (0..4).filter(|&m| m != i && m != j).map(|m| c[m]).collect();
                let key = (others[0].min(others[1]), others[0].max(others[1]));
                match open.remove(&key) {
                    Some((u, uj)) => {
                        s.neighbours[id as usize][j] = u;
                        s.neighbours[u as usize][uj] = id;
                    }
                    None => {
                        open.insert(key, (id, j));
                    }
                }
            }
            created.push(id);
        }
        free.extend_from_slice(&cavity);
        last = created[0];
    }
    // Compact: drop dead slots, renumber neighbours.
    let mut index = vec![NONE; s.len()];
    let mut corners = Vec::new();
    for t in 0..s.len() {
        if alive[t] {
            index[t] = corners.len() as u32;
            corners.push(s.corners[t]);
        }
    }
    let neighbours: Vec<[u32; 4]> = (0..s.len())
        .filter(|&t| alive[t])
        .map(|t| s.neighbours[t].map(|nb| if nb == NONE { NONE } else { index[nb as usize] }))
        .collect();
    s.corners = corners;
    s.neighbours = neighbours;
    if (0..s.len()).all(|t| s.is_ghost(t)) {
        return Err(MorphError::ill_posed(
            "the points are coplanar: they span no tetrahedron".into(),
        ));
    }
    Ok(s)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn lattice(n: usize) -> Vec<V> {
        let mut p = Vec::new();
        for k in 0..n {
            for j in 0..n {
                for i in 0..n {
                    p.push([i as f64, j as f64, k as f64]);
                }
            }
        }
        p
    }

    /// Every tetrahedron positive; every interior face shared by exactly two; the
    /// real tetrahedra fill the hull (volumes add up to the cube's); every
    /// circumsphere empty of other points (Delaunay, cospherical ties allowed).
    #[test]
    fn a_lattice_cube_is_tetrahedralised() {
        let points = lattice(4);
        let s = Simplices::delaunay(3, &points).expect("tetrahedra");
        let mut volume = 0.0;
        for t in 0..s.len() {
            let p = s.corner_points(t, &s.points);
            assert!(orientation(3, &p) > 0.0, "tetrahedron {t} not positive");
            for i in 0..4 {
                let nb = s.neighbours[t][i];
                if nb != NONE {
                    assert!(s.neighbours[nb as usize].contains(&(t as u32)));
                }
            }
            if !s.is_ghost(t) {
                volume += determinant(3, &p) / 6.0;
                for (q, x) in points.iter().enumerate() {
                    if s.corners[t].contains(&(q as u32)) {
                        continue;
                    }
                    let inside = robust::insphere(c3(p[0]), c3(p[1]), c3(p[2]), c3(p[3]), c3(*x));
                    assert!(inside <= 0.0, "point {q} inside tetrahedron {t}'s sphere");
                }
            }
        }
        assert!((volume - 27.0).abs() < 1e-9, "volume {volume}");
    }

    #[test]
    fn located_points_are_interpolated_exactly_by_their_coefficients() {
        let mut points = lattice(3);
        points.push([0.7, 1.3, 0.4]);
        let s = Simplices::delaunay(3, &points).expect("tetrahedra");
        let queries: Vec<V> = (0..200)
            .map(|k| {
                let f = k as f64;
                [(f * 0.618) % 2.0, (f * 0.377) % 2.0, (f * 0.151) % 2.0]
            })
            .collect();
        let located = s.locate_all(&queries);
        for (q, l) in queries.iter().zip(&located) {
            assert!(!s.is_ghost(l.simplex as usize));
            assert!(l.weights.iter().all(|&w| w > -1e-12), "{:?}", l.weights);
            let mut x = [0.0; 3];
            for (k, &c) in s.corners_of(l.simplex as usize).iter().enumerate() {
                for d in 0..3 {
                    x[d] += l.weights[k] * points[c as usize][d];
                }
            }
            for d in 0..3 {
                assert!((x[d] - q[d]).abs() < 1e-12);
            }
        }
        // Outside the hull: extrapolated from a real tetrahedron, still exact for
        // the affine coordinates.
        let out = s.locate([3.0, 1.0, 1.0], 0);
        assert!(!s.is_ghost(out.simplex as usize));
        let sum: f64 = out.weights.iter().sum();
        assert!((sum - 1.0).abs() < 1e-12);
    }

    #[test]
    fn a_square_lattice_is_triangulated_with_neighbours() {
        let points: Vec<V> = (0..25)
            .map(|k| [(k % 5) as f64, (k / 5) as f64, 0.0])
            .collect();
        let s = Simplices::delaunay(2, &points).expect("triangles");
        assert_eq!(s.len(), 32);
        let hull = s
            .neighbours
            .iter()
            .flat_map(|n| &n[..3])
            .filter(|&&n| n == NONE)
            .count();
        assert_eq!(hull, 16, "hull edges");
        let l = s.locate([2.25, 3.5, 0.0], 0);
        let sum: f64 = l.weights[..3].iter().sum();
        assert!((sum - 1.0).abs() < 1e-14 && l.weights[..3].iter().all(|&w| w >= 0.0));
    }
}

//! The mesh as finite elements: simplices and boxes by their corners, with the
//! sizes, centres and distances the stiffening and diffusivity strategies read.
//! Shared by the finite-element solve ([`crate::fem`]), the spring analogies
//! ([`crate::springs`]) and algebraic damping.

use meshmorph_core::vec3::sub;
use meshmorph_core::{CellType, Mesh};
use rayon::prelude::*;

use crate::fem::{Material, V};

/// The elements the methods assemble: corner nodes, `dim + 1` (simplex) or `2^dim`
/// (box) of them.
#[derive(Debug, Clone)]
pub struct Elements {
    pub dim: usize,
    pub simplices: Vec<[usize; 4]>,
    pub boxes: Vec<[usize; 8]>,
    /// Unique edges (springs).
    pub edges: Vec<[usize; 2]>,
    /// Corners of the 2D cells: (vertex, next, previous) (torsional springs).
    pub corners: Vec<[usize; 3]>,
    /// The mesh's point lattice when it is a structured grid (TFI).
    pub structure: Option<[usize; 3]>,
    /// Per element (simplices, then boxes), the mesh cell it comes from (global
    /// index, block order).
    pub cells: Vec<u32>,
    /// Per element, its material (empty: uniform, E = 1 and `--nu`).
    pub materials: Vec<Material>,
}

impl Elements {
    /// The cells of the mesh's own dimension as elements.
    pub fn of(mesh: &Mesh) -> Elements {
        let dim = mesh.dimension() as usize;
        let mut simplices = Vec::new();
        let mut boxes = Vec::new();
        let mut edges = Vec::new();
        let mut corners = Vec::new();
        let mut simplex_cells: Vec<u32> = Vec::new();
        let mut box_cells: Vec<u32> = Vec::new();
        let mut first = 0usize;
        for b in mesh.cells() {
            let t = b.cell_type();
            let start = first;
            first += b.len();
            if t.dimension() as usize != dim {
                continue;
            }
            let cell_edges = meshmorph_core::surface::cell_edges(t);
            for (local, c) in b.iter().enumerate() {
                let cell = (start + local) as u32;
                let (s0, b0) = (simplices.len(), boxes.len());
                for &[i, j] in cell_edges {
                    edges.push([c[i].min(c[j]), c[i].max(c[j])]);
                }
                match t {
                    CellType::Triangle | CellType::Triangle6 => {
                        simplices.push([c[0], c[1], c[2], 0]);
                        for i in 0..3 {
                            corners.push([c[i], c[(i + 1) % 3], c[(i + 2) % 3]]);
                        }
                    }
                    CellType::Quad | CellType::Quad8 | CellType::Quad9 => {
                        boxes.push([c[0], c[1], c[2], c[3], 0, 0, 0, 0]);
                        for i in 0..4 {
                            corners.push([c[i], c[(i + 1) % 4], c[(i + 3) % 4]]);
                        }
                    }
                    CellType::Tetra | CellType::Tetra10 => {
                        simplices.push([c[0], c[1], c[2], c[3]]);
                    }
                    CellType::Hexahedron | CellType::Hexahedron20 | CellType::Hexahedron27 => {
                        boxes.push([c[0], c[1], c[2], c[3], c[4], c[5], c[6], c[7]]);
                    }
                    CellType::Wedge | CellType::Wedge15 | CellType::Wedge18 => {
                        for t in [[0, 1, 2, 3], [1, 2, 3, 4], [2, 3, 4, 5]] {
                            simplices.push(t.map(|k| c[k]));
                        }
                    }
                    CellType::Pyramid | CellType::Pyramid13 => {
                        for t in [[0, 1, 2, 4], [0, 2, 3, 4]] {
                            simplices.push(t.map(|k| c[k]));
                        }
                    }
                    _ => {}
                }
                simplex_cells.resize(s0 + (simplices.len() - s0), cell);
                box_cells.resize(b0 + (boxes.len() - b0), cell);
            }
        }
        simplex_cells.extend(box_cells);
        edges.par_sort_unstable();
        edges.dedup();
        Elements {
            dim,
            simplices,
            boxes,
            edges,
            corners,
            structure: mesh.structure(),
            cells: simplex_cells,
            materials: Vec::new(),
        }
    }

    pub(crate) fn count(&self) -> usize {
        self.simplices.len() + self.boxes.len()
    }

    /// Give each element the material of its mesh cell (`per_cell`, global cell
    /// order); cells without one keep E = 1, `fallback_poisson` and unit thickness.
    pub fn set_materials(&mut self, per_cell: &[Option<Material>], fallback_poisson: f64) {
        let fallback = Material {
            youngs_modulus: 1.0,
            poisson: fallback_poisson,
            thickness: 1.0,
        };
        self.materials = self
            .cells
            .iter()
            .map(|&c| {
                per_cell
                    .get(c as usize)
                    .copied()
                    .flatten()
                    .unwrap_or(fallback)
            })
            .collect();
    }

    pub(crate) fn nodes(&self, e: usize) -> &[usize] {
        let k = self.dim + 1;
        if e < self.simplices.len() {
            &self.simplices[e][..k]
        } else {
            &self.boxes[e - self.simplices.len()][..1 << self.dim]
        }
    }
}

pub(crate) fn dist(a: V, b: V) -> f64 {
    let d = sub(a, b);
    (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt()
}

pub(crate) fn centroid(points: &[V], nodes: &[usize]) -> V {
    let mut c = [0.0; 3];
    for &n in nodes {
        for k in 0..3 {
            c[k] += points[n][k];
        }
    }
    c.map(|x| x / nodes.len() as f64)
}

/// The distance from each element's centre to the nearest of `sources`, by a
/// kd-tree.
pub(crate) fn distances(points: &[V], elements: &Elements, sources: &[usize]) -> Vec<f64> {
    let entries: Vec<[f64; 3]> = sources.iter().map(|&s| points[s]).collect();
    let tree: kiddo::ImmutableKdTree<f64, 3> = kiddo::ImmutableKdTree::new_from_slice(&entries);
    (0..elements.count())
        .into_par_iter()
        .map(|e| {
            let c = centroid(points, elements.nodes(e));
            tree.nearest_one::<kiddo::SquaredEuclidean>(&c)
                .distance
                .sqrt()
        })
        .collect()
}

/// The mesh's size: its bounding box diagonal.
pub(crate) fn mesh_size(points: &[V]) -> f64 {
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for p in points {
        for k in 0..3 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    dist(lo, hi).max(f64::MIN_POSITIVE)
}

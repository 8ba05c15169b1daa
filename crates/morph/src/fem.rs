//! Connectivity-based morphing: the mesh moves as a continuum or a network whose
//! boundary is displaced, solved for the free nodes by finite elements.
//!
//! - Pseudo-solid linear elasticity (`Elastic`): each element is an isotropic
//!   linear-elastic solid (plane stress in 2D, as in the seed's constant-strain
//!   triangles); the prescribed displacements are the boundary conditions.
//! - Laplacian (`Laplacian`): each displacement component solves
//!   `div(gamma grad u) = 0`; with a distance or volume based `gamma` this is the
//!   modified Laplacian of Jasak and Tukovic and of OpenFOAM's diffusivities.
//! - The spring analogies (`Spring`, `TorsionalSpring`, `SemiTorsionalSpring`,
//!   `BallVertexSpring`, `OrthoSemiTorsionalSpring`): equilibrium of the free nodes of
//!   a spring network; their element matrices and references are in
//!   [`crate::springs`].
//!
//! Triangles and tetrahedra are linear (P1) elements; quadrilaterals and hexahedra
//! bilinear and trilinear (Q1, 2x2 and 2x2x2 Gauss points); wedges are split into
//! three tetrahedra and pyramids into two (a documented simplification); quadratic
//! cells are taken by their corners.
//!
//! # Formula
//! ```text
//! partition of the nodes:  prescribed u (known du), free t
//! solve:                   K_tt d_t = -K_tu d_u
//! reactions:               R_u = K_ut d_t + K_uu d_u
//! elasticity:              K_e = int B^T Q(E, nu) B dV,  Q the plane-stress (2D) or
//!                          isotropic (3D) material matrix, B the strain-displacement
//!                          matrix; E per element from the stiffness strategy:
//!                          uniform, inverse volume  E = (V_mean / V)^chi,
//!                          inverse distance  E = (L / d)^chi  (d: element centre to the
//!                          nearest prescribed node, L the mesh size),
//!                          Masud  E = 1 + (1 - V_min / V_max) V_max / V,
//!                          strain energy (Hsu)  E = (psi / psi_mean)^chi, psi each
//!                          element's strain energy density in a first uniform solve
//! Laplacian:               K_e = int gamma grad N_i . grad N_j dV,  gamma uniform,
//!                          (L / d)^q, (L / d)^(2q), exp(-q d / L) or (V_mean / V)^q
//! springs:                 sum_j (u_j - u_i) / |x_j - x_i| = 0 at every free node i
//! ```
//! The systems are symmetric positive definite once a node of each connected piece
//! is prescribed: sparse Cholesky (faer) solves 2D and small 3D ones, conjugate
//! gradients the larger 3D ones, unless told (the solvers are [`crate::linalg`]'s).
//!
//! # References
//! J. T. Batina, "Unsteady Euler airfoil solutions using unstructured dynamic
//! meshes", AIAA J. 28 (1990); K. Stein, T. Tezduyar, R. Benney, "Mesh moving
//! techniques for fluid-structure interactions with large displacements", J. Appl.
//! Mech. 70 (2003); H. Jasak, Z. Tukovic, "Automatic mesh motion for the
//! unstructured finite volume method", Trans. FAMENA 30 (2006).

// Small dense element matrices: index loops read as the formulas do.
#![allow(clippy::needless_range_loop)]

use meshmorph_core::{CellType, Mesh};
use rayon::prelude::*;

pub use crate::linalg::Solver;
use crate::linalg::{invert, solve_system, Bsr};
use crate::motion::sub;
use crate::MorphError;

type V = [f64; 3];

/// How the elements' stiffness varies.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Stiffness {
    Uniform,
    /// `E = (V_mean / V)^exponent`: small cells stiffer (Jacobian-based stiffening).
    InverseVolume {
        exponent: f64,
    },
    /// `E = (L / d)^exponent`, `d` the distance to the nearest prescribed node.
    InverseDistance {
        exponent: f64,
    },
    /// Masud et al.: `E = 1 + (1 - V_min / V_max) V_max / V` (small cells stiffer,
    /// more so the more the sizes vary).
    Masud,
    /// Hsu's two steps: a uniform solve, then `E = (psi / psi_mean)^exponent` from
    /// each element's strain energy density `psi` in it, and the solve again.
    StrainEnergy {
        exponent: f64,
    },
}

/// The Laplacian's diffusivity.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Diffusivity {
    Uniform,
    /// `(L / d)^q`.
    Distance {
        exponent: f64,
    },
    /// `(L / d)^(2q)`.
    DistanceQuadratic {
        exponent: f64,
    },
    /// `exp(-q d / L)`.
    DistanceExponential {
        exponent: f64,
    },
    /// `(V_mean / V)^q`.
    InverseVolume {
        exponent: f64,
    },
}

/// A connectivity-based method.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Physical {
    Elastic {
        poisson: f64,
        stiffness: Stiffness,
    },
    Laplacian {
        diffusivity: Diffusivity,
    },
    Spring,
    /// Linear springs plus Farhat's torsional springs at every corner of the 2D
    /// cells, stiffness 1/sin^2 of the corner's angle, so that no angle closes; in
    /// 3D, Degand and Farhat's 12 triangles per tetrahedron ([`crate::springs`]).
    TorsionalSpring,
    /// Zeng and Ethier's edge springs, stiffened by the angles facing each edge
    /// ([`crate::springs`]), with their coefficient c.
    SemiTorsionalSpring {
        coefficient: f64,
    },
    /// Bottasso's linear springs plus a spring from every element vertex to its
    /// opposite face.
    BallVertexSpring,
    /// Markou's semi-torsional edges (c = `torsional`, k2) with the orthogonal
    /// vertex-to-face springs scaled by `orthogonal` (k1).
    OrthoSemiTorsionalSpring {
        orthogonal: f64,
        torsional: f64,
    },
    /// Zhao and Forhad's algebraic damping ([`crate::damping`]): each free node
    /// copies its nearest moving node, damped by `(1 - s)^exponent`, then `passes`
    /// smoothing sweeps.
    AlgebraicDamping {
        exponent: f64,
        passes: usize,
    },
    /// Quaternion propagation ([`crate::quaternion`]): boundary rotations and
    /// translations smoothed into the volume. Needs the boundary facets, so it runs
    /// through [`crate::morph_connected`], not [`solve`].
    Quaternion,
    /// Transfinite interpolation over a structured block ([`crate::tfi`]); the mesh
    /// must have a point lattice (read from `.vts` or a legacy STRUCTURED_GRID).
    Tfi,
}

impl Physical {
    /// The spring analogies (no element coefficients, no quadrature).
    fn is_spring(&self) -> bool {
        matches!(
            self,
            Physical::Spring
                | Physical::TorsionalSpring
                | Physical::SemiTorsionalSpring { .. }
                | Physical::BallVertexSpring
                | Physical::OrthoSemiTorsionalSpring { .. }
        )
    }

    /// Whether the unknowns are vectors (`dim` per node) rather than one scalar
    /// problem per displacement component.
    fn is_vector(&self) -> bool {
        matches!(
            self,
            Physical::Elastic { .. }
                | Physical::TorsionalSpring
                | Physical::BallVertexSpring
                | Physical::OrthoSemiTorsionalSpring { .. }
        )
    }
}

/// An element's material for elasticity (a Nastran deck's MAT1 through its PSHELL
/// or PSOLID).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Material {
    pub youngs_modulus: f64,
    pub poisson: f64,
    /// Plane-stress thickness (2D); 1 for solids.
    pub thickness: f64,
}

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

    fn count(&self) -> usize {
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

    fn nodes(&self, e: usize) -> &[usize] {
        let k = self.dim + 1;
        if e < self.simplices.len() {
            &self.simplices[e][..k]
        } else {
            &self.boxes[e - self.simplices.len()][..1 << self.dim]
        }
    }
}

fn dist(a: V, b: V) -> f64 {
    let d = sub(a, b);
    (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt()
}

/// Shape-function gradients (physical) and weights at the element's quadrature
/// points: `(gradients per node, weight)` for each point.
fn gradients(points: &[V], nodes: &[usize], dim: usize, simplex: bool) -> Vec<(Vec<V>, f64)> {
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

/// Element size (area or volume).
fn element_size(points: &[V], nodes: &[usize], dim: usize, simplex: bool) -> f64 {
    gradients(points, nodes, dim, simplex)
        .iter()
        .map(|(_, w)| w)
        .sum()
}

fn centroid(points: &[V], nodes: &[usize]) -> V {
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
fn distances(points: &[V], elements: &Elements, sources: &[usize]) -> Vec<f64> {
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
fn mesh_size(points: &[V]) -> f64 {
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

/// Per-element coefficient (E or gamma) for the strategy.
fn coefficients(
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
fn element_matrix(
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

/// What a solve gives back besides the displacements.
#[derive(Debug, Clone, Copy, Default)]
pub struct SolveInfo {
    /// The largest reaction `|R_u|` at a prescribed node.
    pub max_reaction: f64,
    /// Unknowns solved for.
    pub unknowns: usize,
    /// Whether sparse Cholesky (else an iteration) solved it.
    pub direct: bool,
    /// Iterations of CG or Jacobi, summed over the components solved.
    pub iterations: usize,
}

/// What a solve assembles: elements, or springs (edges, then corners or
/// vertex-to-face items), each with its nodes and its matrix over their dofs
/// (node-major, `bs` per node).
struct Items<'a> {
    method: &'a Physical,
    elements: &'a Elements,
    /// Per element: E or gamma (the continuum methods).
    coefficient: Vec<f64>,
    /// Per edge: the semi-torsional angle sum (empty otherwise).
    facing: Vec<f64>,
    /// Vertex-to-face springs (ball-vertex, ortho-semi-torsional).
    balls: Vec<[usize; 4]>,
    /// Tetrahedra of the 3D torsional springs.
    tets: Vec<[usize; 4]>,
}

impl<'a> Items<'a> {
    fn new(
        method: &'a Physical,
        points: &[V],
        elements: &'a Elements,
        sources: &[usize],
        coefficient: Option<Vec<f64>>,
    ) -> Self {
        let coefficient = match coefficient {
            Some(c) => c,
            None if method.is_spring() => Vec::new(),
            None => coefficients(method, points, elements, sources),
        };
        let facing = match method {
            Physical::SemiTorsionalSpring { .. } | Physical::OrthoSemiTorsionalSpring { .. } => {
                crate::springs::opposite_angle_terms(points, elements)
            }
            _ => Vec::new(),
        };
        let balls = match method {
            Physical::BallVertexSpring | Physical::OrthoSemiTorsionalSpring { .. } => {
                crate::springs::ball_items(elements)
            }
            _ => Vec::new(),
        };
        let tets = match method {
            Physical::TorsionalSpring if elements.dim == 3 => {
                crate::springs::torsion_tets(elements)
            }
            _ => Vec::new(),
        };
        Items {
            method,
            elements,
            coefficient,
            facing,
            balls,
            tets,
        }
    }

    fn count(&self) -> usize {
        let edges = self.elements.edges.len();
        match self.method {
            Physical::Spring | Physical::SemiTorsionalSpring { .. } => edges,
            Physical::TorsionalSpring if self.elements.dim == 3 => edges + self.tets.len(),
            Physical::TorsionalSpring => edges + self.elements.corners.len(),
            Physical::BallVertexSpring | Physical::OrthoSemiTorsionalSpring { .. } => {
                edges + self.balls.len()
            }
            _ => self.elements.count(),
        }
    }

    fn nodes(&self, i: usize) -> &[usize] {
        let edges = self.elements.edges.len();
        if !self.method.is_spring() {
            return self.elements.nodes(i);
        }
        if i < edges {
            return &self.elements.edges[i];
        }
        match self.method {
            Physical::TorsionalSpring if self.elements.dim == 3 => &self.tets[i - edges],
            Physical::TorsionalSpring => &self.elements.corners[i - edges],
            _ => &self.balls[i - edges][..=self.elements.dim],
        }
    }

    /// Item `i`'s nodes and matrix.
    fn matrix(&self, points: &[V], i: usize) -> (Vec<usize>, Vec<f64>) {
        let dim = self.elements.dim;
        let edges = self.elements.edges.len();
        if !self.method.is_spring() {
            let k = element_matrix(self.method, points, self.elements, i, self.coefficient[i]);
            return (self.elements.nodes(i).to_vec(), k);
        }
        let nodes = self.nodes(i).to_vec();
        if i < edges {
            let [a, b] = self.elements.edges[i];
            let mut k = 1.0 / dist(points[a], points[b]).max(f64::MIN_POSITIVE);
            match self.method {
                Physical::SemiTorsionalSpring { coefficient } => {
                    k *= 1.0 + coefficient * self.facing[i]
                }
                Physical::OrthoSemiTorsionalSpring { torsional, .. } => {
                    k *= 1.0 + torsional * self.facing[i]
                }
                _ => {}
            }
            let m = if self.method.is_vector() {
                crate::springs::isotropic_edge(k, dim)
            } else {
                vec![k, -k, -k, k]
            };
            return (nodes, m);
        }
        let m = match self.method {
            Physical::TorsionalSpring if dim == 3 => {
                crate::springs::torsional_tet(points, self.tets[i - edges])
            }
            Physical::TorsionalSpring => {
                crate::springs::torsional_corner(points, self.elements.corners[i - edges])
            }
            Physical::OrthoSemiTorsionalSpring { orthogonal, .. } => {
                crate::springs::ball_matrix(points, &nodes, dim, *orthogonal)
            }
            _ => crate::springs::ball_matrix(points, &nodes, dim, 1.0),
        };
        (nodes, m)
    }
}

/// The displacement of every node: `known[n]` for prescribed nodes, solved for the
/// rest.
pub fn solve(
    method: &Physical,
    solver: Solver,
    points: &[V],
    elements: &Elements,
    known: &[Option<V>],
) -> Result<(Vec<V>, SolveInfo), MorphError> {
    if *method == Physical::Quaternion {
        return Err(MorphError::input(
            "quaternion propagation needs the boundary facets: run it through morph_connected"
                .into(),
        ));
    }
    if *method == Physical::Tfi {
        let dims = elements.structure.ok_or_else(|| {
            MorphError::input(
                "transfinite interpolation (tfi) needs a structured grid (read from .vts or a legacy \
                 STRUCTURED_GRID file)"
                    .into(),
            )
        })?;
        let d = crate::tfi::interpolate(points, dims, known)?;
        return Ok((d, SolveInfo::default()));
    }
    if let Physical::AlgebraicDamping { exponent, passes } = *method {
        if !known.iter().any(Option::is_some) {
            return Err(MorphError::input("no prescribed nodes".into()));
        }
        let d = crate::damping::damp(points, elements, known, exponent, passes)?;
        return Ok((d, SolveInfo::default()));
    }
    let Physical::Elastic {
        poisson,
        stiffness: Stiffness::StrainEnergy { exponent },
    } = *method
    else {
        return solve_with(method, solver, points, elements, known, None);
    };
    // Hsu's first step: uniform stiffness; then E from the strain energy density.
    let uniform = Physical::Elastic {
        poisson,
        stiffness: Stiffness::Uniform,
    };
    let (first, _) = solve_with(&uniform, solver, points, elements, known, None)?;
    let density: Vec<f64> = (0..elements.count())
        .into_par_iter()
        .map(|e| {
            let nodes = elements.nodes(e);
            let k = element_matrix(&uniform, points, elements, e, 1.0);
            let dim = elements.dim;
            let u: Vec<f64> = nodes
                .iter()
                .flat_map(|&n| first[n][..dim].to_vec())
                .collect();
            let w = u.len();
            let energy: f64 = (0..w)
                .map(|a| u[a] * (0..w).map(|b| k[a * w + b] * u[b]).sum::<f64>())
                .sum::<f64>()
                * 0.5;
            let size = element_size(points, nodes, dim, e < elements.simplices.len());
            energy / size.max(f64::MIN_POSITIVE)
        })
        .collect();
    let mean = density.iter().sum::<f64>() / density.len().max(1) as f64;
    let floor = 1e-6 * mean.max(f64::MIN_POSITIVE);
    let coefficient = density
        .iter()
        .map(|psi| (psi.max(floor) / mean.max(f64::MIN_POSITIVE)).powf(exponent))
        .collect();
    solve_with(method, solver, points, elements, known, Some(coefficient))
}

fn solve_with(
    method: &Physical,
    solver: Solver,
    points: &[V],
    elements: &Elements,
    known: &[Option<V>],
    coefficient: Option<Vec<f64>>,
) -> Result<(Vec<V>, SolveInfo), MorphError> {
    let dim = elements.dim;
    let sources: Vec<usize> = (0..points.len()).filter(|&n| known[n].is_some()).collect();
    if sources.is_empty() {
        return Err(MorphError::input("no prescribed nodes".into()));
    }
    let assembly = Items::new(method, points, elements, &sources, coefficient);
    let items = assembly.count();
    let item_nodes = |i: usize| -> &[usize] { assembly.nodes(i) };
    // Unknown nodes: free ones that some item touches.
    let mut touched = vec![false; points.len()];
    for i in 0..items {
        for &n in item_nodes(i) {
            touched[n] = true;
        }
    }
    let mut index = vec![u32::MAX; points.len()];
    let mut unknown_nodes = 0usize;
    for n in 0..points.len() {
        if touched[n] && known[n].is_none() {
            index[n] = unknown_nodes as u32;
            unknown_nodes += 1;
        }
    }
    let vector = method.is_vector();
    let bs = if vector { dim } else { 1 };
    let components = if vector { 1 } else { dim };
    let free_lists: Vec<Vec<u32>> = (0..items)
        .into_par_iter()
        .map(|i| {
            item_nodes(i)
                .iter()
                .map(|&n| index[n])
                .filter(|&k| k != u32::MAX)
                .collect()
        })
        .collect();
    let mut k = Bsr::pattern(unknown_nodes, bs, &free_lists);
    drop(free_lists);
    let unknowns = unknown_nodes * bs;
    let mut rhs = vec![0.0; unknowns * components];
    // Element matrices in parallel chunks, scattered in order.
    const CHUNK: usize = 1 << 15;
    for start in (0..items).step_by(CHUNK) {
        let end = (start + CHUNK).min(items);
        let chunk: Vec<(Vec<usize>, Vec<f64>)> = (start..end)
            .into_par_iter()
            .map(|i| assembly.matrix(points, i))
            .collect();
        for (nodes, m) in &chunk {
            let w = nodes.len() * bs;
            for (a, &na) in nodes.iter().enumerate() {
                let ia = index[na];
                if ia == u32::MAX {
                    continue;
                }
                for (b, &nb) in nodes.iter().enumerate() {
                    let ib = index[nb];
                    if ib != u32::MAX {
                        let blk = k.block(ia, ib);
                        for i in 0..bs {
                            for j in 0..bs {
                                blk[i * bs + j] += m[(a * bs + i) * w + b * bs + j];
                            }
                        }
                    } else if let Some(d) = known[nb] {
                        for i in 0..bs {
                            for j in 0..bs {
                                let v = m[(a * bs + i) * w + b * bs + j];
                                if vector {
                                    rhs[ia as usize * bs + i] -= v * d[j];
                                } else {
                                    for c in 0..components {
                                        rhs[c * unknowns + ia as usize] -= v * d[c];
                                    }
                                }
                            }
                        }
                    }
                }
            }
        }
    }
    let mut positions = vec![[0.0; 3]; unknown_nodes];
    for n in 0..points.len() {
        if index[n] != u32::MAX {
            positions[index[n] as usize] = points[n];
        }
    }
    let (solution, iterations, direct) =
        solve_system(&k, &rhs, components, solver, &positions, dim)?;
    let mut displacement: Vec<V> = (0..points.len())
        .map(|n| known[n].unwrap_or([0.0; 3]))
        .collect();
    for n in 0..points.len() {
        let i = index[n];
        if i == u32::MAX {
            continue;
        }
        let i = i as usize;
        for c in 0..bs {
            if vector {
                displacement[n][c] = solution[i * bs + c];
            } else {
                for comp in 0..components {
                    displacement[n][comp] = solution[comp * unknowns + i];
                }
            }
        }
    }
    // Reactions at the prescribed nodes, R_u = K_u. d, from the items that hold one.
    let holds: Vec<usize> = (0..items)
        .into_par_iter()
        .filter(|&i| item_nodes(i).iter().any(|n| known[*n].is_some()))
        .collect();
    let mut reaction = vec![[0.0; 3]; points.len()];
    for chunk in holds.chunks(CHUNK) {
        let mats: Vec<(Vec<usize>, Vec<f64>)> = chunk
            .par_iter()
            .map(|&i| assembly.matrix(points, i))
            .collect();
        for (nodes, m) in &mats {
            let w = nodes.len() * bs;
            for (a, &na) in nodes.iter().enumerate() {
                if known[na].is_none() {
                    continue;
                }
                for (b, &nb) in nodes.iter().enumerate() {
                    for i in 0..bs {
                        for j in 0..bs {
                            let v = m[(a * bs + i) * w + b * bs + j];
                            if vector {
                                reaction[na][i] += v * displacement[nb][j];
                            } else {
                                for c in 0..components {
                                    reaction[na][c] += v * displacement[nb][c];
                                }
                            }
                        }
                    }
                }
            }
        }
    }
    let max_reaction = reaction
        .iter()
        .map(|r| (r[0] * r[0] + r[1] * r[1] + r[2] * r[2]).sqrt())
        .fold(0.0, f64::max);
    Ok((
        displacement,
        SolveInfo {
            max_reaction,
            unknowns: unknowns * components,
            direct,
            iterations,
        },
    ))
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::motion::{BoundaryMotion, Motion};
    use meshmorph_core::{CellBlock, MeshParts};

    /// The survey's rotating block: a 4 x 1 block in a 20 x 20 box, meshed with
    /// 0.5-wide quads, the block's cells removed.
    fn block_in_box() -> (Mesh, Vec<usize>, Vec<usize>) {
        block_in_box_for(40)
    }

    pub(crate) fn block_in_box_for(n: usize) -> (Mesh, Vec<usize>, Vec<usize>) {
        let m = n + 1;
        let at = |i: usize, j: usize| j * m + i;
        let mut conn = Vec::new();
        for j in 0..n {
            for i in 0..n {
                if (16..24).contains(&i) && (19..21).contains(&j) {
                    continue;
                }
                conn.extend([at(i, j), at(i + 1, j), at(i + 1, j + 1), at(i, j + 1)]);
            }
        }
        let mut id = vec![usize::MAX; m * m];
        let mut points = Vec::new();
        for c in conn.iter_mut() {
            if id[*c] == usize::MAX {
                id[*c] = points.len();
                let (i, j) = ((*c % m) as f64, (*c / m) as f64);
                points.push([-10.0 + 0.5 * i, -10.0 + 0.5 * j, 0.0]);
            }
            *c = id[*c];
        }
        let outer: Vec<usize> = (0..points.len())
            .filter(|&k| points[k][0].abs() > 9.99 || points[k][1].abs() > 9.99)
            .collect();
        let block: Vec<usize> = (0..points.len())
            .filter(|&k| points[k][0].abs() <= 2.0 + 1e-9 && points[k][1].abs() <= 0.5 + 1e-9)
            .collect();
        let mesh = Mesh::try_new(MeshParts {
            points,
            cells: vec![CellBlock::new(CellType::Quad, conn).expect("quads")],
            ..MeshParts::default()
        })
        .expect("mesh");
        (mesh, outer, block)
    }

    pub(crate) fn inverted_quads_for(mesh: &Mesh, points: &[V]) -> usize {
        inverted_quads(mesh, points)
    }

    /// The box's `outer` nodes fixed and the `block`'s turned `degrees` about z, in
    /// `steps` increments.
    pub(crate) fn turned_block(
        outer: &[usize],
        block: &[usize],
        degrees: f64,
        steps: usize,
    ) -> BoundaryMotion {
        let turn = Motion::Rigid {
            axis: [0.0, 0.0, 1.0],
            origin: [0.0; 3],
            degrees,
            translate: [0.0; 3],
        };
        let mut prescribed: Vec<(usize, Motion)> =
            outer.iter().map(|&n| (n, Motion::Fixed)).collect();
        prescribed.extend(block.iter().map(|&n| (n, turn.clone())));
        BoundaryMotion {
            prescribed,
            steps,
            ..BoundaryMotion::default()
        }
    }

    fn inverted_quads(mesh: &Mesh, points: &[V]) -> usize {
        mesh.cells()[0]
            .iter()
            .filter(|c| {
                (0..4).any(|i| {
                    let (o, a, b) = (points[c[i]], points[c[(i + 1) % 4]], points[c[(i + 3) % 4]]);
                    let (u, v) = (sub(a, o), sub(b, o));
                    u[0] * v[1] - u[1] * v[0] <= 0.0
                })
            })
            .count()
    }

    /// Linear springs fold cells around a block turned 60 degrees (8 cells, in 30
    /// increments or 60); torsional springs keep every cell valid (from 20 increments
    /// on; with 12, 4 cells fold at the block's corners).
    #[test]
    fn torsional_springs_keep_a_rotated_block_valid() {
        let (mesh, outer, block) = block_in_box();
        assert_eq!(block.len(), 20, "the block's boundary nodes");
        let motion = turned_block(&outer, &block, 60.0, 30);
        let elements = Elements::of(&mesh);
        let run = |m: Physical| {
            let (p, _, _) = crate::morph_connected(
                &elements,
                mesh.points(),
                &motion,
                &m,
                Solver::Direct,
                &|_| {},
            )
            .expect("morph");
            p
        };
        let linear = run(Physical::Spring);
        let torsional = run(Physical::TorsionalSpring);
        let semi = inverted_quads(
            &mesh,
            &run(Physical::SemiTorsionalSpring { coefficient: 1.0 }),
        );
        let ball = inverted_quads(&mesh, &run(Physical::BallVertexSpring));
        let ortho = inverted_quads(
            &mesh,
            &run(Physical::OrthoSemiTorsionalSpring {
                orthogonal: 1.0,
                torsional: 1.0,
            }),
        );
        // Measured: linear 8, semi-torsional 4, ortho-semi-torsional 4, ball-vertex 0
        // (the survey has semi-torsional springs failing past 50 degrees).
        assert_eq!(inverted_quads(&mesh, &linear), 8);
        assert_eq!((semi, ortho, ball), (4, 4, 0));
        assert!(
            inverted_quads(&mesh, &linear) > 0,
            "linear springs should fold some cells"
        );
        assert_eq!(
            inverted_quads(&mesh, &torsional),
            0,
            "torsional springs keep cells valid"
        );
        // The block's nodes end exactly turned.
        let (s, c) = 60f64.to_radians().sin_cos();
        for &n in &block {
            let p = mesh.points()[n];
            let want = [c * p[0] - s * p[1], s * p[0] + c * p[1]];
            assert!(
                (torsional[n][0] - want[0]).abs() < 1e-12
                    && (torsional[n][1] - want[1]).abs() < 1e-12
            );
        }
    }
}
#[cfg(test)]
mod stiffness_tests {
    use super::*;

    /// Masud's coefficients on two triangles of areas 1/2 and 2:
    /// 1 + (1 - 1/4) 2 / V.
    #[test]
    fn masud_stiffens_the_small_cell() {
        let points = [
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [2.0, 0.0, 0.0],
            [0.0, 2.0, 0.0],
        ];
        let elements = Elements {
            dim: 2,
            simplices: vec![[0, 1, 2, 0], [0, 3, 4, 0]],
            boxes: vec![],
            edges: vec![],
            corners: vec![],
            structure: None,
            cells: vec![],
            materials: vec![],
        };
        let method = Physical::Elastic {
            poisson: 0.3,
            stiffness: Stiffness::Masud,
        };
        let c = coefficients(&method, &points, &elements, &[0]);
        assert!(
            (c[0] - 4.0).abs() < 1e-12 && (c[1] - 1.75).abs() < 1e-12,
            "{c:?}"
        );
    }

    /// The survey's block turned 90 degrees in 15 increments: uniform elasticity
    /// folds 6 cells at the block's corners (8 in 30 increments); Hsu's
    /// strain-energy stiffening, which stiffens exactly those cells, none.
    #[test]
    fn strain_energy_stiffening_keeps_a_block_turned_90_degrees_valid() {
        let (mesh, outer, block) = super::tests::block_in_box_for(40);
        let motion = super::tests::turned_block(&outer, &block, 90.0, 15);
        let elements = Elements::of(&mesh);
        let folded = |stiffness: Stiffness| {
            let method = Physical::Elastic {
                poisson: 0.3,
                stiffness,
            };
            let (p, _, _) = crate::morph_connected(
                &elements,
                mesh.points(),
                &motion,
                &method,
                Solver::Direct,
                &|_| {},
            )
            .expect("morph");
            super::tests::inverted_quads_for(&mesh, &p)
        };
        assert_eq!(folded(Stiffness::Uniform), 6);
        assert_eq!(folded(Stiffness::StrainEnergy { exponent: 1.0 }), 0);
    }
}

#[cfg(test)]
pub(crate) mod torsion_3d_tests {
    use super::*;
    use meshmorph_core::{CellBlock, MeshParts};

    /// The survey's block in a box, extruded one cell (0.5) in z: hexahedra.
    fn slab() -> (Mesh, Vec<usize>, Vec<usize>) {
        let (flat, outer, block) = super::tests::block_in_box_for(40);
        let n = flat.points().len();
        let mut points = flat.points().to_vec();
        points.extend(flat.points().iter().map(|p| [p[0], p[1], 0.5]));
        let mut conn = Vec::new();
        for q in flat.cells()[0].iter() {
            conn.extend_from_slice(q);
            conn.extend(q.iter().map(|&k| k + n));
        }
        let mesh = Mesh::try_new(MeshParts {
            points,
            cells: vec![CellBlock::new(CellType::Hexahedron, conn).expect("hexes")],
            ..MeshParts::default()
        })
        .expect("slab");
        let both = |v: Vec<usize>| v.iter().flat_map(|&k| [k, k + n]).collect::<Vec<_>>();
        (mesh, both(outer), both(block))
    }

    /// Hexahedra with a corner whose Jacobian is not positive.
    pub(crate) fn inverted_hexes(mesh: &Mesh, points: &[V]) -> usize {
        mesh.cells()[0]
            .iter()
            .filter(|c| {
                crate::springs::HEX_NEIGHBOURS
                    .iter()
                    .enumerate()
                    .any(|(k, nb)| {
                        let o = points[c[k]];
                        let e: Vec<V> = nb.iter().map(|&m| sub(points[c[m]], o)).collect();
                        let det = e[0][0] * (e[1][1] * e[2][2] - e[1][2] * e[2][1])
                            - e[0][1] * (e[1][0] * e[2][2] - e[1][2] * e[2][0])
                            + e[0][2] * (e[1][0] * e[2][1] - e[1][1] * e[2][0]);
                        det <= 0.0
                    })
            })
            .count()
    }

    /// The block turned 90 degrees in 10 increments, in 3D: linear springs fold
    /// hexahedra at its corners; Degand and Farhat's torsional springs fold none.
    #[test]
    fn torsional_springs_keep_a_block_turned_in_3d_valid() {
        let (mesh, outer, block) = slab();
        let elements = Elements::of(&mesh);
        let motion = super::tests::turned_block(&outer, &block, 90.0, 10);
        let folded = |m: Physical| {
            let (p, _, _) = crate::morph_connected(
                &elements,
                mesh.points(),
                &motion,
                &m,
                Solver::Auto,
                &|_| {},
            )
            .expect("morph");
            inverted_hexes(&mesh, &p)
        };
        let linear = folded(Physical::Spring);
        assert!(linear >= 8, "linear springs folded {linear}");
        assert_eq!(folded(Physical::TorsionalSpring), 0);
    }
}

#[cfg(test)]
mod coarse_tests {
    use super::*;
    use meshmorph_core::{CellBlock, MeshParts};

    /// CG with the two-level preconditioner gives Cholesky's field, in a fraction
    /// of block Jacobi's iterations: an 80 x 60 quad plate (4,941 nodes), the left
    /// edge fixed, the right edge moved, elasticity and the Laplacian.
    #[test]
    fn two_level_cg_matches_cholesky_in_few_iterations() {
        let (nx, ny) = (80, 60);
        let points: Vec<V> = (0..(nx + 1) * (ny + 1))
            .map(|k| {
                [
                    (k % (nx + 1)) as f64 * 0.1,
                    (k / (nx + 1)) as f64 * 0.1,
                    0.0,
                ]
            })
            .collect();
        let mut conn = Vec::new();
        for j in 0..ny {
            for i in 0..nx {
                let at = |i: usize, j: usize| j * (nx + 1) + i;
                conn.extend([at(i, j), at(i + 1, j), at(i + 1, j + 1), at(i, j + 1)]);
            }
        }
        let mesh = Mesh::try_new(MeshParts {
            points,
            cells: vec![CellBlock::new(CellType::Quad, conn).expect("quads")],
            ..MeshParts::default()
        })
        .expect("plate");
        let known: Vec<Option<V>> = mesh
            .points()
            .iter()
            .map(|p| {
                if p[0] < 1e-9 {
                    Some([0.0; 3])
                } else if p[0] > 8.0 - 1e-9 {
                    Some([0.3, 0.5 * p[1] / 6.0, 0.0])
                } else {
                    None
                }
            })
            .collect();
        let elements = Elements::of(&mesh);
        for method in [
            Physical::Elastic {
                poisson: 0.3,
                stiffness: Stiffness::Uniform,
            },
            Physical::Laplacian {
                diffusivity: Diffusivity::Uniform,
            },
        ] {
            let (direct, _) =
                solve(&method, Solver::Direct, mesh.points(), &elements, &known).expect("direct");
            let cg = Solver::Cg {
                tolerance: 1e-12,
                max_iterations: 100_000,
            };
            let (iterated, info) =
                solve(&method, cg, mesh.points(), &elements, &known).expect("cg");
            let worst = direct
                .iter()
                .flatten()
                .zip(iterated.iter().flatten())
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max);
            assert!(worst < 1e-9, "{method:?}: {worst:e}");
            // Measured: 203 and 193 iterations (both components for the Laplacian);
            // block Jacobi alone took 540 and 311.
            let limit = match method {
                Physical::Elastic { .. } => 270,
                _ => 230,
            };
            assert!(
                info.iterations < limit,
                "{method:?}: {} iterations",
                info.iterations
            );
        }
    }
}

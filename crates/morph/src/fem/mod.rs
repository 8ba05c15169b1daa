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

use rayon::prelude::*;

pub use crate::linalg::Solver;
use crate::linalg::{invert, solve_system, Bsr};
use crate::MorphError;

pub(crate) type V = [f64; 3];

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

mod assembly;
mod matrices;
#[cfg(test)]
pub(crate) mod tests;

pub use crate::elements::Elements;
use crate::elements::*;
use assembly::Items;
use matrices::*;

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

//! The sparse linear algebra of the connectivity-based methods (finite elements,
//! springs, quaternion blending): a symmetric block-compressed-row matrix built from
//! the elements' node pattern, and its solvers: sparse Cholesky (faer), conjugate
//! gradients and Jacobi iteration.
//!
//! CG's preconditioner is two-level: block Jacobi plus a coarse correction on
//! aggregates of about 125 nodes (the Galerkin matrix Z^T K Z of their
//! piecewise-constant vectors, by sparse Cholesky), which took the 1 M-node
//! elasticity benchmark from 192 s to 47 s.

// Small dense blocks: index loops read as the formulas do.
#![allow(clippy::needless_range_loop)]

use faer::linalg::solvers::Solve;
use faer::sparse::{SparseColMat, Triplet};
use faer::{Mat, Side};
use rayon::prelude::*;

use crate::MorphError;

type V = [f64; 3];

/// Inverse and determinant of a 2x2 or 3x3 matrix (row-major, `d` rows).
pub(crate) fn invert(m: &[[f64; 3]; 3], d: usize) -> Option<([[f64; 3]; 3], f64)> {
    let mut inv = [[0.0; 3]; 3];
    let det = if d == 2 {
        let det = m[0][0] * m[1][1] - m[0][1] * m[1][0];
        if det == 0.0 {
            return None;
        }
        inv[0][0] = m[1][1] / det;
        inv[0][1] = -m[0][1] / det;
        inv[1][0] = -m[1][0] / det;
        inv[1][1] = m[0][0] / det;
        det
    } else {
        let c = |i: usize, j: usize| {
            let (r0, r1) = ((i + 1) % 3, (i + 2) % 3);
            let (c0, c1) = ((j + 1) % 3, (j + 2) % 3);
            m[r0][c0] * m[r1][c1] - m[r0][c1] * m[r1][c0]
        };
        let det = m[0][0] * c(0, 0) + m[0][1] * c(0, 1) + m[0][2] * c(0, 2);
        if det == 0.0 {
            return None;
        }
        for i in 0..3 {
            for j in 0..3 {
                inv[j][i] = c(i, j) / det;
            }
        }
        det
    };
    Some((inv, det))
}

/// How the sparse systems are solved.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Solver {
    /// Cholesky for 2D meshes and for up to 20,000 unknowns, else CG.
    Auto,
    Direct,
    /// Preconditioned conjugate gradients to a relative residual.
    Cg {
        tolerance: f64,
        max_iterations: usize,
    },
    /// Jacobi iteration (springs), to a relative change.
    Jacobi {
        tolerance: f64,
        max_iterations: usize,
    },
}

/// A symmetric matrix in block-compressed rows: node-level rows and columns, each
/// entry a `bs x bs` block (bs = 3 or 2 for elasticity, 1 for the scalar problems).
/// Built from the elements' node pattern, so that assembly never sorts one triplet
/// per matrix entry (150 M of them for a million tets).
pub(crate) struct Bsr {
    bs: usize,
    offsets: Vec<usize>,
    columns: Vec<u32>,
    values: Vec<f64>,
}

impl Bsr {
    /// The pattern of `rows` unknown nodes from each item's unknown nodes.
    pub(crate) fn pattern(rows: usize, bs: usize, items: &[Vec<u32>]) -> Bsr {
        let mut pairs: Vec<(u32, u32)> = items
            .par_iter()
            .flat_map_iter(|nodes| {
                nodes
                    .iter()
                    .flat_map(move |&a| nodes.iter().map(move |&b| (a, b)))
            })
            .collect();
        pairs.par_sort_unstable();
        pairs.dedup();
        let mut offsets = vec![0usize; rows + 1];
        for &(a, _) in &pairs {
            offsets[a as usize + 1] += 1;
        }
        for r in 0..rows {
            offsets[r + 1] += offsets[r];
        }
        let columns: Vec<u32> = pairs.into_iter().map(|(_, b)| b).collect();
        let values = vec![0.0; columns.len() * bs * bs];
        Bsr {
            bs,
            offsets,
            columns,
            values,
        }
    }

    pub(crate) fn rows(&self) -> usize {
        self.offsets.len() - 1
    }

    /// The block (a, b), which the pattern holds.
    pub(crate) fn block(&mut self, a: u32, b: u32) -> &mut [f64] {
        let (lo, hi) = (self.offsets[a as usize], self.offsets[a as usize + 1]);
        let k = lo + self.columns[lo..hi].partition_point(|c| *c < b);
        let bb = self.bs * self.bs;
        &mut self.values[k * bb..(k + 1) * bb]
    }

    fn multiply(&self, x: &[f64], y: &mut [f64]) {
        match self.bs {
            1 => self.multiply_blocks::<1>(x, y),
            2 => self.multiply_blocks::<2>(x, y),
            _ => self.multiply_blocks::<3>(x, y),
        }
    }

    /// `y = K x` with the block size known at compile time, so the block loops
    /// unroll.
    fn multiply_blocks<const B: usize>(&self, x: &[f64], y: &mut [f64]) {
        y.par_chunks_mut(B)
            .enumerate()
            .with_min_len(1024)
            .for_each(|(r, out)| {
                let mut acc = [0.0; B];
                let (lo, hi) = (self.offsets[r], self.offsets[r + 1]);
                for (k, &c) in (lo..hi).zip(&self.columns[lo..hi]) {
                    let c = c as usize;
                    let blk = &self.values[k * B * B..(k + 1) * B * B];
                    let xc = &x[c * B..c * B + B];
                    for i in 0..B {
                        for j in 0..B {
                            acc[i] += blk[i * B + j] * xc[j];
                        }
                    }
                }
                out.copy_from_slice(&acc);
            });
    }

    /// The inverses of the diagonal blocks (block Jacobi), row-major.
    fn inverse_diagonal(&self) -> Vec<f64> {
        let bs = self.bs;
        let mut out = vec![0.0; self.rows() * bs * bs];
        out.par_chunks_mut(bs * bs)
            .enumerate()
            .for_each(|(r, inv)| {
                let (lo, hi) = (self.offsets[r], self.offsets[r + 1]);
                let k = lo + self.columns[lo..hi].partition_point(|c| (*c as usize) < r);
                let blk = &self.values[k * bs * bs..(k + 1) * bs * bs];
                let mut m = [[0.0; 3]; 3];
                for i in 0..bs {
                    for j in 0..bs {
                        m[i][j] = blk[i * bs + j];
                    }
                }
                match if bs == 1 {
                    (m[0][0] != 0.0)
                        .then(|| ([[1.0 / m[0][0], 0.0, 0.0], [0.0; 3], [0.0; 3]], m[0][0]))
                } else {
                    invert(&m, bs)
                } {
                    Some((mi, _)) => {
                        for i in 0..bs {
                            for j in 0..bs {
                                inv[i * bs + j] = mi[i][j];
                            }
                        }
                    }
                    None => {
                        for i in 0..bs {
                            inv[i * bs + i] = 1.0;
                        }
                    }
                }
            });
        out
    }

    /// The lower triangle as a faer sparse matrix (scalar rows and columns).
    fn lower(&self) -> Result<SparseColMat<usize, f64>, MorphError> {
        let bs = self.bs;
        let mut triplets = Vec::with_capacity(self.values.len() / 2 + self.rows() * bs);
        for r in 0..self.rows() {
            for k in self.offsets[r]..self.offsets[r + 1] {
                let c = self.columns[k] as usize;
                if c < r {
                    continue;
                }
                for i in 0..bs {
                    for j in 0..bs {
                        let (row, col) = (c * bs + j, r * bs + i);
                        if row >= col {
                            triplets.push(Triplet::new(
                                row,
                                col,
                                self.values[k * bs * bs + i * bs + j],
                            ));
                        }
                    }
                }
            }
        }
        let n = self.rows() * bs;
        SparseColMat::<usize, f64>::try_new_from_triplets(n, n, &triplets)
            .map_err(|e| MorphError::singular(format!("stiffness matrix: {e:?}")))
    }
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.par_iter().zip(b).map(|(x, y)| x * y).sum()
}

fn precondition(inv: &[f64], bs: usize, r: &[f64], z: &mut [f64]) {
    z.par_chunks_mut(bs).enumerate().for_each(|(k, zk)| {
        let m = &inv[k * bs * bs..(k + 1) * bs * bs];
        for i in 0..bs {
            zk[i] = (0..bs).map(|j| m[i * bs + j] * r[k * bs + j]).sum();
        }
    });
}

/// The coarse level of a two-level preconditioner: unknown nodes gathered into
/// aggregates (cells of a regular grid over their positions, about `AGGREGATE`
/// nodes each), the coarse space Z their piecewise-constant vectors (one per
/// component), and the Galerkin matrix Z^T K Z factored by sparse Cholesky. The
/// preconditioner is additive: M^-1 r = D^-1 r + Z (Z^T K Z)^-1 Z^T r, D the diagonal
/// blocks; the coarse correction carries the smooth error that block Jacobi leaves
/// to hundreds of iterations.
struct Coarse {
    aggregate: Vec<u32>,
    count: usize,
    bs: usize,
    llt: faer::sparse::linalg::solvers::Llt<usize, f64>,
}

/// Nodes per aggregate (5 x 5 x 5 in a 3D grid). Measured on the 1 M-node tet
/// elasticity benchmark: 64 gave 150 iterations in 51 s of solving (the coarse
/// Cholesky solve, 50,700 unknowns, cost as much as the product with K), 125 gave
/// 177 in 42 s.
const AGGREGATE: f64 = 125.0;

/// Unknown nodes from which CG gets the coarse level.
const COARSE_FROM: usize = 4000;

impl Coarse {
    fn new(k: &Bsr, positions: &[V], dim: usize) -> Result<Coarse, MorphError> {
        let n = k.rows();
        let bs = k.bs;
        let mut lo = [f64::INFINITY; 3];
        let mut hi = [f64::NEG_INFINITY; 3];
        for p in positions {
            for c in 0..3 {
                lo[c] = lo[c].min(p[c]);
                hi[c] = hi[c].max(p[c]);
            }
        }
        let extent: f64 = (0..dim)
            .map(|c| (hi[c] - lo[c]).max(f64::MIN_POSITIVE))
            .product();
        let h = (extent * AGGREGATE / n.max(1) as f64).powf(1.0 / dim as f64);
        let mut index: std::collections::HashMap<[i64; 3], u32> = Default::default();
        let aggregate: Vec<u32> = positions
            .iter()
            .map(|p| {
                let key: [i64; 3] = std::array::from_fn(|c| {
                    if c < dim {
                        ((p[c] - lo[c]) / h) as i64
                    } else {
                        0
                    }
                });
                let next = index.len() as u32;
                *index.entry(key).or_insert(next)
            })
            .collect();
        let count = index.len();
        // Nodes by aggregate, then each aggregate's row of Z^T K Z.
        let mut members: Vec<Vec<usize>> = vec![Vec::new(); count];
        for (i, &a) in aggregate.iter().enumerate() {
            members[a as usize].push(i);
        }
        let bb = bs * bs;
        let rows: Vec<Vec<(u32, Vec<f64>)>> = members
            .par_iter()
            .map(|nodes| {
                let mut row: std::collections::HashMap<u32, Vec<f64>> = Default::default();
                for &i in nodes {
                    for kk in k.offsets[i]..k.offsets[i + 1] {
                        let b = aggregate[k.columns[kk] as usize];
                        let acc = row.entry(b).or_insert_with(|| vec![0.0; bb]);
                        for (x, v) in acc.iter_mut().zip(&k.values[kk * bb..(kk + 1) * bb]) {
                            *x += v;
                        }
                    }
                }
                row.into_iter().collect()
            })
            .collect();
        let mut triplets = Vec::new();
        for (a, row) in rows.iter().enumerate() {
            for (b, blk) in row {
                let b = *b as usize;
                for i in 0..bs {
                    for j in 0..bs {
                        let (r, c) = (a * bs + i, b * bs + j);
                        if r >= c {
                            triplets.push(Triplet::new(r, c, blk[i * bs + j]));
                        }
                    }
                }
            }
        }
        let size = count * bs;
        let m = SparseColMat::<usize, f64>::try_new_from_triplets(size, size, &triplets)
            .map_err(|e| MorphError::singular(format!("coarse matrix: {e:?}")))?;
        let llt = m.sp_cholesky(Side::Lower).map_err(|_| {
            MorphError::singular("the coarse matrix is not positive definite".into())
        })?;
        Ok(Coarse {
            aggregate,
            count,
            bs,
            llt,
        })
    }

    /// z += Z (Z^T K Z)^-1 Z^T r.
    fn correct(&self, r: &[f64], z: &mut [f64]) {
        let bs = self.bs;
        let mut rc = Mat::<f64>::zeros(self.count * bs, 1);
        for (i, &a) in self.aggregate.iter().enumerate() {
            for c in 0..bs {
                rc[(a as usize * bs + c, 0)] += r[i * bs + c];
            }
        }
        self.llt.solve_in_place(rc.as_mut());
        z.par_chunks_mut(bs).enumerate().for_each(|(i, zi)| {
            let a = self.aggregate[i] as usize;
            for c in 0..bs {
                zi[c] += rc[(a * bs + c, 0)];
            }
        });
    }
}

/// Block-Jacobi-preconditioned conjugate gradients from `x`, with the coarse
/// correction when given.
fn cg(
    k: &Bsr,
    rhs: &[f64],
    mut x: Vec<f64>,
    tolerance: f64,
    max_iterations: usize,
    coarse: Option<&Coarse>,
) -> Result<(Vec<f64>, usize), MorphError> {
    let n = rhs.len();
    let bs = k.bs;
    let inv = k.inverse_diagonal();
    let precondition = |r: &[f64], z: &mut [f64]| {
        precondition(&inv, bs, r, z);
        if let Some(c) = coarse {
            c.correct(r, z);
        }
    };
    let norm_b = dot(rhs, rhs).sqrt();
    if norm_b == 0.0 {
        return Ok((vec![0.0; n], 0));
    }
    let mut kx = vec![0.0; n];
    k.multiply(&x, &mut kx);
    let mut r: Vec<f64> = rhs.iter().zip(&kx).map(|(b, a)| b - a).collect();
    let mut z = vec![0.0; n];
    precondition(&r, &mut z);
    let mut p = z.clone();
    let mut rz = dot(&r, &z);
    let mut kp = vec![0.0; n];
    for iteration in 0..max_iterations {
        if dot(&r, &r).sqrt() <= tolerance * norm_b {
            return Ok((x, iteration));
        }
        k.multiply(&p, &mut kp);
        let alpha = rz / dot(&p, &kp);
        x.par_iter_mut()
            .zip(&p)
            .for_each(|(xi, pi)| *xi += alpha * pi);
        r.par_iter_mut()
            .zip(&kp)
            .for_each(|(ri, ki)| *ri -= alpha * ki);
        precondition(&r, &mut z);
        let rz_new = dot(&r, &z);
        let beta = rz_new / rz;
        rz = rz_new;
        p.par_iter_mut()
            .zip(&z)
            .for_each(|(pi, zi)| *pi = zi + beta * *pi);
    }
    Err(MorphError::singular(format!(
        "conjugate gradients did not reach {tolerance:e} in {max_iterations} iterations"
    )))
}

/// (Block) Jacobi iteration `x <- x + D^-1 (b - K x)`, D the diagonal blocks.
fn jacobi(
    k: &Bsr,
    rhs: &[f64],
    tolerance: f64,
    max_iterations: usize,
) -> Result<(Vec<f64>, usize), MorphError> {
    let n = rhs.len();
    let inv = k.inverse_diagonal();
    let mut x = vec![0.0; n];
    let mut kx = vec![0.0; n];
    let mut residual = vec![0.0; n];
    let mut step = vec![0.0; n];
    for iteration in 1..=max_iterations {
        k.multiply(&x, &mut kx);
        residual
            .par_iter_mut()
            .zip(rhs)
            .zip(&kx)
            .for_each(|((r, b), a)| *r = b - a);
        precondition(&inv, k.bs, &residual, &mut step);
        let change = step.iter().fold(0f64, |m, v| m.max(v.abs()));
        x.par_iter_mut().zip(&step).for_each(|(xi, s)| *xi += s);
        let scale = x.iter().fold(f64::MIN_POSITIVE, |m, v| m.max(v.abs()));
        if change <= tolerance * scale {
            return Ok((x, iteration));
        }
    }
    Err(MorphError::singular(format!(
        "Jacobi iteration did not settle to {tolerance:e} in {max_iterations} iterations"
    )))
}

/// Solve `K X = B` for `components` right-hand sides (stored one after another in
/// `rhs`), by sparse Cholesky or (two-level) CG as `solver` says; `positions` are
/// the unknown nodes' places (for the coarse aggregates). Returns the solution in
/// the same layout, CG iterations, and whether the solve was direct.
pub(crate) fn solve_system(
    k: &Bsr,
    rhs: &[f64],
    components: usize,
    solver: Solver,
    positions: &[V],
    dim: usize,
) -> Result<(Vec<f64>, usize, bool), MorphError> {
    solve_system_to(k, rhs, components, solver, positions, dim, 1e-10)
}

/// [`solve_system`], with CG's relative tolerance `auto_tolerance` when the
/// solver is left to choose (`Solver::Auto`) and it iterates.
pub(crate) fn solve_system_to(
    k: &Bsr,
    rhs: &[f64],
    components: usize,
    solver: Solver,
    positions: &[V],
    dim: usize,
    auto_tolerance: f64,
) -> Result<(Vec<f64>, usize, bool), MorphError> {
    let unknowns = k.rows() * k.bs;
    let unknown_nodes = positions.len();
    let direct = match solver {
        Solver::Direct => true,
        // Measured here: 3D elasticity with 85 k unknowns took 9.6 s by Cholesky and
        // 1.7 s by CG; 2D systems factor quickly at any size we have met.
        Solver::Auto => dim == 2 || unknowns <= 20_000,
        _ => false,
    };
    let mut iterations = 0;
    let solution: Vec<f64> = if unknowns == 0 {
        Vec::new()
    } else if direct {
        let m = k.lower()?;
        let llt = m.sp_cholesky(Side::Lower).map_err(|_| {
            MorphError::singular(
                "the stiffness matrix is not positive definite: is every piece of the mesh \
                 held by a prescribed node?"
                    .into(),
            )
        })?;
        let mut b = Mat::<f64>::zeros(unknowns, components);
        for c in 0..components {
            for i in 0..unknowns {
                b[(i, c)] = rhs[c * unknowns + i];
            }
        }
        llt.solve_in_place(b.as_mut());
        let mut out = vec![0.0; unknowns * components];
        for c in 0..components {
            for i in 0..unknowns {
                out[c * unknowns + i] = b[(i, c)];
            }
        }
        out
    } else {
        // The two-level preconditioner for CG on systems large enough to pay for
        // its setup.
        let coarse = match solver {
            Solver::Jacobi { .. } => None,
            _ if unknown_nodes < COARSE_FROM => None,
            _ => Some(Coarse::new(k, positions, dim)?),
        };
        let mut out = Vec::with_capacity(unknowns * components);
        for c in 0..components {
            let b = &rhs[c * unknowns..(c + 1) * unknowns];
            let (x, n) = match solver {
                Solver::Jacobi {
                    tolerance,
                    max_iterations,
                } => jacobi(k, b, tolerance, max_iterations)?,
                Solver::Cg {
                    tolerance,
                    max_iterations,
                } => cg(
                    k,
                    b,
                    vec![0.0; unknowns],
                    tolerance,
                    max_iterations,
                    coarse.as_ref(),
                )?,
                _ => cg(
                    k,
                    b,
                    vec![0.0; unknowns],
                    auto_tolerance,
                    20 * unknowns.max(100),
                    coarse.as_ref(),
                )?,
            };
            iterations += n;
            out.extend(x);
        }
        out
    };
    Ok((solution, iterations, direct))
}

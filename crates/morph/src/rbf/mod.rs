//! Radial basis function interpolation of boundary displacements.
//!
//! # Formula
//! ```text
//! s(x) = sum_i lambda_i phi(|x - c_i|) + p(x),   p in span{1, x, y[, z]}
//!
//! [ M   P ] [ lambda ]   [ d ]      M_ij = phi(|c_i - c_j|)
//! [ P^T 0 ] [ beta   ] = [ 0 ]      P_i  = (1, x_i, y_i[, z_i])
//! ```
//! one system, three right-hand sides (dx, dy, dz). The polynomial columns use
//! coordinates shifted to the centres' mean and scaled by their spread (as scipy
//! does), which spans the same space and keeps the system well conditioned.
//!
//! Solvers, chosen by the matrix:
//! - positive definite kernel, no polynomial: Cholesky of M (when rounding makes M
//!   numerically semi-definite, the LBL^T route below, checked by its residual);
//! - positive definite kernel with a polynomial: Cholesky of M and the small Schur
//!   complement `P^T M^-1 P` (an exact block elimination);
//! - conditionally positive definite kernel (linear, cubic, tps, mq) with the
//!   polynomial it needs: the kernel matrix is positive definite on the null space of
//!   P^T, so Householder QR of P, a two-sided update of M, and Cholesky of the
//!   trailing block (Beatson, Light and Billings' approach);
//! - otherwise (quintic with a linear term, or when that Cholesky fails): the
//!   symmetric indefinite saddle system through Bunch-Kaufman LBL^T, checked by its
//!   residual;
//! - compact support (Wendland): M is sparse (neighbours within the radius from a
//!   kd-tree), factored by sparse Cholesky, with the same Schur step for the
//!   polynomial.
//!
//! # References
//! A. de Boer, M. van der Schoot, H. Bijl, "Mesh deformation based on radial basis
//! function interpolation", Computers & Structures 85 (2007) 784-795.
//! T. C. S. Rendall, C. B. Allen, "Efficient mesh motion using radial basis functions
//! with data reduction algorithms", J. Comput. Phys. 228 (2009) 6231-6249.

use faer::linalg::solvers::Solve;
use faer::{Mat, Side};
use rayon::prelude::*;

use crate::kernel::{Kernel, RadialKernel};
use crate::{with_kernel, MorphError};

mod sparse;

crate::names::named! {
    /// The polynomial added to the kernel sum.
    pub enum Polynomial: "polynomial" {
        None = "none",
        Constant = "constant",
        Linear = "linear",
    }
}

impl Polynomial {
    fn degree(self) -> Option<u8> {
        match self {
            Polynomial::None => None,
            Polynomial::Constant => Some(0),
            Polynomial::Linear => Some(1),
        }
    }
}

/// What to fit.
#[derive(Debug, Clone, Copy)]
pub struct RbfSettings {
    pub kernel: Kernel,
    pub polynomial: Polynomial,
    /// 2 or 3: the linear polynomial's variables (2D meshes use 1, x, y).
    pub dimension: usize,
}

/// A fitted interpolant: evaluate it anywhere.
#[derive(Debug, Clone)]
pub struct RbfInterpolant {
    pub kernel: Kernel,
    pub polynomial: Polynomial,
    dimension: usize,
    centres: Vec<[f64; 3]>,
    /// One row of three weights per centre.
    weights: Vec<[f64; 3]>,
    /// Coefficients of the polynomial terms (shifted, scaled variables).
    poly: Vec<[f64; 3]>,
    frame: PolyFrame,
    /// A kd-tree of the centres, for compact kernels.
    tree: Option<kiddo::ImmutableKdTree<f64, 3>>,
}

/// The polynomial's variables: the centres' coordinates shifted to their mean and
/// scaled by their spread, restricted to the coordinates the centres determine.
///
/// Centres that do not span the mesh's dimension (all on a plane in 3D, on a line
/// in 2D or 3D, or a single point) cannot fix every linear term: the block P of
/// the formula loses rank and the system has no unique answer (13 coplanar sources
/// gave displacements of 1e15). The centres' spread is measured by the
/// eigenvalues of their covariance; a direction with less than 1e-9 of the
/// largest spread is no direction. The linear terms then use only coordinates
/// whose restriction to the centres' flat is one-to-one: for a plane, every
/// coordinate but the one along which its normal points most; for a line, the
/// one along which it runs most. On the flat these span every linear function,
/// so the fit is the linear polynomial of the subspace the sources determine.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct PolyFrame {
    pub(crate) shift: [f64; 3],
    pub(crate) scale: f64,
    /// The coordinates of the linear terms, `linear` of them.
    vars: [usize; 3],
    linear: usize,
    /// The mesh's dimension (2: x and y only).
    dimension: usize,
}

impl PolyFrame {
    pub(crate) fn of(points: &[[f64; 3]], dimension: usize) -> PolyFrame {
        let dimension = dimension.clamp(1, 3);
        let n = points.len().max(1) as f64;
        let mut shift = [0.0; 3];
        for p in points {
            for k in 0..3 {
                shift[k] += p[k] / n;
            }
        }
        let mut scale: f64 = 0.0;
        for p in points {
            for k in 0..3 {
                scale = scale.max((p[k] - shift[k]).abs());
            }
        }
        let scale = if scale > 0.0 { scale } else { 1.0 };
        let (vars, linear) = spanned_coordinates(points, shift, scale, dimension);
        PolyFrame {
            shift,
            scale,
            vars,
            linear,
            dimension,
        }
    }

    /// The number of polynomial terms for `polynomial` on these centres.
    pub(crate) fn terms(&self, polynomial: Polynomial) -> usize {
        match polynomial {
            Polynomial::None => 0,
            Polynomial::Constant => 1,
            Polynomial::Linear => 1 + self.linear,
        }
    }

    /// What the centres fail to span, when they do (for reports).
    pub(crate) fn degenerate(&self) -> Option<String> {
        (self.linear < self.dimension).then(|| {
            let what = match (self.dimension, self.linear) {
                (_, 0) => "all at one point",
                (3, 1) | (2, 1) => "all on one line",
                _ => "all on one plane",
            };
            let names = ["x", "y", "z"];
            let kept: Vec<&str> = self.vars[..self.linear].iter().map(|&k| names[k]).collect();
            format!(
                "the sources are {what}: the linear polynomial uses {} only (the \
                 subspace they determine)",
                if kept.is_empty() {
                    "its constant".to_string()
                } else {
                    format!("1, {}", kept.join(", "))
                }
            )
        })
    }
}

/// The coordinates (and their count) that the centred points span, per
/// [`PolyFrame`]'s rule.
fn spanned_coordinates(
    points: &[[f64; 3]],
    shift: [f64; 3],
    scale: f64,
    dimension: usize,
) -> ([usize; 3], usize) {
    let all = [0, 1, 2];
    let mut cov = Mat::<f64>::zeros(dimension, dimension);
    for p in points {
        for a in 0..dimension {
            for b in 0..dimension {
                cov[(a, b)] += (p[a] - shift[a]) / scale * ((p[b] - shift[b]) / scale);
            }
        }
    }
    let Ok(eigen) = cov.self_adjoint_eigen(Side::Lower) else {
        return (all, dimension);
    };
    // Eigenvalues in nondecreasing order.
    let values: Vec<f64> = (0..dimension).map(|i| eigen.S()[i]).collect();
    let largest = values.last().copied().unwrap_or(0.0);
    let rank = if largest <= 0.0 {
        0
    } else {
        values.iter().filter(|v| **v > 1e-18 * largest).count()
    };
    let u = eigen.U();
    let direction = |i: usize| -> Vec<f64> { (0..dimension).map(|k| u[(k, i)].abs()).collect() };
    let largest_of = |v: &[f64]| (0..v.len()).fold(0, |m, k| if v[k] > v[m] { k } else { m });
    match (dimension, rank) {
        (_, r) if r == dimension => (all, dimension),
        (_, 0) => (all, 0),
        (3, 2) | (2, 1) if rank == dimension - 1 => {
            // A plane (3D) or a line (2D): drop the coordinate its normal points along.
            let drop = largest_of(&direction(0));
            let mut vars = [0; 3];
            let kept: Vec<usize> = (0..dimension).filter(|&k| k != drop).collect();
            vars[..kept.len()].copy_from_slice(&kept);
            (vars, kept.len())
        }
        _ => {
            // A line in 3D: keep the coordinate it runs along most.
            let keep = largest_of(&direction(dimension - 1));
            ([keep, 0, 0], 1)
        }
    }
}

/// The number of polynomial terms the polynomial has on centres that span the
/// dimension.
pub fn terms(polynomial: Polynomial, dimension: usize) -> usize {
    match polynomial {
        Polynomial::None => 0,
        Polynomial::Constant => 1,
        Polynomial::Linear => 1 + dimension,
    }
}

#[inline(always)]
pub(crate) fn poly_row(p: &[f64; 3], frame: &PolyFrame, terms: usize, out: &mut [f64; 4]) {
    out[0] = 1.0;
    for (o, &k) in out[1..terms.max(1)].iter_mut().zip(&frame.vars) {
        *o = (p[k] - frame.shift[k]) / frame.scale;
    }
}

#[inline(always)]
fn distance(a: &[f64; 3], b: &[f64; 3]) -> f64 {
    let (x, y, z) = (a[0] - b[0], a[1] - b[1], a[2] - b[2]);
    (x * x + y * y + z * z).sqrt()
}

/// Whether the kernel and polynomial make a uniquely solvable system; an error that
/// says what to change when they do not.
pub fn check_well_posed(kernel: Kernel, polynomial: Polynomial) -> Result<(), MorphError> {
    let need = with_kernel!(kernel, k => k.min_degree());
    match (need, polynomial.degree()) {
        (Some(n), have) if have.is_none_or(|h| h < n) && n <= 1 => {
            Err(MorphError::ill_posed(format!(
                "the {} kernel needs at least a {} polynomial term for a unique answer (poly {})",
                kernel.name(),
                if n == 0 { "constant" } else { "linear" },
                if n == 0 {
                    "constant or linear"
                } else {
                    "linear"
                },
            )))
        }
        _ => Ok(()),
    }
}

/// Fit an RBF to `displacements` at `centres`.
pub fn fit(
    settings: &RbfSettings,
    centres: &[[f64; 3]],
    displacements: &[[f64; 3]],
) -> Result<RbfInterpolant, MorphError> {
    check_well_posed(settings.kernel, settings.polynomial)?;
    if centres.len() != displacements.len() {
        return Err(MorphError::input(format!(
            "{} centres but {} displacements",
            centres.len(),
            displacements.len()
        )));
    }
    let frame = PolyFrame::of(centres, settings.dimension);
    let terms = frame.terms(settings.polynomial);
    if centres.len() < terms.max(1) {
        return Err(MorphError::ill_posed(format!(
            "{} source node(s) cannot fix a polynomial of {terms} terms: add sources or lower the polynomial (poly)",
            centres.len()
        )));
    }
    let system = Saddle {
        centres,
        displacements,
        frame,
        terms,
    };
    with_kernel!(settings.kernel, k => fit_with(k, settings, system))
}

fn fit_with<K: RadialKernel>(
    kernel: K,
    settings: &RbfSettings,
    system: Saddle,
) -> Result<RbfInterpolant, MorphError> {
    let Saddle {
        centres,
        displacements: _,
        frame,
        terms,
    } = system;
    let positive_definite = kernel.min_degree().is_none();
    let (weights, poly, tree) = if let Some(radius) = kernel.support() {
        let tree = kiddo::ImmutableKdTree::new_from_slice(centres);
        let (w, p) = sparse::solve_compact(kernel, radius, &tree, system)?;
        (w, p, Some(tree))
    } else {
        let m = kernel_matrix(kernel, centres);
        // A positive definite kernel can still give a numerically semi-definite
        // matrix (a flat gaussian); then the indefinite solver, checked by its
        // residual, decides.
        let (w, p) = match positive_definite {
            true => match solve_spd_schur(m.clone(), system) {
                Ok(x) => x,
                Err(_) => solve_saddle(m, system)?,
            },
            // Conditionally positive definite, with the polynomial it needs: the
            // kernel matrix is positive definite on the polynomials' null space.
            false
                if kernel
                    .min_degree()
                    .is_some_and(|d| (d as usize) < terms.min(2)) =>
            {
                match solve_null_space(m, system) {
                    Ok(x) => x,
                    Err(_) => {
                        let m = kernel_matrix(kernel, centres);
                        solve_saddle(m, system)?
                    }
                }
            }
            false => solve_saddle(m, system)?,
        };
        (w, p, None)
    };
    Ok(RbfInterpolant {
        tree,
        ..assemble(settings, centres, (weights, poly), frame)
    })
}

/// The kernel matrix phi(|c_i - c_j|), built in parallel by columns.
fn kernel_matrix<K: RadialKernel>(kernel: K, centres: &[[f64; 3]]) -> Mat<f64> {
    let n = centres.len();
    let mut m = Mat::<f64>::zeros(n, n);
    m.par_col_iter_mut().enumerate().for_each(|(j, mut col)| {
        let c = centres[j];
        for (i, p) in centres.iter().enumerate() {
            let (dx, dy, dz) = (p[0] - c[0], p[1] - c[1], p[2] - c[2]);
            col[i] = kernel.phi_squared(dx.mul_add(dx, dy.mul_add(dy, dz * dz)));
        }
    });
    m
}

pub(crate) fn assemble(
    settings: &RbfSettings,
    centres: &[[f64; 3]],
    (weights, poly): Solved,
    frame: PolyFrame,
) -> RbfInterpolant {
    RbfInterpolant {
        kernel: settings.kernel,
        polynomial: settings.polynomial,
        dimension: settings.dimension,
        centres: centres.to_vec(),
        weights,
        poly,
        frame,
        tree: None,
    }
}

/// An interpolant on `centres` whose kernel matrix `solve` inverts (a factor kept
/// elsewhere, such as greedy selection's growing Cholesky factor).
pub(crate) fn from_solver(
    settings: &RbfSettings,
    centres: &[[f64; 3]],
    displacements: &[[f64; 3]],
    solve: &dyn Fn(&mut Mat<f64>),
) -> Result<RbfInterpolant, MorphError> {
    let frame = PolyFrame::of(centres, settings.dimension);
    let terms = frame.terms(settings.polynomial);
    let solved = schur_solve(
        solve,
        Saddle {
            centres,
            displacements,
            frame,
            terms,
        },
    )?;
    Ok(assemble(settings, centres, solved, frame))
}

/// The polynomial block P (n x terms).
pub(crate) fn p_matrix(centres: &[[f64; 3]], frame: PolyFrame, terms: usize) -> Mat<f64> {
    let mut row = [0.0; 4];
    Mat::from_fn(centres.len(), terms, |i, j| {
        poly_row(&centres[i], &frame, terms, &mut row);
        row[j]
    })
}

fn rhs(displacements: &[[f64; 3]], extra: usize) -> Mat<f64> {
    let n = displacements.len();
    Mat::from_fn(
        n + extra,
        3,
        |i, k| if i < n { displacements[i][k] } else { 0.0 },
    )
}

/// Rows `from..from + count` of a three-column matrix.
fn rows(x: &Mat<f64>, from: usize, count: usize) -> Vec<[f64; 3]> {
    (from..from + count)
        .map(|i| [x[(i, 0)], x[(i, 1)], x[(i, 2)]])
        .collect()
}

fn split(x: &Mat<f64>, n: usize, terms: usize) -> Solved {
    (rows(x, 0, n), rows(x, n, terms))
}

pub(crate) type Solved = (Vec<[f64; 3]>, Vec<[f64; 3]>);

/// The saddle-point system of a fit, but for its kernel matrix (given apart: dense,
/// sparse, or as a solver): the centres, their displacements (the right-hand side),
/// and the polynomial's frame and number of terms.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Saddle<'a> {
    pub(crate) centres: &'a [[f64; 3]],
    pub(crate) displacements: &'a [[f64; 3]],
    pub(crate) frame: PolyFrame,
    pub(crate) terms: usize,
}

/// Cholesky of M, then the polynomial by block elimination.
fn solve_spd_schur(m: Mat<f64>, system: Saddle) -> Result<Solved, MorphError> {
    let llt = m.llt(Side::Lower).map_err(|_| {
        MorphError::singular(
            "the kernel matrix is not positive definite (repeated source points, or a shape \
             parameter so small that the kernel is flat)"
                .into(),
        )
    })?;
    schur_solve(&|x: &mut Mat<f64>| llt.solve_in_place(x.as_mut()), system)
}

/// Given a solver for M (positive definite), solve the saddle system by the Schur
/// complement S = P^T M^-1 P: S beta = P^T M^-1 d, lambda = M^-1 (d - P beta).
pub(crate) fn schur_solve(
    solve: &dyn Fn(&mut Mat<f64>),
    system: Saddle,
) -> Result<Solved, MorphError> {
    let Saddle {
        centres,
        displacements,
        frame,
        terms,
    } = system;
    let n = centres.len();
    let d = rhs(displacements, 0);
    if terms == 0 {
        let mut x = d;
        solve(&mut x);
        check_finite(&x)?;
        return Ok(split(&x, n, 0));
    }
    let p = p_matrix(centres, frame, terms);
    let mut mp = p.clone();
    solve(&mut mp);
    let mut md = d.clone();
    solve(&mut md);
    let s = p.transpose() * &mp;
    let b = p.transpose() * &md;
    let beta = s.partial_piv_lu().solve(&b);
    check_finite(&beta)?;
    if (&s * &beta - &b).norm_max() > 1e-8 * b.norm_max().max(1e-300) {
        return Err(MorphError::singular(
            "the sources do not fix the polynomial (all on one plane or line?): use a constant \
             polynomial or none"
                .into(),
        ));
    }
    let mut lambda = &d - &p * &beta;
    solve(&mut lambda);
    check_finite(&lambda)?;
    Ok((rows(&lambda, 0, n), rows(&beta, 0, terms)))
}

/// A Householder reflector I - tau v v^T.
type Reflector = (Vec<f64>, f64);

/// Householder reflectors of P = Q [R; 0]: one per column, and R (rows).
fn householder(p: &Mat<f64>) -> (Vec<Reflector>, Vec<Vec<f64>>) {
    let (n, k) = (p.nrows(), p.ncols());
    let mut a: Vec<Vec<f64>> = (0..k)
        .map(|j| (0..n).map(|i| p[(i, j)]).collect())
        .collect();
    let mut reflectors = Vec::with_capacity(k);
    for j in 0..k {
        let norm = a[j][j..].iter().map(|x| x * x).sum::<f64>().sqrt();
        let alpha = if a[j][j] > 0.0 { -norm } else { norm };
        let mut v = vec![0.0; n];
        v[j..].copy_from_slice(&a[j][j..]);
        v[j] -= alpha;
        let vv: f64 = v.iter().map(|x| x * x).sum();
        let tau = if vv > 0.0 { 2.0 / vv } else { 0.0 };
        for col in a.iter_mut().skip(j) {
            let dot: f64 = v[j..].iter().zip(&col[j..]).map(|(x, y)| x * y).sum();
            for (c, x) in col[j..].iter_mut().zip(&v[j..]) {
                *c -= tau * dot * x;
            }
        }
        reflectors.push((v, tau));
    }
    let r = (0..k).map(|i| (0..k).map(|j| a[j][i]).collect()).collect();
    (reflectors, r)
}

/// x <- H x for each reflector in turn (H = I - tau v v^T), on every column of x.
fn reflect(reflectors: &[Reflector], x: &mut Mat<f64>, reverse: bool) {
    let order: Vec<usize> = if reverse {
        (0..reflectors.len()).rev().collect()
    } else {
        (0..reflectors.len()).collect()
    };
    for j in order {
        let (v, tau) = &reflectors[j];
        for c in 0..x.ncols() {
            let dot: f64 = (0..x.nrows()).map(|i| v[i] * x[(i, c)]).sum();
            for i in 0..x.nrows() {
                x[(i, c)] -= tau * dot * v[i];
            }
        }
    }
}

/// The saddle system of a conditionally positive definite kernel through the null
/// space of P^T: with P = Q [R; 0] and lambda = Q [0; y], Z^T M Z y = (Q^T d)_2 is
/// positive definite (Cholesky, about half the cost of LBL^T) and
/// R beta = (Q^T d)_1 - (Q^T M Q)_12 y.
fn solve_null_space(mut m: Mat<f64>, system: Saddle) -> Result<Solved, MorphError> {
    let Saddle {
        centres,
        displacements,
        frame,
        terms,
    } = system;
    let n = centres.len();
    let k = terms;
    let p = p_matrix(centres, frame, terms);
    let (reflectors, r) = householder(&p);
    // M <- Q^T M Q with Q = H_1 .. H_k = I - V T V^T (compact WY): Y = M V in one
    // pass, then the symmetric rank-2k update M - V Z^T - Z V^T, Z = Y T - V T^T S T / 2,
    // S = V^T Y, in a second; one reflector at a time was two passes each.
    let mut v = Mat::<f64>::zeros(n, k);
    let mut t = Mat::<f64>::zeros(k, k);
    for (j, (vj, tau)) in reflectors.iter().enumerate() {
        for i in 0..n {
            v[(i, j)] = vj[i];
        }
        t[(j, j)] = *tau;
        // T[..j, j] = -tau T[..j, ..j] V[:, ..j]^T v_j
        let vtv: Vec<f64> = (0..j)
            .map(|a| (0..n).map(|i| v[(i, a)] * vj[i]).sum())
            .collect();
        for a in 0..j {
            t[(a, j)] = -tau * (a..j).map(|b| t[(a, b)] * vtv[b]).sum::<f64>();
        }
    }
    let y = &m * &v;
    let s = v.transpose() * &y;
    let tst = t.transpose() * &s * &t;
    let z = &y * &t - (&v * &tst) * faer::Scale(0.5);
    let v_cols: Vec<Vec<f64>> = (0..k)
        .map(|a| (0..n).map(|i| v[(i, a)]).collect())
        .collect();
    let z_cols: Vec<Vec<f64>> = (0..k)
        .map(|a| (0..n).map(|i| z[(i, a)]).collect())
        .collect();
    m.par_col_iter_mut().enumerate().for_each(|(j, mut col)| {
        for a in 0..k {
            let (vj, zj) = (v_cols[a][j], z_cols[a][j]);
            let (va, za) = (&v_cols[a], &z_cols[a]);
            for i in 0..n {
                col[i] -= va[i] * zj + za[i] * vj;
            }
        }
    });
    let mut d = rhs(displacements, 0);
    reflect(&reflectors, &mut d, false);
    // Cholesky of the trailing block where it lies (a copy of a 10,000-source matrix
    // is 800 MB and a second of page clearing).
    let par = faer::get_global_parallelism();
    let params = Default::default();
    let mut buffer = faer::dyn_stack::MemBuffer::new(
        faer::linalg::cholesky::llt::factor::cholesky_in_place_scratch::<f64>(n - k, par, params),
    );
    let stack = faer::dyn_stack::MemStack::new(&mut buffer);
    faer::linalg::cholesky::llt::factor::cholesky_in_place(
        m.submatrix_mut(k, k, n - k, n - k),
        Default::default(),
        par,
        stack,
        params,
    )
    .map_err(|_| MorphError::singular("not positive definite on the null space".into()))?;
    let mut y = d.submatrix(k, 0, n - k, 3).to_owned();
    faer::linalg::cholesky::llt::solve::solve_in_place_with_conj(
        m.submatrix(k, k, n - k, n - k),
        faer::Conj::No,
        y.as_mut(),
        par,
        stack,
    );
    let a12y = m.submatrix(0, k, k, n - k) * &y;
    let mut beta = Mat::<f64>::from_fn(k, 3, |i, c| d[(i, c)] - a12y[(i, c)]);
    for c in 0..3 {
        for i in (0..k).rev() {
            let mut v = beta[(i, c)];
            for j in i + 1..k {
                v -= r[i][j] * beta[(j, c)];
            }
            if r[i][i] == 0.0 {
                return Err(MorphError::singular(
                    "the sources do not fix the polynomial (all on one plane or line?)".into(),
                ));
            }
            beta[(i, c)] = v / r[i][i];
        }
    }
    let mut lambda = Mat::<f64>::from_fn(n, 3, |i, c| if i < k { 0.0 } else { y[(i - k, c)] });
    reflect(&reflectors, &mut lambda, true);
    check_finite(&lambda)?;
    check_finite(&beta)?;
    Ok((rows(&lambda, 0, n), rows(&beta, 0, k)))
}

/// The full saddle system by LBL^T (symmetric indefinite), checked by its residual.
fn solve_saddle(m: Mat<f64>, system: Saddle) -> Result<Solved, MorphError> {
    let Saddle {
        centres,
        displacements,
        frame,
        terms,
    } = system;
    let n = centres.len();
    let size = n + terms;
    let p = p_matrix(centres, frame, terms);
    let a = Mat::<f64>::from_fn(size, size, |i, j| match (i < n, j < n) {
        (true, true) => m[(i, j)],
        (true, false) => p[(i, j - n)],
        (false, true) => p[(j, i - n)],
        (false, false) => 0.0,
    });
    drop(m);
    let b = rhs(displacements, terms);
    let x = a.lblt(Side::Lower).solve(&b);
    check_finite(&x)?;
    let r = &a * &x - &b;
    let scale_b = b.norm_max().max(f64::MIN_POSITIVE);
    if r.norm_max() > 1e-6 * scale_b.max(1.0) {
        return Err(MorphError::singular(format!(
            "the RBF system is singular (residual {:.1e}): repeated source points, or too few \
             sources off one plane for the polynomial",
            r.norm_max()
        )));
    }
    Ok(split(&x, n, terms))
}

fn check_finite(x: &Mat<f64>) -> Result<(), MorphError> {
    let finite = (0..x.nrows()).all(|i| (0..x.ncols()).all(|j| x[(i, j)].is_finite()));
    if finite {
        Ok(())
    } else {
        Err(MorphError::singular(
            "the RBF system is singular (non-finite weights)".into(),
        ))
    }
}

/// Lanes of the dense sum: independent partial sums, so that the compiler may
/// evaluate several centres at once (a single running sum is a serial chain it must
/// not reorder).
const LANES: usize = 8;

/// The centres and weights as the dense sum streams them: structure of arrays, the
/// coordinates scaled by the kernel's shape and the weights by its factor
/// ([`RadialKernel::term`]), so that the loop spends nothing per pair on either.
pub(crate) struct DenseCentres {
    shape: f64,
    x: Vec<f64>,
    y: Vec<f64>,
    z: Vec<f64>,
    w: [Vec<f64>; 3],
}

impl DenseCentres {
    pub(crate) fn new<K: RadialKernel>(
        kernel: K,
        centres: &[[f64; 3]],
        weights: &[[f64; 3]],
    ) -> Self {
        let (shape, factor) = (kernel.shape(), kernel.factor());
        let column = |k: usize| centres.iter().map(|c| c[k] * shape).collect();
        let weight = |k: usize| weights.iter().map(|w| w[k] * factor).collect();
        DenseCentres {
            shape,
            x: column(0),
            y: column(1),
            z: column(2),
            w: [weight(0), weight(1), weight(2)],
        }
    }
}

/// sum_i w_i phi(|p - c_i|) over every centre.
#[inline(always)]
fn dense_sum<K: RadialKernel>(kernel: K, p: &[f64; 3], c: &DenseCentres) -> [f64; 3] {
    let p = [p[0] * c.shape, p[1] * c.shape, p[2] * c.shape];
    let (cx, cy, cz) = (&c.x[..], &c.y[..], &c.z[..]);
    let [w0, w1, w2] = [&c.w[0][..], &c.w[1][..], &c.w[2][..]];
    let n = cx.len();
    let full = n - n % LANES;
    let mut a0 = [0.0; LANES];
    let mut a1 = [0.0; LANES];
    let mut a2 = [0.0; LANES];
    // Exact chunks, zipped: no bounds checks in the loop.
    fn chunks(v: &[f64], full: usize) -> std::slice::ChunksExact<'_, f64> {
        v[..full].chunks_exact(LANES)
    }
    for (((x, y), z), ((u, v), w)) in chunks(cx, full)
        .zip(chunks(cy, full))
        .zip(chunks(cz, full))
        .zip(chunks(w0, full).zip(chunks(w1, full)).zip(chunks(w2, full)))
    {
        for l in 0..LANES {
            let (dx, dy, dz) = (p[0] - x[l], p[1] - y[l], p[2] - z[l]);
            let phi = kernel.term(dx.mul_add(dx, dy.mul_add(dy, dz * dz)));
            a0[l] = u[l].mul_add(phi, a0[l]);
            a1[l] = v[l].mul_add(phi, a1[l]);
            a2[l] = w[l].mul_add(phi, a2[l]);
        }
    }
    let mut s = [
        a0.iter().sum::<f64>(),
        a1.iter().sum::<f64>(),
        a2.iter().sum::<f64>(),
    ];
    for j in full..n {
        let (dx, dy, dz) = (p[0] - cx[j], p[1] - cy[j], p[2] - cz[j]);
        let phi = kernel.term(dx * dx + dy * dy + dz * dz);
        s[0] += w0[j] * phi;
        s[1] += w1[j] * phi;
        s[2] += w2[j] * phi;
    }
    s
}

/// [`dense_sum`] compiled for AVX-512 (eight f64 lanes instead of AVX2's four), for
/// CPUs that have it; the build's baseline stays x86-64-v3 so the binary runs on
/// those that do not (1.5x on the thin-plate-spline evaluation here, BENCHMARKS.md).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx512dq,avx512vl")]
fn dense_sum_avx512<K: RadialKernel>(kernel: K, p: &[f64; 3], c: &DenseCentres) -> [f64; 3] {
    dense_sum(kernel, p, c)
}

/// Whether this CPU runs [`dense_sum_avx512`].
fn has_avx512() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        std::arch::is_x86_feature_detected!("avx512f")
            && std::arch::is_x86_feature_detected!("avx512dq")
            && std::arch::is_x86_feature_detected!("avx512vl")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

impl RbfInterpolant {
    /// Why the linear polynomial has fewer terms than the dimension asks, when so.
    pub fn note(&self) -> Option<String> {
        match self.polynomial {
            Polynomial::Linear => self.frame.degenerate(),
            _ => None,
        }
    }

    pub fn centres(&self) -> &[[f64; 3]] {
        &self.centres
    }

    pub fn weights(&self) -> &[[f64; 3]] {
        &self.weights
    }

    /// The interpolated displacement at each of `points`, in parallel.
    pub fn eval(&self, points: &[[f64; 3]], out: &mut [[f64; 3]]) {
        with_kernel!(self.kernel, k => self.eval_with(k, points, out))
    }

    pub fn eval_one(&self, p: &[f64; 3]) -> [f64; 3] {
        let mut out = [[0.0; 3]];
        self.eval(std::slice::from_ref(p), &mut out);
        out[0]
    }

    fn eval_with<K: RadialKernel>(&self, kernel: K, points: &[[f64; 3]], out: &mut [[f64; 3]]) {
        let terms = self.poly.len();
        let centres = DenseCentres::new(kernel, &self.centres, &self.weights);
        let radius = kernel.support();
        let wide = has_avx512();
        let dense = |p: &[f64; 3]| {
            #[cfg(target_arch = "x86_64")]
            if wide {
                // SAFETY: has_avx512 found every feature dense_sum_avx512 is compiled
                // for on this CPU.
                #[allow(unsafe_code)]
                return unsafe { dense_sum_avx512(kernel, p, &centres) };
            }
            let _ = wide;
            dense_sum(kernel, p, &centres)
        };
        out.par_chunks_mut(256)
            .zip(points.par_chunks(256))
            .for_each(|(out, points)| {
                let mut row = [0.0; 4];
                let mut near = Vec::new();
                for (o, p) in out.iter_mut().zip(points) {
                    let mut s = [0.0; 3];
                    if let (Some(r), Some(tree)) = (radius, &self.tree) {
                        near.clear();
                        near.extend(
                            tree.within_unsorted::<kiddo::SquaredEuclidean>(p, r * r)
                                .into_iter()
                                .map(|nb| nb.item as usize),
                        );
                        for &i in &near {
                            let phi = kernel.phi(distance(p, &self.centres[i]));
                            s[0] += self.weights[i][0] * phi;
                            s[1] += self.weights[i][1] * phi;
                            s[2] += self.weights[i][2] * phi;
                        }
                    } else {
                        s = dense(p);
                    }
                    if terms > 0 {
                        poly_row(p, &self.frame, terms, &mut row);
                        for (t, c) in self.poly.iter().enumerate() {
                            for k in 0..3 {
                                s[k] += c[k] * row[t];
                            }
                        }
                    }
                    *o = s;
                }
            });
        let _ = self.dimension;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kernel::ThinPlateSpline;

    /// Issue 16's case: 13 sources on one plane of a 3D mesh, translated by 0.1.
    /// The full linear polynomial has no unique answer there (it gave 1.5e15); the
    /// fit on the plane's own terms reproduces the translation everywhere, and a
    /// field linear along the plane, whatever the plane's tilt, for every kernel
    /// that needs the linear term and for greedy selection.
    #[test]
    fn sources_on_a_plane_or_a_line_fit_the_subspace_they_span() {
        let planar = |tilt: f64| -> Vec<[f64; 3]> {
            (0..13)
                .map(|i| {
                    let (u, v) = (
                        (i % 4) as f64 / 3.0,
                        (i / 4) as f64 / 3.0 + 0.1 * (i % 3) as f64,
                    );
                    [u, v, 0.3 + tilt * (u - 0.5 * v)]
                })
                .collect()
        };
        let probes = [[0.2, 0.7, 0.9], [0.5, 0.5, -0.4], [1.3, -0.2, 0.3]];
        for kernel in ["tps", "cubic", "linear", "mq"] {
            for tilt in [0.0, 0.7] {
                let settings = RbfSettings {
                    kernel: Kernel::from_name(kernel, 1.0, None).expect("kernel"),
                    polynomial: Polynomial::Linear,
                    dimension: 3,
                };
                let centres = planar(tilt);
                let shift = vec![[0.1, 0.0, 0.0]; centres.len()];
                let f = fit(&settings, &centres, &shift).expect("fits");
                assert!(
                    f.note().is_some_and(|n| n.contains("one plane")),
                    "{kernel}"
                );
                for p in probes {
                    let d = f.eval_one(&p);
                    for k in 0..3 {
                        assert!(
                            (d[k] - shift[0][k]).abs() < 1e-9,
                            "{kernel} tilt {tilt}: {d:?}"
                        );
                    }
                }
                // A field linear along the plane: 0.1 x in x.
                let along: Vec<[f64; 3]> = centres.iter().map(|c| [0.1 * c[0], 0.0, 0.0]).collect();
                let f = fit(&settings, &centres, &along).expect("fits");
                let on_plane = [0.4, 0.6, 0.3 + tilt * (0.4 - 0.3)];
                let d = f.eval_one(&on_plane);
                assert!((d[0] - 0.04).abs() < 1e-9, "{kernel} tilt {tilt}: {d:?}");
            }
        }
        // On a line: the constant and the line's own coordinate.
        let line: Vec<[f64; 3]> = (0..6)
            .map(|i| [0.2 * i as f64, 0.1 * i as f64, 0.5])
            .collect();
        let settings = RbfSettings {
            kernel: Kernel::from_name("tps", 1.0, None).expect("tps"),
            polynomial: Polynomial::Linear,
            dimension: 3,
        };
        let f = fit(&settings, &line, &[[0.0, 0.0, 0.2]; 6]).expect("fits");
        assert!(f.note().is_some_and(|n| n.contains("one line")));
        let d = f.eval_one(&[3.0, -1.0, 2.0]);
        assert!((d[2] - 0.2).abs() < 1e-9 && d[0].abs() < 1e-9, "{d:?}");
        // Sources that span the space keep every term, and say nothing.
        let mut spread = planar(0.0);
        spread.push([0.5, 0.5, 1.0]);
        let f = fit(&settings, &spread, &vec![[0.1, 0.0, 0.0]; spread.len()]).expect("fits");
        assert!(f.note().is_none());
    }

    /// The AVX-512 build of the dense sum (when this CPU has it) and the baseline
    /// agree with a plain serial sum of libm's logarithms.
    #[test]
    fn dense_sums_agree_with_a_plain_sum() {
        let n = 1001;
        let at = |i: usize, k: usize| ((i * 7919 + k * 104_729) % 1000) as f64 / 997.0;
        let centres: Vec<[f64; 3]> = (0..n).map(|i| [at(i, 0), at(i, 1), at(i, 2)]).collect();
        let weights: Vec<[f64; 3]> = (0..n)
            .map(|i| [at(i, 3) - 0.5, at(i, 4) - 0.5, at(i, 5) - 0.5])
            .collect();
        let kernel = ThinPlateSpline { shape: 1.3 };
        let dense = DenseCentres::new(kernel, &centres, &weights);
        // Points at a centre (r = 0), near one and away from all.
        let near = [centres[17][0] + 1e-9, centres[17][1], centres[17][2]];
        for p in [[0.31, 0.77, 0.05], centres[17], near, [3.0, -2.0, 7.5]] {
            for k in 0..3 {
                let plain: f64 = (0..n)
                    .map(|i| {
                        let r = 1.3 * distance(&p, &centres[i]);
                        weights[i][k] * if r > 0.0 { r * r * r.ln() } else { 0.0 }
                    })
                    .sum();
                let scale: f64 = (0..n)
                    .map(|i| {
                        let r = 1.3 * distance(&p, &centres[i]);
                        (weights[i][k] * r * r * r.ln()).abs()
                    })
                    .filter(|v| v.is_finite())
                    .sum();
                let base = dense_sum(kernel, &p, &dense);
                assert!(
                    (base[k] - plain).abs() < 1e-14 * scale,
                    "{:?} {k}: {} vs {plain}",
                    p,
                    base[k]
                );
                #[cfg(target_arch = "x86_64")]
                if has_avx512() {
                    #[allow(unsafe_code)]
                    // SAFETY: has_avx512 found the features the function is compiled for.
                    let wide = unsafe { dense_sum_avx512(kernel, &p, &dense) };
                    assert!(
                        (wide[k] - plain).abs() < 1e-14 * scale,
                        "{:?} {k}: {} vs {plain}",
                        p,
                        wide[k]
                    );
                }
            }
        }
    }
}

/// An RBF system on fixed centres, factored once (the saddle matrix
/// `[K P; P^T 0]` by Bunch-Kaufman, as [`fit`] solves it): each [`FactoredRbf::fit`]
/// of new displacements costs one solve, not a factorisation. The optimisation
/// loop's case: the same sources, displacements changing.
pub struct FactoredRbf {
    settings: RbfSettings,
    centres: Vec<[f64; 3]>,
    frame: PolyFrame,
    terms: usize,
    matrix: Mat<f64>,
    factor: faer::linalg::solvers::Lblt<f64>,
}

impl FactoredRbf {
    /// Factor the system of `settings` on `centres` (global kernels: a compact
    /// kernel's sparse system is refactored by [`fit`] each time).
    pub fn new(settings: &RbfSettings, centres: &[[f64; 3]]) -> Result<FactoredRbf, MorphError> {
        check_well_posed(settings.kernel, settings.polynomial)?;
        if settings.kernel.is_compact() {
            return Err(MorphError::input(
                "a compact kernel's system is not kept factored: fit it each time".into(),
            ));
        }
        let frame = PolyFrame::of(centres, settings.dimension);
        let terms = frame.terms(settings.polynomial);
        if centres.len() < terms.max(1) {
            return Err(MorphError::ill_posed(format!(
                "{} source node(s) cannot fix a polynomial of {terms} terms",
                centres.len()
            )));
        }
        let m = with_kernel!(settings.kernel, k => kernel_matrix(k, centres));
        let n = centres.len();
        let p = p_matrix(centres, frame, terms);
        let matrix = Mat::<f64>::from_fn(n + terms, n + terms, |i, j| match (i < n, j < n) {
            (true, true) => m[(i, j)],
            (true, false) => p[(i, j - n)],
            (false, true) => p[(j, i - n)],
            (false, false) => 0.0,
        });
        let factor = matrix.lblt(Side::Lower);
        Ok(FactoredRbf {
            settings: *settings,
            centres: centres.to_vec(),
            frame,
            terms,
            matrix,
            factor,
        })
    }

    /// The interpolant of `displacements` at the centres, checked as [`fit`]
    /// checks it (finite weights, a small residual).
    pub fn fit(&self, displacements: &[[f64; 3]]) -> Result<RbfInterpolant, MorphError> {
        let n = self.centres.len();
        if displacements.len() != n {
            return Err(MorphError::input(format!(
                "{n} centres but {} displacements",
                displacements.len()
            )));
        }
        let b = rhs(displacements, self.terms);
        let x = self.factor.solve(&b);
        check_finite(&x)?;
        let r = &self.matrix * &x - &b;
        let scale_b = b.norm_max().max(f64::MIN_POSITIVE);
        if r.norm_max() > 1e-6 * scale_b.max(1.0) {
            return Err(MorphError::singular(format!(
                "the RBF system is singular (residual {:.1e})",
                r.norm_max()
            )));
        }
        Ok(assemble(
            &self.settings,
            &self.centres,
            split(&x, n, self.terms),
            self.frame,
        ))
    }
}

#[cfg(test)]
mod factored_tests {
    use super::*;

    #[test]
    fn a_factored_fit_equals_a_fresh_one() {
        let centres: Vec<[f64; 3]> = (0..40)
            .map(|i| {
                let t = i as f64 * 0.37;
                [t.cos() * (1.0 + 0.1 * t), t.sin(), (0.3 * t).sin()]
            })
            .collect();
        let settings = RbfSettings {
            kernel: Kernel::from_name("tps", 1.0, None).expect("kernel"),
            polynomial: Polynomial::Linear,
            dimension: 3,
        };
        let factored = FactoredRbf::new(&settings, &centres).expect("factor");
        let probe = [[0.1, 0.2, 0.3], [1.5, -0.5, 0.2]];
        for k in 0..3 {
            let d: Vec<[f64; 3]> = centres
                .iter()
                .map(|c| [0.01 * k as f64 * c[1], 0.02 * c[0], -0.005 * k as f64])
                .collect();
            let fresh = fit(&settings, &centres, &d).expect("fit");
            let again = factored.fit(&d).expect("factored fit");
            for p in &probe {
                let (a, b) = (fresh.eval_one(p), again.eval_one(p));
                for j in 0..3 {
                    assert!((a[j] - b[j]).abs() < 1e-12, "{a:?} vs {b:?}");
                }
            }
        }
    }
}

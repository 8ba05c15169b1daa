//! Greedy centre selection (Rendall and Allen): start from the source that moves
//! most, then repeatedly add the sources the current field fits worst, until every
//! source is within `tolerance` times the largest prescribed displacement or
//! `max_centres` are in use.
//!
//! For positive definite global kernels (gaussian, imq, iq) the Cholesky factor of
//! the kernel matrix grows by one row per new centre (a triangular solve, no
//! refactorisation), and the weights come from triangular solves and the small
//! polynomial Schur step.
//!
//! Conditionally positive definite kernels with the polynomial they need (linear,
//! mq with a constant or linear term; cubic, tps with a linear one) grow a Cholesky
//! factor too, of the kernel projected off the polynomials (Beatson, Light and
//! Billings): the first q centres U fix the polynomial (q = its number of terms), with
//! Lagrange basis l_k (l_k(x_j) = delta_kj on U), and
//! ```text
//! K(x, y) = phi(x, y) - sum_k l_k(x) phi(x_k, y) - sum_k l_k(y) phi(x, x_k)
//!           + sum_jk l_j(x) l_k(y) phi(x_j, x_k)
//! ```
//! is positive definite on the other centres N. Solving K lambda_N = f - sum_k l_k f_k
//! on N gives the kernel weights; lambda_k = -sum_i lambda_i l_k(x_i) on U (so the
//! weights are orthogonal to the polynomials), and the polynomial interpolates the
//! remainder f - sum_i lambda_i phi(., x_i) on U. Quintic with a linear term (not
//! definite there) and compact kernels (sparse) are refitted as the set grows.
//!
//! Centres are added in batches of an eighth of the set (at least one), the worst
//! first, so that the rounds of error evaluation over all sources grow geometrically
//! rather than one per centre.
//!
//! R. K. Beatson, W. A. Light, S. Billings, "Fast solution of the radial basis function
//! interpolation equations: domain decomposition methods", SIAM J. Sci. Comput. 22
//! (2000) 1717-1740.

use faer::Mat;
use rayon::prelude::*;

use crate::kernel::RadialKernel;
use crate::rbf::{self, RbfInterpolant, RbfSettings};
use crate::{with_kernel, MorphError};
use meshmorph_core::vec3::norm;

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GreedySettings {
    /// Stop when every source's error is at most this times the largest displacement.
    pub tolerance: f64,
    pub max_centres: usize,
    /// Carry the error left at the sources that are not centres into the volume
    /// ([`crate::correction`]) rather than into the first cell off the wall.
    pub residual_correction: bool,
}

pub fn fit(
    settings: &RbfSettings,
    greedy: &GreedySettings,
    sources: &[[f64; 3]],
    displacements: &[[f64; 3]],
) -> Result<RbfInterpolant, MorphError> {
    rbf::check_well_posed(settings.kernel, settings.polynomial)?;
    if !(greedy.tolerance.is_finite() && greedy.tolerance >= 0.0) {
        return Err(MorphError::input(format!(
            "the greedy tolerance must be >= 0, not {}",
            greedy.tolerance
        )));
    }
    let n = sources.len();
    if n == 0 || displacements.len() != n {
        return Err(MorphError::input("greedy selection needs sources".into()));
    }
    let terms = rbf::PolyFrame::of(sources, settings.dimension).terms(settings.polynomial);
    let (definite, projectable) = with_kernel!(settings.kernel, k => (
        k.min_degree().is_none() && k.support().is_none(),
        k.min_degree().is_some_and(|d| (d as usize) < terms.min(2)),
    ));
    if definite {
        return with_kernel!(settings.kernel, k => fit_incremental(k, settings, greedy, sources, displacements));
    }
    if projectable {
        let fitted = with_kernel!(settings.kernel, k => fit_projected(k, settings, greedy, sources, displacements));
        // Seeds too close to a plane (or line) to fix the polynomial well: refit.
        if let Some(field) = fitted? {
            return Ok(field);
        }
    }
    fit_refitting(settings, greedy, sources, displacements)
}

/// The first centres: the source that moves most, then (to fix the polynomial)
/// the farthest from those chosen.
fn seeds(sources: &[[f64; 3]], displacements: &[[f64; 3]], count: usize) -> Vec<usize> {
    let first = (0..sources.len())
        .max_by(|&a, &b| norm(displacements[a]).total_cmp(&norm(displacements[b])))
        .unwrap_or(0);
    let mut chosen = vec![first];
    let mut nearest: Vec<f64> = sources
        .iter()
        .map(|p| norm(meshmorph_core::vec3::sub(*p, sources[first])))
        .collect();
    while chosen.len() < count.min(sources.len()) {
        let far = (0..sources.len())
            .max_by(|&a, &b| nearest[a].total_cmp(&nearest[b]))
            .unwrap_or(0);
        chosen.push(far);
        for (i, p) in sources.iter().enumerate() {
            nearest[i] = nearest[i].min(norm(meshmorph_core::vec3::sub(*p, sources[far])));
        }
    }
    chosen
}

/// The positions and displacements of the sources in `order`.
fn gather(
    order: &[usize],
    sources: &[[f64; 3]],
    displacements: &[[f64; 3]],
) -> (Vec<[f64; 3]>, Vec<[f64; 3]>) {
    (
        order.iter().map(|&i| sources[i]).collect(),
        order.iter().map(|&i| displacements[i]).collect(),
    )
}

/// One round's verdict on `field` (fitted to `used` centres): `None` when every
/// source is within the tolerance or no centre may be added, else the next batch
/// (an eighth of the set, at least one, within `max_centres`).
#[allow(clippy::too_many_arguments)]
fn next_round(
    field: &RbfInterpolant,
    sources: &[[f64; 3]],
    displacements: &[[f64; 3]],
    chosen: &[bool],
    used: usize,
    greedy: &GreedySettings,
    dmax: f64,
) -> Option<Vec<usize>> {
    let room = greedy.max_centres.saturating_sub(used);
    let (worst, add) = next_batch(
        field,
        sources,
        displacements,
        chosen,
        (used / 8).max(1).min(room),
    );
    (worst > greedy.tolerance * dmax && !add.is_empty()).then_some(add)
}

/// Errors at every source, and the unchosen ones to add next (worst first).
fn next_batch(
    field: &RbfInterpolant,
    sources: &[[f64; 3]],
    displacements: &[[f64; 3]],
    chosen: &[bool],
    batch: usize,
) -> (f64, Vec<usize>) {
    let mut values = vec![[0.0; 3]; sources.len()];
    field.eval(sources, &mut values);
    let errors: Vec<f64> = values
        .par_iter()
        .zip(displacements.par_iter())
        .map(|(v, d)| norm(meshmorph_core::vec3::sub(*v, *d)))
        .collect();
    let worst = errors.iter().copied().fold(0.0, f64::max);
    let mut candidates: Vec<usize> = (0..sources.len()).filter(|&i| !chosen[i]).collect();
    let take = batch.min(candidates.len());
    if take > 0 && take < candidates.len() {
        candidates.select_nth_unstable_by(take - 1, |&a, &b| errors[b].total_cmp(&errors[a]));
    }
    candidates.truncate(take);
    candidates.sort_by(|&a, &b| errors[b].total_cmp(&errors[a]));
    (worst, candidates)
}

fn fit_refitting(
    settings: &RbfSettings,
    greedy: &GreedySettings,
    sources: &[[f64; 3]],
    displacements: &[[f64; 3]],
) -> Result<RbfInterpolant, MorphError> {
    let n = sources.len();
    let dmax = displacements.iter().map(|d| norm(*d)).fold(0.0, f64::max);
    let terms = match settings.polynomial {
        rbf::Polynomial::None => 1,
        rbf::Polynomial::Constant => 1,
        rbf::Polynomial::Linear => settings.dimension + 1,
    };
    let mut order = seeds(sources, displacements, terms);
    let mut chosen = vec![false; n];
    for &i in &order {
        chosen[i] = true;
    }
    loop {
        let (pos, disp) = gather(&order, sources, displacements);
        let field = rbf::fit(settings, &pos, &disp)?;
        let Some(add) = next_round(
            &field,
            sources,
            displacements,
            &chosen,
            order.len(),
            greedy,
            dmax,
        ) else {
            return Ok(field);
        };
        for i in add {
            chosen[i] = true;
            order.push(i);
        }
    }
}

/// A lower-triangular factor grown one row at a time (row-major, packed).
struct GrowingCholesky {
    rows: Vec<Vec<f64>>,
}

impl GrowingCholesky {
    /// Add the row for a new centre with kernel values `k` against the current ones
    /// and `diagonal` against itself; false when it is (numerically) dependent.
    fn push(&mut self, k: &[f64], diagonal: f64) -> bool {
        let s = self.rows.len();
        let mut y = vec![0.0; s + 1];
        for i in 0..s {
            let row = &self.rows[i];
            let dot: f64 = row[..i].iter().zip(&y[..i]).map(|(a, b)| a * b).sum();
            y[i] = (k[i] - dot) / row[i];
        }
        let d2 = diagonal - y[..s].iter().map(|v| v * v).sum::<f64>();
        let floor = 1e-13 * diagonal.abs().max(f64::MIN_POSITIVE);
        if d2.is_nan() || d2 <= floor {
            return false;
        }
        y[s] = d2.sqrt();
        self.rows.push(y);
        true
    }

    /// Solve L L^T x = b in place, column by column.
    fn solve(&self, b: &mut Mat<f64>) {
        let s = self.rows.len();
        for c in 0..b.ncols() {
            for i in 0..s {
                let row = &self.rows[i];
                let mut v = b[(i, c)];
                for j in 0..i {
                    v -= row[j] * b[(j, c)];
                }
                b[(i, c)] = v / row[i];
            }
            for i in (0..s).rev() {
                let mut v = b[(i, c)];
                for j in i + 1..s {
                    v -= self.rows[j][i] * b[(j, c)];
                }
                b[(i, c)] = v / self.rows[i][i];
            }
        }
    }
}

fn fit_incremental<K: RadialKernel>(
    kernel: K,
    settings: &RbfSettings,
    greedy: &GreedySettings,
    sources: &[[f64; 3]],
    displacements: &[[f64; 3]],
) -> Result<RbfInterpolant, MorphError> {
    let n = sources.len();
    let dmax = displacements.iter().map(|d| norm(*d)).fold(0.0, f64::max);
    let terms = rbf::PolyFrame::of(sources, settings.dimension).terms(settings.polynomial);
    let mut factor = GrowingCholesky { rows: Vec::new() };
    let mut order: Vec<usize> = Vec::new();
    let mut chosen = vec![false; n];
    let diagonal = kernel.phi(0.0);
    let mut pending = seeds(sources, displacements, terms.max(1));
    loop {
        for i in pending.drain(..) {
            chosen[i] = true;
            let k: Vec<f64> = order
                .iter()
                .map(|&j| kernel.phi(norm(meshmorph_core::vec3::sub(sources[i], sources[j]))))
                .collect();
            if factor.push(&k, diagonal) {
                order.push(i);
            }
        }
        let (pos, disp) = gather(&order, sources, displacements);
        let field = rbf::from_solver(settings, &pos, &disp, &|x: &mut Mat<f64>| factor.solve(x))?;
        let Some(add) = next_round(
            &field,
            sources,
            displacements,
            &chosen,
            order.len(),
            greedy,
            dmax,
        ) else {
            return Ok(field);
        };
        pending = add;
    }
}

/// The inverse of the leading q x q block of `a`, or `None` when it is singular to
/// rounding (Gauss-Jordan with partial pivoting; q is at most 4).
fn invert_small(mut a: [[f64; 4]; 4], q: usize) -> Option<[[f64; 4]; 4]> {
    let mut inv = [[0.0; 4]; 4];
    for (i, row) in inv.iter_mut().enumerate().take(q) {
        row[i] = 1.0;
    }
    let size = a.iter().flatten().fold(0.0f64, |m, v| m.max(v.abs()));
    for c in 0..q {
        let pivot = (c..q).max_by(|&x, &y| a[x][c].abs().total_cmp(&a[y][c].abs()))?;
        if a[pivot][c].abs() <= 1e-10 * size {
            return None;
        }
        a.swap(c, pivot);
        inv.swap(c, pivot);
        let d = a[c][c];
        for j in 0..q {
            a[c][j] /= d;
            inv[c][j] /= d;
        }
        for r in 0..q {
            if r != c {
                let f = a[r][c];
                for j in 0..q {
                    a[r][j] -= f * a[c][j];
                    inv[r][j] -= f * inv[c][j];
                }
            }
        }
    }
    Some(inv)
}

/// Greedy selection for a conditionally positive definite kernel through the
/// projected kernel of the module doc; `Ok(None)` when the seeds do not fix the
/// polynomial well enough.
fn fit_projected<K: RadialKernel>(
    kernel: K,
    settings: &RbfSettings,
    greedy: &GreedySettings,
    sources: &[[f64; 3]],
    displacements: &[[f64; 3]],
) -> Result<Option<RbfInterpolant>, MorphError> {
    let n = sources.len();
    let frame = rbf::PolyFrame::of(sources, settings.dimension);
    let q = frame.terms(settings.polynomial);
    if n < q {
        return Err(MorphError::ill_posed(format!(
            "{n} source node(s) cannot fix a polynomial of {q} terms: add sources or lower the polynomial (poly)"
        )));
    }
    let dmax = displacements.iter().map(|d| norm(*d)).fold(0.0, f64::max);
    let unisolvent = seeds(sources, displacements, q);
    let poly = |p: &[f64; 3]| {
        let mut row = [0.0; 4];
        rbf::poly_row(p, &frame, q, &mut row);
        row
    };
    // P_U (rows: the seeds' polynomial values) and its inverse: l(x) = p(x) P_U^-1.
    let mut pu = [[0.0; 4]; 4];
    for (r, &i) in unisolvent.iter().enumerate() {
        pu[r] = poly(&sources[i]);
    }
    let Some(pu_inv) = invert_small(pu, q) else {
        return Ok(None);
    };
    let phi = |a: &[f64; 3], b: &[f64; 3]| kernel.phi(norm(meshmorph_core::vec3::sub(*a, *b)));
    let mut phi_uu = [[0.0; 4]; 4];
    for (j, &a) in unisolvent.iter().enumerate() {
        for (k, &b) in unisolvent.iter().enumerate() {
            phi_uu[j][k] = phi(&sources[a], &sources[b]);
        }
    }
    // Per source: l(x_s), g_s = phi(x_k, x_s) over U, h_s = Phi_UU l(x_s).
    let per_source: Vec<([f64; 4], [f64; 4], [f64; 4])> = sources
        .par_iter()
        .map(|p| {
            let row = poly(p);
            let mut l = [0.0; 4];
            for (k, lk) in l.iter_mut().enumerate().take(q) {
                *lk = (0..q).map(|t| row[t] * pu_inv[t][k]).sum();
            }
            let mut g = [0.0; 4];
            let mut h = [0.0; 4];
            for j in 0..q {
                g[j] = phi(&sources[unisolvent[j]], p);
                h[j] = (0..q).map(|k| phi_uu[j][k] * l[k]).sum();
            }
            (l, g, h)
        })
        .collect();
    let dot = |a: &[f64; 4], b: &[f64; 4]| (0..q).map(|k| a[k] * b[k]).sum::<f64>();
    let projected = |a: usize, b: usize| {
        let (la, ga, _) = &per_source[a];
        let (lb, gb, hb) = &per_source[b];
        phi(&sources[a], &sources[b]) - dot(la, gb) - dot(lb, ga) + dot(la, hb)
    };
    let mut chosen = vec![false; n];
    for &i in &unisolvent {
        chosen[i] = true;
    }
    let mut factor = GrowingCholesky { rows: Vec::new() };
    let mut order: Vec<usize> = Vec::new();
    let mut pending = next_batch_by_residual(sources, displacements, &chosen, 1, &|s: usize| {
        // Before any kernel centre the field is the seeds' polynomial.
        let l = &per_source[s].0;
        let mut v = [0.0; 3];
        for (k, &u) in unisolvent.iter().enumerate() {
            for c in 0..3 {
                v[c] += l[k] * displacements[u][c];
            }
        }
        v
    });
    loop {
        for i in pending.drain(..) {
            chosen[i] = true;
            let k: Vec<f64> = order.iter().map(|&j| projected(i, j)).collect();
            if factor.push(&k, projected(i, i)) {
                order.push(i);
            }
        }
        // lambda_N from the projected system, three right-hand sides.
        let m = order.len();
        let mut rhs = Mat::<f64>::from_fn(m, 3, |r, c| {
            let s = order[r];
            let l = &per_source[s].0;
            displacements[s][c]
                - (0..q)
                    .map(|k| l[k] * displacements[unisolvent[k]][c])
                    .sum::<f64>()
        });
        factor.solve(&mut rhs);
        let mut weights: Vec<[f64; 3]> = Vec::with_capacity(q + m);
        for k in 0..q {
            let mut w = [0.0; 3];
            for (r, &s) in order.iter().enumerate() {
                let lk = per_source[s].0[k];
                for c in 0..3 {
                    w[c] -= rhs[(r, c)] * lk;
                }
            }
            weights.push(w);
        }
        weights.extend((0..m).map(|r| [rhs[(r, 0)], rhs[(r, 1)], rhs[(r, 2)]]));
        let centres: Vec<[f64; 3]> = unisolvent
            .iter()
            .chain(&order)
            .map(|&i| sources[i])
            .collect();
        // The polynomial takes what the kernel sum leaves at U: beta = P_U^-1 v.
        let mut v = [[0.0; 3]; 4];
        for (k, &u) in unisolvent.iter().enumerate() {
            v[k] = displacements[u];
            for (w, c) in weights.iter().zip(&centres) {
                let f = phi(&sources[u], c);
                for d in 0..3 {
                    v[k][d] -= w[d] * f;
                }
            }
        }
        let beta: Vec<[f64; 3]> = (0..q)
            .map(|t| {
                let mut b = [0.0; 3];
                for k in 0..q {
                    for d in 0..3 {
                        b[d] += pu_inv[t][k] * v[k][d];
                    }
                }
                b
            })
            .collect();
        if weights
            .iter()
            .chain(&beta)
            .flatten()
            .any(|x| !x.is_finite())
        {
            return Ok(None);
        }
        let field = rbf::assemble(settings, &centres, (weights, beta), frame);
        let Some(add) = next_round(
            &field,
            sources,
            displacements,
            &chosen,
            centres.len(),
            greedy,
            dmax,
        ) else {
            return Ok(Some(field));
        };
        pending = add;
    }
}

/// The unchosen source that `value` fits worst (the first kernel centre).
fn next_batch_by_residual(
    sources: &[[f64; 3]],
    displacements: &[[f64; 3]],
    chosen: &[bool],
    batch: usize,
    value: &(dyn Fn(usize) -> [f64; 3] + Sync),
) -> Vec<usize> {
    let mut candidates: Vec<(f64, usize)> = (0..sources.len())
        .filter(|&i| !chosen[i])
        .map(|i| {
            (
                norm(meshmorph_core::vec3::sub(value(i), displacements[i])),
                i,
            )
        })
        .collect();
    candidates.sort_by(|a, b| b.0.total_cmp(&a.0));
    candidates.into_iter().take(batch).map(|(_, i)| i).collect()
}

//! Greedy centre selection (Rendall and Allen): start from the source that moves
//! most, then repeatedly add the sources the current field fits worst, until every
//! source is within `tolerance` times the largest prescribed displacement or
//! `max_centres` are in use.
//!
//! For positive definite global kernels (gaussian, imq, iq) the Cholesky factor of
//! the kernel matrix grows by one row per new centre (a triangular solve, no
//! refactorisation), and the weights come from triangular solves and the small
//! polynomial Schur step. Conditionally positive definite kernels (whose saddle
//! system needs an indefinite factorisation) and compact kernels (sparse) are
//! refitted as the set grows. Centres are added in batches of an eighth of the set
//! (at least one), the worst first, so that the rounds of error evaluation over all
//! sources grow geometrically rather than one per centre.

use faer::Mat;
use rayon::prelude::*;

use crate::kernel::RadialKernel;
use crate::rbf::{self, RbfInterpolant, RbfSettings};
use crate::{with_kernel, MorphError};

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GreedySettings {
    /// Stop when every source's error is at most this times the largest displacement.
    pub tolerance: f64,
    pub max_centres: usize,
}

fn norm(a: [f64; 3]) -> f64 {
    (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt()
}

pub fn fit(
    settings: &RbfSettings,
    greedy: &GreedySettings,
    sources: &[[f64; 3]],
    displacements: &[[f64; 3]],
) -> Result<RbfInterpolant, MorphError> {
    rbf::check_well_posed(settings.kernel, settings.polynomial)?;
    if !(greedy.tolerance.is_finite() && greedy.tolerance >= 0.0) {
        return Err(MorphError::Input(format!(
            "--greedy must be >= 0, not {}",
            greedy.tolerance
        )));
    }
    let n = sources.len();
    if n == 0 || displacements.len() != n {
        return Err(MorphError::Input("greedy selection needs sources".into()));
    }
    let incremental =
        with_kernel!(settings.kernel, k => k.min_degree().is_none() && k.support().is_none());
    if incremental {
        with_kernel!(settings.kernel, k => fit_incremental(k, settings, greedy, sources, displacements))
    } else {
        fit_refitting(settings, greedy, sources, displacements)
    }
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
        .map(|p| norm(crate::motion::sub(*p, sources[first])))
        .collect();
    while chosen.len() < count.min(sources.len()) {
        let far = (0..sources.len())
            .max_by(|&a, &b| nearest[a].total_cmp(&nearest[b]))
            .unwrap_or(0);
        chosen.push(far);
        for (i, p) in sources.iter().enumerate() {
            nearest[i] = nearest[i].min(norm(crate::motion::sub(*p, sources[far])));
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
        .map(|(v, d)| norm(crate::motion::sub(*v, *d)))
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
    let terms = rbf::terms(settings.polynomial, settings.dimension);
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
                .map(|&j| kernel.phi(norm(crate::motion::sub(sources[i], sources[j]))))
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

//! Compact-support RBF systems: the kernel matrix holds only pairs of centres within
//! the support radius (found with a kd-tree), is factored by sparse Cholesky (faer,
//! with its fill-reducing ordering), and the polynomial is added by the same Schur
//! step as the dense solver.

use faer::linalg::solvers::Solve;
use faer::sparse::{SparseColMat, Triplet};
use faer::{Mat, Side};
use rayon::prelude::*;

use super::{schur_solve, Saddle, Solved};
use crate::kernel::RadialKernel;
use crate::MorphError;

pub(crate) fn solve_compact<K: RadialKernel>(
    kernel: K,
    radius: f64,
    tree: &kiddo::ImmutableKdTree<f64, 3>,
    system: Saddle,
) -> Result<Solved, MorphError> {
    let centres = system.centres;
    let n = centres.len();
    // Lower triangle (row >= column), gathered per column in parallel.
    let columns: Vec<Vec<Triplet<usize, usize, f64>>> = (0..n)
        .into_par_iter()
        .map(|j| {
            let c = &centres[j];
            let mut col: Vec<Triplet<usize, usize, f64>> = tree
                .within_unsorted::<kiddo::SquaredEuclidean>(c, radius * radius)
                .into_iter()
                .filter(|nb| nb.item as usize >= j)
                .map(|nb| {
                    let i = nb.item as usize;
                    Triplet::new(i, j, kernel.phi(nb.distance.sqrt()))
                })
                .collect();
            if !col.iter().any(|t| t.row == j) {
                col.push(Triplet::new(j, j, kernel.phi(0.0)));
            }
            col
        })
        .collect();
    let triplets: Vec<Triplet<usize, usize, f64>> = columns.into_iter().flatten().collect();
    let m = SparseColMat::<usize, f64>::try_new_from_triplets(n, n, &triplets)
        .map_err(|e| MorphError::singular(format!("sparse kernel matrix: {e:?}")))?;
    let llt = m.sp_cholesky(Side::Lower).map_err(|_| {
        MorphError::singular(
            "the compact kernel matrix is not positive definite (repeated source points?)".into(),
        )
    })?;
    schur_solve(&|x: &mut Mat<f64>| llt.solve_in_place(x.as_mut()), system)
}

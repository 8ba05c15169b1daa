//! A morph fitted once and evaluated many times: the same mesh, the same source
//! nodes, new displacements of them each time (shape optimisation's loop). The RBF
//! system is factored once ([`FactoredRbf`]); each [`Morpher::morph`] is a solve and
//! an evaluation at every point, the same answer as a fresh one-increment RBF morph
//! of those displacements.

use rayon::prelude::*;

use crate::rbf::{FactoredRbf, RbfSettings};
use crate::MorphError;

pub struct Morpher {
    original: Vec<[f64; 3]>,
    sources: Vec<usize>,
    factored: FactoredRbf,
}

impl Morpher {
    /// Fit the RBF of `settings` (a global kernel) on the `sources` of `points`.
    pub fn new(
        points: &[[f64; 3]],
        sources: Vec<usize>,
        settings: &RbfSettings,
    ) -> Result<Morpher, MorphError> {
        if let Some(&bad) = sources.iter().find(|&&i| i >= points.len()) {
            return Err(MorphError::input(format!(
                "source {bad} is past the mesh's {} points",
                points.len()
            )));
        }
        let mut seen = sources.clone();
        seen.sort_unstable();
        if seen.windows(2).any(|w| w[0] == w[1]) {
            return Err(MorphError::input("a source node is given twice".into()));
        }
        let centres: Vec<[f64; 3]> = sources.iter().map(|&i| points[i]).collect();
        Ok(Morpher {
            original: points.to_vec(),
            factored: FactoredRbf::new(settings, &centres)?,
            sources,
        })
    }

    pub fn sources(&self) -> &[usize] {
        &self.sources
    }

    /// Every point moved by the interpolant of the sources' `displacements`; the
    /// sources land exactly on theirs.
    pub fn morph(&self, displacements: &[[f64; 3]]) -> Result<Vec<[f64; 3]>, MorphError> {
        let f = self.factored.fit(displacements)?;
        let mut moved: Vec<[f64; 3]> = vec![[0.0; 3]; self.original.len()];
        f.eval(&self.original, &mut moved);
        moved
            .par_iter_mut()
            .zip(&self.original)
            .for_each(|(d, p)| *d = [p[0] + d[0], p[1] + d[1], p[2] + d[2]]);
        for (&i, d) in self.sources.iter().zip(displacements) {
            let p = self.original[i];
            moved[i] = [p[0] + d[0], p[1] + d[1], p[2] + d[2]];
        }
        Ok(moved)
    }
}

//! Inverse distance weighting: each node moves by the weighted mean of the sources'
//! displacements.
//!
//! # Formula
//! ```text
//! u(x) = sum_i w_i(x) d_i / sum_i w_i(x)
//! Shepard:             w(r) = r^-p
//! Witteveen (IDWarp):  w(r) = (L_def / r)^a + (alpha L_def / r)^b
//! ```
//! with IDWarp's defaults a = 3, b = 5, alpha = 0.25 and L_def the diagonal of the
//! sources' bounding box times `ldef_factor` (1). A node on a source takes its
//! displacement exactly.
//!
//! Evaluation is direct (every source for every node), in parallel over nodes. Not
//! yet here: the tree code (Luke et al.) and IDWarp's per-source rotations.
//!
//! # References
//! D. Shepard, "A two-dimensional interpolation function for irregularly-spaced data",
//! Proc. 23rd ACM National Conference (1968).
//! J. Witteveen, H. Bijl, "Explicit mesh deformation using inverse distance
//! weighting interpolation", AIAA 2009-3996; IDWarp (mdolab/idwarp).

use rayon::prelude::*;

use crate::MorphError;

/// The weight function.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum IdwWeights {
    Shepard {
        power: f64,
    },
    Witteveen {
        a: f64,
        b: f64,
        alpha: f64,
        ldef_factor: f64,
    },
}

impl IdwWeights {
    /// IDWarp's defaults.
    pub const WITTEVEEN: IdwWeights = IdwWeights::Witteveen {
        a: 3.0,
        b: 5.0,
        alpha: 0.25,
        ldef_factor: 1.0,
    };
}

/// A fitted IDW field.
#[derive(Debug, Clone)]
pub struct IdwInterpolant {
    sources: Vec<[f64; 3]>,
    displacements: Vec<[f64; 3]>,
    weights: IdwWeights,
    ldef: f64,
    /// Below this distance a node sits on a source.
    coincident: f64,
}

pub fn fit(
    weights: IdwWeights,
    sources: &[[f64; 3]],
    displacements: &[[f64; 3]],
) -> Result<IdwInterpolant, MorphError> {
    if sources.is_empty() {
        return Err(MorphError::Input(
            "IDW needs at least one source node".into(),
        ));
    }
    if let IdwWeights::Shepard { power } = weights {
        if !(power.is_finite() && power > 0.0) {
            return Err(MorphError::Input(format!(
                "--power must be > 0, not {power}"
            )));
        }
    }
    let mut lo = sources[0];
    let mut hi = sources[0];
    for p in sources {
        for k in 0..3 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    let diagonal = ((0..3).map(|k| (hi[k] - lo[k]).powi(2)).sum::<f64>()).sqrt();
    let ldef = match weights {
        IdwWeights::Witteveen { ldef_factor, .. } => ldef_factor * diagonal.max(f64::MIN_POSITIVE),
        IdwWeights::Shepard { .. } => 1.0,
    };
    Ok(IdwInterpolant {
        sources: sources.to_vec(),
        displacements: displacements.to_vec(),
        weights,
        ldef,
        coincident: 1e-12 * diagonal.max(1e-300),
    })
}

impl IdwInterpolant {
    pub fn eval(&self, points: &[[f64; 3]], out: &mut [[f64; 3]]) {
        out.par_iter_mut()
            .zip(points.par_iter())
            .for_each(|(o, p)| {
                *o = self.eval_one(p);
            });
    }

    pub fn eval_one(&self, p: &[f64; 3]) -> [f64; 3] {
        let mut num = [0.0; 3];
        let mut den = 0.0;
        for (s, d) in self.sources.iter().zip(&self.displacements) {
            let (x, y, z) = (p[0] - s[0], p[1] - s[1], p[2] - s[2]);
            let r2 = x * x + y * y + z * z;
            let r = r2.sqrt();
            if r <= self.coincident {
                return *d;
            }
            let w = match self.weights {
                IdwWeights::Shepard { power: p } => {
                    if p == 2.0 {
                        1.0 / r2
                    } else {
                        1.0 / power(r, p)
                    }
                }
                IdwWeights::Witteveen { a, b, alpha, .. } => {
                    let q = self.ldef / r;
                    power(q, a) + power(alpha * q, b)
                }
            };
            den += w;
            for k in 0..3 {
                num[k] += w * d[k];
            }
        }
        [num[0] / den, num[1] / den, num[2] / den]
    }
}

/// x^e, by repeated multiplication when e is a small whole number (IDWarp's 3 and 5),
/// else through `powf`.
#[inline(always)]
fn power(x: f64, e: f64) -> f64 {
    if e.fract() == 0.0 && (0.0..=16.0).contains(&e) {
        x.powi(e as i32)
    } else {
        x.powf(e)
    }
}

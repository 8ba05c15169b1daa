//! Residual correction for the reduced methods (greedy RBF, RBF-MSA).
//!
//! A reduced method fits its field to some of the sources only, and leaves an error
//! at the others. Setting those sources to their targets afterwards, as the driver
//! does, moves each of them by its error while its neighbours stay: the whole error
//! lands in the first cell off the wall, and a wall cell thinner than the error
//! folds (the 8.5 M-node wing's 7,225 inverted cells with RBF-MSA's default
//! background). The correction instead carries the error into the volume: each node
//! takes the error of its nearest sources, blended by inverse distance, faded to
//! nothing by Wendland's C2 function of the distance to the nearest source. The
//! radius `R` over which it fades is chosen so that the fade's gradient, at most
//! `max|psi'| max|e| / R`, stays below [`MAX_STRAIN`] (the blend's own gradient, the
//! errors' change from one source to the next, adds to it: little, as the errors
//! of a fit vary smoothly): the correction then stretches no cell by much more
//! than that, so it cannot fold one.
//!
//! At a source the correction is its own error (the nearest source is itself, at
//! distance zero), so the sources reach their targets by the field and the
//! correction together, continuously with their neighbours.
//!
//! # Formula
//! ```text
//! e_i  = wanted_i - field(s_i)                 (the error left at source i)
//! c(x) = psi(d_1(x) / R) sum_i w_i e_i / sum_i w_i,   i = 1..k (the k nearest sources)
//! w_i  = (1/d_i - 1/d_{k+1})^2   (d_i: the distance to the i-th nearest; zero at the
//!        (k+1)-th, so the blend is continuous as the nearest set changes)
//! psi(r) = (1 - r)^4 (4 r + 1) for r < 1, 0 beyond  (Wendland's C2 function)
//! R = max|psi'| max|e| / MAX_STRAIN,   max|psi'| = 135/64 (at r = 1/4)
//! ```
//!
//! # References
//! T.C.S. Rendall, C.B. Allen, "Reduced surface point selection options for
//! efficient mesh deformation using radial basis functions", J. Comput. Phys. 229
//! (2010) 2810-2820 (the error correction of a reduced point set, faded by a
//! Wendland function of wall distance); H. Wendland, "Piecewise polynomial,
//! positive definite and compactly supported radial functions of minimal degree",
//! Adv. Comput. Math. 4 (1995) 389-396.

use std::num::NonZero;

use rayon::prelude::*;

type V = [f64; 3];

/// The largest stretch the correction may add to a cell (its gradient's norm).
pub const MAX_STRAIN: f64 = 0.1;

/// Sources blended at each node (k).
const NEIGHBOURS: usize = 8;

/// The largest slope of Wendland's C2 function, at r = 1/4.
const MAX_SLOPE: f64 = 135.0 / 64.0;

/// Errors below this fraction of the largest displacement are left to the snap of
/// the sources to their targets (round-off of an exact fit).
const NEGLIGIBLE: f64 = 1e-9;

/// Wendland's C2 function of `r` (1 at 0, 0 from 1 on).
fn wendland_c2(r: f64) -> f64 {
    if r >= 1.0 {
        0.0
    } else {
        let s = 1.0 - r;
        s * s * s * s * (4.0 * r + 1.0)
    }
}

/// The fade radius for errors up to `largest` (see the module doc).
pub fn radius_for(largest: f64) -> f64 {
    MAX_SLOPE * largest / MAX_STRAIN
}

/// Add to `increments` (one per point of `points`) the correction of the errors
/// `errors` at `sources`. `scale` is the motion's size (the largest wanted
/// displacement). Returns the fade radius, or `None` when the errors are negligible
/// and nothing was changed.
pub fn correct(
    points: &[V],
    increments: &mut [V],
    sources: &[V],
    errors: &[V],
    scale: f64,
) -> Option<f64> {
    let largest = errors
        .iter()
        .map(|e| meshmorph_core::vec3::norm(*e))
        .fold(0.0, f64::max);
    if !(largest.is_finite() && largest > NEGLIGIBLE * scale) || sources.is_empty() {
        return None;
    }
    let radius = radius_for(largest);
    let tree: kiddo::ImmutableKdTree<f64, 3> = kiddo::ImmutableKdTree::new_from_slice(sources);
    // The point itself plus its neighbours: at least one, so never zero.
    let wanted = NonZero::<usize>::MIN.saturating_add(NEIGHBOURS);
    increments
        .par_iter_mut()
        .zip(points.par_iter())
        .with_min_len(4096)
        .for_each(|(d, p)| {
            type Near = kiddo::SquaredEuclidean;
            let mut near = tree.nearest_n_within::<Near>(p, radius * radius, wanted, true);
            let Some(first) = near.first() else {
                return;
            };
            let fade = wendland_c2(first.distance.sqrt() / radius);
            if near.len() < wanted.get() && near.len() < sources.len() {
                near = tree.nearest_n::<Near>(p, wanted);
            }
            let blend = blend(&near, errors);
            for c in 0..3 {
                d[c] += fade * blend[c];
            }
        });
    Some(radius)
}

/// The errors of the sources `near` (sorted by squared distance) blended by inverse
/// distance. When there are more than [`NEIGHBOURS`], the last one's distance is
/// the cutoff and each weight is `(1/d_i - 1/d_cut)^2`, so a source's weight is
/// zero where it enters or leaves the nearest set: the blend is continuous.
fn blend(near: &[kiddo::NearestNeighbour<f64, u64>], errors: &[V]) -> V {
    let first = &near[0];
    if first.distance <= f64::MIN_POSITIVE {
        return errors[first.item as usize];
    }
    let (used, cut) = if near.len() > NEIGHBOURS {
        (&near[..NEIGHBOURS], 1.0 / near[NEIGHBOURS].distance.sqrt())
    } else {
        (near, 0.0)
    };
    let mut sum = [0.0; 3];
    let mut weights = 0.0;
    for n in used {
        let w = (1.0 / n.distance.sqrt() - cut).powi(2);
        let e = errors[n.item as usize];
        for c in 0..3 {
            sum[c] += w * e[c];
        }
        weights += w;
    }
    if weights > 0.0 {
        sum.map(|s| s / weights)
    } else {
        // Every neighbour as far as the cutoff: their mean.
        let mut mean = [0.0; 3];
        for n in used {
            let e = errors[n.item as usize];
            for c in 0..3 {
                mean[c] += e[c] / used.len() as f64;
            }
        }
        mean
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wendland_is_one_at_zero_and_zero_from_one() {
        assert_eq!(wendland_c2(0.0), 1.0);
        assert_eq!(wendland_c2(1.0), 0.0);
        assert_eq!(wendland_c2(2.0), 0.0);
        // Its slope, -20 r (1 - r)^3, is steepest at r = 1/4: 135/64.
        let h = 1e-6;
        let slope = (wendland_c2(0.25 - h) - wendland_c2(0.25 + h)) / (2.0 * h);
        assert!((slope - MAX_SLOPE).abs() < 1e-6, "{slope}");
    }

    /// Two sources on a line with errors 0.01 and 0.02 in y: at each source its
    /// own error; between them the inverse-distance blend, faded; beyond the
    /// radius nothing; and the correction's slope along the line below the bound.
    #[test]
    fn sources_get_their_own_error_and_the_fade_bounds_the_strain() {
        let sources = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0]];
        let errors = [[0.0, 0.01, 0.0], [0.0, 0.02, 0.0]];
        let radius = radius_for(0.02);
        assert!((radius - 0.421875).abs() < 1e-12);
        let points: Vec<V> = (0..=400)
            .map(|i| [-0.5 + i as f64 * 0.005, 0.0, 0.0])
            .collect();
        let mut d = vec![[0.0; 3]; points.len()];
        let got = correct(&points, &mut d, &sources, &errors, 1.0);
        assert_eq!(got, Some(radius));
        assert_eq!(d[100], [0.0, 0.01, 0.0]); // x = 0
        assert_eq!(d[300], [0.0, 0.02, 0.0]); // x = 1
        assert_eq!(d[200], [0.0; 3]); // x = 0.5, farther than R from both
        let x = 0.2;
        let w0 = 1.0 / (x * x);
        let w1 = 1.0 / ((1.0 - x) * (1.0 - x));
        let want = wendland_c2(x / radius) * (w0 * 0.01 + w1 * 0.02) / (w0 + w1);
        assert!((d[140][1] - want).abs() < 1e-15, "{} {want}", d[140][1]);
        for pair in d.windows(2) {
            let slope = (pair[1][1] - pair[0][1]).abs() / 0.005;
            // The fade's slope is at most the bound; the blend's own (the errors'
            // change from one source to the next) adds a little to it.
            assert!(slope <= MAX_STRAIN * 1.05, "{slope}");
        }
    }

    /// Sixty sources on a circle with errors that vary around it, and points on a
    /// fine spiral in and out of the radius: the correction has no jump as the
    /// nearest sources change (its change between neighbouring points is bounded
    /// by a slope near the strain bound).
    #[test]
    fn the_blend_is_continuous_as_the_nearest_sources_change() {
        let sources: Vec<V> = (0..60)
            .map(|i| {
                let t = i as f64 * std::f64::consts::TAU / 60.0;
                [t.cos(), t.sin(), 0.0]
            })
            .collect();
        let errors: Vec<V> = (0..60)
            .map(|i| {
                let t = i as f64 * std::f64::consts::TAU / 60.0;
                [0.01 * (2.0 * t).cos(), 0.01 * t.sin(), 0.0]
            })
            .collect();
        let points: Vec<V> = (0..40_000)
            .map(|i| {
                let t = i as f64 * 1e-4 * std::f64::consts::TAU;
                let r = 1.0 + 0.15 * (7.0 * t).sin();
                [r * t.cos(), r * t.sin(), 0.01 * (3.0 * t).cos()]
            })
            .collect();
        let mut d = vec![[0.0; 3]; points.len()];
        correct(&points, &mut d, &sources, &errors, 1.0).expect("corrected");
        let mut worst: f64 = 0.0;
        for k in 1..points.len() {
            let dx =
                meshmorph_core::vec3::norm(meshmorph_core::vec3::sub(points[k], points[k - 1]));
            let dc = meshmorph_core::vec3::norm(meshmorph_core::vec3::sub(d[k], d[k - 1]));
            worst = worst.max(dc / dx);
        }
        assert!(worst < 2.0 * MAX_STRAIN, "steepest change {worst}");
        assert!(d.iter().any(|c| c[0] != 0.0));
    }

    #[test]
    fn negligible_errors_change_nothing() {
        let sources = [[0.0; 3], [1.0, 0.0, 0.0]];
        let errors = [[1e-13, 0.0, 0.0], [0.0; 3]];
        let mut d = vec![[0.5; 3]; 2];
        assert_eq!(correct(&sources, &mut d, &sources, &errors, 1.0), None);
        assert_eq!(d, vec![[0.5; 3]; 2]);
    }
}

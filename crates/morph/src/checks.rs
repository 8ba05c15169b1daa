//! What a careful engineer checks before and after a morph, so that a wrong result
//! is never reported as a success.
//!
//! Before ([`validate`], run by every method's driver): something drives the
//! morph, every node it names exists, and no two prescribed sources share a
//! position while moving differently (no interpolant can honour both; RBF's matrix
//! is singular, IDW and the graph methods would silently average them).
//!
//! After ([`check_result`]): every coordinate is finite; no node moved far beyond
//! the largest prescribed motion (more than [`RUNAWAY_FACTOR`] times it, or the
//! size of the mesh when nothing moves): interpolants with an ill-posed
//! polynomial or a flat kernel blow up between sources while matching them
//! exactly; and every prescribed node ended where its motion puts it.

use crate::motion::BoundaryMotion;
use crate::MorphError;
use meshmorph_core::vec3::{norm, sub};

/// A displacement larger than this many times the largest prescribed one is a
/// runaway. Smooth interpolants stay within a few times the boundary's motion
/// (rotations included: a turned body's far side moves twice its radius times the
/// angle at most); ill-conditioned ones go to 1e15.
pub const RUNAWAY_FACTOR: f64 = 10.0;

/// A prescribed node further than this fraction of the mesh's size from its target
/// after the morph missed it.
pub const SOURCE_TOLERANCE: f64 = 1e-6;

/// The checks shared by every driver before any work.
pub(crate) fn validate(points: &[[f64; 3]], motion: &BoundaryMotion) -> Result<(), MorphError> {
    if motion.prescribed.is_empty() {
        return Err(MorphError::input(
            "no prescribed nodes: nothing drives the morph (select some in the motion spec, \
             or give a deck with SPC nodes)"
                .into(),
        ));
    }
    let nodes = motion
        .prescribed
        .iter()
        .map(|(n, _)| *n)
        .chain(motion.sliding.iter().map(|(n, _)| *n));
    for n in nodes {
        if n >= points.len() {
            return Err(MorphError::input(format!(
                "node index {n} is past the mesh's {} points",
                points.len()
            )));
        }
    }
    if let Some((_, s)) = motion
        .sliding
        .iter()
        .find(|(_, s)| *s >= motion.surfaces.len())
    {
        return Err(MorphError::input(format!(
            "sliding surface {s} is not defined"
        )));
    }
    coincident_sources(points, motion)
}

/// The mesh's bounding-box diagonal (1 for an empty or one-point mesh).
pub fn diagonal(points: &[[f64; 3]]) -> f64 {
    let (mut lo, mut hi) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
    for p in points {
        for k in 0..3 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    let d = norm(sub(hi, lo));
    if d.is_finite() && d > 0.0 {
        d
    } else {
        1.0
    }
}

/// Two prescribed sources at one position with different final displacements.
fn coincident_sources(points: &[[f64; 3]], motion: &BoundaryMotion) -> Result<(), MorphError> {
    let scale = diagonal(points);
    let tolerance = 1e-12 * scale;
    let mut order: Vec<usize> = (0..motion.prescribed.len()).collect();
    let at = |i: usize| points[motion.prescribed[i].0];
    order.sort_unstable_by(|&a, &b| {
        let (p, q) = (at(a), at(b));
        p[0].total_cmp(&q[0])
            .then(p[1].total_cmp(&q[1]))
            .then(p[2].total_cmp(&q[2]))
    });
    let target = |i: usize| {
        let (n, m) = &motion.prescribed[i];
        sub(m.at(points[*n], 1.0), points[*n])
    };
    for pair in order.windows(2) {
        let (a, b) = (pair[0], pair[1]);
        if norm(sub(at(a), at(b))) > tolerance {
            continue;
        }
        let (da, db) = (target(a), target(b));
        if norm(sub(da, db)) > 1e-9 * scale {
            let p = at(a);
            return Err(MorphError::ill_posed(format!(
                "nodes {} and {} are both at ({}, {}, {}) but are told to move differently \
                 ({:?} and {:?}): no morph can move one point two ways (merge the nodes, \
                 or give them one motion)",
                motion.prescribed[a].0, motion.prescribed[b].0, p[0], p[1], p[2], da, db
            )));
        }
    }
    Ok(())
}

/// Something wrong with a morph's result.
#[derive(Debug, Clone, PartialEq)]
pub enum Problem {
    /// Nodes whose new position is NaN or infinite (`count` of them; `node` is the
    /// first).
    NonFinite { node: usize, count: usize },
    /// The largest displacement, far beyond the largest prescribed one.
    Runaway {
        node: usize,
        displacement: f64,
        prescribed: f64,
    },
    /// A prescribed node that did not reach its target.
    MissedSource {
        node: usize,
        error: f64,
        tolerance: f64,
    },
}

impl std::fmt::Display for Problem {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Problem::NonFinite { node, count } => write!(
                f,
                "{count} node(s) moved to a non-finite position (the first: node index \
                 {node}): the fit is singular or the motion is not a number"
            ),
            Problem::Runaway {
                node,
                displacement,
                prescribed,
            } => write!(
                f,
                "node index {node} moved {displacement:.4e}, more than {RUNAWAY_FACTOR} times \
                 the largest prescribed motion ({prescribed:.4e}): the interpolant runs away \
                 between the sources (an ill-conditioned fit: a flat kernel, or sources that \
                 cannot fix the polynomial)"
            ),
            Problem::MissedSource {
                node,
                error,
                tolerance,
            } => write!(
                f,
                "prescribed node index {node} ended {error:.4e} from its target (tolerance \
                 {tolerance:.1e})"
            ),
        }
    }
}

/// The largest distance of a prescribed node from its target after the morph (the
/// fit's own error at the sources is the report's `max_source_error`; for methods
/// that fit a subset, as RBF-MSA does, the two differ).
pub fn final_source_error(
    original: &[[f64; 3]],
    moved: &[[f64; 3]],
    motion: &BoundaryMotion,
) -> f64 {
    motion
        .prescribed
        .iter()
        .map(|(n, m)| norm(sub(moved[*n], m.at(original[*n], 1.0))))
        .fold(0.0, f64::max)
}

/// The problems of `moved` (the morph of `original` by `motion`), worst first;
/// empty when the result is sound.
pub fn check_result(
    original: &[[f64; 3]],
    moved: &[[f64; 3]],
    motion: &BoundaryMotion,
) -> Vec<Problem> {
    check_result_sized(original, moved, motion, diagonal(original))
}

/// [`check_result`] with the mesh's size (its bounding box's diagonal) given: a
/// piece of a mesh judges its points by the whole mesh's size.
pub fn check_result_sized(
    original: &[[f64; 3]],
    moved: &[[f64; 3]],
    motion: &BoundaryMotion,
    size: f64,
) -> Vec<Problem> {
    let mut problems = Vec::new();
    let bad: Vec<usize> = moved
        .iter()
        .enumerate()
        .filter(|(_, p)| !p.iter().all(|x| x.is_finite()))
        .map(|(i, _)| i)
        .collect();
    if let Some(&node) = bad.first() {
        problems.push(Problem::NonFinite {
            node,
            count: bad.len(),
        });
        return problems;
    }
    let prescribed = motion
        .prescribed
        .iter()
        .map(|(n, m)| norm(sub(m.at(original[*n], 1.0), original[*n])))
        .fold(0.0, f64::max);
    let (node, displacement) = moved
        .iter()
        .zip(original)
        .map(|(p, o)| norm(sub(*p, *o)))
        .enumerate()
        .fold(
            (0, 0.0),
            |best, (i, d)| if d > best.1 { (i, d) } else { best },
        );
    // Nothing prescribed moves: the mesh's size is the bound (sliding alone).
    let limit = if prescribed > 0.0 {
        RUNAWAY_FACTOR * prescribed
    } else {
        size
    };
    if displacement > limit {
        problems.push(Problem::Runaway {
            node,
            displacement,
            prescribed,
        });
    }
    let tolerance = SOURCE_TOLERANCE * size;
    let missed = motion
        .prescribed
        .iter()
        .map(|(n, m)| (*n, norm(sub(moved[*n], m.at(original[*n], 1.0)))))
        .fold(
            (0, 0.0),
            |best, (n, e)| if e > best.1 { (n, e) } else { best },
        );
    if missed.1 > tolerance {
        problems.push(Problem::MissedSource {
            node: missed.0,
            error: missed.1,
            tolerance,
        });
    }
    problems
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Motion;

    fn motion(prescribed: Vec<(usize, Motion)>) -> BoundaryMotion {
        BoundaryMotion {
            prescribed,
            steps: 1,
            ..BoundaryMotion::default()
        }
    }

    #[test]
    fn coincident_sources_that_move_apart_are_refused() {
        let points = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 0.0, 0.0]];
        let apart = motion(vec![
            (0, Motion::Fixed),
            (1, Motion::Displacement([0.1, 0.0, 0.0])),
            (2, Motion::Fixed),
        ]);
        let e = validate(&points, &apart).expect_err("one point, two motions");
        assert!(
            e.to_string()
                .contains("nodes 1 and 2 are both at (1, 0, 0)"),
            "{e}"
        );
        let together = motion(vec![
            (1, Motion::Displacement([0.1, 0.0, 0.0])),
            (2, Motion::Displacement([0.1, 0.0, 0.0])),
        ]);
        assert!(validate(&points, &together).is_ok());
    }

    #[test]
    fn a_runaway_a_nan_and_a_missed_source_are_found() {
        let original = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.5, 0.5, 0.0]];
        let m = motion(vec![
            (0, Motion::Fixed),
            (1, Motion::Displacement([0.1, 0.0, 0.0])),
        ]);
        let fine = [[0.0, 0.0, 0.0], [1.1, 0.0, 0.0], [0.55, 0.5, 0.0]];
        assert!(check_result(&original, &fine, &m).is_empty());
        let runaway = [[0.0, 0.0, 0.0], [1.1, 0.0, 0.0], [1.5e15, 0.5, 0.0]];
        assert!(matches!(
            check_result(&original, &runaway, &m)[..],
            [Problem::Runaway { node: 2, .. }]
        ));
        let nan = [[0.0, 0.0, 0.0], [1.1, 0.0, 0.0], [f64::NAN, 0.5, 0.0]];
        assert_eq!(
            check_result(&original, &nan, &m),
            vec![Problem::NonFinite { node: 2, count: 1 }]
        );
        let missed = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.5, 0.5, 0.0]];
        assert!(matches!(
            check_result(&original, &missed, &m)[..],
            [Problem::MissedSource { node: 1, .. }]
        ));
    }
}

//! Free-form deformation (Sederberg and Parry): a box carries a lattice of control
//! points, and moving them deforms everything inside the box by the lattice's
//! blending functions. Shape studies drive a few control points (the design
//! variables) instead of groups of nodes, as PyGeM's and SU2's FFD boxes do.
//!
//! A box is `origin + s L0 a0 + t L1 a1 + u L2 a2` for `(s, t, u)` in the unit cube
//! (axes `a` of unit length, not necessarily orthogonal, lengths `L`); a point
//! inside moves by the blend of the control points' displacements; a point outside
//! every box does not move; the displacements of several boxes holding a point add.
//! With Bernstein blending a face of the box moves only with the control points on
//! that face, so fixing them (`fix_faces`) keeps the box's faces, and the mesh
//! around the box, where they are: the deformation is continuous across them.
//! B-spline blending (clamped uniform knots, cubic where the lattice allows) has the
//! same property at the faces, and each control point moves only the part of the
//! box near it.
//!
//! # Formula
//! ```text
//! d(x) = sum_ijk B_i(s) B_j(t) B_k(u) dP_ijk,     (s, t, u) = M^-1 (x - origin)
//! M    = [L0 a0 | L1 a1 | L2 a2]
//! Bernstein:  B_i(s) = C(l, i) s^i (1 - s)^(l - i),  i = 0..l  (l + 1 points)
//! B-spline:   N_{i,p}(s) by Cox-de Boor on the clamped uniform knots of l + 1
//!             points, degree p = min(3, l)
//! ```
//!
//! # References
//! T. W. Sederberg, S. R. Parry, "Free-form deformation of solid geometric models",
//! SIGGRAPH '86, Comput. Graph. 20(4) (1986) 151-160; L. Piegl, W. Tiller, "The
//! NURBS Book", 2nd ed., Springer (1997), algorithms A2.2 and A2.3 (the B-spline
//! basis).

use crate::MorphError;

type V = [f64; 3];

crate::names::named! {
    /// How a lattice blends its control points.
    pub enum Blending: "FFD blending" {
        /// Bernstein polynomials of the lattice's degree (Sederberg and Parry).
        Bernstein = "bernstein",
        /// Clamped uniform B-splines, cubic where the lattice has 4 points or more.
        BSpline = "bspline",
    }
}

/// One FFD box and its control points' displacements.
#[derive(Debug, Clone, PartialEq)]
pub struct FfdBox {
    origin: V,
    /// The columns `L_k a_k`, and the inverse that gives a point's box coordinates.
    edges: [V; 3],
    inverse: [V; 3],
    /// Degrees (l, m, n): (l + 1)(m + 1)(n + 1) control points.
    lattice: [usize; 3],
    blending: Blending,
    /// Per control point (i fastest, then j, then k), its displacement.
    moves: Vec<V>,
}

/// The most control points a box may have: a lattice read from a spec must not
/// allocate without bound.
pub const MAX_CONTROL_POINTS: usize = 1_000_000;

impl FfdBox {
    /// A box from its corner, its three axes (any length: they are normalised) and
    /// its lengths along them, with a lattice of Bernstein degrees `lattice`.
    pub fn new(
        origin: V,
        axes: [V; 3],
        lengths: V,
        lattice: [usize; 3],
        blending: Blending,
    ) -> Result<FfdBox, MorphError> {
        let bad = |m: String| Err(MorphError::input(m));
        if origin.iter().chain(lengths.iter()).any(|v| !v.is_finite()) {
            return bad("an FFD box's origin and lengths must be finite".into());
        }
        if lengths.iter().any(|&l| l <= 0.0) {
            return bad(format!("an FFD box's lengths must be > 0, not {lengths:?}"));
        }
        let count = lattice
            .iter()
            .try_fold(1usize, |n, &d| n.checked_mul(d.checked_add(1)?));
        match count {
            Some(n) if n <= MAX_CONTROL_POINTS => {}
            _ => {
                return bad(format!(
                    "an FFD lattice of degrees {lattice:?} has more than {MAX_CONTROL_POINTS} \
                     control points"
                ))
            }
        }
        let mut edges = [[0.0; 3]; 3];
        for k in 0..3 {
            let n = meshmorph_core::vec3::norm(axes[k]);
            if !(n.is_finite() && n > 0.0) {
                return bad(format!("an FFD box's axis {} is {:?}", k + 1, axes[k]));
            }
            edges[k] = axes[k].map(|v| v / n * lengths[k]);
        }
        let Some(inverse) = invert_columns(edges) else {
            return bad("an FFD box's axes are coplanar".into());
        };
        let points = count.unwrap_or(0);
        Ok(FfdBox {
            origin,
            edges,
            inverse,
            lattice,
            blending,
            moves: vec![[0.0; 3]; points],
        })
    }

    /// An axis-aligned box `[xmin, ymin, zmin, xmax, ymax, zmax]`.
    pub fn aligned(
        bounds: [f64; 6],
        lattice: [usize; 3],
        blending: Blending,
    ) -> Result<FfdBox, MorphError> {
        let lengths = [0, 1, 2].map(|k| bounds[k + 3] - bounds[k]);
        FfdBox::new(
            [bounds[0], bounds[1], bounds[2]],
            [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
            lengths,
            lattice,
            blending,
        )
    }

    /// Control points per direction.
    pub fn lattice(&self) -> [usize; 3] {
        self.lattice
    }

    /// Control point `at`'s index, or an error naming it when it is off the lattice.
    fn index(&self, at: [usize; 3]) -> Result<usize, MorphError> {
        if (0..3).any(|k| at[k] > self.lattice[k]) {
            return Err(MorphError::input(format!(
                "control point {at:?} is off the FFD lattice of degrees {:?} (indices 0..={:?})",
                self.lattice, self.lattice
            )));
        }
        let [l, m, _] = self.lattice;
        Ok(at[0] + (l + 1) * (at[1] + (m + 1) * at[2]))
    }

    /// Add `by` to control point `at`'s displacement.
    pub fn move_point(&mut self, at: [usize; 3], by: V) -> Result<(), MorphError> {
        if by.iter().any(|v| !v.is_finite()) {
            return Err(MorphError::input(format!(
                "control point {at:?}'s move {by:?} is not finite"
            )));
        }
        let i = self.index(at)?;
        self.moves[i] = meshmorph_core::vec3::add(self.moves[i], by);
        Ok(())
    }

    /// The same box with every control point's move `factor` times as large (the
    /// map is linear in the moves: a study's extent scales the whole design).
    pub fn scaled(&self, factor: f64) -> FfdBox {
        let mut b = self.clone();
        for m in &mut b.moves {
            *m = m.map(|v| v * factor);
        }
        b
    }

    /// Whether control point `at` lies on a face of the box.
    pub fn on_face(&self, at: [usize; 3]) -> bool {
        (0..3).any(|k| at[k] == 0 || at[k] == self.lattice[k])
    }

    /// The box coordinates `(s, t, u)` of `x` (the unit cube inside the box).
    pub fn local(&self, x: V) -> V {
        let r = meshmorph_core::vec3::sub(x, self.origin);
        [0, 1, 2].map(|k| meshmorph_core::vec3::dot(self.inverse[k], r))
    }

    /// Whether `x` is in the box (a point on a face, up to round-off, is).
    pub fn contains(&self, x: V) -> bool {
        const SLACK: f64 = 1e-12;
        self.local(x)
            .iter()
            .all(|&s| (-SLACK..=1.0 + SLACK).contains(&s))
    }

    /// The displacement of `x`: zero outside the box.
    pub fn displacement(&self, x: V) -> V {
        if !self.contains(x) {
            return [0.0; 3];
        }
        let local = self.local(x);
        let local = local.map(|s| s.clamp(0.0, 1.0));
        let basis: [Vec<f64>; 3] =
            [0, 1, 2].map(|k| basis(self.blending, self.lattice[k], local[k]));
        let [l, m, n] = self.lattice;
        let mut d = [0.0; 3];
        for k in 0..=n {
            let bk = basis[2][k];
            if bk == 0.0 {
                continue;
            }
            for j in 0..=m {
                let bjk = basis[1][j] * bk;
                if bjk == 0.0 {
                    continue;
                }
                let row = (l + 1) * (j + (m + 1) * k);
                for (bi, p) in basis[0].iter().zip(&self.moves[row..row + l + 1]) {
                    let w = bi * bjk;
                    for c in 0..3 {
                        d[c] += w * p[c];
                    }
                }
            }
        }
        d
    }
}

/// The displacement of every point by every box (summed where boxes overlap).
pub fn deform(boxes: &[FfdBox], points: &[V]) -> Vec<V> {
    use rayon::prelude::*;
    points
        .par_iter()
        .map(|&x| {
            let mut d = [0.0; 3];
            for b in boxes {
                let e = b.displacement(x);
                for c in 0..3 {
                    d[c] += e[c];
                }
            }
            d
        })
        .collect()
}

/// The `degree + 1` blending functions of one direction at `s` in [0, 1].
fn basis(blending: Blending, degree: usize, s: f64) -> Vec<f64> {
    match blending {
        Blending::Bernstein => bernstein(degree, s),
        Blending::BSpline => bspline(degree + 1, degree.min(3), s),
    }
}

/// Bernstein polynomials of degree `l` at `s`, by de Casteljau's recurrence
/// (stable, no binomial coefficients).
fn bernstein(l: usize, s: f64) -> Vec<f64> {
    let mut b = vec![0.0; l + 1];
    b[0] = 1.0;
    for r in 1..=l {
        for i in (1..=r).rev() {
            b[i] = (1.0 - s) * b[i] + s * b[i - 1];
        }
        b[0] *= 1.0 - s;
    }
    b
}

/// The `count` clamped uniform B-spline basis functions of degree `p` at `s`
/// (The NURBS Book, A2.2 and A2.3: find the span, then the p + 1 nonzero ones).
fn bspline(count: usize, p: usize, s: f64) -> Vec<f64> {
    let mut out = vec![0.0; count];
    if p == 0 {
        out[0] = 1.0;
        return out;
    }
    // Knots: p + 1 zeros, count - p - 1 uniform interior knots, p + 1 ones.
    let pieces = count - p;
    let knot = |i: usize| -> f64 {
        if i <= p {
            0.0
        } else if i >= count {
            1.0
        } else {
            (i - p) as f64 / pieces as f64
        }
    };
    // The span holding s (the last one for s = 1).
    let span = (p + ((s * pieces as f64).floor() as usize).min(pieces - 1)).min(count - 1);
    let mut n = vec![0.0; p + 1];
    let mut left = vec![0.0; p + 1];
    let mut right = vec![0.0; p + 1];
    n[0] = 1.0;
    for j in 1..=p {
        left[j] = s - knot(span + 1 - j);
        right[j] = knot(span + j) - s;
        let mut saved = 0.0;
        for r in 0..j {
            let denominator = right[r + 1] + left[j - r];
            let temp = if denominator == 0.0 {
                0.0
            } else {
                n[r] / denominator
            };
            n[r] = saved + right[r + 1] * temp;
            saved = left[j - r] * temp;
        }
        n[j] = saved;
    }
    for (r, v) in n.into_iter().enumerate() {
        out[span - p + r] = v;
    }
    out
}

/// The inverse of the matrix whose columns are `c`, as its rows; `None` when
/// singular.
fn invert_columns(c: [V; 3]) -> Option<[V; 3]> {
    use meshmorph_core::vec3::{cross, dot};
    let det = dot(c[0], cross(c[1], c[2]));
    let scale = c.iter().map(|v| dot(*v, *v)).fold(0.0, f64::max).powf(1.5);
    if !(det.is_finite() && det.abs() > 1e-12 * scale) {
        return None;
    }
    // Rows of the inverse: the cross products of the other two columns over det.
    Some([
        cross(c[1], c[2]).map(|v| v / det),
        cross(c[2], c[0]).map(|v| v / det),
        cross(c[0], c[1]).map(|v| v / det),
    ])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn both_blendings_are_partitions_of_unity_and_interpolate_the_ends() {
        for blending in [Blending::Bernstein, Blending::BSpline] {
            for degree in [0, 1, 2, 3, 5, 8] {
                for s in [0.0, 0.1, 0.37, 0.5, 0.99, 1.0] {
                    let b = basis(blending, degree, s);
                    assert_eq!(b.len(), degree + 1);
                    let sum: f64 = b.iter().sum();
                    assert!(
                        (sum - 1.0).abs() < 1e-14,
                        "{blending:?} {degree} {s}: {sum}"
                    );
                    assert!(b.iter().all(|&v| v >= -1e-15), "{b:?}");
                }
                let at0 = basis(blending, degree, 0.0);
                let at1 = basis(blending, degree, 1.0);
                assert_eq!(at0[0], 1.0, "{blending:?} {degree}");
                assert_eq!(at1[degree], 1.0, "{blending:?} {degree}");
            }
        }
    }

    #[test]
    fn bernstein_matches_its_closed_form() {
        let binomial = |n: usize, k: usize| -> f64 {
            (0..k).fold(1.0, |acc, i| acc * (n - i) as f64 / (i + 1) as f64)
        };
        for l in 0..7 {
            for s in [0.0, 0.2, 0.5, 0.83, 1.0] {
                let b = bernstein(l, s);
                for (i, v) in b.iter().enumerate() {
                    let want = binomial(l, i) * s.powi(i as i32) * (1.0 - s).powi((l - i) as i32);
                    assert!((v - want).abs() < 1e-14, "{l} {i} {s}");
                }
            }
        }
    }

    /// A cubic B-spline of 4 points is the Bernstein cubic; of 7 points, a control
    /// point moves only the spans it touches.
    #[test]
    fn bspline_is_bernstein_on_one_span_and_local_beyond() {
        for s in [0.0, 0.3, 0.7, 1.0] {
            let a = bspline(4, 3, s);
            let b = bernstein(3, s);
            for k in 0..4 {
                assert!((a[k] - b[k]).abs() < 1e-14, "{s}: {a:?} {b:?}");
            }
        }
        // 7 points, degree 3: 4 spans of 1/4; the first point acts on the first span only.
        assert_eq!(bspline(7, 3, 0.3)[0], 0.0);
        assert!(bspline(7, 3, 0.2)[0] > 0.0);
    }

    #[test]
    fn a_point_outside_does_not_move_and_fixed_faces_keep_the_surface() {
        let mut b = FfdBox::aligned(
            [0.0, 0.0, 0.0, 2.0, 1.0, 1.0],
            [2, 2, 2],
            Blending::Bernstein,
        )
        .expect("box");
        b.move_point([1, 1, 1], [0.0, 0.0, 0.3]).expect("move");
        assert!(!b.on_face([1, 1, 1]) && b.on_face([0, 1, 1]));
        assert_eq!(b.displacement([3.0, 0.5, 0.5]), [0.0; 3]);
        // On a face only the face's control points act: none moved.
        assert_eq!(b.displacement([0.0, 0.5, 0.5]), [0.0; 3]);
        assert_eq!(b.displacement([1.0, 1.0, 0.3]), [0.0; 3]);
        // At the centre, B_1^2(1/2)^3 = (1/2)^3 of the move.
        let d = b.displacement([1.0, 0.5, 0.5]);
        assert!((d[2] - 0.3 / 8.0).abs() < 1e-15, "{d:?}");
        assert!(b.move_point([3, 0, 0], [0.0; 3]).is_err());
        assert!(FfdBox::aligned([0.0; 6], [1, 1, 1], Blending::Bernstein).is_err());
        assert!(FfdBox::aligned(
            [0.0, 0.0, 0.0, 1.0, 1.0, 1.0],
            [2000, 2000, 2000],
            Blending::Bernstein
        )
        .is_err());
    }

    /// A turned box sees a point by its own axes.
    #[test]
    fn a_turned_box_uses_its_axes() {
        let s = std::f64::consts::FRAC_1_SQRT_2;
        let b = FfdBox::new(
            [0.0; 3],
            [[s, s, 0.0], [-s, s, 0.0], [0.0, 0.0, 2.0]],
            [2.0, 1.0, 1.0],
            [1, 1, 1],
            Blending::Bernstein,
        )
        .expect("box");
        let x = [s * 2.0 * 0.25 - s * 0.5, s * 2.0 * 0.25 + s * 0.5, 0.75];
        let local = b.local(x);
        for (got, want) in local.iter().zip([0.25, 0.5, 0.75]) {
            assert!((got - want).abs() < 1e-15, "{local:?}");
        }
    }
}

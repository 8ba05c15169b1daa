//! Wedge measures (Verdict's `wedge_*`), for the corner nodes `p[0..6]`: triangle
//! 0-1-2, triangle 3-4-5 above it, and 0-3, 1-4, 2-5 the lateral edges.

use crate::geom::*;
use crate::{quad, tet, tri};

/// Each corner with its three neighbours `(corner, a, b, c)`; Verdict's corner
/// Jacobian is `(b - corner) . ((a - corner) x (c - corner))`.
const CORNERS: [[usize; 4]; 6] = [
    [0, 1, 3, 2],
    [1, 2, 4, 0],
    [2, 0, 5, 1],
    [3, 0, 4, 5],
    [4, 1, 5, 3],
    [5, 3, 4, 2],
];

#[inline(always)]
fn corner(p: &[V], c: [usize; 4]) -> (V, V, V) {
    let o = p[c[0]];
    (sub(p[c[1]], o), sub(p[c[2]], o), sub(p[c[3]], o))
}

#[inline(always)]
fn corner_jacobian(v1: V, v2: V, v3: V) -> f64 {
    dot(v2, cross(v1, v3))
}

/// The sum of eleven tets through the centres of the three quad faces, so that
/// neighbouring wedges split a shared twisted face the same way.
#[inline]
pub fn volume(p: &[V]) -> f64 {
    let c0 = centroid([p[0], p[1], p[3], p[4]]);
    let c1 = centroid([p[1], p[2], p[4], p[5]]);
    let c2 = centroid([p[2], p[0], p[3], p[5]]);
    let tets = [
        [p[0], p[3], c0, c2],
        [p[1], p[4], c1, c0],
        [p[2], p[5], c2, c1],
        [c0, c2, c1, p[0]],
        [p[1], c0, c1, p[0]],
        [p[2], p[1], c1, p[0]],
        [p[2], c1, c2, p[0]],
        [c0, c1, c2, p[3]],
        [p[5], c2, c1, p[3]],
        [p[4], p[5], c1, p[3]],
        [p[4], c1, c0, p[3]],
    ];
    tets.iter().map(|t| tet::volume(t)).sum()
}

#[inline]
pub fn edge_ratio(p: &[V]) -> f64 {
    let pairs = [
        (1, 0),
        (2, 1),
        (0, 2),
        (4, 3),
        (5, 4),
        (3, 5),
        (3, 0),
        (4, 1),
        (5, 2),
    ];
    let l = each(pairs, |(a, b)| len2(sub(p[a], p[b])));
    let (mut hi, mut lo) = (l[0], l[0]);
    for x in &l[1..] {
        if hi <= *x {
            hi = *x;
        }
        if *x <= lo {
            lo = *x;
        }
    }
    let r = (hi / lo).sqrt();
    if r.is_nan() {
        return VERDICT_DBL_MAX;
    }
    if r < 1.0 {
        return 1.0;
    }
    r.min(VERDICT_DBL_MAX)
}

/// Each corner and its three neighbours in right-handed order: the corner tets.
pub(crate) const CORNER_TETS: [[usize; 4]; 6] = [
    [0, 1, 2, 3],
    [1, 2, 0, 4],
    [2, 0, 1, 5],
    [3, 5, 4, 0],
    [4, 3, 5, 1],
    [5, 4, 3, 2],
];

/// The tet aspect Frobenius of the six corner tets.
#[inline(always)]
fn aspects(p: &[V]) -> [f64; 6] {
    each(CORNER_TETS, |t| tet::aspect_frobenius(&each(t, |k| p[k])))
}

/// Verdict's normalisation: the right unit wedge's corner-tet aspect.
const UNIT_WEDGE_ASPECT: f64 = 1.16477;

#[inline]
pub fn max_aspect_frobenius(p: &[V]) -> f64 {
    let a = aspects(p);
    let m = a[0].max(a[1].max(a[2].max(a[3].max(a[4].max(a[5])))));
    if m >= VERDICT_DBL_MAX {
        return VERDICT_DBL_MAX;
    }
    (m / UNIT_WEDGE_ASPECT).max(1.0)
}

#[inline]
pub fn mean_aspect_frobenius(p: &[V]) -> f64 {
    let s: f64 = aspects(p).iter().sum();
    if s >= VERDICT_DBL_MAX {
        return VERDICT_DBL_MAX;
    }
    (s / (6.0 * UNIT_WEDGE_ASPECT)).max(1.0)
}

#[inline]
pub fn condition(p: &[V]) -> f64 {
    max_aspect_frobenius(p)
}

#[inline]
pub fn jacobian(p: &[V]) -> f64 {
    let mut m = f64::NAN;
    for (i, c) in CORNERS.iter().enumerate() {
        let (a, b, d) = corner(p, *c);
        let j = corner_jacobian(a, b, d);
        m = if i == 0 { j } else { j.min(m) };
    }
    clamp(m)
}

/// `min J * V_master / V / 0.866025`, Verdict's rounded constants kept.
#[inline]
pub fn distortion(p: &[V]) -> f64 {
    let j = jacobian(p);
    let v = volume(p);
    let mut d = VERDICT_DBL_MAX;
    if v.abs() > 0.0 {
        d = j * 0.433013 / v / 0.866025;
    }
    if d.is_nan() {
        return VERDICT_DBL_MAX;
    }
    d.clamp(-VERDICT_DBL_MAX, VERDICT_DBL_MAX)
}

#[inline]
pub fn max_stretch(p: &[V]) -> f64 {
    let faces = [[0, 1, 4, 3], [1, 2, 5, 4], [2, 0, 3, 5]];
    let s = each(faces, |f| quad::stretch(&each(f, |k| p[k])));
    clamp(s[0].max(s[1].max(s[2])))
}

#[inline]
pub fn scaled_jacobian(p: &[V]) -> f64 {
    let mut m = f64::NAN;
    for (i, c) in CORNERS.iter().enumerate() {
        let (a, b, d) = corner(p, *c);
        let lengths = (len2(a) * len2(b) * len2(d)).sqrt();
        let v = corner_jacobian(a, b, d) / lengths;
        m = if i == 0 { v } else { v.min(m) };
    }
    clamp(m * 2.0 / 3f64.sqrt())
}

#[inline]
pub fn shape(p: &[V]) -> f64 {
    let mut least = 1f64;
    for c in CORNERS {
        let (a, b, d) = corner(p, c);
        let j = corner_jacobian(a, b, d);
        if j <= VERDICT_DBL_MIN {
            return 0.0;
        }
        let norm = j * 2.0 / 3f64.sqrt();
        let s = 3.0 * norm.cbrt().powi(2) / (len2(a) + len2(b) + len2(d));
        least = s.min(least);
    }
    if least < VERDICT_DBL_MIN {
        return 0.0;
    }
    least
}

#[inline]
pub fn equiangle_skew(p: &[V]) -> f64 {
    let mut s = tri::equiangle_skew(&[p[0], p[1], p[2]]);
    s = ternary_max(s, tri::equiangle_skew(&[p[3], p[4], p[5]]));
    for f in [[0, 1, 4, 3], [1, 2, 5, 4], [2, 0, 3, 5]] {
        s = ternary_max(s, quad::equiangle_skew(&each(f, |k| p[k])));
    }
    s
}

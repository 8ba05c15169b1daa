//! Pyramid measures (Verdict's `pyramid_*`), for the corner nodes `p[0..5]`: the
//! base quad 0-3 and the apex 4. Verdict measures a pyramid through the four tets
//! 0124, 0234, 0134 and 1234 and its five faces.

use crate::geom::*;
use crate::{quad, tet, tri};

const TETS: [[usize; 4]; 4] = [[0, 1, 2, 4], [0, 2, 3, 4], [0, 1, 3, 4], [1, 2, 3, 4]];

#[inline(always)]
fn tets(p: &[V]) -> [[V; 4]; 4] {
    each(TETS, |t| each(t, |k| p[k]))
}

/// The sum of the four tets from the base centroid to each base edge and the apex.
#[inline]
pub fn volume(p: &[V]) -> f64 {
    let c = scale(0.25, add(add(p[0], p[1]), add(p[2], p[3])));
    (0..4)
        .map(|i| tet::volume(&[p[i], p[(i + 1) % 4], c, p[4]]))
        .sum()
}

#[inline]
pub fn jacobian(p: &[V]) -> f64 {
    let j = each(tets(p), |t| tet::jacobian(&t));
    ternary_min(ternary_min(j[0], j[1]), ternary_min(j[2], j[3]))
}

/// The least tet scaled Jacobian times sqrt(2) (so the ideal pyramid gives 1),
/// folded back below 1, and 0 when any tet is inverted.
#[inline]
pub fn scaled_jacobian(p: &[V]) -> f64 {
    let s = each(tets(p), |t| tet::scaled_jacobian(&t));
    let least = s[0].min(s[1].min(s[2].min(s[3])));
    if least <= 0.0 {
        return 0.0;
    }
    let v = least * 2.0 / 2f64.sqrt();
    if v < 1.0 {
        v
    } else {
        1.0 - (v - 1.0)
    }
}

#[inline(always)]
fn faces(p: &[V]) -> ([V; 4], [[V; 3]; 4]) {
    (
        [p[0], p[1], p[2], p[3]],
        [
            [p[0], p[1], p[4]],
            [p[1], p[2], p[4]],
            [p[2], p[3], p[4]],
            [p[3], p[0], p[4]],
        ],
    )
}

#[inline]
pub fn equiangle_skew(p: &[V]) -> f64 {
    let (base, sides) = faces(p);
    let mut s = quad::equiangle_skew(&base);
    for t in sides {
        s = ternary_max(s, tri::equiangle_skew(&t));
    }
    s
}

/// The base's quad shape times the apex's lean (cosine to the base normal) times
/// how its height compares with the longest edge over sqrt(2).
#[inline]
pub fn shape(p: &[V]) -> f64 {
    let (base, _) = faces(p);
    let s1 = quad::shape(&base);
    if s1 == 0.0 {
        return 0.0;
    }
    let centre = scale(0.25, add(add(p[0], p[1]), add(p[2], p[3])));
    let normal = cross(sub(p[1], p[0]), sub(p[3], p[0]));
    let pq = sub(p[4], centre);
    let height = dot(pq, normal) / len(normal);
    let cos = height / len(pq);
    if height <= 0.0 || cos <= 0.0 {
        return 0.0;
    }
    // Verdict starts its maximum from the shorter of the first two edges.
    let e = each(
        [
            sub(p[1], p[0]),
            sub(p[2], p[1]),
            sub(p[3], p[2]),
            sub(p[0], p[3]),
            sub(p[4], p[0]),
            sub(p[4], p[1]),
            sub(p[4], p[2]),
            sub(p[4], p[3]),
        ],
        len2,
    );
    let mut longest = e[0].min(e[1]);
    for x in &e[2..] {
        longest = longest.max(*x);
    }
    let longest = longest.sqrt() * (2f64.sqrt() / 2.0);
    let ratio = if height < longest {
        height / longest
    } else {
        longest / height
    };
    s1 * cos * ratio
}

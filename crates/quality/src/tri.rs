//! Triangle measures (Verdict's `tri_*`), for the corner nodes `p[0..3]`.
//!
//! Lengths and areas are measured in 3D, so a triangle's orientation does not change
//! its values; 2D flips are found by `inverted_cells` instead.

use crate::geom::*;

#[inline(always)]
fn sides(p: &[V]) -> [V; 3] {
    [sub(p[1], p[0]), sub(p[2], p[1]), sub(p[0], p[2])]
}

#[inline]
pub fn edge_ratio(p: &[V]) -> f64 {
    let s = sides(p);
    let l = each(s, len2);
    let m2 = l[0].min(l[1]).min(l[2]);
    let big = l[0].max(l[1]).max(l[2]);
    if m2 < VERDICT_DBL_MIN {
        return VERDICT_DBL_MAX;
    }
    clamp((big / m2).sqrt())
}

/// `hmax (a + b + c) sqrt(3) / (6 * 2 * area)`: 1 for the equilateral triangle.
#[inline]
pub fn aspect_ratio(p: &[V]) -> f64 {
    let s = sides(p);
    let l = each(s, len);
    let hm = l[0].max(l[1]).max(l[2]);
    let d = len(cross(s[0], s[1]));
    if d < VERDICT_DBL_MIN {
        return VERDICT_DBL_MAX;
    }
    clamp(3f64.sqrt() / 6.0 * hm * (l[0] + l[1] + l[2]) / d)
}

/// Circumradius over twice the inradius.
#[inline]
pub fn radius_ratio(p: &[V]) -> f64 {
    let s = sides(p);
    let l = each(s, len);
    let d = len2(cross(s[0], s[1]));
    if d < VERDICT_DBL_MIN {
        return VERDICT_DBL_MAX;
    }
    clamp(0.25 * l[0] * l[1] * l[2] * (l[0] + l[1] + l[2]) / d)
}

#[inline]
pub fn aspect_frobenius(p: &[V]) -> f64 {
    let s = sides(p);
    let srms = len2(s[0]) + len2(s[1]) + len2(s[2]);
    let area2 = len(cross(s[0], neg(s[2])));
    if area2 == 0.0 {
        return VERDICT_DBL_MAX;
    }
    clamp(srms / (2.0 * 3f64.sqrt() * area2))
}

#[inline]
pub fn area(p: &[V]) -> f64 {
    clamp(0.5 * len(cross(sub(p[1], p[0]), sub(p[2], p[0]))))
}

/// The angle opposite the shortest (`longest == false`) or longest side, in degrees.
#[inline(always)]
fn extreme_angle(p: &[V], longest: bool) -> f64 {
    let s0 = sub(p[1], p[0]);
    let s1 = sub(p[2], p[1]);
    let s2 = sub(p[2], p[0]);
    let l = [len2(s0), len2(s1), len2(s2)];
    if l[0] == 0.0 || l[1] == 0.0 || l[2] == 0.0 {
        return 0.0;
    }
    let better = |a: f64, b: f64| if longest { a > b } else { a < b };
    let mut k = 0;
    if better(l[1], l[0]) {
        k = 1;
    }
    if better(l[2], l[k]) {
        k = 2;
    }
    let a = match k {
        0 => interior_angle(s2, s1),
        1 => interior_angle(s0, s2),
        _ => interior_angle(s0, neg(s1)),
    };
    clamp(a)
}

#[inline]
pub fn min_angle(p: &[V]) -> f64 {
    extreme_angle(p, false)
}

#[inline]
pub fn max_angle(p: &[V]) -> f64 {
    extreme_angle(p, true)
}

#[inline]
pub fn equiangle_skew(p: &[V]) -> f64 {
    let lo = min_angle(p);
    let hi = max_angle(p);
    ternary_max((hi - 60.0) / 120.0, (60.0 - lo) / 60.0)
}

#[inline]
pub fn condition(p: &[V]) -> f64 {
    let v1 = sub(p[1], p[0]);
    let v2 = sub(p[2], p[0]);
    let area2 = len(cross(v1, v2));
    if area2 == 0.0 {
        return VERDICT_DBL_MAX;
    }
    ((dot(v1, v1) + dot(v2, v2) - dot(v1, v2)) / (area2 * 3f64.sqrt())).min(VERDICT_DBL_MAX)
}

#[inline]
pub fn scaled_jacobian(p: &[V]) -> f64 {
    let e0 = sub(p[1], p[0]);
    let e1 = sub(p[2], p[0]);
    let e2 = sub(p[2], p[1]);
    let j = len(cross(sub(e1, e0), sub(e2, e0)));
    let (l0, l1, l2) = (len(e0), len(e1), len(e2));
    let m = (l0 * l1).max((l1 * l2).max(l0 * l2));
    if m < VERDICT_DBL_MIN {
        return 0.0;
    }
    clamp(j * (2.0 / 3f64.sqrt()) / m)
}

#[inline]
pub fn shape(p: &[V]) -> f64 {
    let c = condition(p);
    clamp(if c <= VERDICT_DBL_MIN {
        VERDICT_DBL_MAX
    } else {
        1.0 / c
    })
}

/// `min(s, 1/s)` of `s = (area / average area)^2`.
#[inline]
pub fn reference_size(average_area: f64) -> f64 {
    // The weight matrix is the equilateral triangle scaled to the average area; its
    // determinant is twice that area.
    let m22 = 0.5 * 3f64.sqrt();
    let scale = (2.0 * average_area / m22).sqrt();
    scale * scale * m22
}

/// `detw` is `reference_size(mean area)`.
#[inline]
pub fn relative_size_squared(p: &[V], detw: f64) -> f64 {
    if detw == 0.0 {
        return 0.0;
    }
    let deta = len(cross(sub(p[0], p[1]), sub(p[0], p[2])));
    if deta == 0.0 {
        return 0.0;
    }
    let s = (deta / detw).powi(2);
    clamp(s.min(1.0 / s))
}

#[inline]
pub fn shape_and_size(p: &[V], reference: f64) -> f64 {
    clamp(relative_size_squared(p, reference) * shape(p))
}

/// Linear triangles are their own parent element: distortion 1.
#[inline]
pub fn distortion(_p: &[V]) -> f64 {
    1.0
}

#[inline(always)]
fn inradius(a: V, b: V, c: V) -> f64 {
    let s = [sub(b, a), sub(c, b), sub(a, c)];
    let sp = (len(s[0]) + len(s[1]) + len(s[2])) / 2.0;
    len(cross(s[1], s[0])) / 2.0 / sp
}

/// Verdict's tri6 definition applied to the triangle with straight mid-edge nodes:
/// 4 x (least inradius of the four sub-triangles) / circumradius, 1 when equilateral.
#[inline]
pub fn normalized_inradius(p: &[V]) -> f64 {
    let m = [
        scale(0.5, add(p[0], p[1])),
        scale(0.5, add(p[1], p[2])),
        scale(0.5, add(p[2], p[0])),
    ];
    let subs = [
        (p[0], m[0], m[2]),
        (m[0], p[1], m[1]),
        (m[2], m[1], p[2]),
        (m[0], m[1], m[2]),
    ];
    let mut least = VERDICT_DBL_MAX;
    for (a, b, c) in subs {
        let r = inradius(a, b, c);
        if r < least {
            least = r;
        }
    }
    let s = sides(p);
    let l = each(s, len);
    let sp = (l[0] + l[1] + l[2]) / 2.0;
    let ir = len(cross(s[1], s[0])) / 2.0 / sp;
    let outer = (l[0] * l[1] * l[2]) / (4.0 * ir * sp);
    fix_range(4.0 * least / outer)
}

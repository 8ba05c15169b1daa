//! Quadrilateral measures (Verdict's `quad_*`), for the corner nodes `p[0..4]`.
//!
//! Corner "areas" are the corner normals `e_(i-1) x e_i` projected on the unit normal
//! at the centre (the cross product of the two principal axes), so they are signed:
//! a non-convex or folded quad has a negative one. A quad whose last two nodes
//! coincide is treated as the triangle of its first three, as Verdict does.

use crate::geom::*;
use crate::tri;

#[inline(always)]
fn edges(p: &[V]) -> [V; 4] {
    [
        sub(p[1], p[0]),
        sub(p[2], p[1]),
        sub(p[3], p[2]),
        sub(p[0], p[3]),
    ]
}

#[inline(always)]
fn collapsed(p: &[V]) -> bool {
    p[3] == p[2]
}

#[inline]
pub(crate) fn signed_corner_areas(p: &[V]) -> [f64; 4] {
    let e = edges(p);
    let normals = [
        cross(e[3], e[0]),
        cross(e[0], e[1]),
        cross(e[1], e[2]),
        cross(e[2], e[3]),
    ];
    let n = normalized(cross(sub(e[0], e[2]), sub(e[1], e[3])));
    each(normals, |c| dot(n, c))
}

/// The unit normal Verdict uses to sign distortion: the mean of two corner normals
/// that agree in sense.
#[inline(always)]
fn face_normal(p: &[V]) -> V {
    let n0 = normalized(cross(sub(p[1], p[0]), sub(p[3], p[0])));
    let n2 = normalized(cross(sub(p[3], p[2]), sub(p[1], p[2])));
    if dot(n0, n2) > 0.0 {
        return scale(0.5, add(n0, n2));
    }
    let n1 = normalized(cross(sub(p[2], p[1]), sub(p[0], p[1])));
    if dot(n0, n1) > 0.0 {
        scale(0.5, add(n0, n1))
    } else {
        scale(0.5, add(n2, n1))
    }
}

/// The least and greatest interior angles (radians) from the edge directions,
/// `None` when an edge has no length. As Verdict's `fmin`/`fmax` over the four
/// `acos` do, a cosine off [-1, 1] (NaN angle) is passed over; since `acos` is
/// decreasing, the extremes are the `acos` of the extreme cosines (two calls, not four).
#[inline(always)]
fn corner_angles(p: &[V]) -> Option<(f64, f64)> {
    let e = edges(p);
    let l = each(e, len);
    if l.iter().any(|x| *x <= VERDICT_DBL_MIN) {
        return None;
    }
    let (mut big, mut small, mut any) = (f64::NEG_INFINITY, f64::INFINITY, false);
    for i in 0..4 {
        let j = (i + 1) % 4;
        let c = -dot(e[i], e[j]) / (l[i] * l[j]);
        if (-1.0..=1.0).contains(&c) {
            big = big.max(c);
            small = small.min(c);
            any = true;
        }
    }
    Some(if any {
        (big.acos(), small.acos())
    } else {
        (360.0, 0.0)
    })
}

/// The least and greatest interior angles in degrees; the greatest is taken as
/// reflex when a corner area is negative.
#[inline]
pub(crate) fn min_max_angles(p: &[V]) -> (f64, f64) {
    if collapsed(p) {
        return (tri::min_angle(p), tri::max_angle(p));
    }
    let Some((lo, hi)) = corner_angles(p) else {
        return (360.0, 0.0);
    };
    let lo = lo.to_degrees();
    let mut hi = hi.to_degrees();
    if signed_corner_areas(p).iter().any(|x| *x < 0.0) {
        hi = 360.0 - hi;
    }
    (lo.max(-VERDICT_DBL_MAX), hi.max(-VERDICT_DBL_MAX))
}

#[inline]
pub fn min_angle(p: &[V]) -> f64 {
    if collapsed(p) {
        return tri::min_angle(p);
    }
    let Some((lo, _)) = corner_angles(p) else {
        return 360.0;
    };
    clamp(lo.to_degrees())
}

#[inline]
pub fn max_angle(p: &[V]) -> f64 {
    if collapsed(p) {
        return tri::max_angle(p);
    }
    let Some((_, hi)) = corner_angles(p) else {
        return 0.0;
    };
    let mut hi = hi.to_degrees();
    if signed_corner_areas(p).iter().any(|x| *x < 0.0) {
        hi = 360.0 - hi;
    }
    clamp(hi)
}

#[inline]
pub fn equiangle_skew(p: &[V]) -> f64 {
    let (lo, hi) = min_max_angles(p);
    ternary_max((hi - 90.0) / 90.0, (90.0 - lo) / 90.0)
}

#[inline]
pub fn edge_ratio(p: &[V]) -> f64 {
    let l = each(edges(p), len2);
    let m2 = l[0].min(l[1]).min(l[2].min(l[3]));
    let big = l[0].max(l[1]).max(l[2].max(l[3]));
    if m2 < VERDICT_DBL_MIN {
        return VERDICT_DBL_MAX;
    }
    clamp((big / m2).sqrt())
}

#[inline(always)]
fn principal_axes(p: &[V]) -> [V; 2] {
    [
        sub(add(p[1], p[2]), add(p[0], p[3])),
        sub(add(p[2], p[3]), add(p[0], p[1])),
    ]
}

#[inline]
pub fn max_edge_ratio(p: &[V]) -> f64 {
    let [a, b] = principal_axes(p);
    let (l1, l2) = (len(a), len(b));
    if l1 < VERDICT_DBL_MIN || l2 < VERDICT_DBL_MIN {
        return VERDICT_DBL_MAX;
    }
    clamp((l1 / l2).max(l2 / l1))
}

#[inline]
pub fn aspect_ratio(p: &[V]) -> f64 {
    let l = each(edges(p), len);
    let hm = l[0].max(l[1]).max(l[2].max(l[3]));
    let a = signed_corner_areas(p);
    clamp(hm * (l[0] + l[1] + l[2] + l[3]) / (a[0] + a[1] + a[2] + a[3]))
}

#[inline]
pub fn radius_ratio(p: &[V]) -> f64 {
    let e = edges(p);
    let l = each(e, len2);
    let m2 = len2(sub(p[2], p[0]));
    let n2 = len2(sub(p[3], p[1]));
    let h2 = l[0].max(l[1]).max(l[2].max(l[3])).max(m2.max(n2));
    let c = [
        len(cross(e[3], e[0])),
        len(cross(e[0], e[1])),
        len(cross(e[1], e[2])),
        len(cross(e[2], e[3])),
    ];
    let t0 = ternary_min(ternary_min(c[0], c[1]), ternary_min(c[2], c[3]));
    if t0 < VERDICT_DBL_MIN {
        return VERDICT_DBL_MAX;
    }
    clamp(1.0 / (2.0 * 2f64.sqrt()) * ((l[0] + l[1] + l[2] + l[3]) * h2).sqrt() / t0)
}

/// The corner Frobenius aspects `(|e_i|^2 + |e_j|^2) / |e_i x e_j|` (right isosceles
/// reference), `None` when a corner is degenerate.
#[inline(always)]
fn corner_frobenius(p: &[V]) -> Option<[f64; 4]> {
    let e = edges(p);
    let l = each(e, len2);
    let c = [
        len(cross(e[0], e[1])),
        len(cross(e[1], e[2])),
        len(cross(e[2], e[3])),
        len(cross(e[3], e[0])),
    ];
    if c.iter().any(|x| *x < VERDICT_DBL_MIN) {
        return None;
    }
    Some([
        (l[0] + l[1]) / c[0],
        (l[1] + l[2]) / c[1],
        (l[2] + l[3]) / c[2],
        (l[3] + l[0]) / c[3],
    ])
}

#[inline]
pub fn med_aspect_frobenius(p: &[V]) -> f64 {
    match corner_frobenius(p) {
        Some(q) => clamp(0.125 * (q[0] + q[1] + q[2] + q[3])),
        None => VERDICT_DBL_MAX,
    }
}

#[inline]
pub fn max_aspect_frobenius(p: &[V]) -> f64 {
    match corner_frobenius(p) {
        Some(q) => clamp(0.5 * q.iter().fold(q[0], |m, x| ternary_max(m, *x))),
        None => VERDICT_DBL_MAX,
    }
}

#[inline]
pub fn skew(p: &[V]) -> f64 {
    let [mut a, mut b] = principal_axes(p);
    if normalize(&mut a) < VERDICT_DBL_MIN || normalize(&mut b) < VERDICT_DBL_MIN {
        return 0.0;
    }
    dot(a, b).abs().min(VERDICT_DBL_MAX)
}

#[inline]
pub fn taper(p: &[V]) -> f64 {
    let [a, b] = principal_axes(p);
    let cross_derivative = sub(add(p[0], p[2]), add(p[1], p[3]));
    let m = len(a).min(len(b));
    if m < VERDICT_DBL_MIN {
        return VERDICT_DBL_MAX;
    }
    (len(cross_derivative) / m).min(VERDICT_DBL_MAX)
}

#[inline]
pub fn warpage(p: &[V]) -> f64 {
    let e = edges(p);
    let mut n = [
        cross(e[3], e[0]),
        cross(e[0], e[1]),
        cross(e[1], e[2]),
        cross(e[2], e[3]),
    ];
    for c in n.iter_mut() {
        if normalize(c) < VERDICT_DBL_MIN {
            return VERDICT_DBL_MIN;
        }
    }
    let w = dot(n[0], n[2]).min(dot(n[1], n[3]));
    clamp(w * w * w)
}

#[inline]
pub fn area(p: &[V]) -> f64 {
    let a = signed_corner_areas(p);
    clamp(0.25 * (a[0] + a[1] + a[2] + a[3]))
}

#[inline]
pub fn stretch(p: &[V]) -> f64 {
    let l = each(edges(p), len2);
    let diag = len2(sub(p[2], p[0])).max(len2(sub(p[3], p[1])));
    if diag < VERDICT_DBL_MIN {
        return VERDICT_DBL_MAX;
    }
    let shortest = l[0].min(l[1]).min(l[2].min(l[3]));
    (2f64.sqrt() * (shortest / diag).sqrt()).min(VERDICT_DBL_MAX)
}

#[inline]
pub fn oddy(p: &[V]) -> f64 {
    let mut worst = 0f64;
    for i in 0..4 {
        let first = sub(p[i], p[(i + 1) % 4]);
        let second = sub(p[i], p[(i + 3) % 4]);
        let (g11, g12, g22) = (dot(first, first), dot(first, second), dot(second, second));
        let g = g11 * g22 - g12 * g12;
        let cur = if g < VERDICT_DBL_MIN {
            VERDICT_DBL_MAX
        } else {
            ((g11 - g22) * (g11 - g22) + 4.0 * g12 * g12) / 2.0 / g
        };
        worst = worst.max(cur);
    }
    clamp(worst)
}

#[inline]
pub fn condition(p: &[V]) -> f64 {
    if collapsed(p) {
        return tri::condition(p);
    }
    let a = signed_corner_areas(p);
    let mut worst = 0f64;
    for i in 0..4 {
        let xxi = sub(p[i], p[(i + 1) % 4]);
        let xet = sub(p[i], p[(i + 3) % 4]);
        let c = if a[i] < VERDICT_DBL_MIN {
            VERDICT_DBL_MAX
        } else {
            (dot(xxi, xxi) + dot(xet, xet)) / a[i]
        };
        worst = worst.max(c);
    }
    if worst >= VERDICT_DBL_MAX {
        return VERDICT_DBL_MAX;
    }
    worst / 2.0
}

#[inline]
pub fn jacobian(p: &[V]) -> f64 {
    if collapsed(p) {
        return tri::area(p) * 2.0;
    }
    let a = signed_corner_areas(p);
    clamp(a[0].min(a[1]).min(a[2].min(a[3])))
}

#[inline]
pub fn scaled_jacobian(p: &[V]) -> f64 {
    if collapsed(p) {
        return tri::scaled_jacobian(p);
    }
    let a = signed_corner_areas(p);
    let l = each(edges(p), len);
    if l.iter().any(|x| *x < VERDICT_DBL_MIN) {
        return 0.0;
    }
    let s = (a[0] / (l[0] * l[3]))
        .min(a[1] / (l[1] * l[0]))
        .min(a[2] / (l[2] * l[1]))
        .min(a[3] / (l[3] * l[2]))
        .min(VERDICT_DBL_MAX);
    clamp(s)
}

#[inline]
pub fn shear(p: &[V]) -> f64 {
    let s = scaled_jacobian(p);
    if s <= VERDICT_DBL_MIN {
        0.0
    } else {
        s.min(VERDICT_DBL_MAX)
    }
}

#[inline]
pub fn shape(p: &[V]) -> f64 {
    let a = signed_corner_areas(p);
    let l = each(edges(p), len2);
    if l.iter().any(|x| *x <= VERDICT_DBL_MIN) {
        return 0.0;
    }
    let mut s = (a[0] / (l[0] + l[3]))
        .min(a[1] / (l[1] + l[0]))
        .min(a[2] / (l[2] + l[1]))
        .min(a[3] / (l[3] + l[2]))
        .min(VERDICT_DBL_MAX);
    s *= 2.0;
    if s < VERDICT_DBL_MIN {
        s = 0.0;
    }
    clamp(s)
}

#[inline]
pub fn relative_size_squared(p: &[V], average_area: f64) -> f64 {
    let a = area(p);
    let mut rel = 0.0;
    if average_area > VERDICT_DBL_MIN {
        let w = a / average_area;
        if w > VERDICT_DBL_MIN {
            rel = w.min(1.0 / w);
            rel *= rel;
        }
    }
    clamp(rel)
}

#[inline]
pub fn shape_and_size(p: &[V], average_area: f64) -> f64 {
    clamp(shape(p) * relative_size_squared(p, average_area))
}

#[inline]
pub fn shear_and_size(p: &[V], average_area: f64) -> f64 {
    clamp(shear(p) * relative_size_squared(p, average_area))
}

const NODE_XI: [[f64; 2]; 4] = [[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]];

/// Bilinear shape functions and their derivatives at `(s, t)`.
#[inline(always)]
fn bilinear(s: f64, t: f64) -> ([f64; 4], [f64; 4], [f64; 4]) {
    let mut n = [0.0; 4];
    let mut ds = [0.0; 4];
    let mut dt = [0.0; 4];
    for (k, [si, ti]) in NODE_XI.iter().enumerate() {
        n[k] = 0.25 * (1.0 + si * s) * (1.0 + ti * t);
        ds[k] = 0.25 * si * (1.0 + ti * t);
        dt[k] = 0.25 * ti * (1.0 + si * s);
    }
    (n, ds, dt)
}

/// `(min |J| / area) x parent area` over the 2x2 Gauss points and the nodes, with
/// Verdict's thin-shell treatment of warped quads (a thickness of 0.001 sqrt(area)
/// along the nodal normals, sampled at +-1/sqrt(3) through it).
#[inline]
pub fn distortion(p: &[V]) -> f64 {
    let normal = face_normal(p);
    if collapsed(p) {
        let mut d = VERDICT_DBL_MAX;
        let mut c = [0.0; 3];
        for i in 0..3 {
            let first = sub(p[i], p[(i + 1) % 3]);
            let second = sub(p[i], p[(i + 2) % 3]);
            c = cross(first, second);
            let sign = if dot(normal, c) > 0.0 { 1.0 } else { -1.0 };
            d = d.min(sign * len(c));
        }
        return d / (len(c) / 2.0);
    }
    let g = 1.0 / 3f64.sqrt();
    let gauss = each([[-g, -g], [g, -g], [-g, g], [g, g]], |[s, t]| {
        bilinear(s, t)
    });
    let nodal = each(NODE_XI, |[s, t]| bilinear(s, t));
    let derivatives = |ds: &[f64; 4], dt: &[f64; 4], shift: &dyn Fn(usize) -> V| {
        let mut a = [0.0; 3];
        let mut b = [0.0; 3];
        for j in 0..4 {
            let x = add(p[j], shift(j));
            a = add(a, scale(ds[j], x));
            b = add(b, scale(dt[j], x));
        }
        (a, b)
    };
    let mut area = 0.0;
    for (_, ds, dt) in &gauss {
        let (a, b) = derivatives(ds, dt, &|_| [0.0; 3]);
        area += len(cross(a, b));
    }
    let node_normals: [V; 4] = std::array::from_fn(|k| {
        let (_, ds, dt) = &nodal[k];
        let (a, b) = derivatives(ds, dt, &|_| [0.0; 3]);
        normalized(cross(a, b))
    });
    let flat = node_normals
        .iter()
        .all(|n| dot(node_normals[0], *n).abs() >= 0.99);
    let thickness = 0.001 * area.sqrt();
    let mut zl: f64 = if flat { 0.0 } else { 0.577_350_269_189_6 };
    let layers = if flat { 1 } else { 2 };
    let mut d = VERDICT_DBL_MAX;
    for (n, ds, dt) in &gauss {
        for _ in 0..layers {
            zl = -zl;
            let tz = zl * thickness / 2.0;
            let (a, b) = derivatives(ds, dt, &|j| scale(tz, node_normals[j]));
            let mut c = [0.0; 3];
            for j in 0..4 {
                c = add(c, scale(n[j] * thickness / 2.0, node_normals[j]));
            }
            d = d.min(dot(c, cross(a, b)));
        }
    }
    for (k, (_, ds, dt)) in nodal.iter().enumerate() {
        let mut normal_at = [0.0; 3];
        for _ in 0..layers {
            zl = -zl;
            let tz = zl * thickness / 2.0;
            let (a, b) = derivatives(ds, dt, &|_| scale(tz, node_normals[k]));
            normal_at = cross(a, b);
        }
        let c = scale(thickness / 2.0, node_normals[k]);
        let sign = if dot(normal, normal_at) > 0.0 {
            1.0
        } else {
            -1.0
        };
        d = d.min(sign * dot(c, normal_at));
    }
    if area * thickness != 0.0 {
        d * 8.0 / (area * thickness)
    } else {
        d * 8.0
    }
}

//! Hexahedron measures (Verdict's `hex_*`), for the corner nodes `p[0..8]`: bottom
//! face 0-1-2-3, top face 4-5-6-7 above it.
//!
//! The corner Jacobians are taken on the three edges leaving each corner in
//! right-handed order; the centre's "principal axes" are the differences of the
//! opposite faces' node sums (Taylor and Flanagan's e, f, g).

use crate::geom::*;
use crate::quad;

/// Each corner and its three neighbours, right-handed.
pub(crate) const CORNERS: [[usize; 4]; 8] = [
    [0, 1, 3, 4],
    [1, 2, 0, 5],
    [2, 3, 1, 6],
    [3, 0, 2, 7],
    [4, 7, 5, 0],
    [5, 4, 6, 1],
    [6, 5, 7, 2],
    [7, 6, 4, 3],
];

#[inline(always)]
fn corner(p: &[V], c: [usize; 4]) -> (V, V, V) {
    let o = p[c[0]];
    (sub(p[c[1]], o), sub(p[c[2]], o), sub(p[c[3]], o))
}

/// The corner frames, computed as they are used (a materialised array of 24
/// vectors cost a round trip through the stack per cell).
#[inline(always)]
fn corners(p: &[V]) -> impl Iterator<Item = (V, V, V)> + Clone + '_ {
    CORNERS.iter().map(move |c| corner(p, *c))
}

#[inline(always)]
fn signed_sum(p: &[V], plus: [usize; 4], minus: [usize; 4]) -> V {
    let mut s = [0.0; 3];
    for k in plus {
        s = add(s, p[k]);
    }
    for k in minus {
        s = sub(s, p[k]);
    }
    s
}

/// The principal axes at the centre.
#[inline(always)]
fn axes(p: &[V]) -> [V; 3] {
    [
        signed_sum(p, [1, 2, 5, 6], [0, 3, 4, 7]),
        signed_sum(p, [2, 3, 6, 7], [0, 1, 4, 5]),
        signed_sum(p, [4, 5, 6, 7], [0, 1, 2, 3]),
    ]
}

/// The cross derivatives at the centre (12, 13, 23).
#[inline(always)]
fn cross_derivatives(p: &[V]) -> [V; 3] {
    [
        signed_sum(p, [0, 2, 4, 6], [1, 3, 5, 7]),
        signed_sum(p, [0, 3, 5, 6], [1, 2, 4, 7]),
        signed_sum(p, [0, 1, 6, 7], [2, 3, 4, 5]),
    ]
}

#[inline(always)]
fn edge_len2(p: &[V]) -> [f64; 12] {
    let edges = meshmorph_core::surface::cell_edges(meshmorph_core::CellType::Hexahedron);
    std::array::from_fn(|i| {
        let [a, b] = edges[i];
        len2(sub(p[b], p[a]))
    })
}

/// As Verdict computes it: the shortest of all twelve edges against the longest of
/// the first six (its `M2` is recomputed over edges 0-5 only).
#[inline]
pub fn edge_ratio(p: &[V]) -> f64 {
    let l = edge_len2(p);
    let m2 = l.iter().fold(l[0], |m, x| m.min(*x));
    if m2 < VERDICT_DBL_MIN {
        return VERDICT_DBL_MAX;
    }
    let big = l[..6].iter().fold(l[0], |m, x| m.max(*x));
    clamp((big / m2).sqrt())
}

#[inline]
pub fn max_edge_ratio(p: &[V]) -> f64 {
    let m = each(axes(p), len);
    let r = |a: f64, b: f64| safe_ratio(a.max(b), a.min(b));
    clamp(r(m[0], m[1]).max(r(m[0], m[2]).max(r(m[1], m[2]))))
}

#[inline]
pub fn skew(p: &[V]) -> f64 {
    let mut a = axes(p);
    for x in a.iter_mut() {
        if normalize(x) <= VERDICT_DBL_MIN {
            return VERDICT_DBL_MAX;
        }
    }
    let s1 = dot(a[0], a[1]).abs();
    let s2 = dot(a[0], a[2]).abs();
    let s3 = dot(a[1], a[2]).abs();
    clamp(s1.max(s2.max(s3)))
}

#[inline]
pub fn taper(p: &[V]) -> f64 {
    let a = each(axes(p), len);
    let c = each(cross_derivatives(p), len);
    let t1 = safe_ratio(c[0], a[0].min(a[1])).abs();
    let t2 = safe_ratio(c[1], a[0].min(a[2])).abs();
    let t3 = safe_ratio(c[2], a[1].min(a[2])).abs();
    clamp(t1.max(t2.max(t3)))
}

/// Twenty-four tets from the centre to each face's centre and edges.
#[inline]
pub fn volume(p: &[V]) -> f64 {
    const FACES: [[usize; 4]; 6] = [
        [0, 1, 5, 4],
        [1, 2, 6, 5],
        [2, 3, 7, 6],
        [3, 0, 4, 7],
        [3, 2, 1, 0],
        [4, 5, 6, 7],
    ];
    let mut hc = [0.0; 3];
    for q in &p[..8] {
        hc = add(hc, *q);
    }
    let hc = scale(0.125, hc);
    let mut v = 0.0;
    for f in FACES {
        let fc = scale(0.25, add(add(p[f[0]], p[f[1]]), add(p[f[2]], p[f[3]])));
        let s4 = sub(hc, fc);
        let s = each(f, |k| sub(hc, p[k]));
        for j in 0..3 {
            v += dot(s4, cross(s[j + 1], s[j])) / 6.0;
        }
        v += dot(s4, cross(s[0], s[3])) / 6.0;
    }
    clamp(v)
}

const DIAGONALS: [(usize, usize); 4] = [(6, 0), (4, 2), (7, 1), (5, 3)];

#[inline(always)]
fn diagonal_lengths(p: &[V]) -> [f64; 4] {
    each(DIAGONALS, |(a, b)| len(sub(p[a], p[b])))
}

#[inline]
pub fn stretch(p: &[V]) -> f64 {
    let l = each(edge_len2(p), f64::sqrt);
    let shortest = l[1..].iter().fold(l[0], |m, x| m.min(*x));
    let d = diagonal_lengths(p);
    let longest = d[1..].iter().fold(d[0], |m, x| m.max(*x));
    clamp(3f64.sqrt() * safe_ratio(shortest, longest))
}

#[inline]
pub fn diagonal(p: &[V]) -> f64 {
    let d = diagonal_lengths(p);
    let lo = d[1..].iter().fold(d[0], |m, x| m.min(*x));
    let hi = d[1..].iter().fold(d[0], |m, x| m.max(*x));
    clamp(safe_ratio(lo, hi))
}

/// The 2x2x2 Gauss points (or the nodes, `at = NODES`) in the parent cube.
const NODES: [[f64; 3]; 8] = [
    [-1.0, -1.0, -1.0],
    [1.0, -1.0, -1.0],
    [1.0, 1.0, -1.0],
    [-1.0, 1.0, -1.0],
    [-1.0, -1.0, 1.0],
    [1.0, -1.0, 1.0],
    [1.0, 1.0, 1.0],
    [-1.0, 1.0, 1.0],
];

/// The trilinear map's Jacobian determinant at `(r, s, t)` in the parent cube.
#[inline(always)]
fn trilinear_jacobian(x: &[V], r: f64, s: f64, t: f64) -> f64 {
    let mut d = [[0.0; 3]; 3];
    for (k, [ri, si, ti]) in NODES.iter().enumerate() {
        let dr = 0.125 * ri * (1.0 + si * s) * (1.0 + ti * t);
        let ds = 0.125 * si * (1.0 + ri * r) * (1.0 + ti * t);
        let dt = 0.125 * ti * (1.0 + ri * r) * (1.0 + si * s);
        d[0] = add(d[0], scale(dr, x[k]));
        d[1] = add(d[1], scale(ds, x[k]));
        d[2] = add(d[2], scale(dt, x[k]));
    }
    det(d[0], d[1], d[2])
}

#[inline(always)]
fn gauss_points() -> [[f64; 3]; 8] {
    let g = 1.0 / 3f64.sqrt();
    each(NODES, |n| each(n, |c| c * g))
}

/// The trilinear hexahedron's exact volume (2x2x2 Gauss integrates it exactly).
#[inline(always)]
fn trilinear_volume(x: &[V]) -> f64 {
    gauss_points()
        .iter()
        .map(|[r, s, t]| trilinear_jacobian(x, *r, *s, *t))
        .sum()
}

/// Pronto's characteristic length `sqrt(V^2 / (2 |grad V|^2))`, the gradient taken
/// over the 24 nodal coordinates. The trilinear volume is linear in each coordinate
/// direction taken alone, so each partial derivative is the volume with that
/// direction's coordinates replaced by a unit vector.
#[inline]
pub fn dimension(p: &[V]) -> f64 {
    let v = trilinear_volume(p);
    let mut gradient2 = 0.0;
    for axis in 0..3 {
        for node in 0..8 {
            let mut x: [V; 8] = std::array::from_fn(|k| p[k]);
            for (k, q) in x.iter_mut().enumerate() {
                q[axis] = if k == node { 1.0 } else { 0.0 };
            }
            let g = trilinear_volume(&x);
            gradient2 += g * g;
        }
    }
    (0.5 * v * v / gradient2).sqrt()
}

#[inline(always)]
fn oddy_comp(a: V, b: V, c: V) -> f64 {
    let (g11, g12, g13) = (dot(a, a), dot(a, b), dot(a, c));
    let (g22, g23, g33) = (dot(b, b), dot(b, c), dot(c, c));
    let rt_g = det(a, b, c);
    if rt_g > VERDICT_DBL_MIN {
        let norm_g2 =
            g11 * g11 + 2.0 * g12 * g12 + 2.0 * g13 * g13 + g22 * g22 + 2.0 * g23 * g23 + g33 * g33;
        let norm_j2 = g11 + g22 + g33;
        (norm_g2 - norm_j2 * norm_j2 / 3.0) / (rt_g * rt_g.cbrt())
    } else {
        VERDICT_DBL_MAX
    }
}

#[inline]
pub fn oddy(p: &[V]) -> f64 {
    let [a, b, c] = axes(p);
    let mut worst = 0.0;
    let first = oddy_comp(a, b, c);
    if first > worst {
        worst = first;
    }
    for (x, y, z) in corners(p) {
        let o = oddy_comp(x, y, z);
        if o > worst {
            worst = o;
        }
    }
    clamp(worst)
}

#[inline(always)]
fn condition_comp(a: V, b: V, c: V) -> f64 {
    let d = det(a, b, c);
    if d <= VERDICT_DBL_MIN {
        return VERDICT_DBL_MAX;
    }
    let t1 = dot(a, a) + dot(b, b) + dot(c, c);
    let t2 = len2(cross(a, b)) + len2(cross(b, c)) + len2(cross(c, a));
    (t1 * t2).sqrt() / d
}

#[inline]
pub fn med_aspect_frobenius(p: &[V]) -> f64 {
    let s: f64 = corners(p).map(|(a, b, c)| condition_comp(a, b, c)).sum();
    if s >= VERDICT_DBL_MAX {
        return VERDICT_DBL_MAX;
    }
    s / 24.0
}

#[inline]
pub fn max_aspect_frobenius(p: &[V]) -> f64 {
    let (a, b, c) = corner(p, CORNERS[0]);
    let mut m = condition_comp(a, b, c);
    for k in CORNERS[1..].iter() {
        let (a, b, c) = corner(p, *k);
        let x = condition_comp(a, b, c);
        if x > m {
            m = x;
        }
    }
    if m >= VERDICT_DBL_MAX {
        return VERDICT_DBL_MAX;
    }
    m / 3.0
}

#[inline]
pub fn condition(p: &[V]) -> f64 {
    max_aspect_frobenius(p)
}

#[inline]
pub fn jacobian(p: &[V]) -> f64 {
    let [a, b, c] = axes(p);
    let mut j = VERDICT_DBL_MAX;
    let centre = det(a, b, c) / 64.0;
    if centre < j {
        j = centre;
    }
    for (x, y, z) in corners(p) {
        let d = det(x, y, z);
        if d < j {
            j = d;
        }
    }
    clamp(j)
}

/// The least of det / (|x| |y| |z|) over the centre's frame and the eight corners';
/// VERDICT_DBL_MAX when a frame has a zero-length edge.
#[inline]
pub fn scaled_jacobian(p: &[V]) -> f64 {
    scaled_jacobian_and_inverted(p).0
}

/// [`scaled_jacobian`] and whether a corner Jacobian is not positive (the inverted
/// test), from one pass over the corner frames: what the morph's quality summary
/// needs, twice per morph.
#[inline]
pub(crate) fn scaled_jacobian_and_inverted(p: &[V]) -> (f64, bool) {
    let [a, b, c] = axes(p);
    let mut least = VERDICT_DBL_MAX;
    let mut degenerate = false;
    let mut inverted = false;
    let mut frame = |(x, y, z): (V, V, V), corner: bool| {
        let d = det(x, y, z);
        inverted |= corner && d <= 0.0;
        let (l1, l2, l3) = (len2(x), len2(y), len2(z));
        if l1 <= VERDICT_DBL_MIN || l2 <= VERDICT_DBL_MIN || l3 <= VERDICT_DBL_MIN {
            degenerate = true;
        } else {
            least = least.min(d / (l1 * l2 * l3).sqrt());
        }
    };
    frame((a, b, c), false);
    for f in corners(p) {
        frame(f, true);
    }
    let sj = if degenerate {
        VERDICT_DBL_MAX
    } else {
        clamp(least)
    };
    (sj, inverted)
}

/// The eight corner Jacobians (Verdict's `hex_nodal_jacobians`).
#[inline(always)]
fn nodal_jacobians(p: &[V]) -> [f64; 8] {
    let mut j = [0.0; 8];
    for (o, (a, b, c)) in j.iter_mut().zip(corners(p)) {
        *o = det(a, b, c);
    }
    j
}

#[inline]
pub fn nodal_jacobian_ratio(p: &[V]) -> f64 {
    let j = nodal_jacobians(p);
    let lo = j.iter().fold(VERDICT_DBL_MAX, |m, x| m.min(*x));
    let hi = j.iter().fold(-VERDICT_DBL_MAX, |m, x| m.max(*x));
    if hi <= VERDICT_DBL_MIN {
        -VERDICT_DBL_MAX
    } else {
        lo / hi
    }
}

#[inline]
pub fn shear(p: &[V]) -> f64 {
    let mut least = 1f64;
    for (x, y, z) in corners(p) {
        let (l1, l2, l3) = (len2(x), len2(y), len2(z));
        if l1 <= VERDICT_DBL_MIN || l2 <= VERDICT_DBL_MIN || l3 <= VERDICT_DBL_MIN {
            return 0.0;
        }
        let d = det(x, y, z);
        if d < VERDICT_DBL_MIN {
            return 0.0;
        }
        least = (d / (l1 * l2 * l3).sqrt()).min(least);
    }
    if least <= VERDICT_DBL_MIN {
        least = 0.0;
    }
    clamp(least)
}

#[inline]
pub fn shape(p: &[V]) -> f64 {
    let mut least = 1f64;
    for (x, y, z) in corners(p) {
        let d = det(x, y, z);
        if d <= VERDICT_DBL_MIN {
            return 0.0;
        }
        let s = 3.0 * d.cbrt().powi(2) / (dot(x, x) + dot(y, y) + dot(z, z));
        if s < least {
            least = s;
        }
    }
    if least <= VERDICT_DBL_MIN {
        least = 0.0;
    }
    clamp(least)
}

#[inline]
pub fn reference_size(average_volume: f64) -> f64 {
    if average_volume == 0.0 {
        return 0.0;
    }
    let s = average_volume.powf(1.0 / 3.0);
    det([s, 0.0, 0.0], [0.0, s, 0.0], [0.0, 0.0, s])
}

/// `detw` is `reference_size(mean volume)`: the cube of that volume.
#[inline]
pub fn relative_size_squared(p: &[V], detw: f64) -> f64 {
    if detw < VERDICT_DBL_MIN {
        return 0.0;
    }
    let sum: f64 = nodal_jacobians(p).iter().sum();
    let mut size = 0.0;
    if sum > VERDICT_DBL_MIN {
        let tau = sum / (8.0 * detw);
        let tau = tau.min(1.0 / tau);
        size = tau * tau;
    }
    clamp(size)
}

#[inline]
pub fn shape_and_size(p: &[V], reference: f64) -> f64 {
    clamp(relative_size_squared(p, reference) * shape(p))
}

#[inline]
pub fn shear_and_size(p: &[V], reference: f64) -> f64 {
    clamp(relative_size_squared(p, reference) * shear(p))
}

/// `(min |J| / V) x parent volume` over the 2x2x2 Gauss points and the nodes.
#[inline]
pub fn distortion(p: &[V]) -> f64 {
    let mut least = VERDICT_DBL_MAX;
    let mut v = 0.0;
    for [r, s, t] in gauss_points() {
        let j = trilinear_jacobian(p, r, s, t);
        if j < least {
            least = j;
        }
        v += j;
    }
    for [r, s, t] in NODES {
        let j = trilinear_jacobian(p, r, s, t);
        if j < least {
            least = j;
        }
    }
    let mut d = VERDICT_DBL_MAX;
    if v.abs() > 0.0 {
        d = least / v * 8.0;
    }
    if d.is_nan() {
        return VERDICT_DBL_MAX;
    }
    d.clamp(-VERDICT_DBL_MAX, VERDICT_DBL_MAX)
}

#[inline]
pub fn equiangle_skew(p: &[V]) -> f64 {
    const FACES: [[usize; 4]; 6] = [
        [0, 1, 5, 4],
        [1, 2, 6, 5],
        [2, 3, 7, 6],
        [3, 0, 4, 7],
        [4, 5, 6, 7],
        [3, 2, 1, 0],
    ];
    let mut lo = 360f64;
    let mut hi = 0f64;
    for f in FACES {
        let (a, b) = quad::min_max_angles(&each(f, |k| p[k]));
        if a < lo {
            lo = a;
        }
        if b > hi {
            hi = b;
        }
    }
    ternary_max((hi - 90.0) / 90.0, (90.0 - lo) / 90.0)
}

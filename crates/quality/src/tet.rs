//! Tetrahedron measures (Verdict's `tet_*`), for the corner nodes `p[0..4]`.
//!
//! Signed where Verdict signs them (volume, jacobian, scaled jacobian, condition,
//! mean ratio), so an inverted tet reads negative there.

use crate::geom::*;
use crate::tri;

/// The six edges: 01, 12, 20, 03, 13, 23.
#[inline(always)]
fn sides(p: &[V]) -> [V; 6] {
    [
        sub(p[1], p[0]),
        sub(p[2], p[1]),
        sub(p[0], p[2]),
        sub(p[3], p[0]),
        sub(p[3], p[1]),
        sub(p[3], p[2]),
    ]
}

#[inline]
pub fn volume(p: &[V]) -> f64 {
    det(sub(p[3], p[0]), sub(p[1], p[0]), sub(p[2], p[0])) / 6.0
}

#[inline]
pub fn jacobian(p: &[V]) -> f64 {
    let s = sides(p);
    dot(s[3], cross(s[2], s[0]))
}

#[inline]
pub fn edge_ratio(p: &[V]) -> f64 {
    let l = each(sides(p), len2);
    let m2 = l.iter().fold(l[0], |m, x| m.min(*x));
    if m2 < VERDICT_DBL_MIN {
        return VERDICT_DBL_MAX;
    }
    let big = l.iter().fold(l[0], |m, x| m.max(*x));
    fix_range((big / m2).sqrt())
}

#[inline]
pub fn scaled_jacobian(p: &[V]) -> f64 {
    let s = sides(p);
    let j = dot(s[3], cross(s[2], s[0]));
    let l = each(s, len2);
    let products = [
        l[0] * l[2] * l[3],
        l[0] * l[1] * l[4],
        l[1] * l[2] * l[5],
        l[3] * l[4] * l[5],
    ];
    let mut k = 0;
    for i in 1..4 {
        if products[i] > products[k] {
            k = i;
        }
    }
    let mut product = products[k].sqrt();
    if product < j.abs() {
        product = j.abs();
    }
    if product < VERDICT_DBL_MIN {
        return VERDICT_DBL_MAX;
    }
    2f64.sqrt() * j / product
}

/// Circumradius over three times the inradius.
#[inline]
pub fn radius_ratio(p: &[V]) -> f64 {
    let s = sides(p);
    let numerator = add(
        add(
            scale(len2(s[3]), cross(s[2], s[0])),
            scale(len2(s[2]), cross(s[3], s[0])),
        ),
        scale(len2(s[0]), cross(s[3], s[2])),
    );
    let area_sum = (len(cross(s[2], s[0]))
        + len(cross(s[3], s[0]))
        + len(cross(s[4], s[1]))
        + len(cross(s[3], s[2])))
        * 0.5;
    let v = volume(p);
    if v.abs() < VERDICT_DBL_MIN {
        return VERDICT_DBL_MAX;
    }
    fix_range(len(numerator) * area_sum / (108.0 * v * v))
}

#[inline]
pub fn aspect_ratio(p: &[V]) -> f64 {
    let ab = sub(p[1], p[0]);
    let ac = sub(p[2], p[0]);
    let ad = sub(p[3], p[0]);
    let d = det(ab, ac, ad);
    if d.abs() < VERDICT_DBL_MIN {
        return VERDICT_DBL_MAX;
    }
    let bc = sub(p[2], p[1]);
    let bd = sub(p[3], p[1]);
    let cd = sub(p[3], p[2]);
    let hm = each([ab, bc, ac, ad, bd, cd], len2)
        .iter()
        .fold(0f64, |m, x| m.max(*x))
        .sqrt();
    let faces = len(cross(ab, bc)) + len(cross(ab, ad)) + len(cross(ac, ad)) + len(cross(bc, cd));
    fix_range(6f64.sqrt() / 12.0 * hm * faces / d.abs())
}

#[inline]
pub fn aspect_gamma(p: &[V]) -> f64 {
    let v = volume(p).abs();
    if v < VERDICT_DBL_MIN {
        return VERDICT_DBL_MAX;
    }
    let srms = (each(sides(p), len2).iter().sum::<f64>() / 6.0).sqrt();
    srms * srms * srms / (8.485_281_374_238_57 * v)
}

/// The Frobenius condition number of the corner-0 Jacobian against the regular tet.
#[inline]
pub fn aspect_frobenius(p: &[V]) -> f64 {
    let u = sub(p[1], p[0]);
    let v = sub(p[2], p[0]);
    let w = sub(p[3], p[0]);
    let d = det(u, v, w);
    let denominator = 3.0 * (2.0 * d * d).cbrt();
    if denominator < VERDICT_DBL_MIN {
        return VERDICT_DBL_MAX;
    }
    let numerator = 1.5 * (len2(u) + len2(v) + len2(w)) - dot(v, u) - dot(w, u) - dot(w, v);
    fix_range(numerator / denominator)
}

/// The least dihedral angle, in degrees.
#[inline]
pub fn min_angle(p: &[V]) -> f64 {
    let ab = sub(p[1], p[0]);
    let ad = sub(p[3], p[0]);
    let bc = sub(p[2], p[1]);
    let cd = sub(p[3], p[2]);
    let n = [cross(ab, bc), cross(ab, ad), cross(ad, cd), cross(bc, cd)];
    let l = each(n, len);
    let cosine = |i: usize, j: usize| dot(n[i], n[j]) / (l[i] * l[j]);
    const PAIRS: [(usize, usize); 6] = [(0, 1), (0, 2), (0, 3), (1, 2), (1, 3), (2, 3)];
    // acos decreases: with every cosine in [-1, 1] the least angle is the acos of
    // the greatest cosine, one call instead of six.
    let c = each(PAIRS, |(i, j)| cosine(i, j));
    if c.iter().all(|x| (-1.0..=1.0).contains(x)) {
        let big = c.iter().fold(c[0], |m, x| m.max(*x));
        return fix_range(big.acos().to_degrees());
    }
    let angle = |i: usize, j: usize| cosine(i, j).acos();
    let mut a = angle(0, 1);
    for (i, j) in [(0, 2), (0, 3), (1, 2), (1, 3), (2, 3)] {
        a = ternary_min(a, angle(i, j));
    }
    fix_range(a.to_degrees())
}

#[inline]
pub fn collapse_ratio(p: &[V]) -> f64 {
    let e01 = sub(p[1], p[0]);
    let e02 = sub(p[2], p[0]);
    let e03 = sub(p[3], p[0]);
    let e12 = sub(p[2], p[1]);
    let e13 = sub(p[3], p[1]);
    let e23 = sub(p[3], p[2]);
    let l = each([e01, e02, e03, e12, e13, e23], len);
    let longest = |a: usize, b: usize, c: usize| ternary_max(l[c], ternary_max(l[a], l[b]));
    let l012 = longest(4, 0, 1);
    let l031 = longest(0, 2, 3);
    let l023 = longest(2, 1, 5);
    let l132 = longest(4, 3, 5);
    let ratio = |apex: V, a: V, b: V, edge: f64| {
        let n = cross(a, b);
        dot(apex, n) / len(n) / edge
    };
    let mut least = ratio(e03, e01, e02, l012);
    for cr in [
        ratio(e02, e03, e01, l031),
        ratio(e01, e02, e03, l023),
        ratio(e01, e12, e13, l132),
    ] {
        if cr < least {
            least = cr;
        }
    }
    fix_range(least)
}

#[inline(always)]
fn circumradius(p: &[V]) -> f64 {
    let ab = sub(p[1], p[0]);
    let ac = sub(p[2], p[0]);
    let ad = sub(p[3], p[0]);
    let num = add(
        add(
            scale(len2(ad), cross(ab, ac)),
            scale(len2(ac), cross(ad, ab)),
        ),
        scale(len2(ab), cross(ac, ad)),
    );
    len(num) / (2.0 * dot(ab, cross(ac, ad)))
}

/// `(V_regular - V) / V_regular`, `V_regular` the volume of the regular tet with the
/// same circumradius (Fluent's equivolume skewness).
#[inline]
pub fn equivolume_skew(p: &[V]) -> f64 {
    let r = circumradius(p);
    let v = volume(p);
    let edge = r / (3.0f64 / 8.0).sqrt();
    let ideal = (1.0 / 12.0) * 2f64.sqrt() * edge * edge * edge;
    fix_range((ideal - v) / ideal)
}

#[inline]
pub fn squish_index(p: &[V]) -> f64 {
    let centre = scale(0.25, add(add(p[0], p[1]), add(p[2], p[3])));
    let s = sides(p);
    let faces = [
        (centroid([p[0], p[1], p[3]]), cross(s[0], s[4])),
        (centroid([p[1], p[2], p[3]]), cross(s[1], s[5])),
        (centroid([p[0], p[2], p[3]]), cross(s[2], s[3])),
        (centroid([p[0], p[1], p[2]]), cross(s[1], s[0])),
    ];
    let mut worst = 0.0;
    for (c, a) in faces {
        let area = scale(0.5, a);
        let to_face = sub(c, centre);
        let squish = 1.0 - dot(area, to_face) / (len(area) * len(to_face));
        if squish > worst {
            worst = squish;
        }
    }
    worst
}

#[inline]
pub fn condition(p: &[V]) -> f64 {
    let s0 = sub(p[1], p[0]);
    let s2 = sub(p[0], p[2]);
    let s3 = sub(p[3], p[0]);
    let c1 = s0;
    let c2 = scale(1.0 / 3f64.sqrt(), sub(scale(-2.0, s2), s0));
    let c3 = scale(1.0 / 6f64.sqrt(), sub(add(scale(3.0, s3), s2), s0));
    let t1 = len2(c1) + len2(c2) + len2(c3);
    let t2 = len2(cross(c1, c2)) + len2(cross(c2, c3)) + len2(cross(c1, c3));
    let d = det(c1, c2, c3);
    if d.abs() <= VERDICT_DBL_MIN {
        return VERDICT_DBL_MAX;
    }
    (t1 * t2).sqrt() / (3.0 * d)
}

#[inline]
pub fn shape(p: &[V]) -> f64 {
    let e0 = sub(p[1], p[0]);
    let e2 = sub(p[0], p[2]);
    let e3 = sub(p[3], p[0]);
    let j = dot(e3, cross(e2, e0));
    if j < VERDICT_DBL_MIN {
        return 0.0;
    }
    let num = 3.0 * (2f64.sqrt() * j).cbrt().powi(2);
    let den = 1.5 * (dot(e0, e0) + dot(e2, e2) + dot(e3, e3))
        - (dot(e0, neg(e2)) + dot(neg(e2), e3) + dot(e3, e0));
    if den < VERDICT_DBL_MIN {
        return 0.0;
    }
    fix_range((num / den).max(0.0))
}

#[inline]
pub fn reference_size(average_volume: f64) -> f64 {
    let w = [
        [1.0, 0.0, 0.0],
        [0.5, 0.5 * 3f64.sqrt(), 0.0],
        [0.5, 3f64.sqrt() / 6.0, 2f64.sqrt() / 3f64.sqrt()],
    ];
    let s = (6.0 * average_volume / det(w[0], w[1], w[2])).powf(1.0 / 3.0);
    let w = each(w, |r| scale(s, r));
    det(w[0], w[1], w[2]) / 6.0
}

/// `ideal` is `reference_size(mean volume)`: the regular tet of that volume.
#[inline]
pub fn relative_size_squared(p: &[V], ideal: f64) -> f64 {
    if ideal < VERDICT_DBL_MIN {
        return 0.0;
    }
    let mut size = volume(p) / ideal;
    if size <= VERDICT_DBL_MIN {
        return 0.0;
    }
    if size > 1.0 {
        size = 1.0 / size;
    }
    size * size
}

#[inline]
pub fn shape_and_size(p: &[V], reference: f64) -> f64 {
    shape(p) * relative_size_squared(p, reference)
}

/// Linear tets are their own parent element: distortion 1.
#[inline]
pub fn distortion(_p: &[V]) -> f64 {
    1.0
}

/// `3 V / (sum of face areas)`, signed with the volume.
#[inline]
pub fn inradius(p: &[V]) -> f64 {
    let faces = [
        [p[0], p[1], p[2]],
        [p[0], p[3], p[1]],
        [p[0], p[2], p[3]],
        [p[1], p[3], p[2]],
    ];
    let total: f64 = faces.iter().map(|f| tri::area(f)).sum();
    3.0 * volume(p) / total
}

/// The circumradius, from the edge products and |V| (VTK 9.7's Verdict takes the
/// volume's magnitude, so an inverted tet's normalized inradius reads negative).
#[inline(always)]
fn outer_radius(p: &[V]) -> f64 {
    let a = len(sub(p[1], p[0]));
    let b = len(sub(p[2], p[0]));
    let c = len(sub(p[3], p[0]));
    let aa = len(sub(p[3], p[2]));
    let bb = len(sub(p[3], p[1]));
    let cc = len(sub(p[2], p[1]));
    let vp = (dot(cross(sub(p[1], p[0]), sub(p[2], p[0])), sub(p[3], p[0])) / 6.0).abs();
    ((a * aa + b * bb + c * cc)
        * (a * aa + b * bb - c * cc)
        * (a * aa - b * bb + c * cc)
        * (-a * aa + b * bb + c * cc))
        .sqrt()
        / 24.0
        / vp
}

/// Verdict's tet10 sub-tets (node 10 is the centroid of the mid-edge nodes).
const SUBTETS: [[usize; 4]; 12] = [
    [0, 4, 6, 7],
    [1, 5, 4, 8],
    [2, 6, 5, 9],
    [3, 8, 7, 9],
    [4, 8, 5, 10],
    [5, 8, 9, 10],
    [9, 8, 7, 10],
    [7, 8, 4, 10],
    [4, 5, 6, 10],
    [5, 9, 6, 10],
    [9, 7, 6, 10],
    [7, 4, 6, 10],
];

/// Verdict's tet10 definition applied to the tet with straight mid-edge nodes: the
/// least sub-tet inradius over the circumradius, normalised so the regular tet
/// gives 1.
#[inline]
pub fn normalized_inradius(p: &[V]) -> f64 {
    let mid = |a: usize, b: usize| scale(0.5, add(p[a], p[b]));
    let mut q = [[0.0; 3]; 11];
    q[..4].copy_from_slice(&p[..4]);
    for (k, (a, b)) in [(0, 1), (1, 2), (2, 0), (0, 3), (1, 3), (2, 3)]
        .into_iter()
        .enumerate()
    {
        q[4 + k] = mid(a, b);
    }
    let mut aux = [0.0; 3];
    for x in &q[4..10] {
        aux = add(aux, *x);
    }
    q[10] = scale(1.0 / 6.0, aux);
    let least = |range: std::ops::Range<usize>| {
        let mut m = VERDICT_DBL_MAX;
        for t in &SUBTETS[range] {
            let r = inradius(&each(*t, |k| q[k]));
            if r < m {
                m = r;
            }
        }
        m
    };
    let with_corner = least(0..4);
    let inner = least(4..12);
    let r = outer_radius(p);
    let a = 6.0 * with_corner / r;
    let b = 3.0 * (1.0 + 3f64.sqrt()) * inner / r;
    fix_range(a.min(b))
}

/// The volume over that of the regular tet with the same root-mean-square edge.
#[inline]
pub fn mean_ratio(p: &[V]) -> f64 {
    let s = sides(p);
    let v = dot(s[3], cross(s[2], s[0])) / 6.0;
    if v.abs() < VERDICT_DBL_MIN {
        return 0.0;
    }
    let mean = each(s, len2).iter().sum::<f64>() / 6.0;
    6.0 * 2f64.sqrt() * v / (mean * mean.sqrt())
}

/// The larger of the dihedral and face-angle equiangle skews.
#[inline]
pub fn equiangle_skew(p: &[V]) -> f64 {
    let ab = normalized(sub(p[1], p[0]));
    let ac = normalized(sub(p[2], p[0]));
    let ad = normalized(sub(p[3], p[0]));
    let bc = normalized(sub(p[2], p[1]));
    let bd = normalized(sub(p[3], p[1]));
    let cd = normalized(sub(p[3], p[2]));
    let abc = normalized(cross(bc, ab));
    let abd = normalized(cross(ab, ad));
    let acd = normalized(cross(cd, ad));
    let bcd = normalized(cross(bc, cd));
    let dihedral_cos = [
        -dot(abc, abd),
        -dot(abc, acd),
        -dot(abc, bcd),
        -dot(abd, acd),
        -dot(abd, bcd),
        -dot(acd, bcd),
    ];
    let face_cos = [
        -dot(ab, bc),
        dot(bc, ac),
        dot(ac, ab),
        -dot(ab, bd),
        dot(bd, ad),
        dot(ad, ab),
        -dot(bc, cd),
        dot(cd, bd),
        dot(bd, bc),
        dot(ad, cd),
        -dot(cd, ac),
        dot(ac, ad),
    ];
    let valid = |c: &[f64]| c.iter().all(|x| (-1.0..=1.0).contains(x));
    if valid(&dihedral_cos) && valid(&face_cos) {
        // acos decreases: the extreme angles are the acos of the extreme cosines.
        let extremes = |c: &[f64]| {
            let big = c.iter().fold(c[0], |m, x| m.max(*x));
            let small = c.iter().fold(c[0], |m, x| m.min(*x));
            (big.acos().to_degrees(), small.acos().to_degrees())
        };
        let (lo, hi) = extremes(&dihedral_cos);
        let theta = (1.0f64 / 3.0).acos().to_degrees();
        let (flo, fhi) = extremes(&face_cos);
        let mut s = (theta - lo) / theta;
        for x in [
            (hi - theta) / (180.0 - theta),
            (60.0 - flo) / 60.0,
            (fhi - 60.0) / 120.0,
        ] {
            s = ternary_max(s, x);
        }
        return s;
    }
    let dihedral = each(dihedral_cos, f64::acos);
    let lo = dihedral[1..]
        .iter()
        .fold(dihedral[0], |m, x| ternary_min(m, *x))
        .to_degrees();
    let hi = dihedral[1..]
        .iter()
        .fold(dihedral[0], |m, x| ternary_max(m, *x))
        .to_degrees();
    let theta = (1.0f64 / 3.0).acos().to_degrees();
    let dihedral_max = (hi - theta) / (180.0 - theta);
    let dihedral_min = (theta - lo) / theta;
    let faces = each(face_cos, f64::acos);
    let mut flo = 360f64;
    let mut fhi = 0f64;
    for a in faces {
        if a < flo {
            flo = a;
        }
        if a > fhi {
            fhi = a;
        }
    }
    let face_max = (fhi.to_degrees() - 60.0) / 120.0;
    let face_min = (60.0 - flo.to_degrees()) / 60.0;
    let mut s = dihedral_min;
    for x in [dihedral_max, face_min, face_max] {
        s = ternary_max(s, x);
    }
    s
}

//! The 3-vector helpers every crate needs, on plain `[f64; 3]` (the points'
//! own type), in one place: differences, dot and cross products, lengths.

pub type V = [f64; 3];

#[inline(always)]
pub fn sub(a: V, b: V) -> V {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

#[inline(always)]
pub fn add(a: V, b: V) -> V {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

#[inline(always)]
pub fn scale(s: f64, a: V) -> V {
    [s * a[0], s * a[1], s * a[2]]
}

#[inline(always)]
pub fn neg(a: V) -> V {
    [-a[0], -a[1], -a[2]]
}

#[inline(always)]
pub fn dot(a: V, b: V) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

#[inline(always)]
pub fn cross(a: V, b: V) -> V {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

#[inline(always)]
pub fn len2(a: V) -> f64 {
    dot(a, a)
}

#[inline(always)]
pub fn norm(a: V) -> f64 {
    dot(a, a).sqrt()
}

/// `a . (b x c)`.
#[inline(always)]
pub fn det(a: V, b: V, c: V) -> f64 {
    dot(a, cross(b, c))
}

/// `a` scaled to unit length, or `a` itself when zero.
#[inline(always)]
pub fn unit(a: V) -> V {
    let n = norm(a);
    if n > 0.0 {
        [a[0] / n, a[1] / n, a[2] / n]
    } else {
        a
    }
}

/// Scales `a` to unit length (left alone when zero) and returns its former length.
#[inline(always)]
pub fn normalize(a: &mut V) -> f64 {
    let m = norm(*a);
    if m != 0.0 {
        a[0] /= m;
        a[1] /= m;
        a[2] /= m;
    }
    m
}

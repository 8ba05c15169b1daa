//! Small vector helpers and Verdict's conventions for out-of-range values.
//!
//! Where Verdict raises a positive number to 1/3, 2/3 or 4/3 the measures use
//! `cbrt` (a few ulps from `pow`, several times faster); the oracle tests hold
//! them to VTK at 1e-9.

pub type V = [f64; 3];

/// Verdict's stand-in for infinity: metrics are clamped to plus or minus this.
pub const VERDICT_DBL_MAX: f64 = 1.0e30;
/// Verdict's "zero" for lengths, areas and volumes.
pub const VERDICT_DBL_MIN: f64 = 1.0e-30;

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
pub fn len(a: V) -> f64 {
    dot(a, a).sqrt()
}

/// `a . (b x c)`.
#[inline(always)]
pub fn det(a: V, b: V, c: V) -> f64 {
    dot(a, cross(b, c))
}

/// Scales `a` to unit length (left alone when zero) and returns its former length.
#[inline(always)]
pub fn normalize(a: &mut V) -> f64 {
    let m = len(*a);
    if m != 0.0 {
        a[0] /= m;
        a[1] /= m;
        a[2] /= m;
    }
    m
}

#[inline(always)]
pub fn normalized(mut a: V) -> V {
    normalize(&mut a);
    a
}

/// The mean of the given points.
#[inline(always)]
pub fn centroid<const N: usize>(p: [V; N]) -> V {
    let mut s = [0.0; 3];
    for q in p {
        s = add(s, q);
    }
    scale(1.0 / N as f64, s)
}

/// Verdict's clamp: positive values to `VERDICT_DBL_MAX`, the rest to its negative
/// (NaN becomes `-VERDICT_DBL_MAX`, as `fmax(NaN, -MAX)` does).
#[inline(always)]
pub fn clamp(v: f64) -> f64 {
    if v > 0.0 {
        v.min(VERDICT_DBL_MAX)
    } else {
        v.max(-VERDICT_DBL_MAX)
    }
}

/// Verdict's `fix_range`: NaN and overflow to `VERDICT_DBL_MAX`.
#[inline(always)]
pub fn fix_range(v: f64) -> f64 {
    if v.is_nan() || v >= VERDICT_DBL_MAX {
        VERDICT_DBL_MAX
    } else if v <= -VERDICT_DBL_MAX {
        -VERDICT_DBL_MAX
    } else {
        v
    }
}

/// The angle between two vectors in degrees; cosines a hair outside [-1, 1] are
/// rounded onto it, as Verdict's `interior_angle` does.
#[inline(always)]
pub fn interior_angle(a: V, b: V) -> f64 {
    let (la, lb) = (len(a), len(b));
    let mut c = if la > 0.0 && lb > 0.0 {
        dot(a, b) / (la * lb)
    } else {
        0.0
    };
    if c > 1.0 && c < 1.0001 {
        c = 1.0;
    } else if c < -1.0 && c > -1.0001 {
        c = -1.0;
    }
    let rad = if (-1.0..=1.0).contains(&c) {
        c.acos()
    } else {
        0.0
    };
    rad.to_degrees()
}

/// C's `a < b ? a : b`, which keeps `b` when `a` is NaN (unlike `f64::min`).
#[inline(always)]
pub fn ternary_min(a: f64, b: f64) -> f64 {
    if a < b {
        a
    } else {
        b
    }
}

/// C's `a > b ? a : b`.
#[inline(always)]
pub fn ternary_max(a: f64, b: f64) -> f64 {
    if a > b {
        a
    } else {
        b
    }
}

/// Verdict's `safe_ratio`: `n / d`, or `VERDICT_DBL_MAX` when `d` is about zero.
#[inline(always)]
pub fn safe_ratio(n: f64, d: f64) -> f64 {
    if n.abs() <= VERDICT_DBL_MAX && d.abs() >= VERDICT_DBL_MIN {
        n / d
    } else {
        VERDICT_DBL_MAX
    }
}

/// `a.map(f)`, which the compiler turns into a loop it inlines (array `map` itself
/// was left as calls through closures in the hot loops).
#[inline(always)]
pub fn each<T: Copy, U: Copy + Default, const N: usize>(a: [T; N], f: impl Fn(T) -> U) -> [U; N] {
    let mut out = [U::default(); N];
    for (o, x) in out.iter_mut().zip(a) {
        *o = f(x);
    }
    out
}

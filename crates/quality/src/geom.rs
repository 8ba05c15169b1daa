//! Vector helpers (core's [`meshmorph_core::vec3`], and a few of Verdict's own) and
//! Verdict's conventions for out-of-range values.
//!
//! Where Verdict raises a positive number to 1/3, 2/3 or 4/3 the measures use
//! `cbrt` (a few ulps from `pow`, several times faster); the oracle tests hold
//! them to VTK at 1e-9.

pub use meshmorph_core::vec3::V;

/// Verdict's stand-in for infinity: metrics are clamped to plus or minus this.
pub const VERDICT_DBL_MAX: f64 = 1.0e30;
/// Verdict's "zero" for lengths, areas and volumes.
pub const VERDICT_DBL_MIN: f64 = 1.0e-30;

/// The length of `a` (core's `norm`).
pub use meshmorph_core::vec3::norm as len;
pub use meshmorph_core::vec3::{add, cross, det, dot, len2, neg, normalize, scale, sub};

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

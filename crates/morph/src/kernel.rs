//! Radial kernels phi(r), in scipy's `RBFInterpolator` conventions so that the two
//! can be compared term by term.
//!
//! # Formula
//! ```text
//! global, with shape parameter eps applied as phi(eps r):
//!   linear      -r                    needs a constant term
//!   cubic        r^3                  needs a linear term
//!   quintic     -r^5                  needs a quadratic term
//!   tps          r^2 log r            needs a linear term
//!   mq          -sqrt(1 + r^2)        needs a constant term
//!   imq          1 / sqrt(1 + r^2)    positive definite
//!   iq           1 / (1 + r^2)        positive definite (the seed's kernel)
//!   gaussian     exp(-r^2)            positive definite
//! compact (Wendland), with q = r / R and (x)_+ = max(x, 0), positive definite in 3D:
//!   wendland-c0  (1 - q)_+^2
//!   wendland-c2  (1 - q)_+^4 (4 q + 1)
//!   wendland-c4  (1 - q)_+^6 (35 q^2 + 18 q + 3) / 3
//!   wendland-c6  (1 - q)_+^8 (32 q^3 + 25 q^2 + 8 q + 1)
//! ```
//! The signs of linear, quintic and mq are scipy's; they do not change the
//! interpolant.
//!
//! # References
//! H. Wendland, "Piecewise polynomial, positive definite and compactly supported
//! radial functions of minimal degree", Adv. Comput. Math. 4 (1995) 389-396.
//! A. de Boer, M. van der Schoot, H. Bijl, "Mesh deformation based on radial basis
//! function interpolation", Computers & Structures 85 (2007) 784-795.

use crate::names::KernelName;

/// A radial basis function. Small `Copy` types, so that the hot loops are
/// monomorphised per kernel.
pub trait RadialKernel: Copy + Send + Sync + std::fmt::Debug {
    /// phi at distance `r` (the shape parameter or radius already applied).
    fn phi(&self, r: f64) -> f64;
    /// phi at the distance whose square is `r2`: the same value, for the evaluation
    /// loops, which then need no square root for the kernels that take r^2 (tps, mq,
    /// imq, iq, gaussian).
    #[inline(always)]
    fn phi_squared(&self, r2: f64) -> f64 {
        self.phi(r2.sqrt())
    }
    /// The evaluation loops' split of phi: phi(r) = factor() * term((shape() r)^2),
    /// so that a loop scales the coordinates by shape() and the weights by factor()
    /// once instead of once per pair (the thin-plate spline's 1/2 and every kernel's
    /// shape parameter).
    #[inline(always)]
    fn shape(&self) -> f64 {
        1.0
    }
    #[inline(always)]
    fn factor(&self) -> f64 {
        1.0
    }
    #[inline(always)]
    fn term(&self, s2: f64) -> f64 {
        self.phi_squared(s2)
    }
    /// The support radius of a compact kernel.
    fn support(&self) -> Option<f64> {
        None
    }
    /// The least polynomial degree for a unique interpolant: `None` when the kernel
    /// is positive definite and needs none.
    fn min_degree(&self) -> Option<u8>;
}

macro_rules! global_kernel {
    (@term) => {
        #[inline(always)]
        fn term(&self, s2: f64) -> f64 {
            Self { shape: 1.0 }.phi_squared(s2)
        }
    };
    (@term |$t:ident| $term:expr, $factor:expr) => {
        #[inline(always)]
        fn term(&self, $t: f64) -> f64 {
            $term
        }
        #[inline(always)]
        fn factor(&self) -> f64 {
            $factor
        }
    };
    ($name:ident, $doc:literal, $degree:expr, |$r:ident| $body:expr
        $(, |$s:ident| $squared:expr)? $(; term |$t:ident| $term:expr, factor $factor:expr)?) => {
        #[doc = $doc]
        #[derive(Debug, Clone, Copy, PartialEq)]
        pub struct $name {
            pub shape: f64,
        }
        impl RadialKernel for $name {
            #[inline(always)]
            fn phi(&self, r: f64) -> f64 {
                let $r = r * self.shape;
                $body
            }
            $(
                #[inline(always)]
                fn phi_squared(&self, r2: f64) -> f64 {
                    let $s = r2 * (self.shape * self.shape);
                    $squared
                }
            )?
            #[inline(always)]
            fn shape(&self) -> f64 {
                self.shape
            }
            global_kernel!(@term $(|$t| $term, $factor)?);
            fn min_degree(&self) -> Option<u8> {
                $degree
            }
        }
    };
}

global_kernel!(Linear, "phi = -r.", Some(0), |r| -r);
global_kernel!(Cubic, "phi = r^3.", Some(1), |r| r * r * r);
global_kernel!(Quintic, "phi = -r^5.", Some(2), |r| {
    let r2 = r * r;
    -(r2 * r2 * r)
});
global_kernel!(
    ThinPlateSpline,
    "phi = r^2 log r (0 at r = 0).",
    Some(1),
    |r| {
        if r > 0.0 {
            r * r * ln(r)
        } else {
            0.0
        }
    },
    |r2| 0.5 * r2 * ln_kernel(r2);
    term |s2| s2 * ln_kernel(s2), factor 0.5
);
global_kernel!(
    Multiquadric,
    "phi = -sqrt(1 + r^2).",
    Some(0),
    |r| -(1.0 + r * r).sqrt(),
    |r2| -(1.0 + r2).sqrt()
);
global_kernel!(
    InverseMultiquadric,
    "phi = 1 / sqrt(1 + r^2).",
    None,
    |r| 1.0 / (1.0 + r * r).sqrt(),
    |r2| 1.0 / (1.0 + r2).sqrt()
);
global_kernel!(
    InverseQuadratic,
    "phi = 1 / (1 + r^2).",
    None,
    |r| 1.0 / (1.0 + r * r),
    |r2| 1.0 / (1.0 + r2)
);
global_kernel!(
    Gaussian,
    "phi = exp(-r^2).",
    None,
    |r| exp_kernel(-(r * r)),
    |r2| exp_kernel(-r2)
);

// fdlibm's minimax coefficients for log(1 + f) = 2s + s R(s^2), s = f / (2 + f),
// as musl and fdlibm publish them; used by `ln` and `ln_kernel`.
#[allow(clippy::excessive_precision)]
const LG1: f64 = 6.666_666_666_666_735_130e-1;
#[allow(clippy::excessive_precision)]
const LG2: f64 = 3.999_999_999_940_941_908e-1;
#[allow(clippy::excessive_precision)]
const LG3: f64 = 2.857_142_874_366_239_149e-1;
#[allow(clippy::excessive_precision)]
const LG4: f64 = 2.222_219_843_214_978_396e-1;
#[allow(clippy::excessive_precision)]
const LG5: f64 = 1.818_357_216_161_805_012e-1;
#[allow(clippy::excessive_precision)]
const LG6: f64 = 1.531_383_769_920_937_332e-1;
#[allow(clippy::excessive_precision)]
const LG7: f64 = 1.479_819_860_511_658_591e-1;

/// The natural logarithm of a positive, finite, normal `x`, within one ulp: musl's
/// `log` (after fdlibm), written without calls or branches so that the evaluation
/// loops inline and vectorise it (libm's `log` is a call per kernel value and was
/// half the time of a thin-plate-spline evaluation). Zero, subnormal, negative and
/// non-finite arguments are the caller's to avoid (kernels only take r > 0).
#[inline(always)]
#[allow(clippy::excessive_precision)] // the constants as musl and fdlibm publish them
pub fn ln(x: f64) -> f64 {
    const LN2_HI: f64 = 6.931_471_803_691_238_164_90e-1;
    const LN2_LO: f64 = 1.908_214_929_270_587_700_02e-10;
    let bits = x.to_bits();
    // Reduce x to 2^k (1 + f) with sqrt(2)/2 < 1 + f < sqrt(2).
    let mut hx = (bits >> 32) as u32;
    hx = hx.wrapping_add(0x3ff0_0000 - 0x3fe6_a09e);
    let k = (hx >> 20) as i32 - 0x3ff;
    hx = (hx & 0x000f_ffff) + 0x3fe6_a09e;
    let m = f64::from_bits(((hx as u64) << 32) | (bits & 0xffff_ffff));
    let f = m - 1.0;
    let hfsq = 0.5 * f * f;
    let s = f / (2.0 + f);
    let z = s * s;
    let w = z * z;
    let t1 = w * w.mul_add(w.mul_add(LG6, LG4), LG2);
    let t2 = z * w.mul_add(w.mul_add(w.mul_add(LG7, LG5), LG3), LG1);
    let r = t2 + t1;
    let dk = k as f64;
    dk.mul_add(LN2_HI, s.mul_add(hfsq + r, dk.mul_add(LN2_LO, -hfsq)) + f)
}

/// The natural logarithm for the evaluation loops, within 3 machine epsilons relative: fdlibm's
/// reduction and polynomial as in [`ln`], but summed as ln(1 + f) = 2 s + s R(s^2)
/// (the identity fdlibm's polynomial approximates), without its compensation of the
/// rounding of s, and with the exponent taken from the whole 64-bit word. About two
/// thirds of [`ln`]'s vector operations. Finite at 0 (about -745), so that a kernel
/// r^2 log r needs no branch at r = 0.
#[inline(always)]
#[allow(clippy::excessive_precision)]
pub fn ln_kernel(x: f64) -> f64 {
    const LN2: f64 = std::f64::consts::LN_2;
    // x = 2^k m with sqrt(2)/2 <= m < sqrt(2): offset the word so that mantissas
    // from sqrt(2) up carry into the exponent, and take the exponent's bias off in the
    // same addition (the mask below drops the exponent field either way).
    const OFFSET: u64 = ((0x3ff0_0000_u64 - 0x3fe6_a09e) << 32).wrapping_sub(0x3ff << 52);
    let bits = x.to_bits().wrapping_add(OFFSET);
    let k = (bits as i64) >> 52;
    let m = f64::from_bits((bits & 0x000f_ffff_ffff_ffff) + (0x3fe6_a09e << 32));
    let s = (m - 1.0) / (m + 1.0);
    let z = s * s;
    // One Horner chain in z: fewer operations than fdlibm's even/odd split, whose
    // shorter dependency chains the loops do not need (their pairs are independent).
    let r = z
        .mul_add(LG7, LG6)
        .mul_add(z, LG5)
        .mul_add(z, LG4)
        .mul_add(z, LG3);
    let r = r.mul_add(z, LG2).mul_add(z, LG1).mul_add(z, 2.0);
    s.mul_add(r, k as f64 * LN2)
}

/// e^x for the evaluation loops, within 2 machine epsilons relative, for x up to 709;
/// below -708 it returns e^-708 (about 3e-308) instead of underflowing, which a
/// kernel value cannot tell from 0. Written without calls or branches so that the
/// loops vectorise it (libm's `exp` is a call per kernel value): x = k ln 2 + r with
/// |r| <= ln(2)/2 (k rounded by adding 1.5 2^52, whose low mantissa bits then hold
/// k), e^r by its Taylor series to r^13 (the remainder is below 1e-17 there), and
/// 2^k put straight into the exponent bits (Cody and Waite's reduction).
#[inline(always)]
#[allow(clippy::excessive_precision)]
pub fn exp_kernel(x: f64) -> f64 {
    const LN2_HI: f64 = 6.931_471_803_691_238_164_90e-1;
    const LN2_LO: f64 = 1.908_214_929_270_587_700_02e-10;
    const SHIFT: f64 = 6_755_399_441_055_744.0; // 1.5 * 2^52
    let x = if x < -708.0 { -708.0 } else { x };
    let x = if x > 709.0 { 709.0 } else { x };
    let t = x.mul_add(std::f64::consts::LOG2_E, SHIFT);
    let k = t - SHIFT;
    let r = k.mul_add(-LN2_LO, k.mul_add(-LN2_HI, x));
    // 1/n! for n = 13 down to 2.
    const C: [f64; 12] = [
        1.0 / 6_227_020_800.0,
        1.0 / 479_001_600.0,
        1.0 / 39_916_800.0,
        1.0 / 3_628_800.0,
        1.0 / 362_880.0,
        1.0 / 40_320.0,
        1.0 / 5_040.0,
        1.0 / 720.0,
        1.0 / 120.0,
        1.0 / 24.0,
        1.0 / 6.0,
        0.5,
    ];
    let mut p = C[0];
    for c in &C[1..] {
        p = p.mul_add(r, *c);
    }
    let p = p.mul_add(r, 1.0).mul_add(r, 1.0);
    // k + 1023 into the exponent field: t's bits are SHIFT's plus k.
    let scale = f64::from_bits(t.to_bits().wrapping_sub(SHIFT.to_bits()).wrapping_add(1023) << 52);
    p * scale
}

macro_rules! wendland {
    ($name:ident, $doc:literal, |$q:ident, $s:ident| $body:expr) => {
        #[doc = $doc]
        #[derive(Debug, Clone, Copy, PartialEq)]
        pub struct $name {
            pub radius: f64,
        }
        impl RadialKernel for $name {
            #[inline(always)]
            fn phi(&self, r: f64) -> f64 {
                let $q = r / self.radius;
                if $q >= 1.0 {
                    return 0.0;
                }
                let $s = 1.0 - $q;
                $body
            }
            fn support(&self) -> Option<f64> {
                Some(self.radius)
            }
            fn min_degree(&self) -> Option<u8> {
                None
            }
        }
    };
}

wendland!(WendlandC0, "phi = (1 - q)^2, q = r / R.", |q, s| {
    let _ = q;
    s * s
});
wendland!(WendlandC2, "phi = (1 - q)^4 (4 q + 1).", |q, s| {
    let s2 = s * s;
    s2 * s2 * (4.0 * q + 1.0)
});
wendland!(
    WendlandC4,
    "phi = (1 - q)^6 (35 q^2 + 18 q + 3) / 3.",
    |q, s| {
        let s2 = s * s;
        s2 * s2 * s2 * (35.0 * q * q + 18.0 * q + 3.0) / 3.0
    }
);
wendland!(
    WendlandC6,
    "phi = (1 - q)^8 (32 q^3 + 25 q^2 + 8 q + 1).",
    |q, s| {
        let s4 = (s * s) * (s * s);
        s4 * s4 * (((32.0 * q + 25.0) * q + 8.0) * q + 1.0)
    }
);

/// A kernel chosen at run time (from `--kernel`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Kernel {
    Linear(Linear),
    Cubic(Cubic),
    Quintic(Quintic),
    ThinPlateSpline(ThinPlateSpline),
    Multiquadric(Multiquadric),
    InverseMultiquadric(InverseMultiquadric),
    InverseQuadratic(InverseQuadratic),
    Gaussian(Gaussian),
    WendlandC0(WendlandC0),
    WendlandC2(WendlandC2),
    WendlandC4(WendlandC4),
    WendlandC6(WendlandC6),
}

/// The kernel names, from their one table ([`KernelName`]).
pub const KERNEL_NAMES: &[&str] = KernelName::NAMES;

impl Kernel {
    /// Build a kernel from its name, the shape parameter (global kernels) and the
    /// support radius (Wendland kernels).
    pub fn from_name(name: &str, shape: f64, radius: Option<f64>) -> Result<Kernel, String> {
        let name: KernelName = name
            .parse()
            .map_err(|e: crate::names::UnknownName| e.to_string())?;
        Kernel::new(name, shape, radius)
    }

    /// The kernel `name` with the shape parameter (global kernels) and the support
    /// radius (Wendland kernels).
    pub fn new(name: KernelName, shape: f64, radius: Option<f64>) -> Result<Kernel, String> {
        use KernelName as N;
        let need_radius = || {
            radius
                .filter(|r| r.is_finite() && *r > 0.0)
                .ok_or_else(|| format!("kernel {name} needs a support radius > 0 (radius)"))
        };
        if !(shape.is_finite() && shape > 0.0) {
            return Err(format!("the shape parameter must be > 0, not {shape}"));
        }
        Ok(match name {
            N::Linear => Kernel::Linear(Linear { shape }),
            N::Cubic => Kernel::Cubic(Cubic { shape }),
            N::Quintic => Kernel::Quintic(Quintic { shape }),
            N::ThinPlateSpline => Kernel::ThinPlateSpline(ThinPlateSpline { shape }),
            N::Multiquadric => Kernel::Multiquadric(Multiquadric { shape }),
            N::InverseMultiquadric => Kernel::InverseMultiquadric(InverseMultiquadric { shape }),
            N::InverseQuadratic => Kernel::InverseQuadratic(InverseQuadratic { shape }),
            N::Gaussian => Kernel::Gaussian(Gaussian { shape }),
            N::WendlandC0 => Kernel::WendlandC0(WendlandC0 {
                radius: need_radius()?,
            }),
            N::WendlandC2 => Kernel::WendlandC2(WendlandC2 {
                radius: need_radius()?,
            }),
            N::WendlandC4 => Kernel::WendlandC4(WendlandC4 {
                radius: need_radius()?,
            }),
            N::WendlandC6 => Kernel::WendlandC6(WendlandC6 {
                radius: need_radius()?,
            }),
        })
    }

    /// Whether the kernel has compact support (Wendland's): its matrix is sparse.
    pub fn is_compact(&self) -> bool {
        self.name().starts_with("wendland")
    }

    /// Which kernel it is.
    pub fn kind(&self) -> KernelName {
        use KernelName as N;
        match self {
            Kernel::Linear(_) => N::Linear,
            Kernel::Cubic(_) => N::Cubic,
            Kernel::Quintic(_) => N::Quintic,
            Kernel::ThinPlateSpline(_) => N::ThinPlateSpline,
            Kernel::Multiquadric(_) => N::Multiquadric,
            Kernel::InverseMultiquadric(_) => N::InverseMultiquadric,
            Kernel::InverseQuadratic(_) => N::InverseQuadratic,
            Kernel::Gaussian(_) => N::Gaussian,
            Kernel::WendlandC0(_) => N::WendlandC0,
            Kernel::WendlandC2(_) => N::WendlandC2,
            Kernel::WendlandC4(_) => N::WendlandC4,
            Kernel::WendlandC6(_) => N::WendlandC6,
        }
    }

    pub fn name(&self) -> &'static str {
        self.kind().name()
    }
}

/// Call `$body` with `$k` bound to the concrete kernel inside a [`Kernel`].
#[macro_export]
macro_rules! with_kernel {
    ($kernel:expr, $k:ident => $body:expr) => {
        match $kernel {
            $crate::Kernel::Linear($k) => $body,
            $crate::Kernel::Cubic($k) => $body,
            $crate::Kernel::Quintic($k) => $body,
            $crate::Kernel::ThinPlateSpline($k) => $body,
            $crate::Kernel::Multiquadric($k) => $body,
            $crate::Kernel::InverseMultiquadric($k) => $body,
            $crate::Kernel::InverseQuadratic($k) => $body,
            $crate::Kernel::Gaussian($k) => $body,
            $crate::Kernel::WendlandC0($k) => $body,
            $crate::Kernel::WendlandC2($k) => $body,
            $crate::Kernel::WendlandC4($k) => $body,
            $crate::Kernel::WendlandC6($k) => $body,
        }
    };
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ln_is_within_an_ulp_of_libm() {
        let mut x = 1e-300;
        while x < 1e300 {
            for y in [
                x,
                x * 1.37,
                x * std::f64::consts::FRAC_1_SQRT_2,
                x * std::f64::consts::SQRT_2,
            ] {
                let (a, b) = (ln(y), y.ln());
                assert!(
                    (a - b).abs() <= 2.0 * f64::EPSILON * b.abs().max(1.0),
                    "{y}: {a} vs {b}"
                );
            }
            x *= 3.7;
        }
        assert_eq!(ln(1.0), 0.0);
    }

    #[test]
    fn kernel_ln_is_within_a_few_ulps_of_libm() {
        let mut worst: f64 = 0.0;
        let mut x = 1e-300;
        while x < 1e300 {
            for j in 0..64 {
                let y = x * (1.0 + j as f64 / 64.0);
                let (a, b) = (ln_kernel(y), y.ln());
                let ulp = f64::EPSILON * b.abs().max(f64::MIN_POSITIVE);
                worst = worst.max((a - b).abs() / ulp);
            }
            x *= 3.7;
        }
        for j in 1..200_000 {
            // Densely near 1, where ln is small and only relative accuracy counts.
            for y in [
                1.0 + j as f64 * 1e-5,
                1.0 - j as f64 * 4e-6,
                j as f64 * 2e-5,
            ] {
                let (a, b) = (ln_kernel(y), y.ln());
                let ulp = f64::EPSILON * b.abs().max(f64::MIN_POSITIVE);
                worst = worst.max((a - b).abs() / ulp);
            }
        }
        // 2.4 here: relative errors of at most 3 machine epsilons.
        assert!(worst <= 3.0, "{worst} epsilons");
        assert_eq!(ln_kernel(1.0), 0.0);
        assert!(ln_kernel(0.0).is_finite());
    }

    #[test]
    fn kernel_exp_is_within_two_epsilons_of_libm() {
        let mut worst: f64 = 0.0;
        for j in 0..=1_400_000 {
            let x = -708.0 + j as f64 * 1e-3 + 3.7e-7 * (j % 7) as f64;
            let (a, b) = (exp_kernel(x), x.exp());
            worst = worst.max((a - b).abs() / (f64::EPSILON * b));
        }
        assert!(worst <= 2.0, "{worst} epsilons");
        assert_eq!(exp_kernel(0.0), 1.0);
        assert!(exp_kernel(-1e6) > 0.0 && exp_kernel(-1e6) < 1e-300);
        assert!(exp_kernel(-f64::INFINITY) < 1e-300);
    }

    #[test]
    fn wendland_kernels_are_one_at_zero_and_vanish_at_the_radius() {
        for name in ["wendland-c0", "wendland-c2", "wendland-c4", "wendland-c6"] {
            let k = Kernel::from_name(name, 1.0, Some(2.0)).expect("kernel");
            with_kernel!(k, k => {
                assert!((k.phi(0.0) - 1.0).abs() < 1e-15, "{name}");
                assert_eq!(k.phi(2.0), 0.0);
                assert!(k.phi(1.999) > 0.0);
            });
        }
        assert_eq!(InverseQuadratic { shape: 2.0 }.phi(0.5), 0.5);
        assert!(
            (ThinPlateSpline { shape: 1.0 }.phi(std::f64::consts::E) - std::f64::consts::E.powi(2))
                .abs()
                < 1e-12
        );
    }
}

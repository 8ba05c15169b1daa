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

/// A radial basis function. Small `Copy` types, so that the hot loops are
/// monomorphised per kernel.
pub trait RadialKernel: Copy + Send + Sync + std::fmt::Debug {
    /// phi at distance `r` (the shape parameter or radius already applied).
    fn phi(&self, r: f64) -> f64;
    /// The support radius of a compact kernel.
    fn support(&self) -> Option<f64> {
        None
    }
    /// The least polynomial degree for a unique interpolant: `None` when the kernel
    /// is positive definite and needs none.
    fn min_degree(&self) -> Option<u8>;
}

macro_rules! global_kernel {
    ($name:ident, $doc:literal, $degree:expr, |$r:ident| $body:expr) => {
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
            r * r * r.ln()
        } else {
            0.0
        }
    }
);
global_kernel!(Multiquadric, "phi = -sqrt(1 + r^2).", Some(0), |r| -(1.0
    + r * r)
    .sqrt());
global_kernel!(
    InverseMultiquadric,
    "phi = 1 / sqrt(1 + r^2).",
    None,
    |r| 1.0 / (1.0 + r * r).sqrt()
);
global_kernel!(InverseQuadratic, "phi = 1 / (1 + r^2).", None, |r| 1.0
    / (1.0 + r * r));
global_kernel!(Gaussian, "phi = exp(-r^2).", None, |r| (-(r * r)).exp());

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

/// The kernel names `--kernel` takes.
pub const KERNEL_NAMES: &[&str] = &[
    "linear",
    "cubic",
    "quintic",
    "tps",
    "mq",
    "imq",
    "iq",
    "gaussian",
    "wendland-c0",
    "wendland-c2",
    "wendland-c4",
    "wendland-c6",
];

impl Kernel {
    /// Build a kernel from its name, the shape parameter (global kernels) and the
    /// support radius (Wendland kernels).
    pub fn from_name(name: &str, shape: f64, radius: Option<f64>) -> Result<Kernel, String> {
        let need_radius = || {
            radius
                .filter(|r| r.is_finite() && *r > 0.0)
                .ok_or_else(|| format!("kernel {name} needs --radius R > 0"))
        };
        if !(shape.is_finite() && shape > 0.0) {
            return Err(format!("--shape must be > 0, not {shape}"));
        }
        Ok(match name {
            "linear" => Kernel::Linear(Linear { shape }),
            "cubic" => Kernel::Cubic(Cubic { shape }),
            "quintic" => Kernel::Quintic(Quintic { shape }),
            "tps" => Kernel::ThinPlateSpline(ThinPlateSpline { shape }),
            "mq" => Kernel::Multiquadric(Multiquadric { shape }),
            "imq" => Kernel::InverseMultiquadric(InverseMultiquadric { shape }),
            "iq" => Kernel::InverseQuadratic(InverseQuadratic { shape }),
            "gaussian" => Kernel::Gaussian(Gaussian { shape }),
            "wendland-c0" => Kernel::WendlandC0(WendlandC0 {
                radius: need_radius()?,
            }),
            "wendland-c2" => Kernel::WendlandC2(WendlandC2 {
                radius: need_radius()?,
            }),
            "wendland-c4" => Kernel::WendlandC4(WendlandC4 {
                radius: need_radius()?,
            }),
            "wendland-c6" => Kernel::WendlandC6(WendlandC6 {
                radius: need_radius()?,
            }),
            _ => {
                return Err(format!(
                    "unknown kernel {name:?} (one of {})",
                    KERNEL_NAMES.join(", ")
                ))
            }
        })
    }

    pub fn name(&self) -> &'static str {
        match self {
            Kernel::Linear(_) => "linear",
            Kernel::Cubic(_) => "cubic",
            Kernel::Quintic(_) => "quintic",
            Kernel::ThinPlateSpline(_) => "tps",
            Kernel::Multiquadric(_) => "mq",
            Kernel::InverseMultiquadric(_) => "imq",
            Kernel::InverseQuadratic(_) => "iq",
            Kernel::Gaussian(_) => "gaussian",
            Kernel::WendlandC0(_) => "wendland-c0",
            Kernel::WendlandC2(_) => "wendland-c2",
            Kernel::WendlandC4(_) => "wendland-c4",
            Kernel::WendlandC6(_) => "wendland-c6",
        }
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

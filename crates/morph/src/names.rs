//! Every name a user gives a morph (method, kernel, polynomial, stiffness,
//! diffusivity, solver, IDW weights, rotations), each in one table: the
//! [`named!`] list of a name enum is its parser ([`FromStr`](std::str::FromStr)),
//! its printer (`name()`) and the list a help text or an error shows (`NAMES`), so
//! no name is spelled twice. Enums with parameters (a kernel's shape, a
//! stiffness's exponent) are built from their name enum where their parameters
//! are known (see `choose`).

/// A name that is none of its kind's.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{name:?} is not a {what} (one of {})", expected.join(", "))]
pub struct UnknownName {
    /// The kind of name ("kernel", "method").
    pub what: &'static str,
    pub name: String,
    pub expected: &'static [&'static str],
}

/// A name enum: its variants, each with the one name a user writes for it.
macro_rules! named {
    ($(#[$meta:meta])* $vis:vis enum $enum:ident: $what:literal {
        $($(#[$vmeta:meta])* $variant:ident = $text:literal),+ $(,)?
    }) => {
        $(#[$meta])*
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
        $vis enum $enum {
            $($(#[$vmeta])* $variant),+
        }

        impl $enum {
            /// Every name, in the table's order.
            pub const NAMES: &'static [&'static str] = &[$($text),+];
            /// Every variant, in the table's order.
            pub const ALL: &'static [$enum] = &[$($enum::$variant),+];

            pub fn name(self) -> &'static str {
                match self {
                    $($enum::$variant => $text),+
                }
            }
        }

        impl std::str::FromStr for $enum {
            type Err = $crate::names::UnknownName;

            fn from_str(s: &str) -> Result<Self, Self::Err> {
                match s {
                    $($text => Ok($enum::$variant),)+
                    _ => Err($crate::names::UnknownName {
                        what: $what,
                        name: s.to_string(),
                        expected: Self::NAMES,
                    }),
                }
            }
        }

        impl std::fmt::Display for $enum {
            fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.write_str(self.name())
            }
        }
    };
}
pub(crate) use named;

named! {
    /// The morphing methods.
    pub enum MethodName: "method" {
        Rbf = "rbf",
        Idw = "idw",
        DelaunayGraph = "delaunay-graph",
        RbfMsa = "rbf-msa",
        Quaternion = "quaternion",
        Elastic = "elastic",
        Laplacian = "laplacian",
        Spring = "spring",
        TorsionalSpring = "torsional-spring",
        SemiTorsionalSpring = "semi-torsional-spring",
        BallVertexSpring = "ball-vertex-spring",
        OrthoSemiTorsionalSpring = "ortho-semi-torsional-spring",
        AlgebraicDamping = "algebraic-damping",
        Tfi = "tfi",
        Ffd = "ffd",
    }
}

impl MethodName {
    /// Whether the method moves points from the sources alone, knowing no cell: the
    /// methods a morph over pieces of a mesh shares ([`crate::pieces`]).
    pub fn is_meshless(self) -> bool {
        matches!(
            self,
            MethodName::Rbf | MethodName::Idw | MethodName::DelaunayGraph | MethodName::RbfMsa
        )
    }
}

named! {
    /// The RBF kernels (see [`Kernel`](crate::Kernel)).
    pub enum KernelName: "kernel" {
        Linear = "linear",
        Cubic = "cubic",
        Quintic = "quintic",
        ThinPlateSpline = "tps",
        Multiquadric = "mq",
        InverseMultiquadric = "imq",
        InverseQuadratic = "iq",
        Gaussian = "gaussian",
        WendlandC0 = "wendland-c0",
        WendlandC2 = "wendland-c2",
        WendlandC4 = "wendland-c4",
        WendlandC6 = "wendland-c6",
    }
}

named! {
    /// Elasticity's element stiffening (see [`Stiffness`](crate::fem::Stiffness)).
    pub enum StiffnessName: "stiffness" {
        Uniform = "uniform",
        InverseVolume = "inverse-volume",
        InverseDistance = "inverse-distance",
        Masud = "masud",
        StrainEnergy = "strain-energy",
    }
}

named! {
    /// The Laplacian's diffusivity (see [`Diffusivity`](crate::fem::Diffusivity)).
    pub enum DiffusivityName: "diffusivity" {
        Uniform = "uniform",
        Distance = "distance",
        DistanceQuadratic = "distance-quadratic",
        DistanceExponential = "distance-exponential",
        InverseVolume = "inverse-volume",
    }
}

named! {
    /// The sparse solvers (see [`Solver`](crate::linalg::Solver)).
    pub enum SolverName: "solver" {
        Auto = "auto",
        Direct = "direct",
        Cg = "cg",
        Jacobi = "jacobi",
    }
}

named! {
    /// IDW's weight functions.
    pub enum WeightsName: "weight function" {
        Shepard = "shepard",
        Witteveen = "witteveen",
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Each name parses to the variant that prints it, and an unknown one is
    /// refused with the list.
    #[test]
    fn every_name_round_trips_and_an_unknown_one_lists_the_rest() {
        for name in KernelName::NAMES {
            assert_eq!(name.parse::<KernelName>().expect("known").name(), *name);
        }
        for name in MethodName::NAMES {
            assert_eq!(name.parse::<MethodName>().expect("known").name(), *name);
        }
        let e = "thin-plate".parse::<KernelName>().expect_err("unknown");
        assert_eq!(e.what, "kernel");
        assert!(
            e.to_string().contains("one of linear, cubic, quintic, tps"),
            "{e}"
        );
    }
}

//! A morphing method chosen by name with its options, and the one call that runs
//! it on a mesh. Every name (method, kernel, polynomial, stiffness, diffusivity,
//! solver, weights, rotations) is parsed through its table in [`crate::names`],
//! here only, so the command line, a study's method list and the Python keywords
//! agree.
//!
//! Errors name the option as a key (`stiffness`, `torsion_coefficient`); a caller
//! turns the key into its own spelling (`--stiffness`, a keyword argument).

use meshmorph_core::Mesh;

use crate::fem::{self, Diffusivity, Physical, Solver, Stiffness};
use crate::idw::IdwWeights;
use crate::names::{DiffusivityName, MethodName, SolverName, StiffnessName, WeightsName};
use crate::Rotations;
use crate::{BoundaryMotion, Kernel, Method, MorphError, MorphReport, Progress, RbfSettings};

/// Every method's name, in the order help lists them.
pub const METHODS: &[&str] = MethodName::NAMES;

impl MethodName {
    /// The [`MethodOptions`] fields the method reads (so a caller can say when an
    /// option given applies to none of the methods chosen).
    pub fn options(self) -> &'static [&'static str] {
        use MethodName as M;
        const SOLVE: &[&str] = &["solver", "tolerance"];
        match self {
            M::Rbf => &[
                "kernel",
                "shape",
                "radius",
                "poly",
                "greedy",
                "max_centres",
                "residual_correction",
            ],
            M::RbfMsa => &[
                "kernel",
                "shape",
                "radius",
                "poly",
                "max_substeps",
                "background_cells",
                "background_spacing",
                "background",
                "background_tolerance",
                "residual_correction",
            ],
            M::Idw => &["weights", "power", "tree_tolerance", "rotations"],
            M::DelaunayGraph => &["max_substeps", "graph_interior"],
            M::Elastic => &[
                "nu",
                "stiffness",
                "stiffness_exponent",
                "solver",
                "tolerance",
            ],
            M::Laplacian => &["diffusivity", "diffusivity_exponent", "solver", "tolerance"],
            M::Spring | M::TorsionalSpring | M::BallVertexSpring | M::Quaternion => SOLVE,
            M::SemiTorsionalSpring => &["torsion_coefficient", "solver", "tolerance"],
            M::OrthoSemiTorsionalSpring => &["k1", "k2", "solver", "tolerance"],
            M::AlgebraicDamping => &["decay_exponent", "smoothing_passes"],
            M::Tfi | M::Ffd => &[],
        }
    }
}

/// The options of every method, with the defaults a user gets when giving none.
/// Each method reads the fields it uses.
#[derive(Debug, Clone, PartialEq)]
pub struct MethodOptions {
    /// Semi-torsional springs' coefficient c.
    pub torsion_coefficient: f64,
    /// Algebraic damping: the exponent q of the decay (1 - s)^q.
    pub decay_exponent: f64,
    /// Algebraic damping: smoothing sweeps after the damped copy.
    pub smoothing_passes: usize,
    /// Ortho-semi-torsional springs: the vertex-to-face springs' scale.
    pub k1: f64,
    /// Ortho-semi-torsional springs: the edges' semi-torsional coefficient.
    pub k2: f64,
    /// Poisson's ratio of the pseudo-solid.
    pub nu: f64,
    /// uniform, inverse-volume, inverse-distance, masud or strain-energy.
    pub stiffness: String,
    pub stiffness_exponent: f64,
    /// uniform, distance, distance-quadratic, distance-exponential or inverse-volume.
    pub diffusivity: String,
    pub diffusivity_exponent: f64,
    /// auto, direct, cg or jacobi.
    pub solver: String,
    /// Relative tolerance of cg and jacobi.
    pub tolerance: f64,
    /// An RBF kernel name (see [`Kernel::from_name`]).
    pub kernel: String,
    /// Shape parameter of global kernels.
    pub shape: f64,
    /// Support radius of compact kernels.
    pub radius: Option<f64>,
    /// linear, constant or none.
    pub poly: String,
    /// Greedy centre selection's tolerance, relative to the largest displacement.
    pub greedy: Option<f64>,
    pub max_centres: usize,
    /// shepard or witteveen.
    pub weights: String,
    /// Shepard's exponent.
    pub power: f64,
    /// IDW tree code's opening tolerance (0: exact).
    pub tree_tolerance: f64,
    /// normals, motion or none.
    pub rotations: String,
    /// Delaunay graph and RBF-MSA: pieces per increment at most.
    pub max_substeps: usize,
    /// RBF-MSA: background lattice cells along the sources' longest side.
    pub background_cells: usize,
    /// RBF-MSA: background lattice spacing (instead of cells).
    pub background_spacing: Option<f64>,
    /// RBF-MSA: the background's nodes (instead of a lattice).
    pub background: Option<Vec<[f64; 3]>>,
    /// RBF-MSA: refine the background where it misses a source by more than this
    /// times the largest displacement (0: never).
    pub background_tolerance: f64,
    /// Greedy RBF and RBF-MSA: carry the error left at the sources into the volume
    /// (Rendall and Allen's correction) rather than into the first cell off them.
    pub residual_correction: bool,
    /// Delaunay graph: interior nodes drawn from the mesh, moved by quaternion
    /// propagation, so a turn falls off over several graph elements (off: the
    /// graph of the sources alone, Liu et al.'s).
    pub graph_interior: bool,
}

impl Default for MethodOptions {
    fn default() -> Self {
        MethodOptions {
            torsion_coefficient: 1.0,
            decay_exponent: 2.0,
            smoothing_passes: 0,
            k1: 1.0,
            k2: 1.0,
            nu: 0.3,
            stiffness: "uniform".into(),
            stiffness_exponent: 1.0,
            diffusivity: "uniform".into(),
            diffusivity_exponent: 1.0,
            solver: "auto".into(),
            tolerance: 1e-10,
            kernel: "tps".into(),
            shape: 1.0,
            radius: None,
            poly: "linear".into(),
            greedy: None,
            max_centres: 10_000,
            weights: "witteveen".into(),
            power: 2.0,
            tree_tolerance: 0.0,
            rotations: "normals".into(),
            max_substeps: 64,
            background_cells: 16,
            background_spacing: None,
            background: None,
            background_tolerance: 1e-2,
            residual_correction: true,
            graph_interior: true,
        }
    }
}

impl MethodOptions {
    /// Set the option `key` (a field's name; `-` taken as `_`) from text, as a
    /// keyword argument or a config gives it: numbers parsed, `none` clears an
    /// optional value. The background's nodes are not text: set that field itself.
    pub fn set(&mut self, key: &str, value: &str) -> Result<(), OptionError> {
        let key = key.replace('-', "_");
        let v = value.trim();
        macro_rules! num {
            ($field:ident) => {{
                self.$field = v
                    .parse()
                    .map_err(|_| bad(stringify!($field), format!("{v:?} is not a number")))?
            }};
        }
        macro_rules! opt {
            ($field:ident) => {{
                self.$field =
                    if v.eq_ignore_ascii_case("none") {
                        None
                    } else {
                        Some(v.parse().map_err(|_| {
                            bad(stringify!($field), format!("{v:?} is not a number"))
                        })?)
                    }
            }};
        }
        match key.as_str() {
            "torsion_coefficient" => num!(torsion_coefficient),
            "decay_exponent" => num!(decay_exponent),
            "smoothing_passes" => num!(smoothing_passes),
            "k1" => num!(k1),
            "k2" => num!(k2),
            "nu" => num!(nu),
            "stiffness" => self.stiffness = v.into(),
            "stiffness_exponent" => num!(stiffness_exponent),
            "diffusivity" => self.diffusivity = v.into(),
            "diffusivity_exponent" => num!(diffusivity_exponent),
            "solver" => self.solver = v.into(),
            "tolerance" => num!(tolerance),
            "kernel" => self.kernel = v.into(),
            "shape" => num!(shape),
            "radius" => opt!(radius),
            "poly" => self.poly = v.into(),
            "greedy" => opt!(greedy),
            "max_centres" => num!(max_centres),
            "weights" => self.weights = v.into(),
            "power" => num!(power),
            "tree_tolerance" => num!(tree_tolerance),
            "rotations" => self.rotations = v.into(),
            "max_substeps" => num!(max_substeps),
            "background_cells" => num!(background_cells),
            "background_spacing" => opt!(background_spacing),
            "background_tolerance" => num!(background_tolerance),
            "residual_correction" => self.residual_correction = on_off("residual_correction", v)?,
            "graph_interior" => self.graph_interior = on_off("graph_interior", v)?,
            _ => return Err(bad("option", format!("{key:?} is not a method option"))),
        }
        Ok(())
    }
}

/// The method of `name` that moves what FFD boxes leave: `rbf` of `ffd+rbf`, or
/// `name` itself.
pub fn after_ffd(name: &str) -> &str {
    name.strip_prefix("ffd+").unwrap_or(name)
}

/// A switch's value: on or off (true, yes, 1; false, no, 0).
fn on_off(option: &'static str, v: &str) -> Result<bool, OptionError> {
    match v.to_ascii_lowercase().as_str() {
        "true" | "on" | "yes" | "1" => Ok(true),
        "false" | "off" | "no" | "0" => Ok(false),
        _ => Err(bad(option, format!("{v:?} is not on or off"))),
    }
}

/// An option with a value its method cannot take.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{option}: {message}")]
pub struct OptionError {
    /// The option's key (a [`MethodOptions`] field, or `method`).
    pub option: &'static str,
    pub message: String,
}

fn bad(option: &'static str, message: impl Into<String>) -> OptionError {
    OptionError {
        option,
        message: message.into(),
    }
}

fn non_negative(option: &'static str, value: f64) -> Result<f64, OptionError> {
    if value.is_finite() && value >= 0.0 {
        Ok(value)
    } else {
        Err(bad(
            option,
            format!("must be a finite number >= 0, not {value}"),
        ))
    }
}

/// A method ready to run: meshless (points and sources only), or one that works on
/// the mesh's cells.
#[derive(Debug, Clone)]
pub enum Choice {
    Meshless(Method),
    Connected(Physical, Solver),
}

impl Choice {
    /// The method `name` with `options`, for a mesh of `dimension`.
    pub fn new(
        name: &str,
        options: &MethodOptions,
        dimension: usize,
    ) -> Result<Choice, OptionError> {
        // `ffd+rbf`: the spec's FFD boxes move the boundary nodes in them (as
        // every spec with boxes does), and the method after the `+` the rest.
        let then = after_ffd(name);
        if then != name {
            if then == "ffd" || then.starts_with("ffd+") {
                return Err(bad("method", format!("{name}: ffd+ takes another method")));
            }
            return Choice::new(then, options, dimension);
        }
        if let Some(p) = physical(name, options)? {
            if !(options.nu > -1.0 && options.nu < 0.5) {
                return Err(bad(
                    "nu",
                    format!("must lie in (-1, 0.5), not {}", options.nu),
                ));
            }
            let iterations = 100_000;
            let solver = match parse::<SolverName>("solver", &options.solver)? {
                SolverName::Auto => Solver::Auto,
                SolverName::Direct => Solver::Direct,
                SolverName::Cg => Solver::Cg {
                    tolerance: options.tolerance,
                    max_iterations: iterations,
                },
                SolverName::Jacobi => Solver::Jacobi {
                    tolerance: options.tolerance,
                    max_iterations: iterations,
                },
            };
            return Ok(Choice::Connected(p, solver));
        }
        Ok(Choice::Meshless(meshless(name, options, dimension)?))
    }

    /// Whether the method turns sources with their boundary surface (IDW with
    /// rotations from the normals, quaternions), and so needs the facets.
    pub fn needs_facets(&self) -> bool {
        self.facets_wanted()
    }

    /// Give `motion` the mesh's boundary facets when this method needs them and it
    /// has none (done once before many morphs of one mesh, as a study does).
    pub fn add_facets(&self, mesh: &Mesh, motion: &mut BoundaryMotion) {
        if self.needs_facets() && motion.facets.is_empty() {
            motion.facets = crate::boundary_facets(mesh);
        }
    }

    fn facets_wanted(&self) -> bool {
        matches!(
            self,
            Choice::Meshless(Method::Idw {
                rotations: Rotations::Normals,
                ..
            }) | Choice::Connected(Physical::Quaternion, _)
        )
    }
}

fn physical(name: &str, o: &MethodOptions) -> Result<Option<Physical>, OptionError> {
    let chi = o.stiffness_exponent;
    let q = o.diffusivity_exponent;
    let Ok(name) = name.parse::<MethodName>() else {
        return Ok(None);
    };
    use MethodName as M;
    Ok(Some(match name {
        M::Elastic => Physical::Elastic {
            poisson: o.nu,
            stiffness: match parse::<StiffnessName>("stiffness", &o.stiffness)? {
                StiffnessName::Uniform => Stiffness::Uniform,
                StiffnessName::InverseVolume => Stiffness::InverseVolume { exponent: chi },
                StiffnessName::InverseDistance => Stiffness::InverseDistance { exponent: chi },
                StiffnessName::Masud => Stiffness::Masud,
                StiffnessName::StrainEnergy => Stiffness::StrainEnergy { exponent: chi },
            },
        },
        M::Laplacian => Physical::Laplacian {
            diffusivity: match parse::<DiffusivityName>("diffusivity", &o.diffusivity)? {
                DiffusivityName::Uniform => Diffusivity::Uniform,
                DiffusivityName::Distance => Diffusivity::Distance { exponent: q },
                DiffusivityName::DistanceQuadratic => {
                    Diffusivity::DistanceQuadratic { exponent: q }
                }
                DiffusivityName::DistanceExponential => {
                    Diffusivity::DistanceExponential { exponent: q }
                }
                DiffusivityName::InverseVolume => Diffusivity::InverseVolume { exponent: q },
            },
        },
        M::Spring => Physical::Spring,
        M::TorsionalSpring => Physical::TorsionalSpring,
        M::SemiTorsionalSpring => Physical::SemiTorsionalSpring {
            coefficient: non_negative("torsion_coefficient", o.torsion_coefficient)?,
        },
        M::BallVertexSpring => Physical::BallVertexSpring,
        M::Tfi => Physical::Tfi,
        M::Quaternion => Physical::Quaternion,
        M::AlgebraicDamping => Physical::AlgebraicDamping {
            exponent: non_negative("decay_exponent", o.decay_exponent)?,
            passes: o.smoothing_passes,
        },
        M::OrthoSemiTorsionalSpring => Physical::OrthoSemiTorsionalSpring {
            orthogonal: non_negative("k1", o.k1)?,
            torsional: non_negative("k2", o.k2)?,
        },
        M::Rbf | M::Idw | M::DelaunayGraph | M::RbfMsa | M::Ffd => return Ok(None),
    }))
}

fn meshless(name: &str, o: &MethodOptions, dimension: usize) -> Result<Method, OptionError> {
    let rbf = || -> Result<RbfSettings, OptionError> {
        Ok(RbfSettings {
            kernel: Kernel::new(parse("kernel", &o.kernel)?, o.shape, o.radius)
                .map_err(|e| bad("kernel", e))?,
            polynomial: parse("poly", &o.poly)?,
            dimension,
        })
    };
    use MethodName as M;
    match parse::<MethodName>("method", name)? {
        M::Rbf => Ok(Method::Rbf {
            settings: rbf()?,
            greedy: o.greedy.map(|tolerance| crate::greedy::GreedySettings {
                tolerance,
                max_centres: o.max_centres.max(1),
                residual_correction: o.residual_correction,
            }),
        }),
        M::Ffd => Ok(Method::Ffd),
        M::DelaunayGraph => Ok(Method::DelaunayGraph {
            dimension,
            max_substeps: o.max_substeps.max(1),
            interior: o.graph_interior,
        }),
        M::RbfMsa => {
            if let Some(h) = o.background_spacing {
                if !(h.is_finite() && h > 0.0) {
                    return Err(bad(
                        "background_spacing",
                        format!("must be a number > 0, not {h}"),
                    ));
                }
            }
            Ok(Method::RbfMsa {
                settings: crate::msa::MsaSettings {
                    rbf: rbf()?,
                    spacing: o.background_spacing,
                    cells: o.background_cells.max(1),
                    background: o.background.clone(),
                    max_substeps: o.max_substeps.max(1),
                    tolerance: non_negative("background_tolerance", o.background_tolerance)?,
                    residual_correction: o.residual_correction,
                },
            })
        }
        M::Idw => Ok(Method::Idw {
            weights: match parse::<WeightsName>("weights", &o.weights)? {
                WeightsName::Shepard => IdwWeights::Shepard { power: o.power },
                WeightsName::Witteveen => IdwWeights::WITTEVEEN,
            },
            tree_tolerance: o.tree_tolerance,
            rotations: parse("rotations", &o.rotations)?,
        }),
        m => Err(bad(
            "method",
            format!("{m} works on the mesh's cells, not on points alone"),
        )),
    }
}

/// The name `text` of option `option`, or the option's error listing the names.
fn parse<T: std::str::FromStr<Err = crate::names::UnknownName>>(
    option: &'static str,
    text: &str,
) -> Result<T, OptionError> {
    text.parse()
        .map_err(|e: crate::names::UnknownName| bad(option, e.to_string()))
}

/// What a morph gives: the moved points, the report, and the sparse solve's figures
/// for the methods that solve one.
pub type Morphed = (Vec<[f64; 3]>, MorphReport, Option<fem::SolveInfo>);

/// Morph `mesh` (its points `original`) by `choice` under `motion`: the meshless
/// driver, or the connectivity one on the mesh's cells (with per-cell `materials`
/// for elasticity when a deck gave them). The boundary facets are added to the
/// motion when the method needs them and the motion has none.
pub fn morph_mesh(
    mesh: &Mesh,
    original: &[[f64; 3]],
    choice: &Choice,
    motion: &BoundaryMotion,
    materials: Option<&[Option<fem::Material>]>,
    progress: &(dyn Fn(Progress) + Sync),
) -> Result<Morphed, MorphError> {
    morph_mesh_among(mesh, original, choice, motion, materials, progress, None)
}

/// [`morph_mesh`] as one of the processes sharing the morph (`share`, see
/// [`crate::shared`]); the connectivity methods' solves run in one process only.
pub fn morph_mesh_among(
    mesh: &Mesh,
    original: &[[f64; 3]],
    choice: &Choice,
    motion: &BoundaryMotion,
    materials: Option<&[Option<fem::Material>]>,
    progress: &(dyn Fn(Progress) + Sync),
    share: Option<crate::shared::Among>,
) -> Result<Morphed, MorphError> {
    if let (Choice::Connected(..), Some(_)) = (choice, share) {
        return Err(MorphError::input(
            "the methods that solve on the mesh's cells (elastic, laplacian, springs, ...) \
             run in one process, not shared among several"
                .into(),
        ));
    }
    let with_facets;
    let motion = match share {
        // A piece's own boundary includes its cut: the whole mesh's part of it,
        // found with every piece (each must take part, facets or none).
        Some(crate::shared::Among::Piece(piece)) if choice.needs_facets() => {
            let mut m = motion.clone();
            m.facets = crate::pieces::boundary_facets(mesh, &piece);
            with_facets = m;
            &with_facets
        }
        _ if choice.needs_facets() && motion.facets.is_empty() => {
            let mut m = motion.clone();
            choice.add_facets(mesh, &mut m);
            with_facets = m;
            &with_facets
        }
        _ => motion,
    };
    Ok(match choice {
        Choice::Meshless(m) => {
            let (points, report) = match share {
                None => crate::morph(original, motion, m, progress)?,
                Some(s) => crate::morph_among(original, motion, m, progress, s)?,
            };
            (points, report, None)
        }
        Choice::Connected(p, solver) => {
            let mut elements = fem::Elements::of(mesh);
            if let (Physical::Elastic { poisson, .. }, Some(materials)) = (p, materials) {
                if materials.iter().any(Option::is_some) {
                    elements.set_materials(materials, *poisson);
                }
            }
            if elements.simplices.is_empty() && elements.boxes.is_empty() {
                return Err(MorphError::input(format!(
                    "no {}D cells to work on",
                    mesh.dimension()
                )));
            }
            let (points, report, info) =
                crate::morph_connected(&elements, original, motion, p, *solver, progress)?;
            (points, report, Some(info))
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every option a method is said to read is one `MethodOptions::set` takes
    /// (RBF-MSA's background mesh, a file, excepted: it comes as points).
    #[test]
    fn every_method_reads_options_that_exist() {
        for m in MethodName::ALL {
            for key in m.options().iter().filter(|k| **k != "background") {
                let refused = MethodOptions::default()
                    .set(key, "1")
                    .err()
                    .is_some_and(|e| e.message.contains("is not a method option"));
                assert!(!refused, "{m}: {key}");
            }
        }
    }

    #[test]
    fn every_method_is_chosen_by_its_name() {
        let o = MethodOptions::default();
        for name in METHODS {
            assert!(Choice::new(name, &o, 3).is_ok(), "{name}");
        }
        let e = Choice::new("rfb", &o, 3).expect_err("unknown");
        assert_eq!(e.option, "method");
    }

    #[test]
    fn options_set_from_text() {
        let mut o = MethodOptions::default();
        o.set("kernel", "wendland-c2").expect("kernel");
        o.set("radius", "1.5").expect("radius");
        o.set("max-substeps", "8").expect("substeps");
        assert_eq!(
            (o.kernel.as_str(), o.radius, o.max_substeps),
            ("wendland-c2", Some(1.5), 8)
        );
        o.set("radius", "none").expect("none");
        assert_eq!(o.radius, None);
        assert_eq!(o.set("radius", "wide").expect_err("text").option, "radius");
        assert_eq!(
            o.set("colour", "red").expect_err("unknown").option,
            "option"
        );
    }

    #[test]
    fn a_bad_option_is_named_by_its_key() {
        let o = MethodOptions {
            stiffness: "stiff".into(),
            ..MethodOptions::default()
        };
        let e = Choice::new("elastic", &o, 3).expect_err("bad stiffness");
        assert_eq!(e.option, "stiffness");
        assert!(!e.to_string().contains("--"), "{e}");
        let o = MethodOptions {
            k2: -1.0,
            ..MethodOptions::default()
        };
        let e = Choice::new("ortho-semi-torsional-spring", &o, 3).expect_err("negative k2");
        assert_eq!(e.option, "k2");
    }
}

//! # meshmorph-morph
//!
//! Mesh deformation without remeshing: the boundary moves as prescribed and the
//! interior follows. This crate knows meshes ([`meshmorph_core::Mesh`]) and motions,
//! never files.
//!
//! - [`rbf`]: radial basis functions, every kernel in [`kernel`], with the
//!   polynomial term, dense (faer) or sparse (compact support) solvers, and greedy
//!   centre selection ([`greedy`]).
//! - [`idw`]: inverse distance weighting (Shepard; Witteveen / IDWarp weights).
//! - [`fem`]: the methods that use the mesh's connectivity: pseudo-solid
//!   elasticity, the Laplacian and the spring analogies of [`springs`]
//!   ([`morph_connected`] drives them).
//! - [`motion`]: what the boundary does ([`BoundaryMotion`]); [`spec`] reads it from
//!   the TOML motion spec; [`surface`] projects onto triangulated surfaces.
//! - [`morph`]: the driver. In each of `steps` increments the prescribed nodes (set A)
//!   drive the method. With sliding nodes (set B) it is the two-step strategy of the
//!   seed: B is first moved by the field built on A alone, projected onto its
//!   surface, and then A and B together drive every other node; B ends exactly on
//!   its surface and A exactly on its target. After a reduced method's fit (greedy
//!   RBF, RBF-MSA) the error it leaves at the sources is carried into the volume
//!   ([`correction`]) before the sources are set to their targets.
//!
//! # References
//! A. de Boer, M. van der Schoot, H. Bijl, "Mesh deformation based on radial basis
//! function interpolation", Computers & Structures 85 (2007) 784-795.
//! T. C. S. Rendall, C. B. Allen, "Efficient mesh motion using radial basis functions
//! with data reduction algorithms", J. Comput. Phys. 228 (2009) 6231-6249.

pub mod checks;
pub mod choose;
pub mod correction;
mod damping;
mod delaunay;
pub mod elements;
pub mod fem;
pub mod ffd;
pub mod graph;
pub mod greedy;
pub mod idw;
pub mod kernel;
pub(crate) mod linalg;
pub mod morpher;
pub mod motion;
pub mod msa;
pub mod names;
pub mod pieces;
mod quaternion;
pub mod rbf;
pub mod shared;
pub mod spec;
pub mod springs;
pub mod surface;
#[cfg(test)]
mod survey;
mod tfi;

use std::collections::BTreeMap;
use std::time::Instant;

pub use choose::{morph_mesh, Choice, MethodOptions, OptionError, METHODS};

pub use kernel::{Kernel, RadialKernel};
pub use motion::{BoundaryMotion, Motion, SlideSurface};
pub use rbf::{Polynomial, RbfInterpolant, RbfSettings};

/// Why a morph could not be done: the kind of failure (for a caller to act on),
/// what was wrong, and where, when known: the motion spec's group and the
/// increment of a morph in several. Messages name no command-line flag.
#[derive(Debug, Clone, PartialEq)]
pub struct MorphError {
    pub kind: ErrorKind,
    pub message: String,
    /// The motion spec's group (1-based) the error is in.
    pub group: Option<usize>,
    /// The increment that failed, as (step, steps), both 1-based.
    pub step: Option<(usize, usize)>,
}

/// What kind of failure a [`MorphError`] is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ErrorKind {
    /// The mesh or the motion cannot be morphed as given (no sources, a node out
    /// of range, no cells for a method that needs them).
    Input,
    /// The problem has no unique answer (fewer sources than the polynomial's
    /// terms, sources all on a line).
    IllPosed,
    /// A factorisation or solve broke down (a singular kernel matrix, a solve
    /// that did not converge).
    Singular,
    /// The motion spec is wrong (its TOML, a selector, a motion).
    Spec,
}

impl MorphError {
    fn of(kind: ErrorKind, message: String) -> MorphError {
        MorphError {
            kind,
            message,
            group: None,
            step: None,
        }
    }

    pub fn input(message: String) -> MorphError {
        Self::of(ErrorKind::Input, message)
    }

    pub fn ill_posed(message: String) -> MorphError {
        Self::of(ErrorKind::IllPosed, message)
    }

    pub fn singular(message: String) -> MorphError {
        Self::of(ErrorKind::Singular, message)
    }

    pub fn spec(message: String) -> MorphError {
        Self::of(ErrorKind::Spec, message)
    }

    /// The error, placed in the spec's `group` (1-based).
    pub fn in_group(mut self, group: usize) -> MorphError {
        self.group = Some(group);
        self
    }

    /// The error, placed in increment `step` of `steps` (unless already placed).
    pub fn at_step(mut self, step: usize, steps: usize) -> MorphError {
        if steps > 1 && self.step.is_none() {
            self.step = Some((step, steps));
        }
        self
    }
}

impl std::fmt::Display for MorphError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        if self.kind == ErrorKind::Spec {
            write!(f, "motion spec: ")?;
        }
        if let Some(g) = self.group {
            write!(f, "group {g}: ")?;
        }
        write!(f, "{}", self.message)?;
        if let Some((k, n)) = self.step {
            write!(f, " (step {k} of {n})")?;
        }
        Ok(())
    }
}

impl std::error::Error for MorphError {}

/// The method and its parameters.
#[derive(Debug, Clone)]
pub enum Method {
    Rbf {
        settings: RbfSettings,
        greedy: Option<greedy::GreedySettings>,
    },
    Idw {
        weights: idw::IdwWeights,
        /// The tree code's opening tolerance (0: direct evaluation).
        tree_tolerance: f64,
        rotations: Rotations,
    },
    /// Delaunay-graph mapping ([`graph`]).
    DelaunayGraph {
        dimension: usize,
        /// At most this many pieces per increment when the graph would invert.
        max_substeps: usize,
        /// Interior nodes drawn from the mesh and moved by quaternion propagation
        /// ([`graph`]'s `interior`), so a turn falls off over several elements.
        interior: bool,
    },
    /// RBF on a coarse background mesh ([`msa`]).
    RbfMsa { settings: msa::MsaSettings },
    /// Free-form deformation: every node moved by the motion's FFD boxes
    /// ([`ffd`]), no sources fitted.
    Ffd,
}

names::named! {
    /// Where IDW's per-source rotations come from (IDWarp's `useRotations`).
    pub enum Rotations: "rotation source" {
        /// Sources carry no rotation.
        None = "none",
        /// Only sources whose motion is a `rotate` carry its rotation.
        Motion = "motion",
        /// As `Motion`, and every other source on the boundary turns as its surface
        /// normal does in each increment (the smallest such rotation), so a deforming
        /// surface turns the nodes near it.
        Normals = "normals",
    }
}

impl Method {
    pub fn name(&self) -> &'static str {
        use names::MethodName as N;
        match self {
            Method::Rbf { .. } => N::Rbf,
            Method::Idw { .. } => N::Idw,
            Method::DelaunayGraph { .. } => N::DelaunayGraph,
            Method::RbfMsa { .. } => N::RbfMsa,
            Method::Ffd => N::Ffd,
        }
        .name()
    }

    /// Whether the driver carries the fit's error at the sources into the volume:
    /// the reduced methods, whose fit leaves one, unless turned off.
    pub fn corrects_residual(&self) -> bool {
        match self {
            Method::Rbf {
                greedy: Some(g), ..
            } => g.residual_correction,
            Method::RbfMsa { settings } => settings.residual_correction,
            _ => false,
        }
    }

    /// The parameters, for reports.
    pub fn parameters(&self) -> BTreeMap<String, String> {
        let mut p = BTreeMap::new();
        let kernel = |p: &mut BTreeMap<String, String>, settings: &RbfSettings| {
            p.insert("kernel".into(), settings.kernel.name().into());
            match settings.kernel {
                Kernel::WendlandC0(k) => p.insert("radius".into(), k.radius.to_string()),
                Kernel::WendlandC2(k) => p.insert("radius".into(), k.radius.to_string()),
                Kernel::WendlandC4(k) => p.insert("radius".into(), k.radius.to_string()),
                Kernel::WendlandC6(k) => p.insert("radius".into(), k.radius.to_string()),
                Kernel::Linear(k) => p.insert("shape".into(), k.shape.to_string()),
                Kernel::Cubic(k) => p.insert("shape".into(), k.shape.to_string()),
                Kernel::Quintic(k) => p.insert("shape".into(), k.shape.to_string()),
                Kernel::ThinPlateSpline(k) => p.insert("shape".into(), k.shape.to_string()),
                Kernel::Multiquadric(k) => p.insert("shape".into(), k.shape.to_string()),
                Kernel::InverseMultiquadric(k) => p.insert("shape".into(), k.shape.to_string()),
                Kernel::InverseQuadratic(k) => p.insert("shape".into(), k.shape.to_string()),
                Kernel::Gaussian(k) => p.insert("shape".into(), k.shape.to_string()),
            };
            p.insert("poly".into(), settings.polynomial.name().into());
        };
        match self {
            Method::DelaunayGraph {
                max_substeps,
                interior,
                ..
            } => {
                p.insert("max_substeps".into(), max_substeps.to_string());
                p.insert("graph_interior".into(), interior.to_string());
            }
            Method::RbfMsa { settings } => {
                kernel(&mut p, &settings.rbf);
                p.insert("max_substeps".into(), settings.max_substeps.to_string());
                p.insert(
                    "residual_correction".into(),
                    on_off(settings.residual_correction),
                );
                p.insert(
                    "background_tolerance".into(),
                    settings.tolerance.to_string(),
                );
                match (&settings.background, settings.spacing) {
                    (Some(b), _) => p.insert("background_nodes".into(), b.len().to_string()),
                    (None, Some(h)) => p.insert("background_spacing".into(), h.to_string()),
                    (None, None) => p.insert("background_cells".into(), settings.cells.to_string()),
                };
            }
            Method::Rbf { settings, greedy } => {
                kernel(&mut p, settings);
                if let Some(g) = greedy {
                    p.insert("greedy".into(), g.tolerance.to_string());
                    p.insert("max_centres".into(), g.max_centres.to_string());
                    p.insert("residual_correction".into(), on_off(g.residual_correction));
                }
            }
            Method::Idw {
                weights: w,
                tree_tolerance,
                rotations,
            } => match w {
                idw::IdwWeights::Shepard { power } => {
                    p.insert("rotations".into(), rotations.name().into());
                    p.insert("tree_tolerance".into(), tree_tolerance.to_string());
                    p.insert("weights".into(), "shepard".into());
                    p.insert("power".into(), power.to_string());
                }
                idw::IdwWeights::Witteveen {
                    a,
                    b,
                    alpha,
                    ldef_factor,
                } => {
                    p.insert("rotations".into(), rotations.name().into());
                    p.insert("tree_tolerance".into(), tree_tolerance.to_string());
                    p.insert("weights".into(), "witteveen".into());
                    p.insert("a".into(), a.to_string());
                    p.insert("b".into(), b.to_string());
                    p.insert("alpha".into(), alpha.to_string());
                    p.insert("ldef_factor".into(), ldef_factor.to_string());
                }
            },
            Method::Ffd => {}
        }
        p
    }
}

/// A field fitted to the sources' displacements.
pub enum Interpolant {
    Rbf(RbfInterpolant),
    Idw(idw::IdwInterpolant),
    Graph(graph::GraphInterpolant),
}

impl Interpolant {
    pub fn eval(&self, points: &[[f64; 3]], out: &mut [[f64; 3]]) {
        self.eval_among(points, out, None)
    }

    /// [`Interpolant::eval`] of this process's share of the points of a morph
    /// shared with others ([`shared`]): what is decided across all points is
    /// decided through `collective`.
    pub fn eval_among(
        &self,
        points: &[[f64; 3]],
        out: &mut [[f64; 3]],
        collective: Option<&dyn shared::Collective>,
    ) {
        match self {
            Interpolant::Rbf(r) => r.eval(points, out),
            Interpolant::Idw(i) => i.eval(points, out),
            Interpolant::Graph(g) => g.eval_among(points, out, collective),
        }
    }

    pub fn centres(&self) -> usize {
        match self {
            Interpolant::Rbf(r) => r.centres().len(),
            Interpolant::Idw(_) => 0,
            Interpolant::Graph(g) => g.centres,
        }
    }

    /// What the fit had to adapt to (an RBF whose sources span less than the
    /// mesh's dimension fits the polynomial of the subspace they span).
    pub fn note(&self) -> Option<String> {
        match self {
            Interpolant::Rbf(r) => r.note(),
            _ => None,
        }
    }

    /// Pieces the last evaluation split the motion into (graph methods; 0, not
    /// counted, for the others).
    pub fn pieces(&self) -> usize {
        match self {
            Interpolant::Graph(g) => g.substeps(),
            _ => 0,
        }
    }
}

/// Fit `method` to `displacements` at `sources`.
pub fn fit(
    method: &Method,
    sources: &[[f64; 3]],
    displacements: &[[f64; 3]],
) -> Result<Interpolant, MorphError> {
    fit_turning(method, sources, displacements, None, Volume::Whole(&[]))
}

/// The points a fit may draw nodes from (the Delaunay graph's interior nodes): the
/// whole mesh's, or this process's piece of them, every piece choosing together.
#[derive(Clone, Copy)]
pub enum Volume<'a> {
    Whole(&'a [[f64; 3]]),
    Piece(&'a [[f64; 3]], pieces::Piece<'a>),
}

/// [`fit`], with each source's rotation (as R - I) for the methods that use it
/// (IDW, the Delaunay graph's interior nodes), and `volume`, the points the field
/// will be evaluated at (the Delaunay graph draws its interior nodes from them).
pub fn fit_turning(
    method: &Method,
    sources: &[[f64; 3]],
    displacements: &[[f64; 3]],
    spins: Option<&[idw::Spin]>,
    volume: Volume,
) -> Result<Interpolant, MorphError> {
    match method {
        Method::Rbf {
            settings,
            greedy: None,
        } => Ok(Interpolant::Rbf(rbf::fit(
            settings,
            sources,
            displacements,
        )?)),
        Method::Rbf {
            settings,
            greedy: Some(g),
        } => Ok(Interpolant::Rbf(greedy::fit(
            settings,
            g,
            sources,
            displacements,
        )?)),
        Method::Idw {
            weights,
            tree_tolerance,
            ..
        } => Ok(Interpolant::Idw(idw::fit_with_rotations(
            *weights,
            sources,
            displacements,
            spins,
            *tree_tolerance,
        )?)),
        Method::DelaunayGraph {
            dimension,
            max_substeps,
            interior,
        } => {
            let (nodes, moved) = if *interior {
                graph::with_interior(*dimension, sources, displacements, spins, volume)?
            } else {
                (sources.to_vec(), displacements.to_vec())
            };
            Ok(Interpolant::Graph(graph::fit(
                *dimension,
                &nodes,
                &moved,
                *max_substeps,
            )?))
        }
        Method::RbfMsa { settings } => Ok(Interpolant::Graph(
            msa::fit(settings, sources, displacements)?.0,
        )),
        Method::Ffd => Err(MorphError::input(
            "FFD moves the nodes by its boxes and fits no field to sources".into(),
        )),
    }
}

/// What a morph did, for `--report`.
#[derive(Debug, Clone, Default, serde::Serialize)]
pub struct MorphReport {
    pub method: String,
    pub parameters: BTreeMap<String, String>,
    pub steps: usize,
    /// Prescribed (set A) and sliding (set B) nodes.
    pub sources: usize,
    pub sliding: usize,
    /// Centres the last fit used (all sources, or fewer with greedy selection).
    pub centres: usize,
    /// The largest |field - prescribed| at the sources, over all steps, before the
    /// sources are set to their targets.
    pub max_source_error: f64,
    /// Greedy RBF and RBF-MSA: the radius over which the sources' error was carried
    /// into the volume ([`correction`]), the largest over the steps; absent when
    /// the error was negligible or the correction is off.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub correction_radius: Option<f64>,
    /// Graph methods: the pieces the increments were split into so that no graph
    /// element inverted (one per increment when none would).
    #[serde(skip_serializing_if = "is_zero")]
    pub graph_pieces: usize,
    /// What the user should know about how the fit was made (sources that span
    /// less than the mesh's dimension, ...).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub notes: Vec<String>,
    /// Seconds per phase, summed over steps.
    pub seconds: BTreeMap<String, f64>,
}

fn on_off(on: bool) -> String {
    if on { "on" } else { "off" }.into()
}

fn is_zero(n: &usize) -> bool {
    *n == 0
}

fn add_time(report: &mut MorphReport, phase: &str, since: Instant) {
    *report.seconds.entry(phase.to_string()).or_default() += since.elapsed().as_secs_f64();
}

fn max_error(field: &[[f64; 3]], want: &[[f64; 3]]) -> f64 {
    field
        .iter()
        .zip(want)
        .map(|(a, b)| meshmorph_core::vec3::norm(meshmorph_core::vec3::sub(*a, *b)))
        .fold(0.0, f64::max)
}

/// What a morph is doing: the phase of an increment, 1-based, of `steps`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Progress {
    pub step: usize,
    pub steps: usize,
    pub phase: Phase,
}

/// The phases of one increment, in order.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Phase {
    /// Fitting the interpolant, or assembling and solving the connectivity system.
    Fit,
    /// Evaluating it at every node (meshless methods).
    Evaluate,
    /// The increment is done.
    Done,
}

impl Phase {
    pub fn name(self) -> &'static str {
        match self {
            Phase::Fit => "fit",
            Phase::Evaluate => "evaluate",
            Phase::Done => "done",
        }
    }
}

/// Morph `points` by `motion` with `method`; `progress` is called as each
/// increment's phases begin, and when it is done. Returns the new points (same
/// order) and a report.
pub fn morph(
    points: &[[f64; 3]],
    motion: &BoundaryMotion,
    method: &Method,
    progress: &(dyn Fn(Progress) + Sync),
) -> Result<(Vec<[f64; 3]>, MorphReport), MorphError> {
    placed_in_step(motion, progress, |progress| {
        morph_steps(points, motion, method, progress, None)
    })
}

/// [`morph`] as one of the processes sharing it ([`shared`]). Holding the whole
/// mesh ([`shared::Among::Owned`]), this process evaluates the field at its own
/// points only, and every process ends with every point's new position, the single
/// process's result; holding its piece ([`shared::Among::Piece`], with `points` and
/// `motion` as [`pieces::PieceMotion`] has them), it moves its piece's points as
/// the single process moves them.
pub fn morph_among(
    points: &[[f64; 3]],
    motion: &BoundaryMotion,
    method: &Method,
    progress: &(dyn Fn(Progress) + Sync),
    share: shared::Among,
) -> Result<(Vec<[f64; 3]>, MorphReport), MorphError> {
    placed_in_step(motion, progress, |progress| {
        morph_steps(points, motion, method, progress, Some(share))
    })
}

/// Run `work`, an incremental morph reporting to `progress`, and place an error in
/// the increment it was last heard of in.
fn placed_in_step<T>(
    motion: &BoundaryMotion,
    progress: &(dyn Fn(Progress) + Sync),
    work: impl FnOnce(&(dyn Fn(Progress) + Sync)) -> Result<T, MorphError>,
) -> Result<T, MorphError> {
    let last = std::sync::atomic::AtomicUsize::new(0);
    let heard = |p: Progress| {
        last.store(p.step, std::sync::atomic::Ordering::Relaxed);
        progress(p)
    };
    work(&heard).map_err(|e| match last.load(std::sync::atomic::Ordering::Relaxed) {
        0 => e,
        step => e.at_step(step, motion.steps.max(1)),
    })
}

fn morph_steps(
    points: &[[f64; 3]],
    motion: &BoundaryMotion,
    method: &Method,
    progress: &(dyn Fn(Progress) + Sync),
    share: Option<shared::Among>,
) -> Result<(Vec<[f64; 3]>, MorphReport), MorphError> {
    if let Method::Ffd = method {
        // An explicit map, cheap at every point: each process computes it whole.
        return ffd_morph(points, motion, progress);
    }
    let steps = motion.steps.max(1);
    checks::validate(points, motion)?;
    let mut report = MorphReport {
        method: method.name().into(),
        parameters: method.parameters(),
        steps,
        sources: motion.prescribed.len(),
        sliding: motion.sliding.len(),
        ..MorphReport::default()
    };
    let original = points.to_vec();
    let mut current = points.to_vec();
    let a_nodes: Vec<usize> = motion.prescribed.iter().map(|(n, _)| *n).collect();
    let b_nodes: Vec<usize> = motion.sliding.iter().map(|(n, _)| *n).collect();
    let mut increments = vec![[0.0; 3]; points.len()];
    // The points this process evaluates: its own and the sources (whose field
    // values the report and the residual correction need); all without a share.
    // A piece's process evaluates every point it holds.
    let owned = match share {
        Some(shared::Among::Owned(s)) => Some(s),
        _ => None,
    };
    let piece = match share {
        Some(shared::Among::Piece(p)) => Some(p),
        _ => None,
    };
    let evaluated: Option<Vec<usize>> = owned.map(|s| {
        let mut at: Vec<usize> = s.own.to_vec();
        at.extend(&a_nodes);
        at.extend(&b_nodes);
        at.sort_unstable();
        at.dedup();
        at
    });
    let collective = share.map(|s| s.collective());
    for step in 1..=steps {
        let t = step as f64 / steps as f64;
        let targets: Vec<[f64; 3]> = motion
            .prescribed
            .iter()
            .map(|(n, m)| m.at(original[*n], t))
            .collect();
        let a_pos: Vec<[f64; 3]> = a_nodes.iter().map(|&n| current[n]).collect();
        let a_disp: Vec<[f64; 3]> = targets
            .iter()
            .zip(&a_pos)
            .map(|(t, p)| meshmorph_core::vec3::sub(*t, *p))
            .collect();
        let spins = source_spins(method, motion, &current, &a_nodes, &targets, piece);
        let volume = match piece {
            None => Volume::Whole(&current),
            Some(p) => Volume::Piece(&current, p),
        };
        let started = Instant::now();
        let phase = |phase| progress(Progress { step, steps, phase });
        phase(Phase::Fit);
        let first = fit_turning(method, &a_pos, &a_disp, spins.as_deref(), volume)?;
        add_time(&mut report, "fit", started);
        let (field, sources, wanted) = if b_nodes.is_empty() {
            (first, a_pos, a_disp)
        } else {
            // Two-step: move B with A's field, put it back on its surface, then fit A
            // and B together.
            let started = Instant::now();
            let b_pos: Vec<[f64; 3]> = b_nodes.iter().map(|&n| current[n]).collect();
            let mut b_moved = vec![[0.0; 3]; b_pos.len()];
            first.eval(&b_pos, &mut b_moved);
            let b_disp: Vec<[f64; 3]> = motion
                .sliding
                .iter()
                .zip(b_pos.iter().zip(&b_moved))
                .map(|((_, s), (p, d))| {
                    let moved = [p[0] + d[0], p[1] + d[1], p[2] + d[2]];
                    meshmorph_core::vec3::sub(motion.surfaces[*s].project(moved), *p)
                })
                .collect();
            add_time(&mut report, "slide", started);
            let started = Instant::now();
            let mut sources = a_pos;
            sources.extend_from_slice(&b_pos);
            let mut wanted = a_disp;
            wanted.extend_from_slice(&b_disp);
            let both_spins = spins.as_ref().map(|s| {
                let mut all = s.clone();
                all.resize(sources.len(), [[0.0; 3]; 3]);
                all
            });
            let both = fit_turning(method, &sources, &wanted, both_spins.as_deref(), volume)?;
            add_time(&mut report, "fit", started);
            (both, sources, wanted)
        };
        report.centres = field.centres();
        if let Some(note) = field.note() {
            if !report.notes.contains(&note) {
                report.notes.push(note);
            }
        }
        let started = Instant::now();
        phase(Phase::Evaluate);
        match &evaluated {
            // Alone, or a piece's process: every point held (a piece's choices made
            // with the other pieces).
            None => field.eval_among(&current, &mut increments, collective),
            Some(at) => {
                let here: Vec<[f64; 3]> = at.iter().map(|&i| current[i]).collect();
                let mut moved = vec![[0.0; 3]; at.len()];
                field.eval_among(&here, &mut moved, collective);
                for (&i, d) in at.iter().zip(moved) {
                    increments[i] = d;
                }
            }
        }
        add_time(&mut report, "evaluate", started);
        report.graph_pieces += field.pieces();
        let source_field: Vec<[f64; 3]> = a_nodes
            .iter()
            .chain(&b_nodes)
            .map(|&n| increments[n])
            .collect();
        report.max_source_error = report
            .max_source_error
            .max(max_error(&source_field, &wanted));
        if method.corrects_residual() {
            let started = Instant::now();
            let errors: Vec<[f64; 3]> = wanted
                .iter()
                .zip(&source_field)
                .map(|(w, f)| meshmorph_core::vec3::sub(*w, *f))
                .collect();
            let scale = wanted
                .iter()
                .map(|w| meshmorph_core::vec3::norm(*w))
                .fold(0.0, f64::max);
            let radius = match &evaluated {
                None => correction::correct(&current, &mut increments, &sources, &errors, scale),
                Some(at) => {
                    let here: Vec<[f64; 3]> = at.iter().map(|&i| current[i]).collect();
                    let mut moved: Vec<[f64; 3]> = at.iter().map(|&i| increments[i]).collect();
                    let r = correction::correct(&here, &mut moved, &sources, &errors, scale);
                    for (&i, d) in at.iter().zip(moved) {
                        increments[i] = d;
                    }
                    r
                }
            };
            if let Some(r) = radius {
                report.correction_radius = Some(report.correction_radius.unwrap_or(0.0).max(r));
            }
            add_time(&mut report, "correct", started);
        }
        match &evaluated {
            None => {
                for (p, d) in current.iter_mut().zip(&increments) {
                    for k in 0..3 {
                        p[k] += d[k];
                    }
                }
            }
            Some(at) => {
                for &i in at {
                    for k in 0..3 {
                        current[i][k] += increments[i][k];
                    }
                }
            }
        }
        // Sources end exactly where they must.
        for ((n, _), target) in motion.prescribed.iter().zip(&targets) {
            current[*n] = *target;
        }
        for (n, s) in &motion.sliding {
            current[*n] = motion.surfaces[*s].project(current[*n]);
        }
        if let Some(s) = owned {
            let started = Instant::now();
            let own: Vec<[f64; 3]> = s.own.iter().map(|&i| current[i]).collect();
            s.gather.gather(&own, &mut current);
            add_time(&mut report, "exchange", started);
        }
        progress(Progress {
            step,
            steps,
            phase: Phase::Done,
        });
    }
    Ok((current, report))
}

/// Every node moved by the motion's FFD boxes at once (the map is explicit: no
/// increments, no sources).
fn ffd_morph(
    points: &[[f64; 3]],
    motion: &BoundaryMotion,
    progress: &(dyn Fn(Progress) + Sync),
) -> Result<(Vec<[f64; 3]>, MorphReport), MorphError> {
    if motion.ffd.is_empty() {
        return Err(MorphError::spec(
            "the ffd method needs [[ffd]] boxes in the motion spec".into(),
        ));
    }
    let started = Instant::now();
    progress(Progress {
        step: 1,
        steps: 1,
        phase: Phase::Evaluate,
    });
    let moved = ffd::deform(&motion.ffd, points);
    let out: Vec<[f64; 3]> = points
        .iter()
        .zip(&moved)
        .map(|(p, d)| [p[0] + d[0], p[1] + d[1], p[2] + d[2]])
        .collect();
    let mut report = MorphReport {
        method: Method::Ffd.name().into(),
        steps: 1,
        sources: motion.prescribed.len(),
        ..MorphReport::default()
    };
    report
        .parameters
        .insert("boxes".into(), motion.ffd.len().to_string());
    add_time(&mut report, "evaluate", started);
    progress(Progress {
        step: 1,
        steps: 1,
        phase: Phase::Done,
    });
    Ok((out, report))
}

/// Per prescribed source, its rotation in this increment (as R - I), for the methods
/// that use one (IDW, as IDWarp does): a `rotate` motion's own, or with
/// [`Rotations::Normals`] the turn of the boundary normal from the current positions
/// to the increment's targets. `None` when no source turns.
fn source_spins(
    method: &Method,
    motion: &BoundaryMotion,
    current: &[[f64; 3]],
    a_nodes: &[usize],
    targets: &[[f64; 3]],
    piece: Option<pieces::Piece>,
) -> Option<Vec<idw::Spin>> {
    let rotations = match method {
        Method::Idw { rotations, .. } => rotations,
        Method::DelaunayGraph { interior: true, .. } => &Rotations::Normals,
        _ => return None,
    };
    let steps = motion.steps.max(1);
    let mut spins: Vec<Option<idw::Spin>> = motion
        .prescribed
        .iter()
        .map(|(_, m)| match rotations {
            Rotations::None => None,
            _ => m.step_spin(steps),
        })
        .collect();
    // A piece may hold none of the boundary's facets and still share the sum.
    if *rotations == Rotations::Normals && (piece.is_some() || !motion.facets.is_empty()) {
        let before = motion::facet_normals(current, &motion.facets);
        let mut moved = current.to_vec();
        for (&n, t) in a_nodes.iter().zip(targets) {
            moved[n] = *t;
        }
        let after = motion::facet_normals(&moved, &motion.facets);
        let mut at_sources: Vec<[f64; 3]> = a_nodes.iter().map(|&n| before[n]).collect();
        at_sources.extend(a_nodes.iter().map(|&n| after[n]));
        // Each facet is one piece's: a source's normal is the sum of the pieces'.
        if let Some(p) = piece {
            let flat = at_sources.as_flattened_mut();
            pieces::sum(p.collective, flat);
        }
        let (before, after) = at_sources.split_at(a_nodes.len());
        for ((spin, b), a) in spins.iter_mut().zip(before).zip(after) {
            if spin.is_none() {
                *spin = motion::turn_between(*b, *a);
            }
        }
    }
    spins
        .iter()
        .any(Option::is_some)
        .then(|| spins.iter().map(|s| s.unwrap_or([[0.0; 3]; 3])).collect())
}

/// Nodes on the mesh's boundary: the corners of faces of 3D cells that no other
/// cell shares, or in a 2D mesh the ends of edges used by one cell only.
pub fn boundary_nodes(mesh: &meshmorph_core::Mesh) -> Vec<bool> {
    let mut on = vec![false; mesh.points().len()];
    for f in boundary_facets(mesh) {
        for n in f {
            on[n] = true;
        }
    }
    on
}

/// The mesh's boundary facets, oriented as their cells give them: faces of 3D cells
/// that no other cell shares, or in a 2D mesh the edges used by one cell only.
pub fn boundary_facets(mesh: &meshmorph_core::Mesh) -> Vec<Vec<usize>> {
    if mesh.dimension() == 3 && mesh.cells().iter().any(|b| b.cell_type().dimension() == 3) {
        return meshmorph_core::surface::boundary_faces(mesh);
    }
    // Per undirected edge: its count and its first orientation.
    let mut edges: std::collections::HashMap<(usize, usize), (usize, usize, usize)> =
        std::collections::HashMap::new();
    for b in mesh.cells() {
        if b.cell_type().dimension() != 2 {
            continue;
        }
        let corners = b.cell_type().corner_count().unwrap_or(usize::MAX);
        for c in b.iter() {
            let k = corners.min(c.len());
            for j in 0..k {
                let (p, q) = (c[j], c[(j + 1) % k]);
                edges.entry((p.min(q), p.max(q))).or_insert((0, p, q)).0 += 1;
            }
        }
    }
    let mut facets: Vec<Vec<usize>> = edges
        .into_values()
        .filter(|&(n, _, _)| n == 1)
        .map(|(_, p, q)| vec![p, q])
        .collect();
    facets.sort_unstable();
    facets
}

/// The driver for the connectivity-based methods ([`fem`]): the same increments and
/// two-step sliding as [`morph`], each step one (or, with sliding nodes, two)
/// sparse solves on the mesh as it stands after the step before.
pub fn morph_connected(
    elements: &fem::Elements,
    points: &[[f64; 3]],
    motion: &BoundaryMotion,
    method: &fem::Physical,
    solver: fem::Solver,
    progress: &(dyn Fn(Progress) + Sync),
) -> Result<(Vec<[f64; 3]>, MorphReport, fem::SolveInfo), MorphError> {
    placed_in_step(motion, progress, |progress| {
        morph_connected_steps(elements, points, motion, method, solver, progress)
    })
}

fn morph_connected_steps(
    elements: &fem::Elements,
    points: &[[f64; 3]],
    motion: &BoundaryMotion,
    method: &fem::Physical,
    solver: fem::Solver,
    progress: &(dyn Fn(Progress) + Sync),
) -> Result<(Vec<[f64; 3]>, MorphReport, fem::SolveInfo), MorphError> {
    let steps = motion.steps.max(1);
    checks::validate(points, motion)?;
    let name = match method {
        fem::Physical::Elastic { .. } => "elastic",
        fem::Physical::Laplacian { .. } => "laplacian",
        fem::Physical::Spring => "spring",
        fem::Physical::TorsionalSpring => "torsional-spring",
        fem::Physical::SemiTorsionalSpring { .. } => "semi-torsional-spring",
        fem::Physical::BallVertexSpring => "ball-vertex-spring",
        fem::Physical::OrthoSemiTorsionalSpring { .. } => "ortho-semi-torsional-spring",
        fem::Physical::AlgebraicDamping { .. } => "algebraic-damping",
        fem::Physical::Tfi => "tfi",
        fem::Physical::Quaternion => "quaternion",
    };
    let mut parameters = BTreeMap::new();
    match method {
        fem::Physical::Elastic { poisson, stiffness } => {
            parameters.insert("nu".into(), poisson.to_string());
            parameters.insert("stiffness".into(), format!("{stiffness:?}"));
        }
        fem::Physical::Laplacian { diffusivity } => {
            parameters.insert("diffusivity".into(), format!("{diffusivity:?}"));
        }
        fem::Physical::SemiTorsionalSpring { coefficient } => {
            parameters.insert("c".into(), coefficient.to_string());
        }
        fem::Physical::OrthoSemiTorsionalSpring {
            orthogonal,
            torsional,
        } => {
            parameters.insert("k1".into(), orthogonal.to_string());
            parameters.insert("k2".into(), torsional.to_string());
        }
        fem::Physical::AlgebraicDamping { exponent, passes } => {
            parameters.insert("decay_exponent".into(), exponent.to_string());
            parameters.insert("smoothing_passes".into(), passes.to_string());
        }
        fem::Physical::Spring
        | fem::Physical::TorsionalSpring
        | fem::Physical::BallVertexSpring
        | fem::Physical::Quaternion
        | fem::Physical::Tfi => {}
    }
    parameters.insert("solver".into(), format!("{solver:?}"));
    let mut report = MorphReport {
        method: name.into(),
        parameters,
        steps,
        sources: motion.prescribed.len(),
        sliding: motion.sliding.len(),
        centres: 0,
        ..MorphReport::default()
    };
    let original = points.to_vec();
    let mut current = points.to_vec();
    let mut info = fem::SolveInfo::default();
    for step in 1..=steps {
        progress(Progress {
            step,
            steps,
            phase: Phase::Fit,
        });
        let t = step as f64 / steps as f64;
        let mut known: Vec<Option<[f64; 3]>> = vec![None; points.len()];
        let targets: Vec<[f64; 3]> = motion
            .prescribed
            .iter()
            .map(|(n, m)| m.at(original[*n], t))
            .collect();
        for ((n, _), target) in motion.prescribed.iter().zip(&targets) {
            known[*n] = Some(meshmorph_core::vec3::sub(*target, current[*n]));
        }
        let started = Instant::now();
        let solve = |known: &[Option<[f64; 3]>]| match method {
            fem::Physical::Quaternion => {
                quaternion::solve(&current, elements, known, &motion.facets, solver)
            }
            _ => fem::solve(method, solver, &current, elements, known),
        };
        let (mut d, mut i) = solve(&known)?;
        if !motion.sliding.is_empty() {
            // Two-step: B moved by the solve on A alone, put back on its surface, then
            // A and B together.
            for (n, s) in &motion.sliding {
                let p = current[*n];
                let moved = [p[0] + d[*n][0], p[1] + d[*n][1], p[2] + d[*n][2]];
                known[*n] = Some(meshmorph_core::vec3::sub(
                    motion.surfaces[*s].project(moved),
                    p,
                ));
            }
            (d, i) = solve(&known)?;
        }
        add_time(&mut report, "solve", started);
        info.max_reaction = info.max_reaction.max(i.max_reaction);
        info.unknowns = i.unknowns;
        info.direct = i.direct;
        info.iterations += i.iterations;
        let err = known
            .iter()
            .zip(&d)
            .filter_map(|(k, x)| k.map(|k| meshmorph_core::vec3::sub(k, *x)))
            .map(|e| (e[0] * e[0] + e[1] * e[1] + e[2] * e[2]).sqrt())
            .fold(0.0, f64::max);
        report.max_source_error = report.max_source_error.max(err);
        for (p, x) in current.iter_mut().zip(&d) {
            for k in 0..3 {
                p[k] += x[k];
            }
        }
        for ((n, _), target) in motion.prescribed.iter().zip(&targets) {
            current[*n] = *target;
        }
        for (n, s) in &motion.sliding {
            current[*n] = motion.surfaces[*s].project(current[*n]);
        }
        progress(Progress {
            step,
            steps,
            phase: Phase::Done,
        });
    }
    Ok((current, report, info))
}

#[cfg(test)]
mod tests {
    use super::*;
    use meshmorph_core::{CellBlock, CellType, Mesh, MeshParts};

    /// A unit square of n x n quads.
    fn square(n: usize) -> Mesh {
        let m = n + 1;
        let points: Vec<[f64; 3]> = (0..m * m)
            .map(|k| [(k % m) as f64 / n as f64, (k / m) as f64 / n as f64, 0.0])
            .collect();
        let mut conn = Vec::new();
        for j in 0..n {
            for i in 0..n {
                let at = |i: usize, j: usize| j * m + i;
                conn.extend([at(i, j), at(i + 1, j), at(i + 1, j + 1), at(i, j + 1)]);
            }
        }
        Mesh::try_new(MeshParts {
            points,
            cells: vec![CellBlock::new(CellType::Quad, conn).expect("quads")],
            ..MeshParts::default()
        })
        .expect("mesh")
    }

    #[test]
    fn the_smallest_turn_takes_one_direction_to_the_other() {
        let spin = motion::turn_between([2.0, 0.0, 0.0], [0.0, 0.0, 3.0]).expect("turn");
        // (R - I) x = z - x for the unit x.
        let applied: Vec<f64> = (0..3).map(|i| spin[i][0]).collect();
        for (a, b) in applied.iter().zip([-1.0, 0.0, 1.0]) {
            assert!((a - b).abs() < 1e-15, "{applied:?}");
        }
        // The axis x cross z = -y is left alone.
        assert!((0..3).all(|i| spin[i][1].abs() < 1e-15));
        assert!(motion::turn_between([1.0, 0.0, 0.0], [-1.0, 0.0, 0.0]).is_none());
    }

    /// The whole boundary of a square turned 20 degrees, given as plain
    /// displacements: with rotations from the normals every interior node turns
    /// rigidly too (exactly, as IDW with rotations reproduces a rigid motion); without
    /// them the interior lags.
    #[test]
    fn idw_turns_with_the_boundary_normals() {
        let mesh = square(10);
        let facets = boundary_facets(&mesh);
        assert_eq!(facets.len(), 40, "boundary edges");
        let on = boundary_nodes(&mesh);
        let (c, s) = (20f64.to_radians().cos(), 20f64.to_radians().sin());
        let turned = |p: [f64; 3]| {
            let (x, y) = (p[0] - 0.5, p[1] - 0.5);
            [0.5 + c * x - s * y, 0.5 + s * x + c * y, 0.0]
        };
        let points = mesh.points();
        let prescribed: Vec<(usize, Motion)> = (0..points.len())
            .filter(|&n| on[n])
            .map(|n| {
                (
                    n,
                    Motion::Displacement(meshmorph_core::vec3::sub(turned(points[n]), points[n])),
                )
            })
            .collect();
        assert_eq!(prescribed.len(), 40);
        let motion = BoundaryMotion {
            prescribed,
            steps: 1,
            facets,
            ..BoundaryMotion::default()
        };
        let deviation = |rotations: Rotations| {
            let method = Method::Idw {
                weights: idw::IdwWeights::WITTEVEEN,
                tree_tolerance: 0.0,
                rotations,
            };
            let (moved, _) = morph(points, &motion, &method, &|_| {}).expect("morph");
            moved
                .iter()
                .zip(points)
                .map(|(m, p)| {
                    let t = turned(*p);
                    ((m[0] - t[0]).powi(2) + (m[1] - t[1]).powi(2)).sqrt()
                })
                .fold(0.0, f64::max)
        };
        let with = deviation(Rotations::Normals);
        let without = deviation(Rotations::None);
        assert!(with < 1e-12, "with normals: {with:e}");
        assert!(without > 1e-2, "without rotations: {without:e}");
        // Only `rotate` motions turn sources under Rotations::Motion: none here.
        assert!((deviation(Rotations::Motion) - without).abs() < 1e-15);
    }
}

#[cfg(test)]
mod error_tests {
    use super::*;

    /// An error met in the second of three increments says so, and keeps its kind.
    #[test]
    fn an_error_is_placed_in_the_increment_it_happened_in() {
        let motion = BoundaryMotion {
            steps: 3,
            ..BoundaryMotion::default()
        };
        let e = placed_in_step(&motion, &|_| {}, |progress| -> Result<(), MorphError> {
            for step in 1..=2 {
                progress(Progress {
                    step,
                    steps: 3,
                    phase: Phase::Fit,
                });
            }
            Err(MorphError::singular("the kernel matrix is singular".into()))
        })
        .expect_err("fails");
        assert_eq!(e.kind, ErrorKind::Singular);
        assert_eq!(e.step, Some((2, 3)));
        assert_eq!(e.to_string(), "the kernel matrix is singular (step 2 of 3)");
    }

    /// A spec error in the second group is a Spec error placed in group 2.
    #[test]
    fn a_spec_error_names_its_group() {
        let text = "[[group]]\nselect = { ids = [1] }\nmotion = \"fixed\"\n\
                    [[group]]\nselect = { ids = [2] }\n";
        let e = spec::MotionSpec::from_toml(text).expect_err("group 2 has no motion");
        assert_eq!(e.kind, ErrorKind::Spec);
        assert_eq!(e.group, Some(2));
        assert!(e.to_string().starts_with("motion spec: group 2: "), "{e}");
    }
}

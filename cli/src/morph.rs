//! `meshmorph morph`: read, resolve the motion (a spec, or what the file states: a
//! deck's SPC/SPCD), morph, report quality before and after, write (in place through
//! the format's [`Source`](meshmorph_core::Source) when the output keeps the input's
//! format). Wiring only: the work is in meshmorph-api, meshmorph-morph and
//! meshmorph-quality.

use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

use anyhow::{anyhow, bail, Context};
use meshmorph_core::Mesh;
use meshmorph_io::{OutputId, Outputs, Registry};
use meshmorph_morph::fem;
use meshmorph_morph::{BoundaryMotion, Choice, Method, MethodOptions};
use serde::Serialize;

/// A switch's default as `--help` shows it (the switches take on/off, yes/no,
/// true/false).
fn on_off(on: bool) -> &'static str {
    if on {
        "on"
    } else {
        "off"
    }
}

#[derive(clap::Args, Debug, Clone)]
pub struct MorphArgs {
    /// The mesh to morph (a Nastran deck drives itself through its SPC/SPCD cards).
    pub input: PathBuf,
    /// Where the morphed mesh goes (format from the extension).
    #[arg(short = 'o', long = "output", required_unless_present = "in_place")]
    pub output: Option<PathBuf>,
    /// Write beside the input as NAME.morphed.EXT (unless -o says where), in the
    /// input's own format: a deck or a Fluent case with only its coordinates changed.
    #[arg(long)]
    pub in_place: bool,
    /// Allow the output to be the input file itself (with --in-place and no -o:
    /// write over the input).
    #[arg(long)]
    pub overwrite: bool,
    /// rbf, idw, delaunay-graph (Liu et al.), rbf-msa (RBF on a background mesh),
    /// quaternion (Samareh's quaternion propagation), elastic (pseudo-solid FEM),
    /// laplacian, spring (Batina),
    /// torsional-spring (Farhat; Degand and Farhat in 3D), semi-torsional-spring (Zeng and Ethier),
    /// ball-vertex-spring (Bottasso), ortho-semi-torsional-spring (Markou),
    /// algebraic-damping (Zhao and Forhad), tfi (transfinite interpolation of a
    /// structured grid, .vts or legacy STRUCTURED_GRID) or ffd (every node moved by
    /// the spec's [[ffd]] boxes, Sederberg and Parry). ffd+METHOD (ffd+rbf): the
    /// boxes move the boundary nodes in them and METHOD the rest, as any method
    /// does with a spec that has boxes.
    #[arg(long, default_value = "rbf")]
    pub method: String,
    #[command(flatten)]
    pub how: MethodArgs,
    /// The motion spec (TOML); without it a Nastran deck's SPC/SPC1 nodes are the
    /// sources, moved by its SPCD cards (0 where none).
    #[arg(long, value_name = "SPEC.toml")]
    pub motion: Option<PathBuf>,
    /// The SPC set to use when the deck has several.
    #[arg(long, value_name = "SID")]
    pub spc_set: Option<u64>,
    /// Increments for large motions (overrides the spec's `steps`).
    #[arg(long)]
    pub steps: Option<usize>,
    /// Write every node's displacement as Nastran's DISPLACEMENT VECTOR table.
    #[arg(long, value_name = "FILE")]
    pub f06: Option<PathBuf>,
    /// Write a JSON report: method, parameters, sources, centres, errors, quality,
    /// time per phase.
    #[arg(long, value_name = "FILE.json")]
    pub report: Option<PathBuf>,
    /// Resolve the motion, print each group's node count and write the mesh with a
    /// point array `group` (the 1-based group that moves each node, 0 for free
    /// nodes) for ParaView; solve nothing.
    #[arg(long)]
    pub dry_run: bool,
    /// Verify the output once written, against REFERENCE (auto, pyvista, vtk,
    /// paraview or meshio; see `meshmorph verify`): a difference is a failure (exit 1).
    #[arg(long, value_name = "REFERENCE", num_args = 0..=1, default_missing_value = "auto",
          value_parser = clap::builder::PossibleValuesParser::new(crate::verify::reference_names()))]
    pub verify: Option<String>,
    /// Print the JSON report (as --report writes it) on standard output.
    #[arg(long)]
    pub json: bool,
    /// Write a self-contained HTML report: the mesh before and after (scaled
    /// Jacobian, inverted cells outlined), the displacement, quality histograms
    /// before and after, and the report's figures.
    #[arg(long, value_name = "FILE.html")]
    pub html: Option<PathBuf>,
    /// Exit 0 even when the result has inverted cells.
    #[arg(long)]
    pub allow_inverted: bool,
    /// Input format (overrides the extension): see `meshmorph formats`.
    #[arg(long)]
    pub from: Option<String>,
    /// Output format (overrides the extension): see `meshmorph formats`.
    #[arg(long)]
    pub to: Option<String>,
    /// Write option KEY=VALUE (see `meshmorph formats`).
    #[arg(short = 'O', long = "option", value_name = "KEY=VALUE")]
    pub options: Vec<String>,
    /// Read option KEY=VALUE.
    #[arg(short = 'I', long = "read-option", value_name = "KEY=VALUE")]
    pub read_options: Vec<String>,
}

impl MorphArgs {
    /// Whether a report of the run (`--report`, `--json`, `--html`) shows the
    /// distortion, which takes a pass over every cell.
    fn reports_distortion(&self) -> bool {
        self.report.is_some() || self.json || self.html.is_some()
    }
}

/// Whether the option `id` is no method option, or one that some method of
/// `methods` uses (an unknown method is reported by its own check).
pub(crate) fn option_applies(id: &str, methods: &[String]) -> bool {
    use meshmorph_morph::names::MethodName;
    // Clap's ids are the fields of [`MethodArgs`], named as the library's options.
    let is_method_option = MethodName::ALL.iter().any(|m| m.options().contains(&id));
    !is_method_option
        || methods.iter().any(|m| {
            m.parse::<MethodName>()
                .map_or(true, |m| m.options().contains(&id))
        })
}

/// The library's defaults: each flag's default is its option's there.
static DEFAULTS: std::sync::LazyLock<MethodOptions> =
    std::sync::LazyLock::new(MethodOptions::default);

/// The options of the methods, shared by `morph` and `study`.
#[derive(clap::Args, Debug, Clone)]
pub struct MethodArgs {
    /// Semi-torsional springs' coefficient c: edge stiffness (1/L)(1 + c sum 1/sin^2)
    /// over the angles facing the edge.
    #[arg(long = "torsion-coefficient", value_name = "C", default_value_t = DEFAULTS.torsion_coefficient)]
    pub torsion_coefficient: f64,
    /// Algebraic damping: the exponent q of the decay (1 - s)^q.
    #[arg(long, default_value_t = DEFAULTS.decay_exponent, value_name = "Q")]
    pub decay_exponent: f64,
    /// Algebraic damping: smoothing sweeps after the damped copy.
    #[arg(long, default_value_t = DEFAULTS.smoothing_passes, value_name = "N")]
    pub smoothing_passes: usize,
    /// Ortho-semi-torsional springs: k1 scales the vertex-to-face springs.
    #[arg(long, default_value_t = DEFAULTS.k1)]
    pub k1: f64,
    /// Ortho-semi-torsional springs: k2, the semi-torsional coefficient of the edges.
    #[arg(long, default_value_t = DEFAULTS.k2)]
    pub k2: f64,
    /// Poisson's ratio of the pseudo-solid (elastic).
    #[arg(long, default_value_t = DEFAULTS.nu)]
    pub nu: f64,
    /// Elastic stiffness: uniform, inverse-volume (E = (V_mean/V)^chi),
    /// inverse-distance (E = (L/d)^chi, d to the nearest prescribed node), masud
    /// (E = 1 + (1 - V_min/V_max) V_max/V) or strain-energy (Hsu: a uniform solve,
    /// then E = (psi/psi_mean)^chi from each element's strain energy density).
    #[arg(long, default_value_t = DEFAULTS.stiffness.clone())]
    pub stiffness: String,
    /// The exponent chi of --stiffness.
    #[arg(long, default_value_t = DEFAULTS.stiffness_exponent, value_name = "CHI")]
    pub stiffness_exponent: f64,
    /// Laplacian diffusivity: uniform, distance, distance-quadratic,
    /// distance-exponential or inverse-volume.
    #[arg(long, default_value_t = DEFAULTS.diffusivity.clone())]
    pub diffusivity: String,
    /// The exponent q of --diffusivity.
    #[arg(long, default_value_t = DEFAULTS.diffusivity_exponent, value_name = "Q")]
    pub diffusivity_exponent: f64,
    /// Sparse solver for elastic, laplacian and spring: auto (Cholesky for 2D and
    /// up to 20,000 unknowns, else CG), direct, cg, or jacobi.
    #[arg(long, default_value_t = DEFAULTS.solver.clone())]
    pub solver: String,
    /// Relative tolerance of the cg and jacobi solvers.
    #[arg(long, default_value_t = DEFAULTS.tolerance)]
    pub tolerance: f64,
    /// RBF kernel: linear, cubic, quintic, tps, mq, imq, iq, gaussian, wendland-c0,
    /// wendland-c2, wendland-c4, wendland-c6.
    #[arg(long, default_value_t = DEFAULTS.kernel.clone())]
    pub kernel: String,
    /// Shape parameter EPS of global kernels, applied as phi(EPS r).
    #[arg(long, default_value_t = DEFAULTS.shape)]
    pub shape: f64,
    /// Support radius of Wendland kernels.
    #[arg(long)]
    pub radius: Option<f64>,
    /// Polynomial term: linear, constant or none.
    #[arg(long, default_value_t = DEFAULTS.poly.clone())]
    pub poly: String,
    /// Greedy centre selection: stop when every source is within TOL times the
    /// largest displacement.
    #[arg(long, value_name = "TOL")]
    pub greedy: Option<f64>,
    /// At most this many centres with --greedy.
    #[arg(long, default_value_t = DEFAULTS.max_centres)]
    pub max_centres: usize,
    /// IDW weights: shepard or witteveen (IDWarp's two-exponent weights).
    #[arg(long, default_value_t = DEFAULTS.weights.clone())]
    pub weights: String,
    /// Shepard's exponent.
    #[arg(long, default_value_t = DEFAULTS.power)]
    pub power: f64,
    /// IDW tree code: a cluster of sources smaller than THETA times its distance
    /// counts as one (0: every source, exactly).
    #[arg(long, default_value_t = DEFAULTS.tree_tolerance, value_name = "THETA")]
    pub tree_tolerance: f64,
    /// IDW source rotations (IDWarp's useRotations): normals (a `rotate` group's
    /// rotation, else the turn of the boundary normal at each source), motion (only
    /// `rotate` groups) or none.
    #[arg(long, default_value_t = DEFAULTS.rotations.clone())]
    pub rotations: String,
    /// Delaunay graph and RBF-MSA: at most this many pieces per increment when
    /// the moved graph would invert an element.
    #[arg(long, default_value_t = DEFAULTS.max_substeps, value_name = "N")]
    pub max_substeps: usize,
    /// RBF-MSA: background lattice cells along the sources' longest side.
    #[arg(long, default_value_t = DEFAULTS.background_cells, value_name = "N")]
    pub background_cells: usize,
    /// RBF-MSA: background lattice spacing (instead of --background-cells).
    #[arg(long, value_name = "H")]
    pub background_spacing: Option<f64>,
    /// RBF-MSA: the background's nodes from this mesh file (any format read),
    /// instead of a lattice.
    #[arg(long, value_name = "FILE")]
    pub background: Option<PathBuf>,
    /// RBF-MSA: add to the background the sources it misses by more than TOL
    /// times the largest displacement (a few passes, each on a finer grid; 0: none).
    #[arg(long, default_value_t = DEFAULTS.background_tolerance, value_name = "TOL")]
    pub background_tolerance: f64,
    /// Greedy RBF and RBF-MSA: carry the error the fit leaves at the sources into
    /// the volume, faded over a radius that keeps the added strain below 10%
    /// (on), or put it all in the first cell off each source (off).
    #[arg(
        long,
        default_value = on_off(DEFAULTS.residual_correction),
        action = clap::ArgAction::Set,
        value_parser = clap::builder::BoolishValueParser::new(),
        hide_possible_values = true,
        value_name = "on|off"
    )]
    pub residual_correction: bool,
    /// Delaunay graph: interior nodes drawn from the mesh and moved by quaternion
    /// propagation, so a turn falls off over several graph elements (on), or the
    /// graph of the boundary's nodes alone (off).
    #[arg(
        long,
        default_value = on_off(DEFAULTS.graph_interior),
        action = clap::ArgAction::Set,
        value_parser = clap::builder::BoolishValueParser::new(),
        hide_possible_values = true,
        value_name = "on|off"
    )]
    pub graph_interior: bool,
}

#[derive(Serialize)]
struct QualityJson {
    min_scaled_jacobian: Option<f64>,
    inverted: usize,
    cells: usize,
}

impl From<meshmorph_quality::Summary> for QualityJson {
    fn from(s: meshmorph_quality::Summary) -> Self {
        QualityJson {
            min_scaled_jacobian: s.min_scaled_jacobian,
            inverted: s.inverted,
            cells: s.cells,
        }
    }
}

#[derive(Serialize)]
struct Report {
    input: String,
    output: String,
    #[serde(flatten)]
    morph: meshmorph_morph::MorphReport,
    max_displacement: f64,
    /// The largest distance of a prescribed node from its target after the morph
    /// (`max_source_error` is the fit's own, before the sources are set).
    final_source_error: f64,
    /// The largest reaction at a prescribed node (elastic, laplacian, spring).
    #[serde(skip_serializing_if = "Option::is_none")]
    max_reaction: Option<f64>,
    /// CG or Jacobi iterations over every increment and component (0: direct).
    #[serde(skip_serializing_if = "Option::is_none")]
    solver_iterations: Option<usize>,
    /// Per group of the motion spec: its selector, the nodes it selected and those
    /// whose motion it decides.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    groups: Vec<meshmorph_morph::motion::GroupCount>,
    quality_before: QualityJson,
    quality_after: QualityJson,
    /// Stein, Tezduyar and Benney's element distortion: area (volume) and shape
    /// change, |log10| of after over before.
    distortion: meshmorph_quality::distortion::Distortion,
}

/// The method `name` with the flags' options; an option the method cannot take is
/// named by its flag.
pub(crate) fn chosen(
    name: &str,
    args: &MethodArgs,
    dimension: usize,
    background: Option<Vec<[f64; 3]>>,
) -> anyhow::Result<Choice> {
    let options = MethodOptions {
        torsion_coefficient: args.torsion_coefficient,
        decay_exponent: args.decay_exponent,
        smoothing_passes: args.smoothing_passes,
        k1: args.k1,
        k2: args.k2,
        nu: args.nu,
        stiffness: args.stiffness.clone(),
        stiffness_exponent: args.stiffness_exponent,
        diffusivity: args.diffusivity.clone(),
        diffusivity_exponent: args.diffusivity_exponent,
        solver: args.solver.clone(),
        tolerance: args.tolerance,
        kernel: args.kernel.clone(),
        shape: args.shape,
        radius: args.radius,
        poly: args.poly.clone(),
        greedy: args.greedy,
        max_centres: args.max_centres,
        weights: args.weights.clone(),
        power: args.power,
        tree_tolerance: args.tree_tolerance,
        rotations: args.rotations.clone(),
        max_substeps: args.max_substeps,
        background_cells: args.background_cells,
        background_spacing: args.background_spacing,
        background,
        background_tolerance: args.background_tolerance,
        residual_correction: args.residual_correction,
        graph_interior: args.graph_interior,
    };
    Choice::new(name, &options, dimension)
        .map_err(|e| anyhow!("--{}: {}", e.option.replace('_', "-"), e.message))
}

/// RBF-MSA's background nodes, when `--background` names a mesh.
pub(crate) fn background_points(
    registry: &Registry,
    run: &mut Outputs,
    args: &MethodArgs,
) -> anyhow::Result<Option<Vec<[f64; 3]>>> {
    let Some(path) = &args.background else {
        return Ok(None);
    };
    let mesh = registry.read_into_run(run, path, None, &Default::default())?;
    if mesh.points().is_empty() {
        bail!("{}: the background has no points", path.display());
    }
    Ok(Some(mesh.points().to_vec()))
}

/// The motion from a spec file (and its `then`), with the files it names loaded
/// (relative to it), each declared to `run` as an input no output may replace.
pub(crate) fn motion_from_spec(
    registry: &Registry,
    run: &mut Outputs,
    path: &Path,
    mesh: &Mesh,
    steps: Option<usize>,
) -> anyhow::Result<meshmorph_api::SpecMotion> {
    run.input(path)?;
    let spec = meshmorph_api::motion_from_spec(registry, path, mesh, steps)?;
    for f in &spec.files {
        run.input(f)?;
    }
    Ok(spec)
}

/// The motion the input states (a deck's SPC set and SPCD cards), with the flag
/// that mends what is missing.
fn motion_from_source(
    path: &Path,
    source: &dyn meshmorph_core::Source,
    mesh: &Mesh,
    args: &MorphArgs,
) -> anyhow::Result<BoundaryMotion> {
    use meshmorph_api::ApiError;
    use meshmorph_core::stated::StatedMotionError;
    meshmorph_api::motion_from_source(source, mesh, args.spc_set, args.steps.unwrap_or(1)).map_err(
        |e| match e {
            ApiError::Stated(StatedMotionError::NoConstraints { .. }) => {
                anyhow!("{}: {e}; give a motion spec with --motion", path.display())
            }
            ApiError::Stated(StatedMotionError::SeveralSets { .. }) => {
                anyhow!("{}: {e} with --spc-set", path.display())
            }
            e => anyhow!("{}: {e}", path.display()),
        },
    )
}

/// `--dry-run`: the mesh with a point array `group`, written, and nothing solved.
fn dry_run(
    registry: &Registry,
    mut run: Outputs,
    out: OutputId,
    mesh: Mesh,
    motion: &BoundaryMotion,
    to: Option<&str>,
    options: &meshmorph_core::WriteOptions,
) -> anyhow::Result<ExitCode> {
    let groups: Vec<i64> = if motion.node_groups.is_empty() {
        // A deck's SPC nodes: one group.
        let mut g = vec![0i64; mesh.points().len()];
        for (n, _) in &motion.prescribed {
            g[*n] = 1;
        }
        g
    } else {
        motion.node_groups.iter().map(|&g| i64::from(g)).collect()
    };
    let free = groups.iter().filter(|g| **g == 0).count();
    let mut parts = mesh.into_parts();
    parts.point_data.retain(|f| f.name != "group");
    parts
        .point_data
        .push(meshmorph_core::Field::i64("group", 1, groups));
    let mesh = Mesh::try_new(parts)?;
    let path = run.path(out).display().to_string();
    registry.stage(&mesh, &mut run, out, to, options)?;
    crate::print_warnings(&mut run);
    run.commit()?;
    say!(
        "dry run: {} prescribed, {} sliding, {free} free nodes; {path} written with the point \
         array `group` (nothing solved)",
        motion.prescribed.len(),
        motion.sliding.len(),
    );
    Ok(ExitCode::SUCCESS)
}

/// A dense RBF fit is O(N^3): with thousands of sources say how long it will take
/// and what is faster, before it starts.
fn warn_dense_fit(method: &Choice, motion: &BoundaryMotion) {
    let Choice::Meshless(Method::Rbf {
        settings,
        greedy: None,
    }) = method
    else {
        return;
    };
    if settings.kernel.is_compact() {
        return;
    }
    let n = motion.prescribed.len() + motion.sliding.len();
    if n < 4000 {
        return;
    }
    // 10,000 sources took 7.8 s of Cholesky on this machine's two cores (BENCHMARKS.md).
    let seconds = 7.8 * (n as f64 / 10_000.0).powi(3);
    say!(
        "note: a dense RBF fit of {n} sources (O(N^3)) takes about {seconds:.0} s per step on \
         two cores; --method rbf-msa was 31x faster at 10,370 sources and --greedy 1e-3 fits \
         10,000 sources on 1,879 centres in 1.2 s (BENCHMARKS.md)"
    );
}

/// Each group's count on stderr, and a warning for a group that later groups took
/// every node of (its motion is never used).
pub(crate) fn print_groups(groups: &[meshmorph_morph::motion::GroupCount]) {
    if crate::secondary_rank() {
        return;
    }
    for c in groups {
        eprintln!(
            "group {} ({}): {} nodes, {} moved by it",
            c.group, c.selector, c.selected, c.owned
        );
        // A box moves every boundary node in it; only a group can be overridden.
        if c.owned == 0 && c.selector != meshmorph_morph::motion::FFD_SELECTOR {
            eprintln!(
                "warning: group {} ({}) is wholly overridden: later groups select all {} of \
                 its nodes, so its motion is never used",
                c.group, c.selector, c.selected
            );
        }
    }
}

fn print_quality(label: &str, q: &meshmorph_quality::Summary) {
    let sj = q
        .min_scaled_jacobian
        .map_or("n/a".to_string(), |v| format!("{v:.4}"));
    say!(
        "quality {label:<6} min scaled Jacobian {sj}, inverted cells {} of {}",
        q.inverted,
        q.cells
    );
}

/// `-o`, or with `--in-place` the input's name with `.morphed` before its
/// extension, or the input itself with `--in-place --overwrite` (the run's
/// [`Outputs`] refuses the input unless `--overwrite`).
fn output_path(args: &MorphArgs) -> anyhow::Result<PathBuf> {
    let output = match (&args.output, args.in_place) {
        (Some(o), _) => o.clone(),
        (None, true) => {
            if args.input == Path::new("-") {
                bail!("--in-place needs an input file, not standard input");
            }
            // --in-place --overwrite: the input itself.
            if args.overwrite {
                return Ok(args.input.clone());
            }
            let stem = args
                .input
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_default();
            let name = match args.input.extension() {
                Some(e) => format!("{stem}.morphed.{}", e.to_string_lossy()),
                None => format!("{stem}.morphed"),
            };
            args.input.with_file_name(name)
        }
        (None, false) => bail!("give -o OUTPUT or --in-place"),
    };
    Ok(output)
}

/// Declare the output `path` of `run`, with the hint a morph's user needs when it is
/// the input.
fn declare_output(run: &mut Outputs, path: &Path) -> anyhow::Result<OutputId> {
    run.output(path).map_err(|e| match e.kind {
        meshmorph_io::FileErrorKind::IsInput(_) => {
            anyhow!("{e} (--overwrite allows it; or write elsewhere with -o)")
        }
        _ => e.into(),
    })
}

/// A rank of a morph over several MPI processes, how many agreements it has
/// taken part in and how many the run has (every rank's the same).
struct Ranked<'a> {
    cluster: &'a meshmorph_cluster::Cluster,
    agreed: std::cell::Cell<usize>,
    expected: std::cell::Cell<usize>,
    /// Why rank 0 needs the whole mesh (the same on every rank, though only rank
    /// 0 has the flag): a file of rank 0's that shows every node.
    whole_for: Option<&'static str>,
    /// Whether rank 0 reports the distortion, which ranks holding parts measure
    /// together.
    distortion: bool,
}

/// The places every rank agrees at (after reading, before committing), and one
/// more when the ranks try to read each its own part: a rank that fails takes
/// part in the rest with a no, so that no rank waits for it.
const AGREEMENTS: usize = 2;

impl Ranked<'_> {
    fn agree(&self, ok: bool) -> anyhow::Result<()> {
        if self.agree_whether(ok) {
            Ok(())
        } else {
            Err(meshmorph_cluster::ClusterError::AnotherRankFailed.into())
        }
    }

    /// Whether every rank says `ok`.
    fn agree_whether(&self, ok: bool) -> bool {
        self.agreed.set(self.agreed.get() + 1);
        self.cluster.agree(ok)
    }
}

/// How a run's work is spread: one process; ranks that each hold the whole mesh
/// and evaluate their share of it; ranks that each hold only their part.
enum Spread<'a> {
    Alone,
    Owned(
        &'a meshmorph_cluster::Cluster,
        meshmorph_cluster::Sharing<'a>,
    ),
    Part(
        &'a meshmorph_cluster::Cluster,
        meshmorph_morph::pieces::PieceMotion,
    ),
}

/// What a rank that holds only its part of the mesh has: the spec loaded (every
/// file it names read), the background's points, where its points are in the
/// whole mesh, and whether it cut the part from the whole (else read it alone).
struct Part {
    spec: meshmorph_api::LoadedSpec,
    background: Option<Vec<[f64; 3]>>,
    global: Vec<u64>,
    cut: bool,
}

/// This rank's part of the input: its run of the file's pieces when the format
/// reads them (`reads_parts`) and every rank could read its own (they agree it
/// here), else the part cut from the mesh read whole. None when the whole cannot
/// be cut into a part per rank: every rank then holds the whole, read again as
/// without parts (so that a format's own model is there when the output needs it).
fn hold_part(
    registry: &Registry,
    run: &mut meshmorph_io::Outputs,
    args: &MorphArgs,
    read_options: &meshmorph_core::ReadOptions,
    r: &Ranked,
    reads_parts: bool,
) -> anyhow::Result<Option<(Part, Mesh)>> {
    let (rank, ranks) = (r.cluster.rank(), r.cluster.size());
    let spec_path = args.motion.as_deref().context("a motion spec")?;
    let spec = meshmorph_api::read_spec(registry, spec_path)?;
    for f in &spec.files {
        run.input(f)?;
    }
    let background = background_points(registry, run, &args.how)?;
    let part = |global, cut| Part {
        spec,
        background,
        global,
        cut,
    };
    if reads_parts {
        let mut mine = read_options.clone();
        mine.set(meshmorph_core::PART_OPTION, format!("{rank}/{ranks}"));
        let alone = registry
            .read_into_run(run, &args.input, args.from.as_deref(), &mine)
            .map_err(anyhow::Error::from)
            .and_then(|mesh| Ok((meshmorph_api::pieces::global_point_ids(&mesh)?, mesh)));
        let everyone = r.agree_whether(alone.is_ok());
        match alone {
            Ok((global, mesh)) if everyone => return Ok(Some((part(global, false), mesh))),
            Ok(_) => say!(
                "note: every rank reads the whole of {} and cuts its part: another could not read its own",
                args.input.display()
            ),
            Err(e) => say!(
                "note: every rank reads the whole of {} and cuts its part: this one could not read its own ({e:#})",
                args.input.display()
            ),
        }
    }
    let whole = registry.read_into_run(run, &args.input, args.from.as_deref(), read_options)?;
    // The same whole on every rank: a mesh too small to cut is so on every one.
    match meshmorph_api::pieces::cut_part(&whole, rank, ranks) {
        Ok(mine) => {
            let global = meshmorph_api::pieces::global_point_ids(&mine)?;
            Ok(Some((part(global, true), mine)))
        }
        Err(e) => {
            say!(
                "note: every rank holds the whole of {}: it cannot be cut into a part per rank ({e})",
                args.input.display()
            );
            Ok(None)
        }
    }
}

pub fn run(
    registry: &Registry,
    args: &MorphArgs,
    cluster: Option<&meshmorph_cluster::Cluster>,
) -> anyhow::Result<ExitCode> {
    let Some(cluster) = cluster else {
        return run_ranked(registry, args, None);
    };
    // Rank 0 writes the reports; every rank its piece.
    let mine = match cluster.rank() {
        0 => args.clone(),
        _ => MorphArgs {
            report: None,
            json: false,
            html: None,
            f06: None,
            verify: None,
            ..args.clone()
        },
    };
    let whole_for = if args.f06.is_some() {
        Some("--f06 lists every node's displacement")
    } else if args.html.is_some() {
        Some("--html draws the whole mesh")
    } else {
        None
    };
    let ranked = Ranked {
        cluster,
        agreed: std::cell::Cell::new(0),
        expected: std::cell::Cell::new(AGREEMENTS),
        whole_for,
        distortion: args.reports_distortion(),
    };
    let result = run_ranked(registry, &mine, Some(&ranked));
    while ranked.agreed.get() < ranked.expected.get() {
        let _ = ranked.agree(false);
    }
    result
}

fn run_ranked(
    registry: &Registry,
    args: &MorphArgs,
    ranked: Option<&Ranked>,
) -> anyhow::Result<ExitCode> {
    let output = output_path(args)?;
    let read_options = crate::parse_options(&args.read_options)?;
    let mut options = crate::parse_options(&args.options)?;
    if ranked.is_some() && (args.in_place || output == Path::new("-")) {
        bail!("over several MPI ranks, the output is a .pvtu of one piece per rank (-o OUT.pvtu)");
    }
    // Every file the run reads and writes, checked before any work.
    let mut run = crate::new_run();
    run.input(&args.input)?;
    for path in [&args.motion, &args.how.background].into_iter().flatten() {
        run.input(path)?;
    }
    if args.overwrite {
        run.allow_replacing(&args.input);
    }
    let out_id = declare_output(&mut run, &output)?;
    let report_id = args
        .report
        .as_ref()
        .map(|p| declare_output(&mut run, p))
        .transpose()?;
    let f06_id = args
        .f06
        .as_ref()
        .map(|p| declare_output(&mut run, p))
        .transpose()?;
    let json_id = args
        .json
        .then(|| declare_output(&mut run, Path::new("-")))
        .transpose()?;
    let html_id = args
        .html
        .as_ref()
        .map(|p| declare_output(&mut run, p))
        .transpose()?;
    let started = Instant::now();
    let in_format = if args.input == Path::new("-") {
        ""
    } else {
        registry
            .detect_read(
                &args.input,
                &meshmorph_io::read_head(&args.input)?,
                args.from.as_deref(),
            )?
            .info()
            .name
    };
    // --in-place keeps the input's format whatever the name says; otherwise the
    // input's format wins when it writes the output's extension too (a Fluent .msh
    // morphed to another .msh stays a Fluent case, not a Gmsh file).
    let keeps_format =
        !in_format.is_empty() && (args.in_place || registry.writes_extension(in_format, &output));
    let to = if args.to.is_none() && keeps_format {
        Some(in_format)
    } else {
        args.to.as_deref()
    };
    let out_format = registry.detect_write(&output, to)?.info().name;
    if ranked.is_some() && out_format != "pvtu" {
        bail!(
            "over several MPI ranks, the output is a .pvtu of one piece per rank, not {out_format}"
        );
    }
    // The file as its format's own model, parsed once, when the morph needs more
    // of it than the mesh: to write it back with only its points moved, for the
    // motion it states (a deck's SPC/SPCD), or for its materials.
    let same_format = in_format == out_format && output != Path::new("-");
    // `--method ffd` with a spec's `then = "rbf"` is `ffd+rbf`.
    let method_name = match &args.motion {
        Some(spec) if args.method == "ffd" => meshmorph_api::method_with_spec(spec, &args.method)?,
        _ => args.method.clone(),
    };
    let elastic = meshmorph_morph::choose::after_ffd(&method_name).parse()
        == Ok(meshmorph_morph::names::MethodName::Elastic);
    // Over several ranks, each holds only its part of the mesh when a spec gives
    // the motion and the method needs only the points: read alone where the format
    // holds the mesh in pieces (a .pvtu's run of them) and every rank can, else cut
    // from the mesh each reads whole.
    let mut part: Option<(Part, Mesh)> = None;
    if let (Some(r), Some(_)) = (ranked, &args.motion) {
        let meshless = method_name
            .parse::<meshmorph_morph::names::MethodName>()
            .is_ok_and(|m| m.is_meshless());
        if let (true, Some(why)) = (meshless, r.whole_for) {
            say!(
                "note: every rank holds the whole of {}: {why}",
                args.input.display()
            );
        } else if meshless && !args.dry_run && args.input != Path::new("-") {
            let reads_parts = registry.by_name(in_format).is_ok_and(|f| {
                f.info()
                    .read_options
                    .iter()
                    .any(|(k, _)| *k == meshmorph_core::PART_OPTION)
            });
            // Counted before anything can fail, so that a rank that fails early
            // still meets the others at each of them.
            r.expected
                .set(r.expected.get() + 1 + usize::from(reads_parts));
            let attempt = hold_part(registry, &mut run, args, &read_options, r, reads_parts);
            part = match (r.agree_whether(attempt.is_ok()), attempt) {
                (true, Ok(held)) => held,
                (_, Err(e)) => return Err(e),
                (false, Ok(_)) => {
                    return Err(meshmorph_cluster::ClusterError::AnotherRankFailed.into())
                }
            };
        }
    }
    let part_was_cut = part.as_ref().is_some_and(|(p, _)| p.cut);
    if let (Some(r), None) = (ranked, &part) {
        // Each rank writes its piece of the whole it holds; rank 0 also the index.
        // (A part is written as its own piece, below.)
        options.set("pieces", r.cluster.size().to_string());
        options.set("piece", r.cluster.rank().to_string());
    }
    let wants_source = part.is_none() && (same_format || args.motion.is_none() || elastic);
    let opened = if wants_source {
        registry.open_source_into_run(&mut run, &args.input, args.from.as_deref(), &read_options)?
    } else {
        None
    };
    let (mesh, source, part) = match (opened, part) {
        (_, Some((held, mesh))) => (mesh, None, Some(held)),
        (Some(o), None) => (o.mesh, Some(o.source), None),
        (None, None) => (
            registry.read_into_run(&mut run, &args.input, args.from.as_deref(), &read_options)?,
            None,
            None,
        ),
    };
    crate::print_warnings(&mut run);
    let read_seconds = started.elapsed().as_secs_f64();
    let motion_started = Instant::now();
    // A part's motion is made with every rank (the spec resolved on each part,
    // the sources gathered); an error is every rank's.
    let (method, motion, held) = match (ranked, part) {
        (Some(r), Some(part)) => {
            // The whole mesh's dimension: a part alone may look flat.
            let dimension = meshmorph_morph::pieces::max(r.cluster, f64::from(mesh.dimension()));
            let method = chosen(&method_name, &args.how, dimension as usize, part.background)?;
            let piece = meshmorph_morph::pieces::Piece {
                global: &part.global,
                collective: r.cluster,
            };
            let held = part.spec.resolve_piece(&mesh, args.steps, &piece)?;
            (method, held.motion.clone(), Some(held))
        }
        _ => {
            let dimension = mesh.dimension() as usize;
            let background = background_points(registry, &mut run, &args.how)?;
            let method = chosen(&method_name, &args.how, dimension, background)?;
            let mut motion = match (&args.motion, &source) {
                (Some(spec), _) => {
                    motion_from_spec(registry, &mut run, spec, &mesh, args.steps)?.motion
                }
                (None, Some(source)) => {
                    motion_from_source(&args.input, source.as_ref(), &mesh, args)?
                }
                (None, None) => bail!(
                    "{}: without --motion, only a file that states its constraints (a Nastran \
                     deck's SPC/SPCD, an Abaqus deck's *BOUNDARY) says what moves",
                    args.input.display()
                ),
            };
            method.add_facets(&mesh, &mut motion);
            (method, motion, None)
        }
    };
    print_groups(&motion.groups);
    let motion_seconds = motion_started.elapsed().as_secs_f64();
    // Every rank has read the mesh and made the motion, or none goes on.
    if let Some(r) = ranked {
        r.agree(true)?;
    }
    // Said in a dry run too: how long the fit would take is what a dry run is for.
    warn_dense_fit(&method, &motion);
    if args.dry_run {
        return dry_run(registry, run, out_id, mesh, &motion, to, &options);
    }
    say!(
        "morphing {} by {}: {} prescribed nodes, {} sliding, {} step(s)",
        args.input.display(),
        method_name,
        motion.prescribed.len(),
        motion.sliding.len(),
        motion.steps
    );
    // On a terminal: a bar over the increments, or a spinner for one long increment.
    let bar = if std::io::stderr().is_terminal() && !crate::quiet() {
        let b = indicatif::ProgressBar::new(motion.steps as u64);
        let template = if motion.steps > 1 {
            "{bar:40} {pos}/{len} steps, {msg} {elapsed} (eta {eta})"
        } else {
            "{spinner} morphing: {msg} {elapsed}"
        };
        b.set_style(
            indicatif::ProgressStyle::with_template(template)
                .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
        );
        b.enable_steady_tick(std::time::Duration::from_millis(120));
        Some(b)
    } else {
        None
    };
    // Not on a terminal (a log, a batch script): a line per increment of a morph in
    // several, so long work shows itself there too.
    let morph_started = Instant::now();
    let progress = |p: meshmorph_morph::Progress| match &bar {
        Some(b) => {
            b.set_message(p.phase.name());
            if p.phase == meshmorph_morph::Phase::Done {
                b.set_position(p.step as u64);
            }
        }
        None => say!(
            "step {}/{}: {} ({:.2} s)",
            p.step,
            p.steps,
            p.phase.name(),
            morph_started.elapsed().as_secs_f64()
        ),
    };
    let original = mesh.points().to_vec();
    // Over several ranks: the points this rank evaluates.
    let spread = match (ranked, held) {
        (None, _) => Spread::Alone,
        (Some(r), Some(held)) => Spread::Part(r.cluster, held),
        (Some(r), None) => Spread::Owned(r.cluster, r.cluster.sharing(&mesh)?),
    };
    let morph = |share: Option<meshmorph_morph::shared::Among>| {
        let materials = match (&method, &source) {
            (Choice::Connected(fem::Physical::Elastic { .. }, _), Some(source)) => {
                Some(meshmorph_api::materials_from_source(source.as_ref(), &mesh))
            }
            _ => None,
        };
        meshmorph_api::morph_among(
            &mesh,
            &method,
            &motion,
            materials.as_deref(),
            &progress,
            share,
        )
    };
    let measure_before = || {
        let started = Instant::now();
        let q = meshmorph_quality::summary(&mesh);
        // Above the bar, not through it.
        match &bar {
            Some(b) => b.suspend(|| print_quality("before", &q)),
            None => print_quality("before", &q),
        }
        (q, started.elapsed().as_secs_f64())
    };
    let ((before, before_seconds), outcome) = match &spread {
        // The quality before is measured while the morph runs (it only reads the
        // mesh), and said as soon as it is known, while the fit runs.
        Spread::Alone => rayon::join(measure_before, || morph(None)),
        // MPI's communicator stays on this thread; each rank measures its part,
        // the figures reduced.
        Spread::Part(cluster, held) => {
            let started = Instant::now();
            let q = cluster.summary_of_all(meshmorph_quality::summary(&mesh));
            print_quality("before", &q);
            let before = (q, started.elapsed().as_secs_f64());
            let outcome =
                meshmorph_api::pieces::morph_piece(&mesh, held, &method, &progress, *cluster);
            (before, outcome)
        }
        Spread::Owned(cluster, s) => {
            let started = Instant::now();
            let q = s.summary(&mesh)?;
            print_quality("before", &q);
            let before = (q, started.elapsed().as_secs_f64());
            let share = meshmorph_morph::shared::Among::Owned(meshmorph_morph::shared::Shared {
                own: &s.own,
                collective: *cluster,
                gather: s,
            });
            (before, morph(Some(share)))
        }
    };
    let mut quality_seconds = before_seconds;
    if let Some(b) = &bar {
        b.finish_and_clear();
    }
    let morphed = match outcome {
        Ok(m) => m,
        // A result that cannot be right is not written: the run's outputs are
        // dropped with their temporaries, and the old files stay as they were.
        Err(meshmorph_api::ApiError::Unsound { problems }) => {
            for p in &problems {
                eprintln!("meshmorph: {}: {p}", args.input.display());
            }
            eprintln!(
                "meshmorph: nothing written; try another --kernel or --poly constant, --steps, \
                 or --method idw"
            );
            return Ok(ExitCode::from(1));
        }
        Err(e) => {
            return Err(anyhow::Error::new(e))
                .with_context(|| format!("{} (--method {})", args.input.display(), method_name))
        }
    };
    let meshmorph_api::Morphed {
        mesh,
        mut report,
        max_displacement,
        final_source_error,
        solve,
    } = morphed;
    let max_reaction = solve.map(|i| i.max_reaction);
    let solver_iterations = solve.map(|i| i.iterations);
    for note in &report.notes {
        say!("note: {note}");
    }
    // The quality after is measured while the output is written (both only read the
    // mesh).
    let measure = || {
        let started = Instant::now();
        let after = meshmorph_quality::summary(&mesh);
        // Only the report shows the distortion (a pass over every cell).
        let distortion = if args.reports_distortion() {
            meshmorph_quality::distortion::distortion(&mesh, &original)
        } else {
            Default::default()
        };
        (after, distortion, started.elapsed().as_secs_f64())
    };
    // A part is written as the whole mesh's piece, its sets laid out as the
    // whole's (agreed with every rank).
    if let Spread::Part(cluster, _) = &spread {
        meshmorph_api::pieces::part_write_options(
            &mesh,
            cluster.rank(),
            cluster.size(),
            *cluster,
            &mut options,
        );
    }
    let mut write = || -> anyhow::Result<f64> {
        let started = Instant::now();
        match (&source, same_format) {
            (Some(source), true) => {
                let said = meshmorph_api::stage_rewrite(
                    &mut run,
                    out_id,
                    source.as_ref(),
                    &mesh,
                    &options,
                    args.overwrite,
                )?;
                for line in said {
                    say!("note: {line}");
                }
            }
            _ => registry.stage(&mesh, &mut run, out_id, to, &options)?,
        }
        Ok(started.elapsed().as_secs_f64())
    };
    say!("writing {}", output.display());
    let ((after, distortion, after_seconds), written) = match &spread {
        Spread::Alone => rayon::join(measure, write),
        // MPI's communicator stays on this thread; a rank whose write failed still
        // takes part in the reduction (and then says no at the agreement).
        Spread::Owned(_, s) => {
            let written = write();
            let started = Instant::now();
            let after = s.summary(&mesh)?;
            // Rank 0 holds the whole mesh, and alone reports.
            let distortion = if args.reports_distortion() {
                meshmorph_quality::distortion::distortion(&mesh, &original)
            } else {
                Default::default()
            };
            (
                (after, distortion, started.elapsed().as_secs_f64()),
                written,
            )
        }
        Spread::Part(cluster, _) => {
            let written = write();
            let started = Instant::now();
            let after = cluster.summary_of_all(meshmorph_quality::summary(&mesh));
            let distortion = if ranked.is_some_and(|r| r.distortion) {
                cluster
                    .distortion_of_all(meshmorph_quality::distortion::distortion(&mesh, &original))
            } else {
                Default::default()
            };
            (
                (after, distortion, started.elapsed().as_secs_f64()),
                written,
            )
        }
    };
    print_quality("after", &after);
    quality_seconds += after_seconds;
    report.seconds.insert("read".into(), read_seconds);
    report.seconds.insert("motion".into(), motion_seconds);
    report.seconds.insert("quality".into(), quality_seconds);
    report.seconds.insert("write".into(), written?);
    // The phases overlap (each quality pass runs beside the morph or the write), so
    // they add up to more than this; what they leave out is the rest of it.
    if let Some(started) = crate::STARTED.get() {
        report
            .seconds
            .insert("since_start".into(), started.elapsed().as_secs_f64());
    }
    if let (Some(f06), Some(f06_id)) = (&args.f06, f06_id) {
        run.stage(f06_id, |w| {
            meshmorph_api::write_f06_displacements(&mesh, w).map_err(|e| {
                meshmorph_core::FormatError::Io {
                    path: Some(f06.clone()),
                    source: e,
                }
            })
        })?;
    }
    if report_id.is_some() || json_id.is_some() || html_id.is_some() {
        let r = Report {
            input: args.input.display().to_string(),
            output: output.display().to_string(),
            morph: report.clone(),
            max_displacement,
            final_source_error,
            max_reaction,
            solver_iterations,
            groups: motion.groups.clone(),
            quality_before: before.into(),
            quality_after: after.into(),
            distortion,
        };
        let text = serde_json::to_string_pretty(&r)? + "\n";
        for id in [report_id, json_id].into_iter().flatten() {
            run.stage_bytes(id, text.as_bytes())?;
        }
        if let Some(id) = html_id {
            let page =
                meshmorph_render::page::morph_report_html(&meshmorph_render::page::MorphPage {
                    title: &format!("meshmorph morph: {} -> {}", r.input, r.output),
                    before_points: &original,
                    after: &mesh,
                    figures: &serde_json::to_value(&r)?,
                    size: (520, 400),
                })?;
            run.stage_bytes(id, page.as_bytes())?;
        }
    }
    // Every file of the run at once, or none; over several ranks, every rank's.
    crate::print_warnings(&mut run);
    if let Some(r) = ranked {
        r.agree(true)?;
        match &spread {
            Spread::Part(cluster, _) => {
                let held: Vec<String> =
                    meshmorph_morph::pieces::every(*cluster, &[mesh.points().len() as f64])
                        .iter()
                        .map(|n| n[0].to_string())
                        .collect();
                say!(
                    "{} ranks, each {} and moving only its part of {} (points per rank: {}); \
                     rank 0 sent {:.3} MB to the others",
                    cluster.size(),
                    if part_was_cut { "cutting" } else { "reading" },
                    args.input.display(),
                    held.join(", "),
                    cluster.bytes_sent() as f64 / 1e6
                );
            }
            _ => say!(
                "{} ranks, each evaluating its piece's points; rank 0 sent {:.3} MB to the others",
                r.cluster.size(),
                r.cluster.bytes_sent() as f64 / 1e6
            ),
        }
    }
    run.commit()?;
    say!(
        "{} -> {}: {} method, {} sources ({} sliding), {} centres, source error {:.2e} in the fit and {:.2e} after, max displacement {:.4e}",
        args.input.display(),
        output.display(),
        report.method,
        report.sources,
        report.sliding,
        report.centres,
        report.max_source_error,
        final_source_error,
        max_displacement
    );
    if let (Some(r), false) = (&args.verify, output == Path::new("-")) {
        if let Err(e) = crate::verify::written(registry, &output, r) {
            eprintln!("meshmorph: {e}");
            return Ok(ExitCode::from(1));
        }
    }
    if after.inverted > 0 && !args.allow_inverted {
        eprintln!(
            "meshmorph: the result has {} inverted cell(s) (written anyway; --allow-inverted to accept)",
            after.inverted
        );
        return Ok(ExitCode::from(1));
    }
    Ok(ExitCode::SUCCESS)
}

//! # meshmorph-api
//!
//! meshmorph's jobs as functions over plain values, for the command line and the
//! Python package alike: the files a motion spec names read into a
//! [`BoundaryMotion`], the motion and materials a file states (through its
//! format's [`Source`]), a morph run on a mesh with the checks a careful engineer
//! makes afterwards, the morphed file written back in place. Formats stay behind
//! the registry ([`Registry`]), numerics in meshmorph-morph and meshmorph-quality;
//! this crate only joins them.
//!
//! Errors name the file and what in it was wrong; none names a command-line flag
//! (a caller adds its own hint).

pub mod audit;
pub mod pieces;
pub mod shard;
pub mod study;
pub mod verify;

use std::path::{Path, PathBuf};

use meshmorph_core::{Field, Mesh, Source};
pub use meshmorph_io::{OutputId, Outputs, Registry};
use meshmorph_morph::spec::{parse_displacements, MotionSpec, Resources, SpecFile};
use meshmorph_morph::{BoundaryMotion, Choice, MorphError, MorphReport, Motion, Progress};

/// Why a job failed.
#[derive(Debug, thiserror::Error)]
pub enum ApiError {
    #[error(transparent)]
    Io(#[from] meshmorph_io::IoError),
    #[error(transparent)]
    Mesh(#[from] meshmorph_core::MeshError),
    #[error("{path}: {source}")]
    Read {
        path: PathBuf,
        source: std::io::Error,
    },
    /// A file the job read (a motion spec, a displacement file) and what is wrong
    /// in it.
    #[error("{path}: {source}")]
    InFile { path: PathBuf, source: MorphError },
    /// A row of a displacement file, located.
    #[error("{}:{}: {}", path.display(), source.line, source.message)]
    Row {
        path: PathBuf,
        source: meshmorph_morph::spec::RowError,
    },
    #[error(transparent)]
    Morph(#[from] MorphError),
    #[error(transparent)]
    Measure(#[from] meshmorph_quality::UnknownMeasure),
    /// What a file states of its motion (see [`motion_from_source`]) cannot be used.
    #[error(transparent)]
    Stated(#[from] meshmorph_core::stated::StatedMotionError),
    /// The morph ran but its result cannot be right (a source off its target, a
    /// non-finite or runaway displacement).
    #[error("the morph's result cannot be right: {}", problems.join("; "))]
    Unsound { problems: Vec<String> },
    /// A mesh that cannot be cut into the pieces asked for.
    #[error(transparent)]
    Partition(#[from] meshmorph_partition::PartitionError),
}

/// Each point's move from `original`, flat (the `displacement` point field's
/// values), and the largest move's length.
pub(crate) fn displacement_field(points: &[[f64; 3]], original: &[[f64; 3]]) -> (Vec<f64>, f64) {
    let displacement: Vec<f64> = points
        .iter()
        .zip(original)
        .flat_map(|(p, q)| [p[0] - q[0], p[1] - q[1], p[2] - q[2]])
        .collect();
    let largest = displacement
        .chunks_exact(3)
        .map(|d| (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt())
        .fold(0.0, f64::max);
    (displacement, largest)
}

fn read_text(path: &Path) -> Result<String, ApiError> {
    meshmorph_core::files::read_input_text(path).map_err(|source| ApiError::Read {
        path: path.to_path_buf(),
        source,
    })
}

fn in_file(path: &Path) -> impl Fn(MorphError) -> ApiError + '_ {
    move |source| ApiError::InFile {
        path: path.to_path_buf(),
        source,
    }
}

/// A motion and the files it was made from (the spec and what it names), so a
/// caller can declare them as inputs no output may replace.
#[derive(Debug, Clone)]
pub struct SpecMotion {
    pub motion: BoundaryMotion,
    pub files: Vec<PathBuf>,
    /// The spec's `then`: the method after its FFD boxes when `ffd` is asked for
    /// ([`meshmorph_morph::spec::method_after_ffd`]).
    pub then: Option<String>,
}

/// The motion of the spec at `path` on `mesh`: the spec parsed, the displacement
/// files and slide surfaces it names read (relative to the spec's folder), the
/// groups resolved to nodes; `steps` overrides the spec's increments.
pub fn motion_from_spec(
    registry: &Registry,
    path: &Path,
    mesh: &Mesh,
    steps: Option<usize>,
) -> Result<SpecMotion, ApiError> {
    read_spec(registry, path)?.resolve(mesh, steps)
}

/// The method a run asked for as `method` does with the spec at `path`: `ffd`
/// with the spec's `then = "rbf"` is `ffd+rbf`
/// ([`meshmorph_morph::spec::method_after_ffd`]).
pub fn method_with_spec(path: &Path, method: &str) -> Result<String, ApiError> {
    let text = read_text(path)?;
    let spec = MotionSpec::from_toml(&text).map_err(in_file(path))?;
    Ok(meshmorph_morph::spec::method_after_ffd(
        spec.then.as_deref(),
        method,
    ))
}

/// [`motion_from_spec`] with the number at `variable` (a path such as
/// `ffd[0].moves[1].by[2]`, see [`meshmorph_morph::spec::with_value`]) set to
/// `value`: one point of a study's sweep of a design variable.
pub fn motion_with_value(
    registry: &Registry,
    path: &Path,
    variable: &str,
    value: f64,
    mesh: &Mesh,
    steps: Option<usize>,
) -> Result<SpecMotion, ApiError> {
    let text = read_text(path)?;
    let text = meshmorph_morph::spec::with_value(&text, variable, value).map_err(in_file(path))?;
    let base = path.parent().unwrap_or(Path::new("."));
    motion_from_toml(registry, &text, path, base, mesh, steps)
}

/// [`motion_from_spec`] on spec text (from a file at `origin`, or made in memory)
/// whose file names are relative to `base`.
pub fn motion_from_toml(
    registry: &Registry,
    text: &str,
    origin: &Path,
    base: &Path,
    mesh: &Mesh,
    steps: Option<usize>,
) -> Result<SpecMotion, ApiError> {
    load_spec(registry, text, origin, base)?.resolve(mesh, steps)
}

/// A motion spec parsed, with the files it names read: what every process of a
/// morph shared among several loads before any resolves it on its piece.
#[derive(Debug)]
pub struct LoadedSpec {
    pub spec: MotionSpec,
    pub resources: Resources,
    /// The spec, then the files it names.
    pub files: Vec<PathBuf>,
}

/// The spec at `path` parsed and what it names read (relative to its folder).
pub fn read_spec(registry: &Registry, path: &Path) -> Result<LoadedSpec, ApiError> {
    let text = read_text(path)?;
    load_spec(
        registry,
        &text,
        path,
        path.parent().unwrap_or(Path::new(".")),
    )
}

/// The spec `text` (from `origin`) parsed, the displacement files and slide
/// surfaces it names read from `base`.
pub fn load_spec(
    registry: &Registry,
    text: &str,
    origin: &Path,
    base: &Path,
) -> Result<LoadedSpec, ApiError> {
    let spec = MotionSpec::from_toml(text).map_err(in_file(origin))?;
    let mut files = vec![origin.to_path_buf()];
    let mut resources = Resources::default();
    for file in spec.files() {
        match file {
            SpecFile::Displacements(f) => {
                let full = base.join(&f);
                let rows = read_text(&full)?;
                let rows = parse_displacements(&rows).map_err(|source| ApiError::Row {
                    path: full.clone(),
                    source,
                })?;
                resources.displacements.insert(f, rows);
                files.push(full);
            }
            SpecFile::Surface(f) => {
                let full = base.join(&f);
                let surface = registry.read(&full, None)?;
                let surface = meshmorph_core::surface::as_surface(&surface)?;
                let triangles = meshmorph_core::surface::triangles(&surface);
                let t = meshmorph_morph::surface::TriangleSurface::new(
                    surface.points().to_vec(),
                    triangles,
                )
                .map_err(|e| in_file(&full)(MorphError::spec(e)))?;
                resources.surfaces.insert(f, t);
                files.push(full);
            }
        }
    }
    Ok(LoadedSpec {
        spec,
        resources,
        files,
    })
}

impl LoadedSpec {
    /// The groups resolved to nodes of `mesh`; `steps` overrides the spec's
    /// increments.
    pub fn resolve(&self, mesh: &Mesh, steps: Option<usize>) -> Result<SpecMotion, ApiError> {
        let motion = self
            .spec
            .resolve(mesh, &self.resources, steps)
            .map_err(in_file(&self.files[0]))?;
        Ok(SpecMotion {
            motion,
            files: self.files.clone(),
            then: self.spec.then.clone(),
        })
    }

    /// [`Self::resolve`] on this process's piece of a mesh, every process's
    /// sources gathered ([`meshmorph_morph::spec::MotionSpec::resolve_piece`]).
    pub fn resolve_piece(
        &self,
        mesh: &Mesh,
        steps: Option<usize>,
        piece: &meshmorph_morph::pieces::Piece,
    ) -> Result<meshmorph_morph::pieces::PieceMotion, ApiError> {
        self.spec
            .resolve_piece(mesh, &self.resources, steps, piece)
            .map_err(in_file(&self.files[0]))
    }
}

/// A morphed mesh and what the morph did.
#[derive(Debug, Clone)]
pub struct Morphed {
    /// The mesh with its points moved and a `displacement` point vector.
    pub mesh: Mesh,
    pub report: MorphReport,
    /// The largest displacement.
    pub max_displacement: f64,
    /// The largest distance of a prescribed node from its target afterwards.
    pub final_source_error: f64,
    /// The sparse solve's figures, for the methods that solve one.
    pub solve: Option<meshmorph_morph::fem::SolveInfo>,
}

/// Morph `mesh` by `choice` under `motion` (with per-cell `materials` for
/// elasticity, from [`materials_from_source`]) and check the result as a careful
/// engineer would (sources on their targets, displacements finite and bounded):
/// an unsound result is an error, never a mesh.
pub fn morph(
    mesh: &Mesh,
    choice: &Choice,
    motion: &BoundaryMotion,
    materials: Option<&[Option<meshmorph_morph::fem::Material>]>,
    progress: &(dyn Fn(Progress) + Sync),
) -> Result<Morphed, ApiError> {
    morph_among(mesh, choice, motion, materials, progress, None)
}

/// [`morph`] as one of the processes sharing it (`share`, see
/// [`meshmorph_morph::shared`]): each process ends with the whole morphed mesh,
/// the single process's.
pub fn morph_among(
    mesh: &Mesh,
    choice: &Choice,
    motion: &BoundaryMotion,
    materials: Option<&[Option<meshmorph_morph::fem::Material>]>,
    progress: &(dyn Fn(Progress) + Sync),
    share: Option<meshmorph_morph::shared::Among>,
) -> Result<Morphed, ApiError> {
    let original = mesh.points();
    let (points, report, solve) = meshmorph_morph::choose::morph_mesh_among(
        mesh, original, choice, motion, materials, progress, share,
    )?;
    let problems = meshmorph_morph::checks::check_result(original, &points, motion);
    if !problems.is_empty() {
        return Err(ApiError::Unsound {
            problems: problems.iter().map(ToString::to_string).collect(),
        });
    }
    let (displacement, max_displacement) = displacement_field(&points, original);
    let final_source_error = meshmorph_morph::checks::final_source_error(original, &points, motion);
    let mut moved = mesh.clone();
    moved.set_points(points)?;
    // A field of this run's, replacing one the input had: a VTK output opens in
    // ParaView ready to warp and colour by it.
    moved.set_point_field(Field::f64("displacement", 3, displacement))?;
    Ok(Morphed {
        mesh: moved,
        report,
        max_displacement,
        final_source_error,
        solve,
    })
}

/// The motion a file states (a deck's SPC set `set`, the only set when `None`; see
/// [`meshmorph_core::stated`]) on the mesh read from it: each node of the set
/// moved by its prescribed translation or fixed, in `steps` increments.
pub fn motion_from_source(
    source: &dyn Source,
    mesh: &Mesh,
    set: Option<u64>,
    steps: usize,
) -> Result<BoundaryMotion, ApiError> {
    let stated = source.stated_motion(set)?;
    let ids = mesh
        .point_ids()
        .ok_or_else(|| MorphError::input("the file's mesh has no node ids".into()))?;
    let index: std::collections::HashMap<u64, usize> =
        ids.iter().enumerate().map(|(i, &id)| (id, i)).collect();
    let mut prescribed = Vec::with_capacity(stated.nodes.len());
    for (g, d) in stated.nodes {
        let n = *index.get(&g).ok_or_else(|| {
            MorphError::input(format!(
                "constraint set {} names node {g}, which the file does not define",
                stated.set
            ))
        })?;
        prescribed.push((n, d.map_or(Motion::Fixed, Motion::Displacement)));
    }
    Ok(BoundaryMotion {
        prescribed,
        steps: meshmorph_morph::motion::checked_steps(steps)?,
        ..BoundaryMotion::default()
    })
}

/// Per cell, its material from the file for elasticity (a deck's MAT1 through the
/// cell's PSHELL or PSOLID; a shell's thickness, 1 for solids); `None` where the
/// file gives none.
pub fn materials_from_source(
    source: &dyn Source,
    mesh: &Mesh,
) -> Vec<Option<meshmorph_morph::fem::Material>> {
    source
        .cell_materials(mesh)
        .into_iter()
        .map(|m| {
            m.map(|m| meshmorph_morph::fem::Material {
                youngs_modulus: m.youngs_modulus,
                poisson: m.poisson,
                thickness: m.thickness.unwrap_or(1.0),
            })
        })
        .collect()
}

/// Stage the source's files written again with `mesh`'s points as output `out` of
/// `run` (and the copies a rewrite makes beside it, each declared to the run: a
/// copy takes a name that is no input of the run and, unless `replace_copies`, no
/// file the run did not make). Returned: what to tell the user (each copy made,
/// the format's notes).
pub fn stage_rewrite(
    run: &mut Outputs,
    out: OutputId,
    source: &dyn Source,
    mesh: &Mesh,
    options: &meshmorph_core::WriteOptions,
    replace_copies: bool,
) -> Result<Vec<String>, ApiError> {
    let output = run.path(out).to_path_buf();
    let rewritten = source
        .rewrite_points(mesh, &output, options, &|p| run.is_free(p, replace_copies))
        .map_err(|e| meshmorph_io::IoError::Format(e.in_file(&output)))?;
    let mut said = Vec::new();
    // A case (a folder of files): every file under the one output.
    if rewritten.files.first().is_some_and(|f| f.output != output) {
        let copies = rewritten.files[1..]
            .iter()
            .filter(|f| !f.source.as_os_str().is_empty())
            .count();
        if copies > 0 {
            said.push(format!(
                "the input's other {copies} file(s) copied as they are beside the moved points"
            ));
        }
        run.stage_files(
            out,
            rewritten
                .files
                .into_iter()
                .map(|f| (f.output, f.bytes))
                .collect(),
        )
        .map_err(meshmorph_io::IoError::from)?;
        said.extend(rewritten.notes);
        return Ok(said);
    }
    for (k, f) in rewritten.files.iter().enumerate() {
        let id = if k == 0 {
            out
        } else {
            run.output(&f.output).map_err(meshmorph_io::IoError::from)?
        };
        run.stage_bytes(id, &f.bytes)
            .map_err(meshmorph_io::IoError::from)?;
        if k > 0 {
            said.push(format!(
                "{} -> {} (a file of the input with moved points)",
                f.source.display(),
                f.output.display()
            ));
        }
    }
    said.extend(rewritten.notes);
    Ok(said)
}

/// The morph's displacements as a Nastran f06 displacement table (subcase 1,
/// translations; rotations 0), by node id (1, 2, ... when the mesh has none).
pub fn write_f06_displacements(mesh: &Mesh, out: &mut dyn std::io::Write) -> std::io::Result<()> {
    let displacement = mesh
        .point_data()
        .iter()
        .find(|f| f.name == "displacement" && f.components == 3)
        .and_then(|f| match &f.values {
            meshmorph_core::FieldValues::F64(v) => Some(v.as_slice()),
            meshmorph_core::FieldValues::I64(_) => None,
        })
        .unwrap_or(&[]);
    let ids: Vec<u64> = match mesh.point_ids() {
        Some(ids) => ids.to_vec(),
        None => (1..=mesh.points().len() as u64).collect(),
    };
    let rows: Vec<meshmorph_nastran::f06::DisplacementRow> = ids
        .iter()
        .zip(displacement.chunks_exact(3))
        .map(|(&grid, d)| meshmorph_nastran::f06::DisplacementRow {
            grid,
            values: [d[0], d[1], d[2], 0.0, 0.0, 0.0],
        })
        .collect();
    meshmorph_nastran::f06::write_displacement_vector(out, "MESHMORPH MORPH", 1, &rows)
}

/// A mesh measured: one cell array per measure, and the measures no cell of it
/// has (a hexahedron measure on a tetrahedron mesh), left out rather than written
/// as arrays of NaN.
#[derive(Debug, Clone)]
pub struct Measured {
    /// The mesh with a cell array per measure kept (replacing one of that name).
    pub mesh: Mesh,
    /// Each measure kept, with its least and largest value.
    pub ranges: Vec<(String, f64, f64)>,
    pub left_out: Vec<String>,
}

/// Measure `mesh` by `names` (see `meshmorph_quality::all_names`, or `all`).
pub fn measure(mesh: Mesh, names: &[&str]) -> Result<Measured, ApiError> {
    let evaluated = meshmorph_quality::evaluate(&mesh, names)?;
    let (kept, empty): (Vec<_>, Vec<_>) = evaluated
        .into_iter()
        .partition(|(_, v)| v.iter().any(|x| !x.is_nan()));
    let ranges = kept
        .iter()
        .map(|(n, v)| {
            let finite = v.iter().filter(|x| !x.is_nan());
            let lo = finite.clone().fold(f64::INFINITY, |m, x| m.min(*x));
            let hi = finite.fold(f64::NEG_INFINITY, |m, x| m.max(*x));
            (n.clone(), lo, hi)
        })
        .collect();
    let mut parts = mesh.into_parts();
    parts
        .cell_data
        .retain(|f| !kept.iter().any(|(n, _)| *n == f.name));
    for (name, values) in kept {
        parts.cell_data.push(Field::f64(name, 1, values));
    }
    Ok(Measured {
        mesh: Mesh::try_new(parts)?,
        ranges,
        left_out: empty.into_iter().map(|(n, _)| n).collect(),
    })
}

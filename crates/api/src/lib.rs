//! # meshmorph-api
//!
//! meshmorph's jobs as functions over plain values, for the command line and the
//! Python package alike: the files a motion spec names read into a
//! [`BoundaryMotion`], a morph run on a mesh with the checks a careful engineer
//! makes afterwards. Formats stay behind the registry ([`Registry`]), numerics in
//! meshmorph-morph and meshmorph-quality; this crate only joins them.
//!
//! Errors name the file and what in it was wrong; none names a command-line flag
//! (a caller adds its own hint).

use std::path::{Path, PathBuf};

use meshmorph_core::{Field, Mesh};
pub use meshmorph_io::Registry;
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
    Spc(#[from] meshmorph_nastran::spc::SpcError),
    /// The morph ran but its result cannot be right (a source off its target, a
    /// non-finite or runaway displacement).
    #[error("the morph's result cannot be right: {}", problems.join("; "))]
    Unsound { problems: Vec<String> },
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
    let text = read_text(path)?;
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
                .map_err(|e| in_file(&full)(MorphError::Spec(e)))?;
                resources.surfaces.insert(f, t);
                files.push(full);
            }
        }
    }
    let motion = spec
        .resolve(mesh, &resources, steps)
        .map_err(in_file(origin))?;
    Ok(SpecMotion { motion, files })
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
}

/// Morph `mesh` by `choice` under `motion` and check the result as `morph` does
/// (sources on their targets, displacements finite and bounded): an unsound result
/// is an error, never a mesh.
pub fn morph(
    mesh: &Mesh,
    choice: &Choice,
    motion: &BoundaryMotion,
    progress: &(dyn Fn(Progress) + Sync),
) -> Result<Morphed, ApiError> {
    let original = mesh.points().to_vec();
    let (points, report, _) =
        meshmorph_morph::morph_mesh(mesh, &original, choice, motion, None, progress)?;
    let problems = meshmorph_morph::checks::check_result(&original, &points, motion);
    if !problems.is_empty() {
        return Err(ApiError::Unsound {
            problems: problems.iter().map(ToString::to_string).collect(),
        });
    }
    let displacement: Vec<f64> = points
        .iter()
        .zip(&original)
        .flat_map(|(p, q)| [p[0] - q[0], p[1] - q[1], p[2] - q[2]])
        .collect();
    let max_displacement = displacement
        .chunks_exact(3)
        .map(|d| (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt())
        .fold(0.0, f64::max);
    let final_source_error =
        meshmorph_morph::checks::final_source_error(&original, &points, motion);
    let mut moved = mesh.clone();
    moved.set_points(points)?;
    moved.set_point_field(Field::f64("displacement", 3, displacement))?;
    Ok(Morphed {
        mesh: moved,
        report,
        max_displacement,
        final_source_error,
    })
}

/// The motion a deck states (see [`meshmorph_nastran::spc`]): SPC set `sid`'s
/// nodes (the only set when `None`) on the mesh read from that deck, moved by
/// their SPCD or fixed, in `steps` increments.
pub fn motion_from_deck(
    deck: &meshmorph_nastran::BulkData,
    mesh: &Mesh,
    sid: Option<u64>,
    steps: usize,
) -> Result<BoundaryMotion, ApiError> {
    let spc = meshmorph_nastran::spc::spc_motion(deck, sid)?;
    let ids = mesh
        .point_ids()
        .ok_or_else(|| MorphError::Input("the deck's mesh has no GRID ids".into()))?;
    let index: std::collections::HashMap<u64, usize> =
        ids.iter().enumerate().map(|(i, &id)| (id, i)).collect();
    let mut prescribed = Vec::with_capacity(spc.nodes.len());
    for (g, d) in spc.nodes {
        let n = *index.get(&g).ok_or_else(|| {
            MorphError::Input(format!(
                "SPC set {} names GRID {g}, which the deck does not define",
                spc.sid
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

/// Per cell, its material from the deck for elasticity (MAT1 through the cell's
/// PSHELL or PSOLID; a shell's thickness, 1 for solids); `None` where the deck
/// gives none.
pub fn deck_materials(
    deck: &meshmorph_nastran::BulkData,
    mesh: &Mesh,
) -> Vec<Option<meshmorph_morph::fem::Material>> {
    meshmorph_nastran::materials::cell_materials(deck, mesh)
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

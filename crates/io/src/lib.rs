//! # meshmorph-io
//!
//! The format registry, in the manner of Symphonia's umbrella crate: every format
//! crate registers one [`MeshFormat`] here. A file's format is chosen by the
//! override (`--from` / `--to`), then by its extension, then, for reading, by the
//! best content score of its first bytes (`.msh` is both Gmsh and Fluent; a file
//! named `.dat` may be anything).
//!
//! Every write goes through [`Outputs`] (the module [`outputs`]): outputs are
//! checked against the run's inputs and each other before any work, written to
//! temporaries and renamed over their targets all together, so a failure never
//! leaves a half-written file or a half-written set of files behind. `-` means
//! standard input or output.

use std::io::{Read, Write};
use std::path::Path;

use meshmorph_core::{
    FormatError, Input, Mesh, MeshFormat, ReadNotes, ReadOptions, Source, WriteOptions,
};

pub mod isolated;
pub mod outputs;

pub use outputs::signals::remove_temporaries_on_signals;
pub use outputs::{check_input, FileError, FileErrorKind, OutputId, Outputs};

/// Every format meshmorph knows.
pub struct Registry {
    formats: Vec<Box<dyn MeshFormat>>,
    /// The child process crash-prone formats are read in, when there is one.
    isolation: Option<isolated::Isolation>,
}

/// How many bytes content sniffing looks at.
const HEAD: usize = 4096;

/// Errors of the registry itself (the formats' own errors pass through).
#[derive(Debug, thiserror::Error)]
pub enum IoError {
    #[error("unknown format {0:?}")]
    UnknownFormat(String),
    #[error("{path}: cannot tell the format from the extension or the content; name it")]
    Undetected { path: String },
    #[error(transparent)]
    Format(#[from] FormatError),
    #[error(transparent)]
    File(#[from] FileError),
    #[error("{path}: {warning} (an error in a strict reading)")]
    Strict { path: String, warning: String },
    #[error("{path}: no mesh found: read as {format}, the file holds no points and no cells")]
    NoMesh { path: String, format: String },
}

/// A file that parses but holds nothing (a board file named `.bdf`, an empty
/// `.cas`, text that OBJ's lenient grammar skips) is no mesh: an error, never an
/// empty result with exit 0.
pub fn non_empty(mesh: Mesh, path: &Path, format: &dyn MeshFormat) -> Result<Mesh, IoError> {
    if mesh.points().is_empty() && mesh.cells().is_empty() {
        return Err(IoError::NoMesh {
            path: if path == Path::new("-") {
                "standard input".into()
            } else {
                path.display().to_string()
            },
            format: format.info().name.to_string(),
        });
    }
    Ok(mesh)
}

impl Default for Registry {
    fn default() -> Self {
        #[allow(unused_mut)]
        let mut formats: Vec<Box<dyn MeshFormat>> = vec![
            Box::new(meshmorph_nastran::NastranFormat),
            Box::new(meshmorph_vtk::XmlVtkFormat::UNSTRUCTURED),
            Box::new(meshmorph_vtk::XmlVtkFormat::POLYDATA),
            Box::new(meshmorph_vtk::XmlVtkFormat::STRUCTURED),
            Box::new(meshmorph_vtk::ParallelVtkFormat::UNSTRUCTURED),
            Box::new(meshmorph_vtk::ParallelVtkFormat::POLYDATA),
            Box::new(meshmorph_vtk::XmlLatticeFormat::RECTILINEAR),
            Box::new(meshmorph_vtk::XmlLatticeFormat::IMAGE),
            Box::new(meshmorph_vtk::LegacyVtkFormat),
            Box::new(meshmorph_gmsh::GmshFormat),
            Box::new(meshmorph_fluent::FluentFormat),
            Box::new(meshmorph_openfoam::OpenFoamFormat),
            Box::new(meshmorph_su2::Su2Format),
            Box::new(meshmorph_abaqus::AbaqusFormat),
            Box::new(meshmorph_stl::StlFormat),
            Box::new(meshmorph_obj::ObjFormat),
            Box::new(meshmorph_gltf::GltfFormat::GLTF),
            Box::new(meshmorph_gltf::GltfFormat::GLB),
        ];
        #[cfg(feature = "cgns")]
        formats.push(Box::new(meshmorph_cgns::CgnsFormat));
        Registry {
            formats,
            isolation: None,
        }
    }
}

/// The first bytes of a file, for content sniffing; none for a folder (a case,
/// which [`Registry::detect_read`] asks the formats about).
pub fn read_head(path: &Path) -> Result<Vec<u8>, IoError> {
    if path.is_dir() {
        return Ok(Vec::new());
    }
    let io = |e| FormatError::Io {
        path: Some(path.to_path_buf()),
        source: e,
    };
    let mut head = Vec::with_capacity(HEAD);
    meshmorph_core::files::open_input(path)
        .map_err(io)?
        .take(HEAD as u64)
        .read_to_end(&mut head)
        .map_err(io)?;
    Ok(head)
}

fn extension(path: &Path) -> Option<String> {
    path.extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase())
}

impl Registry {
    /// Read the formats whose reader a corrupt file can crash
    /// ([`MeshFormat::crash_prone`]) in a child process, `isolation`'s program (see
    /// [`isolated`]).
    pub fn isolating(mut self, isolation: isolated::Isolation) -> Registry {
        self.isolation = Some(isolation);
        self
    }

    /// The child process to read `f`'s files in, when `f` can crash and the
    /// registry isolates.
    fn isolation_for(&self, f: &dyn MeshFormat) -> Option<&isolated::Isolation> {
        self.isolation.as_ref().filter(|_| f.crash_prone())
    }

    /// Read `path` with `f`: in the isolating child when `f` can crash.
    fn read_file(
        &self,
        f: &dyn MeshFormat,
        path: &Path,
        options: &ReadOptions,
    ) -> Result<(Mesh, ReadNotes), FormatError> {
        match self.isolation_for(f) {
            Some(iso) => isolated::read_in_child(iso, f, path, options),
            None => f.read_path_noted(path, options),
        }
    }

    pub fn formats(&self) -> impl Iterator<Item = &dyn MeshFormat> {
        self.formats.iter().map(|f| f.as_ref())
    }

    /// Whether `path` is a folder that a format reads as one mesh (a case).
    pub fn is_mesh_folder(&self, path: &Path) -> bool {
        path.is_dir() && self.formats().any(|f| f.claims_folder(path))
    }

    pub fn by_name(&self, name: &str) -> Result<&dyn MeshFormat, IoError> {
        let lower = name.to_ascii_lowercase();
        self.formats()
            .find(|f| f.info().name == lower || f.info().extensions.contains(&lower.as_str()))
            .ok_or(IoError::UnknownFormat(name.to_string()))
    }

    fn by_extension(&self, path: &Path) -> Vec<&dyn MeshFormat> {
        match extension(path) {
            Some(ext) => self
                .formats()
                .filter(|f| f.info().extensions.contains(&ext.as_str()))
                .collect(),
            None => Vec::new(),
        }
    }

    /// The format to read `path` (whose first bytes are `head`) with.
    pub fn detect_read(
        &self,
        path: &Path,
        head: &[u8],
        name: Option<&str>,
    ) -> Result<&dyn MeshFormat, IoError> {
        if let Some(n) = name {
            return self.by_name(n);
        }
        if path.is_dir() {
            return self
                .formats()
                .find(|f| f.claims_folder(path))
                .ok_or_else(|| IoError::Undetected {
                    path: path.display().to_string(),
                });
        }
        let candidates = self.by_extension(path);
        // One format owns the extension: trust it. Several (or none): ask the content.
        if candidates.len() == 1 {
            return Ok(candidates[0]);
        }
        let pool: Vec<&dyn MeshFormat> = if candidates.is_empty() {
            self.formats().collect()
        } else {
            candidates
        };
        pool.into_iter()
            .map(|f| (f.score(head), f))
            .filter(|(s, _)| *s > 0)
            .max_by_key(|(s, _)| *s)
            .map(|(_, f)| f)
            .ok_or_else(|| IoError::Undetected {
                path: path.display().to_string(),
            })
    }

    /// Whether `format` writes files with `path`'s extension (e.g. `fluent` and
    /// `gmsh` both write `.msh`).
    pub fn writes_extension(&self, format: &str, path: &Path) -> bool {
        self.by_extension(path)
            .iter()
            .any(|f| f.info().can_write && f.info().name == format)
    }

    /// The format to write `path` with.
    pub fn detect_write(
        &self,
        path: &Path,
        name: Option<&str>,
    ) -> Result<&dyn MeshFormat, IoError> {
        if let Some(n) = name {
            return self.by_name(n);
        }
        // A folder, or a name without an extension: a format that writes folders.
        let folder = path.is_dir() || (path != Path::new("-") && path.extension().is_none());
        let by_folder = folder
            .then(|| self.formats().find(|f| f.writes_folders()))
            .flatten();
        by_folder
            .or_else(|| {
                self.by_extension(path)
                    .into_iter()
                    .find(|f| f.info().can_write)
            })
            .ok_or_else(|| IoError::Undetected {
                path: path.display().to_string(),
            })
    }

    /// Read a mesh from `path` (`-` for standard input). Files are not loaded
    /// whole here: only their head, to detect the format, which then reads the file
    /// its own way (streaming, for text formats).
    pub fn read(&self, path: &Path, format: Option<&str>) -> Result<Mesh, IoError> {
        self.read_with(path, format, &ReadOptions::new())
    }

    /// [`Registry::read`] with the format's read options (`-I KEY=VALUE`).
    pub fn read_with(
        &self,
        path: &Path,
        format: Option<&str>,
        options: &ReadOptions,
    ) -> Result<Mesh, IoError> {
        if path == Path::new("-") {
            let mut data = Vec::new();
            std::io::stdin()
                .read_to_end(&mut data)
                .map_err(|e| FormatError::Io {
                    path: None,
                    source: e,
                })?;
            let f = self.detect_read(path, &data[..data.len().min(HEAD)], format)?;
            let mesh = f.read_with(
                Input {
                    path: None,
                    data: &data,
                },
                options,
            )?;
            return non_empty(mesh, path, f);
        }
        let head = read_head(path)?;
        let f = self.detect_read(path, &head, format)?;
        let mesh = match self.isolation_for(f) {
            Some(iso) => isolated::read_in_child(iso, f, path, options).map(|(m, _)| m),
            None => f.read_path_with(path, options),
        }
        .map_err(|e| IoError::Format(e.in_file(path)))?;
        non_empty(mesh, path, f)
    }

    /// [`Registry::read_with`], declaring to `run` the file and every other file the
    /// read opened (a deck's INCLUDEs): each is checked against the run's outputs.
    /// The read's warnings go to the run ([`Outputs::take_warnings`]); in a strict
    /// run ([`Outputs::set_strict`]) the first is an error.
    pub fn read_into_run(
        &self,
        run: &mut Outputs,
        path: &Path,
        format: Option<&str>,
        options: &ReadOptions,
    ) -> Result<Mesh, IoError> {
        Ok(self.read_noted_into_run(run, path, format, options)?.mesh)
    }

    /// Convert `path` to the output `id` of `run`: read as [`Registry::read_into_run`]
    /// does, then written in the output's format. A file converted to its own format
    /// is rewritten whole by its [`Source`] when it can ([`Source::rewrite`]: a deck
    /// keeps every card), from the one parse; else the mesh is written, and what the
    /// file held besides it (`NAME count`) is returned, for the caller to say.
    #[allow(clippy::too_many_arguments)]
    pub fn convert_into_run(
        &self,
        run: &mut Outputs,
        path: &Path,
        from: Option<&str>,
        read_options: &ReadOptions,
        id: OutputId,
        to: Option<&str>,
        options: &WriteOptions,
    ) -> Result<Converted, IoError> {
        let out_path = run.path(id).to_path_buf();
        let target = self.detect_write(&out_path, to)?;
        let same_format = path != Path::new("-")
            && read_options.is_empty()
            && !target.writes_folders()
            && self.detect_read(path, &read_head(path)?, from)?.info().name == target.info().name;
        let opened = match same_format {
            true => self.open_source_into_run(run, path, from, read_options)?,
            false => None,
        };
        let (mesh, left_out) = match opened {
            Some(Opened {
                mesh,
                source,
                left_out,
            }) => {
                let mut rewrote = false;
                run.stage(id, |w| match source.rewrite(w, options) {
                    Some(done) => {
                        rewrote = true;
                        done
                    }
                    None => target.write_noted(&mesh, w, options).map(|_| ()),
                })
                .map_err(|e| IoError::Format(e.in_file(&out_path)))?;
                let left_out = if rewrote { Vec::new() } else { left_out };
                return Ok(Converted { mesh, left_out });
            }
            None => {
                let read = self.read_noted_into_run(run, path, from, read_options)?;
                (read.mesh, read.left_out)
            }
        };
        self.stage(&mesh, run, id, to, options)?;
        Ok(Converted { mesh, left_out })
    }

    /// [`Registry::read_into_run`], with the format read and what the file holds
    /// besides the mesh.
    pub fn read_noted_into_run(
        &self,
        run: &mut Outputs,
        path: &Path,
        format: Option<&str>,
        options: &ReadOptions,
    ) -> Result<ReadFile, IoError> {
        run.input(path)?;
        if path == Path::new("-") {
            return Ok(ReadFile {
                mesh: self.read_with(path, format, options)?,
                format: None,
                left_out: Vec::new(),
                kept: Default::default(),
            });
        }
        let head = read_head(path)?;
        let f = self.detect_read(path, &head, format)?;
        let (mesh, mut notes) = self
            .read_file(f, path, options)
            .map_err(|e| IoError::Format(e.in_file(path)))?;
        let mesh = non_empty(mesh, path, f)?;
        let kept = std::mem::take(&mut notes.kept);
        let left_out = take_notes(run, path, notes)?;
        Ok(ReadFile {
            mesh,
            format: Some(f.info().name),
            left_out,
            kept,
        })
    }

    /// Read `path` into `run` as [`Registry::read_into_run`] does, but as a
    /// [`Source`] when its format can rewrite its files in place
    /// ([`MeshFormat::open_source`]): the mesh and the source from one parse.
    /// `None` for a format that cannot (or standard input): read the mesh instead.
    pub fn open_source_into_run(
        &self,
        run: &mut Outputs,
        path: &Path,
        format: Option<&str>,
        options: &ReadOptions,
    ) -> Result<Option<Opened>, IoError> {
        if path == Path::new("-") {
            return Ok(None);
        }
        run.input(path)?;
        let head = read_head(path)?;
        let f = self.detect_read(path, &head, format)?;
        let Some(opened) = f.open_source(path, options) else {
            return Ok(None);
        };
        let (mesh, notes, source) = opened.map_err(|e| IoError::Format(e.in_file(path)))?;
        let mesh = non_empty(mesh, path, f)?;
        let left_out = take_notes(run, path, notes)?;
        Ok(Some(Opened {
            mesh,
            source,
            left_out,
        }))
    }

    /// Write `mesh` to `path` (`-` for standard output) atomically, as a run of its
    /// own: `path` is checked as [`Outputs::output`] checks it.
    pub fn write(
        &self,
        mesh: &Mesh,
        path: &Path,
        format: Option<&str>,
        options: &WriteOptions,
    ) -> Result<(), IoError> {
        let mut run = Outputs::new();
        let id = run.output(path)?;
        self.stage(mesh, &mut run, id, format, options)?;
        run.commit()?;
        Ok(())
    }

    /// Stage `mesh` as the output `id` of `run` (written when the run commits).
    pub fn stage(
        &self,
        mesh: &Mesh,
        run: &mut Outputs,
        id: OutputId,
        format: Option<&str>,
        options: &WriteOptions,
    ) -> Result<(), IoError> {
        let path = run.path(id).to_path_buf();
        let f = self.detect_write(&path, format)?;
        if let Some(files) = f.write_files(mesh, &path, options) {
            let files = files.map_err(|e| IoError::Format(e.in_file(&path)))?;
            run.stage_files(
                id,
                files
                    .files
                    .into_iter()
                    .map(|f| (f.output, f.bytes))
                    .collect(),
            )?;
            for note in files.notes {
                run.note(&path, note);
            }
            return Ok(());
        }
        let mut notes = Vec::new();
        run.stage(id, |w| {
            notes = f.write_noted(mesh, w, options)?;
            Ok(())
        })
        .map_err(|e| IoError::Format(e.in_file(&path)))?;
        for note in notes {
            run.note(&path, note);
        }
        Ok(())
    }
}

/// A file opened as its format's [`Source`] (see [`Registry::open_source_into_run`]).
pub struct Opened {
    pub mesh: Mesh,
    pub source: Box<dyn Source>,
    /// What the file holds besides the mesh, `NAME count`.
    pub left_out: Vec<String>,
}

/// A file read into a run (see [`Registry::read_noted_into_run`]).
#[derive(Debug)]
pub struct ReadFile {
    pub mesh: Mesh,
    /// The format it was read as (`None` for standard input).
    pub format: Option<&'static str>,
    /// What the file holds besides the mesh, `NAME count`.
    pub left_out: Vec<String>,
    /// What the format keeps as it was but does not model, by name and count.
    pub kept: std::collections::BTreeMap<String, usize>,
}

/// A conversion's mesh, and what its file held that the output leaves out.
#[derive(Debug)]
pub struct Converted {
    pub mesh: Mesh,
    /// `NAME count` per kind of record the output lacks (a deck's loads and
    /// properties in a VTU file); empty when the file was rewritten whole.
    pub left_out: Vec<String>,
}

/// Write one file through `body`, as a run of its own (see [`Outputs`]): checked,
/// written to a temporary, renamed over `path`. On any error the temporary is
/// removed and `path` is untouched.
pub fn write_atomically(
    path: &Path,
    body: impl FnOnce(&mut dyn Write) -> Result<(), FormatError>,
) -> Result<(), IoError> {
    let mut run = Outputs::new();
    let id = run.output(path)?;
    run.stage(id, body).map_err(|e| e.in_file(path))?;
    run.commit()?;
    Ok(())
}

/// Declare to `run` the other files a read of `path` opened, pass on its warnings
/// (the first an error in a strict run) and notes; what the file held besides the
/// mesh is returned.
fn take_notes(run: &mut Outputs, path: &Path, notes: ReadNotes) -> Result<Vec<String>, IoError> {
    for other in &notes.files {
        run.input(other)?;
    }
    for warning in notes.warnings {
        if run.strict() {
            return Err(IoError::Strict {
                path: path.display().to_string(),
                warning,
            });
        }
        run.warn(path, warning);
    }
    for note in notes.notes {
        run.note(path, note);
    }
    Ok(notes.left_out)
}

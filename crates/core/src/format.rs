//! The one way a format plugs in: the object-safe [`MeshFormat`] trait.

use std::collections::BTreeMap;
use std::io::Write;
use std::path::Path;

use crate::{FormatError, Mesh};

/// The read and write option (`K/N`) of a format whose files hold a mesh in
/// pieces (VTK's parallel files): read only the `K`-th of `N` runs of the pieces,
/// or write the mesh as the `K`-th of `N` parts, each process of a run over
/// several its own.
pub const PART_OPTION: &str = "part";

/// What a format is called and how it is recognised.
#[derive(Debug, Clone)]
pub struct FormatInfo {
    /// Short name used by `--from` / `--to` (`nastran`, `vtu`).
    pub name: &'static str,
    pub description: &'static str,
    /// Extensions without the dot, lower case.
    pub extensions: &'static [&'static str],
    pub can_read: bool,
    pub can_write: bool,
    /// Write options the format understands, as `(key, meaning)`.
    pub write_options: &'static [(&'static str, &'static str)],
    /// Read options the format understands, as `(key, meaning)`.
    pub read_options: &'static [(&'static str, &'static str)],
    /// A surface format: a volume mesh is written as its boundary surface.
    pub surface_only: bool,
}

/// The bytes of one input, and its path when it came from a file (needed to resolve
/// relative includes).
#[derive(Debug, Clone, Copy)]
pub struct Input<'a> {
    pub path: Option<&'a Path>,
    pub data: &'a [u8],
}

/// What a read learnt besides the mesh (see [`MeshFormat::read_path_noted`]).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ReadNotes {
    /// Files read besides the one named (a deck's INCLUDEs).
    pub files: Vec<std::path::PathBuf>,
    /// What the reader let pass but a user should hear of: a structure real files
    /// omit legitimately (a deck's ENDDATA). A strict reading takes each as an error.
    pub warnings: Vec<String>,
    /// What the file holds that the mesh does not (a deck's loads, properties and
    /// other cards, as `NAME count`): a conversion to another format leaves them
    /// out, and says so.
    pub left_out: Vec<String>,
    /// What the reader did that a user should hear of but that loses nothing
    /// (poly-lines split into segments).
    pub notes: Vec<String>,
    /// Records the format keeps as they were but does not model (a deck's cards
    /// meshmorph has no type for), by name and count: a rewrite in the file's own
    /// format writes them back.
    pub kept: BTreeMap<String, usize>,
}

/// One file written again by [`Source::rewrite_points`].
#[derive(Debug, Clone, PartialEq)]
pub struct RewrittenFile {
    /// The file of the source it is a copy of.
    pub source: std::path::PathBuf,
    pub output: std::path::PathBuf,
    pub bytes: Vec<u8>,
}

/// The files of a source written again with its points moved, the output first,
/// and what the rewrite did that a user should hear of.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Rewritten {
    pub files: Vec<RewrittenFile>,
    pub notes: Vec<String>,
}

impl Rewritten {
    /// A source that is one file, written again as `output`.
    pub fn single(output: &Path, bytes: Vec<u8>, notes: Vec<String>) -> Rewritten {
        Rewritten {
            files: vec![RewrittenFile {
                source: Default::default(),
                output: output.to_path_buf(),
                bytes,
            }],
            notes,
        }
    }
}

/// A file read whole into its format's own model, so that it can be written again
/// with only its points moved (an in-place morph) and asked what it states besides
/// the mesh (see [`crate::stated`]), all from one parse. Made by
/// [`MeshFormat::open_source`].
pub trait Source: Send + Sync {
    /// The file again, its text going to `output`, with each of its points where
    /// `mesh` (the mesh read from it, moved) has it and everything else as it was.
    /// A file whose points live in several files (a deck's INCLUDEs) comes back as
    /// several: the output, then copies of the others beside it under the first
    /// name `is_free` accepts (so no copy replaces a file the caller cares for).
    fn rewrite_points(
        &self,
        mesh: &Mesh,
        output: &Path,
        options: &WriteOptions,
        is_free: &dyn Fn(&Path) -> bool,
    ) -> Result<Rewritten, FormatError>;

    /// The nodes constraint set `set` (the file's only set when `None`) holds, and
    /// their prescribed motion. The default: the format states none.
    fn stated_motion(
        &self,
        set: Option<u64>,
    ) -> Result<crate::stated::StatedMotion, crate::stated::StatedMotionError> {
        let _ = set;
        Err(crate::stated::StatedMotionError::NoConstraints {
            records: "constraints",
        })
    }

    /// The file written again in its own format with `options`, whole, keeping
    /// what a mesh cannot hold (a deck's loads, properties and case control): a
    /// conversion to the same format. `None`: the format has no such path, and the
    /// mesh is written instead.
    fn rewrite(
        &self,
        out: &mut dyn Write,
        options: &WriteOptions,
    ) -> Option<Result<(), FormatError>> {
        let _ = (out, options);
        None
    }

    /// Per cell of `mesh` (the mesh read from this source), its material, `None`
    /// where the file gives none. The default: none anywhere.
    fn cell_materials(&self, mesh: &Mesh) -> Vec<Option<crate::stated::CellMaterial>> {
        vec![None; mesh.cell_count()]
    }
}

/// Format-specific options, `key=value` pairs from the command line (`-O field=large`
/// for writing, `-I triangulate=yes` for reading). Each format lists the keys it takes
/// in [`FormatInfo::write_options`] / [`FormatInfo::read_options`] and rejects the rest.
#[derive(Debug, Clone, Default)]
pub struct FormatOptions {
    values: BTreeMap<String, String>,
}

/// Options for writing (see [`FormatOptions`]).
pub type WriteOptions = FormatOptions;
/// Options for reading (see [`FormatOptions`]).
pub type ReadOptions = FormatOptions;

impl FormatOptions {
    pub fn new() -> Self {
        Self::default()
    }

    pub fn set(&mut self, key: impl Into<String>, value: impl Into<String>) -> &mut Self {
        self.values.insert(key.into(), value.into());
        self
    }

    pub fn with(mut self, key: impl Into<String>, value: impl Into<String>) -> Self {
        self.set(key, value);
        self
    }

    pub fn get(&self, key: &str) -> Option<&str> {
        self.values.get(key).map(String::as_str)
    }

    pub fn is_empty(&self) -> bool {
        self.values.is_empty()
    }

    /// Every `(key, value)`, by key.
    pub fn iter(&self) -> impl Iterator<Item = (&str, &str)> {
        self.values.iter().map(|(k, v)| (k.as_str(), v.as_str()))
    }

    /// Fail on any key the format does not take for writing.
    pub fn check_known(&self, info: &FormatInfo) -> Result<(), FormatError> {
        self.check_keys(info.name, "write", info.write_options)
    }

    /// Fail on any key the format does not take for reading.
    pub fn check_known_read(&self, info: &FormatInfo) -> Result<(), FormatError> {
        self.check_keys(info.name, "read", info.read_options)
    }

    fn check_keys(
        &self,
        name: &str,
        what: &str,
        known: &[(&str, &str)],
    ) -> Result<(), FormatError> {
        for key in self.values.keys() {
            if !known.iter().any(|(k, _)| k == key) {
                let keys: Vec<&str> = known.iter().map(|(k, _)| *k).collect();
                return Err(FormatError::Unsupported(format!(
                    "{name} does not take the {what} option {key:?} (it takes: {})",
                    if keys.is_empty() {
                        "none".to_string()
                    } else {
                        keys.join(", ")
                    }
                )));
            }
        }
        Ok(())
    }

    /// The value of `key` among `choices`, or `default` when unset.
    pub fn choice<'a>(
        &'a self,
        key: &str,
        choices: &[&'a str],
        default: &'a str,
    ) -> Result<&'a str, FormatError> {
        match self.get(key) {
            None => Ok(default),
            Some(v) if choices.contains(&v) => Ok(v),
            Some(v) => Err(FormatError::Unsupported(format!(
                "option {key}={v}: expected one of {}",
                choices.join(", ")
            ))),
        }
    }

    /// The value of `key` as a whole number from 1 to `max`, or `default` when unset.
    pub fn count(&self, key: &str, default: usize, max: usize) -> Result<usize, FormatError> {
        match self.get(key) {
            None => Ok(default),
            Some(v) => v
                .parse::<usize>()
                .ok()
                .filter(|n| (1..=max).contains(n))
                .ok_or_else(|| {
                    FormatError::Unsupported(format!(
                        "option {key}={v}: expected a whole number from 1 to {max}"
                    ))
                }),
        }
    }

    /// The value of `key` as a finite, non-negative number, or `default` when unset.
    pub fn non_negative(&self, key: &str, default: f64) -> Result<f64, FormatError> {
        match self.get(key) {
            None => Ok(default),
            Some(v) => v
                .parse::<f64>()
                .ok()
                .filter(|x| x.is_finite() && *x >= 0.0)
                .ok_or_else(|| {
                    FormatError::Unsupported(format!(
                        "option {key}={v}: expected a non-negative number"
                    ))
                }),
        }
    }
}

/// A mesh file format. Object-safe so that the registry can hold `Box<dyn MeshFormat>`.
pub trait MeshFormat: Send + Sync {
    fn info(&self) -> &FormatInfo;

    /// How sure the format is, from the first bytes of a file, that the file is its
    /// own: 0 (not mine) to 100 (a magic marker matched).
    fn score(&self, head: &[u8]) -> u8;

    fn read(&self, input: Input<'_>) -> Result<Mesh, FormatError>;

    /// Read with options. The default takes none; formats with read options
    /// override it.
    fn read_with(&self, input: Input<'_>, options: &ReadOptions) -> Result<Mesh, FormatError> {
        options.check_known_read(self.info())?;
        self.read(input)
    }

    /// Read a file with options: [`MeshFormat::read_path`] when there are none, else
    /// the whole file through [`MeshFormat::read_with`].
    fn read_path_with(
        &self,
        path: &std::path::Path,
        options: &ReadOptions,
    ) -> Result<Mesh, FormatError> {
        if options.is_empty() {
            return self.read_path(path);
        }
        options.check_known_read(self.info())?;
        let data = crate::files::read_format_input(path)?;
        self.read_with(
            Input {
                path: Some(path),
                data: &data,
            },
            options,
        )
    }

    /// [`MeshFormat::read_path_with`], with what the read learnt besides the mesh:
    /// every other file it opened (a deck's INCLUDEs), so that a run can refuse to
    /// write over any of them, and what it let pass with a warning (a deck without
    /// ENDDATA). The default opens no other file and warns of nothing.
    fn read_path_noted(
        &self,
        path: &std::path::Path,
        options: &ReadOptions,
    ) -> Result<(Mesh, ReadNotes), FormatError> {
        Ok((self.read_path_with(path, options)?, ReadNotes::default()))
    }

    /// Read a file. The default reads it whole and calls [`MeshFormat::read`];
    /// formats that can stream (text formats, large files) override it.
    fn read_path(&self, path: &std::path::Path) -> Result<Mesh, FormatError> {
        let data = crate::files::read_format_input(path)?;
        self.read(Input {
            path: Some(path),
            data: &data,
        })
    }

    /// Read `path` as a [`Source`]: the mesh, what the read learnt besides it, and
    /// the model to write the file again with its points moved. `None`: the format
    /// cannot rewrite its files in place (a morph writes the mesh instead).
    #[allow(clippy::type_complexity)]
    fn open_source(
        &self,
        path: &Path,
        options: &ReadOptions,
    ) -> Option<Result<(Mesh, ReadNotes, Box<dyn Source>), FormatError>> {
        let _ = (path, options);
        None
    }

    /// Whether the folder `path` is a mesh of this format (a format whose mesh is a
    /// folder of files, as an OpenFOAM case is). The default: no format reads
    /// folders.
    fn claims_folder(&self, path: &Path) -> bool {
        let _ = path;
        false
    }

    /// Whether the format's reader is a C library that a corrupt file can crash
    /// (CGNS through libhdf5): a registry that can read in a child process does so
    /// for it, so that a crash is that file's error and not the end of the run.
    fn crash_prone(&self) -> bool {
        false
    }

    /// Whether the format writes a folder of files rather than one file, so that
    /// an output named without an extension (or an existing folder) is its own.
    fn writes_folders(&self) -> bool {
        false
    }

    /// Write `mesh` as several files, for a format whose mesh is a folder of them:
    /// every file and its bytes (paths under `output`, which names the folder, or
    /// a file in it that names the case), and what the writer chose that a user
    /// should hear of. `None`: the format writes one stream ([`MeshFormat::write`]).
    fn write_files(
        &self,
        mesh: &Mesh,
        output: &Path,
        options: &WriteOptions,
    ) -> Option<Result<Rewritten, FormatError>> {
        let _ = (mesh, output, options);
        None
    }

    /// [`MeshFormat::write`], with what the writer chose that a user should hear
    /// of (placeholder values it had to make up, cells it left out). The default
    /// says nothing.
    fn write_noted(
        &self,
        mesh: &Mesh,
        out: &mut dyn Write,
        options: &WriteOptions,
    ) -> Result<Vec<String>, FormatError> {
        self.write(mesh, out, options)?;
        Ok(Vec::new())
    }

    fn write(
        &self,
        mesh: &Mesh,
        out: &mut dyn Write,
        options: &WriteOptions,
    ) -> Result<(), FormatError> {
        let _ = (mesh, out, options);
        Err(FormatError::Unsupported(format!(
            "{} cannot be written",
            self.info().name
        )))
    }
}

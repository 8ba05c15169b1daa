//! # meshmorph-openfoam
//!
//! OpenFOAM's polyMesh (`constant/polyMesh`: `points`, `faces`, `owner`,
//! `neighbour`, `boundary`, and `cellZones`, `faceZones`, `pointZones` when
//! present), read, written and rewritten in place.
//!
//! - A case is a folder: it is named by the case folder, its `constant/polyMesh`,
//!   or a `.foam` file in it (the empty file ParaView opens a case by).
//! - Files are FoamFiles (see [`foamfile`]): ASCII or binary (label and scalar
//!   widths from `arch`), each plain or `.gz`.
//! - Cells are rebuilt from their faces ([`cells`]) as for Fluent: tetrahedra,
//!   pyramids, wedges, hexahedra in VTK order with positive volume, any other cell
//!   a polyhedron. Patches become surface cells in a cell set named after the
//!   patch, with the cell field [`PATCH_TYPE`]; zones become sets.
//! - Writing ([`write`]): faces from the 3D cells in OpenFOAM's order (internal
//!   faces upper-triangular, each patch contiguous), patches from surface cells'
//!   sets or groups, `defaultFaces` for the rest.
//! - In place ([`PolyMeshSource`]): only `points` is written again, in its own
//!   encoding and scalar width, its header and comments kept; every other file of
//!   the case is left alone (or copied as it is to another case).
//!
//! Written by hand: no maintained Rust crate reads OpenFOAM's files, and the format
//! is a small tokenised text with raw binary runs inside its parentheses, which a
//! byte cursor handles more simply than a parser combinator.
//!
//! # References
//! OpenFOAM User Guide, "Mesh description" (polyMesh files, face order, owner and
//! neighbour) and "File input/output" (FoamFile header, list syntax); the
//! `faceCompactList` binary layout as OpenFOAM's `CompactListList` writes it;
//! VTK's `vtkOpenFOAMReader`.

pub mod cells;
pub mod foamfile;
pub mod model;
pub mod read;
mod stream;
pub mod write;

use std::path::{Path, PathBuf};

use meshmorph_core::{
    FormatError, FormatInfo, Input, Mesh, MeshFormat, ReadNotes, ReadOptions, Rewritten,
    RewrittenFile, Source, WriteOptions,
};

pub use cells::polymesh_to_mesh;
pub use model::PolyMesh;
pub use read::{is_case_folder, polymesh_folder, read_polymesh};
pub use write::write_polymesh;

/// Cell field holding each surface cell's patch type code (see
/// [`model::PATCH_TYPES`]); `-1` on volume cells.
pub const PATCH_TYPE: &str = "openfoam:patch_type";

/// Read a case into a [`Mesh`], with what the conversion said.
/// The polyMesh comes back without its points and faces (the points are the
/// mesh's; the faces were let go as the cells were built).
pub fn read_case(path: &Path) -> Result<(Mesh, PolyMesh, ReadNotes), FormatError> {
    let mut poly = read_polymesh(path)?;
    let (mesh, notes) = cells::polymesh_into_mesh(&mut poly, cells::Layout::default())?;
    let left_out = if poly.face_zones.is_empty() {
        Vec::new()
    } else {
        vec![format!("faceZones {}", poly.face_zones.len())]
    };
    let read = ReadNotes {
        files: poly.files.clone(),
        notes,
        left_out,
        ..ReadNotes::default()
    };
    Ok((mesh, poly, read))
}

/// The polyMesh folder an output path names: `X/constant/polyMesh` for a case
/// folder `X`, the folder itself when it is named `polyMesh`, the `.foam` file's
/// folder's for a `.foam` file.
pub fn output_folder(output: &Path) -> PathBuf {
    if output.file_name().is_some_and(|n| n == "polyMesh") {
        return output.to_path_buf();
    }
    let case = if output.extension().is_some_and(|e| e == "foam") {
        match output.parent() {
            Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
            _ => PathBuf::from("."),
        }
    } else {
        output.to_path_buf()
    };
    case.join("constant").join("polyMesh")
}

/// The files of a case written to `output`: its polyMesh files, and the `.foam`
/// file itself when `output` names one (empty, as ParaView expects).
fn case_files(output: &Path, files: Vec<(String, Vec<u8>)>) -> Vec<RewrittenFile> {
    let folder = output_folder(output);
    let mut out: Vec<RewrittenFile> = files
        .into_iter()
        .map(|(name, bytes)| RewrittenFile {
            source: PathBuf::new(),
            output: folder.join(name),
            bytes,
        })
        .collect();
    if output.extension().is_some_and(|e| e == "foam") {
        out.push(RewrittenFile {
            source: PathBuf::new(),
            output: output.to_path_buf(),
            bytes: Vec::new(),
        });
    }
    out
}

/// A case opened for an in-place morph: how its `points` file was written, and
/// its other polyMesh files, to copy when the morph writes another case.
pub struct PolyMeshSource {
    points: model::PointsFile,
    point_count: usize,
    folder: PathBuf,
    others: Vec<PathBuf>,
}

impl Source for PolyMeshSource {
    /// `points` in its own encoding and scalar width (a `format` option is not
    /// applied; said), its banner, header and trailing comment as they were; the
    /// other polyMesh files copied as they are when `output` is another case.
    fn rewrite_points(
        &self,
        mesh: &Mesh,
        output: &Path,
        options: &WriteOptions,
        _is_free: &dyn Fn(&Path) -> bool,
    ) -> Result<Rewritten, FormatError> {
        options.check_known(&INFO)?;
        if mesh.points().len() != self.point_count {
            return Err(FormatError::Unsupported(format!(
                "the case has {} points and the mesh {}: not the case's mesh",
                self.point_count,
                mesh.points().len()
            )));
        }
        let p = &self.points;
        let mut bytes = p.prefix.clone();
        bytes.extend(write::points_body(
            mesh.points(),
            p.encoding == foamfile::Encoding::Binary,
            p.scalar_bytes,
        ));
        bytes.extend(p.suffix.trim_ascii_start());
        if p.gzip {
            bytes = write::gzip(&bytes);
        }
        let folder = output_folder(output);
        let name = |path: &Path| path.file_name().map(PathBuf::from).unwrap_or_default();
        let mut files = vec![RewrittenFile {
            source: p.path.clone(),
            output: folder.join(name(&p.path)),
            bytes,
        }];
        let same = match (folder.canonicalize(), self.folder.canonicalize()) {
            (Ok(a), Ok(b)) => a == b,
            _ => false,
        };
        if !same {
            for other in &self.others {
                files.push(RewrittenFile {
                    source: other.clone(),
                    output: folder.join(name(other)),
                    bytes: read::read_raw(other)?,
                });
            }
        }
        if output.extension().is_some_and(|e| e == "foam") && !output.exists() {
            files.push(RewrittenFile {
                source: PathBuf::new(),
                output: output.to_path_buf(),
                bytes: Vec::new(),
            });
        }
        let mut notes = Vec::new();
        if let Some(f) = options.get("format") {
            notes.push(format!(
                "format={f} not applied: points is rewritten in its own encoding"
            ));
        }
        Ok(Rewritten { files, notes })
    }
}

/// The registry entry for OpenFOAM cases.
pub struct OpenFoamFormat;

static INFO: FormatInfo = FormatInfo {
    name: "openfoam",
    description: "OpenFOAM polyMesh case folder (or its .foam file), ASCII, binary, gzip",
    extensions: &["foam"],
    can_read: true,
    can_write: true,
    write_options: &[
        ("format", "ascii (default) or binary"),
        ("compression", "off (default) or on: gzip each file"),
    ],
    read_options: &[],
    surface_only: false,
};

impl MeshFormat for OpenFoamFormat {
    fn info(&self) -> &FormatInfo {
        &INFO
    }

    /// A case is a folder (or an empty `.foam` file): nothing in a file's first
    /// bytes says OpenFOAM.
    fn score(&self, _head: &[u8]) -> u8 {
        0
    }

    fn claims_folder(&self, path: &Path) -> bool {
        is_case_folder(path)
    }

    fn writes_folders(&self) -> bool {
        true
    }

    fn read(&self, input: Input<'_>) -> Result<Mesh, FormatError> {
        match input.path {
            Some(path) => self.read_path(path),
            None => Err(FormatError::Unsupported(
                "an OpenFOAM case is a folder of files: it cannot come from standard input".into(),
            )),
        }
    }

    fn read_path(&self, path: &Path) -> Result<Mesh, FormatError> {
        Ok(read_case(path)?.0)
    }

    fn read_path_noted(
        &self,
        path: &Path,
        options: &ReadOptions,
    ) -> Result<(Mesh, ReadNotes), FormatError> {
        options.check_known_read(&INFO)?;
        let (mesh, _, notes) = read_case(path)?;
        Ok((mesh, notes))
    }

    fn open_source(
        &self,
        path: &Path,
        options: &ReadOptions,
    ) -> Option<Result<(Mesh, ReadNotes, Box<dyn Source>), FormatError>> {
        Some((|| {
            options.check_known_read(&INFO)?;
            let (mesh, poly, notes) = read_case(path)?;
            let folder = poly
                .points_file
                .path
                .parent()
                .map(Path::to_path_buf)
                .unwrap_or_default();
            let source: Box<dyn Source> = Box::new(PolyMeshSource {
                point_count: mesh.points().len(),
                others: poly.files[1..].to_vec(),
                points: poly.points_file,
                folder,
            });
            Ok((mesh, notes, source))
        })())
    }

    fn write_files(
        &self,
        mesh: &Mesh,
        output: &Path,
        options: &WriteOptions,
    ) -> Option<Result<Rewritten, FormatError>> {
        Some((|| {
            options.check_known(&INFO)?;
            let binary = options.choice("format", &["ascii", "binary"], "ascii")? == "binary";
            let compress = options.choice("compression", &["off", "on"], "off")? == "on";
            let (files, notes) = write_polymesh(mesh, binary, compress)?;
            Ok(Rewritten {
                files: case_files(output, files),
                notes,
            })
        })())
    }

    fn write(
        &self,
        _mesh: &Mesh,
        _out: &mut dyn std::io::Write,
        _options: &WriteOptions,
    ) -> Result<(), FormatError> {
        Err(FormatError::Unsupported(
            "an OpenFOAM mesh is a folder of files: it cannot go to one stream".into(),
        ))
    }
}

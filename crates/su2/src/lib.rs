//! # meshmorph-su2
//!
//! SU2's native mesh format (`.su2`, ASCII), read, written and rewritten in place.
//!
//! - `NDIME=` (2 or 3), `NELEM=` then one element per line: its VTK type code
//!   (3 line, 5 triangle, 9 quad, 10 tetrahedron, 12 hexahedron, 13 prism, 14
//!   pyramid), its 0-based nodes in VTK order, and optionally its index;
//!   `NPOIN=` (with SU2's optional second count of domain points) then one point
//!   per line, `NDIME` coordinates and optionally the point's index; `NMARK=`,
//!   then per marker `MARKER_TAG=` and `MARKER_ELEMS=` with that many boundary
//!   elements. `%` starts a comment. `NZONE=` files hold several zones, each from
//!   `IZONE=`.
//! - To a [`Mesh`]: each zone's elements (ids: SU2's index plus one), its points
//!   after the previous zones', its markers as surface cells in cell sets named
//!   after the tags (and a cell set `zone_N` per zone of a multi-zone file).
//! - Writing: the cells of the mesh's dimension as elements, the cells one
//!   dimension lower as markers (by the first cell set holding only such cells,
//!   else by their face group, else one `boundary` marker), every point with its
//!   index.
//! - In place ([`Su2Source`]): the file again with only its points' coordinates
//!   rewritten (each as shortest round-trip text), every other byte as it was.
//!
//! Written by hand: no maintained Rust crate reads SU2 meshes, and the format is a
//! few keyword lines and blocks of numbers.
//!
//! # References
//! SU2 documentation, "Mesh File" (the native format, markers, multi-zone files);
//! meshio's `su2` reader and writer.

mod read;
mod stream;
mod write;

use std::path::Path;

use meshmorph_core::{
    FormatError, FormatInfo, Input, Mesh, MeshFormat, ReadNotes, ReadOptions, Rewritten, Source,
    WriteOptions,
};

pub use read::{read_su2, Su2Mesh};
pub use write::{rewrite_points, write_su2};

/// SU2's element types and their VTK codes: one table, read both ways.
pub const ELEMENT_TYPES: &[(meshmorph_core::CellType, u8)] = {
    use meshmorph_core::CellType::*;
    &[
        (Line, 3),
        (Triangle, 5),
        (Quad, 9),
        (Tetra, 10),
        (Hexahedron, 12),
        (Wedge, 13),
        (Pyramid, 14),
    ]
};

pub fn cell_type_of(code: u64) -> Option<meshmorph_core::CellType> {
    ELEMENT_TYPES
        .iter()
        .find(|(_, c)| *c as u64 == code)
        .map(|(t, _)| *t)
}

pub fn code_of(t: meshmorph_core::CellType) -> Option<u8> {
    ELEMENT_TYPES.iter().find(|(x, _)| *x == t).map(|(_, c)| *c)
}

/// Read an SU2 file straight into a [`Mesh`]: the fast read, and on any doubt the
/// located one (whose errors name the line and block).
pub fn read_mesh(data: &[u8]) -> Result<Mesh, FormatError> {
    match stream::read_bytes(data) {
        Some(mesh) => Ok(mesh),
        None => read_mesh_located(data),
    }
}

/// [`read_mesh`] through [`read_su2`] and [`Su2Mesh::to_mesh`] alone: the reference
/// the fast read is held to.
pub fn read_mesh_located(data: &[u8]) -> Result<Mesh, FormatError> {
    read_su2(data)?.to_mesh()
}

/// Read an SU2 file from disk, streamed (the file is not held whole); a file the
/// fast read doubts is read again whole with the located reader.
pub fn read_mesh_file(path: &Path) -> Result<Mesh, FormatError> {
    let io = |e| meshmorph_core::files::format_io_error(path, e);
    let file = meshmorph_core::files::open_format_input(path)?;
    let size = file.metadata().map_err(io)?.len();
    match stream::read_stream(file, size).map_err(io)? {
        Some(mesh) => Ok(mesh),
        None => {
            let data = meshmorph_core::files::read_format_input(path)?;
            read_mesh_located(&data).map_err(|e| e.in_file(path))
        }
    }
}

/// An SU2 file kept as its bytes, for an in-place morph.
pub struct Su2Source {
    data: Vec<u8>,
}

impl Source for Su2Source {
    fn rewrite_points(
        &self,
        mesh: &Mesh,
        output: &Path,
        options: &WriteOptions,
        _is_free: &dyn Fn(&Path) -> bool,
    ) -> Result<Rewritten, FormatError> {
        options.check_known(&INFO)?;
        let bytes = rewrite_points(&self.data, mesh.points())?;
        Ok(Rewritten::single(output, bytes, Vec::new()))
    }
}

/// The registry entry for SU2 meshes.
pub struct Su2Format;

static INFO: FormatInfo = FormatInfo {
    name: "su2",
    description: "SU2 native mesh (ASCII, markers, multi-zone)",
    extensions: &["su2"],
    can_read: true,
    can_write: true,
    write_options: &[],
    read_options: &[],
    surface_only: false,
};

impl MeshFormat for Su2Format {
    fn info(&self) -> &FormatInfo {
        &INFO
    }

    /// An SU2 file opens (after comments) with `NDIME=` or `NZONE=`.
    fn score(&self, head: &[u8]) -> u8 {
        let first = head
            .split(|&b| b == b'\n')
            .map(|l| l.trim_ascii())
            .find(|l| !l.is_empty() && !l.starts_with(b"%"));
        match first {
            Some(l) if l.starts_with(b"NDIME") || l.starts_with(b"NZONE") => 90,
            _ => 0,
        }
    }

    fn read(&self, input: Input<'_>) -> Result<Mesh, FormatError> {
        read_mesh(input.data)
    }

    fn read_path(&self, path: &Path) -> Result<Mesh, FormatError> {
        read_mesh_file(path)
    }

    fn open_source(
        &self,
        path: &Path,
        options: &ReadOptions,
    ) -> Option<Result<(Mesh, ReadNotes, Box<dyn Source>), FormatError>> {
        Some((|| {
            options.check_known_read(&INFO)?;
            let data = meshmorph_core::files::read_format_input(path)?;
            let mesh = read_mesh(&data).map_err(|e| e.in_file(path))?;
            let source: Box<dyn Source> = Box::new(Su2Source { data });
            Ok((mesh, ReadNotes::default(), source))
        })())
    }

    fn write_noted(
        &self,
        mesh: &Mesh,
        out: &mut dyn std::io::Write,
        options: &WriteOptions,
    ) -> Result<Vec<String>, FormatError> {
        options.check_known(&INFO)?;
        write_su2(mesh, out)
    }

    fn write(
        &self,
        mesh: &Mesh,
        out: &mut dyn std::io::Write,
        options: &WriteOptions,
    ) -> Result<(), FormatError> {
        self.write_noted(mesh, out, options).map(|_| ())
    }
}

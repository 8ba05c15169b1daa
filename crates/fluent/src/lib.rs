//! # meshmorph-fluent
//!
//! The Fluent mesh format (`.msh`, and the mesh sections of a `.cas`), ASCII and
//! binary, read and written.
//!
//! - Sections read: 0 and 1 (comments, header), 2 (dimension), 10 / 2010 / 3010
//!   (nodes, in any order and any number of zones), 12 / 2012 / 3012 (cell zones,
//!   mixed zones with their per-cell type list), 13 / 2013 / 3013 (face zones, mixed
//!   and polygonal faces), 18 (periodic shadow pairs), 39 and 45 (zone names and
//!   types). Indices are hexadecimal; declarations (zone 0) give the totals. The
//!   kids of face trees (59) and interface children (61) are dropped from the cells,
//!   which keep their parents' shape as in vtkFLUENTReader; non-conformal pairs (62)
//!   are skipped; each with a note in [`FluentMesh::notes`]. Every other section is
//!   skipped.
//! - Binary bodies are little-endian (Fluent writes the machine's order, and every
//!   machine Fluent runs on today is little-endian): 32-bit integers, reals in 32
//!   bits in 20xx sections and 64 bits in 30xx sections.
//! - Cells are rebuilt from their faces (see [`cells`]) in VTK node order with
//!   positive volume; zones become cell sets named as the zone sections name them,
//!   and the cell fields `fluent:zone` (zone id) and `fluent:zone_type` (Fluent's
//!   type code: 1 fluid, 17 solid, 2 interior, 3 wall, ...). Boundary face zones
//!   become surface cells; interior faces are implied by the cells.
//!
//! Written by hand: no maintained Rust crate reads Fluent meshes, and the format
//! mixes parenthesised text with raw binary runs, which a byte scanner handles more
//! simply than a parser combinator (nom would have to be told where every binary run
//! ends anyway).
//!
//! # References
//! ANSYS Fluent User's Guide, appendix "Mesh File Format" (sections, index
//! conventions, the right-hand rule for `c0` / `c1`); VTK's `vtkFLUENTReader`.

pub mod cells;
pub mod model;
mod read;
mod write;

use std::path::Path;

use meshmorph_core::{
    FormatError, FormatInfo, Input, Mesh, MeshFormat, ReadNotes, ReadOptions, Rewritten, Source,
    WriteOptions,
};

pub use cells::{fluent_to_mesh, ZONE, ZONE_TYPE};
pub use model::FluentMesh;
pub use read::read_fluent;
pub use write::{rewrite_coordinates, write_fluent};

/// Read a Fluent file straight into a [`Mesh`].
pub fn read_mesh(data: &[u8]) -> Result<Mesh, FormatError> {
    fluent_to_mesh(&read_fluent(data)?)
}

/// A 2D case holds x and y only: the out-of-plane motion of a morphed 2D case (read
/// with z = 0 everywhere) is lost in its rewrite, and said.
fn dropped_z(mesh: &Mesh) -> Option<String> {
    let (count, largest) = mesh
        .points()
        .iter()
        .map(|p| p[2].abs())
        .filter(|z| *z > 0.0)
        .fold((0usize, 0f64), |(n, m), z| (n + 1, m.max(z)));
    (count > 0).then(|| {
        format!(
            "the 2D case keeps x and y only: the out-of-plane motion of {count} nodes (up to \
             {largest:.4e}) is not written"
        )
    })
}

/// A case kept as its bytes, for an in-place morph: written again byte for byte
/// with only its node coordinates changed ([`rewrite_coordinates`]).
pub struct CaseSource {
    data: Vec<u8>,
    /// A 2D case (its nodes hold x and y only).
    planar: bool,
}

impl Source for CaseSource {
    /// The case's own encoding is kept (binary stays binary), so a `format`
    /// option is not applied; said.
    fn rewrite_points(
        &self,
        mesh: &Mesh,
        output: &Path,
        options: &WriteOptions,
        _is_free: &dyn Fn(&Path) -> bool,
    ) -> Result<Rewritten, FormatError> {
        options.check_known(&INFO)?;
        let bytes = rewrite_coordinates(&self.data, mesh.points())?;
        let mut notes: Vec<String> = match self.planar {
            true => dropped_z(mesh).into_iter().collect(),
            false => Vec::new(),
        };
        if let Some(f) = options.get("format") {
            notes.push(format!(
                "format={f} not applied: the case is rewritten in its own encoding"
            ));
        }
        Ok(Rewritten::single(output, bytes, notes))
    }
}

/// The registry entry for Fluent meshes and cases.
pub struct FluentFormat;

static INFO: FormatInfo = FormatInfo {
    name: "fluent",
    description: "Fluent mesh (.msh) and case (.cas) mesh sections, ASCII and binary",
    extensions: &["msh", "cas"],
    can_read: true,
    can_write: true,
    write_options: &[("format", "ascii (default) or binary")],
    read_options: &[],
    surface_only: false,
};

impl MeshFormat for FluentFormat {
    fn info(&self) -> &FormatInfo {
        &INFO
    }

    /// A Fluent file opens with a section: `(` and a decimal index.
    fn score(&self, head: &[u8]) -> u8 {
        let h = head.trim_ascii_start();
        match h.split_first() {
            Some((b'(', rest)) if rest.first().is_some_and(u8::is_ascii_digit) => 90,
            _ => 0,
        }
    }

    fn read(&self, input: Input<'_>) -> Result<Mesh, FormatError> {
        read_mesh(input.data)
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
            let planar = mesh.dimension() == 2;
            let source: Box<dyn Source> = Box::new(CaseSource { data, planar });
            Ok((mesh, ReadNotes::default(), source))
        })())
    }

    fn write(
        &self,
        mesh: &Mesh,
        out: &mut dyn std::io::Write,
        options: &WriteOptions,
    ) -> Result<(), FormatError> {
        options.check_known(&INFO)?;
        let binary = options.choice("format", &["ascii", "binary"], "ascii")? == "binary";
        write_fluent(mesh, out, binary)
    }
}

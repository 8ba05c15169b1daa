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

use meshmorph_core::{FormatError, FormatInfo, Input, Mesh, MeshFormat, WriteOptions};

pub use cells::{fluent_to_mesh, ZONE, ZONE_TYPE};
pub use model::FluentMesh;
pub use read::read_fluent;
pub use write::{rewrite_coordinates, write_fluent};

/// Read a Fluent file straight into a [`Mesh`].
pub fn read_mesh(data: &[u8]) -> Result<Mesh, FormatError> {
    fluent_to_mesh(&read_fluent(data)?)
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

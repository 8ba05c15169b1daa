//! # meshmorph-cgns
//!
//! CGNS files (the HDF5 flavour, `.cgns`), read and written.
//!
//! - Read: every base's zones ([`read`]); unstructured zones' element sections of
//!   fixed types, `MIXED` (with or without CGNS 4's `ElementStartOffset`),
//!   `NGON_n` faces and `NFACE_n` cells (recognised as tetrahedra, hexahedra, ...
//!   from their faces, else polyhedra); structured zones as lattices of
//!   hexahedra (quads in 2D), a lone structured zone kept as a structured grid;
//!   coordinates in single or double precision; `ZoneBC` boundary conditions by
//!   `PointRange` or `PointList` as cell sets (faces) or point sets (vertices),
//!   under their names and their families'; several zones as cell sets by name.
//! - Written (`write`): one base, one unstructured zone, a section per cell
//!   block, a `FamilySpecified` boundary condition and family per cell set of
//!   boundary cells (element numbers at face centres), which `cgnscheck` reads
//!   clean.
//!
//! HDF5 through the `hdf5-metno` crate (the maintained fork of the `hdf5` crate)
//! on Debian's libhdf5: the CGNS library's own Rust bindings are unmaintained
//! and link a library Debian ships in an old 3.4, while the node layout CGNS puts
//! in HDF5 is small and documented (see [`tree`]).
//!
//! # References
//! CGNS Standard Interface Data Structures (SIDS): Zone_t, Elements_t and the
//! element types' node numbering, ZoneBC_t, Family_t; the CGNS "SIDS-to-HDF5"
//! file mapping (node attributes, ` data` datasets).

pub mod elements;
pub mod read;
pub mod tree;
mod write;

use std::path::Path;

use meshmorph_core::scratch::ScratchFile;
use meshmorph_core::{
    FormatError, FormatInfo, Input, Mesh, MeshFormat, ReadNotes, ReadOptions, WriteOptions,
};

pub use read::read_cgns;

/// The registry entry for CGNS files.
pub struct CgnsFormat;

static INFO: FormatInfo = FormatInfo {
    name: "cgns",
    description: "CGNS/HDF5 (unstructured and structured zones, boundary conditions, families)",
    extensions: &["cgns"],
    can_read: true,
    can_write: true,
    write_options: &[],
    read_options: &[],
    surface_only: false,
};

/// An error of the read, naming the file (HDF5's and the node tree's errors have
/// no line to give: they name the node instead).
fn named(e: FormatError, path: &Path) -> FormatError {
    match e {
        FormatError::Unsupported(m) => FormatError::Unsupported(format!("{}: {m}", path.display())),
        e => e.in_file(path),
    }
}

/// HDF5's signature, at the start of a file.
const HDF5_MAGIC: &[u8] = b"\x89HDF\r\n\x1a\n";

impl MeshFormat for CgnsFormat {
    fn info(&self) -> &FormatInfo {
        &INFO
    }

    fn score(&self, head: &[u8]) -> u8 {
        if head.starts_with(HDF5_MAGIC) {
            60
        } else {
            0
        }
    }

    fn read(&self, input: Input<'_>) -> Result<Mesh, FormatError> {
        match input.path {
            Some(p) => self.read_path(p),
            None => Err(FormatError::Unsupported(
                "a CGNS file is read through HDF5 from a file, not standard input".into(),
            )),
        }
    }

    fn crash_prone(&self) -> bool {
        // libhdf5 1.10 over-reads its heap on a corrupt attribute message
        // (H5Aopen, found by the cgns_read fuzz target): no check of ours can come first.
        true
    }

    fn read_path(&self, path: &Path) -> Result<Mesh, FormatError> {
        Ok(self.read_path_noted(path, &ReadOptions::default())?.0)
    }

    fn read_path_noted(
        &self,
        path: &Path,
        options: &ReadOptions,
    ) -> Result<(Mesh, ReadNotes), FormatError> {
        options.check_known_read(&INFO)?;
        // A FIFO or device is refused before HDF5 opens it.
        meshmorph_core::files::open_format_input(path)?;
        let (mesh, notes) = read_cgns(path).map_err(|e| named(e, path))?;
        Ok((
            mesh,
            ReadNotes {
                notes,
                ..ReadNotes::default()
            },
        ))
    }

    fn write_noted(
        &self,
        mesh: &Mesh,
        out: &mut dyn std::io::Write,
        options: &WriteOptions,
    ) -> Result<Vec<String>, FormatError> {
        options.check_known(&INFO)?;
        // HDF5 writes a file it can seek in: a scratch file (removed if a signal stops
        // the run), then copied to `out` (the run's own temporary, renamed at its commit).
        let scratch = ScratchFile::new("cgns", ".cgns").map_err(|e| FormatError::Io {
            path: None,
            source: e,
        })?;
        let path = scratch.path();
        let notes = write::write_scratch(mesh, path)?;
        let bytes = std::fs::read(path).map_err(|e| FormatError::Io {
            path: None,
            source: e,
        })?;
        out.write_all(&bytes).map_err(|e| FormatError::Io {
            path: None,
            source: e,
        })?;
        Ok(notes)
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

//! # meshmorph-core
//!
//! The mesh model every other meshmorph crate speaks: points as `f64` triples, cell
//! blocks by type in VTK node order, point and cell fields, named point and cell
//! sets, node and element ids when the source has them, and the [`MeshFormat`] trait
//! through which formats plug into the registry.
//!
//! Data flows one way: a format crate parses its file into its own native model and
//! converts that to a [`Mesh`]; quality and morphing work on the `Mesh`; a format
//! crate writes it back. Ids travel with the mesh (`Mesh::point_ids`,
//! `CellBlock::ids`) so that a writer can reuse them: converting a Nastran deck to
//! VTK and back keeps every GRID and element id.
//!
//! A `Mesh` is only built through [`Mesh::try_new`], which checks its invariants, so
//! code downstream can index points from connectivity without checking again.

pub mod buffer;
mod cell;
pub mod disjoint;
mod error;
pub mod faces;
mod field;
pub mod files;
mod format;
pub mod markup;
mod mesh;
pub mod scratch;
pub mod stated;
pub mod surface;
pub mod text;
pub mod vec3;

pub use cell::{unique_in_order, CellBlock, CellBlockBuilder, CellType, PolyhedronFaces};
pub use error::{FormatError, Location, MeshError};
pub use field::{names, Field, FieldValues};
pub use format::{
    FormatInfo, FormatOptions, Input, MeshFormat, ReadNotes, ReadOptions, Rewritten, RewrittenFile,
    Source, WriteOptions, PART_OPTION,
};
pub use mesh::{Mesh, MeshParts};

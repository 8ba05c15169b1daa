//! Cells and their faces, both ways, for the formats that store faces rather than
//! cells (Fluent, OpenFOAM's polyMesh).
//!
//! - [`table`]: cells to faces. Every face of a list of cells once, matched by its
//!   sorted corners, with the cell that owns it (the first to list it), the cell on
//!   its other side, and its nodes outward from the owner.
//! - [`shell`]: faces to a cell. A cell's outward faces recognised as a tetrahedron,
//!   pyramid, wedge or hexahedron in VTK node order (from the faces alone, no
//!   coordinates), else kept as a polyhedron; a 2D cell's edges chained into a loop.
//!
//! Outward orientation follows VTK's reference cells ([`crate::surface::outward_faces`]).

pub mod shell;
pub mod table;

pub use shell::{cell_from_shell, shell_type, CellGroups, ShellCell};
pub use table::{face_key, face_table, FaceKey, FaceTable, SharedFace, NO_NEIGHBOUR};

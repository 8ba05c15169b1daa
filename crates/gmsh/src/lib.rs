//! # meshmorph-gmsh
//!
//! Gmsh's `.msh` format, versions 2.2 and 4.1, ASCII and binary, read and written; 4.0 read.
//!
//! - Nodes keep their tags (the mesh's node ids) and their file order; elements their
//!   tags (element ids), in file order, one block per run of one type.
//! - Physical groups become named cell sets (the `$PhysicalNames` name, else
//!   `gmsh_physical_<dim>_<tag>`), and each element's first physical tag and its
//!   entity tag become the cell fields `gmsh:physical` and `gmsh:geometrical`, as
//!   meshio names them. In 4.1 an element's physical groups are its entity's.
//! - Node order: Gmsh orders nodes like VTK except for the quadratic tetrahedron,
//!   hexahedra, wedge and pyramid; the permutations are meshio's (`_gmsh_to_meshio_order`),
//!   whose order for these types is VTK's.
//!
//! Written by hand: mshio (the maintained Rust reader) reads 4.1 only and does not
//! write; the format is a handful of sections that one cursor covers for both
//! versions and both encodings.
//!
//! # References
//! Gmsh reference manual, section "MSH file format" (versions 4.1 and 2.2).

mod read;
mod write;

use meshmorph_core::{CellType, FormatError, FormatInfo, Input, Mesh, MeshFormat, WriteOptions};

pub use read::read_msh;
pub use write::write_msh;

/// A Gmsh element type and what it becomes: the cell type and, when Gmsh's node
/// order differs from VTK's, `vtk[k] = gmsh[order[k]]`.
pub(crate) struct ElementType {
    pub gmsh: i32,
    pub cell_type: CellType,
    pub order: Option<&'static [usize]>,
    /// Nodes after the cell type's own that the model has no cell for.
    pub dropped: usize,
}

impl ElementType {
    /// Nodes per element in the file.
    pub fn file_nodes(&self) -> usize {
        self.cell_type.node_count().unwrap_or(0) + self.dropped
    }
}

pub(crate) const ELEMENT_TYPES: &[ElementType] = &[
    ElementType {
        gmsh: 15,
        cell_type: CellType::Vertex,
        order: None,
        dropped: 0,
    },
    ElementType {
        gmsh: 1,
        cell_type: CellType::Line,
        order: None,
        dropped: 0,
    },
    ElementType {
        gmsh: 8,
        cell_type: CellType::Line3,
        order: None,
        dropped: 0,
    },
    ElementType {
        gmsh: 2,
        cell_type: CellType::Triangle,
        order: None,
        dropped: 0,
    },
    ElementType {
        gmsh: 9,
        cell_type: CellType::Triangle6,
        order: None,
        dropped: 0,
    },
    ElementType {
        gmsh: 3,
        cell_type: CellType::Quad,
        order: None,
        dropped: 0,
    },
    ElementType {
        gmsh: 16,
        cell_type: CellType::Quad8,
        order: None,
        dropped: 0,
    },
    ElementType {
        gmsh: 10,
        cell_type: CellType::Quad9,
        order: None,
        dropped: 0,
    },
    ElementType {
        gmsh: 4,
        cell_type: CellType::Tetra,
        order: None,
        dropped: 0,
    },
    ElementType {
        gmsh: 11,
        cell_type: CellType::Tetra10,
        order: Some(&[0, 1, 2, 3, 4, 5, 6, 7, 9, 8]),
        dropped: 0,
    },
    ElementType {
        gmsh: 7,
        cell_type: CellType::Pyramid,
        order: None,
        dropped: 0,
    },
    ElementType {
        gmsh: 19,
        cell_type: CellType::Pyramid13,
        order: Some(&[0, 1, 2, 3, 4, 5, 8, 10, 6, 7, 9, 11, 12]),
        dropped: 0,
    },
    // The 14-node pyramid: Pyramid13's nodes and the base's centre, which no VTK
    // cell holds; read as Pyramid13, its centre node left a point of the mesh (the
    // read says so). After the 13-node entry, so that Pyramid13 writes as 19.
    ElementType {
        gmsh: 14,
        cell_type: CellType::Pyramid13,
        order: Some(&[0, 1, 2, 3, 4, 5, 8, 10, 6, 7, 9, 11, 12]),
        dropped: 1,
    },
    ElementType {
        gmsh: 6,
        cell_type: CellType::Wedge,
        order: None,
        dropped: 0,
    },
    ElementType {
        gmsh: 18,
        cell_type: CellType::Wedge15,
        order: Some(&[0, 1, 2, 3, 4, 5, 6, 9, 7, 12, 14, 13, 8, 10, 11]),
        dropped: 0,
    },
    // Wedge15's edges, then the quadrilateral faces' centres: VTK's (0 1 4 3),
    // (1 2 5 4), (2 0 3 5) are Gmsh's 15, 17, 16.
    ElementType {
        gmsh: 13,
        cell_type: CellType::Wedge18,
        order: Some(&[0, 1, 2, 3, 4, 5, 6, 9, 7, 12, 14, 13, 8, 10, 11, 15, 17, 16]),
        dropped: 0,
    },
    ElementType {
        gmsh: 5,
        cell_type: CellType::Hexahedron,
        order: None,
        dropped: 0,
    },
    ElementType {
        gmsh: 17,
        cell_type: CellType::Hexahedron20,
        order: Some(&[
            0, 1, 2, 3, 4, 5, 6, 7, 8, 11, 13, 9, 16, 18, 19, 17, 10, 12, 14, 15,
        ]),
        dropped: 0,
    },
    ElementType {
        gmsh: 12,
        cell_type: CellType::Hexahedron27,
        order: Some(&[
            0, 1, 2, 3, 4, 5, 6, 7, 8, 11, 13, 9, 16, 18, 19, 17, 10, 12, 14, 15, 22, 23, 21, 24,
            20, 25, 26,
        ]),
        dropped: 0,
    },
];

pub(crate) fn by_gmsh(t: i32) -> Option<&'static ElementType> {
    ELEMENT_TYPES.iter().find(|e| e.gmsh == t)
}

pub(crate) fn by_cell(t: CellType) -> Option<&'static ElementType> {
    ELEMENT_TYPES.iter().find(|e| e.cell_type == t)
}

/// Cell field names shared with meshio.
pub const PHYSICAL: &str = meshmorph_core::names::GMSH_PHYSICAL;
pub const GEOMETRICAL: &str = "gmsh:geometrical";

/// The registry entry for Gmsh meshes.
pub struct GmshFormat;

static INFO: FormatInfo = FormatInfo {
    name: "gmsh",
    description: "Gmsh mesh (.msh 2.2 and 4.1, ASCII and binary; 4.0 read)",
    extensions: &["msh"],
    can_read: true,
    can_write: true,
    write_options: &[
        ("version", "4.1 (default) or 2.2"),
        ("format", "ascii (default) or binary"),
    ],
    read_options: &[],
    surface_only: false,
};

impl MeshFormat for GmshFormat {
    fn info(&self) -> &FormatInfo {
        &INFO
    }

    fn score(&self, head: &[u8]) -> u8 {
        if head.trim_ascii_start().starts_with(b"$MeshFormat") {
            100
        } else {
            0
        }
    }

    fn read(&self, input: Input<'_>) -> Result<Mesh, FormatError> {
        read_msh(input.data)
    }

    fn read_path_noted(
        &self,
        path: &std::path::Path,
        options: &meshmorph_core::ReadOptions,
    ) -> Result<(Mesh, meshmorph_core::ReadNotes), FormatError> {
        options.check_known_read(self.info())?;
        let data = meshmorph_core::files::read_format_input(path)?;
        let (mesh, notes) = read::read_msh_noted(&data)?;
        Ok((
            mesh,
            meshmorph_core::ReadNotes {
                notes,
                ..Default::default()
            },
        ))
    }

    fn write(
        &self,
        mesh: &Mesh,
        out: &mut dyn std::io::Write,
        options: &WriteOptions,
    ) -> Result<(), FormatError> {
        options.check_known(&INFO)?;
        let v22 = options.choice("version", &["4.1", "2.2"], "4.1")? == "2.2";
        let binary = options.choice("format", &["ascii", "binary"], "ascii")? == "binary";
        write_msh(mesh, out, v22, binary)
    }
}

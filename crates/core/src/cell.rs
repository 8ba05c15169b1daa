//! Cell types and cell blocks.
//!
//! Node order is VTK's for every type (see the figures in VTK's `vtkCellType.h` and
//! the "VTK file formats" document). Format crates convert their own orders to and
//! from it, so that everything past the reader sees one convention.

use crate::MeshError;

/// The cell types the mesh model holds. Linear and quadratic Lagrange types,
/// polygons and polyhedra.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum CellType {
    Vertex,
    Line,
    Line3,
    Triangle,
    Triangle6,
    Quad,
    Quad8,
    Quad9,
    Tetra,
    Tetra10,
    Pyramid,
    Pyramid13,
    Wedge,
    Wedge15,
    /// VTK's bi-quadratic quadratic wedge: Wedge15's nodes and the centres of the
    /// three quadrilateral faces (Gmsh's 18-node prism).
    Wedge18,
    Hexahedron,
    Hexahedron20,
    Hexahedron27,
    Polygon,
    Polyhedron,
}

impl CellType {
    /// Every type, in the order above.
    pub const ALL: [CellType; 20] = [
        CellType::Vertex,
        CellType::Line,
        CellType::Line3,
        CellType::Triangle,
        CellType::Triangle6,
        CellType::Quad,
        CellType::Quad8,
        CellType::Quad9,
        CellType::Tetra,
        CellType::Tetra10,
        CellType::Pyramid,
        CellType::Pyramid13,
        CellType::Wedge,
        CellType::Wedge15,
        CellType::Wedge18,
        CellType::Hexahedron,
        CellType::Hexahedron20,
        CellType::Hexahedron27,
        CellType::Polygon,
        CellType::Polyhedron,
    ];

    /// Nodes per cell, or `None` for polygons and polyhedra.
    pub fn node_count(self) -> Option<usize> {
        use CellType::*;
        Some(match self {
            Vertex => 1,
            Line => 2,
            Line3 => 3,
            Triangle => 3,
            Triangle6 => 6,
            Quad => 4,
            Quad8 => 8,
            Quad9 => 9,
            Tetra => 4,
            Tetra10 => 10,
            Pyramid => 5,
            Pyramid13 => 13,
            Wedge => 6,
            Wedge15 => 15,
            Wedge18 => 18,
            Hexahedron => 8,
            Hexahedron20 => 20,
            Hexahedron27 => 27,
            Polygon | Polyhedron => return None,
        })
    }

    /// The corner nodes of a cell, which come first in its node list (a Quad8's
    /// four, a Hexahedron27's eight); `None` for polygons and polyhedra, whose
    /// every node is a corner.
    pub fn corner_count(self) -> Option<usize> {
        use CellType::*;
        Some(match self {
            Vertex => 1,
            Line | Line3 => 2,
            Triangle | Triangle6 => 3,
            Quad | Quad8 | Quad9 | Tetra | Tetra10 => 4,
            Pyramid | Pyramid13 => 5,
            Wedge | Wedge15 | Wedge18 => 6,
            Hexahedron | Hexahedron20 | Hexahedron27 => 8,
            Polygon | Polyhedron => return None,
        })
    }

    /// Topological dimension: 0 for vertices, 1 for lines, 2 for faces, 3 for solids.
    pub fn dimension(self) -> u8 {
        use CellType::*;
        match self {
            Vertex => 0,
            Line | Line3 => 1,
            Triangle | Triangle6 | Quad | Quad8 | Quad9 | Polygon => 2,
            _ => 3,
        }
    }

    /// The VTK cell type id (`VTK_TRIANGLE` = 5, ...).
    pub fn vtk_id(self) -> u8 {
        use CellType::*;
        match self {
            Vertex => 1,
            Line => 3,
            Line3 => 21,
            Triangle => 5,
            Triangle6 => 22,
            Quad => 9,
            Quad8 => 23,
            Quad9 => 28,
            Tetra => 10,
            Tetra10 => 24,
            Pyramid => 14,
            Pyramid13 => 27,
            Wedge => 13,
            Wedge15 => 26,
            Wedge18 => 32,
            Hexahedron => 12,
            Hexahedron20 => 25,
            Hexahedron27 => 29,
            Polygon => 7,
            Polyhedron => 42,
        }
    }

    /// The type with this VTK id, if the model holds it.
    pub fn from_vtk_id(id: u8) -> Option<CellType> {
        CellType::ALL.iter().copied().find(|t| t.vtk_id() == id)
    }

    /// meshio's name for the type (`"triangle"`, `"hexahedron20"`, ...), used in
    /// `info --json` so that scripts can compare with meshio directly.
    pub fn name(self) -> &'static str {
        use CellType::*;
        match self {
            Vertex => "vertex",
            Line => "line",
            Line3 => "line3",
            Triangle => "triangle",
            Triangle6 => "triangle6",
            Quad => "quad",
            Quad8 => "quad8",
            Quad9 => "quad9",
            Tetra => "tetra",
            Tetra10 => "tetra10",
            Pyramid => "pyramid",
            Pyramid13 => "pyramid13",
            Wedge => "wedge",
            Wedge15 => "wedge15",
            Wedge18 => "wedge18",
            Hexahedron => "hexahedron",
            Hexahedron20 => "hexahedron20",
            Hexahedron27 => "hexahedron27",
            Polygon => "polygon",
            Polyhedron => "polyhedron",
        }
    }

    /// The type with this meshio name.
    pub fn from_name(name: &str) -> Option<CellType> {
        CellType::ALL.iter().copied().find(|t| t.name() == name)
    }
}

impl std::fmt::Display for CellType {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// The faces of polyhedral cells, in VTK 9.4's layout: each cell owns a run of
/// faces (`cell_face_offsets`), each face a run of point indices (`face_offsets`).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct PolyhedronFaces {
    pub face_connectivity: Vec<usize>,
    /// `faces + 1` entries, starting at 0.
    pub face_offsets: Vec<usize>,
    /// `cells + 1` entries, starting at 0, indexing faces.
    pub cell_face_offsets: Vec<usize>,
}

impl PolyhedronFaces {
    /// The faces of cell `cell`, each a slice of point indices.
    pub fn cell_faces(&self, cell: usize) -> impl Iterator<Item = &[usize]> + '_ {
        let first = self.cell_face_offsets[cell];
        let last = self.cell_face_offsets[cell + 1];
        (first..last)
            .map(move |f| &self.face_connectivity[self.face_offsets[f]..self.face_offsets[f + 1]])
    }
}

/// Cells of one type gathered one by one into a [`CellBlock`]: a reader's cells as
/// it meets them, or a block's cells picked out of others (with their points
/// renumbered).
#[derive(Debug)]
pub struct CellBlockBuilder {
    cell_type: CellType,
    connectivity: Vec<usize>,
    offsets: Vec<usize>,
    faces: PolyhedronFaces,
    ids: Vec<u64>,
}

impl CellBlockBuilder {
    pub fn new(cell_type: CellType) -> CellBlockBuilder {
        CellBlockBuilder {
            cell_type,
            connectivity: Vec::new(),
            offsets: vec![0],
            faces: PolyhedronFaces {
                face_connectivity: Vec::new(),
                face_offsets: vec![0],
                cell_face_offsets: vec![0],
            },
            ids: Vec::new(),
        }
    }

    pub fn cell_type(&self) -> CellType {
        self.cell_type
    }

    /// A cell of a fixed-size type, or a polygon, by its nodes.
    pub fn push_nodes(&mut self, nodes: impl IntoIterator<Item = usize>) {
        self.connectivity.extend(nodes);
        if self.cell_type == CellType::Polygon {
            self.offsets.push(self.connectivity.len());
        }
    }

    /// A polyhedron, by its faces.
    pub fn push_faces<F: IntoIterator<Item = usize>>(
        &mut self,
        faces: impl IntoIterator<Item = F>,
    ) {
        for f in faces {
            self.faces.face_connectivity.extend(f);
            self.faces
                .face_offsets
                .push(self.faces.face_connectivity.len());
        }
        self.faces
            .cell_face_offsets
            .push(self.faces.face_offsets.len() - 1);
    }

    /// Cell `i` of `block` (of this builder's type), its points renumbered by `map`.
    pub fn push_cell_of(&mut self, block: &CellBlock, i: usize, map: impl Fn(usize) -> usize) {
        match block.faces() {
            Some(faces) if self.cell_type == CellType::Polyhedron => self.push_faces(
                faces
                    .cell_faces(i)
                    .map(|face| face.iter().map(|&p| map(p)).collect::<Vec<_>>()),
            ),
            _ => self.push_nodes(block.cell(i).iter().map(|&p| map(p))),
        }
    }

    /// The id of the cell pushed last.
    pub fn push_id(&mut self, id: u64) {
        self.ids.push(id);
    }

    /// The block, with the ids pushed when `with_ids` (one per cell).
    pub fn into_block(self, with_ids: bool) -> Result<CellBlock, MeshError> {
        let block = match self.cell_type {
            CellType::Polygon => CellBlock::polygons(self.connectivity, self.offsets)?,
            CellType::Polyhedron => CellBlock::polyhedra(self.faces)?,
            t => CellBlock::new(t, self.connectivity)?,
        };
        if with_ids {
            block.with_ids(self.ids)
        } else {
            Ok(block)
        }
    }
}

/// Cells of one type. Fixed-size types store `node_count` indices per cell;
/// polygons and polyhedra store `offsets` (`cells + 1` entries, starting at 0) into
/// `connectivity`, polyhedra their point lists there and their faces in `faces`.
#[derive(Debug, Clone, PartialEq)]
pub struct CellBlock {
    cell_type: CellType,
    connectivity: Vec<usize>,
    offsets: Option<Vec<usize>>,
    faces: Option<PolyhedronFaces>,
    ids: Option<Vec<u64>>,
}

impl CellBlock {
    /// A block of a fixed-size type from flat connectivity.
    pub fn new(cell_type: CellType, connectivity: Vec<usize>) -> Result<Self, MeshError> {
        let n = cell_type
            .node_count()
            .ok_or(MeshError::NeedsOffsets(cell_type))?;
        if connectivity.len() % n != 0 {
            return Err(MeshError::ConnectivityLength {
                cell_type,
                len: connectivity.len(),
                per_cell: n,
            });
        }
        Ok(CellBlock {
            cell_type,
            connectivity,
            offsets: None,
            faces: None,
            ids: None,
        })
    }

    /// A block of polygons from connectivity and `cells + 1` offsets.
    pub fn polygons(connectivity: Vec<usize>, offsets: Vec<usize>) -> Result<Self, MeshError> {
        check_offsets(&offsets, connectivity.len())?;
        Ok(CellBlock {
            cell_type: CellType::Polygon,
            connectivity,
            offsets: Some(offsets),
            faces: None,
            ids: None,
        })
    }

    /// A block of polyhedra from their faces. The point list of each cell is
    /// derived from its faces (unique points, in order of first appearance).
    pub fn polyhedra(faces: PolyhedronFaces) -> Result<Self, MeshError> {
        check_offsets(&faces.face_offsets, faces.face_connectivity.len())?;
        let nfaces = faces.face_offsets.len() - 1;
        check_offsets(&faces.cell_face_offsets, nfaces)?;
        let mut connectivity = Vec::new();
        let mut offsets = vec![0];
        let ncells = faces.cell_face_offsets.len() - 1;
        for c in 0..ncells {
            connectivity.extend(unique_in_order(faces.cell_faces(c).flatten().copied()));
            offsets.push(connectivity.len());
        }
        Ok(CellBlock {
            cell_type: CellType::Polyhedron,
            connectivity,
            offsets: Some(offsets),
            faces: Some(faces),
            ids: None,
        })
    }

    /// Attach element ids (one per cell).
    pub fn with_ids(mut self, ids: Vec<u64>) -> Result<Self, MeshError> {
        if ids.len() != self.len() {
            return Err(MeshError::IdsLength {
                what: "cell",
                len: ids.len(),
                expected: self.len(),
            });
        }
        self.ids = Some(ids);
        Ok(self)
    }

    pub fn cell_type(&self) -> CellType {
        self.cell_type
    }

    /// Number of cells.
    pub fn len(&self) -> usize {
        match (&self.offsets, self.cell_type.node_count()) {
            (Some(o), _) => o.len() - 1,
            (None, Some(n)) => self.connectivity.len() / n,
            (None, None) => 0,
        }
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Point indices of cell `i` (for polyhedra, its unique points).
    pub fn cell(&self, i: usize) -> &[usize] {
        match (&self.offsets, self.cell_type.node_count()) {
            (Some(o), _) => &self.connectivity[o[i]..o[i + 1]],
            (None, Some(n)) => &self.connectivity[i * n..(i + 1) * n],
            (None, None) => &[],
        }
    }

    /// Iterate over cells as slices of point indices.
    pub fn iter(&self) -> impl Iterator<Item = &[usize]> + '_ {
        (0..self.len()).map(move |i| self.cell(i))
    }

    pub fn connectivity(&self) -> &[usize] {
        &self.connectivity
    }

    pub fn offsets(&self) -> Option<&[usize]> {
        self.offsets.as_deref()
    }

    pub fn faces(&self) -> Option<&PolyhedronFaces> {
        self.faces.as_ref()
    }

    pub fn ids(&self) -> Option<&[u64]> {
        self.ids.as_deref()
    }

    /// Drop the element ids (used when a source's ids are not meaningful).
    pub fn clear_ids(&mut self) {
        self.ids = None;
    }

    pub(crate) fn max_index(&self) -> Option<usize> {
        let a = self.connectivity.iter().copied().max();
        let b = self
            .faces
            .as_ref()
            .and_then(|f| f.face_connectivity.iter().copied().max());
        a.max(b)
    }
}

/// The distinct values of `items`, in order of first appearance. Linear for small
/// cells, hashed for large ones: a polyhedron's face list may be long, and a
/// quadratic scan of a hostile file would not end.
pub fn unique_in_order(items: impl Iterator<Item = usize>) -> Vec<usize> {
    let mut out: Vec<usize> = Vec::new();
    let mut seen: Option<std::collections::HashSet<usize>> = None;
    for p in items {
        match &mut seen {
            Some(set) => {
                if set.insert(p) {
                    out.push(p);
                }
            }
            None => {
                if !out.contains(&p) {
                    out.push(p);
                    if out.len() > 32 {
                        seen = Some(out.iter().copied().collect());
                    }
                }
            }
        }
    }
    out
}

fn check_offsets(offsets: &[usize], len: usize) -> Result<(), MeshError> {
    if offsets.first() != Some(&0)
        || offsets.last() != Some(&len)
        || offsets.windows(2).any(|w| w[0] > w[1])
    {
        return Err(MeshError::BadOffsets);
    }
    Ok(())
}

//! Point and cell data arrays.

/// The values of a field, flat, `components` values per entity.
#[derive(Debug, Clone, PartialEq)]
pub enum FieldValues {
    F64(Vec<f64>),
    I64(Vec<i64>),
}

impl FieldValues {
    pub fn len(&self) -> usize {
        match self {
            FieldValues::F64(v) => v.len(),
            FieldValues::I64(v) => v.len(),
        }
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Value `i` as `f64` (integers converted).
    pub fn get_f64(&self, i: usize) -> f64 {
        match self {
            FieldValues::F64(v) => v[i],
            FieldValues::I64(v) => v[i] as f64,
        }
    }
}

/// A named array over the points or over the cells of a mesh. Cell fields run over
/// all cells in block order (block 0's cells, then block 1's, ...).
#[derive(Debug, Clone, PartialEq)]
pub struct Field {
    pub name: String,
    pub components: usize,
    pub values: FieldValues,
}

impl Field {
    pub fn f64(name: impl Into<String>, components: usize, values: Vec<f64>) -> Field {
        Field {
            name: name.into(),
            components,
            values: FieldValues::F64(values),
        }
    }

    pub fn i64(name: impl Into<String>, components: usize, values: Vec<i64>) -> Field {
        Field {
            name: name.into(),
            components,
            values: FieldValues::I64(values),
        }
    }

    /// Number of entities (points or cells) the field covers.
    pub fn entities(&self) -> usize {
        self.values.len().checked_div(self.components).unwrap_or(0)
    }
}

/// Well-known field names that carry ids through formats without id slots (VTK).
pub mod names {
    /// Point data: the source's node (GRID) id.
    pub const NODE_ID: &str = "node_id";
    /// Cell data: the source's element id.
    pub const ELEMENT_ID: &str = "element_id";
    /// Cell data: the Nastran property id (PID) of each element.
    pub const PROPERTY_ID: &str = "property_id";
    /// Cell data: each cell's Gmsh physical group tag (meshio's name).
    pub const GMSH_PHYSICAL: &str = "gmsh:physical";
    /// Cell data: each cell's (or boundary face's) Fluent zone id.
    pub const FLUENT_ZONE: &str = "fluent:zone";
    /// Point data: each point's 0-based position in the whole mesh, in a piece of
    /// it (VTK's `vtkGenerateGlobalIds` name).
    pub const GLOBAL_POINT_IDS: &str = "GlobalPointIds";
    /// Cell data: each cell's 0-based position in the whole mesh, in a piece of it.
    pub const GLOBAL_CELL_IDS: &str = "GlobalCellIds";
    /// Point and cell data: VTK's ghost flags (bit 0: a duplicate, owned by
    /// another piece).
    pub const VTK_GHOST_TYPE: &str = "vtkGhostType";
}

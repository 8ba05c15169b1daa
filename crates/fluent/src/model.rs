//! The native model of a Fluent mesh: nodes, faces with their two cells, zones.
//!
//! Indices are Fluent's: 1-based, with 0 meaning "no cell" on a boundary face.
//! Fluent stores integers in 32 bits, so the tables do too.

use std::collections::BTreeMap;

/// A Fluent mesh as its file describes it.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct FluentMesh {
    /// 2 or 3 (section 2). A 2D mesh's nodes have z = 0.
    pub dimension: u8,
    /// Node `i` (1-based in the file) is `nodes[i - 1]`.
    pub nodes: Vec<[f64; 3]>,
    pub node_zones: Vec<NodeZone>,
    /// Every face of every face zone, in the order the zones were read.
    pub faces: FaceTable,
    pub face_zones: Vec<FaceZone>,
    pub cell_zones: Vec<CellZone>,
    /// Names and types from sections 39 and 45, by zone id.
    pub zone_names: BTreeMap<u32, ZoneName>,
    /// Section 18: pairs of (periodic face, shadow face).
    pub periodic_shadows: Vec<PeriodicShadows>,
    /// Fluent face indices left out of the cells: the kids of a face tree (59) and
    /// interface children (61).
    pub dropped_faces: Vec<u32>,
    /// What the reader dropped or skipped and why (face trees, interfaces,
    /// non-conformal pairs).
    pub notes: Vec<String>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct NodeZone {
    pub id: u32,
    pub first: u32,
    pub last: u32,
    /// 0 virtual, 1 any, 2 boundary.
    pub kind: u32,
    /// Coordinates per node (2 or 3).
    pub dimension: u8,
    /// 0 for ASCII, else the bytes of a binary coordinate (4 or 8).
    pub binary_width: u8,
    /// Where the coordinates sit in the file (after the body's `(`, up to the last
    /// value), for rewriting them in place.
    pub body: Option<(usize, usize)>,
}

/// Faces as node runs, with the cells on either side. The right-hand normal of a
/// face's nodes points into `c0` (3D); in 2D `c0` lies left of `n0 -> n1`.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct FaceTable {
    /// `faces + 1` entries into `nodes`, starting at 0.
    pub offsets: Vec<usize>,
    pub nodes: Vec<u32>,
    /// `[c0, c1]` per face; `c1 == 0` on the boundary.
    pub cells: Vec<[u32; 2]>,
}

impl FaceTable {
    pub fn len(&self) -> usize {
        self.cells.len()
    }

    pub fn is_empty(&self) -> bool {
        self.cells.is_empty()
    }

    pub fn face(&self, f: usize) -> &[u32] {
        &self.nodes[self.offsets[f]..self.offsets[f + 1]]
    }

    pub(crate) fn push(&mut self, nodes: &[u32], c0: u32, c1: u32) {
        if self.offsets.is_empty() {
            self.offsets.push(0);
        }
        self.nodes.extend_from_slice(nodes);
        self.offsets.push(self.nodes.len());
        self.cells.push([c0, c1]);
    }
}

#[derive(Debug, Clone, PartialEq)]
pub struct FaceZone {
    pub id: u32,
    /// Fluent face indices `first..=last`.
    pub first: u32,
    pub last: u32,
    /// Boundary condition type (2 interior, 3 wall, 5 pressure outlet, ...).
    pub bc_type: u32,
    /// 0 mixed, 2 line, 3 triangle, 4 quad, 5 polygon.
    pub face_type: u32,
    /// Where this zone's faces sit in [`FluentMesh::faces`].
    pub table: std::ops::Range<usize>,
    /// The line its section starts on (for errors found after reading).
    pub line: u64,
}

#[derive(Debug, Clone, PartialEq)]
pub struct CellZone {
    pub id: u32,
    pub first: u32,
    pub last: u32,
    /// 1 active (fluid), 17 solid, 32 inactive; as written.
    pub zone_type: u32,
    /// 0 mixed, 1 tri, 2 tet, 3 quad, 4 hex, 5 pyramid, 6 wedge, 7 polyhedron;
    /// `None` when the file leaves it out.
    pub element_type: Option<u32>,
    /// The per-cell types of a mixed zone.
    pub cell_types: Vec<u8>,
    /// The line its section starts on (for errors found after reading).
    pub line: u64,
}

#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ZoneName {
    /// `fluid`, `interior`, `wall`, `pressure-outlet`, ...
    pub kind: String,
    pub name: String,
}

#[derive(Debug, Clone, PartialEq, Eq)]
pub struct PeriodicShadows {
    pub periodic_zone: u32,
    pub shadow_zone: u32,
    pub pairs: Vec<[u32; 2]>,
}

/// Fluent's boundary-condition codes and the names zone sections give them.
pub const BC_TYPES: &[(u32, &str)] = &[
    (1, "fluid"),
    (2, "interior"),
    (3, "wall"),
    (4, "pressure-inlet"),
    (5, "pressure-outlet"),
    (7, "symmetry"),
    (8, "periodic-shadow"),
    (9, "pressure-far-field"),
    (10, "velocity-inlet"),
    (12, "periodic"),
    (14, "fan"),
    (17, "solid"),
    (20, "mass-flow-inlet"),
    (24, "interface"),
    (31, "parent"),
    (36, "outflow"),
    (37, "axis"),
];

pub fn bc_type_name(code: u32) -> Option<&'static str> {
    BC_TYPES.iter().find(|(c, _)| *c == code).map(|(_, n)| *n)
}

pub fn bc_type_code(name: &str) -> Option<u32> {
    BC_TYPES.iter().find(|(_, n)| *n == name).map(|(c, _)| *c)
}

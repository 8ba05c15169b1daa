//! The polyMesh as OpenFOAM holds it: points, faces, each face's owner and (for
//! internal faces) neighbour cell, patches as ranges of the boundary faces, zones
//! as label lists.

use std::path::PathBuf;

use crate::foamfile::Encoding;

/// A boundary patch: faces `start..start + count` of the face list.
#[derive(Debug, Clone, PartialEq)]
pub struct Patch {
    pub name: String,
    /// `wall`, `patch`, `empty`, `symmetryPlane`, `cyclic`, `processor`, ...
    pub kind: String,
    pub start: usize,
    pub count: usize,
    /// The line of `boundary` its entry starts on, for errors.
    pub line: u64,
}

/// A named list of cell, face or point labels.
#[derive(Debug, Clone, PartialEq)]
pub struct Zone {
    pub name: String,
    pub labels: Vec<u32>,
    /// The file and line its entry starts on, for errors.
    pub file: PathBuf,
    pub line: u64,
}

/// How the `points` file was written, so an in-place morph writes it alike.
#[derive(Debug, Clone, PartialEq)]
pub struct PointsFile {
    pub path: PathBuf,
    pub encoding: Encoding,
    pub scalar_bytes: usize,
    pub gzip: bool,
    /// The file's bytes (decompressed) before the point count and after the
    /// list: its banner, header and closing comment, written back as they were.
    pub prefix: Vec<u8>,
    pub suffix: Vec<u8>,
}

/// One `constant/polyMesh` folder, read.
#[derive(Debug, Clone, PartialEq)]
pub struct PolyMesh {
    pub points: Vec<[f64; 3]>,
    /// Face `f`'s point labels are `face_nodes[face_offsets[f]..face_offsets[f + 1]]`.
    pub face_offsets: Vec<usize>,
    pub face_nodes: Vec<u32>,
    pub owner: Vec<u32>,
    /// One per internal face (the first `neighbour.len()` faces).
    pub neighbour: Vec<u32>,
    pub patches: Vec<Patch>,
    pub cell_zones: Vec<Zone>,
    pub face_zones: Vec<Zone>,
    pub point_zones: Vec<Zone>,
    pub points_file: PointsFile,
    /// Every file read, `points` first.
    pub files: Vec<PathBuf>,
    /// The `owner` file and the line its list starts on, for errors about cells
    /// (which OpenFOAM knows only through their faces).
    pub owner_at: (PathBuf, u64),
}

impl PolyMesh {
    pub fn face_count(&self) -> usize {
        self.owner.len()
    }

    pub fn face(&self, f: usize) -> &[u32] {
        &self.face_nodes[self.face_offsets[f]..self.face_offsets[f + 1]]
    }

    pub fn cell_count(&self) -> usize {
        self.owner
            .iter()
            .chain(&self.neighbour)
            .map(|&c| c as usize + 1)
            .max()
            .unwrap_or(0)
    }
}

/// Patch types and their codes in the cell field [`crate::PATCH_TYPE`]: one table,
/// read both ways. A type not listed is kept as `patch` (said on reading).
pub const PATCH_TYPES: &[(&str, i64)] = &[
    ("patch", 0),
    ("wall", 1),
    ("empty", 2),
    ("symmetryPlane", 3),
    ("symmetry", 4),
    ("wedge", 5),
    ("cyclic", 6),
    ("cyclicAMI", 7),
    ("processor", 8),
    ("mappedPatch", 9),
    ("mappedWall", 10),
];

pub fn patch_type_code(kind: &str) -> Option<i64> {
    PATCH_TYPES
        .iter()
        .find(|(k, _)| *k == kind)
        .map(|(_, c)| *c)
}

pub fn patch_type_name(code: i64) -> Option<&'static str> {
    PATCH_TYPES
        .iter()
        .find(|(_, c)| *c == code)
        .map(|(k, _)| *k)
}

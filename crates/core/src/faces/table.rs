//! Cells to faces (see the [module doc](super)).

use rustc_hash::FxHashMap;

use crate::surface::outward_faces;
use crate::Mesh;

/// [`FaceTable::neighbour`] of a boundary face.
pub const NO_NEIGHBOUR: u32 = u32::MAX;

/// Every face of a list of cells once (see [`face_table`]).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct FaceTable {
    offsets: Vec<usize>,
    nodes: Vec<u32>,
    /// Per face, the position in the cell list of the cell that owns it.
    pub owner: Vec<u32>,
    /// Per face, the position of the cell on its other side, or [`NO_NEIGHBOUR`].
    pub neighbour: Vec<u32>,
}

impl FaceTable {
    pub fn len(&self) -> usize {
        self.owner.len()
    }

    pub fn is_empty(&self) -> bool {
        self.owner.is_empty()
    }

    /// The face's point indices, its right-hand normal pointing out of its owner
    /// (in 2D: the edge as its owner's counter-clockwise loop walks it).
    pub fn face(&self, f: usize) -> &[u32] {
        &self.nodes[self.offsets[f]..self.offsets[f + 1]]
    }

    pub fn is_internal(&self, f: usize) -> bool {
        self.neighbour[f] != NO_NEIGHBOUR
    }
}

/// A face shared by more than two cells: no face-based format can hold it.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("a face of cell {cell} (counting from 0 in the order written) is shared by {count} cells; a face joins two")]
pub struct SharedFace {
    pub cell: usize,
    pub count: usize,
}

/// A face's identity whatever its orientation and starting node: its sorted
/// corners, as a fixed key for faces of up to four nodes (every face of a fixed
/// cell type), else as a list.
#[derive(Debug, Clone, Hash, PartialEq, Eq, PartialOrd, Ord)]
pub enum FaceKey {
    Small([u32; 4]),
    Large(Vec<u32>),
}

pub fn face_key(nodes: &[u32]) -> FaceKey {
    if nodes.len() <= 4 {
        let mut k = [u32::MAX; 4];
        k[..nodes.len()].copy_from_slice(nodes);
        k.sort_unstable();
        FaceKey::Small(k)
    } else {
        let mut v = nodes.to_vec();
        v.sort_unstable();
        FaceKey::Large(v)
    }
}

/// Twice the signed area of a polygon in the xy plane.
fn signed_area(points: &[[f64; 3]], cell: &[usize]) -> f64 {
    let n = cell.len();
    (0..n)
        .map(|j| {
            let (p, q) = (points[cell[j]], points[cell[(j + 1) % n]]);
            p[0] * q[1] - q[0] * p[1]
        })
        .sum()
}

/// The faces of `cells` (each `(block, index in block)`, in the order that numbers
/// them): the faces of 3D cells outward (VTK's face lists; a polyhedron's own
/// faces), or with `dimension` 2 the edges of 2D cells, counter-clockwise in the
/// xy plane. Faces are matched by their sorted corners, one sort of fixed keys for
/// faces of up to four nodes and a map for larger polygons; the first cell to list
/// a face owns it and keeps its orientation. Faces come in their owners' order, and
/// within an owner in the order its cell lists them.
pub fn face_table(
    mesh: &Mesh,
    cells: &[(usize, usize)],
    dimension: u8,
) -> Result<FaceTable, SharedFace> {
    let points = mesh.points();
    let mut rec_nodes: Vec<u32> = Vec::new();
    let mut rec_offsets: Vec<usize> = vec![0];
    let mut rec_cell: Vec<u32> = Vec::new();
    for (c, &(b, i)) in cells.iter().enumerate() {
        let block = &mesh.cells()[b];
        let cell = block.cell(i);
        let mut push = |nodes: &mut dyn Iterator<Item = u32>| {
            rec_nodes.extend(nodes);
            rec_offsets.push(rec_nodes.len());
            rec_cell.push(c as u32);
        };
        if dimension == 2 {
            let ccw = signed_area(points, cell) >= 0.0;
            let k = cell.len();
            for j in 0..k {
                let (p, q) = (cell[j], cell[(j + 1) % k]);
                let (p, q) = if ccw { (p, q) } else { (q, p) };
                push(&mut [p as u32, q as u32].into_iter());
            }
        } else if let Some(pf) = block.faces() {
            for f in pf.cell_faces(i) {
                push(&mut f.iter().map(|&p| p as u32));
            }
        } else {
            for f in outward_faces(block.cell_type()) {
                push(&mut f.iter().map(|&k| cell[k] as u32));
            }
        }
    }
    let record = |r: usize| &rec_nodes[rec_offsets[r]..rec_offsets[r + 1]];
    let mut small: Vec<([u32; 4], u32)> = Vec::with_capacity(rec_cell.len());
    let mut large: FxHashMap<Vec<u32>, Vec<u32>> = FxHashMap::default();
    for r in 0..rec_cell.len() {
        match face_key(record(r)) {
            FaceKey::Small(k) => small.push((k, r as u32)),
            FaceKey::Large(k) => large.entry(k).or_default().push(r as u32),
        }
    }
    small.sort_unstable();
    let mut groups: Vec<(u32, u32)> = Vec::with_capacity(small.len() / 2 + 1);
    let mut push_group = |members: &[u32]| match members {
        [a] => {
            groups.push((*a, NO_NEIGHBOUR));
            Ok(())
        }
        [a, b] => {
            groups.push((*a, *b));
            Ok(())
        }
        _ => Err(SharedFace {
            cell: rec_cell[members[0] as usize] as usize,
            count: members.len(),
        }),
    };
    let mut i = 0;
    let mut members: Vec<u32> = Vec::with_capacity(4);
    while i < small.len() {
        members.clear();
        let mut j = i;
        while j < small.len() && small[j].0 == small[i].0 {
            members.push(small[j].1);
            j += 1;
        }
        push_group(&members)?;
        i = j;
    }
    for (_, mut m) in large {
        m.sort_unstable();
        push_group(&m)?;
    }
    groups.sort_unstable();
    let mut table = FaceTable {
        offsets: Vec::with_capacity(groups.len() + 1),
        nodes: Vec::with_capacity(rec_nodes.len() / 2 + 8),
        owner: Vec::with_capacity(groups.len()),
        neighbour: Vec::with_capacity(groups.len()),
    };
    table.offsets.push(0);
    for &(a, b) in &groups {
        table.nodes.extend_from_slice(record(a as usize));
        table.offsets.push(table.nodes.len());
        table.owner.push(rec_cell[a as usize]);
        table.neighbour.push(match b {
            NO_NEIGHBOUR => NO_NEIGHBOUR,
            b => rec_cell[b as usize],
        });
    }
    Ok(table)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{CellBlock, CellType, MeshParts};

    /// Two unit cubes side by side: 11 faces, one internal, outward from cube 0.
    #[test]
    fn two_hexahedra_share_one_face() {
        let mut points = Vec::new();
        for x in 0..3 {
            for y in 0..2 {
                for z in 0..2 {
                    points.push([x as f64, y as f64, z as f64]);
                }
            }
        }
        let id = |x: usize, y: usize, z: usize| x * 4 + y * 2 + z;
        let hex = |x: usize| {
            vec![
                id(x, 0, 0),
                id(x + 1, 0, 0),
                id(x + 1, 1, 0),
                id(x, 1, 0),
                id(x, 0, 1),
                id(x + 1, 0, 1),
                id(x + 1, 1, 1),
                id(x, 1, 1),
            ]
        };
        let mesh = Mesh::try_new(MeshParts {
            points,
            cells: vec![
                CellBlock::new(CellType::Hexahedron, [hex(0), hex(1)].concat()).expect("hexahedra"),
            ],
            ..MeshParts::default()
        })
        .expect("a mesh");
        let table = face_table(&mesh, &[(0, 0), (0, 1)], 3).expect("two faces at most");
        assert_eq!(table.len(), 11);
        let internal: Vec<usize> = (0..table.len()).filter(|&f| table.is_internal(f)).collect();
        assert_eq!(internal.len(), 1);
        let f = internal[0];
        assert_eq!((table.owner[f], table.neighbour[f]), (0, 1));
        // Outward from cube 0: its normal is +x, so its nodes lie on x = 1 and
        // turn counter-clockwise seen from +x.
        let nodes = table.face(f);
        let p = |k: usize| mesh.points()[nodes[k] as usize];
        assert!(nodes.iter().all(|&n| mesh.points()[n as usize][0] == 1.0));
        let (a, b, c) = (p(0), p(1), p(2));
        let cross_x = (b[1] - a[1]) * (c[2] - a[2]) - (b[2] - a[2]) * (c[1] - a[1]);
        assert!(cross_x > 0.0);
    }
}

//! The boundary surface of a mesh: the faces of its 3D cells that no other cell
//! shares, oriented outward, plus its 2D cells as they are. Surface formats (STL,
//! OBJ, glTF) write this when given a volume mesh.
//!
//! Faces are taken on the corner nodes (a quadratic cell contributes its linear
//! faces). Outward orientation follows VTK's reference cells: for each type the face
//! lists below have normals pointing out of a cell of positive volume.

use std::collections::HashMap;

use crate::{CellBlock, CellType, Mesh, MeshError, MeshParts};

/// The faces of a 3D cell type as local node indices (corner nodes only), each
/// listed so that its right-hand normal points out of a cell of positive volume.
/// Empty for other types.
pub fn outward_faces(t: CellType) -> &'static [&'static [usize]] {
    use CellType::*;
    match t {
        Tetra | Tetra10 => &[&[0, 2, 1], &[0, 1, 3], &[0, 3, 2], &[1, 2, 3]],
        Pyramid | Pyramid13 => &[
            &[0, 3, 2, 1],
            &[0, 1, 4],
            &[1, 2, 4],
            &[2, 3, 4],
            &[3, 0, 4],
        ],
        Wedge | Wedge15 | Wedge18 => &[
            &[0, 2, 1],
            &[3, 4, 5],
            &[0, 1, 4, 3],
            &[1, 2, 5, 4],
            &[2, 0, 3, 5],
        ],
        Hexahedron | Hexahedron20 | Hexahedron27 => &[
            &[0, 3, 2, 1],
            &[4, 5, 6, 7],
            &[0, 1, 5, 4],
            &[1, 2, 6, 5],
            &[2, 3, 7, 6],
            &[3, 0, 4, 7],
        ],
        _ => &[],
    }
}

/// The edges of a cell type as pairs of local corner indices, in VTK's order (the
/// order Verdict's hexahedron measures rely on). Empty for polygons, polyhedra and
/// vertices.
pub fn cell_edges(t: CellType) -> &'static [[usize; 2]] {
    use CellType::*;
    match t {
        Line | Line3 => &[[0, 1]],
        Triangle | Triangle6 => &[[0, 1], [1, 2], [2, 0]],
        Quad | Quad8 | Quad9 => &[[0, 1], [1, 2], [2, 3], [3, 0]],
        Tetra | Tetra10 => &[[0, 1], [1, 2], [2, 0], [0, 3], [1, 3], [2, 3]],
        Pyramid | Pyramid13 => &[
            [0, 1],
            [1, 2],
            [2, 3],
            [3, 0],
            [0, 4],
            [1, 4],
            [2, 4],
            [3, 4],
        ],
        Wedge | Wedge15 | Wedge18 => &[
            [0, 1],
            [1, 2],
            [2, 0],
            [3, 4],
            [4, 5],
            [5, 3],
            [0, 3],
            [1, 4],
            [2, 5],
        ],
        Hexahedron | Hexahedron20 | Hexahedron27 => &[
            [0, 1],
            [1, 2],
            [2, 3],
            [3, 0],
            [4, 5],
            [5, 6],
            [6, 7],
            [7, 4],
            [0, 4],
            [1, 5],
            [2, 6],
            [3, 7],
        ],
        _ => &[],
    }
}

/// Faces of the 3D cells used by exactly one cell, outward, as point indices; then
/// the 2D cells' corners. Polyhedra give their own faces.
pub fn boundary_faces(mesh: &Mesh) -> Vec<Vec<usize>> {
    boundary_faces_where(mesh, |_| true)
        .into_iter()
        .map(|f| f.nodes)
        .collect()
}

/// One face of a boundary surface and the cell it belongs to.
#[derive(Debug, Clone, PartialEq)]
pub struct BoundaryFace {
    /// Point indices, outward for a face of a 3D cell.
    pub nodes: Vec<usize>,
    /// The cell's index counted over all blocks in order (the index of cell data).
    pub cell: usize,
    /// True for a face of a 3D cell, false for a 2D cell itself.
    pub of_volume: bool,
}

/// The boundary of the cells `keep` accepts (by index over all blocks): faces of
/// kept 3D cells no other kept cell shares, then the kept 2D cells. With every cell
/// kept this is [`boundary_faces`]; with a subset it is the surface of that subset,
/// as a crinkle clip shows it.
///
/// Faces are matched by their sorted corners: faces of up to four corners (every
/// fixed type) through one sort of fixed-size keys, larger polyhedron faces through
/// a map. Boundary faces come out in the order their cells list them.
pub fn boundary_faces_where(mesh: &Mesh, keep: impl Fn(usize) -> bool) -> Vec<BoundaryFace> {
    // Every face, flat: nodes[offsets[f]..offsets[f + 1]], of cell face_cell[f].
    let mut nodes: Vec<usize> = Vec::new();
    let mut offsets: Vec<usize> = vec![0];
    let mut face_cell: Vec<usize> = Vec::new();
    let mut small: Vec<([usize; 4], usize)> = Vec::new();
    let mut large: HashMap<Vec<usize>, (usize, usize)> = HashMap::new();
    let mut surface: Vec<BoundaryFace> = Vec::new();
    let mut add = |face: &mut dyn Iterator<Item = usize>, cell: usize| {
        let f = offsets.len() - 1;
        nodes.extend(face);
        offsets.push(nodes.len());
        face_cell.push(cell);
        let this = &nodes[offsets[f]..];
        if this.len() <= 4 {
            let mut key = [usize::MAX; 4];
            key[..this.len()].copy_from_slice(this);
            key.sort_unstable();
            small.push((key, f));
        } else {
            let mut key = this.to_vec();
            key.sort_unstable();
            large.entry(key).or_insert((0, f)).0 += 1;
        }
    };
    let mut first = 0;
    for b in mesh.cells() {
        let t = b.cell_type();
        match t.dimension() {
            3 if t == CellType::Polyhedron => {
                if let Some(f) = b.faces() {
                    for c in (0..b.len()).filter(|&c| keep(first + c)) {
                        for face in f.cell_faces(c) {
                            add(&mut face.iter().copied(), first + c);
                        }
                    }
                }
            }
            3 => {
                for (c, cell) in b.iter().enumerate().filter(|&(c, _)| keep(first + c)) {
                    for face in outward_faces(t) {
                        add(&mut face.iter().map(|&k| cell[k]), first + c);
                    }
                }
            }
            2 => {
                let corners = t.corner_count().unwrap_or(usize::MAX);
                for (c, cell) in b.iter().enumerate().filter(|&(c, _)| keep(first + c)) {
                    surface.push(BoundaryFace {
                        nodes: cell[..corners.min(cell.len())].to_vec(),
                        cell: first + c,
                        of_volume: false,
                    });
                }
            }
            _ => {}
        }
        first += b.len();
    }
    small.sort_unstable();
    let mut kept: Vec<usize> = Vec::new();
    let mut i = 0;
    while i < small.len() {
        let mut j = i + 1;
        while j < small.len() && small[j].0 == small[i].0 {
            j += 1;
        }
        if j == i + 1 {
            kept.push(small[i].1);
        }
        i = j;
    }
    kept.extend(large.into_values().filter(|(n, _)| *n == 1).map(|(_, f)| f));
    kept.sort_unstable();
    let mut out: Vec<BoundaryFace> = kept
        .into_iter()
        .map(|f| BoundaryFace {
            nodes: nodes[offsets[f]..offsets[f + 1]].to_vec(),
            cell: face_cell[f],
            of_volume: true,
        })
        .collect();
    out.extend(surface);
    out
}

/// The boundary surface as a mesh of triangles, quads and polygons on the same
/// points (ids kept).
pub fn boundary_surface(mesh: &Mesh) -> Result<Mesh, MeshError> {
    let mut tris = Vec::new();
    let mut quads = Vec::new();
    let mut poly = Vec::new();
    let mut poly_offsets = vec![0];
    for f in boundary_faces(mesh) {
        match f.len() {
            3 => tris.extend(f),
            4 => quads.extend(f),
            n if n > 4 => {
                poly.extend(f);
                poly_offsets.push(poly.len());
            }
            _ => {}
        }
    }
    let mut cells = Vec::new();
    if !tris.is_empty() {
        cells.push(CellBlock::new(CellType::Triangle, tris)?);
    }
    if !quads.is_empty() {
        cells.push(CellBlock::new(CellType::Quad, quads)?);
    }
    if !poly.is_empty() {
        cells.push(CellBlock::polygons(poly, poly_offsets)?);
    }
    Mesh::try_new(MeshParts {
        points: mesh.points().to_vec(),
        point_ids: mesh.point_ids().map(<[u64]>::to_vec),
        cells,
        ..MeshParts::default()
    })
}

/// What a surface format writes: the mesh itself when it has no 3D cells, else its
/// boundary surface.
pub fn as_surface(mesh: &Mesh) -> Result<std::borrow::Cow<'_, Mesh>, MeshError> {
    if mesh.cells().iter().any(|b| b.cell_type().dimension() == 3) {
        Ok(std::borrow::Cow::Owned(boundary_surface(mesh)?))
    } else {
        Ok(std::borrow::Cow::Borrowed(mesh))
    }
}

/// Triangles of a surface: triangles as they are, quads and polygons as fans.
pub fn triangles(mesh: &Mesh) -> Vec<[usize; 3]> {
    let mut out = Vec::new();
    for b in mesh.cells() {
        if b.cell_type().dimension() != 2 {
            continue;
        }
        let corners = b.cell_type().corner_count().unwrap_or(usize::MAX);
        for c in b.iter() {
            let c = &c[..corners.min(c.len())];
            for k in 1..c.len().saturating_sub(1) {
                out.push([c[0], c[k], c[k + 1]]);
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Two hexahedra side by side: 10 outer quads, the shared one gone, all outward.
    #[test]
    fn two_hexes_have_ten_outward_faces() {
        let mut points = Vec::new();
        for z in [0.0, 1.0] {
            for y in [0.0, 1.0] {
                for x in [0.0, 1.0, 2.0] {
                    points.push([x, y, z]);
                }
            }
        }
        // Index i + 3 j + 6 k.
        let hex = |i: usize| [i, i + 1, i + 4, i + 3, i + 6, i + 7, i + 10, i + 9];
        let conn: Vec<usize> = hex(0).into_iter().chain(hex(1)).collect();
        let mesh = Mesh::try_new(MeshParts {
            points: points.clone(),
            cells: vec![CellBlock::new(CellType::Hexahedron, conn).expect("hexes")],
            ..MeshParts::default()
        })
        .expect("mesh");
        let faces = boundary_faces(&mesh);
        assert_eq!(faces.len(), 10);
        let centre = [1.0, 0.5, 0.5];
        for f in &faces {
            let p = |k: usize| points[f[k]];
            let (a, b, c) = (p(0), p(1), p(2));
            let u = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
            let v = [c[0] - a[0], c[1] - a[1], c[2] - a[2]];
            let n = [
                u[1] * v[2] - u[2] * v[1],
                u[2] * v[0] - u[0] * v[2],
                u[0] * v[1] - u[1] * v[0],
            ];
            let out = [a[0] - centre[0], a[1] - centre[1], a[2] - centre[2]];
            assert!(
                n[0] * out[0] + n[1] * out[1] + n[2] * out[2] > 0.0,
                "face {f:?} points inward"
            );
        }
        assert_eq!(
            triangles(&boundary_surface(&mesh).expect("surface")).len(),
            20
        );
    }
}

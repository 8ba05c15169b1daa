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
/// Faces are matched by their sorted corners. Boundary faces come out in the order
/// their cells list them.
pub fn boundary_faces_where(mesh: &Mesh, keep: impl Fn(usize) -> bool) -> Vec<BoundaryFace> {
    let fits = |n: usize| n < u32::MAX as usize;
    let polyhedra = mesh
        .cells()
        .iter()
        .any(|b| b.cell_type() == CellType::Polyhedron);
    if polyhedra || !fits(mesh.points().len()) || !fits(mesh.cell_count()) {
        return boundary_faces_general(mesh, keep);
    }
    boundary_faces_bucketed(mesh, &keep).unwrap_or_else(|| boundary_faces_general(mesh, &keep))
}

/// One face in its smallest corner's bucket: its other sorted corners (`u32::MAX`
/// past a triangle's), and where it is (cell, face of the cell).
#[derive(Debug, Clone, Copy, Default)]
struct BucketFace {
    rest: [u32; 3],
    cell: u32,
    local: u32,
}

/// [`boundary_faces_where`] for meshes of fixed types (no polyhedron) under 2^32
/// points and cells: faces go into buckets by their smallest corner (a counting
/// sort, two passes over the cells) and match within a bucket, which holds a
/// few dozen. Twenty bytes a face and no sort of them all: a face list of an 8 M
/// hexahedron mesh is 47 M faces, which the general path holds at 80 bytes each
/// and sorts. `None` past 2^32 faces.
fn boundary_faces_bucketed(mesh: &Mesh, keep: impl Fn(usize) -> bool) -> Option<Vec<BoundaryFace>> {
    let n = mesh.points().len();
    // Each kept 3D cell's faces, as (cell, local face, sorted corners).
    let each_face = |visit: &mut dyn FnMut(u32, u32, [u32; 4])| {
        let mut first = 0;
        for b in mesh.cells() {
            let t = b.cell_type();
            if t.dimension() == 3 {
                let faces = outward_faces(t);
                for (c, cell) in b.iter().enumerate().filter(|&(c, _)| keep(first + c)) {
                    for (l, face) in faces.iter().enumerate() {
                        let mut key = [u32::MAX; 4];
                        for (k, &i) in face.iter().enumerate() {
                            key[k] = cell[i] as u32;
                        }
                        key.sort_unstable();
                        visit((first + c) as u32, l as u32, key);
                    }
                }
            }
            first += b.len();
        }
    };
    let mut start = vec![0u32; n + 1];
    let mut total: u64 = 0;
    each_face(&mut |_, _, key| {
        start[key[0] as usize + 1] += 1;
        total += 1;
    });
    if total >= u32::MAX as u64 {
        return None;
    }
    for i in 1..start.len() {
        start[i] += start[i - 1];
    }
    let mut next = start[..n].to_vec();
    let mut buckets = vec![BucketFace::default(); total as usize];
    each_face(&mut |cell, local, key| {
        let at = &mut next[key[0] as usize];
        buckets[*at as usize] = BucketFace {
            rest: [key[1], key[2], key[3]],
            cell,
            local,
        };
        *at += 1;
    });
    drop(next);
    let mut kept: Vec<(u32, u32)> = Vec::new();
    for m in 0..n {
        let bucket = &mut buckets[start[m] as usize..start[m + 1] as usize];
        bucket.sort_unstable_by_key(|f| f.rest);
        let mut i = 0;
        while i < bucket.len() {
            let mut j = i + 1;
            while j < bucket.len() && bucket[j].rest == bucket[i].rest {
                j += 1;
            }
            if j == i + 1 {
                kept.push((bucket[i].cell, bucket[i].local));
            }
            i = j;
        }
    }
    drop(buckets);
    kept.sort_unstable();
    // The kept faces' nodes, walking the blocks in cell order.
    let mut out = Vec::with_capacity(kept.len());
    let mut block = 0;
    let mut first = 0;
    for (cell, local) in kept {
        let cell = cell as usize;
        while cell >= first + mesh.cells()[block].len() {
            first += mesh.cells()[block].len();
            block += 1;
        }
        let b = &mesh.cells()[block];
        let nodes = b.cell(cell - first);
        out.push(BoundaryFace {
            nodes: outward_faces(b.cell_type())[local as usize]
                .iter()
                .map(|&k| nodes[k])
                .collect(),
            cell,
            of_volume: true,
        });
    }
    out.extend(surface_cells(mesh, &keep));
    Some(out)
}

/// The kept 2D cells as boundary faces (their corners), in block order: they come
/// after the 3D cells' faces on both paths.
fn surface_cells(mesh: &Mesh, keep: impl Fn(usize) -> bool) -> Vec<BoundaryFace> {
    let mut out = Vec::new();
    let mut first = 0;
    for b in mesh.cells() {
        let t = b.cell_type();
        if t.dimension() == 2 {
            let corners = t.corner_count().unwrap_or(usize::MAX);
            for (c, cell) in b.iter().enumerate().filter(|&(c, _)| keep(first + c)) {
                out.push(BoundaryFace {
                    nodes: cell[..corners.min(cell.len())].to_vec(),
                    cell: first + c,
                    of_volume: false,
                });
            }
        }
        first += b.len();
    }
    out
}

/// [`boundary_faces_where`] for any mesh: faces of up to four corners (every fixed
/// type) through one sort of fixed-size keys, larger polyhedron faces through a map.
fn boundary_faces_general(mesh: &Mesh, keep: impl Fn(usize) -> bool) -> Vec<BoundaryFace> {
    // Every face, flat: nodes[offsets[f]..offsets[f + 1]], of cell face_cell[f].
    let mut nodes: Vec<usize> = Vec::new();
    let mut offsets: Vec<usize> = vec![0];
    let mut face_cell: Vec<usize> = Vec::new();
    let mut small: Vec<([usize; 4], usize)> = Vec::new();
    let mut large: HashMap<Vec<usize>, (usize, usize)> = HashMap::new();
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
    out.extend(surface_cells(mesh, &keep));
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

    /// A 3 x 3 x 3 lattice of cubes, each by its index a hexahedron, six
    /// tetrahedra, two wedges or a pyramid (so that some neighbours' faces match and
    /// some do not), and a quad on the bottom.
    fn mixed_lattice() -> Mesh {
        let m = 4;
        let id = |i: usize, j: usize, k: usize| (k * m + j) * m + i;
        let mut points = Vec::new();
        for k in 0..m {
            for j in 0..m {
                for i in 0..m {
                    points.push([i as f64, j as f64, k as f64]);
                }
            }
        }
        let (mut hexes, mut tets, mut wedges, mut pyramids) = (vec![], vec![], vec![], vec![]);
        for k in 0..m - 1 {
            for j in 0..m - 1 {
                for i in 0..m - 1 {
                    let c = [
                        id(i, j, k),
                        id(i + 1, j, k),
                        id(i + 1, j + 1, k),
                        id(i, j + 1, k),
                        id(i, j, k + 1),
                        id(i + 1, j, k + 1),
                        id(i + 1, j + 1, k + 1),
                        id(i, j + 1, k + 1),
                    ];
                    match (i + 2 * j + 3 * k) % 4 {
                        0 => hexes.extend(c),
                        1 => {
                            for t in [
                                [0, 1, 2, 6],
                                [0, 2, 3, 6],
                                [0, 3, 7, 6],
                                [0, 7, 4, 6],
                                [0, 4, 5, 6],
                                [0, 5, 1, 6],
                            ] {
                                tets.extend(t.map(|v| c[v]));
                            }
                        }
                        2 => {
                            wedges.extend([0, 1, 2, 4, 5, 6].map(|v| c[v]));
                            wedges.extend([0, 2, 3, 4, 6, 7].map(|v| c[v]));
                        }
                        _ => pyramids.extend([0, 1, 2, 3, 6].map(|v| c[v])),
                    }
                }
            }
        }
        let block = |t, conn| CellBlock::new(t, conn).expect("block");
        Mesh::try_new(MeshParts {
            points,
            cells: vec![
                block(CellType::Hexahedron, hexes),
                block(CellType::Tetra, tets),
                block(CellType::Wedge, wedges),
                block(CellType::Pyramid, pyramids),
                block(
                    CellType::Quad,
                    vec![id(0, 0, 0), id(1, 0, 0), id(1, 1, 0), id(0, 1, 0)],
                ),
            ],
            ..MeshParts::default()
        })
        .expect("mesh")
    }

    #[test]
    fn bucketed_boundary_faces_are_the_general_ones() {
        let mesh = mixed_lattice();
        for every in [1, 2, 3, 5] {
            let keep = |c: usize| c % every == 0;
            let fast = boundary_faces_bucketed(&mesh, keep).expect("fits");
            let general = boundary_faces_general(&mesh, keep);
            assert!(!fast.is_empty());
            assert_eq!(fast, general, "every {every}th cell");
        }
        // The whole lattice's boundary: its six sides' faces and the quad, at least.
        assert!(boundary_faces(&mesh).len() > 6 * 9);
    }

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

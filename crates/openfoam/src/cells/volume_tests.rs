//! The parallel, freeing build held to itself at every chunk and batch size, and its
//! polyhedra (tests of `volume.rs`).

use super::*;
use crate::cells::polymesh_into_mesh;
use crate::model::{Patch, PolyMesh};
use meshmorph_core::Mesh;

fn cavity() -> PolyMesh {
    let case = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../fixtures/openfoam/cavity"
    );
    crate::read_polymesh(std::path::Path::new(case)).expect("the cavity reads")
}

fn convert(poly: &PolyMesh, cells_per_chunk: usize, chunks_per_batch: usize) -> Mesh {
    let layout = Layout {
        cells_per_chunk,
        chunks_per_batch,
    };
    polymesh_into_mesh(&mut poly.clone(), layout)
        .expect("converts")
        .0
}

/// Each volume cell's id and sorted nodes, in id order.
fn cells_by_id(mesh: &Mesh) -> Vec<(u64, CellType, Vec<usize>)> {
    let mut out = Vec::new();
    for b in mesh
        .cells()
        .iter()
        .filter(|b| b.cell_type().dimension() == 3)
    {
        for (i, &id) in b.ids().expect("ids").iter().enumerate() {
            let mut nodes = b.cell(i).to_vec();
            nodes.sort_unstable();
            out.push((id, b.cell_type(), nodes));
        }
    }
    out.sort();
    out
}

#[test]
fn chunks_and_batches_of_any_size_build_the_same_mesh() {
    let poly = cavity();
    let whole = convert(&poly, 4096, 16);
    assert_eq!(whole.cells()[0].len(), 400);
    for (chunk, batch) in [(1, 1), (1, 3), (7, 2), (400, 1), (399, 1)] {
        assert_eq!(
            convert(&poly, chunk, batch),
            whole,
            "chunks of {chunk}, batches of {batch}"
        );
    }
}

#[test]
fn internal_faces_out_of_upper_triangular_order_read_the_same_cells() {
    let poly = cavity();
    let mut shuffled = poly.clone();
    let n = poly.neighbour.len();
    // The internal faces in reverse: owners descending, nothing freed early.
    let order: Vec<usize> = (0..n).rev().chain(n..poly.face_count()).collect();
    shuffled.owner = order.iter().map(|&f| poly.owner[f]).collect();
    shuffled.neighbour = order[..n].iter().map(|&f| poly.neighbour[f]).collect();
    shuffled.face_offsets = vec![0];
    shuffled.face_nodes.clear();
    for &f in &order {
        shuffled.face_nodes.extend_from_slice(poly.face(f));
        shuffled.face_offsets.push(shuffled.face_nodes.len());
    }
    let want = cells_by_id(&convert(&poly, 4096, 16));
    assert_eq!(want.len(), 400);
    for (chunk, batch) in [(1, 1), (5, 2), (4096, 16)] {
        assert_eq!(cells_by_id(&convert(&shuffled, chunk, batch)), want);
    }
}

/// Four cells, every face a boundary face: 3 flat "pillows" (6 quads, sized as a
/// hexahedron), a hexahedron, 2 pillows of triangles (sized as a tetrahedron), a
/// tetrahedron.
fn pillows() -> PolyMesh {
    let mut poly = cavity();
    // The unit cube's corners in VTK's order: the bottom counter-clockwise, then
    // the top.
    let square = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]];
    let mut points: Vec<[f64; 3]> = [0.0, 1.0]
        .iter()
        .flat_map(|&z| square.map(|[x, y]| [x, y, z]))
        .collect();
    points.extend((0..18).map(|i| [10.0 + i as f64, 0.0, 0.0]));
    points.extend([
        [0.0, 0.0, 2.0],
        [1.0, 0.0, 2.0],
        [0.0, 1.0, 2.0],
        [0.0, 0.0, 3.0],
    ]);
    // Its faces outward: the bottom reversed, the top, each side.
    let mut hex = vec![vec![0, 3, 2, 1], vec![4, 5, 6, 7]];
    hex.extend((0..4).map(|k| vec![k, (k + 1) % 4, (k + 1) % 4 + 4, k + 4]));
    let pillow = |a: u32| [vec![a, a + 1, a + 2, a + 3], vec![a + 3, a + 2, a + 1, a]];
    let tri_pillow = |a: u32| [vec![a, a + 1, a + 2], vec![a + 2, a + 1, a]];
    let mut cells: Vec<Vec<Vec<u32>>> = vec![
        [pillow(8), pillow(12), pillow(16)].concat(),
        hex,
        [tri_pillow(20), tri_pillow(23)].concat(),
        vec![
            vec![26, 28, 27],
            vec![26, 27, 29],
            vec![27, 28, 29],
            vec![28, 26, 29],
        ],
    ];
    poly.points = points;
    poly.face_offsets = vec![0];
    poly.face_nodes.clear();
    poly.owner.clear();
    poly.neighbour.clear();
    for (c, faces) in cells.iter_mut().enumerate() {
        for f in faces.drain(..) {
            poly.face_nodes.extend(f);
            poly.face_offsets.push(poly.face_nodes.len());
            poly.owner.push(c as u32);
        }
    }
    poly.patches = vec![Patch {
        name: "walls".into(),
        kind: "wall".into(),
        start: 0,
        count: poly.owner.len(),
        line: 1,
    }];
    poly
}

#[test]
fn cells_whose_faces_fit_no_shape_of_their_sizes_are_polyhedra_and_leave_no_hole() {
    let poly = pillows();
    for (chunk, batch) in [(4096, 16), (1, 1), (2, 1)] {
        let mesh = convert(&poly, chunk, batch);
        let volume: Vec<(CellType, Vec<u64>)> = mesh
            .cells()
            .iter()
            .filter(|b| b.cell_type().dimension() == 3)
            .map(|b| (b.cell_type(), b.ids().expect("ids").to_vec()))
            .collect();
        assert_eq!(
            volume,
            [
                (CellType::Polyhedron, vec![1, 3]),
                (CellType::Hexahedron, vec![2]),
                (CellType::Tetra, vec![4]),
            ],
            "chunks of {chunk}"
        );
        let hex = &mesh.cells()[1];
        assert_eq!(hex.cell(0).len(), 8);
        assert_eq!(
            mesh.cells()[0]
                .faces()
                .expect("faces")
                .cell_faces(0)
                .count(),
            6
        );
    }
}

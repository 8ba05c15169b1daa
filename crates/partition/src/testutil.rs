//! Meshes for the tests: a lattice of hexahedra, and a mesh of every kind of
//! block with fields, ids, sets and a point no cell uses.

use std::collections::BTreeMap;

use meshmorph_core::{CellBlock, CellType, Field, Mesh, MeshParts, PolyhedronFaces};

/// `n`^3 hexahedra on the unit lattice, VTK order; no ids, fields or sets.
pub fn lattice(n: usize) -> Mesh {
    let m = n + 1;
    let at = |i: usize, j: usize, k: usize| i + m * (j + m * k);
    let mut points = Vec::new();
    for k in 0..m {
        for j in 0..m {
            for i in 0..m {
                points.push([i as f64, j as f64, k as f64]);
            }
        }
    }
    let mut conn = Vec::new();
    for k in 0..n {
        for j in 0..n {
            for i in 0..n {
                conn.extend([
                    at(i, j, k),
                    at(i + 1, j, k),
                    at(i + 1, j + 1, k),
                    at(i, j + 1, k),
                    at(i, j, k + 1),
                    at(i + 1, j, k + 1),
                    at(i + 1, j + 1, k + 1),
                    at(i, j + 1, k + 1),
                ]);
            }
        }
    }
    Mesh::try_new(MeshParts {
        points,
        cells: vec![CellBlock::new(CellType::Hexahedron, conn).expect("a valid test mesh")],
        ..MeshParts::default()
    })
    .expect("a valid test mesh")
}

/// A lattice's hexahedra in two blocks with triangles on its bottom between them, a polygon
/// block, a polyhedron block (two of the hexahedra again, by faces), and a point no
/// cell uses; node and element ids, point and cell fields of both kinds, and
/// overlapping sets.
pub fn mixed() -> Mesh {
    let base = lattice(4);
    let mut parts = base.into_parts();
    let hex = parts.cells[0].connectivity().to_vec();
    let half = hex.len() / 16 * 8;
    let m = 5;
    let mut tris = Vec::new();
    for j in 0..4 {
        for i in 0..4 {
            let a = i + m * j;
            tris.extend([a, a + 1, a + m + 1, a, a + m + 1, a + m]);
        }
    }
    let poly =
        CellBlock::polygons(vec![0, 1, 2, 7, 6, 5], vec![0, 3, 6]).expect("a valid test mesh");
    let h = &hex[..8];
    let faces = |h: &[usize]| -> Vec<Vec<usize>> {
        vec![
            vec![h[0], h[3], h[2], h[1]],
            vec![h[4], h[5], h[6], h[7]],
            vec![h[0], h[1], h[5], h[4]],
            vec![h[1], h[2], h[6], h[5]],
            vec![h[2], h[3], h[7], h[6]],
            vec![h[3], h[0], h[4], h[7]],
        ]
    };
    let mut pf = PolyhedronFaces {
        face_connectivity: vec![],
        face_offsets: vec![0],
        cell_face_offsets: vec![0],
    };
    for cell in [h, &hex[hex.len() - 8..]] {
        for f in faces(cell) {
            pf.face_connectivity.extend(f);
            pf.face_offsets.push(pf.face_connectivity.len());
        }
        pf.cell_face_offsets.push(pf.face_offsets.len() - 1);
    }
    let ntris = tris.len() / 3;
    let blocks = vec![
        CellBlock::new(CellType::Hexahedron, hex[..half].to_vec()).expect("a valid test mesh"),
        CellBlock::new(CellType::Triangle, tris).expect("a valid test mesh"),
        CellBlock::new(CellType::Hexahedron, hex[half..].to_vec()).expect("a valid test mesh"),
        poly,
        CellBlock::polyhedra(pf).expect("a valid test mesh"),
    ];
    let mut next = 1000u64;
    let blocks: Vec<CellBlock> = blocks
        .into_iter()
        .map(|b| {
            let ids = (0..b.len() as u64).map(|i| next + 3 * i).collect();
            next += 10_000;
            b.with_ids(ids).expect("a valid test mesh")
        })
        .collect();
    parts.points.push([9.0, 9.0, 9.0]);
    let np = parts.points.len();
    let nc: usize = blocks.iter().map(|b| b.len()).sum();
    assert_eq!(nc, 64 + ntris + 2 + 2);
    parts.cells = blocks;
    parts.point_ids = Some((0..np as u64).map(|i| 7 * i + 5).collect());
    parts.point_data = vec![
        Field::f64("u", 3, (0..3 * np).map(|v| v as f64 * 0.5).collect()),
        Field::i64("tag", 1, (0..np as i64).map(|v| v % 7).collect()),
    ];
    parts.cell_data = vec![Field::f64("p", 1, (0..nc).map(|v| v as f64).collect())];
    parts.point_sets = BTreeMap::from([
        ("bottom".to_string(), (0..25).collect()),
        ("corner".to_string(), vec![0, np - 1]),
        ("none".to_string(), vec![]),
    ]);
    parts.cell_sets = BTreeMap::from([
        ("first".to_string(), (0..10).collect()),
        ("odd".to_string(), (0..nc).filter(|c| c % 2 == 1).collect()),
    ]);
    Mesh::try_new(parts).expect("a valid test mesh")
}

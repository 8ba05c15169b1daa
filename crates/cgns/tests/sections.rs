//! The same cells written as CGNS's different section layouts read as one mesh:
//! a section per type (the fast path), one MIXED section, NGON_n faces with NFACE_n
//! cells, and sections out of number order; element boundary conditions find
//! their cells in each. A structured zone reads as its lattice's hexahedra.

mod common;

use std::path::Path;

use common::structured;
use meshmorph_cgns::tree::{create, Data};
use meshmorph_cgns::CgnsFormat;
use meshmorph_core::{CellBlock, CellType, Mesh, MeshFormat, MeshParts};

/// A unit cube's corners and an apex above it.
fn points() -> Vec<[f64; 3]> {
    vec![
        [0.0, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [1.0, 1.0, 0.0],
        [0.0, 1.0, 0.0],
        [0.0, 0.0, 1.0],
        [1.0, 0.0, 1.0],
        [1.0, 1.0, 1.0],
        [0.0, 1.0, 1.0],
        [0.5, 0.5, 2.0],
    ]
}

/// Our writer's file of the points alone (one tetrahedron as a placeholder
/// section, removed by the caller), reopened for the caller to give it sections.
fn file_with(dir: &Path, name: &str, sections: impl FnOnce(&hdf5::Group)) -> std::path::PathBuf {
    let mesh = Mesh::try_new(MeshParts {
        points: points(),
        cells: vec![CellBlock::new(CellType::Tetra, vec![0, 1, 2, 4]).expect("block")],
        ..MeshParts::default()
    })
    .expect("mesh");
    let mut bytes = Vec::new();
    CgnsFormat
        .write(&mesh, &mut bytes, &Default::default())
        .expect("write");
    let path = dir.join(name);
    std::fs::write(&path, bytes).expect("write file");
    let file = hdf5::File::open_rw(&path).expect("open");
    let zone = file.group("Base/Zone").expect("zone");
    for member in zone.member_names().expect("members") {
        let is_section = zone
            .group(&member)
            .ok()
            .and_then(|g| g.member_names().ok())
            .is_some_and(|m| m.iter().any(|c| c == "ElementConnectivity"));
        if is_section {
            zone.unlink(&member).expect("unlink");
        }
    }
    sections(&zone);
    path
}

fn section(
    zone: &hdf5::Group,
    name: &str,
    etype: i32,
    range: [i32; 2],
    conn: &[i32],
) -> hdf5::Group {
    let s = create(zone, name, "Elements_t", Data::I4(&[etype, 0], &[2])).expect("section");
    create(&s, "ElementRange", "IndexRange_t", Data::I4(&range, &[2])).expect("range");
    create(
        &s,
        "ElementConnectivity",
        "DataArray_t",
        Data::I4(conn, &[conn.len()]),
    )
    .expect("conn");
    s
}

/// A boundary condition `top` of element number `element`.
fn bc(zone: &hdf5::Group, element: i32) {
    let zbc = create(zone, "ZoneBC", "ZoneBC_t", Data::None).expect("zbc");
    let b = create(&zbc, "top", "BC_t", Data::None).expect("bc");
    create(&b, "GridLocation", "GridLocation_t", Data::C1("FaceCenter")).expect("location");
    create(&b, "PointList", "IndexArray_t", Data::I4(&[element], &[1])).expect("list");
}

const HEX: [i32; 8] = [1, 2, 3, 4, 5, 6, 7, 8];
const PYRAMID: [i32; 5] = [5, 6, 7, 8, 9];
const TOP: [i32; 4] = [5, 6, 7, 8];

/// A cell as read: its type, nodes and id.
type Cell = (CellType, Vec<usize>, u64);

/// Cells in block order, and the cells of set `top`.
fn cells_of(path: &Path) -> (Vec<Cell>, Vec<usize>) {
    let mesh = CgnsFormat.read_path(path).expect("read");
    assert_eq!(mesh.points(), points().as_slice());
    let mut out = Vec::new();
    for b in mesh.cells() {
        for (k, c) in b.iter().enumerate() {
            out.push((b.cell_type(), c.to_vec(), b.ids().map_or(0, |i| i[k])));
        }
    }
    (
        out,
        mesh.cell_sets().get("top").cloned().unwrap_or_default(),
    )
}

#[test]
fn section_layouts_read_as_one_mesh() {
    let dir = tempfile::tempdir().expect("tmp");
    // HEXA_8 = 17, PYRA_5 = 12, QUAD_4 = 7, MIXED = 20, NGON_n = 22, NFACE_n = 23.
    let by_type = file_with(dir.path(), "by_type.cgns", |zone| {
        section(zone, "Hex", 17, [1, 1], &HEX);
        section(zone, "Pyramid", 12, [2, 2], &PYRAMID);
        section(zone, "Top", 7, [3, 3], &TOP);
        bc(zone, 3);
    });
    let out_of_order = file_with(dir.path(), "out_of_order.cgns", |zone| {
        section(zone, "Top", 7, [3, 3], &TOP);
        section(zone, "Pyramid", 12, [2, 2], &PYRAMID);
        section(zone, "Hex", 17, [1, 1], &HEX);
        bc(zone, 3);
    });
    let mixed = file_with(dir.path(), "mixed.cgns", |zone| {
        let mut conn = vec![17];
        conn.extend(HEX);
        conn.push(12);
        conn.extend(PYRAMID);
        conn.push(7);
        conn.extend(TOP);
        section(zone, "All", 20, [1, 3], &conn);
        bc(zone, 3);
    });
    let (want, top) = cells_of(&by_type);
    assert_eq!(
        want.iter().map(|c| (c.0, c.2)).collect::<Vec<_>>(),
        vec![
            (CellType::Hexahedron, 1),
            (CellType::Pyramid, 2),
            (CellType::Quad, 3)
        ]
    );
    assert_eq!(want[0].1, (0..8).collect::<Vec<_>>());
    assert_eq!(top, vec![2]);
    for path in [&out_of_order, &mixed] {
        assert_eq!(
            cells_of(path),
            (want.clone(), top.clone()),
            "{}",
            path.display()
        );
    }
}

#[test]
fn ngon_faces_with_nface_cells_read_as_cells_of_their_shape() {
    let dir = tempfile::tempdir().expect("tmp");
    let path = file_with(dir.path(), "ngon.cgns", |zone| {
        // The hexahedron's six faces and the pyramid's four sides, numbered 1 to
        // 10 (the shared top is face 2), each outward from the hexahedron's side.
        let faces: [&[i32]; 10] = [
            &[1, 4, 3, 2],
            &[5, 6, 7, 8],
            &[1, 2, 6, 5],
            &[2, 3, 7, 6],
            &[3, 4, 8, 7],
            &[4, 1, 5, 8],
            &[5, 6, 9],
            &[6, 7, 9],
            &[7, 8, 9],
            &[8, 5, 9],
        ];
        let mut conn = Vec::new();
        let mut offsets = vec![0];
        for f in faces {
            conn.extend_from_slice(f);
            offsets.push(conn.len() as i32);
        }
        let s = section(zone, "Faces", 22, [1, 10], &conn);
        create(
            &s,
            "ElementStartOffset",
            "DataArray_t",
            Data::I4(&offsets, &[offsets.len()]),
        )
        .expect("offsets");
        // Cells 11 (the hexahedron) and 12 (the pyramid: face 2 turned inward).
        let cells = [1, 2, 3, 4, 5, 6, -2, 7, 8, 9, 10];
        let c = section(zone, "Cells", 23, [11, 12], &cells);
        create(
            &c,
            "ElementStartOffset",
            "DataArray_t",
            Data::I4(&[0, 6, 11], &[3]),
        )
        .expect("offsets");
    });
    let (cells, _) = cells_of(&path);
    assert_eq!(
        cells.iter().map(|c| (c.0, c.2)).collect::<Vec<_>>(),
        vec![(CellType::Hexahedron, 11), (CellType::Pyramid, 12)]
    );
    // The pyramid's apex last, as VTK orders it.
    assert_eq!(cells[1].1[4], 8);
}

#[test]
fn a_structured_zone_reads_as_its_lattice() {
    let dir = tempfile::tempdir().expect("tmp");
    let path = file_with(dir.path(), "structured.cgns", |zone| {
        // 9 points as a 3 x 3 x 1 lattice: a flat one, four quads.
        structured(zone, &[3i32, 3, 1, 2, 2, 0, 0, 0, 0], &[3, 3]);
    });
    let mesh = CgnsFormat.read_path(&path).expect("read");
    assert_eq!(mesh.cells().len(), 1);
    assert_eq!(mesh.cells()[0].cell_type(), CellType::Quad);
    assert_eq!(mesh.cells()[0].len(), 4);
    assert_eq!(
        mesh.cells()[0].iter().next().expect("a quad"),
        &[0, 1, 4, 3]
    );
}

//! The reader on hand-written files that exercise what the corpus does not: node
//! zones out of order, quoted parentheses in skipped sections, mixed and polygon
//! faces, a mixed cell zone, polygon and polyhedron cells, binary bodies holding
//! `\r\n` and `)` bytes, empty binary bodies, periodic shadows and face trees.

use meshmorph_core::{CellBlock, CellType, Mesh, MeshParts, PolyhedronFaces};
use meshmorph_fluent::{read_fluent, read_mesh, write_fluent, ZONE, ZONE_TYPE};

/// A 2D mesh of three cells: triangle 1 (nodes 1 3 2), quad 2 (2 3 6 5) and
/// pentagon 3 (3 4 8 7 6), counter-clockwise as listed. Two interior faces, eight
/// boundary faces, each with c0 on its left.
const TWO_D: &str = r#"(0 "comment with ( an unbalanced parenthesis inside quotes")
(0 multi-line unquoted
   comment (10 (id start end type) (x y))
)
(1 "hand-written")
(2 2)
(10 (0 1 8 0 2))
(12 (0 1 3 0))
(13 (0 1 a 0))
(99 (1 2) ("skip ) me" (nested (deeper))))
(10 (b 5 8 1 2)(
0 2
1 2
2 2
2.5 1
))
(10 (a 1 4 2 2)(
1 0
0 1
1 1
2 1
))
(12 (c 1 3 1 0)(
1 3 7
))
(13 (d 1 2 2 0)(
2 3 2 1 2
2 3 6 2 3
))
(13 (e 3 a 3 2)(
1 3 1 0
2 1 1 0
6 5 2 0
5 2 2 0
3 4 3 0
4 8 3 0
8 7 3 0
7 6 3 0
))
(45 (12 fluid air)())
(45 (13 interior inner)())
(45 (14 wall walls)())
"#;

#[test]
fn two_d_sections_rebuild_counter_clockwise_cells() {
    let fluent = read_fluent(TWO_D.as_bytes()).expect("read");
    assert_eq!(fluent.dimension, 2);
    assert_eq!(fluent.nodes.len(), 8);
    assert_eq!(fluent.nodes[0], [1.0, 0.0, 0.0]);
    assert_eq!(fluent.nodes[7], [2.5, 1.0, 0.0]);
    assert_eq!(fluent.faces.len(), 10);
    assert_eq!(fluent.cell_zones[0].cell_types, vec![1, 3, 7]);
    // Face 2 lies between cells 2 and 3; the pentagon is cell 3.
    assert_eq!(fluent.faces.cells[1], [2, 3]);
    let mesh = read_mesh(TWO_D.as_bytes()).expect("mesh");
    let counts = mesh.cell_counts();
    assert_eq!(counts[&CellType::Triangle], 1);
    assert_eq!(counts[&CellType::Quad], 1);
    assert_eq!(counts[&CellType::Polygon], 1);
    assert_eq!(counts[&CellType::Line], 8);
    for b in mesh.cells() {
        if b.cell_type().dimension() != 2 {
            continue;
        }
        for c in b.iter() {
            let area: f64 = (0..c.len())
                .map(|k| {
                    let (p, q) = (mesh.points()[c[k]], mesh.points()[c[(k + 1) % c.len()]]);
                    p[0] * q[1] - q[0] * p[1]
                })
                .sum::<f64>()
                / 2.0;
            assert!(area > 0.0, "{:?} has area {area}", b.cell_type());
        }
    }
    let tri = mesh
        .cells()
        .iter()
        .find(|b| b.cell_type() == CellType::Triangle)
        .expect("triangle");
    let mut nodes = tri.cell(0).to_vec();
    nodes.sort_unstable();
    assert_eq!(nodes, vec![0, 1, 2]);
    assert_eq!(tri.ids(), Some(&[1u64][..]));
    let pentagon = mesh
        .cells()
        .iter()
        .find(|b| b.cell_type() == CellType::Polygon)
        .expect("pentagon");
    assert_eq!(pentagon.cell(0).len(), 5);
    assert_eq!(mesh.cell_sets()["air"], vec![0, 1, 2]);
    assert_eq!(mesh.cell_sets()["walls"].len(), 8);
    let zone = mesh.cell_field(ZONE).expect("zone field");
    assert_eq!(zone.values.get_f64(0), 12.0);
    assert_eq!(zone.values.get_f64(3), 14.0);
    let kind = mesh.cell_field(ZONE_TYPE).expect("zone type field");
    assert_eq!(kind.values.get_f64(0), 1.0);
    assert_eq!(kind.values.get_f64(3), 3.0);
}

fn push_u32(out: &mut Vec<u8>, values: &[u32]) {
    for v in values {
        out.extend_from_slice(&v.to_le_bytes());
    }
}

/// One tetrahedron in binary sections: single-precision nodes in one zone, double
/// in another, a cell zone with an empty binary body, a face-tree section to skip
/// whose bytes hold parentheses, and coordinates whose bytes hold `\r\n` and `)`.
fn binary_tet() -> Vec<u8> {
    let mut f = Vec::new();
    f.extend_from_slice(
        b"(0 \"binary\")\n(2 3)\n(10 (0 1 4 0 3))\n(12 (0 1 1 0))\n(13 (0 1 4 0))\n",
    );
    // A coordinate whose little-endian bytes are 0d 0a 29 28 ...: "\r\n)(".
    let tricky = f64::from_le_bytes([0x0d, 0x0a, 0x29, 0x28, 0, 0, 0xf0, 0x3f]);
    assert!(tricky > 1.0 && tricky < 1.01);
    f.extend_from_slice(b"(2010 (1 1 1 1 3)\n(");
    for v in [0.0f32, 0.0, 0.0] {
        f.extend_from_slice(&v.to_le_bytes());
    }
    f.extend_from_slice(b")\nEnd of Binary Section 2010)\n");
    f.extend_from_slice(b"(3010 (2 2 4 1 3)\n(");
    for v in [tricky, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0] {
        f.extend_from_slice(&v.to_le_bytes());
    }
    f.extend_from_slice(b")\nEnd of Binary Section 3010)\n");
    f.extend_from_slice(b"(2012 (3 1 1 1 2)\nEnd of Binary Section 2012)\n");
    // A face tree whose one kid (face 0x28292829, not in this file) spells ")()(".
    f.extend_from_slice(b"(2059 (1 1 4 4)\n(");
    push_u32(&mut f, &[1, 0x2829_2829]);
    f.extend_from_slice(b")\nEnd of Binary Section 2059)\n");
    // Faces outward-reversed so that their normals point into cell 1.
    f.extend_from_slice(b"(2013 (4 1 4 3 3)\n(");
    push_u32(&mut f, &[1, 2, 3, 1, 0]);
    push_u32(&mut f, &[1, 4, 2, 1, 0]);
    push_u32(&mut f, &[1, 3, 4, 1, 0]);
    push_u32(&mut f, &[2, 4, 3, 1, 0]);
    f.extend_from_slice(b")\nEnd of Binary Section 2013)\n");
    f.extend_from_slice(b"(45 (3 solid steel)())\n(45 (4 wall skin)())\n");
    f
}

#[test]
fn binary_sections_with_awkward_bytes() {
    let data = binary_tet();
    let fluent = read_fluent(&data).expect("read");
    assert_eq!(fluent.nodes.len(), 4);
    assert!(fluent.nodes[1][0] > 1.0);
    assert_eq!(fluent.nodes[3], [0.0, 0.0, 1.0]);
    assert_eq!(fluent.cell_zones[0].element_type, Some(2));
    assert_eq!(fluent.notes.len(), 1, "{:?}", fluent.notes);
    assert!(fluent.notes[0].contains("2059"));
    let mesh = read_mesh(&data).expect("mesh");
    let tets = &mesh.cells()[0];
    assert_eq!(tets.cell_type(), CellType::Tetra);
    let c = tets.cell(0);
    let p = |i: usize| mesh.points()[c[i]];
    let (a, b, d, e) = (p(0), p(1), p(2), p(3));
    let u = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
    let v = [d[0] - a[0], d[1] - a[1], d[2] - a[2]];
    let w = [e[0] - a[0], e[1] - a[1], e[2] - a[2]];
    let det = u[0] * (v[1] * w[2] - v[2] * w[1]) - u[1] * (v[0] * w[2] - v[2] * w[0])
        + u[2] * (v[0] * w[1] - v[1] * w[0]);
    assert!(det > 0.0, "tet volume * 6 = {det}");
    assert_eq!(mesh.cell_sets()["steel"], vec![0]);
    assert_eq!(mesh.cell_sets()["skin"].len(), 4);
    assert_eq!(
        mesh.cell_field(ZONE_TYPE).expect("type").values.get_f64(0),
        17.0
    );
}

#[test]
fn face_tree_kids_are_dropped_from_the_cells() {
    // Split the triangle's edge 1-3 at a new node 9 (1, 0.5): kids b (1-9) and c
    // (9-3) in zone f, declared the children of face 3 by a face tree.
    let text = TWO_D
        .replace("(10 (0 1 8 0 2))", "(10 (0 1 9 0 2))")
        .replace("(13 (0 1 a 0))", "(13 (0 1 c 0))")
        .replace("(45 (12 fluid air)())", "(10 (10 9 9 1 2)(\n1 0.5\n))\n(13 (f b c 3 2)(\n1 9 1 0\n9 3 1 0\n))\n(59 (3 3 e f)(\n2 b c\n))\n(45 (12 fluid air)())");
    let fluent = read_fluent(text.as_bytes()).expect("read");
    assert_eq!(fluent.dropped_faces, vec![0xb, 0xc]);
    assert!(
        fluent.notes.iter().any(|n| n.contains("dropped 2 child")),
        "{:?}",
        fluent.notes
    );
    let mesh = read_mesh(text.as_bytes()).expect("mesh");
    let counts = mesh.cell_counts();
    assert_eq!(counts[&CellType::Triangle], 1);
    assert_eq!(counts[&CellType::Quad], 1);
    assert_eq!(counts[&CellType::Polygon], 1);
    assert_eq!(
        counts[&CellType::Line],
        8,
        "the kids are not boundary cells either"
    );
}

#[test]
fn periodic_shadows_are_kept() {
    let text = format!("{}(18 (1 2 e d)(\n1 6\n2 7\n))\n", TWO_D);
    let fluent = read_fluent(text.as_bytes()).expect("read");
    assert_eq!(fluent.periodic_shadows.len(), 1);
    assert_eq!(fluent.periodic_shadows[0].periodic_zone, 0xe);
    assert_eq!(fluent.periodic_shadows[0].pairs, vec![[1, 6], [2, 7]]);
}

/// A hexagonal prism: 12 nodes, two hexagons and six quads, so a polyhedron.
fn hexagonal_prism() -> Mesh {
    let mut points = Vec::new();
    for z in [0.0, 1.0] {
        for k in 0..6 {
            let a = std::f64::consts::PI / 3.0 * k as f64;
            points.push([a.cos(), a.sin(), z]);
        }
    }
    let mut faces = PolyhedronFaces {
        face_connectivity: Vec::new(),
        face_offsets: vec![0],
        cell_face_offsets: vec![0],
    };
    let mut add = |f: Vec<usize>| {
        faces.face_connectivity.extend(f);
        faces.face_offsets.push(faces.face_connectivity.len());
    };
    add((0..6).rev().collect()); // bottom, normal -z
    add((6..12).collect()); // top, normal +z
    for k in 0..6 {
        let n = (k + 1) % 6;
        add(vec![k, n, n + 6, k + 6]);
    }
    faces.cell_face_offsets.push(8);
    Mesh::try_new(MeshParts {
        points,
        cells: vec![CellBlock::polyhedra(faces).expect("prism")],
        ..MeshParts::default()
    })
    .expect("mesh")
}

#[test]
fn polyhedra_round_trip_with_outward_faces() {
    let mesh = hexagonal_prism();
    for binary in [false, true] {
        let mut buf = Vec::new();
        write_fluent(&mesh, &mut buf, binary).expect("write");
        let back = read_mesh(&buf).expect("read back");
        assert_eq!(back.points(), mesh.points());
        let cells = &back.cells()[0];
        assert_eq!(cells.cell_type(), CellType::Polyhedron);
        let faces = cells.faces().expect("faces");
        let list: Vec<&[usize]> = faces.cell_faces(0).collect();
        assert_eq!(list.len(), 8);
        // Outward: each face's normal points away from the prism's centre (0, 0, 0.5).
        for f in list {
            let p: Vec<[f64; 3]> = f.iter().map(|&i| back.points()[i]).collect();
            let mut n = [0.0; 3];
            for k in 0..p.len() {
                let (a, b) = (p[k], p[(k + 1) % p.len()]);
                n[0] += (a[1] - b[1]) * (a[2] + b[2]);
                n[1] += (a[2] - b[2]) * (a[0] + b[0]);
                n[2] += (a[0] - b[0]) * (a[1] + b[1]);
            }
            let c = [0, 1, 2].map(|k| p.iter().map(|q| q[k]).sum::<f64>() / p.len() as f64);
            let out = n[0] * c[0] + n[1] * c[1] + n[2] * (c[2] - 0.5);
            assert!(out > 0.0, "binary {binary}: face {f:?} points inward");
        }
        // Eight boundary faces, as 2 polygons and 6 quads, in the default wall zone.
        let counts = back.cell_counts();
        assert_eq!(counts[&CellType::Polygon], 2);
        assert_eq!(counts[&CellType::Quad], 6);
        assert_eq!(back.cell_sets()["wall"].len(), 8);
    }
}

#[test]
fn truncated_and_malformed_input_is_located() {
    let data = binary_tet();
    for cut in [10, 60, 120, 200, data.len() - 60, data.len() - 3] {
        let err = read_mesh(&data[..cut]).expect_err("cut file");
        let text = err.to_string();
        assert!(
            text.contains("section") || text.contains("byte") || text.contains("node"),
            "cut at {cut}: {text}"
        );
    }
    let err = read_mesh(b"(2 3)\n(12 (1 1 2 1 9))\n").expect_err("element type 9");
    assert!(
        err.to_string().starts_with("line 2: section 12 (cells)"),
        "{err}"
    );
    let err = read_mesh(b"(2 2)\n(12 (1 1 1 1 0)(\n))\n").expect_err("short type list");
    assert!(err.to_string().contains("section 12"), "{err}");
}

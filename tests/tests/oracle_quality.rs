//! VTK's vtkMeshQuality as the oracle for every measure it offers: every cell of
//! gmsh-generated tetrahedra, hexahedra and wedges (with their boundary triangles
//! and quads, so the meshes are mixed), a block of hexahedra and pyramids, quads,
//! triangles, jittered copies of each (with inverted cells among them), and a mesh
//! of degenerate cells (collinear, coincident, flat, collapsed) gives VTK's value
//! to 1e-9 relative, measure by measure.

use std::path::Path;

use meshmorph_core::{Mesh, MeshParts, WriteOptions};
use meshmorph_io::Registry;
use meshmorph_tests::*;
use serde_json::Value;

fn jitter(mesh: &Mesh, amount: f64, seed: u64) -> Mesh {
    let mut s = seed;
    let mut next = || {
        s = s
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((s >> 11) as f64) / ((1u64 << 53) as f64) - 0.5
    };
    let b = mesh.bounds().expect("bounds");
    let size = (0..3).map(|k| b[1][k] - b[0][k]).fold(0.0, f64::max);
    let flat = mesh.dimension() == 2;
    let points = mesh
        .points()
        .iter()
        .map(|p| {
            let mut q = *p;
            for (k, c) in q.iter_mut().enumerate() {
                if !(flat && k == 2) {
                    *c += amount * size * next();
                }
            }
            q
        })
        .collect();
    let mut parts: MeshParts = mesh.clone().into_parts();
    parts.points = points;
    Mesh::try_new(parts).expect("jittered")
}

/// An n x n grid of quads in z = 0, slightly skewed.
fn quad_grid(n: usize) -> Mesh {
    use meshmorph_core::{CellBlock, CellType};
    let m = n + 1;
    let points: Vec<[f64; 3]> = (0..m * m)
        .map(|k| {
            let (i, j) = ((k % m) as f64, (k / m) as f64);
            [i + 0.2 * (j * 0.9).sin(), j + 0.1 * (i * 1.3).cos(), 0.0]
        })
        .collect();
    let mut conn = Vec::new();
    for j in 0..n {
        for i in 0..n {
            let b = j * m + i;
            conn.extend([b, b + 1, b + 1 + m, b + m]);
        }
    }
    Mesh::try_new(MeshParts {
        points,
        cells: vec![CellBlock::new(CellType::Quad, conn).expect("quads")],
        ..MeshParts::default()
    })
    .expect("mesh")
}

/// Cells VTK and Verdict treat specially: collinear and coincident triangles, a
/// collapsed quad (last two nodes equal), a zero-area quad, a flat tet, a tet with
/// two coincident nodes, a flat wedge, a pyramid with its apex on the base, a hex
/// with its top face collapsed onto the bottom, and an inverted hex.
fn degenerate_cells() -> Mesh {
    use meshmorph_core::{CellBlock, CellType};
    let points = vec![
        [0.0, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [2.0, 0.0, 0.0],
        [1.0, 1.0, 0.0],
        [0.0, 1.0, 0.0],
        [1.0, 1.0, 1.0],
        [0.0, 0.0, 1.0],
        [1.0, 0.0, 1.0],
        [0.0, 1.0, 1.0],
        [0.5, 0.5, 0.0],
    ];
    let block = |t: CellType, c: Vec<usize>| CellBlock::new(t, c).expect("block");
    Mesh::try_new(MeshParts {
        points,
        cells: vec![
            block(CellType::Triangle, vec![0, 1, 2, 0, 0, 1, 0, 0, 0, 0, 1, 3]),
            block(CellType::Quad, vec![0, 1, 3, 3, 0, 1, 2, 1, 0, 1, 3, 4]),
            block(CellType::Tetra, vec![0, 1, 3, 4, 0, 1, 1, 6, 0, 1, 4, 6]),
            block(CellType::Wedge, vec![0, 1, 4, 0, 1, 4, 0, 1, 4, 6, 7, 8]),
            block(CellType::Pyramid, vec![0, 1, 3, 4, 9, 0, 1, 3, 4, 5]),
            block(
                CellType::Hexahedron,
                vec![
                    0, 1, 3, 4, 0, 1, 3, 4, 6, 7, 5, 8, 0, 1, 3, 4, 0, 1, 3, 4, 6, 7, 5, 8,
                ],
            ),
        ],
        ..MeshParts::default()
    })
    .expect("degenerate mesh")
}

fn close(a: f64, b: Option<f64>) -> bool {
    match b {
        // VTK writes NaN (and inf) as null in our JSON; ours must be NaN or inf too.
        None => !a.is_finite(),
        Some(b) => (a - b).abs() <= 1e-9 * b.abs().max(1.0),
    }
}

#[test]
fn every_vtk_measure_matches_on_every_cell_type() {
    let Some(python) = oracle_python() else {
        return;
    };
    let tmp = tempfile::tempdir().expect("tmp");
    let registry = Registry::default();
    let gm = oracle(&python, "gmsh-msh", &[tmp.path().join("gmsh")]);
    let mut meshes: Vec<(String, Mesh)> = Vec::new();
    for shape in ["tet1", "hex1", "wedge1"] {
        let path = gm
            .as_array()
            .expect("paths")
            .iter()
            .filter_map(Value::as_str)
            .find(|p| p.contains(&format!("{shape}_v4.1_ascii")))
            .expect("a gmsh file")
            .to_string();
        let mesh = registry.read(Path::new(&path), None).expect(shape);
        meshes.push((shape.to_string(), mesh));
    }
    meshes.push(("hex block".into(), hex_block(3)));
    meshes.push(("hexes and pyramids".into(), hexes_and_pyramids()));
    meshes.push(("quads".into(), quad_grid(6)));
    let triangles = root().join("examples/hole2d/plate_with_hole.msh");
    meshes.push((
        "triangles".into(),
        registry.read(&triangles, None).expect("triangles"),
    ));
    let sources: Vec<(String, Mesh)> = meshes.clone();
    for (name, mesh) in &sources {
        for (amount, seed) in [(0.05, 1), (0.3, 2)] {
            meshes.push((
                format!("{name} jittered {amount}"),
                jitter(mesh, amount, seed),
            ));
        }
    }
    meshes.push(("degenerate".into(), degenerate_cells()));
    let paths: Vec<std::path::PathBuf> = (0..meshes.len())
        .map(|i| tmp.path().join(format!("m{i}.vtu")))
        .collect();
    for ((_, mesh), path) in meshes.iter().zip(&paths) {
        registry
            .write(mesh, path, None, &WriteOptions::new())
            .expect("vtu");
    }
    let vtk = oracle(&python, "quality-all", &paths);
    let vtk_shape = |s: meshmorph_quality::Shape| match s {
        meshmorph_quality::Shape::Triangle => "Triangle",
        meshmorph_quality::Shape::Quad => "Quad",
        meshmorph_quality::Shape::Tetra => "Tet",
        meshmorph_quality::Shape::Pyramid => "Pyramid",
        meshmorph_quality::Shape::Wedge => "Wedge",
        meshmorph_quality::Shape::Hexahedron => "Hex",
    };
    let mut failures: std::collections::BTreeMap<String, (usize, String)> = Default::default();
    let mut compared = std::collections::BTreeMap::<String, usize>::new();
    let mut inverted_seen = 0;
    for ((name, mesh), path) in meshes.iter().zip(&paths) {
        let theirs = entry(&vtk, path);
        let sizes = meshmorph_quality::mean_sizes(mesh);
        for measure in meshmorph_quality::measures::all() {
            let Some(t) = theirs.get(vtk_shape(measure.shape)) else {
                continue;
            };
            let cells = ints(&t["cells"]);
            let Some(values) = t["values"][measure.name].as_array() else {
                panic!("VTK has no {} for {:?}", measure.name, measure.shape);
            };
            let ours = meshmorph_quality::cell_values_with(mesh, measure.name, &sizes)
                .expect("known measure");
            let key = format!("{:?} {}", measure.shape, measure.name);
            for (c, v) in cells.iter().zip(values) {
                let a = ours[*c as usize];
                let b = v.as_f64();
                *compared.entry(key.clone()).or_default() += 1;
                if measure.name == "scaled_jacobian" && b.is_some_and(|b| b < 0.0) {
                    inverted_seen += 1;
                }
                if !close(a, b) {
                    let f = failures.entry(key.clone()).or_insert((0, String::new()));
                    if f.0 == 0 {
                        f.1 = format!("{name}: cell {c}: ours {a}, VTK {b:?}");
                    }
                    f.0 += 1;
                }
            }
        }
    }
    let expected = meshmorph_quality::measures::all().len();
    assert_eq!(
        compared.len(),
        expected,
        "every measure is compared at least once: {:?}",
        compared.keys().collect::<Vec<_>>()
    );
    assert!(
        failures.is_empty(),
        "{} measures differ from VTK:\n{}",
        failures.len(),
        failures
            .iter()
            .map(|(k, (n, first))| format!("  {k}: {n} cells, first {first}"))
            .collect::<Vec<_>>()
            .join("\n")
    );
    assert!(inverted_seen > 0, "the jittered meshes hold inverted cells");
}

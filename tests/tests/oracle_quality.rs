//! VTK's vtkMeshQuality (pyvista's `cell_quality`) as the oracle for the scaled
//! Jacobian: every cell of gmsh-generated tetrahedra, hexahedra and wedges, a block
//! of hexahedra and pyramids, quads and triangles, and jittered copies of each
//! (with inverted cells among them) gives VTK's value to 1e-9 relative. Inverted
//! cells are the ones whose value VTK gives as negative.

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

fn ours(mesh: &Mesh) -> Vec<Option<f64>> {
    let mut out = Vec::new();
    for b in mesh.cells() {
        for c in b.iter() {
            out.push(meshmorph_quality::scaled_jacobian(
                b.cell_type(),
                mesh.points(),
                c,
            ));
        }
    }
    out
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

#[test]
fn scaled_jacobian_matches_vtk_on_every_linear_type() {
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
        // Only the volume cells (gmsh also writes the boundary's triangles and quads).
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
    let mut inverted_seen = 0;
    for (i, (name, mesh)) in meshes.iter().enumerate() {
        let path = tmp.path().join(format!("m{i}.vtu"));
        registry
            .write(mesh, &path, None, &WriteOptions::new())
            .expect("vtu");
        let vtk = oracle(&python, "quality", &[path, "scaled_jacobian".into()]);
        let theirs = floats(&vtk["scaled_jacobian"]);
        let mine = ours(mesh);
        assert_eq!(theirs.len(), mine.len(), "{name}");
        let mut flat_types = Vec::new();
        for b in mesh.cells() {
            flat_types.extend(std::iter::repeat_n(b.cell_type(), b.len()));
        }
        for (j, (a, b)) in mine.iter().zip(&theirs).enumerate() {
            let Some(a) = a else { continue };
            assert!(
                (a - b).abs() <= 1e-9 * b.abs().max(1.0),
                "{name}: cell {j} ({}): ours {a}, VTK {b}",
                flat_types[j]
            );
            if *b < 0.0 {
                inverted_seen += 1;
            }
        }
    }
    assert!(
        inverted_seen > 0,
        "the jittered meshes must hold inverted cells"
    );
}

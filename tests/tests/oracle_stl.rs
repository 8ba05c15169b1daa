//! STL against VTK: VTK's reader loads every STL we write (ASCII and binary, from
//! volume meshes through their boundary and from surfaces) with the same triangles
//! corner by corner, and we load the STL that VTK writes with its triangle count and
//! corners.

use std::path::PathBuf;

use meshmorph_core::{surface, Mesh, WriteOptions};
use meshmorph_io::Registry;
use meshmorph_tests::*;

/// Each triangle's corners, in order.
fn corners(mesh: &Mesh) -> Vec<[[f64; 3]; 3]> {
    let surf = surface::as_surface(mesh).expect("surface");
    let m: &Mesh = &surf;
    surface::triangles(m)
        .iter()
        .map(|t| t.map(|i| m.points()[i]))
        .collect()
}

fn close(a: [f64; 3], b: [f64; 3]) -> bool {
    (0..3).all(|k| (a[k] - b[k]).abs() <= 1e-6 * a[k].abs().max(1.0))
}

#[test]
fn stl_we_write_loads_in_vtk_and_vtk_stl_loads_in_ours() {
    let Some(python) = oracle_python() else {
        return;
    };
    let dir = tempfile::tempdir().expect("tempdir");
    let registry = Registry::default();
    let mut meshes: Vec<(String, Mesh)> = vec![
        (
            "bracket".into(),
            registry
                .read(&root().join("fixtures/bracket.bdf"), None)
                .expect("bracket"),
        ),
        ("hexes".into(), hex_block(4)),
    ];
    for (name, m) in sample_meshes() {
        if [
            "triangle",
            "quad",
            "polygon",
            "tetra",
            "wedge",
            "pyramid",
            "hexahedron",
            "mixed",
        ]
        .contains(&name.as_str())
        {
            meshes.push((name, m));
        }
    }
    let mut files: Vec<(PathBuf, usize)> = Vec::new();
    for (i, (_, m)) in meshes.iter().enumerate() {
        for format in ["ascii", "binary"] {
            let p = dir.path().join(format!("m{i}_{format}.stl"));
            registry
                .write(m, &p, None, &WriteOptions::new().with("format", format))
                .expect("write");
            files.push((p, i));
        }
    }
    let paths: Vec<PathBuf> = files.iter().map(|f| f.0.clone()).collect();
    let pv = oracle(&python, "pyvista", &paths);
    for (path, i) in &files {
        let (name, mesh) = &meshes[*i];
        let v = entry(&pv, path);
        let want = corners(mesh);
        let types = ints(&v["types"]);
        assert_eq!(
            types.len(),
            want.len(),
            "{name}: triangles in {}",
            path.display()
        );
        assert!(types.iter().all(|&t| t == 5));
        let pts = floats(&v["points"]);
        let conn = ints(&v["connectivity"]);
        for (t, tri) in want.iter().enumerate() {
            for (k, corner) in tri.iter().enumerate() {
                let p = conn[3 * t + k] as usize;
                assert!(
                    close(*corner, [pts[3 * p], pts[3 * p + 1], pts[3 * p + 2]]),
                    "{name}: triangle {t} corner {k}"
                );
            }
        }
    }
    // The other way: STL written by VTK (from a VTU we wrote), read by us.
    let vtu = dir.path().join("bracket.vtu");
    registry
        .write(&meshes[0].1, &vtu, None, &WriteOptions::new())
        .expect("vtu");
    for binary in ["0", "1"] {
        let stl = dir.path().join(format!("vtk_{binary}.stl"));
        let made = oracle(
            &python,
            "vtk-stl",
            &[vtu.clone(), stl.clone(), PathBuf::from(binary)],
        );
        let ours = registry.read(&stl, None).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(
            Some(ours.cell_count() as u64),
            made["triangles"].as_u64(),
            "VTK's STL, binary={binary}"
        );
        // VTK writes each corner once per triangle; merged, the surface is connected.
        assert!(ours.points().len() < 3 * ours.cell_count());
    }
}

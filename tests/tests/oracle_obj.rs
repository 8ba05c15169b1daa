//! OBJ against VTK: VTK's OBJ reader loads what we write (surfaces, and volume meshes
//! through their boundary) with the same cells corner by corner, and we load the OBJ
//! that VTK writes with its cell count.

use std::path::PathBuf;

use meshmorph_core::{surface, Mesh, WriteOptions};
use meshmorph_io::Registry;
use meshmorph_tests::*;

/// Every cell as its sorted list of corner coordinates (VTK regroups cells by kind).
fn cells_as_corners(
    points: &[[f64; 3]],
    cells: impl Iterator<Item = Vec<usize>>,
) -> Vec<Vec<[u64; 3]>> {
    let mut out: Vec<Vec<[u64; 3]>> = cells
        .map(|c| {
            c.iter()
                .map(|&i| points[i].map(|x| (x + 0.0).to_bits()))
                .collect()
        })
        .collect();
    out.sort();
    out
}

#[test]
fn obj_we_write_loads_in_vtk_and_vtk_obj_loads_in_ours() {
    let Some(python) = oracle_python() else {
        return;
    };
    let dir = tempfile::tempdir().expect("tempdir");
    let registry = Registry::default();
    let mut meshes: Vec<(String, Mesh)> = vec![("hexes".into(), hex_block(3))];
    for (name, m) in sample_meshes() {
        if [
            "triangle", "quad", "polygon", "line", "tetra", "wedge", "mixed",
        ]
        .contains(&name.as_str())
        {
            meshes.push((name, m));
        }
    }
    let mut files = Vec::new();
    for (i, (_, m)) in meshes.iter().enumerate() {
        let p = dir.path().join(format!("m{i}.obj"));
        registry
            .write(m, &p, None, &WriteOptions::new())
            .expect("write");
        files.push(p);
    }
    let pv = oracle(&python, "pyvista", &files);
    for (path, (name, mesh)) in files.iter().zip(&meshes) {
        let surf = surface::as_surface(mesh).expect("surface");
        let m: &Mesh = &surf;
        let ours = cells_as_corners(
            m.points(),
            m.cells()
                .iter()
                .flat_map(|b| b.iter().map(<[usize]>::to_vec)),
        );
        let v = entry(&pv, path);
        let pts: Vec<[f64; 3]> = floats(&v["points"])
            .chunks_exact(3)
            .map(|c| [c[0], c[1], c[2]])
            .collect();
        let conn = ints(&v["connectivity"]);
        let offsets = ints(&v["offsets"]);
        let theirs = cells_as_corners(
            &pts,
            offsets.windows(2).map(|w| {
                conn[w[0] as usize..w[1] as usize]
                    .iter()
                    .map(|&i| i as usize)
                    .collect()
            }),
        );
        assert_eq!(ours, theirs, "{name}: cells of {}", path.display());
    }
    let vtu = dir.path().join("hexes.vtu");
    registry
        .write(&meshes[0].1, &vtu, None, &WriteOptions::new())
        .expect("vtu");
    let obj = dir.path().join("vtk.obj");
    let made = oracle(&python, "vtk-obj", &[vtu, obj.clone()]);
    let ours = registry
        .read(&PathBuf::from(&obj), None)
        .unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(Some(ours.cell_count() as u64), made["cells"].as_u64());
    assert_eq!(Some(ours.points().len() as u64), made["points"].as_u64());
}

/// Issue 17: every `v` record is a point of its own, in file order, as meshio reads
/// an OBJ file. A cube written with its own four vertices per face (the seams an
/// exporter writes where normals or texture coordinates differ): 24 points, not 8.
#[test]
fn every_vertex_record_is_a_point_as_meshio_reads_it() {
    let Some(python) = oracle_python() else {
        return;
    };
    let corners = |k: usize| [(k & 1) as f64, ((k >> 1) & 1) as f64, ((k >> 2) & 1) as f64];
    let faces = [
        [0, 2, 3, 1],
        [4, 5, 7, 6],
        [0, 1, 5, 4],
        [2, 6, 7, 3],
        [0, 4, 6, 2],
        [1, 3, 7, 5],
    ];
    let mut text = String::from("# a cube with a seam on every edge\n");
    for f in &faces {
        for &k in f {
            let p = corners(k);
            text.push_str(&format!("v {} {} {}\nvn 0 0 1\n", p[0], p[1], p[2]));
        }
    }
    for (i, _) in faces.iter().enumerate() {
        let b = 4 * i + 1;
        text.push_str(&format!(
            "f {}//1 {}//1 {}//1 {}//1\n",
            b,
            b + 1,
            b + 2,
            b + 3
        ));
    }
    let dir = tempfile::tempdir().expect("tempdir");
    let path = dir.path().join("seams.obj");
    std::fs::write(&path, &text).expect("write");
    let registry = Registry::default();
    let ours = registry.read(&path, None).expect("read");
    assert_eq!(ours.points().len(), 24);
    let mi = oracle(&python, "meshio", std::slice::from_ref(&path));
    assert_matches_meshio(
        "seams.obj",
        &ours,
        entry(&mi, &path),
        0.0,
        MeshioSource::Vtk,
    );
    let merged = registry
        .read_with(
            &path,
            None,
            &meshmorph_core::ReadOptions::new().with("merge", "yes"),
        )
        .expect("merged");
    assert_eq!(merged.points().len(), 8);
    assert_eq!(merged.cell_count(), 6);
}

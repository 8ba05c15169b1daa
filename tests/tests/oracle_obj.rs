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

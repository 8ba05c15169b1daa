//! glTF against trimesh and pygltflib: they load the .gltf and .glb we write with our
//! points (as f32) and triangles; we load what trimesh writes, node transforms
//! applied, with trimesh's world-space vertices and triangle count.

use std::path::PathBuf;

use meshmorph_core::{surface, Mesh, WriteOptions};
use meshmorph_io::Registry;
use meshmorph_tests::*;

#[test]
fn gltf_we_write_loads_in_trimesh_and_trimesh_scenes_load_in_ours() {
    let Some(python) = oracle_python() else {
        return;
    };
    let dir = tempfile::tempdir().expect("tempdir");
    let registry = Registry::default();
    let mut meshes: Vec<(String, Mesh)> = vec![("hexes".into(), hex_block(3))];
    for (name, m) in sample_meshes() {
        if ["triangle", "quad", "polygon", "tetra", "wedge"].contains(&name.as_str()) {
            meshes.push((name, m));
        }
    }
    let mut files = Vec::new();
    for (i, (_, m)) in meshes.iter().enumerate() {
        for ext in ["gltf", "glb"] {
            let p = dir.path().join(format!("m{i}.{ext}"));
            registry
                .write(m, &p, None, &WriteOptions::new())
                .expect("write");
            files.push((p, i));
        }
    }
    let paths: Vec<PathBuf> = files.iter().map(|f| f.0.clone()).collect();
    let answers = oracle(&python, "trimesh", &paths);
    for (path, i) in &files {
        let (name, mesh) = &meshes[*i];
        let surf = surface::as_surface(mesh).expect("surface");
        let m: &Mesh = &surf;
        let v = entry(&answers, path);
        let verts = floats(&v["vertices"]);
        assert_eq!(
            verts.len(),
            3 * m.points().len(),
            "{name}: vertices of {}",
            path.display()
        );
        for (p, q) in m.points().iter().zip(verts.chunks_exact(3)) {
            for k in 0..3 {
                assert_eq!(q[k], f64::from(p[k] as f32), "{name}: {}", path.display());
            }
        }
        let tris: Vec<i64> = surface::triangles(m)
            .iter()
            .flatten()
            .map(|&i| i as i64)
            .collect();
        assert_eq!(
            ints(&v["faces"]),
            tris,
            "{name}: triangles of {}",
            path.display()
        );
        let counts = ints(&v["accessor_counts"]);
        assert_eq!(counts[0] as usize, m.points().len());
        assert_eq!(counts[1] as usize, tris.len());
    }
    for ext in ["glb", "gltf"] {
        let p = dir.path().join(format!("trimesh.{ext}"));
        let scene = oracle(&python, "trimesh-scene", std::slice::from_ref(&p));
        let ours = registry.read(&p, None).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(
            Some(ours.cell_count() as u64),
            scene["faces"].as_u64(),
            "{ext}: triangles"
        );
        let theirs = floats(&scene["vertices"]);
        assert_eq!(theirs.len(), 3 * ours.points().len(), "{ext}: vertices");
        // Node order may differ: compare the point sets, each within f32 rounding.
        let mut a: Vec<[f64; 3]> = ours.points().to_vec();
        let mut b: Vec<[f64; 3]> = theirs.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect();
        let key = |p: &[f64; 3]| {
            (p[0] * 1e4).round() as i64 * 1_000_000_000_000
                + (p[1] * 1e4).round() as i64 * 1_000_000
                + (p[2] * 1e4).round() as i64
        };
        a.sort_by_key(key);
        b.sort_by_key(key);
        for (p, q) in a.iter().zip(&b) {
            for k in 0..3 {
                assert!(
                    (p[k] - q[k]).abs() < 1e-5 * q[k].abs().max(1.0),
                    "{ext}: {p:?} vs {q:?}"
                );
            }
        }
    }
}

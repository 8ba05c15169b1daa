//! meshio as the oracle for Abaqus decks: gmsh's decks (first- and second-order
//! tetrahedra and hexahedra, prisms, a 2D plate) read with meshio's points and
//! cells, every solid with positive volume (VTK's measure), and the decks we write
//! from them read back by meshio the same. Parts placed by instances (which meshio
//! does not place) against positions worked out by hand.

use std::path::PathBuf;

use meshmorph_io::Registry;
use meshmorph_tests::*;

#[test]
fn gmsh_decks_read_as_meshio_reads_them_and_ours_read_back_in_meshio() {
    let Some(python) = oracle_python() else {
        return;
    };
    let dir = tempfile::tempdir().expect("tmp");
    let files: Vec<PathBuf> =
        serde_json::from_value(oracle(&python, "gmsh-inp", &[dir.path().join("gmsh")]))
            .expect("paths");
    assert_eq!(files.len(), 6);
    let registry = Registry::default();
    let mut meshes = Vec::new();
    let mut written = Vec::new();
    for file in &files {
        let mesh = registry.read(file, None).expect("read gmsh's deck");
        let volumes = meshmorph_quality::cell_values(&mesh, "volume").expect("volume");
        let mut k = 0;
        for b in mesh.cells() {
            for _ in 0..b.len() {
                if b.cell_type().dimension() == 3 {
                    assert!(
                        volumes[k] > 0.0,
                        "{}: a {} of volume {}",
                        file.display(),
                        b.cell_type(),
                        volumes[k]
                    );
                }
                k += 1;
            }
        }
        let ours = dir.path().join(format!(
            "ours_{}",
            file.file_name().expect("name").to_string_lossy()
        ));
        registry
            .write(&mesh, &ours, None, &Default::default())
            .expect("write");
        meshes.push(mesh);
        written.push(ours);
    }
    let all: Vec<PathBuf> = files.iter().chain(&written).cloned().collect();
    let theirs = oracle(&python, "meshio", &all);
    for (k, mesh) in meshes.iter().enumerate() {
        // gmsh writes a second-order mesh's faces as CPS6 / CPS8, which meshio
        // does not know: those two decks are ours to read alone (ours hold the
        // faces as STRI65 / S8R, which meshio reads).
        let gmsh_side = !["tet2.inp", "hex2.inp"]
            .iter()
            .any(|n| files[k].ends_with(n));
        let paths: Vec<&PathBuf> = match gmsh_side {
            true => vec![&files[k], &written[k]],
            false => vec![&written[k]],
        };
        for path in paths {
            // Abaqus numbers nodes as VTK does; meshio passes them through.
            assert_matches_meshio(
                &path.display().to_string(),
                mesh,
                entry(&theirs, path),
                1e-15,
                MeshioSource::Gmsh,
            );
        }
    }
}

#[test]
fn instances_place_their_parts_and_sets_take_their_names() {
    let registry = Registry::default();
    let mesh = registry
        .read(&root().join("fixtures/abaqus/assembly.inp"), None)
        .expect("read");
    assert_eq!(mesh.points().len(), 16);
    assert!(
        mesh.point_ids().is_none(),
        "the two instances share node labels"
    );
    // Right: translated by (3, 0, 0), then turned 90 degrees about the z axis
    // through (3, 0, 0): the part's (1, 0, 0) lands at (3, 1, 0), (0, 1, 0) at (2, 0, 0).
    let close = |p: [f64; 3], q: [f64; 3]| (0..3).all(|k| (p[k] - q[k]).abs() < 1e-12);
    assert!(close(mesh.points()[8], [3.0, 0.0, 0.0]));
    assert!(close(mesh.points()[9], [3.0, 1.0, 0.0]));
    assert!(close(mesh.points()[11], [2.0, 0.0, 0.0]));
    assert!(close(mesh.points()[14], [2.0, 1.0, 1.0]));
    let sets: Vec<(&str, usize)> = mesh
        .point_sets()
        .iter()
        .map(|(n, s)| (n.as_str(), s.len()))
        .collect();
    assert_eq!(
        sets,
        [("Corners", 2), ("Left.Bottom", 4), ("Right.Bottom", 4)]
    );
    assert_eq!(mesh.point_sets()["Corners"], [0, 6]);
    assert_eq!(mesh.point_sets()["Right.Bottom"], [8, 9, 10, 11]);
    assert_eq!(mesh.cell_sets()["Both"], [0, 1]);
}

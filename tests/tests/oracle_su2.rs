//! meshio as the oracle for SU2, on files gmsh writes (tetrahedra, hexahedra,
//! prisms, triangles, quads, with markers) and on the files we write from them:
//! the same points, the same cells block by block, and each marker's elements
//! under meshio's tag. A two-zone file (which meshio does not read) against the
//! coordinates written by hand.

use std::path::PathBuf;

use meshmorph_core::CellType;
use meshmorph_io::Registry;
use meshmorph_tests::*;

/// Our marker sets as meshio tags them: 1, 2, ... in the order the markers come
/// (0 for the volume elements), per cell in block order.
fn our_tags(mesh: &meshmorph_core::Mesh) -> Vec<i64> {
    let mut tags = vec![0i64; mesh.cell_count()];
    // Markers in file order: by their first cell.
    let mut markers: Vec<(&String, &Vec<usize>)> = mesh
        .cell_sets()
        .iter()
        .filter(|(n, _)| !n.starts_with("zone_"))
        .collect();
    markers.sort_by_key(|(_, cells)| cells.first().copied());
    for (k, (_, cells)) in markers.iter().enumerate() {
        for &c in cells.iter() {
            tags[c] = k as i64 + 1;
        }
    }
    tags
}

#[test]
fn gmsh_files_read_as_meshio_reads_them_and_ours_read_back_in_meshio() {
    let Some(python) = oracle_python() else {
        return;
    };
    let dir = tempfile::tempdir().expect("tmp");
    let files: Vec<PathBuf> =
        serde_json::from_value(oracle(&python, "gmsh-su2", &[dir.path().join("gmsh")]))
            .expect("paths");
    assert_eq!(files.len(), 5);
    let registry = Registry::default();
    let mut written = Vec::new();
    let mut meshes = Vec::new();
    for file in &files {
        let mesh = registry.read(file, None).expect("read gmsh's file");
        let ours = dir.path().join(format!(
            "ours_{}",
            file.file_name().expect("name").to_string_lossy()
        ));
        registry
            .write(&mesh, &ours, None, &Default::default())
            .expect("write");
        written.push(ours);
        meshes.push(mesh);
    }
    let all: Vec<PathBuf> = files.iter().chain(&written).cloned().collect();
    let theirs = oracle(&python, "meshio", &all);
    for (k, mesh) in meshes.iter().enumerate() {
        for path in [&files[k], &written[k]] {
            let what = path.display().to_string();
            let mi = entry(&theirs, path);
            // SU2's elements are in VTK order, which meshio keeps (no wedge swap).
            assert_matches_meshio(&what, mesh, mi, 1e-15, MeshioSource::Gmsh);
            assert_eq!(
                ints(&mi["cell_data"]["su2:tag"]),
                our_tags(mesh),
                "{what}: markers"
            );
        }
    }
    let shapes: Vec<Vec<CellType>> = meshes
        .iter()
        .map(|m| m.cell_counts().keys().copied().collect())
        .collect();
    assert!(
        shapes.iter().any(|s| s.contains(&CellType::Wedge)),
        "{shapes:?}"
    );
    assert!(
        shapes.iter().any(|s| s.contains(&CellType::Hexahedron)),
        "{shapes:?}"
    );
}

#[test]
fn a_two_zone_file_reads_with_each_zones_points_after_the_last() {
    let registry = Registry::default();
    let mesh = registry
        .read(&root().join("fixtures/two_zones.su2"), None)
        .expect("read");
    assert_eq!(mesh.points().len(), 8);
    assert_eq!(mesh.points()[4], [1.0, 0.0, 0.0]);
    assert_eq!(mesh.points()[6], [2.0, 1.0, 0.0]);
    let sets: Vec<(&str, usize)> = mesh
        .cell_sets()
        .iter()
        .map(|(n, c)| (n.as_str(), c.len()))
        .collect();
    assert_eq!(
        sets,
        [("left", 1), ("right", 1), ("zone_1", 2), ("zone_2", 1)]
    );
    // The quad of zone 2 names zone 2's points: 4..8.
    let quad = mesh
        .cells()
        .iter()
        .find(|b| b.cell_type() == CellType::Quad)
        .expect("a quad");
    assert_eq!(quad.cell(0), [4, 5, 6, 7]);
    let right = mesh
        .cells()
        .iter()
        .filter(|b| b.cell_type() == CellType::Line)
        .flat_map(|b| b.iter().map(|c| c.to_vec()))
        .collect::<Vec<_>>();
    assert_eq!(right, [vec![3, 0], vec![5, 6]]);
}

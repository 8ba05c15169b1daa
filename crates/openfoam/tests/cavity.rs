//! The cavity fixture (blockMesh's ASCII output) read, written in each encoding and
//! read back to the same mesh.

use std::path::Path;

use meshmorph_core::{CellType, Mesh, MeshFormat, WriteOptions};
use meshmorph_openfoam::{OpenFoamFormat, PATCH_TYPE};

fn fixture() -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/openfoam/cavity")
}

fn write_case(mesh: &Mesh, dir: &Path, options: &WriteOptions) {
    let files = OpenFoamFormat
        .write_files(mesh, dir, options)
        .expect("a folder format")
        .expect("written");
    for f in files.files {
        std::fs::create_dir_all(f.output.parent().expect("parent")).expect("folders");
        std::fs::write(&f.output, &f.bytes).expect("write");
    }
}

/// Each cell's sorted nodes, in one list for all cells.
fn sorted_cells(mesh: &Mesh) -> Vec<(CellType, u64, Vec<usize>)> {
    let mut out = Vec::new();
    for b in mesh.cells() {
        for (i, c) in b.iter().enumerate() {
            let mut nodes = c.to_vec();
            nodes.sort_unstable();
            out.push((b.cell_type(), b.ids().map_or(0, |ids| ids[i]), nodes));
        }
    }
    out
}

/// The 3D cells by id, each its type and node set.
fn volume_cells(mesh: &Mesh) -> Vec<(CellType, u64, Vec<usize>)> {
    let mut cells: Vec<_> = sorted_cells(mesh)
        .into_iter()
        .filter(|(t, _, _)| t.dimension() == 3)
        .collect();
    cells.sort();
    cells
}

/// Per cell set, its cells' node sets, sorted.
fn patches(mesh: &Mesh) -> Vec<(String, Vec<Vec<usize>>)> {
    let cells = sorted_cells(mesh);
    mesh.cell_sets()
        .iter()
        .map(|(name, members)| {
            let mut faces: Vec<Vec<usize>> = members.iter().map(|&c| cells[c].2.clone()).collect();
            faces.sort();
            (name.clone(), faces)
        })
        .collect()
}

#[test]
fn the_cavity_reads_with_blockmeshs_counts_and_patches() {
    let mesh = OpenFoamFormat.read_path(&fixture()).expect("read");
    assert_eq!(mesh.points().len(), 882);
    let counts = mesh.cell_counts();
    assert_eq!(counts.get(&CellType::Hexahedron), Some(&400));
    assert_eq!(counts.get(&CellType::Quad), Some(&880));
    let sets: Vec<(&str, usize)> = mesh
        .cell_sets()
        .iter()
        .map(|(n, c)| (n.as_str(), c.len()))
        .collect();
    assert_eq!(
        sets,
        [
            ("fixedWalls", 60),
            ("frontAndBack", 800),
            ("movingWall", 20)
        ]
    );
    // Patch types: wall 1, empty 2 (model::PATCH_TYPES); -1 on the hexahedra.
    let types = mesh.cell_field(PATCH_TYPE).expect("patch types");
    let code = |c: usize| types.values.get_f64(c) as i64;
    assert_eq!(code(0), -1);
    assert_eq!(code(mesh.cell_sets()["movingWall"][0]), 1);
    assert_eq!(code(mesh.cell_sets()["frontAndBack"][0]), 2);
}

#[test]
fn written_in_each_encoding_it_reads_back_the_same() {
    let mesh = OpenFoamFormat.read_path(&fixture()).expect("read");
    let dir = tempfile::tempdir().expect("tmp");
    for (k, (format, compression)) in [("ascii", "off"), ("binary", "off"), ("binary", "on")]
        .into_iter()
        .enumerate()
    {
        let case = dir.path().join(format!("case{k}"));
        let options = WriteOptions::new()
            .with("format", format)
            .with("compression", compression);
        write_case(&mesh, &case, &options);
        let gz = case.join("constant/polyMesh/faces.gz").exists();
        assert_eq!(gz, compression == "on", "{format}: compressed files");
        let again = OpenFoamFormat.read_path(&case).expect("read back");
        assert_eq!(again.points(), mesh.points(), "{format}: points");
        // The same cells (by label), each its node set: the node order follows
        // the faces' order, which OpenFOAM's rules fix differently from blockMesh;
        // each patch the same faces, in the writer's order.
        assert!(
            volume_cells(&again) == volume_cells(&mesh),
            "{format}: cells"
        );
        assert!(patches(&again) == patches(&mesh), "{format}: patches");
    }
}

#[test]
fn a_mesh_without_3d_cells_is_refused_as_a_case() {
    let mesh = OpenFoamFormat.read_path(&fixture()).expect("read");
    let surface = meshmorph_core::surface::boundary_surface(&mesh).expect("surface");
    let err = OpenFoamFormat
        .write_files(&surface, Path::new("x"), &WriteOptions::new())
        .expect("a folder format")
        .expect_err("no 3D cells");
    assert!(err.to_string().contains("3D cells"), "{err}");
}

//! Parallel VTK files (`.pvtu`, `.pvtp`) against VTK's own parallel readers and
//! writers, through pyvista.

use std::path::PathBuf;

use meshmorph_core::{FieldValues, Mesh, WriteOptions};
use meshmorph_io::Registry;
use meshmorph_tests::{entry, floats, ints, oracle, oracle_python, root};
use serde_json::Value;

/// VTK's cells as (type, connectivity), without those flagged as ghosts.
fn vtk_cells(theirs: &Value) -> (Vec<(i64, Vec<i64>)>, Vec<bool>) {
    let types = ints(&theirs["types"]);
    let offsets = ints(&theirs["offsets"]);
    let conn = ints(&theirs["connectivity"]);
    let ghost: Vec<bool> = match theirs["cell_data"].get("vtkGhostType") {
        Some(g) => ints(g).iter().map(|&g| g & 1 == 1).collect(),
        None => vec![false; types.len()],
    };
    let cells = (0..types.len())
        .filter(|&i| !ghost[i])
        .map(|i| {
            let nodes = conn[offsets[i] as usize..offsets[i + 1] as usize].to_vec();
            (types[i], nodes)
        })
        .collect();
    (cells, ghost)
}

fn our_cells(mesh: &Mesh) -> Vec<(i64, Vec<i64>)> {
    mesh.cells()
        .iter()
        .flat_map(|b| {
            b.iter().map(move |c| {
                (
                    b.cell_type().vtk_id() as i64,
                    c.iter().map(|&p| p as i64).collect(),
                )
            })
        })
        .collect()
}

fn values(mesh_fields: &[meshmorph_core::Field], name: &str) -> Vec<f64> {
    let f = mesh_fields
        .iter()
        .find(|f| f.name == name)
        .unwrap_or_else(|| panic!("array {name} read"));
    (0..f.values.len()).map(|i| f.values.get_f64(i)).collect()
}

/// Files VTK's parallel writers make (pieces cut by vtkExtract*Piece, one with a
/// ghost level): we read VTK's points (its pieces carry no ids, so shared points
/// come once per piece, as VTK's readers give them), its cells without the ghost
/// cells, and its arrays.
#[test]
fn parallel_files_vtk_writes_read_like_vtk() {
    let Some(python) = oracle_python() else {
        return;
    };
    let dir = tempfile::tempdir().expect("tempdir");
    let written = oracle(&python, "vtk-pvtu", &[dir.path().to_path_buf()]);
    let paths: Vec<PathBuf> = written
        .as_array()
        .expect("paths")
        .iter()
        .filter_map(Value::as_str)
        .map(PathBuf::from)
        .collect();
    assert_eq!(paths.len(), 3);
    let pv = oracle(&python, "pyvista", &paths);
    let registry = Registry::default();
    for path in &paths {
        let name = path.display().to_string();
        let mesh = registry
            .read(path, None)
            .unwrap_or_else(|e| panic!("{name}: {e}"));
        let theirs = entry(&pv, path);
        meshmorph_tests::assert_points_close(
            &name,
            mesh.points(),
            &floats(&theirs["points"]),
            1e-12,
        );
        let (cells, ghost) = vtk_cells(theirs);
        let ghosts = ghost.iter().filter(|&&g| g).count();
        if name.contains("ghost1") {
            assert!(ghosts > 100, "{name}: VTK wrote ghost cells ({ghosts})");
        }
        assert_eq!(our_cells(&mesh), cells, "{name}: cells, ghosts left out");
        for (key, fields) in [
            ("point_data", mesh.point_data()),
            ("cell_data", mesh.cell_data()),
        ] {
            for (array, want) in theirs[key].as_object().expect("arrays") {
                if array == "vtkGhostType" {
                    continue;
                }
                let mut want = floats(want);
                if key == "cell_data" {
                    let per = want.len() / ghost.len();
                    want = want
                        .chunks(per)
                        .zip(&ghost)
                        .filter(|(_, &g)| !g)
                        .flat_map(|(v, _)| v.to_vec())
                        .collect();
                }
                assert_eq!(values(fields, array), want, "{name}: {array}");
            }
        }
    }
}

/// Cell `i` of `mesh` as global point indices, through the piece's
/// GlobalPointIds (VTK's reading of our index appends the pieces).
fn global_cell(theirs: &Value, i: usize, global_points: &[i64]) -> Vec<i64> {
    let offsets = ints(&theirs["offsets"]);
    let conn = ints(&theirs["connectivity"]);
    conn[offsets[i] as usize..offsets[i + 1] as usize]
        .iter()
        .map(|&p| global_points[p as usize])
        .collect()
}

/// What we write, VTK's parallel reader reads: a gmsh mesh and the tests' mesh of
/// mixed cell types in 1, 3 and 4 pieces. Every point VTK reads is the point its
/// GlobalPointIds names, every cell the cell its GlobalCellIds names, each cell
/// once, and every declared array is there.
#[test]
fn parallel_files_we_write_read_in_vtk() {
    let Some(python) = oracle_python() else {
        return;
    };
    let dir = tempfile::tempdir().expect("tempdir");
    let registry = Registry::default();
    let gmsh = root().join("examples/hole3d/block_with_cavity.msh");
    let mut inputs: Vec<(String, Mesh)> = vec![(
        "gmsh".into(),
        registry.read(&gmsh, None).expect("the gmsh example"),
    )];
    let mixed = meshmorph_tests::sample_meshes()
        .into_iter()
        .find(|(n, _)| n == "mixed")
        .expect("the mixed sample");
    inputs.push(mixed);
    let mut paths = Vec::new();
    let mut originals = Vec::new();
    for (name, mesh) in &inputs {
        for pieces in [1usize, 3, 4] {
            if pieces > mesh.cell_count() {
                continue;
            }
            let path = dir.path().join(format!("{name}_{pieces}.pvtu"));
            let options = WriteOptions::new().with("pieces", pieces.to_string());
            registry
                .write(mesh, &path, None, &options)
                .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
            assert_eq!(
                std::fs::read_dir(dir.path().join(format!("{name}_{pieces}")))
                    .expect("the pieces' folder")
                    .count(),
                pieces
            );
            paths.push(path);
            originals.push(mesh);
        }
    }
    let pv = oracle(&python, "pyvista", &paths);
    for (path, mesh) in paths.iter().zip(originals) {
        let name = path.display().to_string();
        let theirs = entry(&pv, path);
        let gp: Vec<i64> = floats(&theirs["point_data"]["GlobalPointIds"])
            .iter()
            .map(|&g| g as i64)
            .collect();
        let pts = floats(&theirs["points"]);
        assert_eq!(pts.len(), 3 * gp.len(), "{name}");
        for (k, &g) in gp.iter().enumerate() {
            let want = mesh.points()[g as usize];
            for d in 0..3 {
                assert_eq!(pts[3 * k + d], want[d], "{name}: point {k} (global {g})");
            }
        }
        let gc: Vec<i64> = floats(&theirs["cell_data"]["GlobalCellIds"])
            .iter()
            .map(|&g| g as i64)
            .collect();
        let mut seen = vec![false; mesh.cell_count()];
        let ours = our_cells(mesh);
        let types = ints(&theirs["types"]);
        for (i, &g) in gc.iter().enumerate() {
            assert!(
                !std::mem::replace(&mut seen[g as usize], true),
                "{name}: cell {g} twice"
            );
            let (t, nodes) = &ours[g as usize];
            assert_eq!(types[i], *t, "{name}: cell {i} type");
            assert_eq!(
                &global_cell(theirs, i, &gp),
                nodes,
                "{name}: cell {i} (global {g})"
            );
        }
        assert!(seen.iter().all(|&s| s), "{name}: every cell read");
        // Ids as arrays, in every piece (VTK reads only what the index declares).
        if let Some(ids) = mesh.point_ids() {
            let got = floats(&theirs["point_data"]["node_id"]);
            for (k, &g) in gp.iter().enumerate() {
                assert_eq!(got[k] as u64, ids[g as usize], "{name}: node_id {k}");
            }
        }
        if mesh.element_ids().is_some() {
            assert!(
                theirs["cell_data"].get("element_id").is_some(),
                "{name}: element_id"
            );
        }
        for f in mesh.cell_data() {
            let got = floats(&theirs["cell_data"][f.name.as_str()]);
            if let FieldValues::I64(v) = &f.values {
                for (i, &g) in gc.iter().enumerate() {
                    assert_eq!(
                        got[i] as i64, v[g as usize],
                        "{name}: {} of cell {i}",
                        f.name
                    );
                }
            }
        }
        // And back: our reading of what we wrote is the mesh as one .vtu holds it
        // (blocks as runs of one type).
        let back = registry.read(path, None).expect("read back");
        let whole = path.with_extension("vtu");
        registry
            .write(mesh, &whole, None, &WriteOptions::new())
            .expect("write .vtu");
        let want = registry.read(&whole, None).expect("read .vtu");
        assert!(back == want, "{name}: read back equal to the .vtu");
    }
}

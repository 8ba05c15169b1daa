//! vtkCGNSReader and the CGNS library's `cgnscheck` as the oracles for CGNS (with
//! the `cgns` feature; scripts/test.sh builds it and sets `MESHMORPH_REQUIRE_CGNS`):
//! gmsh's CGNS files (tetrahedra, hexahedra, prisms) read with VTK's points and,
//! cell by cell, VTK's nodes; the files we write from them pass `cgnscheck` without
//! an error, VTK reads their cells and boundary patches, and we read them back the
//! same.

use std::path::PathBuf;
use std::process::Command;

use meshmorph_io::Registry;
use meshmorph_tests::*;

fn have_cgns(registry: &Registry) -> bool {
    let built = registry.by_name("cgns").is_ok();
    let checker = Command::new("cgnscheck").output().is_ok();
    if !(built && checker) {
        assert!(
            std::env::var_os("MESHMORPH_REQUIRE_CGNS").is_none(),
            "CGNS support: the cgns feature built {built}, cgnscheck found {checker}"
        );
        eprintln!("skipped: no CGNS (build with --features meshmorph/cgns; Debian's cgns-convert)");
    }
    built && checker
}

#[test]
fn gmsh_files_read_as_vtk_reads_them_and_ours_pass_cgnscheck() {
    let registry = Registry::default();
    if !have_cgns(&registry) {
        return;
    }
    let Some(python) = oracle_python() else {
        return;
    };
    let dir = tempfile::tempdir().expect("tmp");
    let files: Vec<PathBuf> =
        serde_json::from_value(oracle(&python, "gmsh-cgns", &[dir.path().join("gmsh")]))
            .expect("paths");
    assert_eq!(files.len(), 3);
    let vtk = oracle(&python, "cgns-vtk", &files);
    let mut written = Vec::new();
    for file in &files {
        let what = file.display().to_string();
        let mesh = registry.read(file, None).expect("read gmsh's file");
        let v = entry(&vtk, file);
        assert_points_close(&what, mesh.points(), &floats(&v["points"]), 1e-12);
        // VTK's interior: the 3D cells, in the file's order.
        let types = ints(&v["types"]);
        let offsets = ints(&v["offsets"]);
        let conn = ints(&v["connectivity"]);
        let mut k = 0;
        for b in mesh
            .cells()
            .iter()
            .filter(|b| b.cell_type().dimension() == 3)
        {
            for cell in b.iter() {
                assert_eq!(
                    types[k],
                    b.cell_type().vtk_id() as i64,
                    "{what}: cell {k}'s type"
                );
                let theirs = &conn[offsets[k] as usize..offsets[k + 1] as usize];
                let ours: Vec<i64> = cell.iter().map(|&p| p as i64).collect();
                assert_eq!(ours, theirs, "{what}: cell {k}");
                k += 1;
            }
        }
        assert_eq!(k, types.len(), "{what}: interior cells");
        let ours = dir.path().join(format!(
            "ours_{}",
            file.file_name().expect("name").to_string_lossy()
        ));
        registry
            .write(&mesh, &ours, None, &Default::default())
            .expect("write");
        let check = Command::new("cgnscheck")
            .arg(&ours)
            .output()
            .expect("cgnscheck");
        let report = String::from_utf8_lossy(&check.stdout).into_owned()
            + &String::from_utf8_lossy(&check.stderr);
        assert!(
            check.status.success(),
            "cgnscheck {}: {report}",
            ours.display()
        );
        assert!(
            !report.to_ascii_uppercase().contains("ERROR"),
            "cgnscheck {}: {report}",
            ours.display()
        );
        let again = registry.read(&ours, None).expect("read ours back");
        assert_eq!(again.points(), mesh.points(), "{what}: points back");
        assert_eq!(
            again.cell_counts(),
            mesh.cell_counts(),
            "{what}: cells back"
        );
        written.push((ours, mesh));
    }
    let paths: Vec<PathBuf> = written.iter().map(|(p, _)| p.clone()).collect();
    let vtk = oracle(&python, "cgns-vtk", &paths);
    for (path, mesh) in &written {
        let v = entry(&vtk, path);
        let interior = mesh
            .cells()
            .iter()
            .filter(|b| b.cell_type().dimension() == 3)
            .map(|b| b.len())
            .sum::<usize>();
        assert_eq!(
            ints(&v["types"]).len(),
            interior,
            "{}: VTK's interior",
            path.display()
        );
        for (name, count) in v["patches"].as_object().expect("patches") {
            let ours = mesh.cell_sets().get(name).map_or(0, Vec::len);
            assert_eq!(
                Some(ours as u64),
                count.as_u64(),
                "{}: patch {name}",
                path.display()
            );
        }
    }
}

#[test]
fn a_cut_or_foreign_hdf5_file_is_an_error_naming_it() {
    let registry = Registry::default();
    if !have_cgns(&registry) {
        return;
    }
    let dir = tempfile::tempdir().expect("tmp");
    let whole = dir.path().join("whole.cgns");
    registry
        .write(&hexes_and_pyramids(), &whole, None, &Default::default())
        .expect("write");
    let bytes = std::fs::read(&whole).expect("read");
    let cut = dir.path().join("cut.cgns");
    std::fs::write(&cut, &bytes[..bytes.len() / 2]).expect("cut");
    let e = registry.read(&cut, None).expect_err("a cut file");
    assert!(e.to_string().contains("cut.cgns"), "{e}");
    let again = registry.read(&whole, None).expect("the whole file");
    assert_eq!(again.cell_counts(), hexes_and_pyramids().cell_counts());
}

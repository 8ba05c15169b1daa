//! OpenFOAM's own tools as the oracle for polyMesh cases (Debian's `openfoam`,
//! installed by scripts/test.sh):
//! - real inputs: `blockMesh` on tutorials' `blockMeshDict`s (hexahedra; the
//!   movingCone's collapsed blocks give prisms) in ASCII, binary, and ASCII
//!   gzip; `polyDualMesh` of the cavity (polyhedra, zones); `gmshToFoam` of gmsh's
//!   tetrahedra and prisms;
//! - what we read agrees with `checkMesh` (points, faces, internal faces, cells by
//!   shape, total volume) and with vtkOpenFOAMReader through pyvista (points, each
//!   cell's nodes and volume, each patch's faces);
//! - `checkMesh` finds no error in any case we write (ASCII and binary, from each
//!   of those cases and from gmsh's and our own meshes of every cell shape), with
//!   the counts and volume we wrote.
//!
//! The in-place morph of a case is cli/tests/in_place.rs's.

use std::path::{Path, PathBuf};
use std::process::Command;

use meshmorph_core::{CellType, Mesh, WriteOptions};
use meshmorph_io::Registry;
use meshmorph_tests::*;

const EXAMPLES: &str = "/usr/share/doc/openfoam-examples/examples";

/// Whether OpenFOAM's tools are here; without them the tests skip, unless
/// `MESHMORPH_REQUIRE_OPENFOAM` is set (scripts/test.sh sets it once it has
/// installed them), when they fail.
fn have_openfoam() -> bool {
    let found = Command::new("blockMesh")
        .arg("-help")
        .env("WM_PROJECT_DIR", "/usr/share/openfoam")
        .output()
        .is_ok_and(|o| o.status.success());
    if !found {
        assert!(
            std::env::var_os("MESHMORPH_REQUIRE_OPENFOAM").is_none(),
            "OpenFOAM's blockMesh is not on the PATH"
        );
        eprintln!("skipped: no OpenFOAM (Debian's openfoam; scripts/test.sh installs it)");
    }
    found
}

/// Run an OpenFOAM tool on `case`; its output.
fn foam(tool: &str, case: &Path, args: &[&str]) -> String {
    // Some tools (polyDualMesh) leave files in the working folder: the case's.
    let out = Command::new(tool)
        .args(args)
        .arg("-case")
        .arg(case)
        .current_dir(case)
        .env("WM_PROJECT_DIR", "/usr/share/openfoam")
        .output()
        .unwrap_or_else(|e| panic!("run {tool}: {e}"));
    let text = String::from_utf8_lossy(&out.stdout).into_owned();
    assert!(
        out.status.success(),
        "{tool} on {} failed:\n{text}\n{}",
        case.display(),
        String::from_utf8_lossy(&out.stderr)
    );
    text
}

/// What `checkMesh` says of a case.
#[derive(Debug, Default, PartialEq)]
struct Checked {
    points: usize,
    faces: usize,
    internal_faces: usize,
    cells: usize,
    hexahedra: usize,
    prisms: usize,
    pyramids: usize,
    tetrahedra: usize,
    polyhedra: usize,
    volume: f64,
    ok: bool,
}

fn check_mesh(case: &Path) -> Checked {
    let text = foam("checkMesh", case, &[]);
    let mut c = Checked {
        ok: text.lines().any(|l| l.trim() == "Mesh OK."),
        ..Checked::default()
    };
    for line in text.lines() {
        let l = line.trim();
        let count = |key: &str| -> Option<usize> { l.strip_prefix(key)?.trim().parse().ok() };
        if let Some(n) = count("points:") {
            c.points = n;
        } else if let Some(n) = count("faces:") {
            c.faces = n;
        } else if let Some(n) = count("internal faces:") {
            c.internal_faces = n;
        } else if let Some(n) = count("cells:") {
            c.cells = n;
        } else if let Some(n) = count("hexahedra:") {
            c.hexahedra = n;
        } else if let Some(n) = count("prisms:") {
            c.prisms = n;
        } else if let Some(n) = count("pyramids:") {
            c.pyramids = n;
        } else if let Some(n) = count("tetrahedra:") {
            c.tetrahedra = n;
        } else if let Some(n) = count("polyhedra:") {
            c.polyhedra = n;
        }
        if let Some(rest) = l.split("Total volume = ").nth(1) {
            c.volume = rest
                .split_whitespace()
                .next()
                .and_then(|v| v.trim_end_matches('.').parse().ok())
                .unwrap_or(f64::NAN);
        }
    }
    assert!(
        c.ok,
        "checkMesh finds errors in {}:\n{text}",
        case.display()
    );
    c
}

/// Each cell's volume: VTK's measure, and for a polyhedron (which VTK's quality
/// filter does not measure) the divergence theorem over its faces, each fanned
/// into triangles about its centroid.
fn cell_volumes(mesh: &Mesh) -> Vec<f64> {
    let mut v = meshmorph_quality::cell_values(mesh, "volume").expect("volume");
    let p = mesh.points();
    let mut k = 0;
    for b in mesh.cells() {
        for i in 0..b.len() {
            if let Some(faces) = b.faces() {
                let mut sum = 0.0;
                for f in faces.cell_faces(i) {
                    let n = f.len() as f64;
                    let c = f.iter().fold([0.0; 3], |a, &q| {
                        [a[0] + p[q][0] / n, a[1] + p[q][1] / n, a[2] + p[q][2] / n]
                    });
                    for j in 0..f.len() {
                        let (a, b) = (p[f[j]], p[f[(j + 1) % f.len()]]);
                        // Six times the signed volume of the tetrahedron (0, c, a, b).
                        sum += c[0] * (a[1] * b[2] - a[2] * b[1])
                            - c[1] * (a[0] * b[2] - a[2] * b[0])
                            + c[2] * (a[0] * b[1] - a[1] * b[0]);
                    }
                }
                v[k] = sum / 6.0;
            }
            k += 1;
        }
    }
    v
}

/// What our mesh says, in checkMesh's terms.
fn ours(mesh: &Mesh) -> Checked {
    let counts = mesh.cell_counts();
    let n = |t: CellType| counts.get(&t).copied().unwrap_or(0);
    let volumes = cell_volumes(mesh);
    let mut volume = 0.0;
    let mut cells = 0;
    let mut k = 0;
    for b in mesh.cells() {
        for _ in 0..b.len() {
            if b.cell_type().dimension() == 3 {
                volume += volumes[k];
                cells += 1;
            }
            k += 1;
        }
    }
    Checked {
        points: mesh.points().len(),
        cells,
        hexahedra: n(CellType::Hexahedron),
        prisms: n(CellType::Wedge),
        pyramids: n(CellType::Pyramid),
        tetrahedra: n(CellType::Tetra),
        polyhedra: n(CellType::Polyhedron),
        volume,
        ok: true,
        ..Checked::default()
    }
}

/// The counts and volume agree (checkMesh prints six digits).
fn assert_agree(what: &str, mesh: &Mesh, checked: &Checked) {
    let o = ours(mesh);
    let shapes = |c: &Checked| {
        (
            c.points,
            c.cells,
            c.hexahedra,
            c.prisms,
            c.pyramids,
            c.tetrahedra,
            c.polyhedra,
        )
    };
    assert_eq!(shapes(&o), shapes(checked), "{what}: points, cells, shapes");
    assert!(
        (o.volume - checked.volume).abs() <= 1e-5 * checked.volume,
        "{what}: total volume {} against checkMesh's {}",
        o.volume,
        checked.volume
    );
}

/// A tutorial's mesh made by blockMesh in `dir/name`, written as `format` (and
/// gzip-compressed with `compress`).
fn tutorial(tutorial: &str, dir: &Path, name: &str, format: &str, compress: bool) -> PathBuf {
    let case = dir.join(name);
    std::fs::create_dir_all(&case).expect("case folder");
    let status = Command::new("cp")
        .arg("-r")
        .arg(Path::new(EXAMPLES).join(tutorial).join("system"))
        .arg(&case)
        .status()
        .expect("cp");
    assert!(status.success());
    let control = case.join("system/controlDict");
    let text = std::fs::read_to_string(&control).expect("controlDict");
    let mut edited: String = text
        .lines()
        .filter(|l| {
            let t = l.trim_start();
            !t.starts_with("writeFormat") && !t.starts_with("writeCompression")
        })
        .map(|l| format!("{l}\n"))
        .collect();
    edited.push_str(&format!(
        "writeFormat {format};\nwriteCompression {};\n",
        if compress { "on" } else { "off" }
    ));
    std::fs::write(&control, edited).expect("controlDict");
    foam("blockMesh", &case, &[]);
    let points = if compress { "points.gz" } else { "points" };
    assert!(
        case.join("constant/polyMesh").join(points).exists(),
        "blockMesh wrote no {points}"
    );
    case
}

/// Compare with vtkOpenFOAMReader: points, each cell's nodes (as sets) and
/// volume, by cell label; each patch's face count.
fn assert_matches_vtk(what: &str, case: &Path, mesh: &Mesh, python: &Path) {
    let foam_file = case.join("case.foam");
    std::fs::write(&foam_file, b"").expect(".foam file");
    let all = oracle(python, "openfoam", std::slice::from_ref(&foam_file));
    let v = entry(&all, &foam_file);
    // VTK's reader gives 32-bit points.
    assert_points_close(what, mesh.points(), &floats(&v["points"]), 1e-6);
    let types = ints(&v["types"]);
    let offsets = ints(&v["offsets"]);
    let conn = ints(&v["connectivity"]);
    let volumes = floats(&v["volumes"]);
    let ours_volume = cell_volumes(mesh);
    let mut k = 0;
    let mut seen = 0;
    for b in mesh.cells() {
        for (i, cell) in b.iter().enumerate() {
            if b.cell_type().dimension() == 3 {
                let label = (b.ids().expect("cell ids")[i] - 1) as usize;
                assert_eq!(
                    types[label],
                    b.cell_type().vtk_id() as i64,
                    "{what}: cell {label}'s type"
                );
                let mut theirs =
                    conn[offsets[label] as usize..offsets[label + 1] as usize].to_vec();
                let mut mine: Vec<i64> = cell.iter().map(|&p| p as i64).collect();
                theirs.sort_unstable();
                mine.sort_unstable();
                assert_eq!(mine, theirs, "{what}: cell {label}'s nodes");
                assert!(
                    ours_volume[k] > 0.0,
                    "{what}: cell {label} has volume {}",
                    ours_volume[k]
                );
                // VTK holds 32-bit points: a thin cell's volume carries their
                // rounding. Its OpenFOAM reader gives prisms the opposite turn of
                // VTK's own wedge (its quality filter finds them negative; ours,
                // and gmsh's, positive): compared by size.
                let theirs = match b.cell_type() {
                    CellType::Wedge => volumes[label].abs(),
                    _ => volumes[label],
                };
                let tol = 1e-3 * theirs.abs().max(1e-300);
                assert!(
                    (ours_volume[k] - theirs).abs() <= tol,
                    "{what}: cell {label}'s volume {} against VTK's {}",
                    ours_volume[k],
                    volumes[label]
                );
                seen += 1;
            }
            k += 1;
        }
    }
    assert_eq!(seen, types.len(), "{what}: cell count");
    for (name, count) in v["patches"].as_object().expect("patches") {
        let set = mesh.cell_sets().get(name).map_or(0, Vec::len);
        assert_eq!(
            Some(set as u64),
            count.as_u64(),
            "{what}: patch {name}'s faces"
        );
    }
}

/// Write `mesh` as a new case in `dir/name` (system/ copied from `like` so that
/// checkMesh runs), and check it.
fn write_and_check(
    registry: &Registry,
    mesh: &Mesh,
    dir: &Path,
    name: &str,
    like: &Path,
    format: &str,
) -> Checked {
    let case = dir.join(name);
    std::fs::create_dir_all(&case).expect("case");
    let status = Command::new("cp")
        .arg("-r")
        .arg(like.join("system"))
        .arg(&case)
        .status()
        .expect("cp");
    assert!(status.success());
    registry
        .write(
            mesh,
            &case,
            Some("openfoam"),
            &WriteOptions::new().with("format", format),
        )
        .unwrap_or_else(|e| panic!("write {name}: {e}"));
    let checked = check_mesh(&case);
    assert_agree(&format!("{name} as checkMesh reads it"), mesh, &checked);
    checked
}

#[test]
fn blockmesh_tutorials_read_as_checkmesh_and_vtk_read_them_and_write_back_clean() {
    if !have_openfoam() {
        return;
    }
    let Some(python) = oracle_python() else {
        return;
    };
    let registry = Registry::default();
    let dir = tempfile::tempdir().expect("tmp");
    for (tutorial_path, shapes) in [
        ("incompressible/icoFoam/cavity/cavity", "hexahedra"),
        ("incompressible/simpleFoam/pitzDaily", "hexahedra"),
        (
            "compressible/rhoCentralDyMFoam/movingCone",
            "hexahedra and prisms",
        ),
    ] {
        // OpenFOAM compresses ASCII files only.
        for (format, compress) in [("ascii", false), ("binary", false), ("ascii", true)] {
            let name = format!(
                "{}_{format}{}",
                tutorial_path.rsplit('/').next().unwrap_or("case"),
                if compress { "_gz" } else { "" }
            );
            let case = tutorial(tutorial_path, dir.path(), &name, format, compress);
            let what = format!("{name} ({shapes})");
            let checked = check_mesh(&case);
            let mesh = registry
                .read(&case, None)
                .unwrap_or_else(|e| panic!("{what}: {e}"));
            assert_agree(&what, &mesh, &checked);
            assert_matches_vtk(&what, &case, &mesh, &python);
            for out_format in ["ascii", "binary"] {
                let again = write_and_check(
                    &registry,
                    &mesh,
                    dir.path(),
                    &format!("{name}_written_{out_format}"),
                    &case,
                    out_format,
                );
                assert_eq!(
                    (again.faces, again.internal_faces),
                    (checked.faces, checked.internal_faces),
                    "{what} written as {out_format}: faces"
                );
            }
        }
    }
}

#[test]
fn polyhedra_of_polydualmesh_read_and_write_back() {
    if !have_openfoam() {
        return;
    }
    let Some(python) = oracle_python() else {
        return;
    };
    let registry = Registry::default();
    let dir = tempfile::tempdir().expect("tmp");
    let case = tutorial(
        "incompressible/icoFoam/cavity/cavity",
        dir.path(),
        "dual",
        "ascii",
        false,
    );
    foam("polyDualMesh", &case, &["60", "-overwrite"]);
    let checked = check_mesh(&case);
    assert!(
        checked.polyhedra > 0,
        "polyDualMesh made no polyhedra: {checked:?}"
    );
    let mesh = registry.read(&case, None).expect("read the dual mesh");
    assert_agree("the cavity's dual", &mesh, &checked);
    assert_matches_vtk("the cavity's dual", &case, &mesh, &python);
    let again = write_and_check(
        &registry,
        &mesh,
        dir.path(),
        "dual_written",
        &case,
        "binary",
    );
    assert_eq!(again.faces, checked.faces, "the dual written back: faces");
}

#[test]
fn gmsh_meshes_of_every_shape_read_through_gmshtofoam_and_write_clean() {
    if !have_openfoam() {
        return;
    }
    let Some(python) = oracle_python() else {
        return;
    };
    let registry = Registry::default();
    let dir = tempfile::tempdir().expect("tmp");
    let msh = dir.path().join("msh");
    let files: Vec<PathBuf> =
        serde_json::from_value(oracle(&python, "gmsh-msh", &[msh])).expect("paths");
    let like = tutorial(
        "incompressible/icoFoam/cavity/cavity",
        dir.path(),
        "like",
        "ascii",
        false,
    );
    for shape in ["tet1", "hex1", "wedge1"] {
        let file = files
            .iter()
            .find(|p| {
                p.file_name()
                    .is_some_and(|n| n == format!("{shape}_v2.2_ascii.msh").as_str())
            })
            .expect("a gmsh file");
        // OpenFOAM's own converter makes the case; we read it as checkMesh does.
        let case = dir.path().join(format!("{shape}_gmshToFoam"));
        std::fs::create_dir_all(&case).expect("case");
        assert!(Command::new("cp")
            .arg("-r")
            .arg(like.join("system"))
            .arg(&case)
            .status()
            .expect("cp")
            .success());
        foam("gmshToFoam", &case, &[file.to_str().expect("path")]);
        let checked = check_mesh(&case);
        let read = registry.read(&case, None).expect("read gmshToFoam's case");
        assert_agree(&format!("{shape} by gmshToFoam"), &read, &checked);
        assert_matches_vtk(&format!("{shape} by gmshToFoam"), &case, &read, &python);
        // And ours, from gmsh's file.
        let mesh = registry.read(file, None).expect("read the gmsh file");
        write_and_check(
            &registry,
            &mesh,
            dir.path(),
            &format!("{shape}_ours"),
            &like,
            "ascii",
        );
    }
    // Pyramids, which gmsh's meshes above lack: a block of hexahedra with one
    // split into six pyramids.
    write_and_check(
        &registry,
        &hexes_and_pyramids(),
        dir.path(),
        "pyramids",
        &like,
        "binary",
    );
}

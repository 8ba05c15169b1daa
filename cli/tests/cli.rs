//! End-to-end tests of the `meshmorph` binary: exit codes, located errors, no
//! output left behind on failure, `info --json`, standard input and output.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_meshmorph"))
}

fn fixtures() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../fixtures")
}

#[test]
fn every_bad_fixture_fails_with_a_located_error_and_leaves_no_output() {
    let dir = tempfile::tempdir().expect("tempdir");
    let mut count = 0;
    for entry in std::fs::read_dir(fixtures().join("bad")).expect("fixtures/bad") {
        let path = entry.expect("entry").path();
        // Folders of bad cases (OpenFOAM) have their own test (openfoam.rs).
        if path.extension().is_some_and(|e| e == "md") || path.is_dir() {
            continue;
        }
        count += 1;
        let name = path
            .file_name()
            .expect("name")
            .to_string_lossy()
            .to_string();
        for ext in ["vtu", "bdf"] {
            let out = dir.path().join(format!("{name}.{ext}"));
            let result = bin()
                .arg("convert")
                .arg(&path)
                .arg(&out)
                .output()
                .expect("run");
            let stderr = String::from_utf8_lossy(&result.stderr);
            assert_eq!(
                result.status.code(),
                Some(2),
                "{name}: exit code; stderr: {stderr}"
            );
            assert!(
                stderr.contains(&name),
                "{name}: the error names the file: {stderr}"
            );
            // Located: `file:LINE:` or a byte offset.
            let located = stderr.split(&name).nth(1).is_some_and(|rest| {
                rest.starts_with(':')
                    && rest[1..].chars().next().is_some_and(|c| c.is_ascii_digit())
            }) || stderr.contains("byte ");
            assert!(
                located,
                "{name}: the error gives a line or byte offset: {stderr}"
            );
            assert!(!out.exists(), "{name}: no output file may be left");
        }
        let leftovers: Vec<_> = std::fs::read_dir(dir.path()).expect("dir").collect();
        assert!(
            leftovers.is_empty(),
            "{name}: temporary files left: {leftovers:?}"
        );
    }
    assert!(count >= 17, "{count} bad fixtures");
}

#[test]
fn the_errors_the_issue_names_read_as_promised() {
    let out = bin()
        .arg("info")
        .arg(fixtures().join("bad/bad_integer.bdf"))
        .output()
        .expect("run");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr
            .contains("bad_integer.bdf:4: CHEXA 1034: field 5: expected an integer, found \"1.5\""),
        "{stderr}"
    );
    assert_eq!(out.status.code(), Some(2));
}

#[test]
fn info_json_describes_the_bracket() {
    let out = bin()
        .args(["info", "--json"])
        .arg(fixtures().join("bracket.bdf"))
        .output()
        .expect("run");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("json");
    assert_eq!(v["points"], 14);
    assert_eq!(v["dimension"], 3);
    for (t, n) in [
        ("hexahedron", 1),
        ("wedge", 1),
        ("tetra", 1),
        ("quad", 1),
        ("triangle", 1),
        ("line", 1),
    ] {
        assert_eq!(v["cells"][t], n, "{t}");
    }
    // GRID 13 sits at r = 1, theta = 90 deg, z = 2 in CORD2C 5: y = 1, z = 2 in basic.
    assert_eq!(v["bounds"][1][2], 2.0);
    assert_eq!(v["bounds"][0][0], 0.0);
    assert_eq!(v["bounds"][1][0], 2.0);
    assert_eq!(
        v["sets"]["point"]["spc_1"], 5,
        "SPC1 1 THRU 4 and SPC 1 on grid 9"
    );
    assert_eq!(v["unsupported_cards"]["PLOAD4"], 1);
}

#[test]
fn convert_through_stdin_and_stdout_keeps_ids() {
    let deck = std::fs::read(fixtures().join("bracket.bdf")).expect("deck");
    let mut child = bin()
        .args([
            "convert",
            "-",
            "-",
            "--from",
            "nastran",
            "--to",
            "vtu",
            "-O",
            "encoding=ascii",
        ])
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .spawn()
        .expect("spawn");
    {
        use std::io::Write;
        child
            .stdin
            .take()
            .expect("stdin")
            .write_all(&deck)
            .expect("write");
    }
    let out = child.wait_with_output().expect("wait");
    assert!(out.status.success());
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.contains("Name=\"node_id\""),
        "node ids travel as point data"
    );
    assert!(
        text.contains("1 2 3 10 11 20"),
        "element ids in file order: {text}"
    );
}

#[test]
fn unknown_write_option_and_format_are_usage_errors() {
    let dir = tempfile::tempdir().expect("tempdir");
    let out = dir.path().join("x.bdf");
    let r = bin()
        .arg("convert")
        .arg(fixtures().join("bracket.bdf"))
        .arg(&out)
        .args(["-O", "colour=blue"])
        .output()
        .expect("run");
    assert_eq!(r.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&r.stderr).contains("it takes: field, deck"));
    assert!(!out.exists());
    let r = bin()
        .arg("convert")
        .arg(fixtures().join("bracket.bdf"))
        .arg(dir.path().join("x.unknown"))
        .output()
        .expect("run");
    assert_eq!(r.status.code(), Some(2));
    let r = bin()
        .args(["convert", "--frobnicate"])
        .output()
        .expect("run");
    assert_eq!(r.status.code(), Some(2), "clap usage errors exit 2");
}

/// Nastran -> VTU -> Nastran keeps every id and PID, and each element's card: CBAR
/// 20 comes back as CBAR 20, with its orientation vector (the `nastran:card` and
/// `nastran:orientation` cell arrays).
#[test]
fn nastran_to_vtu_to_nastran_keeps_every_id() {
    let dir = tempfile::tempdir().expect("tempdir");
    let vtu = dir.path().join("b.vtu");
    let back = dir.path().join("b.bdf");
    assert!(bin()
        .arg("convert")
        .arg(fixtures().join("bracket.bdf"))
        .arg(&vtu)
        .status()
        .expect("run")
        .success());
    assert!(bin()
        .arg("convert")
        .arg(&vtu)
        .arg(&back)
        .args(["-O", "field=large"])
        .status()
        .expect("run")
        .success());
    let text = std::fs::read_to_string(&back).expect("deck");
    for card in [
        "GRID*                 13",
        "CHEXA*                 1               1",
        "CBAR*                 20               3",
        "CQUAD4*               10               2",
    ] {
        assert!(text.contains(card), "{card:?} in\n{text}");
    }
}

/// Batch conversion of a folder with a broken deck in a subfolder: the good files are
/// converted (structure kept, read back with their counts), the bad one is listed
/// with its located error, the exit code is 1, and nothing is overwritten without
/// --force.
#[test]
fn batch_converts_a_folder_past_a_broken_file() {
    let dir = tempfile::tempdir().expect("tempdir");
    let input = dir.path().join("in");
    std::fs::create_dir_all(input.join("sub")).expect("mkdir");
    std::fs::copy(fixtures().join("bracket.bdf"), input.join("bracket.bdf")).expect("copy");
    std::fs::copy(fixtures().join("coords.bdf"), input.join("sub/coords.bdf")).expect("copy");
    std::fs::copy(
        fixtures().join("bad/missing_node.bdf"),
        input.join("sub/broken.bdf"),
    )
    .expect("copy");
    std::fs::write(input.join("notes.txt"), "not a mesh").expect("write");
    let out = dir.path().join("out");
    let run = |extra: &[&str]| {
        bin()
            .args(["convert", "--batch"])
            .arg(&input)
            .args(["--recursive", "--to", "vtu", "--out-dir"])
            .arg(&out)
            .args(["--json", "--jobs", "2"])
            .args(extra)
            .output()
            .expect("run")
    };
    let first = run(&[]);
    assert_eq!(
        first.status.code(),
        Some(2),
        "a file that cannot be read makes exit code 2, as in audit"
    );
    let summary: serde_json::Value = serde_json::from_slice(&first.stdout).expect("json");
    assert_eq!(summary["converted"].as_array().map(Vec::len), Some(2));
    let failed = summary["failed"].as_array().expect("failed");
    assert_eq!(failed.len(), 1);
    assert!(
        failed[0]["error"]
            .as_str()
            .is_some_and(|e| e.contains("broken.bdf:6: CQUAD4 1")),
        "{failed:?}"
    );
    assert!(out.join("bracket.vtu").exists() && out.join("sub/coords.vtu").exists());
    assert!(!out.join("sub/broken.vtu").exists());
    let info = bin()
        .args(["info", "--json"])
        .arg(out.join("sub/coords.vtu"))
        .output()
        .expect("info");
    let v: serde_json::Value = serde_json::from_slice(&info.stdout).expect("json");
    assert_eq!(v["points"], 10);
    assert_eq!(v["cells"]["tetra"], 2);

    // A re-run skips the outputs that exist (and says how many); only the broken
    // file fails again.
    let again = run(&[]);
    let summary: serde_json::Value = serde_json::from_slice(&again.stdout).expect("json");
    assert_eq!(
        summary["converted"].as_array().map(Vec::len),
        Some(0),
        "existing outputs are kept"
    );
    assert_eq!(summary["skipped"].as_array().map(Vec::len), Some(2));
    assert_eq!(summary["failed"].as_array().map(Vec::len), Some(1));
    assert_eq!(again.status.code(), Some(2));
    let forced = run(&["--force"]);
    let summary: serde_json::Value = serde_json::from_slice(&forced.stdout).expect("json");
    assert_eq!(summary["converted"].as_array().map(Vec::len), Some(2));
    assert_eq!(forced.status.code(), Some(2), "the broken file still fails");
    // Without the broken file, a re-run is all skipped and exit 0.
    std::fs::remove_file(input.join("sub/broken.bdf")).expect("remove");
    let clean = run(&[]);
    assert_eq!(clean.status.code(), Some(0));
    let summary: serde_json::Value = serde_json::from_slice(&clean.stdout).expect("json");
    assert_eq!(summary["skipped"].as_array().map(Vec::len), Some(2));
}

fn info_json(args: &[&str], input: &Path) -> serde_json::Value {
    let out = bin()
        .arg("info")
        .arg(input)
        .arg("--json")
        .args(args)
        .output()
        .expect("run");
    assert!(
        out.status.success(),
        "info {args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("json")
}

#[test]
fn read_options_triangulate_obj_and_merge_stl_within_a_tolerance() {
    let dir = tempfile::tempdir().expect("tempdir");
    let obj = dir.path().join("faces.obj");
    std::fs::write(
        &obj,
        "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 2 0 0\nv 2.5 0.5 0\nv 2 1 0\nf 1 2 3 4\nf 2 5 6 7 3\n",
    )
    .expect("obj");
    let kept = info_json(&[], &obj);
    assert_eq!(kept["cells"]["quad"], 1);
    assert_eq!(kept["cells"]["polygon"], 1);
    let split = info_json(&["-I", "triangulate=yes"], &obj);
    assert_eq!(split["cells"]["triangle"], 2 + 3);
    assert!(split["cells"].get("quad").is_none());

    // Two facets whose shared edge differs by 1e-9 in x.
    let stl = dir.path().join("near.stl");
    std::fs::write(
        &stl,
        "solid s\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 1 1 0\nendloop\nendfacet\n\
         facet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1.000000001 1 0\nvertex 0 1 0\nendloop\nendfacet\nendsolid s\n",
    )
    .expect("stl");
    assert_eq!(info_json(&[], &stl)["points"], 5);
    assert_eq!(info_json(&["-I", "tolerance=1e-6"], &stl)["points"], 4);

    // A read option the format does not take is a usage error, exit 2.
    let out = bin()
        .arg("info")
        .arg(fixtures().join("bracket.bdf"))
        .args(["-I", "triangulate=yes"])
        .output()
        .expect("run");
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("does not take the read option"));
}

#[test]
fn msh_is_told_apart_by_content_gmsh_or_fluent() {
    let dir = tempfile::tempdir().expect("tempdir");
    let gmsh = dir.path().join("a.msh");
    let fluent = dir.path().join("b.msh");
    let bracket = fixtures().join("bracket.bdf");
    for (out, to) in [(&gmsh, "gmsh"), (&fluent, "fluent")] {
        let status = bin()
            .arg("convert")
            .arg(&bracket)
            .arg(out)
            .args(["--to", to])
            .output()
            .expect("run")
            .status;
        assert!(status.success());
    }
    let g = info_json(&[], &gmsh);
    let f = info_json(&[], &fluent);
    assert_eq!(g["format"], "gmsh");
    assert_eq!(f["format"], "fluent");
    // Gmsh keeps the bracket's cells as they are; Fluent rebuilds the three solids
    // from their faces and writes the boundary faces as its wall zones.
    assert_eq!(g["cells"]["hexahedron"], 1);
    assert_eq!(f["cells"]["hexahedron"], 1);
    assert_eq!(f["cells"]["wedge"], 1);
    assert_eq!(f["cells"]["tetra"], 1);
    assert_eq!(f["points"], 14);
}

/// The README's first command, as written, with `cargo run --release -p meshmorph --`
/// standing for this binary: it converts the bundled deck and describes the result.
/// The workspace has a second binary (the benches' `quality_timing`), so a bare
/// `cargo run` cannot tell which to run; the command must name the package.
#[test]
fn the_readmes_first_command_works_as_written() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let readme = std::fs::read_to_string(root.join("README.md")).expect("README");
    let line = readme
        .lines()
        .find(|l| l.starts_with("cargo run"))
        .expect("a cargo run line");
    let runner = "cargo run --release -p meshmorph --";
    let dir = tempfile::tempdir().expect("tmp");
    let mut described = String::new();
    for part in line.split("&&") {
        let args = part
            .trim()
            .strip_prefix(runner)
            .unwrap_or_else(|| panic!("{part:?} does not start with {runner:?}"));
        let out = std::process::Command::new(env!("CARGO_BIN_EXE_meshmorph"))
            .args(args.split_whitespace().map(|a| {
                if a.ends_with(".bdf") {
                    root.join(a).into_os_string()
                } else {
                    a.into()
                }
            }))
            .current_dir(dir.path())
            .output()
            .expect("run");
        assert!(
            out.status.success(),
            "{part}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        described = String::from_utf8_lossy(&out.stdout).into_owned();
    }
    assert!(described.contains("points     14"), "{described}");
    assert!(described.contains("hexahedron 1"), "{described}");
}

/// Issue 17: a deck converted to a mesh format says which of its cards the mesh
/// cannot hold; converted to a deck, it keeps them and says nothing of the kind.
#[test]
fn conversion_says_what_the_output_leaves_out() {
    let dir = tempfile::tempdir().expect("tempdir");
    let deck = fixtures().join("cards.bdf");
    let vtu = dir.path().join("cards.vtu");
    let out = bin()
        .arg("convert")
        .arg(&deck)
        .arg(&vtu)
        .output()
        .expect("run");
    assert_eq!(out.status.code(), Some(0));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("not in")
            && stderr.contains("CELAS2 1")
            && stderr.contains("FORCE 2")
            && stderr.contains("MAT1 1")
            && stderr.contains("PBAR 1"),
        "{stderr}"
    );
    let bdf = dir.path().join("cards.bdf");
    let out = bin()
        .args(["convert", "-O", "field=free"])
        .arg(&deck)
        .arg(&bdf)
        .output()
        .expect("run");
    assert_eq!(out.status.code(), Some(0));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!stderr.contains("not in"), "{stderr}");
    let text = std::fs::read_to_string(&bdf).expect("written");
    assert!(text.starts_with("$ A small SOL 101 deck") || text.contains("SOL 101"));
    assert!(text.contains("CQUADR,11,1,2,5,6,3"), "{text}");
    assert!(text.contains("CELAS2  13      1000."), "{text}");
}

/// Issue 17: `info` says when composite VTK cells were split.
#[test]
fn info_says_composite_cells_were_split() {
    let dir = tempfile::tempdir().expect("tempdir");
    let path = dir.path().join("polyline.vtk");
    std::fs::write(
        &path,
        "# vtk DataFile Version 4.2\np\nASCII\nDATASET UNSTRUCTURED_GRID\nPOINTS 4 double\n\
         0 0 0 1 0 0 2 0 0 3 0 0\nCELLS 1 5\n4 0 1 2 3\nCELL_TYPES 1\n4\n",
    )
    .expect("write");
    let out = bin().arg("info").arg(&path).output().expect("run");
    assert_eq!(out.status.code(), Some(0));
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stdout.contains("line       3"), "{stdout}");
    assert!(
        stderr.contains("split 1 poly-line cell as 3 lines"),
        "{stderr}"
    );
}

/// A build without MPI that an MPI launcher started as one of several processes
/// refuses (its processes would all write the same files), unless told the launcher's
/// variables are not its own (a child of an MPI program).
#[cfg(not(feature = "mpi"))]
#[test]
fn a_build_without_mpi_refuses_to_run_as_one_of_several_ranks() {
    let mesh = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../examples/hole3d/block_with_cavity.msh");
    let o = bin()
        .env("OMPI_COMM_WORLD_SIZE", "4")
        .arg("info")
        .arg(&mesh)
        .output()
        .expect("run");
    assert_eq!(o.status.code(), Some(2));
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(
        e.contains("built without MPI") && e.contains("MESHMORPH_MPI=off"),
        "{e}"
    );
    let o = bin()
        .env("OMPI_COMM_WORLD_SIZE", "4")
        .env("MESHMORPH_MPI", "off")
        .arg("info")
        .arg(&mesh)
        .output()
        .expect("run");
    assert!(o.status.success());
}

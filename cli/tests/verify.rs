//! `meshmorph verify` (issue 19): files read by meshmorph and by pyvista, plain VTK,
//! ParaView's pvpython or meshio in a child process agree; a changed cell is caught against the original; without a
//! Python the exit is 2 with the command that installs a reader.

use std::path::{Path, PathBuf};
use std::process::Command;

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_meshmorph"))
}

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn python() -> Option<PathBuf> {
    if let Ok(p) = std::env::var("MESHMORPH_ORACLE_PYTHON") {
        return Some(PathBuf::from(p));
    }
    let venv = root().join(".venv/bin/python");
    venv.exists().then_some(venv)
}

fn verify(python: &Path, args: &[&std::ffi::OsStr]) -> (Option<i32>, serde_json::Value, String) {
    let out = bin()
        .arg("verify")
        .args(args)
        .arg("--python")
        .arg(python)
        .args(["--json", "-"])
        .output()
        .expect("run");
    let json = serde_json::from_slice(&out.stdout).unwrap_or(serde_json::Value::Null);
    (
        out.status.code(),
        json,
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn written_files_agree_and_a_changed_cell_is_caught() {
    let Some(py) = python() else {
        return;
    };
    let dir = tempfile::tempdir().expect("tempdir");
    let vtu = dir.path().join("plate.vtu");
    let status = bin()
        .arg("convert")
        .arg(root().join("examples/hole2d/plate_with_hole.msh"))
        .arg(&vtu)
        .args(["-O", "encoding=ascii"])
        .status()
        .expect("run");
    assert!(status.success());
    let msh = root().join("examples/hole2d/plate_with_hole.msh");
    // Two files at once: the report keeps the order given.
    let (code, json, stderr) = verify(
        &py,
        &[
            vtu.as_os_str(),
            msh.as_os_str(),
            std::ffi::OsStr::new("--jobs"),
            std::ffi::OsStr::new("2"),
        ],
    );
    assert_eq!(code, Some(0), "{stderr}");
    assert_eq!(json[0]["status"], "agrees");
    assert_eq!(json[0]["comparison"]["reference"], "pyvista");
    assert_eq!(json[1]["comparison"]["reference"], "meshio");
    assert!(json[0]["comparison"]["cells"].as_u64() > Some(100));
    // One triangle's corners swapped: a well-formed file, which both readers read
    // alike, but not the cells it was made from.
    let text = std::fs::read_to_string(&vtu).expect("vtu");
    let at = text.find("Name=\"connectivity\"").expect("connectivity");
    let start = at + text[at..].find('>').expect("tag end") + 1;
    let body = &text[start..];
    let mut words = body.split_whitespace();
    let (a, b) = (words.next().expect("a"), words.next().expect("b"));
    let first = body.find(a).expect("a") + start;
    let swapped = format!(
        "{}{} {}{}",
        &text[..first],
        b,
        a,
        &text[first + a.len() + 1 + b.len()..]
    );
    assert_ne!(swapped, text);
    let altered = dir.path().join("altered.vtu");
    std::fs::write(&altered, swapped).expect("write");
    let (code, _, _) = verify(&py, &[altered.as_os_str()]);
    assert_eq!(code, Some(0), "both readers read the altered file alike");
    let against = vtu.as_os_str();
    let (code, json, stderr) = verify(
        &py,
        &[
            altered.as_os_str(),
            std::ffi::OsStr::new("--against"),
            against,
        ],
    );
    assert_eq!(code, Some(1), "{stderr}");
    assert_eq!(json[0]["status"], "differs");
    let d = json[0]["against"]["differences"][0].as_str().unwrap_or("");
    assert!(d.starts_with("cell 0 is VTK type 5"), "{d}");
}

#[test]
fn a_morph_output_verified_against_its_input() {
    let Some(py) = python() else {
        return;
    };
    let dir = tempfile::tempdir().expect("tempdir");
    let input = root().join("examples/hole2d/plate_with_hole.msh");
    let out = dir.path().join("morphed.vtu");
    let status = bin()
        .arg("morph")
        .arg(&input)
        .arg("-o")
        .arg(&out)
        .arg("--motion")
        .arg(root().join("examples/hole2d/motion.toml"))
        .status()
        .expect("run");
    assert!(status.success());
    let (code, json, stderr) = verify(
        &py,
        &[
            out.as_os_str(),
            std::ffi::OsStr::new("--against"),
            input.as_os_str(),
        ],
    );
    assert_eq!(code, Some(0), "{stderr}");
    let a = &json[0]["against"];
    assert!(a["max_move"].as_f64() > Some(0.0), "{a}");
    assert_eq!(a["inverted_after"], 0);
    assert!(
        a["differences"].as_array().is_some_and(|d| d.is_empty()),
        "{a}"
    );
}

#[test]
fn without_python_the_exit_is_2_with_the_install_command() {
    let out = bin()
        .arg("verify")
        .arg(root().join("fixtures/bracket.bdf"))
        .env_remove("MESHMORPH_PYTHON")
        .env("PATH", "")
        .output()
        .expect("run");
    assert_eq!(out.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&out.stderr);
    // A deck only meshio reads: the command that installs meshio.
    assert!(stderr.contains("python3 -m pip install meshio"), "{stderr}");
}

/// ParaView's pvpython, or None (the test skips, and says so) unless
/// `MESHMORPH_REQUIRE_PVPYTHON` is set (scripts/test.sh sets it once it has
/// installed Debian's paraview): then a missing pvpython fails.
fn pvpython() -> Option<PathBuf> {
    let found = std::env::var_os("MESHMORPH_PVPYTHON")
        .map(PathBuf::from)
        .or_else(|| Some(PathBuf::from("/usr/bin/pvpython")).filter(|p| p.exists()));
    if found.is_none() {
        assert!(
            std::env::var_os("MESHMORPH_REQUIRE_PVPYTHON").is_none(),
            "pvpython is required (scripts/test.sh installs Debian's paraview)"
        );
        eprintln!("skipped: no pvpython (scripts/test.sh installs it)");
    }
    found
}

/// VTK's readers called directly, and ParaView's in pvpython: each reads a file we
/// wrote (XML and legacy, cells and arrays) as meshmorph does, and says which
/// reader it was.
#[test]
fn plain_vtk_and_paraview_read_our_files_alike() {
    let Some(py) = python() else {
        return;
    };
    let dir = tempfile::tempdir().expect("tempdir");
    let mut files = Vec::new();
    for name in ["block.vtu", "block.vtk"] {
        let out = dir.path().join(name);
        let status = bin()
            .arg("quality")
            .arg(root().join("examples/hole3d/block_with_cavity.msh"))
            .arg("-o")
            .arg(&out)
            .args(["--metrics", "scaled_jacobian,volume"])
            .status()
            .expect("run");
        assert!(status.success());
        files.push(out);
    }
    let mut references = vec![("vtk", "vtkXMLUnstructuredGridReader", "vtkDataSetReader")];
    let pv = pvpython();
    if pv.is_some() {
        references.push((
            "paraview",
            "XMLUnstructuredGridReader",
            "LegacyVTKFileReader",
        ));
    }
    for (reference, xml_reader, legacy_reader) in references {
        let mut cmd = bin();
        cmd.arg("verify")
            .args(&files)
            .args(["--reference", reference, "--python"])
            .arg(&py)
            .args(["--json", "-"]);
        if let Some(pv) = &pv {
            cmd.env("MESHMORPH_PVPYTHON", pv);
        }
        let out = cmd.output().expect("run");
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(0), "{reference}: {stderr}");
        let json: serde_json::Value = serde_json::from_slice(&out.stdout).expect("json");
        for (k, reader) in [xml_reader, legacy_reader].iter().enumerate() {
            let c = &json[k]["comparison"];
            assert_eq!(c["reference"], reference);
            assert!(
                c["reader"].as_str().is_some_and(|r| r.ends_with(reader)),
                "{c}"
            );
            assert_eq!(c["cells"], 3441, "{c}");
            // gmsh:physical, gmsh:geometrical and the two measures, each compared.
            assert!(c["arrays"].as_u64() >= Some(4), "{c}");
        }
    }
}

/// `--verify` on convert, convert --batch and morph: each output is verified once
/// written, and says so.
#[test]
fn outputs_are_verified_once_written() {
    let Some(py) = python() else {
        return;
    };
    let dir = tempfile::tempdir().expect("tempdir");
    let vtu = dir.path().join("bracket.vtu");
    let out = bin()
        .arg("convert")
        .arg(root().join("fixtures/bracket.bdf"))
        .arg(&vtu)
        .arg("--verify")
        .env("MESHMORPH_PYTHON", &py)
        .output()
        .expect("run");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(0), "{stderr}");
    assert!(stderr.contains("verified, agrees with pyvista"), "{stderr}");
    let batch = dir.path().join("batch");
    let out = bin()
        .args(["convert", "--batch"])
        .arg(root().join("examples/hole2d"))
        .args(["--to", "vtu", "--json", "--verify", "meshio", "--out-dir"])
        .arg(&batch)
        .env("MESHMORPH_PYTHON", &py)
        .output()
        .expect("run");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(0), "{stderr}");
    let summary: serde_json::Value = serde_json::from_slice(&out.stdout).expect("json");
    assert!(
        summary["failed"].as_array().is_some_and(|f| f.is_empty()),
        "{summary}"
    );
    assert!(stderr.contains("verified, agrees with meshio"), "{stderr}");
    let morphed = dir.path().join("morphed.vtu");
    let out = bin()
        .arg("morph")
        .arg(root().join("examples/hole2d/plate_with_hole.msh"))
        .arg("-o")
        .arg(&morphed)
        .arg("--motion")
        .arg(root().join("examples/hole2d/motion.toml"))
        .arg("--verify")
        .env("MESHMORPH_PYTHON", &py)
        .output()
        .expect("run");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(0), "{stderr}");
    assert!(stderr.contains("verified, agrees with pyvista"), "{stderr}");
}

/// `--shard I/N` checks that shard's files: two shards of three files, each file
/// in one, the largest alone.
#[test]
fn shards_of_a_verify_take_each_file_once() {
    let Some(py) = python() else {
        return;
    };
    let files = [
        root().join("examples/hole3d/block_with_cavity.msh"),
        root().join("examples/hole2d/plate_with_hole.msh"),
        root().join("examples/rotating_block/block2d.vtk"),
    ];
    let mut seen = Vec::new();
    for shard in ["1/2", "2/2"] {
        let mut args: Vec<&std::ffi::OsStr> = files.iter().map(|f| f.as_os_str()).collect();
        args.extend([std::ffi::OsStr::new("--shard"), std::ffi::OsStr::new(shard)]);
        let (code, json, stderr) = verify(&py, &args);
        assert_eq!(code, Some(0), "{shard}: {stderr}");
        for e in json.as_array().expect("entries") {
            assert_eq!(e["status"], "agrees");
            seen.push(e["path"].as_str().expect("path").to_string());
        }
        if shard == "1/2" {
            // The gmsh block is the largest file: shard 1 takes it alone.
            assert_eq!(json.as_array().map(Vec::len), Some(1), "{json}");
        }
    }
    seen.sort();
    let mut want: Vec<String> = files.iter().map(|f| f.display().to_string()).collect();
    want.sort();
    assert_eq!(seen, want);
}

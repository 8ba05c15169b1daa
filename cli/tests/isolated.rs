//! CGNS files are read in a child process (libhdf5 can crash on a corrupt file):
//! the child's reading is the in-process reading, its errors are the reader's,
//! and a crash is that file's error while the rest of a batch goes on.
#![cfg(feature = "cgns")]

#[allow(dead_code)]
mod common;

use std::path::Path;
use std::process::Command;

use common::{root, s};
use meshmorph_io::isolated::{Isolation, FAULT_VARIABLE};
use meshmorph_io::Registry;

fn bin() -> &'static str {
    env!("CARGO_BIN_EXE_meshmorph")
}

fn isolating() -> Registry {
    Registry::default().isolating(Isolation::new(bin(), ["__read-isolated"]))
}

/// The bracket deck (ids, a property per element) and gmsh's block (named sets)
/// as CGNS files.
fn cgns_files(dir: &Path) -> Vec<std::path::PathBuf> {
    let mut out = Vec::new();
    for (from, name) in [
        ("fixtures/bracket.bdf", "bracket.cgns"),
        ("examples/hole3d/block_with_cavity.msh", "block.cgns"),
    ] {
        let path = dir.join(name);
        let o = Command::new(bin())
            .args(["--quiet", "convert", s(&root().join(from)), s(&path)])
            .output()
            .expect("run");
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        out.push(path);
    }
    out
}

#[test]
fn the_child_reads_what_the_reader_reads() {
    let dir = tempfile::tempdir().expect("tempdir");
    for path in cgns_files(dir.path()) {
        let here = Registry::default()
            .read(&path, None)
            .expect("in-process read");
        let there = isolating().read(&path, None).expect("isolated read");
        assert!(
            here == there,
            "{}: the child's mesh is the reader's",
            path.display()
        );
        assert!(!here.cell_sets().is_empty() || here.element_ids().is_some());
        // The read's notes come across too.
        let mut a = meshmorph_io::Outputs::new();
        let mut b = meshmorph_io::Outputs::new();
        let options = meshmorph_core::ReadOptions::new();
        let x = Registry::default()
            .read_noted_into_run(&mut a, &path, None, &options)
            .expect("noted");
        let y = isolating()
            .read_noted_into_run(&mut b, &path, None, &options)
            .expect("noted, isolated");
        assert_eq!(x.left_out, y.left_out);
        assert_eq!(a.take_notes(), b.take_notes());
    }
}

#[test]
fn the_childs_errors_are_the_readers() {
    let dir = tempfile::tempdir().expect("tempdir");
    let bad = dir.path().join("not_hdf5.cgns");
    std::fs::write(&bad, b"CGNS? no: plain text\n").expect("write");
    let here = Registry::default()
        .read(&bad, None)
        .map(|_| ())
        .expect_err("an error")
        .to_string();
    let there = isolating()
        .read(&bad, None)
        .map(|_| ())
        .expect_err("an error")
        .to_string();
    assert_eq!(here, there);
    assert!(there.contains("not_hdf5.cgns"), "{there}");
}

#[test]
fn a_crashing_read_is_the_files_error_and_the_batch_goes_on() {
    let dir = tempfile::tempdir().expect("tempdir");
    let files = cgns_files(dir.path());
    let gmsh = root().join("examples/hole3d/block_with_cavity.msh");
    let report = dir.path().join("audit.json");
    // The fault hook makes every isolated read abort, as libhdf5 does on the
    // corrupt file the cgns_read fuzz target found. The scratch files the children
    // were to write their meshes to go with them (TMPDIR is this test's own).
    let scratch = dir.path().join("tmp");
    std::fs::create_dir(&scratch).expect("tmp");
    let o = Command::new(bin())
        .env(FAULT_VARIABLE, "abort")
        .env("TMPDIR", &scratch)
        .args([
            "audit",
            s(&files[0]),
            s(&gmsh),
            s(&files[1]),
            "--json",
            s(&report),
        ])
        .output()
        .expect("run");
    assert_eq!(
        o.status.code(),
        Some(2),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let v: serde_json::Value =
        serde_json::from_slice(&std::fs::read(&report).expect("report")).expect("json");
    let statuses: Vec<&str> = v["files"]
        .as_array()
        .expect("files")
        .iter()
        .map(|f| f["status"].as_str().expect("status"))
        .collect();
    assert_eq!(statuses, ["error", "ok", "error"]);
    let left: Vec<_> = std::fs::read_dir(&scratch).expect("tmp").collect();
    assert!(left.is_empty(), "left in TMPDIR: {left:?}");
    let error = v["files"][0]["error"].as_str().expect("error");
    assert!(
        error.contains("crashed") && error.contains("signal 6"),
        "{error}"
    );
    // A single conversion says the same and writes nothing.
    let out = dir.path().join("out.vtu");
    let o = Command::new(bin())
        .env(FAULT_VARIABLE, "abort")
        .args(["convert", s(&files[0]), s(&out)])
        .output()
        .expect("run");
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("bracket.cgns"));
    assert!(!out.exists());
}

/// A file the fuzzer corrupted so that libhdf5 asks for 2^61 bytes: an error
/// naming the file, in the child as in the process.
#[test]
fn a_corrupt_file_libhdf5_cannot_open_is_an_error() {
    let bad = root().join("fixtures/cgns/hdf5_alloc_too_big.cgns");
    let here = Registry::default()
        .read(&bad, None)
        .map(|_| ())
        .expect_err("an error")
        .to_string();
    let there = isolating()
        .read(&bad, None)
        .map(|_| ())
        .expect_err("an error")
        .to_string();
    assert_eq!(here, there);
    assert!(
        there.contains("hdf5_alloc_too_big.cgns") && there.contains("HDF5"),
        "{there}"
    );
    let o = Command::new(bin())
        .args(["info", s(&bad)])
        .output()
        .expect("run");
    assert_eq!(o.status.code(), Some(2));
}

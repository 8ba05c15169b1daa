//! OpenFOAM cases on the command line: a broken case fails naming the polyMesh
//! file and line and writes nothing; an in-place morph rewrites `points` only (in
//! its own encoding, its header kept), to the positions the same morph writes to
//! a VTU; `--in-place` without `--overwrite` writes a sibling case; the case is
//! refused as an output unless `--overwrite`; checkMesh passes the morphed case.

use std::path::{Path, PathBuf};
use std::process::Command;

use meshmorph_io::Registry;

#[allow(dead_code)]
mod common;
use common::{meshmorph, root, s};

const SPEC: &str = "[[group]]\nselect = { set = \"fixedWalls\" }\nmotion = \"fixed\"\n\
                    [[group]]\nselect = { set = \"movingWall\" }\nmotion = { translate = [0, 0.01, 0] }\n";

/// Every file under `dir`, by path relative to it, with its bytes.
fn snapshot(dir: &Path) -> Vec<(PathBuf, Vec<u8>)> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).expect("read_dir").flatten() {
            let p = e.path();
            if p.is_dir() {
                stack.push(p);
            } else {
                let rel = p.strip_prefix(dir).expect("under").to_path_buf();
                out.push((rel, std::fs::read(&p).expect("read")));
            }
        }
    }
    out.sort();
    out
}

fn copy_case(from: &Path, to: &Path) {
    let status = Command::new("cp")
        .arg("-r")
        .arg(from)
        .arg(to)
        .status()
        .expect("cp");
    assert!(status.success());
}

/// Whether OpenFOAM's tools are here (see tests/tests/oracle_openfoam.rs).
fn have_openfoam() -> bool {
    let found = Command::new("checkMesh")
        .arg("-help")
        .env("WM_PROJECT_DIR", "/usr/share/openfoam")
        .output()
        .is_ok_and(|o| o.status.success());
    if !found {
        assert!(
            std::env::var_os("MESHMORPH_REQUIRE_OPENFOAM").is_none(),
            "OpenFOAM's checkMesh is not on the PATH"
        );
        eprintln!("skipped: no OpenFOAM (Debian's openfoam; scripts/test.sh installs it)");
    }
    found
}

fn foam(tool: &str, case: &Path) -> String {
    let out = Command::new(tool)
        .arg("-case")
        .arg(case)
        .env("WM_PROJECT_DIR", "/usr/share/openfoam")
        .output()
        .expect("run an OpenFOAM tool");
    let text = String::from_utf8_lossy(&out.stdout).into_owned();
    assert!(out.status.success(), "{tool} failed:\n{text}");
    text
}

#[test]
fn every_bad_case_fails_naming_the_file_and_line_and_writes_nothing() {
    let dir = tempfile::tempdir().expect("tmp");
    let bad = root().join("fixtures/bad/openfoam");
    let mut count = 0;
    for entry in std::fs::read_dir(&bad).expect("fixtures/bad/openfoam") {
        let case = entry.expect("entry").path();
        let name = case
            .file_name()
            .expect("name")
            .to_string_lossy()
            .into_owned();
        count += 1;
        for out in [
            dir.path().join(format!("{name}.vtu")),
            dir.path().join(&name),
        ] {
            let o = meshmorph(&["convert", s(&case), s(&out)]);
            let stderr = String::from_utf8_lossy(&o.stderr);
            assert_eq!(o.status.code(), Some(2), "{name}: exit code; {stderr}");
            let located = stderr
                .split("constant/polyMesh/")
                .nth(1)
                .is_some_and(|rest| {
                    let after = rest.split(':').nth(1).unwrap_or("");
                    after.chars().next().is_some_and(|c| c.is_ascii_digit())
                });
            assert!(
                located,
                "{name}: the error names the file and line: {stderr}"
            );
            assert!(!out.exists(), "{name}: {} was written", out.display());
        }
    }
    assert_eq!(count, 6, "bad cases");
    assert!(
        std::fs::read_dir(dir.path()).expect("dir").next().is_none(),
        "leftovers"
    );
}

#[test]
fn an_in_place_morph_rewrites_points_only_to_the_vtu_morphs_positions() {
    let dir = tempfile::tempdir().expect("tmp");
    let spec = dir.path().join("motion.toml");
    std::fs::write(&spec, SPEC).expect("spec");
    let case = dir.path().join("cavity");
    copy_case(&root().join("fixtures/openfoam/cavity"), &case);
    let before = snapshot(&case);

    // The same morph to a VTU: the positions to match.
    let vtu = dir.path().join("morphed.vtu");
    let o = meshmorph(&["morph", s(&case), "--motion", s(&spec), "-o", s(&vtu)]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let registry = Registry::default();
    let expected = registry.read(&vtu, None).expect("read the VTU");

    // --in-place: a sibling case, the input untouched.
    let o = meshmorph(&["morph", s(&case), "--motion", s(&spec), "--in-place"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(snapshot(&case), before, "the input case changed");
    let sibling = dir.path().join("cavity.morphed");
    let written = snapshot(&sibling);
    let names: Vec<String> = written
        .iter()
        .map(|(p, _)| p.display().to_string())
        .collect();
    assert_eq!(
        names,
        ["boundary", "faces", "neighbour", "owner", "points"]
            .map(|n| format!("constant/polyMesh/{n}")),
        "the sibling case's files"
    );
    for ((p, theirs), (q, ours)) in before
        .iter()
        .filter(|(p, _)| p.starts_with("constant"))
        .zip(&written)
    {
        assert_eq!(p, q);
        if !p.ends_with("points") {
            assert_eq!(theirs, ours, "{} is not a copy", p.display());
        }
    }

    // --in-place --overwrite: points alone changes, its header and banner kept.
    let o = meshmorph(&[
        "morph",
        s(&case),
        "--motion",
        s(&spec),
        "--in-place",
        "--overwrite",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let after = snapshot(&case);
    let mut changed = Vec::new();
    for ((p, a), (_, b)) in before.iter().zip(&after) {
        if a != b {
            changed.push(p.display().to_string());
        }
    }
    assert_eq!(changed, ["constant/polyMesh/points"], "files changed");
    let text = |b: &[u8]| String::from_utf8_lossy(b).into_owned();
    let old_points = text(
        &before
            .iter()
            .find(|(p, _)| p.ends_with("points"))
            .expect("points")
            .1,
    );
    let new_points = text(
        &after
            .iter()
            .find(|(p, _)| p.ends_with("points"))
            .expect("points")
            .1,
    );
    let head = |t: &str| {
        t.lines()
            .take_while(|l| l.trim() != "882")
            .map(str::to_string)
            .collect::<Vec<_>>()
    };
    assert_eq!(
        head(&old_points),
        head(&new_points),
        "points' banner and header"
    );
    let morphed = registry.read(&case, None).expect("read the morphed case");
    assert_eq!(
        morphed.points(),
        expected.points(),
        "positions (shortest round-trip text)"
    );
    assert_ne!(
        morphed.points(),
        registry
            .read(&root().join("fixtures/openfoam/cavity"), None)
            .expect("fixture")
            .points()
    );

    // The case itself as an output needs --overwrite.
    let o = meshmorph(&["morph", s(&case), "--motion", s(&spec), "-o", s(&case)]);
    assert_eq!(
        o.status.code(),
        Some(2),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(String::from_utf8_lossy(&o.stderr).contains("--overwrite"));
    assert_eq!(snapshot(&case), after, "a refused run changed the case");

    if have_openfoam() {
        let checked = foam("checkMesh", &case);
        assert!(checked.contains("Mesh OK."), "{checked}");
        assert!(checked.contains("Total volume = 0.00011."), "{checked}");
    }
}

#[test]
fn binary_and_gzip_cases_keep_their_encoding_in_place() {
    if !have_openfoam() {
        return;
    }
    // OpenFOAM compresses ASCII files only (it writes binary ones plain).
    for (format, compression, points) in [("binary", "off", "points"), ("ascii", "on", "points.gz")]
    {
        let dir = tempfile::tempdir().expect("tmp");
        let spec = dir.path().join("motion.toml");
        std::fs::write(&spec, SPEC).expect("spec");
        let case = dir.path().join("cavity");
        copy_case(&root().join("fixtures/openfoam/cavity"), &case);
        std::fs::remove_dir_all(case.join("constant/polyMesh")).expect("remove the mesh");
        let control = case.join("system/controlDict");
        let text = std::fs::read_to_string(&control).expect("controlDict");
        let text = text
            .replace(
                "writeFormat     ascii;",
                &format!("writeFormat     {format};"),
            )
            .replace(
                "writeCompression off;",
                &format!("writeCompression {compression};"),
            );
        std::fs::write(&control, text).expect("controlDict");
        foam("blockMesh", &case);
        let poly = case.join("constant/polyMesh");
        assert!(poly.join(points).exists(), "blockMesh wrote no {points}");
        let before = snapshot(&case);

        let vtu = dir.path().join("morphed.vtu");
        let o = meshmorph(&["morph", s(&case), "--motion", s(&spec), "-o", s(&vtu)]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let o = meshmorph(&[
            "morph",
            s(&case),
            "--motion",
            s(&spec),
            "--in-place",
            "--overwrite",
        ]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let after = snapshot(&case);
        let changed: Vec<String> = before
            .iter()
            .zip(&after)
            .filter(|((_, a), (_, b))| a != b)
            .map(|((p, _), _)| p.display().to_string())
            .collect();
        assert_eq!(
            changed,
            [format!("constant/polyMesh/{points}")],
            "{format}: files changed"
        );
        let bytes = std::fs::read(poly.join(points)).expect("points");
        let plain = if compression == "on" {
            assert_eq!(&bytes[..2], &[0x1f, 0x8b], "points.gz is gzip");
            let mut plain = Vec::new();
            std::io::Read::read_to_end(&mut flate2::read::GzDecoder::new(&bytes[..]), &mut plain)
                .expect("gunzip");
            plain
        } else {
            bytes
        };
        assert!(
            String::from_utf8_lossy(&plain[..1000]).contains(&format!("format      {format};")),
            "{format}: the header's format"
        );
        // 64-bit scalars or shortest round-trip text: exactly the VTU's positions.
        let registry = Registry::default();
        let morphed = registry.read(&case, None).expect("read the morphed case");
        let expected = registry.read(&vtu, None).expect("read the VTU");
        assert_eq!(morphed.points(), expected.points(), "{format}: positions");
        let checked = foam("checkMesh", &case);
        assert!(checked.contains("Mesh OK."), "{checked}");
    }
}

#[test]
fn a_case_folder_is_one_mesh_to_a_batch_and_an_audit() {
    let dir = tempfile::tempdir().expect("tmp");
    let input = dir.path().join("in");
    std::fs::create_dir(&input).expect("in");
    copy_case(
        &root().join("fixtures/openfoam/cavity"),
        &input.join("cavity"),
    );
    std::fs::write(input.join("cavity/cavity.foam"), b"").expect(".foam");
    let vtus = dir.path().join("vtu");
    let o = meshmorph(&[
        "convert",
        "--batch",
        s(&input),
        "--to",
        "vtu",
        "--out-dir",
        s(&vtus),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let names: Vec<String> = std::fs::read_dir(&vtus)
        .expect("out")
        .map(|e| e.expect("entry").file_name().to_string_lossy().into_owned())
        .collect();
    assert_eq!(
        names,
        ["cavity.vtu"],
        "one mesh per case, its .foam file not a second"
    );
    let registry = Registry::default();
    let mesh = registry.read(&vtus.join("cavity.vtu"), None).expect("read");
    assert_eq!((mesh.points().len(), mesh.cell_count()), (882, 400 + 880));

    // And back, one case folder per mesh.
    let cases = dir.path().join("cases");
    let o = meshmorph(&[
        "convert",
        "--batch",
        s(&vtus),
        "--to",
        "openfoam",
        "--out-dir",
        s(&cases),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(cases.join("cavity/constant/polyMesh/faces").is_file());

    let o = meshmorph(&["audit", s(&input), "--json", "-"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let report: serde_json::Value = serde_json::from_slice(&o.stdout).expect("JSON");
    let files = report["files"].as_array().expect("files");
    assert_eq!(files.len(), 1, "{report}");
    assert_eq!(files[0]["path"], s(&input.join("cavity")));
    assert_eq!(files[0]["status"], "ok");
}

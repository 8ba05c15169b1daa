//! `meshmorph study` on the examples: the flapping plates over a sampled cycle and
//! the bent wing, every method valid at every extent, the numbers consistent with
//! `meshmorph morph` and the HTML one line per method in each plot.

use std::process::Command;

// Only `root` is used here.
#[allow(dead_code)]
mod common;

fn study(args: &[&str]) -> (std::process::Output, serde_json::Value) {
    let out = Command::new(env!("CARGO_BIN_EXE_meshmorph"))
        .arg("study")
        .args(args)
        .args(["--json", "-"])
        .current_dir(common::root())
        .output()
        .expect("run");
    let json = serde_json::from_slice(&out.stdout).unwrap_or(serde_json::Value::Null);
    (out, json)
}

#[test]
fn the_flapping_plates_stay_valid_over_their_cycle() {
    let dir = tempfile::tempdir().expect("tmp");
    let html = dir.path().join("study.html");
    let cycle = "0,0.7,1,0.7,0,-0.7,-1";
    let (out, json) = study(&[
        "examples/flapping_wings/wings.vtk",
        "--motion",
        "examples/flapping_wings/motion.toml",
        "--methods",
        "rbf,delaunay-graph,rbf-msa,quaternion,idw",
        "--scale",
        cycle,
        "--html",
        html.to_str().expect("path"),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let rows = json["rows"].as_array().expect("rows");
    assert_eq!(rows.len(), 5 * 7);
    for r in rows {
        let extent = r["extent"].as_f64().expect("extent");
        let min = r["min_scaled_jacobian"].as_f64().expect("min");
        assert_eq!(r["inverted"], 0, "{r}");
        assert_eq!(r["cells"], 2288);
        if extent == 0.0 {
            // Nothing moves: the squares keep a scaled Jacobian of 1.
            assert!((min - 1.0).abs() < 1e-12, "{r}");
        } else {
            assert!(min < 1.0 && min > 0.3, "{r}");
        }
    }
    // Quality falls as the plates turn further, either way; the same extent gives
    // the same quality on the way up and down (each morph starts from the mesh).
    for m in ["rbf", "delaunay-graph", "rbf-msa", "quaternion", "idw"] {
        let at = |e: f64| {
            rows.iter()
                .find(|r| r["method"] == m && r["extent"].as_f64() == Some(e))
                .and_then(|r| r["min_scaled_jacobian"].as_f64())
                .expect("row")
        };
        assert!(at(0.7) > at(1.0) && at(-0.7) > at(-1.0), "{m}");
        let same: Vec<f64> = rows
            .iter()
            .filter(|r| r["method"] == m && r["extent"].as_f64() == Some(0.7))
            .filter_map(|r| r["min_scaled_jacobian"].as_f64())
            .collect();
        assert_eq!(same.len(), 2);
        assert_eq!(same[0], same[1], "{m}");
    }
    let page = std::fs::read_to_string(&html).expect("html");
    assert_eq!(page.matches("<svg").count(), 4);
    assert_eq!(page.matches("<polyline").count(), 4 * 5);
    assert_eq!(page.matches("<circle").count(), 4 * 5 * 7);
}

/// The study's full-extent RBF row is what `meshmorph morph` reports for the same
/// motion.
#[test]
fn the_bent_wing_study_agrees_with_morph() {
    let (out, json) = study(&[
        "examples/bent_wing/wing.vtk",
        "--motion",
        "examples/bent_wing/motion.toml",
        "--methods",
        "rbf,rbf-msa",
        "--scale",
        "0:1:2",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let rows = json["rows"].as_array().expect("rows");
    assert_eq!(rows.len(), 6);
    let dir = tempfile::tempdir().expect("tmp");
    let report = dir.path().join("r.json");
    let morph = Command::new(env!("CARGO_BIN_EXE_meshmorph"))
        .args(["morph", "examples/bent_wing/wing.vtk", "--motion"])
        .arg("examples/bent_wing/motion.toml")
        .arg("-o")
        .arg(dir.path().join("w.vtu"))
        .arg("--report")
        .arg(&report)
        .current_dir(common::root())
        .output()
        .expect("morph");
    assert!(morph.status.success());
    let r: serde_json::Value =
        serde_json::from_slice(&std::fs::read(&report).expect("report")).expect("json");
    let full = rows
        .iter()
        .find(|r| r["method"] == "rbf" && r["extent"].as_f64() == Some(1.0))
        .expect("row");
    assert_eq!(
        full["min_scaled_jacobian"],
        r["quality_after"]["min_scaled_jacobian"]
    );
    // Halfway is better than the whole motion, for both.
    for m in ["rbf", "rbf-msa"] {
        let q = |e: f64| {
            rows.iter()
                .find(|r| r["method"] == m && r["extent"].as_f64() == Some(e))
                .and_then(|r| r["min_scaled_jacobian"].as_f64())
                .expect("row")
        };
        assert!(q(0.5) > q(1.0) && q(1.0) > 0.5, "{m}");
    }
}

#[test]
fn a_bad_scale_or_method_is_a_usage_error() {
    for args in [
        ["--scale", "0:1", "--methods", "rbf"],
        ["--scale", "0:1:4", "--methods", "rbf,warp-drive"],
    ] {
        let mut all = vec![
            "examples/flapping_wings/wings.vtk",
            "--motion",
            "examples/flapping_wings/motion.toml",
        ];
        all.extend(args);
        let (out, _) = study(&all);
        assert_eq!(out.status.code(), Some(2), "{args:?}");
    }
}

/// The survey's rotating block from the command line, turned 30, 60 and 90 degrees
/// (9 increments each): RBF, RBF-MSA, quaternions and the Delaunay graph keep every
/// quad convex (minimum scaled Jacobian above 0) all the way, so the study exits 0.
/// The graph of the boundary's nodes alone (`--graph-interior off`) folds the 4
/// quads at the block's corners at 90 degrees (the shortfall its interior nodes
/// remove, crates/morph/src/graph/interior.rs): the study then exits 1.
#[test]
fn the_survey_block_turns_90_degrees() {
    let args = [
        "examples/rotating_block/block2d.vtk",
        "--motion",
        "examples/rotating_block/motion.toml",
        "--methods",
        "rbf,rbf-msa,quaternion,delaunay-graph",
        "--scale",
        "0:1:3",
    ];
    let (out, json) = study(&args);
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let rows = json["rows"].as_array().expect("rows");
    assert_eq!(rows.len(), 16);
    for r in rows {
        let min = r["min_scaled_jacobian"].as_f64().expect("min");
        // Measured: 0.11 for the graph at 90 degrees, 0.43 and more for the others.
        let floor = if r["method"] == "delaunay-graph" {
            0.05
        } else {
            0.2
        };
        assert!(min > floor, "{r}");
        assert_eq!(r["inverted"], 0, "{r}");
    }
    let mut plain = args.to_vec();
    plain[4] = "delaunay-graph";
    plain.extend(["--graph-interior", "off"]);
    let (out, json) = study(&plain);
    assert_eq!(out.status.code(), Some(1));
    let rows = json["rows"].as_array().expect("rows");
    let last = &rows[rows.len() - 1];
    assert_eq!(last["extent"].as_f64(), Some(1.0));
    assert_eq!(last["inverted"], 4, "{last}");
    assert!(last["min_scaled_jacobian"].as_f64().expect("min") < 0.0);
}

/// Issue 24: the same block as gmsh meshes it, unstructured (`block2d_tri.msh`,
/// 1,587 nodes; `block3d_tet.msh`, 6,557 nodes, its worst tetrahedron's scaled
/// Jacobian 0.156 to start with), turned 30, 60 and 90 degrees in 9 increments.
/// Every method keeps every cell valid; the quaternions and the Delaunay graph did
/// not (harmonic quaternions folded triangles at 90 degrees and tetrahedra by 60,
/// 6 to 8 units out; the boundary's graph alone folds the tetrahedra next to the
/// block's edges, checked here with `--graph-interior off`). Measured minima at 90
/// degrees: 2D rbf 0.228, rbf-msa 0.216, quaternion 0.156, graph 0.258; 3D
/// quaternion 0.0136, graph 0.0103 (rbf 0.037, rbf-msa 0.0098: the 3D block at 90
/// degrees is at the edge for every method).
#[test]
fn gmsh_unstructured_block_turns_90_degrees() {
    let motion = "examples/rotating_block/motion.toml";
    // (mesh, methods, extents, rows, floor of the minimum scaled Jacobian)
    let cases: [(&str, &str, &str, usize, f64); 2] = [
        (
            "examples/rotating_block/block2d_tri.msh",
            "rbf,rbf-msa,quaternion,delaunay-graph",
            "0:1:3",
            16,
            0.1,
        ),
        (
            "examples/rotating_block/block3d_tet.msh",
            "quaternion,delaunay-graph",
            "0.6667,1",
            4,
            0.0,
        ),
    ];
    for (mesh, methods, scale, count, floor) in cases {
        let (out, json) = study(&[
            mesh,
            "--motion",
            motion,
            "--methods",
            methods,
            "--scale",
            scale,
        ]);
        assert_eq!(
            out.status.code(),
            Some(0),
            "{mesh}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        let rows = json["rows"].as_array().expect("rows");
        assert_eq!(rows.len(), count, "{mesh}");
        for r in rows {
            assert_eq!(r["inverted"], 0, "{mesh}: {r}");
            let min = r["min_scaled_jacobian"].as_f64().expect("min");
            assert!(min > floor, "{mesh}: {r}");
        }
    }
    let (out, json) = study(&[
        "examples/rotating_block/block3d_tet.msh",
        "--motion",
        motion,
        "--methods",
        "delaunay-graph",
        "--graph-interior",
        "off",
        "--scale",
        "1",
    ]);
    assert_eq!(out.status.code(), Some(1));
    // Measured: 100 folded tetrahedra.
    let folded = json["rows"][0]["inverted"].as_u64().expect("inverted");
    assert!(folded > 50, "the boundary's graph alone folds {folded}");
}

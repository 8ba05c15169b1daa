//! The seed's morphing cases in `examples/`, run through the binary: each checks the
//! promise of its motion spec on the written mesh (prescribed nodes exactly where
//! they must be, fixed nodes unmoved, sliding nodes on their surface, no inverted
//! cell) and the report's numbers.

use std::path::{Path, PathBuf};
use std::process::Command;

use meshmorph_core::Mesh;
use meshmorph_io::Registry;

fn examples() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../examples")
}

/// Run `meshmorph morph`, return the original mesh, the morphed one and the report.
fn morph(mesh: &str, spec: &str, extra: &[&str]) -> (Mesh, Mesh, serde_json::Value) {
    let dir = tempfile::tempdir().expect("tmp");
    let out = dir.path().join("out.vtu");
    let report = dir.path().join("report.json");
    let input = examples().join(mesh);
    let result = Command::new(env!("CARGO_BIN_EXE_meshmorph"))
        .arg("morph")
        .arg(&input)
        .arg("-o")
        .arg(&out)
        .arg("--motion")
        .arg(examples().join(spec))
        .arg("--report")
        .arg(&report)
        .args(extra)
        .output()
        .expect("run");
    assert!(
        result.status.success(),
        "{spec}: {}",
        String::from_utf8_lossy(&result.stderr)
    );
    let registry = Registry::default();
    let before = registry.read(&input, None).expect("input");
    let after = registry.read(&out, None).expect("output");
    let r: serde_json::Value =
        serde_json::from_slice(&std::fs::read(&report).expect("report")).expect("json");
    assert_eq!(r["quality_after"]["inverted"], 0, "{spec}: inverted cells");
    // The whole run's time bounds each of its sequential phases.
    let seconds = &r["seconds"];
    let since_start = seconds["since_start"].as_f64().expect("since_start");
    for phase in ["read", "motion", "write"] {
        let t = seconds[phase].as_f64().expect(phase);
        assert!(
            t > 0.0 && t <= since_start,
            "{spec}: {phase} {t} s of {since_start} s"
        );
    }
    (before, after, r)
}

fn dist(a: [f64; 3], b: [f64; 3]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

fn on_box_face(p: [f64; 3], dim: usize) -> bool {
    p[..dim]
        .iter()
        .any(|&c| c.abs() < 1e-9 || (c - 1.0).abs() < 1e-9)
}

#[test]
fn hole2d_with_12_and_with_4_sources() {
    for spec in ["hole2d/motion_12.toml", "hole2d/motion_4.toml"] {
        let (before, after, report) = morph("hole2d/plate_with_hole.msh", spec, &[]);
        let mut hole = 0;
        let mut exact = 0;
        for (p, q) in before.points().iter().zip(after.points()) {
            if on_box_face(*p, 2) {
                assert_eq!(p, q, "{spec}: an outer node moved");
            }
            if (dist(*p, [0.5, 0.5, 0.0]) - 0.15).abs() < 1e-6 {
                hole += 1;
                let moved = [p[0] + 0.1, p[1] + 0.05, 0.0];
                if dist(*q, moved) < 1e-12 {
                    exact += 1;
                } else {
                    // A free hole node follows, but not all the way.
                    assert!(dist(*q, *p) > 0.01 && dist(*q, *p) < 0.2, "{spec}");
                }
            }
        }
        assert_eq!(hole, 12);
        assert_eq!(
            exact,
            if spec.ends_with("12.toml") { 12 } else { 4 },
            "{spec}"
        );
        assert!(
            report["quality_after"]["min_scaled_jacobian"]
                .as_f64()
                .expect("sj")
                > 0.3
        );
        assert!(report["max_source_error"].as_f64().expect("err") < 1e-12);
    }
}

#[test]
fn sphere_shell_with_four_control_points() {
    let (before, after, report) = morph("sphere_shell/shell.msh", "sphere_shell/motion.toml", &[]);
    let mut outer = 0;
    let mut moved = 0;
    for (p, q) in before.points().iter().zip(after.points()) {
        let r = dist(*p, [0.0; 3]);
        if (r - 1.0).abs() < 1e-6 {
            outer += 1;
            assert_eq!(p, q);
        }
        if dist(*q, [p[0] + 0.1, p[1], p[2]]) < 1e-12 {
            moved += 1;
        }
    }
    assert!(outer > 100);
    let sources = report["sources"].as_u64().expect("sources") as usize;
    assert_eq!(
        moved,
        sources - outer,
        "every control node moved by exactly 0.1 in x"
    );
    assert!(moved >= 4);
}

/// Every method moves the cavity exactly and keeps the cube's faces, without
/// inverting a cell.
#[test]
fn hole3d_rotates_and_translates_its_cavity() {
    for method in [
        "rbf",
        "idw",
        "elastic",
        "laplacian",
        "spring",
        "torsional-spring",
        "semi-torsional-spring",
        "ball-vertex-spring",
        "ortho-semi-torsional-spring",
        "algebraic-damping",
        "delaunay-graph",
        "rbf-msa",
        "quaternion",
    ] {
        hole3d_with(method);
    }
}

fn hole3d_with(method: &str) {
    let (before, after, report) = morph(
        "hole3d/block_with_cavity.msh",
        "hole3d/motion.toml",
        &["--method", method],
    );
    assert_eq!(report["method"], method);
    assert_eq!(report["steps"], 2);
    // Every cell measured for distortion, none degenerate, some changed.
    assert_eq!(
        report["distortion"]["cells"],
        report["quality_after"]["cells"]
    );
    assert_eq!(report["distortion"]["degenerate"], 0);
    assert!(report["distortion"]["max_area_change"].as_f64() > Some(0.0));
    let (s, c) = 20f64.to_radians().sin_cos();
    let mut cavity = 0;
    for (p, q) in before.points().iter().zip(after.points()) {
        if on_box_face(*p, 3) {
            assert_eq!(p, q);
        }
        if (dist(*p, [0.5; 3]) - 0.2).abs() < 1e-6 {
            cavity += 1;
            let (x, y) = (p[0] - 0.5, p[1] - 0.5);
            let want = [0.5 + c * x - s * y + 0.05, 0.5 + s * x + c * y, p[2]];
            assert!(
                dist(*q, want) < 1e-12,
                "{method}: cavity node off by {}",
                dist(*q, want)
            );
        }
    }
    assert!(cavity > 50);
    // The interior moved (not merely the prescribed nodes).
    let moved = before
        .points()
        .iter()
        .zip(after.points())
        .filter(|(p, q)| (dist(**p, [0.5; 3]) - 0.2).abs() > 1e-6 && dist(**p, **q) > 1e-3)
        .count();
    assert!(moved > 100, "{method}: {moved} free nodes moved");
}

/// The 2D hole by the torsional-type springs (Farhat's torsional springs exist in 2D
/// only): the hole's nodes exactly moved, the outer edge still, no cell inverted.
#[test]
fn hole2d_by_the_torsional_springs() {
    for method in [
        "torsional-spring",
        "semi-torsional-spring",
        "ball-vertex-spring",
        "ortho-semi-torsional-spring",
    ] {
        let (before, after, report) = morph(
            "hole2d/plate_with_hole.msh",
            "hole2d/motion.toml",
            &["--method", method, "--k1", "2", "--k2", "0.5"],
        );
        assert_eq!(report["method"], method);
        if method == "ortho-semi-torsional-spring" {
            assert_eq!(report["parameters"]["k1"], "2");
            assert_eq!(report["parameters"]["k2"], "0.5");
        }
        for (p, q) in before.points().iter().zip(after.points()) {
            if on_box_face(*p, 2) {
                assert_eq!(p, q, "{method}: an outer node moved");
            }
            if (dist(*p, [0.5, 0.5, 0.0]) - 0.15).abs() < 1e-6 {
                assert!(dist(*q, [p[0] + 0.1, p[1] + 0.05, 0.0]) < 1e-12, "{method}");
            }
        }
    }
}

/// The 2D hole by the Delaunay graph, RBF-MSA (a lattice and a given background)
/// and quaternions: the hole lands exactly, the outer edge stays, and the report
/// says how the graph methods ran.
#[test]
fn hole2d_by_the_graph_and_quaternion_methods() {
    let background = std::env::temp_dir().join(format!("bg-{}.vtk", std::process::id()));
    let lattice: Vec<String> = (0..36)
        .map(|k| format!("{} {} 0", (k % 6) as f64 * 0.2, (k / 6) as f64 * 0.2))
        .collect();
    std::fs::write(
        &background,
        format!(
            "# vtk DataFile Version 4.2\nbackground\nASCII\nDATASET POLYDATA\nPOINTS 36 double\n{}\n",
            lattice.join("\n")
        ),
    )
    .expect("background");
    let bg = background.to_str().expect("path").to_string();
    let runs: [(&str, Vec<&str>); 4] = [
        ("delaunay-graph", vec![]),
        ("rbf-msa", vec!["--background-cells", "8"]),
        ("rbf-msa", vec!["--background", bg.as_str()]),
        ("quaternion", vec![]),
    ];
    for (method, extra) in runs {
        let mut args = vec!["--method", method];
        args.extend(extra.iter());
        let (before, after, report) =
            morph("hole2d/plate_with_hole.msh", "hole2d/motion.toml", &args);
        assert_eq!(report["method"], method);
        assert_eq!(report["quality_after"]["inverted"], 0);
        match (method, extra.first()) {
            ("delaunay-graph", _) => assert!(report["graph_pieces"].as_u64() >= Some(1)),
            ("rbf-msa", Some(&"--background")) => {
                assert_eq!(report["parameters"]["background_nodes"], "36")
            }
            ("rbf-msa", _) => {
                assert_eq!(report["parameters"]["background_cells"], "8");
                // The RBF centres are a subset of the 70 sources.
                let centres = report["centres"].as_u64().expect("centres");
                assert!(centres > 10 && centres <= 70, "{centres}");
            }
            _ => assert!(report.get("graph_pieces").is_none()),
        }
        for (p, q) in before.points().iter().zip(after.points()) {
            if on_box_face(*p, 2) {
                assert_eq!(p, q, "{method}: an outer node moved");
            }
            if (dist(*p, [0.5, 0.5, 0.0]) - 0.15).abs() < 1e-6 {
                assert!(dist(*q, [p[0] + 0.1, p[1] + 0.05, 0.0]) < 1e-12, "{method}");
            }
        }
    }
    let _ = std::fs::remove_file(&background);
}

#[test]
fn cylinder_keeps_its_shape_while_the_hole_moves() {
    let (before, after, report) = morph(
        "cylinder_slide/cylinder_with_hole.msh",
        "cylinder_slide/motion.toml",
        &[
            "--kernel",
            "wendland-c2",
            "--radius",
            "1.5",
            "--poly",
            "none",
        ],
    );
    let mut lateral = 0;
    for (p, q) in before.points().iter().zip(after.points()) {
        let r = (p[0] * p[0] + p[1] * p[1]).sqrt();
        if (r - 1.0).abs() < 1e-6 {
            lateral += 1;
            let r2 = (q[0] * q[0] + q[1] * q[1]).sqrt();
            assert!(
                (r2 - 1.0).abs() < 1e-12,
                "a sliding node left the cylinder: r = {r2}"
            );
        }
        for z in [0.0, 1.0] {
            if (p[2] - z).abs() < 1e-9 {
                assert!((q[2] - z).abs() < 1e-12, "an end-face node left its plane");
            }
        }
        let hole = ((p[0] - 0.3).powi(2) + p[1] * p[1]).sqrt();
        if (hole - 0.2).abs() < 1e-6 {
            assert!(dist(*q, [p[0] + 0.1, p[1], p[2]]) < 1e-12);
        }
    }
    assert!(lateral > 100);
    assert!(report["sliding"].as_u64().expect("sliding") as usize >= lateral);
    assert!(
        report["quality_after"]["min_scaled_jacobian"]
            .as_f64()
            .expect("sj")
            > 0.15
    );
}

/// `meshmorph morph INPUT -o OUT --motion SPEC EXTRA...`.
fn morph_run(input: &Path, out: &Path, spec: &Path, extra: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_meshmorph"))
        .arg("morph")
        .arg(input)
        .arg("-o")
        .arg(out)
        .arg("--motion")
        .arg(spec)
        .args(extra)
        .output()
        .expect("run")
}

fn run(args: &[&std::ffi::OsStr]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_meshmorph"))
        .args(args)
        .output()
        .expect("run")
}

#[test]
fn a_deck_drives_itself_and_comes_back_with_only_its_coordinates_changed() {
    let dir = tempfile::tempdir().expect("tmp");
    let input = Path::new(env!("CARGO_MANIFEST_DIR")).join("../fixtures/plate_spcd.bdf");
    let out = dir.path().join("plate.bdf");
    let f06 = dir.path().join("plate.f06");
    let r = run(&[
        "morph".as_ref(),
        input.as_os_str(),
        "-o".as_ref(),
        out.as_os_str(),
        "--f06".as_ref(),
        f06.as_os_str(),
    ]);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let registry = Registry::default();
    let before = registry.read(&input, None).expect("deck");
    let after = registry.read(&out, None).expect("morphed deck");
    assert_eq!(before.point_ids(), after.point_ids());
    // The SPCD field is linear in x (0 at x = 0, 0.1 at x = 4); the linear
    // polynomial reproduces it exactly at every GRID, including GRID 25 in CP 5.
    for (p, q) in before.points().iter().zip(after.points()) {
        assert!((q[0] - p[0] * 1.025).abs() < 1e-9, "{p:?} -> {q:?}");
        assert!((q[1] - p[1]).abs() < 1e-9 && q[2].abs() < 1e-12);
    }
    let text = std::fs::read_to_string(&out).expect("deck text");
    let original = std::fs::read_to_string(&input).expect("deck text");
    assert!(text.contains("SOL 101") && text.contains("LOAD = 2"));
    for card in ["CQUAD4", "SPC1", "SPCD", "PSHELL", "MAT1", "CORD2R"] {
        let count = |t: &str| t.lines().filter(|l| l.starts_with(card)).count();
        assert_eq!(count(&text), count(&original), "{card} cards");
    }
    // GRID 25 stays in system 5 (origin (4, 4, 0)): written as (0.1, 0, 0).
    let g25 = text
        .lines()
        .find(|l| l.starts_with("GRID") && l[8..16].trim() == "25")
        .expect("GRID 25");
    assert_eq!(g25[16..24].trim(), "5");
    assert_eq!(g25[24..32].trim(), ".1");
    // The f06 table: T1 of GRID 3 (x = 2) is 0.05.
    let table = std::fs::read_to_string(&f06).expect("f06");
    let row = table
        .lines()
        .find(|l| l.split_whitespace().next() == Some("3") && l.contains(" G "))
        .expect("row 3");
    let t1: f64 = row
        .split_whitespace()
        .nth(2)
        .expect("T1")
        .parse()
        .expect("number");
    assert!((t1 - 0.05).abs() < 1e-6, "{row}");
}

#[test]
fn spec_errors_name_their_line_and_inverted_results_exit_1() {
    let dir = tempfile::tempdir().expect("tmp");
    let mesh = examples().join("hole2d/plate_with_hole.msh");
    let spec = dir.path().join("bad.toml");
    std::fs::write(
        &spec,
        "[[group]]\nselect = { all_boundary = true }\nmotion = \"fixed\"\nspeed = 3\n",
    )
    .expect("spec");
    let out = dir.path().join("out.vtu");
    let r = morph_run(&mesh, &out, &spec, &[]);
    let err = String::from_utf8_lossy(&r.stderr);
    assert_eq!(r.status.code(), Some(2), "{err}");
    assert!(
        err.contains("bad.toml") && err.contains("line 4") && err.contains("speed"),
        "{err}"
    );
    assert!(!out.exists());

    // The hole pushed through the outer edge: cells invert; the mesh is written,
    // the exit code says so, and --allow-inverted accepts it.
    std::fs::write(
        &spec,
        "[[group]]\nselect = { all_boundary = true }\nmotion = \"fixed\"\n\
         [[group]]\nselect = { sphere = { center = [0.5, 0.5, 0], radius = 0.15 } }\nmotion = { translate = [0.45, 0, 0] }\n",
    )
    .expect("spec");
    let r = morph_run(&mesh, &out, &spec, &[]);
    assert_eq!(
        r.status.code(),
        Some(1),
        "{}",
        String::from_utf8_lossy(&r.stderr)
    );
    assert!(out.exists());
    let r = morph_run(&mesh, &out, &spec, &["--allow-inverted"]);
    assert_eq!(r.status.code(), Some(0));
}

#[test]
fn idw_and_greedy_rbf_from_the_command_line() {
    for extra in [
        vec!["--method", "idw", "--weights", "shepard", "--power", "3"],
        vec!["--method", "idw"],
        vec!["--kernel", "gaussian", "--shape", "3", "--greedy", "1e-3"],
    ] {
        let (before, after, report) =
            morph("hole3d/block_with_cavity.msh", "hole3d/motion.toml", &extra);
        let (s, c) = 20f64.to_radians().sin_cos();
        for (p, q) in before.points().iter().zip(after.points()) {
            if (dist(*p, [0.5; 3]) - 0.2).abs() < 1e-6 {
                let (x, y) = (p[0] - 0.5, p[1] - 0.5);
                let want = [0.5 + c * x - s * y + 0.05, 0.5 + s * x + c * y, p[2]];
                assert!(dist(*q, want) < 1e-12, "{extra:?}");
            }
        }
        if extra.contains(&"--greedy") {
            let centres = report["centres"].as_u64().expect("centres");
            let sources = report["sources"].as_u64().expect("sources");
            assert!(centres < sources, "greedy kept {centres} of {sources}");
            assert!(report["max_source_error"].as_f64().expect("err") <= 1e-3 * 0.118 * 1.01);
        }
    }
}

#[test]
fn spec_sets_ids_ranges_and_a_displacement_file() {
    let dir = tempfile::tempdir().expect("tmp");
    let input = Path::new(env!("CARGO_MANIFEST_DIR")).join("../fixtures/plate_spcd.bdf");
    // The same morph as the deck's own SPC/SPCD, said by a spec: the SPC set's nodes
    // fixed, then the right edge (ids 5, 10, ..., 25) moved by a CSV file.
    std::fs::write(
        dir.path().join("motion.toml"),
        "[[group]]\nselect = { set = \"spc_1\" }\nmotion = \"fixed\"\n\
         [[group]]\nselect = { ids = [5, \"10-10\", 15, \"20-20\", 25] }\nmotion = { displacement_file = \"right.csv\" }\n",
    )
    .expect("spec");
    std::fs::write(
        dir.path().join("right.csv"),
        "id, dx, dy, dz\n# the right edge\n5, 0.1, 0, 0\n10, 0.1, 0, 0\n15, 0.1, 0, 0\n20, 0.1, 0, 0\n25, 0.1, 0, 0\n",
    )
    .expect("csv");
    let out = dir.path().join("plate.vtu");
    let r = morph_run(&input, &out, &dir.path().join("motion.toml"), &[]);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let registry = Registry::default();
    let before = registry.read(&input, None).expect("deck");
    let after = registry.read(&out, None).expect("vtu");
    for (p, q) in before.points().iter().zip(after.points()) {
        assert!((q[0] - p[0] * 1.025).abs() < 1e-9, "{p:?} -> {q:?}");
    }
    // A CSV row that is not a number is located.
    std::fs::write(dir.path().join("right.csv"), "5, 0.1, zero, 0\n").expect("csv");
    let r = morph_run(&input, &out, &dir.path().join("motion.toml"), &[]);
    let err = String::from_utf8_lossy(&r.stderr);
    assert_eq!(r.status.code(), Some(2), "{err}");
    assert!(err.contains("right.csv:1") && err.contains("zero"), "{err}");
}

#[test]
fn nodes_slide_on_a_triangulated_surface_and_past_its_edge() {
    let dir = tempfile::tempdir().expect("tmp");
    // Two triangles covering only x, y in [0, 0.6] of the cube's top face z = 1.
    std::fs::write(
        dir.path().join("top.obj"),
        "v 0 0 1\nv 0.6 0 1\nv 0.6 0.6 1\nv 0 0.6 1\nf 1 2 3\nf 1 3 4\n",
    )
    .expect("obj");
    std::fs::write(
        dir.path().join("motion.toml"),
        "[[group]]\nselect = { plane = { point = [0, 0, 0], normal = [0, 0, 1] } }\nmotion = \"fixed\"\n\
         [[group]]\nselect = { plane = { point = [0, 0, 1], normal = [0, 0, 1] } }\nslide = { surface = \"top.obj\" }\n\
         [[group]]\nselect = { sphere = { center = [0.5, 0.5, 0.5], radius = 0.2 } }\nmotion = { translate = [0.05, 0.05, 0.05] }\n",
    )
    .expect("spec");
    let input = examples().join("hole3d/block_with_cavity.msh");
    let out = dir.path().join("out.vtu");
    let r = morph_run(&input, &out, &dir.path().join("motion.toml"), &[]);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let registry = Registry::default();
    let before = registry.read(&input, None).expect("in");
    let after = registry.read(&out, None).expect("out");
    let mut outside = 0;
    let mut moved = 0;
    for (p, q) in before.points().iter().zip(after.points()) {
        if (p[2] - 1.0).abs() < 1e-9 {
            assert!(
                (q[2] - 1.0).abs() < 1e-12,
                "a top node left the surface: {q:?}"
            );
            if p[0] > 0.7 || p[1] > 0.7 {
                // Past the triangles' edge: on their plane, not pulled back to the edge.
                outside += 1;
                assert!(q[0] > 0.65 || q[1] > 0.65, "{p:?} -> {q:?}");
            }
            if dist(*p, *q) > 1e-6 {
                moved += 1;
            }
        }
    }
    assert!(
        outside > 20 && moved > 10,
        "{outside} outside, {moved} moved"
    );
}

#[test]
fn a_fluent_case_comes_back_with_only_its_coordinates_changed() {
    let dir = tempfile::tempdir().expect("tmp");
    let mesh = examples().join("hole3d/block_with_cavity.msh");
    for format in ["ascii", "binary"] {
        let case = dir.path().join(format!("case_{format}.cas"));
        let r = run(&[
            "convert".as_ref(),
            mesh.as_os_str(),
            case.as_os_str(),
            "-O".as_ref(),
            format!("format={format}").as_ref(),
        ]);
        assert!(r.status.success());
        // A settings section this reader does not model must survive untouched.
        let mut data = std::fs::read(&case).expect("case");
        let settings = b"(37 (\n(relaxation-factor/pressure . 0.3)\n(\"quoted ) text\" #t)))\n";
        data.extend_from_slice(settings);
        std::fs::write(&case, &data).expect("case");
        let out = dir.path().join(format!("morphed_{format}.cas"));
        let r = morph_run(&case, &out, &examples().join("hole3d/motion.toml"), &[]);
        assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
        let after = std::fs::read(&out).expect("morphed");
        assert!(
            after.ends_with(settings),
            "{format}: the settings section changed"
        );
        if format == "binary" {
            assert_eq!(
                after.len(),
                data.len(),
                "binary coordinates keep their size"
            );
        }
        let a = meshmorph_fluent::read_fluent(&data).expect("before");
        let b = meshmorph_fluent::read_fluent(&after).expect("after");
        assert_eq!(a.faces, b.faces, "{format}: faces");
        // Zones alike but for the line they start on (binary data holds '\n' bytes).
        let cells = |m: &meshmorph_fluent::FluentMesh| {
            m.cell_zones
                .iter()
                .map(|z| (z.id, z.first, z.last, z.element_type))
                .collect::<Vec<_>>()
        };
        let faces = |m: &meshmorph_fluent::FluentMesh| {
            m.face_zones
                .iter()
                .map(|z| (z.id, z.first, z.last, z.bc_type, z.table.clone()))
                .collect::<Vec<_>>()
        };
        assert_eq!(cells(&a), cells(&b));
        assert_eq!(faces(&a), faces(&b));
        assert_eq!(a.zone_names, b.zone_names);
        let (s, c) = 20f64.to_radians().sin_cos();
        let mut cavity = 0;
        for (p, q) in a.nodes.iter().zip(&b.nodes) {
            if (dist(*p, [0.5; 3]) - 0.2).abs() < 1e-6 {
                cavity += 1;
                let (x, y) = (p[0] - 0.5, p[1] - 0.5);
                let want = [0.5 + c * x - s * y + 0.05, 0.5 + s * x + c * y, p[2]];
                assert!(dist(*q, want) < 1e-12, "{format}");
            }
        }
        assert!(cavity > 50);
        // Everything outside the node sections is byte for byte the same.
        let outside = |d: &[u8], m: &meshmorph_fluent::FluentMesh| -> Vec<u8> {
            let mut v = Vec::new();
            let mut at = 0;
            let mut bodies: Vec<(usize, usize)> =
                m.node_zones.iter().filter_map(|z| z.body).collect();
            bodies.sort();
            for (s, e) in bodies {
                v.extend_from_slice(&d[at..s]);
                at = e;
            }
            v.extend_from_slice(&d[at..]);
            v
        };
        assert_eq!(outside(&data, &a), outside(&after, &b), "{format}");
    }
}

#[test]
fn the_corpus_fluent_24_case_keeps_every_section_but_its_nodes() {
    let corpus = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../shared/corpus/fluent");
    if !corpus.is_dir() {
        eprintln!("skipped: ../shared/corpus is not present beside this checkout");
        return;
    }
    let dir = tempfile::tempdir().expect("tmp");
    let case = corpus.join("wedge_cylinder.cas");
    // The inlet face (z = -0.03619) fixed, the outlet face (z = 0.00639) pushed 1 mm in x.
    let spec = dir.path().join("motion.toml");
    std::fs::write(
        &spec,
        "[[group]]\nselect = { plane = { point = [0, 0, -0.03619], normal = [0, 0, 1], tolerance = 1e-6 } }\nmotion = \"fixed\"\n\
         [[group]]\nselect = { plane = { point = [0, 0, 0.00639], normal = [0, 0, 1], tolerance = 1e-6 } }\nmotion = { translate = [0.001, 0, 0] }\n",
    )
    .expect("spec");
    let out = dir.path().join("morphed.cas");
    let r = run(&[
        "morph".as_ref(),
        case.as_os_str(),
        "-o".as_ref(),
        out.as_os_str(),
        "--motion".as_ref(),
        spec.as_os_str(),
        "--report".as_ref(),
        dir.path().join("r.json").as_os_str(),
    ]);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let before = std::fs::read(&case).expect("case");
    let after = std::fs::read(&out).expect("morphed");
    let a = meshmorph_fluent::read_fluent(&before).expect("before");
    let b = meshmorph_fluent::read_fluent(&after).expect("after");
    let strip = |d: &[u8], m: &meshmorph_fluent::FluentMesh| -> Vec<u8> {
        let (s, e) = m.node_zones[0].body.expect("one node zone with a body");
        [&d[..s], &d[e..]].concat()
    };
    assert_eq!(
        strip(&before, &a),
        strip(&after, &b),
        "only the node section may change"
    );
    let moved = a
        .nodes
        .iter()
        .zip(&b.nodes)
        .filter(|(p, q)| dist(**p, **q) > 1e-9)
        .count();
    let pushed = a
        .nodes
        .iter()
        .zip(&b.nodes)
        .filter(|(p, q)| (p[2] - 0.00639).abs() < 1e-6 && (q[0] - p[0] - 0.001).abs() < 1e-12)
        .count();
    assert!(
        pushed >= 12 && moved > pushed,
        "{pushed} pushed, {moved} moved"
    );
    let report: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.path().join("r.json")).expect("report"))
            .expect("json");
    assert_eq!(report["quality_after"]["inverted"], 0);
}

/// Transfinite interpolation of a bump on a structured channel (legacy
/// STRUCTURED_GRID in, .vts out): with the other walls still and the bump vertical,
/// TFI is u_y = (1 - y) h(x) on this grid of unit height (arc length along each
/// vertical line is y), u_x = 0; the lattice survives the round trip.
#[test]
fn tfi_blends_a_bump_into_a_structured_channel() {
    let dir = tempfile::tempdir().expect("tmp");
    let out = dir.path().join("channel.vts");
    let input = examples().join("tfi_channel/channel.vtk");
    let result = morph_run(
        &input,
        &out,
        &examples().join("tfi_channel/motion.toml"),
        &["--method", "tfi"],
    );
    assert!(
        result.status.success(),
        "{}",
        String::from_utf8_lossy(&result.stderr)
    );
    let registry = Registry::default();
    let before = registry.read(&input, None).expect("input");
    let after = registry.read(&out, None).expect("output");
    assert_eq!(after.structure(), Some([41, 16, 1]));
    let bump = |x: f64| {
        if (0.5..=1.5).contains(&x) {
            0.1 * (std::f64::consts::PI * (x - 0.5)).sin().powi(2)
        } else {
            0.0
        }
    };
    for (p, q) in before.points().iter().zip(after.points()) {
        let want = [p[0], p[1] + (1.0 - p[1]) * bump(p[0]), 0.0];
        assert!(dist(*q, want) < 1e-12, "{p:?} -> {q:?}, not {want:?}");
    }
    // TFI needs a lattice: an unstructured mesh is refused with a reason.
    let refused = morph_run(
        &examples().join("hole2d/plate_with_hole.msh"),
        &dir.path().join("no.vtu"),
        &examples().join("hole2d/motion.toml"),
        &["--method", "tfi"],
    );
    assert_eq!(refused.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&refused.stderr).contains("structured grid"));
}

/// A Fluent case morphed to another `.msh` stays a Fluent case (Gmsh also writes
/// `.msh`; the input's format wins), and motion out of a 2D case's plane, which it
/// cannot hold, is said on stderr rather than dropped silently.
#[test]
fn a_fluent_msh_stays_fluent_and_out_of_plane_motion_is_reported() {
    let elbow = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../shared/corpus/fluent/elbow.msh");
    if !elbow.exists() {
        eprintln!("skipped: no ../shared/corpus");
        return;
    }
    let dir = tempfile::tempdir().expect("tmp");
    let spec = dir.path().join("up.toml");
    std::fs::write(
        &spec,
        "[[group]]\nselect = { all_boundary = true }\nmotion = { translate = [0.0, 0.0, 0.01] }\n",
    )
    .expect("spec");
    let out = dir.path().join("elbow_morphed.msh");
    let run = morph_run(&elbow, &out, &spec, &[]);
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let text = std::fs::read(&out).expect("out");
    assert!(text.starts_with(b"(1 \"TGrid 2D"), "not the Fluent case");
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert!(
        stderr.contains("out-of-plane motion of 537 nodes"),
        "{stderr}"
    );
}

/// Issue 19: a morphed VTK output carries each node's move as the point vector
/// `displacement`, which pyvista reads as output minus input points.
#[test]
fn morphed_vtu_carries_the_displacement_vector() {
    let dir = tempfile::tempdir().expect("tmp");
    let input = examples().join("hole2d/plate_with_hole.msh");
    let out = dir.path().join("out.vtu");
    let status = Command::new(env!("CARGO_BIN_EXE_meshmorph"))
        .arg("morph")
        .arg(&input)
        .arg("-o")
        .arg(&out)
        .arg("--motion")
        .arg(examples().join("hole2d/motion.toml"))
        .status()
        .expect("run");
    assert!(status.success());
    let morphed = Registry::default().read(&out, None).expect("out");
    let d = morphed
        .point_field("displacement")
        .expect("a displacement field");
    assert_eq!(d.components, 3);
    let original = Registry::default().read(&input, None).expect("input");
    let moved = (0..original.points().len())
        .filter(|&i| (0..3).any(|k| d.values.get_f64(3 * i + k) != 0.0))
        .count();
    assert!(moved > 10, "{moved} nodes moved");
    let python = std::env::var("MESHMORPH_ORACLE_PYTHON")
        .map(PathBuf::from)
        .ok()
        .or_else(|| {
            let venv = examples().join("../.venv/bin/python");
            venv.exists().then_some(venv)
        });
    let Some(python) = python else { return };
    // pyvista: the array is the output's points minus the input's (VTU of the input
    // written by us, read by VTK too).
    let before = dir.path().join("in.vtu");
    Registry::default()
        .write(
            &original,
            &before,
            None,
            &meshmorph_core::WriteOptions::new(),
        )
        .expect("input as vtu");
    let code = format!(
        "import numpy as np, pyvista as pv\n\
         a = pv.read({:?}); b = pv.read({:?})\n\
         d = np.asarray(b.point_data['displacement'])\n\
         print(float(np.abs(d - (b.points - a.points)).max()), float(np.abs(d).max()))",
        before.display().to_string(),
        out.display().to_string()
    );
    let r = Command::new(python)
        .arg("-c")
        .arg(code)
        .output()
        .expect("python");
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let text = String::from_utf8_lossy(&r.stdout);
    let v: Vec<f64> = text
        .split_whitespace()
        .filter_map(|x| x.parse().ok())
        .collect();
    assert_eq!(v.len(), 2, "{text}");
    assert!(v[0] < 1e-12 && v[1] > 0.0, "{text}");
}

/// Every example's README shows its case before and after: both pictures exist,
/// are 480x360 PNGs (as scripts/example_pictures.sh draws them) and differ (the
/// morph moved something in sight).
#[test]
fn every_example_readme_shows_before_and_after() {
    let examples = Path::new(env!("CARGO_MANIFEST_DIR")).join("../examples");
    let mut seen = 0;
    for entry in std::fs::read_dir(&examples).expect("examples") {
        let dir = entry.expect("entry").path();
        if !dir.is_dir() {
            continue;
        }
        let readme = std::fs::read_to_string(dir.join("README.md"))
            .unwrap_or_else(|_| panic!("{} has a README.md", dir.display()));
        let mut pixels = Vec::new();
        for stage in ["before", "after"] {
            assert!(
                readme.contains(&format!("]({stage}.png)")),
                "{}",
                dir.display()
            );
            let bytes = std::fs::read(dir.join(format!("{stage}.png"))).expect("picture");
            let decoder = png::Decoder::new(bytes.as_slice());
            let mut reader = decoder.read_info().expect("png");
            let mut buf = vec![0; reader.output_buffer_size()];
            let info = reader.next_frame(&mut buf).expect("frame");
            assert_eq!((info.width, info.height), (480, 360), "{}", dir.display());
            buf.truncate(info.buffer_size());
            pixels.push(buf);
        }
        assert_ne!(pixels[0], pixels[1], "{}: the morph shows", dir.display());
        seen += 1;
    }
    assert_eq!(seen, 8);
}

//! Issue 18's command line for scripts: `--quiet`, `-` for every report option,
//! shell completions and the manual page.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn run(dir: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_meshmorph"))
        .current_dir(dir)
        .args(args)
        .output()
        .expect("run")
}

fn plate() -> tempfile::TempDir {
    let dir = tempfile::tempdir().expect("tempdir");
    std::fs::copy(
        root().join("fixtures/plate_spcd.bdf"),
        dir.path().join("p.bdf"),
    )
    .expect("copy");
    dir
}

#[test]
fn quiet_says_only_errors_and_warnings() {
    let dir = plate();
    let loud = run(dir.path(), &["morph", "p.bdf", "-o", "a.vtu"]);
    assert!(String::from_utf8_lossy(&loud.stderr).contains("quality before"));
    for flag in ["--quiet", "-q"] {
        let o = run(dir.path(), &["morph", "p.bdf", "-o", "b.vtu", flag]);
        assert_eq!(o.status.code(), Some(0));
        assert!(
            o.stderr.is_empty(),
            "{}",
            String::from_utf8_lossy(&o.stderr)
        );
        assert!(dir.path().join("b.vtu").exists());
        let o = run(dir.path(), &[flag, "convert", "p.bdf", "c.vtu"]);
        assert!(
            o.stderr.is_empty(),
            "{}",
            String::from_utf8_lossy(&o.stderr)
        );
    }
    // Errors are still said.
    let o = run(dir.path(), &["convert", "missing.bdf", "d.vtu", "--quiet"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("missing.bdf"));
}

#[test]
fn every_report_option_takes_a_dash_for_standard_output() {
    let dir = plate();
    let o = run(dir.path(), &["audit", "p.bdf", "--csv", "-"]);
    assert_eq!(o.status.code(), Some(0));
    let csv = String::from_utf8(o.stdout).expect("utf-8");
    assert!(
        csv.starts_with("path,status,cells,inverted,measure"),
        "{csv}"
    );
    assert!(csv.lines().count() > 3, "one row per measure");
    let o = run(dir.path(), &["audit", "p.bdf", "--html", "-"]);
    assert!(String::from_utf8_lossy(&o.stdout).starts_with("<!DOCTYPE html>"));
    // Two reports cannot share standard output.
    let o = run(dir.path(), &["audit", "p.bdf", "--csv", "-", "--json", "-"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("standard output"));
    assert!(!dir.path().join("-").exists());
}

#[test]
fn completions_and_the_manual_page() {
    let dir = plate();
    for (shell, marker) in [
        ("bash", "_meshmorph()"),
        ("zsh", "#compdef meshmorph"),
        ("fish", "complete -c meshmorph"),
        ("powershell", "Register-ArgumentCompleter"),
    ] {
        let o = run(dir.path(), &["completions", shell]);
        assert_eq!(o.status.code(), Some(0), "{shell}");
        let text = String::from_utf8_lossy(&o.stdout);
        assert!(
            text.contains(marker),
            "{shell}: {}",
            &text[..text.len().min(200)]
        );
        assert!(text.contains("morph") && text.contains("audit"), "{shell}");
    }
    let o = run(dir.path(), &["man"]);
    let page = String::from_utf8_lossy(&o.stdout);
    assert!(
        page.starts_with(".ie") || page.contains(".TH meshmorph 1"),
        "{}",
        &page[..200]
    );
    assert!(
        page.contains(".TH meshmorph-morph"),
        "a page per subcommand"
    );
    // roff writes '-' as '\-'.
    assert!(
        page.contains("motion\\-spec.md"),
        "morph's help is in its page"
    );
}

#[test]
fn dry_run_writes_the_groups_and_solves_nothing() {
    let dir = tempfile::tempdir().expect("tempdir");
    let o = run(
        dir.path(),
        &[
            "morph",
            root()
                .join("examples/hole2d/plate_with_hole.msh")
                .to_str()
                .expect("path"),
            "-o",
            "dry.vtu",
            "--motion",
            root()
                .join("examples/hole2d/motion.toml")
                .to_str()
                .expect("path"),
            "--dry-run",
        ],
    );
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(0), "{stderr}");
    assert!(
        stderr.contains("group 2 (sphere): 12 nodes, 12 moved by it"),
        "{stderr}"
    );
    assert!(
        !stderr.contains("quality after"),
        "nothing solved: {stderr}"
    );
    let mesh = meshmorph_io::Registry::default()
        .read(&dir.path().join("dry.vtu"), None)
        .expect("read");
    let groups = mesh.point_field("group").expect("the group array");
    let count = |g: f64| {
        (0..groups.values.len())
            .filter(|&i| groups.values.get_f64(i) == g)
            .count()
    };
    assert_eq!(count(2.0), 12, "the hole's nodes");
    assert_eq!(count(1.0), 58, "the outer edge's");
    assert_eq!(count(0.0), mesh.points().len() - 70, "free nodes");
    // The points did not move.
    let before = meshmorph_io::Registry::default()
        .read(&root().join("examples/hole2d/plate_with_hole.msh"), None)
        .expect("read");
    assert_eq!(before.points(), mesh.points());
}

#[test]
fn options_the_method_does_not_use_are_warned_about() {
    let dir = plate();
    let o = run(
        dir.path(),
        &[
            "morph", "p.bdf", "-o", "x.vtu", "--method", "elastic", "--kernel", "cubic", "-q",
        ],
    );
    assert_eq!(o.status.code(), Some(0));
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(
        stderr.contains("warning: --kernel does not apply to --method elastic"),
        "{stderr}"
    );
    let o = run(
        dir.path(),
        &[
            "morph", "p.bdf", "-o", "y.vtu", "--kernel", "cubic", "--nu", "0.2", "-q",
        ],
    );
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(!stderr.contains("--kernel"), "rbf uses --kernel: {stderr}");
    assert!(
        stderr.contains("--nu does not apply to --method rbf"),
        "{stderr}"
    );
}

#[test]
fn an_included_file_is_audited_once_as_part_of_its_deck() {
    let dir = tempfile::tempdir().expect("tempdir");
    let d = dir.path();
    std::fs::create_dir(d.join("decks")).expect("dir");
    std::fs::write(
        d.join("decks/geom.bdf"),
        "GRID,1,,0.,0.,0.\nGRID,2,,1.,0.,0.\nGRID,3,,0.,1.,0.\n",
    )
    .expect("include");
    std::fs::write(
        d.join("decks/main.bdf"),
        "BEGIN BULK\nINCLUDE 'geom.bdf'\nCTRIA3,1,1,1,2,3\nENDDATA\n",
    )
    .expect("main");
    let o = run(d, &["audit", "decks", "--json", "-"]);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let report: serde_json::Value = serde_json::from_slice(&o.stdout).expect("json");
    let files = report["files"].as_array().expect("files");
    assert_eq!(files.len(), 1, "{report}");
    assert!(files[0]["path"]
        .as_str()
        .is_some_and(|p| p.ends_with("main.bdf")));
    assert!(String::from_utf8_lossy(&o.stderr).contains("geom.bdf: audited as part of"));
}

#[test]
fn audits_keep_volume_cells_and_boundary_faces_apart() {
    // One unit hexahedron and one of its faces as a (stretched-looking) boundary
    // quad: the hexahedron has no aspect_ratio in VTK, the quad does.
    let dir = tempfile::tempdir().expect("tempdir");
    let d = dir.path();
    std::fs::write(
        d.join("hex.vtk"),
        "# vtk DataFile Version 4.2\nhex\nASCII\nDATASET UNSTRUCTURED_GRID\nPOINTS 8 double\n\
         0 0 0\n2 0 0\n2 1 0\n0 1 0\n0 0 1\n2 0 1\n2 1 1\n0 1 1\n\
         CELLS 2 14\n8 0 1 2 3 4 5 6 7\n4 0 1 2 3\nCELL_TYPES 2\n12\n9\n",
    )
    .expect("mesh");
    let audit = |extra: &[&str]| -> serde_json::Value {
        let mut args = vec![
            "audit",
            "hex.vtk",
            "--metrics",
            "aspect_ratio,scaled_jacobian",
            "--json",
            "-",
        ];
        args.extend(extra);
        let o = run(d, &args);
        assert_eq!(
            o.status.code(),
            Some(0),
            "{}",
            String::from_utf8_lossy(&o.stderr)
        );
        serde_json::from_slice(&o.stdout).expect("json")
    };
    let volume = audit(&[]);
    let m = &volume["files"][0]["metrics"];
    assert_eq!(m["scaled_jacobian"]["cells"], 1, "the hexahedron only: {m}");
    assert_eq!(
        m["aspect_ratio"]["cells"], 0,
        "no boundary quad's aspect ratio: {m}"
    );
    assert!(m.get("aspect_ratio:boundary").is_none());
    let all = audit(&["--cells", "all"]);
    let m = &all["files"][0]["metrics"];
    assert_eq!(m["scaled_jacobian"]["cells"], 1);
    assert_eq!(m["aspect_ratio:boundary"]["cells"], 1, "{m}");
    // VTK's quad aspect ratio of a 2 x 1 rectangle: max edge * perimeter / (4 area).
    assert!(
        (m["aspect_ratio:boundary"]["max"].as_f64().expect("max") - 1.5).abs() < 1e-9,
        "{m}"
    );
}

#[test]
fn the_html_report_marks_ranges_and_failing_rows() {
    let dir = tempfile::tempdir().expect("tempdir");
    let d = dir.path();
    // A unit square and a sheared quad.
    std::fs::write(
        d.join("quads.vtk"),
        "# vtk DataFile Version 4.2\nq\nASCII\nDATASET UNSTRUCTURED_GRID\nPOINTS 8 double\n\
         0 0 0\n1 0 0\n1 1 0\n0 1 0\n2 0 0\n3 0 0\n5 1 0\n4 1 0\n\
         CELLS 2 10\n4 0 1 2 3\n4 4 5 6 7\nCELL_TYPES 2\n9\n9\n",
    )
    .expect("mesh");
    let page = |extra: &[&str]| -> String {
        let mut args = vec![
            "audit",
            "quads.vtk",
            "--metrics",
            "scaled_jacobian",
            "--html",
            "-",
        ];
        args.extend(extra);
        String::from_utf8(run(d, &args).stdout).expect("utf-8")
    };
    let plain = page(&[]);
    assert!(
        plain.contains("<td class=\"l\">[0.3000, 1.000]</td>"),
        "the acceptable range"
    );
    assert!(
        plain.contains("lowest: "),
        "within the range the extremes are not 'worst'"
    );
    assert!(!plain.contains("<tr class=\"failed\">"));
    let failing = page(&["--fail-if", "scaled_jacobian<0.9"]);
    assert!(
        failing.contains("<tr class=\"failed\"><td class=\"l\">scaled_jacobian</td>"),
        "the failing measure's row is marked"
    );
    assert!(
        failing.contains("worst: 1: "),
        "the sheared quad is the worst"
    );
}

#[test]
fn a_morph_off_a_terminal_says_each_phase() {
    let dir = tempfile::tempdir().expect("tempdir");
    let o = run(
        dir.path(),
        &[
            "morph",
            root()
                .join("examples/hole3d/block_with_cavity.msh")
                .to_str()
                .expect("path"),
            "-o",
            "out.vtu",
            "--motion",
            root()
                .join("examples/hole3d/motion.toml")
                .to_str()
                .expect("path"),
        ],
    );
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(0), "{stderr}");
    let phases: Vec<&str> = stderr
        .lines()
        .filter(|l| l.starts_with("step ") || l.starts_with("writing "))
        .map(|l| l.split(" (").next().unwrap_or(l))
        .collect();
    assert_eq!(
        phases,
        [
            "step 1/2: fit",
            "step 1/2: evaluate",
            "step 1/2: done",
            "step 2/2: fit",
            "step 2/2: evaluate",
            "step 2/2: done",
            "writing out.vtu"
        ],
        "{stderr}"
    );
}

#[test]
fn a_long_dense_fit_is_announced_with_the_faster_choices() {
    // A 26^3 hexahedral cube: 4,058 boundary nodes, all prescribed.
    let m = 27;
    let mut text = format!(
        "# vtk DataFile Version 4.2\ncube\nASCII\nDATASET UNSTRUCTURED_GRID\nPOINTS {} double\n",
        m * m * m
    );
    for k in 0..m {
        for j in 0..m {
            for i in 0..m {
                text.push_str(&format!("{i} {j} {k}\n"));
            }
        }
    }
    let n = m - 1;
    let at = |i: usize, j: usize, k: usize| (k * m + j) * m + i;
    text.push_str(&format!("CELLS {} {}\n", n * n * n, 9 * n * n * n));
    for k in 0..n {
        for j in 0..n {
            for i in 0..n {
                let c = [
                    at(i, j, k),
                    at(i + 1, j, k),
                    at(i + 1, j + 1, k),
                    at(i, j + 1, k),
                    at(i, j, k + 1),
                    at(i + 1, j, k + 1),
                    at(i + 1, j + 1, k + 1),
                    at(i, j + 1, k + 1),
                ];
                text.push_str(&format!("8 {}\n", c.map(|x| x.to_string()).join(" ")));
            }
        }
    }
    text.push_str(&format!(
        "CELL_TYPES {}\n{}",
        n * n * n,
        "12\n".repeat(n * n * n)
    ));
    let dir = tempfile::tempdir().expect("tempdir");
    std::fs::write(dir.path().join("cube.vtk"), text).expect("mesh");
    std::fs::write(
        dir.path().join("m.toml"),
        "[[group]]\nselect = { all_boundary = true }\nmotion = \"fixed\"\n",
    )
    .expect("spec");
    let args = [
        "morph",
        "cube.vtk",
        "-o",
        "dry.vtu",
        "--motion",
        "m.toml",
        "--dry-run",
    ];
    let o = run(dir.path(), &args);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(0), "{stderr}");
    assert!(
        stderr.contains("a dense RBF fit of 4058 sources"),
        "{stderr}"
    );
    assert!(
        stderr.contains("--method rbf-msa") && stderr.contains("--greedy"),
        "{stderr}"
    );
    // Greedy selection or RBF-MSA: no such note.
    let o = run(dir.path(), &[&args[..], &["--greedy", "1e-3"]].concat());
    assert!(!String::from_utf8_lossy(&o.stderr).contains("dense RBF fit"));
}

//! `meshmorph quality` and `meshmorph audit` through the binary: the arrays written
//! are the library's values cell by cell (the library itself is held to VTK by
//! tests/tests/oracle_quality.rs); an audit of a folder with a good, an inverted and
//! a broken mesh reports each as it should, with exit codes 0, 1 and 2; the HTML
//! report renders in headless Chromium with its script run.

use meshmorph_io::Registry;
use serde_json::Value;

#[allow(dead_code)]
mod common;
use common::{chromium, chromium_load, meshmorph, root, s};

#[test]
fn quality_writes_the_measures_as_cell_arrays() {
    let dir = tempfile::tempdir().expect("tmp");
    let input = root().join("examples/hole3d/block_with_cavity.msh");
    let out = dir.path().join("q.vtu");
    let r = meshmorph(&[
        "quality",
        s(&input),
        "-o",
        s(&out),
        "--metrics",
        "scaled_jacobian,aspect_ratio,non_orthogonality,area",
    ]);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let stderr = String::from_utf8_lossy(&r.stderr);
    assert!(
        stderr.contains("no cell of") && stderr.contains("area"),
        "{stderr}"
    );
    let registry = Registry::default();
    let mesh = registry.read(&input, None).expect("input");
    let written = registry.read(&out, None).expect("output");
    assert!(
        written.cell_field("area").is_none(),
        "a tet mesh has no area array"
    );
    let expected = meshmorph_quality::evaluate(
        &mesh,
        &["scaled_jacobian", "aspect_ratio", "non_orthogonality"],
    )
    .expect("measures");
    for (name, values) in expected {
        let f = written
            .cell_field(&name)
            .unwrap_or_else(|| panic!("{name} written"));
        assert_eq!(f.values.len(), values.len(), "{name}");
        for (i, v) in values.iter().enumerate() {
            let w = f.values.get_f64(i);
            assert!(
                (w - v).abs() <= 1e-12 * v.abs().max(1.0) || (w.is_nan() && v.is_nan()),
                "{name} cell {i}: written {w}, computed {v}"
            );
        }
    }
    // Unknown measures are a usage error, named.
    let bad = meshmorph(&["quality", s(&input), "-o", s(&out), "--metrics", "warp"]);
    assert_eq!(bad.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&bad.stderr).contains("`warp`"));
}

/// Two tets sharing a face; the second is listed inside out.
const TWO_TETS_ONE_INVERTED: &str = "# vtk DataFile Version 4.2
two tets
ASCII
DATASET UNSTRUCTURED_GRID
POINTS 5 double
0 0 0  1 0 0  0 1 0  0 0 1  1 1 1
CELLS 2 10
4 0 1 2 3
4 1 3 2 4
CELL_TYPES 2
10
10
";

fn audit_json(args: &[&str]) -> (Option<i32>, Value) {
    let mut all = vec!["audit"];
    all.extend_from_slice(args);
    all.extend(["--json", "-"]);
    let r = meshmorph(&all);
    let v: Value = serde_json::from_slice(&r.stdout).unwrap_or_else(|e| {
        panic!(
            "json ({e}): {}\n{}",
            String::from_utf8_lossy(&r.stdout),
            String::from_utf8_lossy(&r.stderr)
        )
    });
    (r.status.code(), v)
}

fn file<'a>(report: &'a Value, name: &str) -> &'a Value {
    report["files"]
        .as_array()
        .expect("files")
        .iter()
        .find(|f| f["path"].as_str().is_some_and(|p| p.ends_with(name)))
        .unwrap_or_else(|| panic!("{name} in the report"))
}

#[test]
fn audit_reports_good_inverted_and_broken_files() {
    let dir = tempfile::tempdir().expect("tmp");
    let d = dir.path();
    std::fs::create_dir(d.join("sub")).expect("sub");
    std::fs::copy(
        root().join("examples/hole2d/plate_with_hole.msh"),
        d.join("plate.msh"),
    )
    .expect("copy");
    std::fs::copy(
        root().join("fixtures/bracket.bdf"),
        d.join("sub/bracket.bdf"),
    )
    .expect("copy");
    std::fs::write(d.join("tets.vtk"), TWO_TETS_ONE_INVERTED).expect("write");
    std::fs::write(d.join("broken.vtu"), "<VTKFile type=\"UnstructuredGrid\"").expect("write");

    let (code, report) = audit_json(&[s(d), "--recursive"]);
    assert_eq!(code, Some(2), "an unreadable file gives 2: {report}");
    let summary = &report["summary"];
    assert_eq!(summary["files"], 4);
    assert_eq!(
        (
            summary["ok"].as_u64(),
            summary["failed"].as_u64(),
            summary["error"].as_u64()
        ),
        (Some(2), Some(1), Some(1))
    );
    let broken = file(&report, "broken.vtu");
    assert_eq!(broken["status"], "error");
    assert!(
        broken["error"]
            .as_str()
            .is_some_and(|e| e.contains("broken.vtu")),
        "{broken}"
    );

    let tets = file(&report, "tets.vtk");
    assert_eq!(tets["status"], "failed");
    assert_eq!(tets["inverted"], 1);
    assert_eq!(tets["inverted_ids"], serde_json::json!([1]));
    let sj = &tets["metrics"]["scaled_jacobian"];
    assert!(sj["min"].as_f64().is_some_and(|v| v < 0.0), "{sj}");
    assert_eq!(sj["worst"][0]["id"], 1, "the inverted tet is the worst");

    let plate = file(&report, "plate.msh");
    assert_eq!(plate["status"], "ok");
    assert_eq!(plate["cells"]["triangle"], 608);
    let m = &plate["metrics"]["min_angle"];
    let counts: u64 = m["histogram"]["counts"]
        .as_array()
        .expect("counts")
        .iter()
        .filter_map(Value::as_u64)
        .sum();
    assert_eq!(counts, 608, "the histogram holds every cell");
    assert_eq!(m["histogram"]["edges"].as_array().map(Vec::len), Some(21));
    let (lo, p50, hi) = (m["min"].as_f64(), m["p50"].as_f64(), m["max"].as_f64());
    assert!(
        lo <= p50 && p50 <= hi && lo.is_some_and(|v| v > 30.0),
        "{m}"
    );
    assert!(file(&report, "bracket.bdf")["status"] == "ok");

    // Without the broken file: a failed check gives 1.
    let (code, _) = audit_json(&[s(&d.join("tets.vtk")), s(&d.join("plate.msh"))]);
    assert_eq!(code, Some(1));
    // A good mesh gives 0, until a threshold it breaks.
    let (code, _) = audit_json(&[s(&d.join("plate.msh"))]);
    assert_eq!(code, Some(0));
    let (code, report) = audit_json(&[s(&d.join("plate.msh")), "--fail-if", "min_angle<40"]);
    assert_eq!(code, Some(1));
    let checks = report["files"][0]["failed_checks"].to_string();
    assert!(checks.contains("min_angle<40"), "{checks}");
    let bad = meshmorph(&[
        "audit",
        s(&d.join("plate.msh")),
        "--fail-if",
        "min_angle=40",
    ]);
    assert_eq!(bad.status.code(), Some(2));

    // CSV: a header and one row per file and measure defined on it.
    let csv = d.join("q.csv");
    let r = meshmorph(&[
        "audit",
        s(&d.join("plate.msh")),
        "--csv",
        s(&csv),
        "--metrics",
        "min_angle,area",
    ]);
    assert!(r.status.success());
    let text = std::fs::read_to_string(&csv).expect("csv");
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines.len(), 3, "{text}");
    assert!(
        lines[1].contains(",area,608,") || lines[2].contains(",area,608,"),
        "{text}"
    );
}

#[test]
fn html_report_renders_in_headless_chromium() {
    let Some(browser) = chromium() else {
        return;
    };
    let dir = tempfile::tempdir().expect("tmp");
    let d = dir.path();
    let html = d.join("report.html");
    std::fs::write(d.join("tets.vtk"), TWO_TETS_ONE_INVERTED).expect("write");
    std::fs::write(d.join("broken.vtu"), "not a mesh").expect("write");
    let plate = root().join("examples/hole2d/plate_with_hole.msh");
    let r = meshmorph(&[
        "audit",
        s(&plate),
        s(&d.join("tets.vtk")),
        s(&d.join("broken.vtu")),
        "--html",
        s(&html),
    ]);
    assert_eq!(r.status.code(), Some(2));
    let page = std::fs::read_to_string(&html).expect("html");
    assert!(
        !page.contains("http://") && !page.contains("https://"),
        "self-contained"
    );
    let loaded = chromium_load(&browser, &html, d, &["--dump-dom"]);
    assert!(loaded.console.is_empty(), "console: {:?}", loaded.console);
    let dom = loaded.dom;
    // The sorting script ran on every table: one files table and two with metrics.
    assert_eq!(
        dom.matches("data-ready=\"1\"").count(),
        3,
        "{}",
        &dom[..dom.len().min(2000)]
    );
    assert!(dom.contains("3 files: 1 ok, 1 failed, 1 unreadable"));
    assert!(
        dom.matches("<svg class=\"hist\"").count() >= 10,
        "histograms drawn"
    );
    let png = d.join("shot.png");
    chromium_load(
        &browser,
        &html,
        d,
        &[
            "--window-size=1200,900",
            &format!("--screenshot={}", png.display()),
        ],
    );
    let bytes = std::fs::read(&png).expect("screenshot");
    assert!(
        bytes.starts_with(b"\x89PNG") && bytes.len() > 10_000,
        "{} bytes",
        bytes.len()
    );
}

//! The scale issue's generated case (`scripts/make_large_case.py`) at its 100 k
//! size: VTK reads the same mesh we read, every cell has a positive scaled Jacobian
//! by VTK's measure (hexahedra and the tetrahedra split from them), the spec's box
//! holds the wing's whole surface and the CSV has a row for each of its nodes, and
//! the spec drives a morph that ends with no inverted cell and the tip moved by the
//! promised deflection, RBF-MSA's background refined to its tolerance and the
//! error left carried into the volume within its bound.

use std::collections::BTreeSet;
use std::path::Path;
use std::process::Command;

use meshmorph_io::Registry;
use meshmorph_tests::*;

fn generate(python: &Path, out: &Path, cells: &str) {
    let status = Command::new(python)
        .arg(root().join("scripts/make_large_case.py"))
        .arg(out)
        .args(["--scale", "100k", "--cells", cells])
        .status()
        .expect("run the generator");
    assert!(status.success(), "make_large_case.py failed");
}

/// The ids of the CSV's rows.
fn csv_ids(path: &Path) -> BTreeSet<u64> {
    std::fs::read_to_string(path)
        .expect("csv")
        .lines()
        .skip(1)
        .map(|l| l.split(',').next().unwrap_or("").parse().expect("an id"))
        .collect()
}

#[test]
fn the_generated_wing_case_is_valid_and_its_spec_covers_the_wing() {
    let Some(python) = oracle_python() else {
        return;
    };
    let dir = tempfile::tempdir().expect("tmp");
    let registry = Registry::default();
    for (cells, count) in [("hex", 92_502usize), ("tet", 6 * 92_502)] {
        let out = dir.path().join(cells);
        generate(&python, &out, cells);
        let vtu = out.join("wing.vtu");
        let mesh = registry.read(&vtu, None).expect("read");
        assert_eq!(mesh.points().len(), 106_932, "{cells}: nodes");
        assert_eq!(mesh.cell_count(), count, "{cells}: cells");
        let pv = oracle(&python, "pyvista", std::slice::from_ref(&vtu));
        assert_matches_pyvista(cells, &mesh, entry(&pv, &vtu), 0.0);
        let sj = floats(
            &oracle(&python, "quality", &[vtu.clone(), "scaled_jacobian".into()])
                ["scaled_jacobian"],
        );
        let least = sj.iter().copied().fold(f64::INFINITY, f64::min);
        assert!(least > 0.0, "{cells}: VTK's least scaled Jacobian {least}");
        // The boundary nodes off the box's faces are the wing's: every one has a row.
        let rows = csv_ids(&out.join("wing_motion.csv"));
        let on_box = |p: &[f64; 3]| {
            p[0].abs() < 1e-12
                || (p[0] - 8.0).abs() < 1e-12
                || (p[1].abs() - 3.0).abs() < 1e-12
                || p[2].abs() < 1e-12
                || (p[2] - 4.0).abs() < 1e-12
        };
        let wing: BTreeSet<u64> = meshmorph_core::surface::boundary_faces(&mesh)
            .into_iter()
            .flatten()
            .filter(|&n| !on_box(&mesh.points()[n]))
            .map(|n| n as u64 + 1)
            .collect();
        assert!(wing.len() > 3_000, "{cells}: {} wing nodes", wing.len());
        assert!(wing.is_subset(&rows), "{cells}: a wing node without a row");
    }
    // The spec drives a morph: no inverted cell, the tip's trailing edge up by the
    // tip deflection and its twist. (The CLI's binary, which a workspace test run
    // builds: this crate is not the CLI's.)
    let binary = root().join("target/debug/meshmorph");
    if !binary.exists() {
        eprintln!("skipped the morph: no {}", binary.display());
        return;
    }
    let hex = dir.path().join("hex");
    let morph = |out: &Path, extra: &[&str]| {
        let report = out.with_extension("json");
        let run = Command::new(&binary)
            .args(["morph", "--method", "rbf-msa", "--motion"])
            .arg(hex.join("motion.toml"))
            .arg(hex.join("wing.vtu"))
            .arg("-o")
            .arg(out)
            .arg("--report")
            .arg(&report)
            .args(extra)
            .output()
            .expect("run meshmorph");
        let said = String::from_utf8_lossy(&run.stderr).to_string();
        assert!(run.status.success(), "{said}");
        assert!(said.contains("inverted cells 0 of 92502"), "{said}");
        let report: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&report).expect("report")).expect("json");
        report
    };
    let morphed = hex.join("morphed.vtu");
    let report = morph(&morphed, &[]);
    // The background refined to 1% of the largest displacement (0.2 of bending and
    // the twist's share), and the correction's radius from what error is left:
    // 135/64 (Wendland C2's steepest slope) times it over the 10% strain bound.
    let error = report["max_source_error"].as_f64().expect("error");
    let largest = report["max_displacement"].as_f64().expect("largest");
    assert!(
        error > 0.0 && error <= 1e-2 * largest,
        "{error} of {largest}"
    );
    let radius = report["correction_radius"].as_f64().expect("radius");
    assert!(
        (radius - 135.0 / 64.0 * error / 0.1).abs() < 1e-12 * radius,
        "{radius}"
    );
    assert_eq!(report["final_source_error"], 0.0);
    // Without the correction every node but the sources lands where the field put
    // it: the correction is what differs, never more than the largest error, and
    // not zero.
    let plain = hex.join("plain.vtu");
    morph(&plain, &["--residual-correction", "off"]);
    let corrected = registry.read(&morphed, None).expect("corrected");
    let uncorrected = registry.read(&plain, None).expect("plain");
    let mut largest_change: f64 = 0.0;
    for (p, q) in corrected.points().iter().zip(uncorrected.points()) {
        let change = ((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2) + (p[2] - q[2]).powi(2)).sqrt();
        largest_change = largest_change.max(change);
    }
    assert!(
        largest_change > 0.1 * error && largest_change <= error * (1.0 + 1e-9),
        "the correction moved a node by {largest_change}, the error {error}"
    );
    let before = registry.read(&hex.join("wing.vtu"), None).expect("before");
    let after = registry.read(&morphed, None).expect("after");
    // The tip's trailing edge, upper side: the wing's node at the tip of largest x,
    // then y.
    let rows = csv_ids(&hex.join("wing_motion.csv"));
    let tip = (0..before.points().len())
        .filter(|&n| rows.contains(&(n as u64 + 1)) && (before.points()[n][2] - 2.0).abs() < 1e-12)
        .max_by(|&a, &b| {
            let (p, q) = (before.points()[a], before.points()[b]);
            (p[0], p[1]).partial_cmp(&(q[0], q[1])).expect("finite")
        })
        .expect("a tip node");
    let (p, q) = (before.points()[tip], after.points()[tip]);
    // 0.2 up, less the twist's drop of the trailing edge 0.75 chords (0.375) behind
    // the quarter-chord line: 0.375 sin 5 degrees, and the half-thickness's turn.
    let expected = 0.2 - 0.375 * 5f64.to_radians().sin() + p[1] * (5f64.to_radians().cos() - 1.0);
    assert!(
        (q[1] - p[1] - expected).abs() < 1e-9,
        "tip dy {} against {expected}",
        q[1] - p[1]
    );
}

//! Free-form deformation against its formula computed by numpy and scipy
//! (`scripts/oracle.py ffd`): `meshmorph morph --method ffd` on gmsh's block with a
//! cavity, with two boxes (an axis-aligned Bernstein lattice, and a turned box with
//! B-spline blending) that overlap, moves every node by the boxes' summed map to
//! 1e-12 and leaves the nodes outside both where they were; `ffd+rbf` puts the
//! boundary nodes in a box where the box's map does and fits the rest.

use std::path::Path;
use std::process::Command;

use meshmorph_io::Registry;
use meshmorph_tests::*;

const SPEC: &str = r#"
[[group]]
select = { all_boundary = true }
motion = "fixed"

[[ffd]]
box = [0.1, 0.15, 0.2, 0.8, 0.9, 0.75]
lattice = [2, 3, 1]
moves = [
  { at = [1, 1, 0], by = [0.02, -0.01, 0.05] },
  { at = [1, 2, 1], by = [0.0, 0.03, -0.02] },
  { at = [2, 3, 1], by = [0.01, 0.01, 0.01] },
]

[[ffd]]
origin = [0.5, 0.05, 0.1]
axes = [[1, 1, 0], [-1, 1, 0], [0, 0, 3]]
lengths = [0.5, 0.4, 0.7]
lattice = [5, 4, 3]
blending = "bspline"
moves = [
  { at = [2, 2, 1], by = [0.0, 0.0, 0.04] },
  { at = [4, 1, 2], by = [-0.03, 0.02, 0.0] },
  { at = [1, 3, 3], by = [0.01, 0.0, 0.02] },
]
"#;

/// The boxes as the oracle reads them (the spec's, written out).
fn oracle_case(points: &[[f64; 3]]) -> serde_json::Value {
    serde_json::json!({
        "points": points,
        "boxes": [
            {
                "origin": [0.1, 0.15, 0.2],
                "axes": [[1, 0, 0], [0, 1, 0], [0, 0, 1]],
                "lengths": [0.7, 0.75, 0.55],
                "lattice": [2, 3, 1],
                "moves": [
                    {"at": [1, 1, 0], "by": [0.02, -0.01, 0.05]},
                    {"at": [1, 2, 1], "by": [0.0, 0.03, -0.02]},
                    {"at": [2, 3, 1], "by": [0.01, 0.01, 0.01]},
                ],
            },
            {
                "origin": [0.5, 0.05, 0.1],
                "axes": [[1, 1, 0], [-1, 1, 0], [0, 0, 3]],
                "lengths": [0.5, 0.4, 0.7],
                "lattice": [5, 4, 3],
                "blending": "bspline",
                "moves": [
                    {"at": [2, 2, 1], "by": [0.0, 0.0, 0.04]},
                    {"at": [4, 1, 2], "by": [-0.03, 0.02, 0.0]},
                    {"at": [1, 3, 3], "by": [0.01, 0.0, 0.02]},
                ],
            },
        ],
    })
}

/// `meshmorph morph` of gmsh's block with a cavity by `method` and `dir`'s
/// ffd.toml, written to `dir`/`output`, with `extra` flags.
fn morph(
    binary: &Path,
    dir: &Path,
    method: &str,
    extra: &[&str],
    output: &str,
) -> std::process::Output {
    Command::new(binary)
        .args(["morph", "--method", method, "--motion"])
        .arg(dir.join("ffd.toml"))
        .arg(root().join("examples/hole3d/block_with_cavity.msh"))
        .arg("-o")
        .arg(dir.join(output))
        .args(extra)
        .output()
        .expect("run meshmorph")
}

fn run(binary: &Path, dir: &Path, method: &str) -> Vec<[f64; 3]> {
    let out = dir.join(format!("{method}.vtu"));
    let run = morph(binary, dir, method, &[], &format!("{method}.vtu"));
    let said = String::from_utf8_lossy(&run.stderr);
    assert!(run.status.success(), "{method}: {said}");
    Registry::default()
        .read(&out, None)
        .expect("read")
        .points()
        .to_vec()
}

#[test]
fn ffd_moves_every_node_by_the_formula() {
    let Some(python) = oracle_python() else {
        return;
    };
    let binary = root().join("target/debug/meshmorph");
    if !binary.exists() {
        eprintln!("skipped: no {}", binary.display());
        return;
    }
    let dir = tempfile::tempdir().expect("tmp");
    std::fs::write(dir.path().join("ffd.toml"), SPEC).expect("spec");
    let mesh = Registry::default()
        .read(&root().join("examples/hole3d/block_with_cavity.msh"), None)
        .expect("mesh");
    let before = mesh.points().to_vec();
    let case = dir.path().join("case.json");
    std::fs::write(&case, oracle_case(&before).to_string()).expect("case");
    let want: Vec<[f64; 3]> = floats(&oracle(&python, "ffd", &[case]))
        .chunks(3)
        .map(|r| [r[0], r[1], r[2]])
        .collect();
    assert_eq!(want.len(), before.len());

    let after = run(&binary, dir.path(), "ffd");
    let (mut moved, mut still, mut both) = (0, 0, 0);
    for ((p, q), d) in before.iter().zip(&after).zip(&want) {
        for c in 0..3 {
            assert!(
                (q[c] - p[c] - d[c]).abs() < 1e-12,
                "{p:?}: {q:?} against {d:?}"
            );
        }
        if d == &[0.0; 3] {
            still += 1;
            assert_eq!(p, q);
        } else {
            moved += 1;
        }
        let in_first = (0..3).all(|k| {
            let (lo, hi) = ([0.1, 0.15, 0.2][k], [0.8, 0.9, 0.75][k]);
            p[k] > lo && p[k] < hi
        });
        if in_first && p[0] > 0.6 && p[1] > 0.3 && p[1] < 0.5 && p[2] > 0.3 && p[2] < 0.6 {
            both += 1;
        }
    }
    assert!(moved > 100 && still > 100, "{moved} moved, {still} still");
    assert!(both > 0, "no node in both boxes");

    // ffd+rbf: the boundary nodes in a box (the cavity's) where the boxes put them,
    // the outer faces fixed, the rest by RBF.
    let boundary = meshmorph_morph::boundary_nodes(&mesh);
    let after = run(&binary, dir.path(), "ffd+rbf");
    let mut on_cavity = 0;
    for (n, ((p, q), d)) in before.iter().zip(&after).zip(&want).enumerate() {
        if !boundary[n] {
            continue;
        }
        for c in 0..3 {
            assert!(
                (q[c] - p[c] - d[c]).abs() < 1e-12,
                "{p:?}: {q:?} against {d:?}"
            );
        }
        if d != &[0.0; 3] {
            on_cavity += 1;
        }
    }
    assert!(on_cavity > 20, "{on_cavity} cavity nodes moved");
}

/// `study --sweep` over one control point's move: each row is the morph of the
/// spec with that value written in (the same quality as `morph` of the edited
/// spec), and the value is the row's extent.
#[test]
fn a_study_sweeps_a_design_variable() {
    let binary = root().join("target/debug/meshmorph");
    if !binary.exists() {
        eprintln!("skipped: no {}", binary.display());
        return;
    }
    let dir = tempfile::tempdir().expect("tmp");
    let spec = dir.path().join("ffd.toml");
    std::fs::write(&spec, SPEC).expect("spec");
    let mesh = root().join("examples/hole3d/block_with_cavity.msh");
    let json = dir.path().join("study.json");
    let run = Command::new(&binary)
        .args([
            "study",
            "--methods",
            "ffd",
            "--sweep",
            "ffd[0].moves[0].by[2]=0,0.3",
        ])
        .arg(&mesh)
        .arg("--parameters")
        .arg(&spec)
        .arg("--json")
        .arg(&json)
        .output()
        .expect("run the study");
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let study: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).expect("json")).expect("parse");
    assert_eq!(study["sweep"], "ffd[0].moves[0].by[2]");
    let rows = study["rows"].as_array().expect("rows");
    assert_eq!(rows.len(), 2);
    let mut least = Vec::new();
    for (row, value) in rows.iter().zip(["0.0", "0.3"]) {
        assert_eq!(row["extent"].as_f64(), value.parse().ok());
        let edited = dir.path().join(format!("edited_{value}.toml"));
        let text = SPEC.replacen(
            "by = [0.02, -0.01, 0.05]",
            &format!("by = [0.02, -0.01, {value}]"),
            1,
        );
        assert_ne!(text, SPEC);
        std::fs::write(&edited, text).expect("edited");
        let report = dir.path().join(format!("report_{value}.json"));
        let out = dir.path().join(format!("out_{value}.vtu"));
        let morph = Command::new(&binary)
            .args(["morph", "--method", "ffd", "--motion"])
            .arg(&edited)
            .arg(&mesh)
            .arg("-o")
            .arg(&out)
            .arg("--report")
            .arg(&report)
            .output()
            .expect("morph");
        assert!(
            morph.status.success(),
            "{}",
            String::from_utf8_lossy(&morph.stderr)
        );
        let report: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&report).expect("report")).expect("json");
        let want = report["quality_after"]["min_scaled_jacobian"]
            .as_f64()
            .expect("sj");
        let got = row["min_scaled_jacobian"].as_f64().expect("sj");
        assert!((got - want).abs() < 1e-12, "{value}: {got} against {want}");
        least.push(got);
    }
    assert!(
        least[0] != least[1],
        "the variable changed nothing: {least:?}"
    );
}

/// A spec's `then = "rbf"` with `--method ffd` is `--method ffd+rbf`: the same
/// nodes, to the bit; `then` without a box is a spec error (exit 2).
#[test]
fn a_specs_then_names_the_method_after_the_boxes() {
    let binary = root().join("target/debug/meshmorph");
    if !binary.exists() {
        eprintln!("skipped: no {}", binary.display());
        return;
    }
    let plain = tempfile::tempdir().expect("tmp");
    std::fs::write(plain.path().join("ffd.toml"), SPEC).expect("spec");
    let plus = run(&binary, plain.path(), "ffd+rbf");
    let alone = run(&binary, plain.path(), "ffd");
    let dir = tempfile::tempdir().expect("tmp");
    std::fs::write(
        dir.path().join("ffd.toml"),
        format!("then = \"rbf\"\n{SPEC}"),
    )
    .expect("spec");
    let then = run(&binary, dir.path(), "ffd");
    assert_eq!(plus, then);
    assert_ne!(
        alone, then,
        "ffd without then moved the volume the same way"
    );
    std::fs::write(
        dir.path().join("ffd.toml"),
        "then = \"rbf\"\n[[group]]\nselect = { all_boundary = true }\nmotion = \"fixed\"\n",
    )
    .expect("spec");
    let out = morph(&binary, dir.path(), "ffd", &[], "x.vtu");
    let said = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{said}");
    assert!(
        said.contains("then names the method after the [[ffd]] boxes"),
        "{said}"
    );
}

/// The boxes are numbered after the groups: a dry run's `group` array gives every
/// boundary node in a box that box's number (the first box's where they overlap),
/// none of them 0, and the run names each box with its count.
#[test]
fn a_dry_run_numbers_the_boxes_after_the_groups() {
    let binary = root().join("target/debug/meshmorph");
    if !binary.exists() {
        eprintln!("skipped: no {}", binary.display());
        return;
    }
    let dir = tempfile::tempdir().expect("tmp");
    std::fs::write(dir.path().join("ffd.toml"), SPEC).expect("spec");
    let mesh_path = root().join("examples/hole3d/block_with_cavity.msh");
    let out = morph(&binary, dir.path(), "ffd+rbf", &["--dry-run"], "dry.vtu");
    let said = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{said}");
    let registry = Registry::default();
    let mesh = registry.read(&mesh_path, None).expect("read");
    let dry = registry
        .read(&dir.path().join("dry.vtu"), None)
        .expect("read");
    let group = dry.point_field("group").expect("group array");
    let boundary = meshmorph_morph::boundary_nodes(&mesh);
    let mut per_group = [0usize; 4];
    for (n, &on_boundary) in boundary.iter().enumerate() {
        let g = group.values.get_f64(n) as usize;
        assert!(g <= 3, "node {n} in group {g}");
        if on_boundary {
            assert_ne!(g, 0, "boundary node {n} is free");
        }
        per_group[g] += 1;
    }
    // 60 boundary nodes lie in a box; the rest of the boundary is the fixed group.
    assert_eq!(per_group[2] + per_group[3], 60, "{per_group:?}");
    assert!(said.contains("group 2 (ffd): 60 nodes"), "{said}");
    assert!(said.contains("group 3 (ffd):"), "{said}");
}

/// PyGeM's FFD (mathLab's, the FFD shape-study users know) moves the nodes of a
/// box turned 45 degrees about z as `--method ffd` does, to 1e-10 (PyGeM fits its
/// frame by least squares). PyGeM is distributed from its repository, not a package
/// registry, so the test runs where it is installed in the oracle venv and says it
/// is skipped elsewhere; `MESHMORPH_REQUIRE_PYGEM=1` makes its absence a failure.
#[test]
fn pygem_moves_a_turned_box_as_we_do() {
    let Some(python) = oracle_python() else {
        return;
    };
    let binary = root().join("target/debug/meshmorph");
    if !binary.exists() {
        eprintln!("skipped: no {}", binary.display());
        return;
    }
    let dir = tempfile::tempdir().expect("tmp");
    let moves = [
        ([1, 1, 0], [0.03, -0.01, 0.02]),
        ([2, 1, 1], [0.0, 0.02, -0.03]),
        ([0, 2, 1], [-0.01, 0.01, 0.01]),
    ];
    let listed: Vec<String> = moves
        .iter()
        .map(|(at, by)| format!("{{ at = {at:?}, by = {by:?} }}"))
        .collect();
    let spec = format!(
        "[[group]]\nselect = {{ all_boundary = true }}\nmotion = \"fixed\"\n\n\
         [[ffd]]\norigin = [0.45, 0.1, 0.15]\naxes = [[1, 1, 0], [-1, 1, 0], [0, 0, 1]]\n\
         lengths = [0.5, 0.45, 0.55]\nlattice = [2, 2, 1]\nmoves = [{}]\n",
        listed.join(", ")
    );
    std::fs::write(dir.path().join("ffd.toml"), spec).expect("spec");
    let before = Registry::default()
        .read(&root().join("examples/hole3d/block_with_cavity.msh"), None)
        .expect("mesh")
        .points()
        .to_vec();
    let case = dir.path().join("case.json");
    let box_ = serde_json::json!({
        "origin": [0.45, 0.1, 0.15],
        "lengths": [0.5, 0.45, 0.55],
        "rot_angle": [0.0, 0.0, 45.0],
        "lattice": [2, 2, 1],
        "moves": moves.iter().map(|(at, by)| serde_json::json!({"at": at, "by": by})).collect::<Vec<_>>(),
    });
    std::fs::write(
        &case,
        serde_json::json!({"points": before, "box": box_}).to_string(),
    )
    .expect("case");
    let theirs = oracle(&python, "pygem-ffd", &[case]);
    if theirs.is_null() {
        assert!(
            std::env::var_os("MESHMORPH_REQUIRE_PYGEM").is_none(),
            "MESHMORPH_REQUIRE_PYGEM is set but PyGeM cannot be imported"
        );
        eprintln!("skipped: PyGeM (mathLab's) is not installed in the oracle venv");
        return;
    }
    let want: Vec<[f64; 3]> = floats(&theirs)
        .chunks(3)
        .map(|r| [r[0], r[1], r[2]])
        .collect();
    let after = run(&binary, dir.path(), "ffd");
    assert_eq!(want.len(), after.len());
    let mut moved = 0;
    for ((p, q), w) in before.iter().zip(&after).zip(&want) {
        for c in 0..3 {
            assert!(
                (q[c] - w[c]).abs() < 1e-10,
                "{p:?}: {q:?} against PyGeM's {w:?}"
            );
        }
        moved += usize::from(p != q);
    }
    assert!(moved > 50, "{moved} nodes in the box");
}

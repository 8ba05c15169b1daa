//! Sharded batches: `--shard I/N` (and `auto` from Slurm's array variables) takes
//! each input once across the shards, and `audit --merge` of the shards' reports
//! is the whole audit's, byte for byte.

#[allow(dead_code)]
mod common;

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use common::root;

fn run_in(dir: &Path, args: &[&str], env: &[(&str, &str)]) -> Output {
    let mut c = Command::new(env!("CARGO_BIN_EXE_meshmorph"));
    c.current_dir(dir).args(args);
    for var in [
        "SLURM_ARRAY_TASK_ID",
        "SLURM_ARRAY_TASK_COUNT",
        "SLURM_ARRAY_TASK_MIN",
        "SLURM_ARRAY_TASK_STEP",
    ] {
        c.env_remove(var);
    }
    for (k, v) in env {
        c.env(k, v);
    }
    c.output().expect("run meshmorph")
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// A folder of meshes: the examples' gmsh and VTK files, two fixtures, and one
/// file no reader takes (so the audit has every status).
fn batch() -> (tempfile::TempDir, Vec<String>) {
    let dir = tempfile::tempdir().expect("tempdir");
    let inputs = dir.path().join("in");
    std::fs::create_dir_all(inputs.join("sub")).expect("mkdir");
    let mut names = Vec::new();
    for rel in [
        "examples/hole3d/block_with_cavity.msh",
        "examples/hole2d/plate_with_hole.msh",
        "examples/rotating_block/block2d.vtk",
        "examples/rotating_block/block3d.vtk",
        "examples/rotating_block/block2d_tri.msh",
        "fixtures/bracket.bdf",
        "fixtures/plate_spcd.bdf",
        "fixtures/bad/bad_hex.msh",
    ] {
        let from = root().join(rel);
        let name = Path::new(rel).file_name().expect("name").to_owned();
        let to = if rel.contains("rotating") {
            inputs.join("sub").join(&name)
        } else {
            inputs.join(&name)
        };
        std::fs::copy(&from, &to).unwrap_or_else(|e| panic!("{rel}: {e}"));
        names.push(
            to.strip_prefix(dir.path())
                .expect("under")
                .display()
                .to_string(),
        );
    }
    (dir, names)
}

fn paths_in(report: &Path) -> Vec<String> {
    let v: serde_json::Value =
        serde_json::from_slice(&std::fs::read(report).expect("report")).expect("json");
    v["files"]
        .as_array()
        .expect("files")
        .iter()
        .map(|f| f["path"].as_str().expect("path").to_string())
        .collect()
}

#[test]
fn sharded_audits_merge_into_the_whole_audit() {
    let (dir, names) = batch();
    let d = dir.path();
    let whole = run_in(
        d,
        &[
            "audit",
            "in",
            "--recursive",
            "--json",
            "whole.json",
            "--csv",
            "whole.csv",
            "--html",
            "whole.html",
        ],
        &[],
    );
    assert_eq!(
        whole.status.code(),
        Some(2),
        "the bad file: {}",
        stderr(&whole)
    );
    let mut seen = BTreeSet::new();
    for i in 1..=3 {
        let shard = format!("{i}/3");
        let part = format!("part-{i}.json");
        let o = run_in(
            d,
            &[
                "audit",
                "in",
                "--recursive",
                "--shard",
                &shard,
                "--json",
                &part,
            ],
            &[],
        );
        assert!(matches!(o.status.code(), Some(0..=2)), "{}", stderr(&o));
        for p in paths_in(&d.join(&part)) {
            assert!(seen.insert(p.clone()), "{p} in two shards");
        }
    }
    let all: BTreeSet<String> = names.iter().cloned().collect();
    assert_eq!(seen, all, "every input in one shard");
    let merged = run_in(
        d,
        &[
            "audit",
            "--merge",
            "part-3.json",
            "part-1.json",
            "part-2.json",
            "--json",
            "merged.json",
            "--csv",
            "merged.csv",
            "--html",
            "merged.html",
        ],
        &[],
    );
    assert_eq!(
        merged.status.code(),
        whole.status.code(),
        "{}",
        stderr(&merged)
    );
    for ext in ["json", "csv", "html"] {
        let a = std::fs::read(d.join(format!("whole.{ext}"))).expect("whole");
        let b = std::fs::read(d.join(format!("merged.{ext}"))).expect("merged");
        assert!(a == b, "merged .{ext} differs from the whole audit's");
    }
    assert_eq!(
        String::from_utf8_lossy(&whole.stdout),
        String::from_utf8_lossy(&merged.stdout),
        "the text summary"
    );
}

#[test]
fn a_merge_needs_every_shard_once() {
    let (dir, _) = batch();
    let d = dir.path();
    for i in 1..=2 {
        let o = run_in(
            d,
            &[
                "audit",
                "in",
                "--recursive",
                "--shard",
                &format!("{i}/2"),
                "--json",
                &format!("p{i}.json"),
            ],
            &[],
        );
        assert!(matches!(o.status.code(), Some(0..=2)), "{}", stderr(&o));
    }
    let whole = run_in(
        d,
        &["audit", "in", "--recursive", "--json", "whole.json"],
        &[],
    );
    assert!(matches!(whole.status.code(), Some(0..=2)));
    let cases: [(&[&str], &str); 3] = [
        (&["p1.json"], "shard 2 of 2 missing"),
        (&["p1.json", "p2.json", "p2.json"], "given twice"),
        (&["p1.json", "p2.json", "whole.json"], "not a shard's"),
    ];
    for (parts, want) in cases {
        let mut args = vec!["audit", "--merge"];
        args.extend_from_slice(parts);
        args.extend(["--json", "m.json"]);
        let o = run_in(d, &args, &[]);
        assert_eq!(o.status.code(), Some(2), "{parts:?}");
        assert!(stderr(&o).contains(want), "{parts:?}: {}", stderr(&o));
        assert!(!d.join("m.json").exists(), "{parts:?}: nothing written");
    }
}

#[test]
fn auto_takes_the_shard_from_slurm() {
    let (dir, _) = batch();
    let d = dir.path();
    let o = run_in(
        d,
        &[
            "audit",
            "in",
            "--recursive",
            "--shard",
            "2/3",
            "--json",
            "a.json",
        ],
        &[],
    );
    assert!(matches!(o.status.code(), Some(0..=2)));
    // --array=1-3: task 2 of 3.
    let env = [
        ("SLURM_ARRAY_TASK_ID", "2"),
        ("SLURM_ARRAY_TASK_COUNT", "3"),
        ("SLURM_ARRAY_TASK_MIN", "1"),
    ];
    let o = run_in(
        d,
        &[
            "audit",
            "in",
            "--recursive",
            "--shard",
            "auto",
            "--json",
            "b.json",
        ],
        &env,
    );
    assert!(matches!(o.status.code(), Some(0..=2)), "{}", stderr(&o));
    assert_eq!(
        std::fs::read(d.join("a.json")).expect("a"),
        std::fs::read(d.join("b.json")).expect("b")
    );
    let o = run_in(d, &["audit", "in", "--shard", "auto"], &[]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("SLURM_ARRAY_TASK_ID"), "{}", stderr(&o));
    let o = run_in(d, &["audit", "in", "--shard", "4/3"], &[]);
    assert_eq!(o.status.code(), Some(2));
}

#[test]
fn sharded_batch_conversions_split_the_inputs() {
    let (dir, _) = batch();
    let d = dir.path();
    let listing = |out: &Path| -> BTreeSet<PathBuf> {
        let mut found = BTreeSet::new();
        let mut stack = vec![out.to_path_buf()];
        while let Some(p) = stack.pop() {
            for e in std::fs::read_dir(&p).into_iter().flatten().flatten() {
                if e.path().is_dir() {
                    stack.push(e.path());
                } else {
                    found.insert(e.path().strip_prefix(out).expect("under").to_path_buf());
                }
            }
        }
        found
    };
    let o = run_in(
        d,
        &[
            "convert",
            "--batch",
            "in",
            "--recursive",
            "--to",
            "vtu",
            "--out-dir",
            "whole",
        ],
        &[],
    );
    assert_eq!(o.status.code(), Some(2), "the bad file: {}", stderr(&o));
    let mut union = BTreeSet::new();
    for i in 1..=2 {
        let out = format!("s{i}");
        let o = run_in(
            d,
            &[
                "convert",
                "--batch",
                "in",
                "--recursive",
                "--to",
                "vtu",
                "--out-dir",
                &out,
                "--shard",
                &format!("{i}/2"),
            ],
            &[],
        );
        assert!(matches!(o.status.code(), Some(0 | 2)), "{}", stderr(&o));
        let mine = listing(&d.join(&out));
        assert!(!mine.is_empty(), "shard {i} converted something");
        for f in mine {
            let a = std::fs::read(d.join(&out).join(&f)).expect("shard output");
            let b = std::fs::read(d.join("whole").join(&f)).expect("whole output");
            assert!(a == b, "{}", f.display());
            assert!(union.insert(f), "converted in two shards");
        }
    }
    assert_eq!(union, listing(&d.join("whole")));
}

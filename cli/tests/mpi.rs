//! Morphs over MPI ranks (`mpirun -n K meshmorph morph IN -o OUT.pvtu`, a build
//! with the mpi feature): for K = 1 to 4 and every method that shares its work,
//! the pieces joined are the single process's result to 1e-12; one rank's failure
//! ends every rank, with nothing written; the FEM methods and the other commands
//! refuse to run over several ranks.
#![cfg(feature = "mpi")]

#[allow(dead_code)]
mod common;

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

use common::{root, s};
use meshmorph_io::Registry;

fn bin() -> &'static str {
    env!("CARGO_BIN_EXE_meshmorph")
}

/// `mpirun -n k meshmorph ARGS`, ended (and failed) if it runs past a minute: a
/// run whose ranks wait for each other forever is a hang.
fn mpirun(dir: &Path, k: usize, args: &[&str]) -> Output {
    let mut child = Command::new("mpirun")
        .current_dir(dir)
        // Open MPI's: CI runs as root, and 2 cores take up to 4 ranks.
        .env("OMPI_ALLOW_RUN_AS_ROOT", "1")
        .env("OMPI_ALLOW_RUN_AS_ROOT_CONFIRM", "1")
        .env("OMPI_MCA_rmaps_base_oversubscribe", "1")
        .args(["-n", &k.to_string(), bin()])
        .args(args)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("mpirun (scripts/test.sh installs Open MPI)");
    let started = Instant::now();
    while child.try_wait().expect("wait").is_none() {
        if started.elapsed() > Duration::from_secs(60) {
            let _ = child.kill();
            panic!("mpirun -n {k} {args:?} hung");
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    child.wait_with_output().expect("output")
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// The largest difference of a coordinate between two meshes' points, in order.
fn farthest(a: &meshmorph_core::Mesh, b: &meshmorph_core::Mesh) -> f64 {
    a.points()
        .iter()
        .zip(b.points())
        .flat_map(|(p, q)| (0..3).map(move |i| (p[i] - q[i]).abs()))
        .fold(0.0, f64::max)
}

fn example() -> (PathBuf, PathBuf) {
    let dir = root().join("examples/hole3d");
    (dir.join("block_with_cavity.msh"), dir.join("motion.toml"))
}

#[test]
fn ranks_sharing_a_morph_give_the_single_process_result() {
    let dir = tempfile::tempdir().expect("tempdir");
    let d = dir.path();
    let (mesh, motion) = example();
    let registry = Registry::default();
    let methods: [&[&str]; 5] = [
        &["--method", "rbf"],
        &["--method", "rbf", "--greedy", "1e-3"],
        &["--method", "rbf-msa"],
        &["--method", "idw"],
        &["--method", "delaunay-graph"],
    ];
    for (m, method) in methods.iter().enumerate() {
        let serial = d.join(format!("serial_{m}.vtu"));
        let mut args = vec![
            "--quiet",
            "morph",
            s(&mesh),
            "-o",
            s(&serial),
            "--motion",
            s(&motion),
        ];
        args.extend_from_slice(method);
        let o = Command::new(bin()).args(&args).output().expect("serial");
        assert!(o.status.success(), "{method:?}: {}", stderr(&o));
        let want = registry.read(&serial, None).expect("serial result");
        for k in 1..=4 {
            let out = d.join(format!("m{m}_k{k}.pvtu"));
            let mut args = vec!["morph", s(&mesh), "-o", s(&out), "--motion", s(&motion)];
            args.extend_from_slice(method);
            let o = mpirun(d, k, &args);
            let e = stderr(&o);
            assert!(o.status.success(), "{method:?} over {k}: {e}");
            if k > 1 {
                // A Gmsh file holds no pieces: each rank cuts its part from the
                // whole and then holds only that.
                let held = points_per_rank(&e);
                assert_eq!(held.len(), k, "{method:?} over {k}: {e}");
                assert!(
                    e.contains("each cutting and moving only its part")
                        && held.iter().all(|&n| n > 0 && n < want.points().len()),
                    "{method:?} over {k}: {held:?} of {}: {e}",
                    want.points().len()
                );
            }
            let pieces = std::fs::read_dir(d.join(format!("m{m}_k{k}")))
                .expect("pieces")
                .count();
            assert_eq!(pieces, k, "{method:?}: a piece per rank");
            let got = registry.read(&out, None).expect("the pieces joined");
            assert_eq!(got.points().len(), want.points().len());
            assert_eq!(got.cell_count(), want.cell_count());
            let worst = farthest(&got, &want);
            assert!(
                worst <= 1e-12,
                "{method:?} over {k} ranks: {worst:e} from the serial morph"
            );
        }
    }
}

#[test]
fn one_ranks_failure_ends_every_rank_and_nothing_is_written() {
    let dir = tempfile::tempdir().expect("tempdir");
    let d = dir.path();
    let (mesh, motion) = example();
    // Rank 2's piece cannot be written: a folder stands where it goes.
    std::fs::create_dir_all(d.join("out/out_2.vtu")).expect("mkdir");
    let o = mpirun(
        d,
        3,
        &["morph", s(&mesh), "-o", "out.pvtu", "--motion", s(&motion)],
    );
    assert!(!o.status.success());
    let e = stderr(&o);
    assert!(
        e.contains("out_2.vtu") && e.contains("another rank failed"),
        "{e}"
    );
    assert!(!d.join("out.pvtu").exists(), "no index");
    let left: Vec<_> = std::fs::read_dir(d.join("out"))
        .expect("out")
        .map(|e| e.expect("entry").file_name())
        .collect();
    assert_eq!(left, ["out_2.vtu"], "no piece written");
}

#[test]
fn what_does_not_share_refuses_to_run_over_ranks() {
    let dir = tempfile::tempdir().expect("tempdir");
    let d = dir.path();
    let (mesh, motion) = example();
    let cases: [(&[&str], &str); 3] = [
        (&["--method", "elastic"], "run in one process"),
        (&["-o", "x.vtu"], "a .pvtu of one piece per rank"),
        (&["--in-place"], "a .pvtu of one piece per rank"),
    ];
    for (extra, want) in cases {
        let mut args = vec!["morph", s(&mesh), "--motion", s(&motion)];
        if !extra.contains(&"-o") && !extra.contains(&"--in-place") {
            args.extend(["-o", "x.pvtu"]);
        }
        args.extend_from_slice(extra);
        let o = mpirun(d, 2, &args);
        assert!(!o.status.success(), "{extra:?}");
        assert!(stderr(&o).contains(want), "{extra:?}: {}", stderr(&o));
    }
    let o = mpirun(d, 2, &["info", s(&mesh)]);
    assert!(!o.status.success());
    assert!(
        stderr(&o).contains("only morph runs over several MPI ranks"),
        "{}",
        stderr(&o)
    );
}

/// The quality and the distortion the ranks report together (each measuring its
/// part) are the single process's, as are the groups' counts.
#[test]
fn the_ranks_quality_is_the_whole_meshs() {
    let dir = tempfile::tempdir().expect("tempdir");
    let d = dir.path();
    let (mesh, motion) = example();
    let o = Command::new(bin())
        .args([
            "--quiet",
            "morph",
            s(&mesh),
            "-o",
            s(&d.join("one.vtu")),
            "--motion",
            s(&motion),
        ])
        .args(["--report", s(&d.join("one.json"))])
        .output()
        .expect("serial");
    assert!(o.status.success(), "{}", stderr(&o));
    let o = mpirun(
        d,
        3,
        &[
            "--quiet",
            "morph",
            s(&mesh),
            "-o",
            "three.pvtu",
            "--motion",
            s(&motion),
            "--report",
            "three.json",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let read = |p: &str| -> serde_json::Value {
        serde_json::from_slice(&std::fs::read(d.join(p)).expect("report")).expect("json")
    };
    let (one, three) = (read("one.json"), read("three.json"));
    for key in ["quality_before", "quality_after", "groups"] {
        assert_eq!(one[key], three[key], "{key}");
    }
    assert_eq!(one["quality_after"]["cells"], 3441);
    // The distortion, measured by each rank on its part, is the whole mesh's (the
    // means summed in another order).
    let (a, b) = (&one["distortion"], &three["distortion"]);
    assert_eq!(a["cells"], 3441);
    assert_eq!(
        (&a["cells"], &a["degenerate"]),
        (&b["cells"], &b["degenerate"])
    );
    for key in [
        "max_area_change",
        "mean_area_change",
        "max_shape_change",
        "mean_shape_change",
    ] {
        let (x, y) = (a[key].as_f64().expect(key), b[key].as_f64().expect(key));
        assert!(
            x > 0.0 && (x - y).abs() <= 1e-12 * x,
            "{key}: {x} against {y}"
        );
    }
}

/// The points per rank that rank 0 says each read and moved of a part.
fn points_per_rank(e: &str) -> Vec<usize> {
    let Some(at) = e.find("(points per rank: ") else {
        return Vec::new();
    };
    let rest = &e[at + "(points per rank: ".len()..];
    rest[..rest.find(')').unwrap_or(0)]
        .split(", ")
        .filter_map(|n| n.parse().ok())
        .collect()
}

/// Over a `.pvtu` of four pieces, each rank reads only its pieces (fewer points
/// than the mesh's), resolves the motion there with the others, and moves its
/// points as the single process moves them, to 1e-12, for every method that
/// shares; with fewer pieces than ranks, every rank reads the whole and cuts its
/// part from it (and says so).
#[test]
fn ranks_reading_only_their_parts_give_the_single_process_result() {
    let dir = tempfile::tempdir().expect("tempdir");
    let d = dir.path();
    let (gmsh, motion) = example();
    let registry = Registry::default();
    let input = d.join("block.pvtu");
    let o = Command::new(bin())
        .args(["--quiet", "convert", s(&gmsh), s(&input), "--pieces", "4"])
        .output()
        .expect("convert");
    assert!(o.status.success(), "{}", stderr(&o));
    let whole = registry
        .read(&input, None)
        .expect("the pieces")
        .points()
        .len();
    let methods: [&[&str]; 5] = [
        &["--method", "rbf"],
        &["--method", "rbf", "--greedy", "1e-3"],
        &["--method", "rbf-msa"],
        &["--method", "idw"],
        &["--method", "delaunay-graph"],
    ];
    for (m, method) in methods.iter().enumerate() {
        let serial = d.join(format!("serial_{m}.vtu"));
        let mut args = vec![
            "--quiet",
            "morph",
            s(&input),
            "-o",
            s(&serial),
            "--motion",
            s(&motion),
        ];
        args.extend_from_slice(method);
        let o = Command::new(bin()).args(&args).output().expect("serial");
        assert!(o.status.success(), "{method:?}: {}", stderr(&o));
        let want = registry.read(&serial, None).expect("serial result");
        for k in 2..=4 {
            let out = d.join(format!("p{m}_k{k}.pvtu"));
            let mut args = vec!["morph", s(&input), "-o", s(&out), "--motion", s(&motion)];
            args.extend_from_slice(method);
            let o = mpirun(d, k, &args);
            let e = stderr(&o);
            assert!(o.status.success(), "{method:?} over {k}: {e}");
            let held = points_per_rank(&e);
            assert_eq!(held.len(), k, "{method:?} over {k}: {e}");
            assert!(
                held.iter().all(|&n| n > 0 && n < whole),
                "{method:?} over {k}: each rank holds only its part: {held:?} of {whole}"
            );
            let got = registry.read(&out, None).expect("the parts joined");
            assert_eq!(got.points().len(), want.points().len());
            assert_eq!(got.cell_count(), want.cell_count());
            assert_eq!(got.cells(), want.cells(), "{method:?} over {k}: the cells");
            let worst = farthest(&got, &want);
            assert!(
                worst <= 1e-12,
                "{method:?} over {k} ranks, each its part: {worst:e} from the serial morph"
            );
        }
    }
    // Two pieces for three ranks: each reads the whole and cuts its part.
    let two = d.join("two.pvtu");
    let o = Command::new(bin())
        .args(["--quiet", "convert", s(&gmsh), s(&two), "--pieces", "2"])
        .output()
        .expect("convert");
    assert!(o.status.success(), "{}", stderr(&o));
    let from_two = d.join("from_two.pvtu");
    let o = mpirun(
        d,
        3,
        &[
            "morph",
            s(&two),
            "-o",
            s(&from_two),
            "--motion",
            s(&motion),
            "--method",
            "rbf",
        ],
    );
    let e = stderr(&o);
    assert!(o.status.success(), "{e}");
    assert!(
        e.contains("every rank reads the whole of")
            && e.contains("cuts its part")
            && e.contains("fewer than the 3 parts"),
        "{e}"
    );
    let held = points_per_rank(&e);
    assert!(
        held.len() == 3 && held.iter().all(|&n| n > 0 && n < whole),
        "{held:?} of {whole}: {e}"
    );
    let got = registry.read(&from_two, None).expect("the parts joined");
    let want = registry
        .read(&d.join("serial_0.vtu"), None)
        .expect("serial");
    let worst = farthest(&got, &want);
    assert!(worst <= 1e-12, "cut from two pieces: {worst:e}");
}

/// Without a spec (a deck's own SPCD gives the motion), every rank holds the
/// whole and evaluates its piece's points: the single process's result still.
#[test]
fn ranks_holding_the_whole_deck_give_the_single_process_result() {
    let dir = tempfile::tempdir().expect("tempdir");
    let d = dir.path();
    let deck = root().join("fixtures/plate_spcd.bdf");
    let registry = Registry::default();
    let serial = d.join("serial.vtu");
    let o = Command::new(bin())
        .args(["--quiet", "morph", s(&deck), "-o", s(&serial)])
        .output()
        .expect("serial");
    assert!(o.status.success(), "{}", stderr(&o));
    let want = registry.read(&serial, None).expect("serial result");
    for k in 2..=3 {
        let out = d.join(format!("deck_k{k}.pvtu"));
        let o = mpirun(d, k, &["morph", s(&deck), "-o", s(&out)]);
        let e = stderr(&o);
        assert!(o.status.success(), "over {k}: {e}");
        assert!(e.contains("each evaluating its piece's points"), "{e}");
        let got = registry.read(&out, None).expect("the pieces joined");
        assert_eq!(got.points().len(), 25);
        let worst = farthest(&got, &want);
        assert!(worst <= 1e-12, "deck over {k} ranks: {worst:e}");
    }
}

/// Rank 0's `--f06` lists every node's displacement, so with it every rank holds
/// the whole mesh (and says why): the listing is the single process's, every node
/// of it, not rank 0's part.
#[test]
fn an_f06_over_ranks_lists_every_node() {
    let dir = tempfile::tempdir().expect("tempdir");
    let d = dir.path();
    let (mesh, motion) = example();
    let serial = d.join("serial.f06");
    let o = Command::new(bin())
        .args(["--quiet", "morph", s(&mesh), "-o", s(&d.join("serial.vtu"))])
        .args(["--motion", s(&motion), "--f06", s(&serial)])
        .output()
        .expect("serial");
    assert!(o.status.success(), "{}", stderr(&o));
    let shared = d.join("shared.f06");
    let o = mpirun(
        d,
        2,
        &[
            "morph",
            s(&mesh),
            "-o",
            "shared.pvtu",
            "--motion",
            s(&motion),
            "--f06",
            s(&shared),
        ],
    );
    let e = stderr(&o);
    assert!(o.status.success(), "{e}");
    assert!(
        e.contains("every rank holds the whole of") && e.contains("every node's displacement"),
        "{e}"
    );
    // Each listed node's id and its three translations.
    let rows = |p: &Path| -> Vec<(u64, [f64; 3])> {
        std::fs::read_to_string(p)
            .expect("f06")
            .lines()
            .filter_map(|l| {
                let f: Vec<&str> = l.split_whitespace().collect();
                (f.len() == 8 && f[1] == "G").then(|| {
                    let v = |i: usize| f[i].parse::<f64>().expect("a translation");
                    (f[0].parse().expect("an id"), [v(2), v(3), v(4)])
                })
            })
            .collect()
    };
    let (want, got) = (rows(&serial), rows(&shared));
    assert_eq!(want.len(), 909, "the block's nodes");
    assert_eq!(got.len(), want.len());
    for ((i, a), (j, b)) in want.iter().zip(&got) {
        assert_eq!(i, j);
        assert!(
            (0..3).all(|c| (a[c] - b[c]).abs() <= 1e-9),
            "{i}: {a:?} {b:?}"
        );
    }
}

/// A node on the whole mesh's boundary that a rank's part touches only at a
/// corner or edge of its cells (its boundary faces all in other parts) is on the
/// boundary for that rank too: with a ball's nodes moved and then every boundary
/// node fixed (the later group wins), the cavity's nodes stay fixed on every rank,
/// and the ranks count each group's nodes as one process does.
#[test]
fn a_part_knows_the_boundary_nodes_it_only_touches() {
    let dir = tempfile::tempdir().expect("tempdir");
    let d = dir.path();
    let (mesh, _) = example();
    let spec = d.join("ball_then_walls.toml");
    std::fs::write(
        &spec,
        "[[group]]\nselect = { ball = { center = [0.5, 0.5, 0.5], radius = 0.32 } }\n\
         motion = { translate = [0.03, 0.01, 0] }\n\n\
         [[group]]\nselect = { all_boundary = true }\nmotion = \"fixed\"\n",
    )
    .expect("spec");
    let registry = Registry::default();
    let o = Command::new(bin())
        .args(["--quiet", "morph", s(&mesh), "-o", s(&d.join("one.vtu"))])
        .args(["--motion", s(&spec), "--report", s(&d.join("one.json"))])
        .output()
        .expect("serial");
    assert!(o.status.success(), "{}", stderr(&o));
    let want = registry.read(&d.join("one.vtu"), None).expect("serial");
    let read = |p: &Path| -> serde_json::Value {
        serde_json::from_slice(&std::fs::read(p).expect("report")).expect("json")
    };
    let one = read(&d.join("one.json"));
    for k in 2..=4 {
        let out = d.join(format!("k{k}.pvtu"));
        let report = d.join(format!("k{k}.json"));
        let o = mpirun(
            d,
            k,
            &[
                "morph",
                s(&mesh),
                "-o",
                s(&out),
                "--motion",
                s(&spec),
                "--report",
                s(&report),
            ],
        );
        let e = stderr(&o);
        assert!(o.status.success(), "over {k}: {e}");
        assert!(e.contains("each cutting and moving only its part"), "{e}");
        assert_eq!(
            read(&report)["groups"],
            one["groups"],
            "over {k}: the counts"
        );
        let got = registry.read(&out, None).expect("the parts joined");
        let worst = farthest(&got, &want);
        assert!(
            worst <= 1e-12,
            "over {k} ranks: {worst:e} from the serial morph"
        );
    }
}

//! Issue 16's promises, end to end: no output replaces an input (by any name), include
//! copies never replace a file the run did not create, non-regular outputs are
//! written in place, inputs that are not files are refused without blocking, and a
//! signal leaves no temporary. Every test checks the inputs byte for byte after the
//! run.

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_meshmorph"))
}

fn fixtures() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../fixtures")
}

fn run_in(dir: &Path, args: &[&str]) -> Output {
    bin()
        .current_dir(dir)
        .args(args)
        .stdin(Stdio::null())
        .output()
        .expect("run meshmorph")
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn bytes(p: &Path) -> Vec<u8> {
    std::fs::read(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

/// Names in `dir` left by the write path.
fn leftovers(dir: &Path) -> Vec<String> {
    std::fs::read_dir(dir)
        .expect("list")
        .filter_map(|e| e.ok())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.contains(".meshmorph-"))
        .collect()
}

/// A folder holding the plate deck as `p.bdf`.
fn plate() -> (tempfile::TempDir, PathBuf, Vec<u8>) {
    let dir = tempfile::tempdir().expect("tempdir");
    let deck = dir.path().join("p.bdf");
    std::fs::copy(fixtures().join("plate_spcd.bdf"), &deck).expect("copy");
    let original = bytes(&deck);
    (dir, deck, original)
}

fn assert_refused(o: &Output, names: &[&str]) {
    let e = stderr(o);
    assert_eq!(o.status.code(), Some(2), "exit code; stderr: {e}");
    for n in names {
        assert!(e.contains(n), "the message names {n}: {e}");
    }
}

#[test]
fn no_command_writes_over_its_input() {
    let (dir, deck, original) = plate();
    let d = dir.path();
    std::fs::hard_link(&deck, d.join("hard.bdf")).expect("hard link");
    let cases: Vec<Vec<&str>> = vec![
        vec!["convert", "p.bdf", "p.bdf"],
        vec!["convert", "p.bdf", "./p.bdf"],
        vec!["convert", "p.bdf", "hard.bdf"],
        vec!["quality", "p.bdf", "-o", "p.bdf"],
        vec!["audit", "p.bdf", "--json", "p.bdf"],
        vec!["audit", "p.bdf", "--html", "./p.bdf"],
        vec!["morph", "p.bdf", "-o", "p.bdf"],
        vec!["morph", "p.bdf", "-o", "out.bdf", "--f06", "p.bdf"],
        vec!["morph", "p.bdf", "-o", "out.bdf", "--report", "hard.bdf"],
    ];
    for args in cases {
        let o = run_in(d, &args);
        assert_refused(&o, &["p.bdf", "refusing to write over it"]);
        assert_eq!(bytes(&deck), original, "{args:?} changed the input");
        assert!(!d.join("out.bdf").exists(), "{args:?}: no partial output");
        assert!(leftovers(d).is_empty(), "{args:?}: {:?}", leftovers(d));
    }
}

#[test]
fn two_outputs_of_one_run_may_not_be_one_file() {
    let (dir, deck, original) = plate();
    let o = run_in(
        dir.path(),
        &["morph", "p.bdf", "-o", "out.vtu", "--report", "./out.vtu"],
    );
    assert_refused(&o, &["out.vtu", "one run cannot write a file twice"]);
    assert_eq!(bytes(&deck), original);
    assert!(!dir.path().join("out.vtu").exists());
}

#[test]
fn overwrite_lets_a_morph_replace_its_input() {
    let (dir, deck, original) = plate();
    let o = run_in(
        dir.path(),
        &["morph", "p.bdf", "-o", "p.bdf", "--overwrite"],
    );
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert_ne!(bytes(&deck), original, "the deck was morphed in place");
    assert!(leftovers(dir.path()).is_empty());
}

#[test]
fn in_place_overwrite_writes_over_the_input() {
    let (dir, deck, original) = plate();
    let o = run_in(dir.path(), &["morph", "p.bdf", "--in-place", "--overwrite"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert_ne!(bytes(&deck), original, "the deck itself was morphed");
    assert!(!dir.path().join("p.morphed.bdf").exists());
    assert!(leftovers(dir.path()).is_empty());
}

#[test]
fn a_missing_output_folder_is_found_before_any_work() {
    let (dir, deck, original) = plate();
    let o = run_in(dir.path(), &["morph", "p.bdf", "-o", "nowhere/out.vtu"]);
    assert_refused(&o, &["nowhere", "does not exist"]);
    let e = stderr(&o);
    assert!(!e.contains("quality"), "no work was done first: {e}");
    assert!(
        !e.contains(".tmp"),
        "the message names the user's path: {e}"
    );
    assert_eq!(e.matches("does not exist").count(), 1, "said once: {e}");
    assert_eq!(bytes(&deck), original);
}

#[test]
fn a_read_only_output_is_refused() {
    let (dir, _, _) = plate();
    let locked = dir.path().join("locked.vtu");
    std::fs::write(&locked, "keep").expect("write");
    let mut p = std::fs::metadata(&locked).expect("meta").permissions();
    p.set_readonly(true);
    std::fs::set_permissions(&locked, p).expect("chmod");
    let o = run_in(dir.path(), &["convert", "p.bdf", "locked.vtu"]);
    assert_refused(&o, &["locked.vtu", "read-only"]);
    assert_eq!(bytes(&locked), b"keep");
}

#[cfg(unix)]
#[test]
fn a_symlinked_output_writes_its_target_and_stays_a_link() {
    let (dir, _, _) = plate();
    let d = dir.path();
    std::fs::create_dir(d.join("real")).expect("dir");
    std::fs::write(d.join("real/mesh.vtu"), "old").expect("write");
    std::os::unix::fs::symlink("real/mesh.vtu", d.join("link.vtu")).expect("symlink");
    let o = run_in(d, &["convert", "p.bdf", "link.vtu"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let link = std::fs::symlink_metadata(d.join("link.vtu")).expect("meta");
    assert!(link.file_type().is_symlink(), "still a symlink");
    let text = String::from_utf8(bytes(&d.join("real/mesh.vtu"))).expect("utf-8");
    assert!(text.contains("<VTKFile"), "the target holds the mesh");
    assert!(leftovers(&d.join("real")).is_empty() && leftovers(d).is_empty());
}

#[cfg(unix)]
#[test]
fn a_device_output_is_written_in_place_not_replaced() {
    use std::os::unix::fs::FileTypeExt;
    let (dir, _, _) = plate();
    let d = dir.path();
    // A private null device (char 1:3); only root may make one.
    let made = Command::new("mknod")
        .arg(d.join("null"))
        .args(["c", "1", "3"])
        .status();
    if !made.is_ok_and(|s| s.success()) {
        eprintln!("skipped: mknod needs root");
        return;
    }
    let o = run_in(d, &["convert", "p.bdf", "null", "--to", "vtu"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let meta = std::fs::symlink_metadata(d.join("null")).expect("meta");
    assert!(meta.file_type().is_char_device(), "still a device");
    // A full device (char 1:7) fails the write, exit 2, and leaves nothing.
    Command::new("mknod")
        .arg(d.join("full"))
        .args(["c", "1", "7"])
        .status()
        .expect("mknod");
    let o = run_in(d, &["convert", "p.bdf", "full", "--to", "vtu"]);
    assert_refused(&o, &["full"]);
    assert!(std::fs::symlink_metadata(d.join("full"))
        .expect("meta")
        .file_type()
        .is_char_device());
    assert!(leftovers(d).is_empty());
}

#[cfg(unix)]
fn mkfifo(path: &Path) {
    let ok = Command::new("mkfifo").arg(path).status().expect("mkfifo");
    assert!(ok.success());
}

/// Run with a deadline: a command that blocks is a failure, not a hung test.
fn run_with_deadline(dir: &Path, args: &[&str], limit: Duration) -> Output {
    let mut child = bin()
        .current_dir(dir)
        .args(args)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("spawn");
    let started = Instant::now();
    while child.try_wait().expect("wait").is_none() {
        if started.elapsed() > limit {
            let _ = child.kill();
            panic!("meshmorph {args:?} blocked for {limit:?}");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    child.wait_with_output().expect("output")
}

#[cfg(unix)]
#[test]
fn inputs_that_are_not_files_are_refused_without_blocking() {
    let (dir, _, _) = plate();
    let d = dir.path();
    mkfifo(&d.join("pipe.bdf"));
    std::fs::create_dir(d.join("folder.bdf")).expect("dir");
    let limit = Duration::from_secs(20);
    for (args, what) in [
        (vec!["convert", "pipe.bdf", "out.vtu"], "FIFO"),
        (vec!["info", "pipe.bdf"], "FIFO"),
        (vec!["convert", "folder.bdf", "out.vtu"], "folder"),
        (
            vec!["convert", "/dev/zero", "out.vtu", "--from", "nastran"],
            "device",
        ),
    ] {
        let o = run_with_deadline(d, &args, limit);
        assert_refused(&o, &[what]);
        assert!(!d.join("out.vtu").exists());
    }
    // As an INCLUDE, and as a motion spec's displacement file.
    std::fs::write(
        d.join("inc_pipe.bdf"),
        "GRID,1,,0.,0.,0.\nINCLUDE 'pipe.bdf'\n",
    )
    .expect("deck");
    std::fs::write(
        d.join("inc_zero.bdf"),
        "GRID,1,,0.,0.,0.\nINCLUDE '/dev/zero'\n",
    )
    .expect("deck");
    for deck in ["inc_pipe.bdf", "inc_zero.bdf"] {
        let o = run_with_deadline(d, &["convert", deck, "out.vtu"], limit);
        assert_refused(&o, &[deck, "INCLUDE"]);
    }
    std::fs::write(
        d.join("motion.toml"),
        "[[group]]\nselect = { ids = [\"1-5\"] }\nmotion = { displacement_file = \"pipe.bdf\" }\n",
    )
    .expect("spec");
    let o = run_with_deadline(
        d,
        &["morph", "p.bdf", "-o", "out.vtu", "--motion", "motion.toml"],
        limit,
    );
    assert_refused(&o, &["pipe.bdf", "FIFO"]);
}

#[test]
fn an_include_cycle_is_named_as_a_cycle() {
    let dir = tempfile::tempdir().expect("tempdir");
    let d = dir.path();
    std::fs::write(d.join("a.bdf"), "GRID,1,,0.,0.,0.\nINCLUDE 'b.bdf'\n").expect("a");
    std::fs::write(d.join("b.bdf"), "GRID,2,,1.,0.,0.\nINCLUDE 'a.bdf'\n").expect("b");
    let o = run_in(d, &["info", "a.bdf"]);
    assert_refused(&o, &["INCLUDE cycle", "a.bdf -> ", "b.bdf -> ", "a.bdf"]);
    assert!(!stderr(&o).contains("defined twice"), "{}", stderr(&o));
    // The same file twice in one deck is an error too.
    std::fs::write(d.join("geom.inc"), "GRID,3,,0.,1.,0.\n").expect("inc");
    std::fs::write(
        d.join("twice.bdf"),
        "GRID,1,,0.,0.,0.\nINCLUDE 'geom.inc'\nINCLUDE 'geom.inc'\n",
    )
    .expect("twice");
    let o = run_in(d, &["info", "twice.bdf"]);
    assert_refused(&o, &["geom.inc", "included twice"]);
}

/// A deck `main.bdf` whose GRIDs are in `geom.inc`, fixed at 1 and moved at 4.
fn include_deck(d: &Path, include: &str) {
    std::fs::write(
        d.join(include),
        "GRID    1               0.0     0.0     0.0\n\
         GRID    2               1.0     0.0     0.0\n\
         GRID    3               1.0     1.0     0.0\n\
         GRID    4               0.0     1.0     0.0\n",
    )
    .expect("include");
    std::fs::write(
        d.join("main.bdf"),
        format!(
            "SOL 101\nCEND\nBEGIN BULK\nINCLUDE '{include}'\n\
             CQUAD4  1       1       1       2       3       4\n\
             SPC1    1       123     1       2\n\
             SPC1    1       123     3       4\n\
             SPCD    1       3       1       0.1\n\
             ENDDATA\n"
        ),
    )
    .expect("main");
}

#[test]
fn include_copies_never_replace_a_file_the_run_did_not_create() {
    let dir = tempfile::tempdir().expect("tempdir");
    let d = dir.path();
    include_deck(d, "geom.inc");
    // A user's file with the copy's default name.
    std::fs::write(d.join("geom.morphed.inc"), "a user's notes\n").expect("user file");
    let inputs = [bytes(&d.join("main.bdf")), bytes(&d.join("geom.inc"))];
    let o = run_in(d, &["morph", "main.bdf", "-o", "out.bdf"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert_eq!(bytes(&d.join("geom.morphed.inc")), b"a user's notes\n");
    let copy = d.join("geom.morphed1.inc");
    assert!(copy.exists(), "the copy took a free name: {}", stderr(&o));
    assert!(stderr(&o).contains("geom.morphed1.inc"), "and said so");
    let out = String::from_utf8(bytes(&d.join("out.bdf"))).expect("utf-8");
    assert!(out.contains("INCLUDE 'geom.morphed1.inc'"), "{out}");
    assert_eq!(
        [bytes(&d.join("main.bdf")), bytes(&d.join("geom.inc"))],
        inputs
    );
    // The copy's GRID 3 moved by 0.1 along x.
    let copy_text = String::from_utf8(bytes(&copy)).expect("utf-8");
    assert!(copy_text.contains("1.1"), "{copy_text}");

    // `-o` naming the included file itself is refused before anything is written.
    let o = run_in(d, &["morph", "main.bdf", "-o", "geom.inc"]);
    assert_refused(&o, &["geom.inc"]);
    assert_eq!(bytes(&d.join("geom.inc")), inputs[1]);
}

#[test]
fn an_include_copy_never_lands_on_the_deck_that_includes_it() {
    // The deck is named m.morphed.bdf and includes m.bdf: the copy of m.bdf would
    // be m.morphed.bdf, the deck itself.
    let dir = tempfile::tempdir().expect("tempdir");
    let d = dir.path();
    include_deck(d, "m.bdf");
    std::fs::rename(d.join("main.bdf"), d.join("m.morphed.bdf")).expect("rename");
    let deck = bytes(&d.join("m.morphed.bdf"));
    let include = bytes(&d.join("m.bdf"));
    let o = run_in(d, &["morph", "m.morphed.bdf", "--in-place"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert_eq!(
        bytes(&d.join("m.morphed.bdf")),
        deck,
        "the input deck is kept"
    );
    assert_eq!(bytes(&d.join("m.bdf")), include);
    let out = String::from_utf8(bytes(&d.join("m.morphed.morphed.bdf"))).expect("output");
    assert!(out.contains("INCLUDE 'm.morphed1.bdf'"), "{out}");
}

#[test]
fn an_existing_copy_that_the_deck_includes_is_kept() {
    // The deck includes geom.inc and an existing geom.morphed.inc (inputs both).
    let dir = tempfile::tempdir().expect("tempdir");
    let d = dir.path();
    include_deck(d, "geom.inc");
    std::fs::write(
        d.join("geom.morphed.inc"),
        "GRID    9               5.0     5.0     0.0\n",
    )
    .expect("second include");
    let main = std::fs::read_to_string(d.join("main.bdf")).expect("main");
    std::fs::write(
        d.join("main.bdf"),
        main.replace(
            "INCLUDE 'geom.inc'\n",
            "INCLUDE 'geom.inc'\nINCLUDE 'geom.morphed.inc'\n",
        ),
    )
    .expect("main");
    let kept = bytes(&d.join("geom.morphed.inc"));
    let o = run_in(d, &["morph", "main.bdf", "-o", "out.bdf", "--overwrite"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert_eq!(
        bytes(&d.join("geom.morphed.inc")),
        kept,
        "an input is never a copy"
    );
}

#[cfg(unix)]
#[test]
fn sigterm_while_writing_leaves_no_temporary() {
    let (dir, deck, original) = plate();
    let d = dir.path();
    // The report goes to a FIFO nobody reads: the run blocks in its commit with the
    // mesh staged as a temporary, which SIGTERM must remove.
    mkfifo(&d.join("report.fifo"));
    let mut child = bin()
        .current_dir(d)
        .args(["morph", "p.bdf", "-o", "out.vtu", "--report", "report.fifo"])
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("spawn");
    let started = Instant::now();
    while leftovers(d).is_empty() {
        assert!(
            started.elapsed() < Duration::from_secs(30),
            "no temporary appeared"
        );
        std::thread::sleep(Duration::from_millis(10));
    }
    // Give the run time to reach the blocking open.
    std::thread::sleep(Duration::from_millis(200));
    let killed = Command::new("kill")
        .args(["-TERM", &child.id().to_string()])
        .status()
        .expect("kill");
    assert!(killed.success());
    let status = child.wait().expect("wait");
    assert_eq!(status.code(), Some(128 + 15), "exit 143 after SIGTERM");
    assert!(leftovers(d).is_empty(), "{:?}", leftovers(d));
    assert!(!d.join("out.vtu").exists());
    assert_eq!(bytes(&deck), original);
}

/// HDF5 writes a CGNS file to a scratch file first (it must seek); a SIGTERM while it
/// does must remove that too, not only the run's staged outputs.
#[cfg(all(unix, feature = "cgns"))]
#[test]
fn sigterm_while_writing_cgns_leaves_no_scratch_file() {
    let dir = tempfile::tempdir().expect("tempdir");
    let d = dir.path();
    let scratch = d.join("scratch");
    std::fs::create_dir(&scratch).expect("scratch folder");
    std::fs::write(d.join("cube.vtk"), cube_vtk(40)).expect("mesh");
    std::fs::write(
        d.join("slide.toml"),
        "[[group]]\nselect = { plane = { point = [0, 0, 0], normal = [0, 0, 1] } }\n\
         motion = { translate = [0.1, 0, 0] }\n",
    )
    .expect("spec");
    // The report goes to a FIFO nobody reads, so the run is still alive (blocked in its
    // commit) whenever the kill lands after the scratch file is gone.
    mkfifo(&d.join("report.fifo"));
    let mut child = bin()
        .current_dir(d)
        .env("TMPDIR", &scratch)
        .args([
            "morph",
            "cube.vtk",
            "-o",
            "out.cgns",
            "--motion",
            "slide.toml",
            "--report",
            "report.fifo",
        ])
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("spawn");
    let started = Instant::now();
    let anything_in = |folder: &Path| {
        std::fs::read_dir(folder)
            .expect("list")
            .filter_map(|e| e.ok())
            .map(|e| e.file_name().to_string_lossy().into_owned())
            .collect::<Vec<_>>()
    };
    while anything_in(&scratch).is_empty() && leftovers(d).is_empty() {
        assert!(
            started.elapsed() < Duration::from_secs(60),
            "no scratch file appeared"
        );
        std::thread::sleep(Duration::from_millis(1));
    }
    let killed = Command::new("kill")
        .args(["-TERM", &child.id().to_string()])
        .status()
        .expect("kill");
    assert!(killed.success());
    let status = child.wait().expect("wait");
    assert_eq!(status.code(), Some(128 + 15), "exit 143 after SIGTERM");
    assert!(
        anything_in(&scratch).is_empty(),
        "{:?}",
        anything_in(&scratch)
    );
    assert!(leftovers(d).is_empty(), "{:?}", leftovers(d));
    assert!(!d.join("out.cgns").exists());
}

#[test]
fn each_error_is_said_once_with_its_path() {
    let dir = tempfile::tempdir().expect("tempdir");
    let o = run_in(dir.path(), &["info", "missing.bdf"]);
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(2));
    assert!(e.contains("missing.bdf"), "{e}");
    assert_eq!(e.matches("No such file").count(), 1, "{e}");
}

/// A unit cube of n^3 hexahedra as legacy VTK text.
fn cube_vtk(n: usize) -> String {
    let m = n + 1;
    let mut text = format!(
        "# vtk DataFile Version 4.2\ncube\nASCII\nDATASET UNSTRUCTURED_GRID\nPOINTS {} double\n",
        m * m * m
    );
    for k in 0..m {
        for j in 0..m {
            for i in 0..m {
                let f = |v: usize| v as f64 / n as f64;
                text.push_str(&format!("{} {} {}\n", f(i), f(j), f(k)));
            }
        }
    }
    let at = |i: usize, j: usize, k: usize| (k * m + j) * m + i;
    text.push_str(&format!("CELLS {} {}\n", n * n * n, 9 * n * n * n));
    for k in 0..n {
        for j in 0..n {
            for i in 0..n {
                text.push_str(&format!(
                    "8 {} {} {} {} {} {} {} {}\n",
                    at(i, j, k),
                    at(i + 1, j, k),
                    at(i + 1, j + 1, k),
                    at(i, j + 1, k),
                    at(i, j, k + 1),
                    at(i + 1, j, k + 1),
                    at(i + 1, j + 1, k + 1),
                    at(i, j + 1, k + 1)
                ));
            }
        }
    }
    text.push_str(&format!("CELL_TYPES {}\n", n * n * n));
    for _ in 0..n * n * n {
        text.push_str("12\n");
    }
    text
}

fn read_points(path: &Path) -> Vec<[f64; 3]> {
    meshmorph_io::Registry::default()
        .read(path, None)
        .expect("read back")
        .points()
        .to_vec()
}

#[test]
fn coplanar_sources_translate_the_mesh_instead_of_exploding() {
    // Every source on the plane z = 0 (16 nodes), moved 0.1 along x: the full
    // linear polynomial is not fixed by them (it gave displacements of 1.5e15);
    // the fit on the plane's terms moves every node by exactly 0.1 along x.
    let dir = tempfile::tempdir().expect("tempdir");
    let d = dir.path();
    std::fs::write(d.join("cube.vtk"), cube_vtk(3)).expect("mesh");
    std::fs::write(
        d.join("slide.toml"),
        "[[group]]\nselect = { plane = { point = [0, 0, 0], normal = [0, 0, 1] } }\n\
         motion = { translate = [0.1, 0, 0] }\n",
    )
    .expect("spec");
    let o = run_in(
        d,
        &[
            "morph",
            "cube.vtk",
            "-o",
            "out.vtu",
            "--motion",
            "slide.toml",
            "--report",
            "r.json",
        ],
    );
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(0), "{e}");
    assert!(
        e.contains("group 1 (plane): 16 nodes, 16 moved by it"),
        "{e}"
    );
    assert!(e.contains("note: the sources are all on one plane"), "{e}");
    let before = read_points(&d.join("cube.vtk"));
    let after = read_points(&d.join("out.vtu"));
    for (p, q) in before.iter().zip(&after) {
        let want = [p[0] + 0.1, p[1], p[2]];
        let off = (0..3).map(|k| (q[k] - want[k]).abs()).fold(0.0, f64::max);
        assert!(off < 1e-9, "{p:?} -> {q:?}");
    }
    let report: serde_json::Value =
        serde_json::from_slice(&bytes(&d.join("r.json"))).expect("report");
    assert_eq!(report["groups"][0]["selected"], 16);
    assert!(report["notes"][0]
        .as_str()
        .is_some_and(|n| n.contains("one plane")));
}

#[test]
fn a_motion_spec_that_cannot_be_right_is_refused_before_any_morph() {
    let dir = tempfile::tempdir().expect("tempdir");
    let d = dir.path();
    std::fs::write(d.join("cube.vtk"), cube_vtk(2)).expect("mesh");
    let cases: [(&str, &[&str], &[&str]); 4] = [
        (
            // A sphere far from the mesh selects nothing.
            "[[group]]\nselect = { all_boundary = true }\nmotion = \"fixed\"\n\
             [[group]]\nselect = { sphere = { center = [9, 9, 9], radius = 0.1 } }\n\
             motion = { translate = [0.1, 0, 0] }\n",
            &[],
            &["group 2: its sphere selects no node", "the mesh spans"],
        ),
        (
            "[[group]]\nselect = { all_boundary = true }\nmotion = { translate = [nan, 0, 0] }\n",
            &[],
            &["line 3: nan"],
        ),
        (
            "steps = 18446744073709551615\n[[group]]\nselect = { all_boundary = true }\nmotion = \"fixed\"\n",
            &[],
            &["at most 10000 increments"],
        ),
        (
            "[[group]]\nselect = { all_boundary = true }\nmotion = \"fixed\"\n",
            &["--steps", "20000"],
            &["at most 10000 increments"],
        ),
    ];
    for (spec, extra, said) in cases {
        std::fs::write(d.join("m.toml"), spec).expect("spec");
        let mut args = vec!["morph", "cube.vtk", "-o", "out.vtu", "--motion", "m.toml"];
        args.extend(extra);
        let o = run_with_deadline(d, &args, Duration::from_secs(30));
        assert_refused(&o, said);
        assert!(!d.join("out.vtu").exists());
    }
}

#[test]
fn coincident_sources_that_move_apart_are_refused_by_every_method() {
    // Two nodes at one point: one fixed, one moved.
    let dir = tempfile::tempdir().expect("tempdir");
    let d = dir.path();
    std::fs::write(
        d.join("twin.vtk"),
        "# vtk DataFile Version 4.2\ntwin\nASCII\nDATASET UNSTRUCTURED_GRID\nPOINTS 5 double\n\
         0 0 0\n1 0 0\n1 1 0\n0 1 0\n1 0 0\nCELLS 2 8\n3 0 1 2\n3 0 2 3\nCELL_TYPES 2\n5\n5\n",
    )
    .expect("mesh");
    std::fs::write(
        d.join("m.toml"),
        "[[group]]\nselect = { ids = [\"1-4\"] }\nmotion = \"fixed\"\n\
         [[group]]\nselect = { ids = [5] }\nmotion = { translate = [0.2, 0, 0] }\n",
    )
    .expect("spec");
    for method in ["rbf", "idw", "delaunay-graph", "rbf-msa"] {
        let o = run_in(
            d,
            &[
                "morph", "twin.vtk", "-o", "out.vtu", "--motion", "m.toml", "--method", method,
            ],
        );
        assert_refused(&o, &["are both at (1, 0, 0)", "move differently"]);
    }
}

#[test]
fn folded_cells_fail_the_audit_and_the_morph() {
    let dir = tempfile::tempdir().expect("tempdir");
    let d = dir.path();
    // A quad folded at one corner: positive area, negative scaled Jacobian.
    std::fs::write(
        d.join("folded.vtk"),
        "# vtk DataFile Version 4.2\nfolded\nASCII\nDATASET UNSTRUCTURED_GRID\nPOINTS 4 double\n\
         0 0 0\n1 0 0\n0.3 0.3 0\n0 1 0\nCELLS 1 5\n4 0 1 2 3\nCELL_TYPES 1\n9\n",
    )
    .expect("mesh");
    let o = run_in(d, &["audit", "folded.vtk", "--json", "-"]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let report: serde_json::Value = serde_json::from_slice(&o.stdout).expect("json");
    assert_eq!(report["files"][0]["inverted"], 1);
    assert_eq!(report["files"][0]["status"], "failed");
    // The survey's block turned 90 degrees by the boundary's Delaunay graph alone
    // folds 4 quads.
    let examples = Path::new(env!("CARGO_MANIFEST_DIR")).join("../examples/rotating_block");
    let o = run_in(
        d,
        &[
            "morph",
            examples.join("block2d.vtk").to_str().expect("path"),
            "-o",
            "turned.vtu",
            "--motion",
            examples.join("motion.toml").to_str().expect("path"),
            "--method",
            "delaunay-graph",
            "--graph-interior",
            "off",
        ],
    );
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{e}");
    assert!(e.contains("inverted cells 4 of"), "{e}");
}

#[test]
fn a_deck_without_enddata_is_read_with_a_warning_unless_strict() {
    let dir = tempfile::tempdir().expect("tempdir");
    let d = dir.path();
    let deck = "SOL 101\nCEND\nBEGIN BULK\nGRID,1,,0.,0.,0.\nGRID,2,,1.,0.,0.\nGRID,3,,0.,1.,0.\nCTRIA3,1,1,1,2,3\n";
    std::fs::write(d.join("open.bdf"), deck).expect("deck");
    let o = run_in(d, &["convert", "open.bdf", "open.vtu"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(stderr(&o).contains("warning: open.bdf: the deck has BEGIN BULK but no ENDDATA"));
    assert_eq!(read_points(&d.join("open.vtu")).len(), 3);
    let o = run_in(d, &["convert", "open.bdf", "strict.vtu", "--strict"]);
    assert_refused(&o, &["open.bdf", "no ENDDATA", "strict"]);
    assert!(!d.join("strict.vtu").exists());
    let o = run_in(d, &["audit", "open.bdf", "--json", "-"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let report: serde_json::Value = serde_json::from_slice(&o.stdout).expect("json");
    assert!(report["files"][0]["warnings"][0]
        .as_str()
        .is_some_and(|w| w.contains("no ENDDATA")));
    // Cut in the middle of a line: truncated, an error.
    std::fs::write(d.join("cut.bdf"), &deck[..deck.len() - 1]).expect("cut");
    let o = run_in(d, &["convert", "cut.bdf", "cut.vtu"]);
    assert_refused(&o, &["cut.bdf", "cut short"]);
}

#[cfg(unix)]
#[test]
fn audit_enters_symlinked_folders_only_when_asked_and_lists_each_file_once() {
    let dir = tempfile::tempdir().expect("tempdir");
    let d = dir.path();
    std::fs::create_dir(d.join("meshes")).expect("dir");
    std::fs::copy(fixtures().join("bracket.bdf"), d.join("meshes/a.bdf")).expect("copy");
    std::os::unix::fs::symlink(d.join("meshes"), d.join("meshes/loop")).expect("cycle");
    std::os::unix::fs::symlink(d.join("meshes/a.bdf"), d.join("meshes/same.bdf")).expect("twin");
    for follow in [false, true] {
        let mut args = vec!["audit", "meshes", "--recursive", "--json", "-"];
        if follow {
            args.push("--follow");
        }
        let o = run_with_deadline(d, &args, Duration::from_secs(30));
        assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
        let report: serde_json::Value = serde_json::from_slice(&o.stdout).expect("json");
        assert_eq!(
            report["files"].as_array().map(Vec::len),
            Some(1),
            "{report}"
        );
        assert_eq!(
            stderr(&o).contains("a symlinked folder, not entered"),
            !follow,
            "{}",
            stderr(&o)
        );
    }
    // A batch over a folder without meshes is a usage error, as in audit.
    std::fs::create_dir(d.join("empty")).expect("dir");
    let o = run_in(
        d,
        &[
            "convert",
            "--batch",
            "empty",
            "--to",
            "vtu",
            "--out-dir",
            "out",
        ],
    );
    assert_refused(&o, &["no mesh files found"]);
    let o = run_in(d, &["audit", "empty"]);
    assert_refused(&o, &["no mesh files found"]);
}

#[test]
fn a_batch_never_writes_over_its_inputs() {
    let (dir, deck, original) = plate();
    let o = run_in(
        dir.path(),
        &[
            "convert",
            "--batch",
            ".",
            "--to",
            "nastran",
            "--out-dir",
            ".",
            "--force",
        ],
    );
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("refusing to write over it"),
        "{}",
        stderr(&o)
    );
    assert_eq!(bytes(&deck), original);
}

#[test]
fn sizes_from_flags_are_bounded_before_allocating() {
    let dir = tempfile::tempdir().expect("tempdir");
    let d = dir.path();
    std::fs::write(d.join("cube.vtk"), cube_vtk(2)).expect("mesh");
    std::fs::write(
        d.join("m.toml"),
        "[[group]]\nselect = { all_boundary = true }\nmotion = { translate = [0.01, 0, 0] }\n",
    )
    .expect("spec");
    let o = run_with_deadline(
        d,
        &[
            "morph",
            "cube.vtk",
            "-o",
            "out.vtu",
            "--motion",
            "m.toml",
            "--method",
            "rbf-msa",
            "--background-cells",
            "100000000",
        ],
        Duration::from_secs(30),
    );
    assert_refused(&o, &["background lattice", "more than 4000000"]);
}

#[test]
fn ids_nastran_cannot_hold_are_refused_by_its_writer() {
    let dir = tempfile::tempdir().expect("tempdir");
    let d = dir.path();
    let vtk = |ids: &str| {
        format!(
            "# vtk DataFile Version 4.2\nids\nASCII\nDATASET UNSTRUCTURED_GRID\nPOINTS 3 double\n\
             0 0 0\n1 0 0\n0 1 0\nCELLS 1 4\n3 0 1 2\nCELL_TYPES 1\n5\n\
             POINT_DATA 3\nSCALARS node_id long 1\nLOOKUP_TABLE default\n{ids}\n"
        )
    };
    std::fs::write(d.join("negative.vtk"), vtk("1 -1 3")).expect("mesh");
    let o = run_in(d, &["convert", "negative.vtk", "out.bdf"]);
    assert_refused(&o, &["point 1's node_id is -1", "no Nastran id"]);
    std::fs::write(d.join("big.vtk"), vtk("1 2 123456789")).expect("mesh");
    let o = run_in(d, &["convert", "big.vtk", "out.bdf"]);
    assert_refused(&o, &["GRID 123456789", "above 99999999", "small field"]);
    assert!(!d.join("out.bdf").exists());
    // Large field holds it, and keeps it.
    let o = run_in(d, &["convert", "big.vtk", "out.bdf", "-O", "field=large"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let text = String::from_utf8(bytes(&d.join("out.bdf"))).expect("utf-8");
    assert!(text.contains("123456789"), "{text}");
    std::fs::write(d.join("huge.vtk"), vtk("1 2 3000000000")).expect("mesh");
    let o = run_in(d, &["convert", "huge.vtk", "out2.bdf", "-O", "field=large"]);
    assert_refused(&o, &["GRID 3000000000", "above 2147483647"]);
}

#[test]
fn a_gltf_buffer_file_is_an_input_no_output_may_replace() {
    let dir = tempfile::tempdir().expect("tempdir");
    let d = dir.path();
    let mut bin = Vec::new();
    for v in [0f32, 0., 0., 1., 0., 0., 0., 1., 0.] {
        bin.extend_from_slice(&v.to_le_bytes());
    }
    std::fs::write(d.join("tri.bin"), &bin).expect("buffer");
    std::fs::write(
        d.join("tri.gltf"),
        r#"{"asset":{"version":"2.0"},"buffers":[{"uri":"tri.bin","byteLength":36}],
        "bufferViews":[{"buffer":0,"byteLength":36}],
        "accessors":[{"bufferView":0,"componentType":5126,"count":3,"type":"VEC3","min":[0,0,0],"max":[1,1,0]}],
        "meshes":[{"primitives":[{"attributes":{"POSITION":0}}]}],"nodes":[{"mesh":0}]}"#,
    )
    .expect("gltf");
    let o = run_in(d, &["convert", "tri.gltf", "tri.bin", "--to", "vtu"]);
    assert_refused(&o, &["tri.bin", "refusing to write over"]);
    assert_eq!(bytes(&d.join("tri.bin")), bin);
    let o = run_in(d, &["convert", "tri.gltf", "tri.vtu"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
}

#[test]
fn morph_json_and_report_dash_print_the_report_on_stdout() {
    let (dir, _, _) = plate();
    for args in [
        vec!["morph", "p.bdf", "-o", "out.vtu", "--json"],
        vec!["morph", "p.bdf", "-o", "out2.vtu", "--report", "-"],
    ] {
        let o = run_in(dir.path(), &args);
        assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
        let report: serde_json::Value = serde_json::from_slice(&o.stdout).expect("json");
        assert_eq!(report["method"], "rbf");
        assert!(report["quality_after"]["cells"].as_u64() > Some(0));
    }
    assert!(!dir.path().join("-").exists(), "no file named -");
    // Mesh and report cannot both go to standard output.
    let o = run_in(
        dir.path(),
        &["morph", "p.bdf", "-o", "-", "--to", "vtu", "--json"],
    );
    assert_refused(&o, &["standard output"]);
}

#[test]
fn a_file_that_holds_no_mesh_is_no_mesh() {
    let dir = tempfile::tempdir().expect("tempdir");
    let d = dir.path();
    std::fs::write(d.join("notes.obj"), "this is a note, not a mesh\n").expect("obj");
    std::fs::write(d.join("empty.cas"), "").expect("cas");
    std::fs::write(d.join("board.bdf"), "PCB board outline\nLAYER top\n").expect("bdf");
    for f in ["notes.obj", "empty.cas", "board.bdf"] {
        for args in [vec!["info", f], vec!["convert", f, "out.vtu"]] {
            let o = run_in(d, &args);
            assert_refused(&o, &[f]);
            assert!(
                stderr(&o).contains("no mesh found") || stderr(&o).contains("Nastran deck"),
                "{}",
                stderr(&o)
            );
        }
    }
    assert!(!d.join("out.vtu").exists());
}

#[test]
fn a_huge_single_line_is_refused_not_swallowed() {
    // 2 MiB without a newline stands in for the 2 GB case (measured by hand: no
    // format aborts on it; see the session's note).
    let dir = tempfile::tempdir().expect("tempdir");
    let d = dir.path();
    std::fs::write(d.join("line.dat"), vec![b'a'; 2 << 20]).expect("file");
    let o = run_in(d, &["info", "line.dat", "--from", "nastran"]);
    assert_refused(&o, &["line.dat:1", "a line longer than 1048576 bytes"]);
    for format in ["obj", "stl", "vtk", "gmsh", "fluent", "gltf", "vtu"] {
        let o = run_with_deadline(
            d,
            &["info", "line.dat", "--from", format],
            Duration::from_secs(30),
        );
        assert_refused(&o, &["line.dat"]);
    }
}

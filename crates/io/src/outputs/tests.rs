use super::*;

fn write(path: &Path, text: &str) {
    std::fs::write(path, text).expect("write fixture");
}

fn read(path: &Path) -> String {
    std::fs::read_to_string(path).expect("read back")
}

/// Names in `dir` that are leftovers of the write path.
fn leftovers(dir: &Path) -> Vec<String> {
    std::fs::read_dir(dir)
        .expect("list")
        .filter_map(|e| e.ok())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.contains(".meshmorph-"))
        .collect()
}

fn kind_of(e: FileError) -> FileErrorKind {
    e.kind
}

#[test]
fn an_output_that_is_an_input_is_refused_by_any_name() {
    let dir = tempfile::tempdir().expect("tempdir");
    let input = dir.path().join("m.bdf");
    write(&input, "GRID 1\n");
    let hard = dir.path().join("hard.bdf");
    std::fs::hard_link(&input, &hard).expect("hard link");
    #[cfg(unix)]
    std::os::unix::fs::symlink(&input, dir.path().join("soft.bdf")).expect("symlink");
    let mut names = vec![
        input.clone(),
        dir.path().join(".").join("m.bdf"),
        dir.path().join("sub").join("..").join("m.bdf"),
        hard,
    ];
    std::fs::create_dir(dir.path().join("sub")).expect("sub");
    #[cfg(unix)]
    names.push(dir.path().join("soft.bdf"));
    for name in names {
        let mut run = Outputs::new();
        run.input(&input).expect("input");
        match run.output(&name).map_err(kind_of) {
            Err(FileErrorKind::IsInput(p)) => assert_eq!(p, input),
            other => panic!("{}: {other:?}", name.display()),
        }
    }
    assert_eq!(read(&input), "GRID 1\n");
}

#[test]
fn an_input_declared_after_an_output_is_checked_too() {
    let dir = tempfile::tempdir().expect("tempdir");
    let include = dir.path().join("geom.inc");
    write(&include, "GRID 1\n");
    let mut run = Outputs::new();
    run.output(&include).expect("output first");
    assert!(matches!(
        run.input(&include).map_err(kind_of),
        Err(FileErrorKind::InputIsOutput(_))
    ));
}

#[test]
fn replacing_an_allowed_input_works() {
    let dir = tempfile::tempdir().expect("tempdir");
    let input = dir.path().join("m.bdf");
    write(&input, "old\n");
    let mut run = Outputs::new();
    run.input(&input).expect("input");
    run.allow_replacing(&input);
    let id = run.output(&input).expect("allowed");
    run.stage_bytes(id, b"new\n").expect("stage");
    run.commit().expect("commit");
    assert_eq!(read(&input), "new\n");
    assert!(leftovers(dir.path()).is_empty());
}

#[test]
fn two_outputs_may_not_be_one_file() {
    let dir = tempfile::tempdir().expect("tempdir");
    let a = dir.path().join("a.vtu");
    let mut run = Outputs::new();
    run.output(&a).expect("first");
    let again = dir.path().join(".").join("a.vtu");
    match run.output(&again).map_err(kind_of) {
        Err(FileErrorKind::SameOutput(p)) => assert_eq!(p, a),
        other => panic!("{other:?}"),
    }
    run.output(Path::new("-")).expect("stdout once");
    assert!(matches!(
        run.output(Path::new("-")).map_err(kind_of),
        Err(FileErrorKind::StdoutTwice)
    ));
}

#[test]
fn a_missing_folder_is_found_before_any_work() {
    let dir = tempfile::tempdir().expect("tempdir");
    let out = dir.path().join("nowhere").join("a.vtu");
    match Outputs::new().output(&out).map_err(kind_of) {
        Err(FileErrorKind::NoFolder(f)) => assert_eq!(f, dir.path().join("nowhere")),
        other => panic!("{other:?}"),
    }
}

#[test]
fn a_read_only_file_is_refused() {
    let dir = tempfile::tempdir().expect("tempdir");
    let out = dir.path().join("locked.vtu");
    write(&out, "keep\n");
    let mut p = std::fs::metadata(&out).expect("meta").permissions();
    p.set_readonly(true);
    std::fs::set_permissions(&out, p).expect("chmod");
    assert!(matches!(
        Outputs::new().output(&out).map_err(kind_of),
        Err(FileErrorKind::ReadOnly)
    ));
    assert_eq!(read(&out), "keep\n");
}

#[cfg(unix)]
#[test]
fn a_symlink_writes_its_target_and_stays_a_symlink() {
    let dir = tempfile::tempdir().expect("tempdir");
    let real = dir.path().join("real.vtu");
    write(&real, "old\n");
    let link = dir.path().join("link.vtu");
    std::os::unix::fs::symlink("real.vtu", &link).expect("symlink");
    let mut run = Outputs::new();
    let id = run.output(&link).expect("output");
    run.stage_bytes(id, b"new\n").expect("stage");
    run.commit().expect("commit");
    assert!(std::fs::symlink_metadata(&link)
        .expect("meta")
        .file_type()
        .is_symlink());
    assert_eq!(read(&real), "new\n");
    let dangling = dir.path().join("dangling.vtu");
    std::os::unix::fs::symlink("missing.vtu", &dangling).expect("symlink");
    assert!(matches!(
        Outputs::new().output(&dangling).map_err(kind_of),
        Err(FileErrorKind::DanglingLink(_))
    ));
}

#[cfg(unix)]
fn mkfifo(path: &Path) {
    let status = std::process::Command::new("mkfifo")
        .arg(path)
        .status()
        .expect("mkfifo");
    assert!(status.success());
}

#[cfg(unix)]
#[test]
fn a_fifo_is_written_in_place_and_refused_as_input() {
    use std::os::unix::fs::FileTypeExt;
    let dir = tempfile::tempdir().expect("tempdir");
    let fifo = dir.path().join("pipe.vtu");
    mkfifo(&fifo);
    assert!(matches!(
        check_input(&fifo).map_err(kind_of),
        Err(FileErrorKind::NotAFile(_))
    ));
    let reader = {
        let fifo = fifo.clone();
        std::thread::spawn(move || std::fs::read_to_string(fifo).expect("read fifo"))
    };
    let mut run = Outputs::new();
    let id = run.output(&fifo).expect("output");
    run.stage_bytes(id, b"through the pipe\n").expect("stage");
    run.commit().expect("commit");
    assert_eq!(reader.join().expect("reader"), "through the pipe\n");
    assert!(std::fs::symlink_metadata(&fifo)
        .expect("meta")
        .file_type()
        .is_fifo());
}

#[test]
fn a_folder_is_no_input_file_and_an_output_only_of_files_staged_in_it() {
    let dir = tempfile::tempdir().expect("tempdir");
    assert!(matches!(
        check_input(dir.path()).map_err(kind_of),
        Err(FileErrorKind::NotAFile(_))
    ));
    let mut run = Outputs::new();
    let id = run.output(dir.path()).expect("a folder output");
    assert!(run.stage_bytes(id, b"one stream").is_err());
    run.stage_files(id, vec![(dir.path().join("a/b/c.txt"), b"c".to_vec())])
        .expect("files under it");
    run.commit().expect("commit");
    assert_eq!(
        std::fs::read(dir.path().join("a/b/c.txt")).expect("c"),
        b"c"
    );
}

#[test]
fn staged_files_are_all_or_nothing_and_their_new_folders_go_on_failure() {
    let dir = tempfile::tempdir().expect("tempdir");
    let case = dir.path().join("case");
    std::fs::create_dir(&case).expect("case");
    std::fs::write(case.join("kept"), b"old").expect("kept");
    // A folder where a file should go makes the commit fail after the first file.
    std::fs::create_dir(case.join("blocked")).expect("blocked");
    let mut run = Outputs::new();
    let id = run.output(&case).expect("output");
    let staged = run.stage_files(
        id,
        vec![
            (case.join("kept"), b"new".to_vec()),
            (case.join("new/deeper/file"), b"x".to_vec()),
            (case.join("blocked"), b"y".to_vec()),
        ],
    );
    assert!(matches!(
        staged.map_err(|e| e.kind),
        Err(FileErrorKind::NotAFile(_))
    ));
    // A folder made where a file goes after staging makes its rename fail at
    // commit (as root too): the earlier renames are undone, the new folders removed.
    let mut run = Outputs::new();
    let id = run.output(&case).expect("output");
    run.stage_files(
        id,
        vec![
            (case.join("kept"), b"new".to_vec()),
            (case.join("new/deeper/file"), b"x".to_vec()),
            (case.join("late"), b"z".to_vec()),
        ],
    )
    .expect("stage");
    std::fs::create_dir_all(case.join("late/full")).expect("late");
    assert!(run.commit().is_err(), "a rename over a folder fails");
    assert_eq!(std::fs::read(case.join("kept")).expect("kept"), b"old");
    assert!(!case.join("new").exists(), "the new folders are removed");
    let left: Vec<_> = std::fs::read_dir(&case)
        .expect("case")
        .map(|e| e.expect("entry").file_name().to_string_lossy().into_owned())
        .collect();
    let mut left = left;
    left.sort();
    assert_eq!(
        left,
        ["blocked", "kept", "late"],
        "no temporaries or backups left"
    );
}

#[test]
fn an_input_inside_a_folder_output_is_refused_unless_its_folder_may_be_replaced() {
    let dir = tempfile::tempdir().expect("tempdir");
    let case = dir.path().join("case");
    std::fs::create_dir(&case).expect("case");
    std::fs::write(case.join("points"), b"old").expect("points");
    let mut run = Outputs::new();
    run.input(&case).expect("a folder input");
    run.input(&case.join("points")).expect("its file");
    let id = run.output(&dir.path().join("other")).expect("output");
    let refused = run.stage_files(id, vec![(case.join("points"), b"new".to_vec())]);
    assert!(matches!(
        refused.map_err(|e| e.kind),
        Err(FileErrorKind::IsInput(_))
    ));
    run.allow_replacing(&case);
    run.stage_files(id, vec![(case.join("points"), b"new".to_vec())])
        .expect("allowed");
    run.commit().expect("commit");
    assert_eq!(std::fs::read(case.join("points")).expect("points"), b"new");
}

#[test]
fn a_failed_rename_puts_every_file_back() {
    let dir = tempfile::tempdir().expect("tempdir");
    let first = dir.path().join("deck.bdf");
    write(&first, "old deck\n");
    let second = dir.path().join("geom.morphed.inc");
    let mut run = Outputs::new();
    let a = run.output(&first).expect("first");
    let b = run.output(&second).expect("second");
    run.stage_bytes(a, b"new deck\n").expect("stage a");
    run.stage_bytes(b, b"new include\n").expect("stage b");
    // The second target becomes a non-empty folder: its rename fails.
    std::fs::create_dir(&second).expect("dir");
    write(&second.join("x"), "x");
    assert!(run.commit().is_err());
    assert_eq!(read(&first), "old deck\n");
    assert!(second.is_dir());
    assert!(
        leftovers(dir.path()).is_empty(),
        "{:?}",
        leftovers(dir.path())
    );
}

#[test]
fn a_new_file_is_removed_when_a_later_rename_fails() {
    let dir = tempfile::tempdir().expect("tempdir");
    let first = dir.path().join("new.bdf");
    let second = dir.path().join("blocked");
    let mut run = Outputs::new();
    let a = run.output(&first).expect("first");
    let b = run.output(&second).expect("second");
    run.stage_bytes(a, b"new\n").expect("stage a");
    run.stage_bytes(b, b"new\n").expect("stage b");
    std::fs::create_dir(&second).expect("dir");
    write(&second.join("x"), "x");
    assert!(run.commit().is_err());
    assert!(!first.exists());
    assert!(leftovers(dir.path()).is_empty());
}

#[test]
fn nothing_is_written_without_a_commit_and_no_temporary_stays() {
    let dir = tempfile::tempdir().expect("tempdir");
    let out = dir.path().join("a.vtu");
    write(&out, "old\n");
    {
        let mut run = Outputs::new();
        let id = run.output(&out).expect("output");
        run.stage_bytes(id, b"new\n").expect("stage");
        assert_eq!(leftovers(dir.path()).len(), 1);
        let failed = run.stage(id, |_| Err(FormatError::Unsupported("boom".into())));
        assert!(failed.is_err());
    }
    assert_eq!(read(&out), "old\n");
    assert!(leftovers(dir.path()).is_empty());
}

#[cfg(unix)]
#[test]
fn modes_are_kept_or_default_to_0644() {
    use std::os::unix::fs::PermissionsExt;
    let dir = tempfile::tempdir().expect("tempdir");
    let kept = dir.path().join("kept.vtu");
    write(&kept, "old\n");
    std::fs::set_permissions(&kept, Permissions::from_mode(0o640)).expect("chmod");
    let fresh = dir.path().join("fresh.vtu");
    let mut run = Outputs::new();
    let a = run.output(&kept).expect("kept");
    let b = run.output(&fresh).expect("fresh");
    run.stage_bytes(a, b"new\n").expect("a");
    run.stage_bytes(b, b"new\n").expect("b");
    run.commit().expect("commit");
    let mode = |p: &Path| std::fs::metadata(p).expect("meta").permissions().mode() & 0o777;
    assert_eq!(mode(&kept), 0o640);
    assert_eq!(mode(&fresh), 0o644);
}

#[test]
fn is_free_knows_inputs_outputs_and_existing_files() {
    let dir = tempfile::tempdir().expect("tempdir");
    let input = dir.path().join("geom.inc");
    write(&input, "GRID 1\n");
    let old = dir.path().join("geom.morphed.inc");
    write(&old, "a user's file\n");
    let mut run = Outputs::new();
    run.input(&input).expect("input");
    let planned = dir.path().join("out.bdf");
    run.output(&planned).expect("output");
    assert!(!run.is_free(&input, true));
    assert!(!run.is_free(&planned, true));
    assert!(!run.is_free(&old, false));
    assert!(run.is_free(&old, true));
    assert!(run.is_free(&dir.path().join("geom.morphed2.inc"), false));
}

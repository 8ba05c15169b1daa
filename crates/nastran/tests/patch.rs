//! The deck patcher on hand-written decks: each field format, tabs, comments and
//! continuation markers, a GRID in a CP system, an INCLUDE, and widening.

use std::path::Path;

use meshmorph_nastran::{patch_grid_positions, read_bulk_data_file};

fn patch(
    dir: &Path,
    name: &str,
    deck: &str,
    moves: &[(u64, [f64; 3])],
) -> meshmorph_nastran::DeckPatch {
    let path = dir.join(name);
    std::fs::write(&path, deck).expect("write");
    let model = read_bulk_data_file(&path).expect("read");
    let out = dir.join("out").join(name);
    std::fs::create_dir_all(out.parent().expect("dir")).expect("dir");
    patch_grid_positions(
        &model,
        &out,
        |id| moves.iter().find(|(g, _)| *g == id).map(|(_, p)| *p),
        |_| true,
    )
    .expect("patch")
}

fn text(p: &meshmorph_nastran::DeckPatch, k: usize) -> String {
    String::from_utf8(p.files[k].text.clone()).expect("utf-8")
}

#[test]
fn small_large_and_free_fields_change_only_coordinates() {
    let dir = tempfile::tempdir().expect("tmp");
    let deck = "SOL 101\r\nCEND\r\nBEGIN BULK\r\n$ a comment\r\n\
GRID    1       0       1.0     2.0     3.0             $ keep me\r\n\
GRID*   2               0               4.0             5.0             +G2\r\n\
+G2     6.0\r\n\
GRID,3,,7.,8.,9.\r\n\
GRID\t4\t\t1.\t1.\t1.\r\n\
CQUAD4  1       1       1       2       3       4\r\n\
ENDDATA\r\n";
    let p = patch(
        dir.path(),
        "deck.bdf",
        deck,
        &[
            (1, [1.5, 2.0, 3.0]),
            (2, [4.0, 5.25, 6.125]),
            (3, [7.0, 8.5, 9.0]),
            (4, [1.0, 1.0, 0.5]),
        ],
    );
    assert_eq!(p.moved, 4);
    assert!(p.widened.is_empty());
    let t = text(&p, 0);
    let lines: Vec<&str> = t.split("\r\n").collect();
    assert_eq!(
        lines[0..4],
        ["SOL 101", "CEND", "BEGIN BULK", "$ a comment"]
    );
    // Left-aligned fields stay left-aligned; unmoved components keep their text.
    assert_eq!(
        lines[4],
        "GRID    1       0       1.5     2.0     3.0             $ keep me"
    );
    assert_eq!(
        lines[5],
        "GRID*   2               0               4.0             5.25            +G2"
    );
    assert_eq!(lines[6], "+G2     6.125");
    assert_eq!(lines[7], "GRID,3,,7.,8.5,9.");
    // A tabbed line is spelled out in columns, its other fields kept.
    assert_eq!(lines[8], "GRID    4               1.      1.      .5");
    assert_eq!(
        lines[9],
        "CQUAD4  1       1       1       2       3       4"
    );
    assert!(t.ends_with("ENDDATA\r\n"));
}

#[test]
fn grids_in_an_include_are_changed_in_its_copy() {
    let dir = tempfile::tempdir().expect("tmp");
    std::fs::write(
        dir.path().join("nodes.inc"),
        "GRID    1               0.      0.      0.\nGRID    2               1.      0.      0.\n",
    )
    .expect("write");
    std::fs::write(dir.path().join("props.inc"), "PSHELL  1       1       .1\n").expect("write");
    let deck = "BEGIN BULK\nINCLUDE 'nodes.inc'\nINCLUDE 'props.inc'\nCROD    1       1       1       2\nENDDATA\n";
    let p = patch(dir.path(), "main.bdf", deck, &[(2, [1.25, 0.0, 0.0])]);
    assert_eq!(p.files.len(), 2, "the output and the copy of nodes.inc");
    let main = text(&p, 0);
    assert!(main.contains("INCLUDE 'nodes.morphed.inc'\n"), "{main}");
    // props.inc is not copied; the output is elsewhere, so its INCLUDE names the original.
    let props = dir.path().join("props.inc").canonicalize().expect("path");
    assert!(
        main.contains(&format!("INCLUDE '{}'", props.display())),
        "{main}"
    );
    let copy = &p.files[1];
    assert_eq!(
        copy.output.file_name().and_then(|n| n.to_str()),
        Some("nodes.morphed.inc")
    );
    assert_eq!(
        String::from_utf8(copy.text.clone()).expect("utf-8"),
        "GRID    1               0.      0.      0.\nGRID    2               1.25    0.      0.\n"
    );
}

#[test]
fn a_position_eight_columns_cannot_hold_is_widened() {
    let dir = tempfile::tempdir().expect("tmp");
    let deck = "GRID    1               1000000.0.      0.\nGRID    2               1000001.0.      0.\nENDDATA\n";
    let p = patch(
        dir.path(),
        "far.bdf",
        deck,
        &[(2, [1000001.123456, 0.0, 0.0])],
    );
    assert_eq!(p.widened, vec![2]);
    let t = text(&p, 0);
    let lines: Vec<&str> = t.lines().collect();
    assert_eq!(lines[0], "GRID    1               1000000.0.      0.");
    assert!(lines[1].starts_with("GRID*                  2"), "{t}");
    assert!(lines[1].contains("1000001.123456"), "{t}");
    assert!(lines[2].starts_with("*"), "{t}");
    // Read back, it is where it was put.
    let back = dir.path().join("back.bdf");
    std::fs::write(&back, &t).expect("write");
    let model = read_bulk_data_file(&back).expect("read");
    assert_eq!(model.grids[1].position, [1000001.123456, 0.0, 0.0]);
}

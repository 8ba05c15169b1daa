//! The deck syntax the reader promises, on small decks with known answers: INCLUDE
//! split over lines and nested relative paths, tabs, columns past 72, comments,
//! Nastran reals, implicit and explicit continuations.

use meshmorph_nastran::{read_bulk_data_file, read_mesh_file};

#[test]
fn includes_split_over_lines_nested_and_relative() {
    let dir = tempfile::tempdir().expect("tempdir");
    let sub = dir.path().join("sub dir");
    std::fs::create_dir(&sub).expect("mkdir");
    std::fs::write(
        dir.path().join("main.bdf"),
        "SOL 101\nCEND\nBEGIN BULK\nGRID     1              0.      0.      0.\nINCLUDE 'sub dir/\n  grids.inc' $ split over two lines\nCTRIA3   1       1       1       2       3\nENDDATA\n",
    )
    .expect("write");
    // Relative to the including file, which is in `sub dir`.
    std::fs::write(
        sub.join("grids.inc"),
        "GRID     2              1.      0.      0.\nINCLUDE \"more.inc\"\n",
    )
    .expect("write");
    std::fs::write(
        sub.join("more.inc"),
        "$ tabs, Nastran reals, field 10 ignored\nGRID\t3\t\t1.5D0\t1.+0\t-.0\t\t\t\t12345678\n",
    )
    .expect("write");
    let model = read_bulk_data_file(&dir.path().join("main.bdf")).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(model.grids.len(), 3);
    assert_eq!(model.grids[2].position, [1.5, 1.0, -0.0]);
    assert_eq!(model.files.0.len(), 3, "main deck and two includes");
    assert_eq!(
        model.header,
        vec!["SOL 101".to_string(), "CEND".to_string()]
    );
    let mesh = read_mesh_file(&dir.path().join("main.bdf"))
        .expect("mesh")
        .mesh;
    assert_eq!(mesh.cell_count(), 1);
    assert_eq!(mesh.points()[1], [1.0, 0.0, 0.0]);
}

#[test]
fn continuations_of_every_kind_and_columns_past_72() {
    let dir = tempfile::tempdir().expect("tempdir");
    let deck = dir.path().join("c.bdf");
    let mut text = String::from("BEGIN BULK\n");
    for (id, x) in [
        (1, 0.0),
        (2, 1.0),
        (3, 1.0),
        (4, 0.0),
        (5, 0.0),
        (6, 1.0),
        (7, 1.0),
        (8, 0.0),
    ] {
        let y = if [3, 4, 7, 8].contains(&id) { 1.0 } else { 0.0 };
        let z = if id > 4 { 1.0 } else { 0.0 };
        // Large field with an implicit continuation (blank first field), which
        // stays in large field.
        text.push_str(&format!(
            "GRID*   {id:>16}{:>16}{x:>16.3}{y:>16.3}\n        {z:>16.3}\n",
            ""
        ));
    }
    // Small field, explicit continuation, a sequence number in columns 73-80 of the
    // second line (ignored: not a continuation marker).
    text.push_str("CHEXA    1       1       1       2       3       4       5       6       +C1\n");
    text.push_str(
        "+C1      7       8                                                       SEQ00001\n",
    );
    text.push_str("ENDDATA\n");
    std::fs::write(&deck, text).expect("write");
    let model = read_bulk_data_file(&deck).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(model.elements[0].nodes[..8], [1, 2, 3, 4, 5, 6, 7, 8]);
    assert_eq!(model.grids[6].position, [1.0, 1.0, 1.0]);
    let mesh = read_mesh_file(&deck).expect("mesh").mesh;
    assert_eq!(mesh.cells()[0].cell(0), &[0, 1, 2, 3, 4, 5, 6, 7]);
}

/// Issue 17: a free-field line with too many fields names how many it has and how
/// many fit, for small- and large-field cards alike, and never contradicts itself.
#[test]
fn a_long_free_field_line_counts_its_fields_right() {
    let cases = [
        ("GRID,1,,0.,0.,0.,,,,9,10\n", 11, 10),
        ("GRID*,1,,0.,0.,0.,,\n", 8, 6),
        ("GRID*,1,,0.,0.,0.,,,\n", 9, 6),
    ];
    for (line, fields, most) in cases {
        let deck = format!("BEGIN BULK\n{line}ENDDATA\n");
        let e = meshmorph_nastran::read_bulk_data(deck.as_bytes(), None)
            .expect_err("too long")
            .to_string();
        assert!(
            e.starts_with("line 2:")
                && e.contains(&format!("has {fields} fields; at most {most} fit")),
            "{line:?}: {e}"
        );
    }
    // Exactly as many as fit: read.
    let deck = "BEGIN BULK\nGRID*,1,,0.,0.,+A\n*A,0.\nENDDATA\n";
    let model = meshmorph_nastran::read_bulk_data(deck.as_bytes(), None).expect("fits");
    assert_eq!(model.grids.len(), 1);
}

//! The streaming (and, for large files, parallel) mesh reader gives the same mesh as
//! the card model converted, and the same located errors.

use std::path::PathBuf;

use meshmorph_core::{CellType, Mesh};
use meshmorph_nastran::{
    bulk_data_to_mesh, read_bulk_data_file, read_mesh_file, write_bulk_data, FieldFormat,
};

/// Cells flattened (type and nodes), since the parallel reader may split a run of
/// one type into one block per piece.
fn cells(m: &Mesh) -> Vec<(CellType, Vec<usize>, u64)> {
    m.cells()
        .iter()
        .flat_map(|b| {
            b.iter()
                .zip(b.ids().unwrap_or(&[]))
                .map(move |(c, &id)| (b.cell_type(), c.to_vec(), id))
        })
        .collect()
}

fn assert_same(what: &str, a: &Mesh, b: &Mesh) {
    assert!(a.points() == b.points(), "{what}: points");
    assert_eq!(a.point_ids(), b.point_ids(), "{what}: ids");
    assert!(cells(a) == cells(b), "{what}: cells");
    assert_eq!(a.cell_data(), b.cell_data(), "{what}: cell data");
    assert_eq!(a.point_sets(), b.point_sets(), "{what}: point sets");
    assert_eq!(a.cell_sets(), b.cell_sets(), "{what}: cell sets");
}

fn decks() -> Vec<PathBuf> {
    let mut out = vec![meshmorph_tests::root().join("fixtures/bracket.bdf")];
    if let Some(c) = meshmorph_tests::corpus() {
        for d in [
            "plate/plate.bdf",
            "solid_bending/solid_bending.bdf",
            "sol_101_elements/static_solid_shell_bar.bdf",
            "elements/static_elements.bdf",
            "wingbox/wingbox_stitched_together-000.bdf",
            "bwb/bwb_geom.blk",
            "complex/tet10/Simple_Example.bdf",
            "msc/single_element-3d/static.bdf",
        ] {
            out.push(c.join("nastran").join(d));
        }
    }
    out
}

#[test]
fn fast_reader_equals_card_model_on_every_deck() {
    for deck in decks() {
        let fast = read_mesh_file(&deck).unwrap_or_else(|e| panic!("{e}"));
        let model = read_bulk_data_file(&deck).unwrap_or_else(|e| panic!("{e}"));
        let slow = bulk_data_to_mesh(&model).unwrap_or_else(|e| panic!("{e}"));
        assert_same(&deck.display().to_string(), &fast.mesh, &slow);
        assert_eq!(
            fast.unsupported,
            model.unsupported_counts(),
            "{}",
            deck.display()
        );
    }
}

#[test]
fn parallel_reader_on_a_large_deck_and_its_errors() {
    let dir = tempfile::tempdir().expect("tempdir");
    // Written with elements before their GRIDs (below): forward references.
    let mesh = meshmorph_tests::hex_block(50);
    let mut model = meshmorph_nastran::mesh_to_bulk_data(&mesh).expect("bulk");
    // Elements first, then GRIDs: forward references across the pieces.
    model.header = vec!["SOL 101".into(), "CEND".into()];
    model.begin_bulk = true;
    let path = dir.path().join("big.bdf");
    let mut written = Vec::new();
    write_bulk_data(&model, &mut written, FieldFormat::Small).expect("write");
    let written = String::from_utf8(written).expect("text");
    let (grids, rest): (Vec<&str>, Vec<&str>) =
        written.lines().partition(|l| l.starts_with("GRID"));
    let end = rest.iter().position(|l| *l == "ENDDATA").expect("ENDDATA");
    let mut text = String::new();
    for l in rest[..end].iter().chain(&grids).chain(&rest[end..]) {
        text.push_str(l);
        text.push('\n');
    }
    let text = text.into_bytes();
    assert!(
        text.len() > 16 << 20,
        "{} bytes: large enough for the parallel path",
        text.len()
    );
    std::fs::write(&path, &text).expect("write deck");
    let fast = read_mesh_file(&path).unwrap_or_else(|e| panic!("{e}"));
    let slow = bulk_data_to_mesh(&read_bulk_data_file(&path).expect("model")).expect("mesh");
    assert_same("big deck", &fast.mesh, &slow);
    assert_eq!(fast.mesh.cell_count(), 125_000);

    // A duplicate GRID near the end: the fast path fails, and the error is the
    // located one of the card model.
    let at = text.len() - "ENDDATA\n".len();
    let mut bad = text[..at].to_vec();
    bad.extend_from_slice(b"GRID          11              9.      9.      9.\nENDDATA\n");
    let bad_path = dir.path().join("bad.bdf");
    std::fs::write(&bad_path, &bad).expect("write deck");
    let err = read_mesh_file(&bad_path)
        .expect_err("duplicate GRID")
        .to_string();
    // The duplicate is the line before ENDDATA, the last line.
    let lines = bad.iter().filter(|&&b| b == b'\n').count() - 1;
    assert!(
        err.contains(&format!(
            "bad.bdf:{lines}: GRID 11: GRID 11 is defined twice"
        )),
        "{err}"
    );
    assert!(err.contains("(first on line"), "{err}");

    // Cut short: wherever the cut falls (inside a card or between cards, then no
    // ENDDATA), the error names the file and a line.
    let cut_path = dir.path().join("cut.bdf");
    std::fs::write(&cut_path, &text[..text.len() / 2]).expect("write deck");
    let err = read_mesh_file(&cut_path)
        .expect_err("truncated")
        .to_string();
    let located = err
        .split("cut.bdf:")
        .nth(1)
        .is_some_and(|r| r.starts_with(|c: char| c.is_ascii_digit()));
    assert!(located, "{err}");
}

/// Issue 17: a CROD, CTUBE or CVISC card holds a second element in fields 6-9
/// (COSMIC NASTRAN's format), and a CONM2 may share its id with an element. Both
/// readers give every element, with its own nodes.
#[test]
fn two_elements_on_one_card_and_mass_ids_apart() {
    let deck = meshmorph_tests::root().join("fixtures/two_per_card.bdf");
    let model = read_bulk_data_file(&deck).expect("card model");
    let elements: Vec<(&str, u64, Option<u64>, Vec<u64>)> = model
        .elements
        .iter()
        .map(|e| (e.kind.name(), e.id, e.pid, e.nodes.clone()))
        .collect();
    assert_eq!(
        elements,
        vec![
            ("CROD", 60, Some(5), vec![1, 11]),
            ("CROD", 61, Some(6), vec![2, 12]),
            ("CTUBE", 70, Some(7), vec![1, 2]),
            ("CTUBE", 71, Some(7), vec![11, 12]),
            ("CVISC", 80, Some(8), vec![1, 12]),
            ("CTRIA3", 20, Some(1), vec![1, 2, 12]),
            ("CONM2", 20, None, vec![1]),
        ]
    );
    let fast = read_mesh_file(&deck).expect("mesh").mesh;
    assert_same(
        "two per card",
        &fast,
        &bulk_data_to_mesh(&model).expect("mesh"),
    );
    let counts = fast.cell_counts();
    assert_eq!(counts[&CellType::Line], 5);
    assert_eq!(counts[&CellType::Vertex], 1);
    // Written back, each element is a card of its own, and reads as the same.
    let mut text = Vec::new();
    write_bulk_data(&model, &mut text, FieldFormat::Small).expect("write");
    let back = meshmorph_nastran::read_bulk_data(&text, None).expect("read back");
    assert_eq!(back.elements, model.elements);
    let text = String::from_utf8(text).expect("utf-8");
    assert_eq!(text.lines().filter(|l| l.starts_with("CROD")).count(), 2);
}

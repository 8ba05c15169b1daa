//! Abaqus decks on the command line: a morph in place changes only `*NODE` lines
//! (an included file of nodes changed in a copy, which the copied `*INCLUDE`
//! names; the input files untouched), to the positions the same morph writes to a
//! VTU; a part placed twice that would move two ways is refused, writing nothing;
//! a deck converted to a deck keeps every keyword.

use meshmorph_io::Registry;

#[allow(dead_code)]
mod common;
use common::{meshmorph, root, s};

#[test]
fn an_in_place_morph_rewrites_node_lines_in_a_copy_of_the_included_file() {
    let dir = tempfile::tempdir().expect("tmp");
    for f in ["with_include.inp", "include_nodes.inp"] {
        std::fs::copy(root().join("fixtures/abaqus").join(f), dir.path().join(f)).expect("copy");
    }
    let deck = dir.path().join("with_include.inp");
    let spec = dir.path().join("motion.toml");
    std::fs::write(
        &spec,
        "[[group]]\nselect = { ids = [1, 2, 3] }\nmotion = \"fixed\"\n\
         [[group]]\nselect = { ids = [5] }\nmotion = { translate = [0.1, 0.0, 0.05] }\n",
    )
    .expect("spec");
    let before_main = std::fs::read_to_string(&deck).expect("main");
    let before_nodes =
        std::fs::read_to_string(dir.path().join("include_nodes.inp")).expect("nodes");
    let vtu = dir.path().join("morphed.vtu");
    let o = meshmorph(&["morph", s(&deck), "--motion", s(&spec), "-o", s(&vtu)]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let o = meshmorph(&["morph", s(&deck), "--motion", s(&spec), "--in-place"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(
        std::fs::read_to_string(&deck).expect("main"),
        before_main,
        "input changed"
    );
    assert_eq!(
        std::fs::read_to_string(dir.path().join("include_nodes.inp")).expect("nodes"),
        before_nodes,
        "included input changed"
    );
    let out = std::fs::read_to_string(dir.path().join("with_include.morphed.inp")).expect("output");
    let copy = std::fs::read_to_string(dir.path().join("include_nodes.morphed.inp")).expect("copy");
    // The main file: only the *INCLUDE line differs, naming the copy.
    let diff: Vec<(&str, &str)> = before_main
        .lines()
        .zip(out.lines())
        .filter(|(a, b)| a != b)
        .collect();
    assert_eq!(
        diff,
        [(
            "*INCLUDE, INPUT=include_nodes.inp",
            "*INCLUDE, INPUT=include_nodes.morphed.inp"
        )]
    );
    // The copy: node lines only, labels kept.
    for (a, b) in before_nodes.lines().zip(copy.lines()) {
        if a.starts_with("**") {
            assert_eq!(a, b);
        } else {
            assert_eq!(a.split(',').next(), b.split(',').next(), "the label");
        }
    }
    let registry = Registry::default();
    let morphed = registry
        .read(&dir.path().join("with_include.morphed.inp"), None)
        .expect("read the output");
    let expected = registry.read(&vtu, None).expect("read the VTU");
    assert_eq!(morphed.points(), expected.points(), "positions");
    assert_eq!(
        morphed.points()[4],
        [1.1, 1.0, 1.05],
        "node 5 moved as told"
    );
}

#[test]
fn a_part_placed_twice_that_would_move_two_ways_is_refused() {
    let dir = tempfile::tempdir().expect("tmp");
    let deck = root().join("fixtures/abaqus/assembly.inp");
    let spec = dir.path().join("motion.toml");
    std::fs::write(
        &spec,
        "[[group]]\nselect = { set = \"Left.Bottom\" }\nmotion = \"fixed\"\n\
         [[group]]\nselect = { set = \"Right.Bottom\" }\nmotion = { translate = [0, 0, 0.2] }\n",
    )
    .expect("spec");
    let out = dir.path().join("moved.inp");
    let o = meshmorph(&["morph", s(&deck), "--motion", s(&spec), "-o", s(&out)]);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_ne!(o.status.code(), Some(0), "{stderr}");
    assert!(
        stderr.contains("moves differently in two instances"),
        "{stderr}"
    );
    assert!(
        stderr.contains("assembly.inp:"),
        "the error names the deck and line: {stderr}"
    );
    assert!(!out.exists());
    // As a VTU, the same morph is fine.
    let vtu = dir.path().join("moved.vtu");
    let o = meshmorph(&["morph", s(&deck), "--motion", s(&spec), "-o", s(&vtu)]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

#[test]
fn a_deck_converted_to_a_deck_keeps_every_keyword_with_its_includes_read_in() {
    let dir = tempfile::tempdir().expect("tmp");
    let out = dir.path().join("flat.inp");
    let o = meshmorph(&[
        "convert",
        s(&root().join("fixtures/abaqus/with_include.inp")),
        s(&out),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = std::fs::read_to_string(&out).expect("output");
    assert!(text.contains("*BOUNDARY\n1, 1, 3"), "{text}");
    assert!(
        text.contains("5, 1.0, 1.0, 1.0"),
        "the included nodes read in: {text}"
    );
    assert!(!text.lines().any(|l| l.starts_with("*INCLUDE")), "{text}");
    let registry = Registry::default();
    let mesh = registry.read(&out, None).expect("read");
    assert_eq!((mesh.points().len(), mesh.cell_count()), (5, 2));
}

#[test]
fn a_deck_without_a_motion_spec_is_driven_by_its_boundary_lines() {
    let dir = tempfile::tempdir().expect("tmp");
    let deck = dir.path().join("driven.inp");
    std::fs::write(
        &deck,
        "*HEADING\nheld on one face, node 5 pulled along x\n*NODE\n\
         1, 0.0, 0.0, 0.0\n2, 1.0, 0.0, 0.0\n3, 0.0, 1.0, 0.0\n4, 0.0, 0.0, 1.0\n5, 1.0, 1.0, 1.0\n\
         *NSET, NSET=BASE\n1, 2, 3\n*ELEMENT, TYPE=C3D4\n1, 1, 2, 3, 4\n2, 2, 3, 4, 5\n\
         *STEP\n*STATIC\n*BOUNDARY\nBASE, ENCASTRE\n5, 1, 1, 0.1\n5, 2, 3\n*END STEP\n",
    )
    .expect("deck");
    let out = dir.path().join("driven.vtu");
    let o = meshmorph(&["morph", s(&deck), "-o", s(&out)]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let mesh = Registry::default().read(&out, None).expect("read");
    let p = mesh.points();
    for k in 0..3 {
        assert_eq!(
            p[k],
            [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]][k],
            "held node {}",
            k + 1
        );
    }
    assert!(
        (p[4][0] - 1.1).abs() < 1e-12 && p[4][1] == 1.0 && p[4][2] == 1.0,
        "node 5: {:?}",
        p[4]
    );
}

//! A deck opened as a [`Source`](meshmorph_core::Source) (one parse, the card
//! model) gives the mesh and notes the streaming mesh reader gives, so an in-place
//! morph works on the same mesh a conversion reads.

use std::path::Path;

use meshmorph_core::{MeshFormat, ReadOptions};
use meshmorph_nastran::NastranFormat;

#[test]
fn every_fixture_deck_opens_as_the_mesh_reader_reads_it() {
    let fixtures = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures");
    let mut decks = 0;
    for entry in std::fs::read_dir(&fixtures).expect("fixtures") {
        let path = entry.expect("entry").path();
        if path.extension().is_none_or(|e| e != "bdf") {
            continue;
        }
        let options = ReadOptions::new();
        let Ok((mesh, notes)) = NastranFormat.read_path_noted(&path, &options) else {
            continue;
        };
        let (opened, opened_notes, _source) = NastranFormat
            .open_source(&path, &options)
            .expect("a deck opens as a source")
            .expect("opens");
        assert_eq!(opened, mesh, "{}", path.display());
        assert_eq!(opened_notes, notes, "{}", path.display());
        decks += 1;
    }
    assert!(decks >= 6, "only {decks} decks read");
}

/// The SPC set and SPCD of fixtures/plate_spcd.bdf come through the source, by
/// GRID id, as the deck states them.
#[test]
fn the_source_states_the_decks_spc_motion() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/plate_spcd.bdf");
    let (_, _, source) = NastranFormat
        .open_source(&path, &ReadOptions::new())
        .expect("source")
        .expect("opens");
    let motion = source.stated_motion(None).expect("one SPC set");
    assert_eq!(motion.set, 1);
    let ids: Vec<u64> = motion.nodes.iter().map(|(g, _)| *g).collect();
    assert_eq!(ids, [1, 5, 6, 10, 11, 15, 16, 20, 21, 25]);
    for (g, d) in &motion.nodes {
        let expected = (g % 5 == 0).then_some([0.1, 0.0, 0.0]);
        assert_eq!(*d, expected, "GRID {g}");
    }
}

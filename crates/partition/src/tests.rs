use meshmorph_core::{names, FieldValues, Mesh, MeshParts};

use crate::testutil::{lattice, mixed};
use crate::{assign, join, split, PartitionError};

fn global_ids(piece: &Mesh, name: &str, points: bool) -> Vec<i64> {
    let fields = if points {
        piece.point_data()
    } else {
        piece.cell_data()
    };
    match &fields
        .iter()
        .find(|f| f.name == name)
        .expect("test value")
        .values
    {
        FieldValues::I64(v) => v.clone(),
        FieldValues::F64(_) => panic!("{name} is not Int64"),
    }
}

#[test]
fn split_then_join_gives_the_mesh_back() {
    let mesh = mixed();
    for n in [1, 2, 3, 7] {
        let pieces = split(&mesh, n).expect("split");
        assert_eq!(pieces.len(), n);
        let cells: usize = pieces.iter().map(Mesh::cell_count).sum();
        assert_eq!(cells, mesh.cell_count(), "every cell in one piece");
        let joined = join(pieces).expect("test value");
        assert!(joined.notes.is_empty(), "{:?}", joined.notes);
        // (Not assert_eq: a failure would print both meshes.)
        assert!(joined.mesh == mesh, "{n} pieces");
    }
}

#[test]
fn pieces_hold_about_equal_points_and_cover_the_mesh() {
    let mesh = lattice(20);
    let n = mesh.points().len();
    let pieces = split(&mesh, 4).expect("split");
    let mut seen = vec![0u8; n];
    for p in &pieces {
        for g in global_ids(p, names::GLOBAL_POINT_IDS, true) {
            seen[g as usize] = 1;
        }
        // A quarter of the points, and the ones it shares with its neighbours:
        // a Hilbert piece of a cube shares about one face's worth.
        let share = p.points().len() as f64 / (n as f64 / 4.0);
        assert!(
            (1.0..1.25).contains(&share),
            "piece holds {share:.2} of its share"
        );
        let cells = global_ids(p, names::GLOBAL_CELL_IDS, false);
        assert!(
            cells.windows(2).all(|w| w[0] < w[1]),
            "cells in global order"
        );
    }
    assert!(seen.iter().all(|&s| s == 1), "every point in some piece");
}

#[test]
fn a_piece_is_one_compact_lump() {
    // Along a Hilbert curve a quarter of a cube is an octant pair: its box is at
    // most half the cube's volume.
    let mesh = lattice(16);
    for p in split(&mesh, 4).expect("split") {
        let [lo, hi] = p.bounds().expect("test value");
        let v: f64 = (0..3).map(|k| hi[k] - lo[k]).product();
        assert!(v <= 0.5 * 16f64.powi(3) + 1e-9, "piece box volume {v}");
    }
}

#[test]
fn pieces_by_node_ids_alone_share_their_points_once() {
    let mesh = mixed();
    let pieces: Vec<Mesh> = split(&mesh, 3)
        .expect("test value")
        .into_iter()
        .map(|p| {
            let mut parts = p.into_parts();
            parts
                .point_data
                .retain(|f| f.name != names::GLOBAL_POINT_IDS);
            parts.cell_data.retain(|f| f.name != names::GLOBAL_CELL_IDS);
            Mesh::try_new(parts).expect("test value")
        })
        .collect();
    let joined = join(pieces).expect("test value");
    assert_eq!(joined.mesh.points().len(), mesh.points().len());
    assert_eq!(joined.mesh.cell_count(), mesh.cell_count());
    let mut ids = joined.mesh.point_ids().expect("test value").to_vec();
    ids.sort_unstable();
    assert_eq!(ids, mesh.point_ids().expect("test value"));
    // Each point where its id says.
    for (p, id) in joined
        .mesh
        .points()
        .iter()
        .zip(joined.mesh.point_ids().expect("test value"))
    {
        let original = ((id - 5) / 7) as usize;
        assert_eq!(*p, mesh.points()[original]);
    }
}

#[test]
fn pieces_without_ids_are_appended_and_say_so() {
    let mesh = lattice(4);
    let pieces: Vec<Mesh> = split(&mesh, 2)
        .expect("test value")
        .into_iter()
        .map(|p| {
            let mut parts = p.into_parts();
            parts.point_data.clear();
            parts.cell_data.clear();
            Mesh::try_new(parts).expect("test value")
        })
        .collect();
    let total: usize = pieces.iter().map(|p| p.points().len()).sum();
    assert!(total > mesh.points().len());
    let joined = join(pieces).expect("test value");
    assert_eq!(joined.mesh.points().len(), total);
    assert_eq!(joined.mesh.cell_count(), 64);
    assert!(
        joined.notes[0].contains("kept once per piece"),
        "{:?}",
        joined.notes
    );
}

#[test]
fn ghost_cells_are_left_out() {
    let mesh = lattice(2);
    let mut parts = mesh.clone().into_parts();
    parts.cell_data.push(meshmorph_core::Field::i64(
        names::VTK_GHOST_TYPE,
        1,
        vec![0, 1, 0, 0, 0, 0, 0, 1],
    ));
    let ghosted = Mesh::try_new(parts).expect("test value");
    let joined = join(vec![ghosted]).expect("test value");
    assert_eq!(joined.mesh.cell_count(), 6);
    assert!(joined.mesh.cell_data().is_empty(), "the flags go too");
    assert!(
        joined.notes[0].starts_with("2 ghost cells"),
        "{:?}",
        joined.notes
    );
}

#[test]
fn an_array_missing_from_a_piece_is_left_out_with_a_note() {
    let mesh = mixed();
    let mut pieces = split(&mesh, 2).expect("split");
    let mut parts = pieces.pop().expect("test value").into_parts();
    parts.point_data.retain(|f| f.name != "tag");
    pieces.push(Mesh::try_new(parts).expect("test value"));
    let joined = join(pieces).expect("test value");
    assert!(joined.mesh.point_field("tag").is_none());
    assert!(joined.mesh.point_field("u").is_some());
    assert_eq!(
        joined.notes,
        vec!["point array \"tag\" is not in every piece: left out"]
    );
}

#[test]
fn more_pieces_than_cells_is_an_error() {
    let mesh = lattice(1);
    assert!(matches!(
        assign(&mesh, 2),
        Err(PartitionError::Pieces {
            pieces: 2,
            items: 1
        })
    ));
    assert!(matches!(
        assign(&mesh, 0),
        Err(PartitionError::Pieces { .. })
    ));
    assert_eq!(assign(&mesh, 1).expect("test value")[0].cells, vec![0]);
    let empty = Mesh::try_new(MeshParts::default()).expect("test value");
    assert!(split(&empty, 1).is_err());
}

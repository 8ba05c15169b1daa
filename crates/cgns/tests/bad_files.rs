//! Bad CGNS files are errors naming the file and the node, never a panic or an
//! allocation of a size the file claims: each test writes a good file, breaks one
//! node of it through HDF5, and reads it back.
//!
//! (Binary HDF5 fixtures would need a generator beside them; the files are made
//! here instead, from our writer's output and HDF5's own calls.)

mod common;

use std::path::{Path, PathBuf};

use common::structured;
use meshmorph_cgns::tree::{create, Data};
use meshmorph_cgns::CgnsFormat;
use meshmorph_core::{CellBlock, CellType, Mesh, MeshFormat, MeshParts};

/// Two tetrahedra sharing a face.
fn two_tets() -> Mesh {
    Mesh::try_new(MeshParts {
        points: vec![
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [0.0, 0.0, 1.0],
            [1.0, 1.0, 1.0],
        ],
        cells: vec![CellBlock::new(CellType::Tetra, vec![0, 1, 2, 3, 1, 2, 3, 4]).expect("block")],
        ..MeshParts::default()
    })
    .expect("mesh")
}

/// A good file in `dir`, broken by `breaking` (given the zone's group), and the
/// error its read gives.
fn broken(dir: &Path, breaking: impl FnOnce(&hdf5::Group)) -> String {
    let path: PathBuf = dir.join("broken.cgns");
    let mut bytes = Vec::new();
    CgnsFormat
        .write(&two_tets(), &mut bytes, &Default::default())
        .expect("write");
    std::fs::write(&path, bytes).expect("write file");
    {
        let file = hdf5::File::open_rw(&path).expect("open");
        let zone = file.group("Base/Zone").expect("zone");
        breaking(&zone);
    }
    let error = CgnsFormat
        .read_path(&path)
        .expect_err("a broken file is an error");
    let text = error.to_string();
    assert!(text.contains("broken.cgns"), "names the file: {text}");
    text
}

fn section(zone: &hdf5::Group) -> hdf5::Group {
    let name = zone
        .member_names()
        .expect("members")
        .into_iter()
        .find(|n| {
            zone.group(n)
                .ok()
                .and_then(|g| g.member_names().ok())
                .is_some_and(|m| m.iter().any(|c| c == "ElementConnectivity"))
        })
        .expect("an element section");
    zone.group(&name).expect("section")
}

#[test]
fn a_node_number_outside_the_zone_is_an_error() {
    let dir = tempfile::tempdir().expect("tmp");
    let e = broken(dir.path(), |zone| {
        let conn = section(zone)
            .dataset("ElementConnectivity/ data")
            .expect("data");
        let mut values: Vec<i32> = conn.read_raw().expect("read");
        values[5] = 99;
        conn.write_raw(&values).expect("write");
    });
    assert!(e.contains("ElementConnectivity") && e.contains("99"), "{e}");
}

#[test]
fn a_polygon_section_with_too_few_offsets_is_an_error() {
    let dir = tempfile::tempdir().expect("tmp");
    let e = broken(dir.path(), |zone| {
        // NGON_n (22): three faces claimed, offsets for one.
        let ngon = create(zone, "Faces", "Elements_t", Data::I4(&[22, 0], &[2])).expect("node");
        create(
            &ngon,
            "ElementRange",
            "IndexRange_t",
            Data::I4(&[3, 5], &[2]),
        )
        .expect("range");
        create(
            &ngon,
            "ElementStartOffset",
            "DataArray_t",
            Data::I4(&[0, 3], &[2]),
        )
        .expect("offsets");
        create(
            &ngon,
            "ElementConnectivity",
            "DataArray_t",
            Data::I4(&[1, 2, 3], &[3]),
        )
        .expect("conn");
    });
    assert!(e.contains("ElementStartOffset too short"), "{e}");
}

#[test]
fn a_point_range_longer_than_the_zone_is_an_error_not_an_allocation() {
    let dir = tempfile::tempdir().expect("tmp");
    let e = broken(dir.path(), |zone| {
        let zbc = create(zone, "ZoneBC", "ZoneBC_t", Data::None).expect("zbc");
        let bc = create(&zbc, "Far", "BC_t", Data::None).expect("bc");
        // 2^40 vertices: 8 TB as a list.
        create(
            &bc,
            "PointRange",
            "IndexRange_t",
            Data::I8(&[1, 1 << 40], &[2]),
        )
        .expect("range");
    });
    assert!(e.contains("PointRange"), "{e}");
}

#[test]
fn a_dataset_claiming_more_than_the_file_holds_is_an_error_not_an_allocation() {
    let dir = tempfile::tempdir().expect("tmp");
    let e = broken(dir.path(), |zone| {
        let x = zone.group("GridCoordinates/CoordinateX").expect("x");
        x.unlink(" data").expect("unlink");
        // 2^34 doubles (128 GiB), chunked and never written: a few bytes on disk.
        x.new_dataset::<f64>()
            .chunk([1 << 16])
            .shape([1usize << 34])
            .create(" data")
            .expect("a sparse dataset");
    });
    assert!(e.contains("CoordinateX") && e.contains("claims"), "{e}");
}

#[test]
fn a_structured_zone_of_impossible_size_is_an_error() {
    let dir = tempfile::tempdir().expect("tmp");
    let e = broken(dir.path(), |zone| {
        // 2^40 points a side: the product overflows.
        let huge = 1i64 << 40;
        structured(
            zone,
            &[huge, huge, huge, huge - 1, huge - 1, huge - 1, 0, 0, 0],
            &[3, 3],
        );
    });
    assert!(e.contains("lattice"), "{e}");
}

#[test]
fn an_empty_structured_size_is_an_error() {
    let dir = tempfile::tempdir().expect("tmp");
    let e = broken(dir.path(), |zone| {
        structured::<i64>(zone, &[], &[0]);
    });
    assert!(e.contains("lattice"), "{e}");
}

#[test]
fn a_link_to_another_file_is_an_error_saying_so() {
    let dir = tempfile::tempdir().expect("tmp");
    let e = broken(dir.path(), |zone| {
        let x = zone.group("GridCoordinates/CoordinateX").expect("x");
        x.attr("type")
            .expect("type")
            .write_scalar(&hdf5::types::FixedAscii::<3>::from_ascii(b"LK").expect("LK"))
            .expect("write");
    });
    assert!(e.contains("link"), "{e}");
}

//! Round trips in meshio's `write_read` style: every sample mesh, written in every
//! format and encoding that can hold it, read back with the same points, cells, ids
//! and fields.

use meshmorph_core::{CellType, FieldValues, Mesh, WriteOptions};
use meshmorph_io::Registry;
use meshmorph_tests::sample_meshes;

fn cells_of(mesh: &Mesh) -> Vec<(CellType, Vec<usize>)> {
    mesh.cells()
        .iter()
        .flat_map(|b| b.iter().map(move |c| (b.cell_type(), c.to_vec())))
        .collect()
}

fn write_read(mesh: &Mesh, ext: &str, options: &[(&str, &str)]) -> Result<Mesh, String> {
    let dir = tempfile::tempdir().map_err(|e| e.to_string())?;
    let path = dir.path().join(format!("mesh.{ext}"));
    let mut opts = WriteOptions::new();
    for (k, v) in options {
        opts.set(*k, *v);
    }
    let registry = Registry::default();
    registry
        .write(mesh, &path, None, &opts)
        .map_err(|e| e.to_string())?;
    registry.read(&path, None).map_err(|e| e.to_string())
}

fn assert_same(what: &str, a: &Mesh, b: &Mesh, rel: f64, fields: bool) {
    assert_eq!(a.points().len(), b.points().len(), "{what}: points");
    for (i, (p, q)) in a.points().iter().zip(b.points()).enumerate() {
        for k in 0..3 {
            assert!(
                (p[k] - q[k]).abs() <= rel * p[k].abs().max(1.0),
                "{what}: point {i}: {p:?} vs {q:?}"
            );
        }
    }
    assert_eq!(cells_of(a), cells_of(b), "{what}: cells");
    assert_eq!(a.point_ids(), b.point_ids(), "{what}: node ids");
    assert_eq!(a.element_ids(), b.element_ids(), "{what}: element ids");
    if let (Some(x), Some(y)) = (
        a.cells().first().and_then(|c| c.faces()),
        b.cells().first().and_then(|c| c.faces()),
    ) {
        assert_eq!(x, y, "{what}: polyhedron faces");
    }
    // A CONM2 (a vertex cell in a deck) has no property: compare the others'.
    let pid = |m: &Mesh| {
        let vertex: Vec<bool> = m
            .cells()
            .iter()
            .flat_map(|b| std::iter::repeat_n(b.cell_type() == CellType::Vertex, b.len()))
            .collect();
        m.cell_field("property_id").map(|f| {
            (0..f.entities())
                .filter(|&i| !vertex[i])
                .map(|i| f.values.get_f64(i))
                .collect::<Vec<_>>()
        })
    };
    assert_eq!(pid(a), pid(b), "{what}: property ids");
    if fields {
        for f in a.point_data().iter().chain(a.cell_data()) {
            let g = b
                .point_field(&f.name)
                .filter(|_| a.point_field(&f.name).is_some())
                .or_else(|| b.cell_field(&f.name))
                .unwrap_or_else(|| panic!("{what}: field {} lost", f.name));
            assert_eq!(f.components, g.components, "{what}: {} components", f.name);
            match (&f.values, &g.values) {
                (FieldValues::F64(x), FieldValues::F64(y)) => {
                    assert_eq!(x, y, "{what}: {}", f.name)
                }
                (FieldValues::I64(x), FieldValues::I64(y)) => {
                    assert_eq!(x, y, "{what}: {}", f.name)
                }
                _ => panic!("{what}: {} changed type", f.name),
            }
        }
    }
}

#[test]
fn vtk_xml_every_encoding_every_cell_type() {
    for (name, mesh) in sample_meshes() {
        for enc in ["base64", "raw", "appended-base64", "ascii"] {
            for compress in ["none", "zlib"] {
                let what = format!("{name} vtu {enc} {compress}");
                let back = write_read(&mesh, "vtu", &[("encoding", enc), ("compress", compress)])
                    .unwrap_or_else(|e| panic!("{what}: {e}"));
                assert_same(&what, &mesh, &back, 0.0, true);
            }
        }
    }
}

#[test]
fn vtk_legacy_both_versions_both_encodings() {
    for (name, mesh) in sample_meshes() {
        for format in ["binary", "ascii"] {
            for version in ["5.1", "4.2"] {
                let what = format!("{name} vtk {format} {version}");
                let poly = mesh
                    .cells()
                    .iter()
                    .any(|b| b.cell_type() == CellType::Polyhedron);
                match write_read(&mesh, "vtk", &[("format", format), ("version", version)]) {
                    Ok(back) => assert_same(&what, &mesh, &back, 0.0, true),
                    // Legacy 5.1 has no room for polyhedron faces; 4.2 does.
                    Err(e) if poly && version == "5.1" => {
                        assert!(e.contains("polyhedra"), "{what}: {e}")
                    }
                    Err(e) => panic!("{what}: {e}"),
                }
            }
        }
    }
}

#[test]
fn vtp_surface_meshes() {
    for (name, mesh) in sample_meshes() {
        let surface = mesh.cells().iter().all(|b| {
            matches!(
                b.cell_type(),
                CellType::Vertex
                    | CellType::Line
                    | CellType::Triangle
                    | CellType::Quad
                    | CellType::Polygon
            )
        });
        let result = write_read(&mesh, "vtp", &[]);
        if surface {
            assert_same(
                &format!("{name} vtp"),
                &mesh,
                &result.unwrap_or_else(|e| panic!("{name}: {e}")),
                0.0,
                true,
            );
        } else {
            let e = result.expect_err("a volume mesh is not polydata");
            assert!(e.contains(".vtp holds"), "{name}: {e}");
        }
    }
}

#[test]
fn nastran_all_three_field_formats() {
    let nastran_types = [
        CellType::Vertex,
        CellType::Line,
        CellType::Triangle,
        CellType::Triangle6,
        CellType::Quad,
        CellType::Quad8,
        CellType::Tetra,
        CellType::Tetra10,
        CellType::Pyramid,
        CellType::Pyramid13,
        CellType::Wedge,
        CellType::Wedge15,
        CellType::Hexahedron,
        CellType::Hexahedron20,
    ];
    for (name, mesh) in sample_meshes() {
        let writable = mesh
            .cells()
            .iter()
            .all(|b| nastran_types.contains(&b.cell_type()));
        // Small field keeps 8 columns: 5 or more significant digits for these values.
        for (field, rel) in [("free", 0.0), ("large", 1e-13), ("small", 2e-5)] {
            let what = format!("{name} nastran {field}");
            match write_read(&mesh, "bdf", &[("field", field)]) {
                Ok(back) => {
                    assert!(writable, "{what}: should have been refused");
                    assert_same(&what, &mesh, &back, rel, false);
                }
                Err(e) => {
                    assert!(!writable, "{what}: {e}");
                    assert!(e.contains("no card for"), "{what}: {e}");
                }
            }
        }
    }
}

/// Compare two models collection by collection, naming the first difference (the
/// whole model is too large to print).
fn assert_model_eq(a: &meshmorph_nastran::BulkData, b: &meshmorph_nastran::BulkData, what: &str) {
    fn first<T: PartialEq + std::fmt::Debug>(what: &str, name: &str, x: &[T], y: &[T]) {
        assert_eq!(x.len(), y.len(), "{what}: {name} count");
        if let Some((p, q)) = x.iter().zip(y).find(|(p, q)| p != q) {
            panic!("{what}: {name} differ:\n  {p:?}\n  {q:?}");
        }
    }
    first(what, "header", &a.header, &b.header);
    first(what, "grids", &a.grids, &b.grids);
    first(what, "coords", &a.coords, &b.coords);
    first(what, "elements", &a.elements, &b.elements);
    first(what, "pshells", &a.pshells, &b.pshells);
    first(what, "psolids", &a.psolids, &b.psolids);
    first(what, "mat1s", &a.mat1s, &b.mat1s);
    first(what, "spcs", &a.spcs, &b.spcs);
    first(what, "spc1s", &a.spc1s, &b.spc1s);
    first(what, "spcds", &a.spcds, &b.spcds);
    first(what, "unsupported", &a.unsupported, &b.unsupported);
    assert_eq!(a.begin_bulk, b.begin_bulk, "{what}: BEGIN BULK");
}

/// The card model itself round-trips: reading what we wrote gives the same model,
/// for every deck in the corpus and the bundled example, in all three formats.
#[test]
fn nastran_model_round_trip() {
    let mut decks = vec![meshmorph_tests::root().join("fixtures/bracket.bdf")];
    if let Some(c) = meshmorph_tests::corpus() {
        for d in [
            "plate/plate.bdf",
            "solid_bending/solid_bending.bdf",
            "sol_101_elements/static_solid_shell_bar.bdf",
            "elements/static_elements.bdf",
            "wingbox/wingbox_stitched_together-000.bdf",
            "bwb/bwb_geom.blk",
        ] {
            decks.push(c.join("nastran").join(d));
        }
    }
    for deck in decks {
        let model = meshmorph_nastran::read_bulk_data_file(&deck).unwrap_or_else(|e| panic!("{e}"));
        for format in [
            meshmorph_nastran::FieldFormat::Free,
            meshmorph_nastran::FieldFormat::Large,
            meshmorph_nastran::FieldFormat::Small,
        ] {
            let mut text = Vec::new();
            meshmorph_nastran::write_bulk_data(&model, &mut text, format).expect("write");
            let back = meshmorph_nastran::read_bulk_data(&text, None)
                .unwrap_or_else(|e| panic!("{} {format:?}: {e}", deck.display()));
            if format == meshmorph_nastran::FieldFormat::Free {
                assert_model_eq(&model, &back, &format!("{} free field", deck.display()));
            } else {
                // Fixed fields may round reals; everything else must be equal.
                assert_eq!(model.grids.len(), back.grids.len());
                assert_eq!(
                    model
                        .elements
                        .iter()
                        .map(|e| (e.kind, e.id, e.pid, e.nodes.clone()))
                        .collect::<Vec<_>>(),
                    back.elements
                        .iter()
                        .map(|e| (e.kind, e.id, e.pid, e.nodes.clone()))
                        .collect::<Vec<_>>(),
                    "{} {format:?}",
                    deck.display()
                );
                assert!(
                    model.unsupported == back.unsupported,
                    "{} {format:?}: unsupported cards differ",
                    deck.display()
                );
                assert!(model.spc1s == back.spc1s, "{}: SPC1", deck.display());
                for (g, h) in model.grids.iter().zip(&back.grids) {
                    assert_eq!((g.id, g.cp, g.cd), (h.id, h.cp, h.cd));
                    for k in 0..3 {
                        let tol = if format == meshmorph_nastran::FieldFormat::Small {
                            1e-4
                        } else {
                            1e-13
                        };
                        assert!(
                            (g.position[k] - h.position[k]).abs()
                                <= tol * g.position[k].abs().max(1e-3),
                            "{} GRID {}: {:?} vs {:?}",
                            deck.display(),
                            g.id,
                            g.position,
                            h.position
                        );
                    }
                }
            }
        }
    }
}

//! Oracle tests: independent programs read the same files and must agree.
//!
//! - pyNastran: every deck we read (gmsh-generated in free, small and large field,
//!   the corpus, the bundled example) gives pyNastran's node positions in the basic
//!   system and its element card counts; every deck we write reads back in pyNastran
//!   with the same nodes and elements.
//! - pyvista (VTK's own readers) and meshio: every VTK file we write, in every
//!   encoding, has the same points and cells for them as for us.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use meshmorph_core::{Mesh, WriteOptions};
use meshmorph_io::Registry;
use meshmorph_tests::*;

fn corpus_decks() -> Vec<PathBuf> {
    let Some(c) = corpus() else { return Vec::new() };
    let mut out = Vec::new();
    let mut stack = vec![c.join("nastran")];
    while let Some(dir) = stack.pop() {
        for e in std::fs::read_dir(&dir).expect("corpus dir").flatten() {
            let p = e.path();
            if p.is_dir() {
                stack.push(p);
            } else if matches!(p.extension().and_then(|e| e.to_str()), Some("bdf" | "blk")) {
                out.push(p);
            }
        }
    }
    out.sort();
    out
}

fn gmsh_decks(python: &Path, dir: &Path) -> Vec<PathBuf> {
    let v = oracle(python, "gmsh-decks", &[dir.to_path_buf()]);
    v.as_array()
        .expect("paths")
        .iter()
        .map(|p| PathBuf::from(p.as_str().expect("path")))
        .collect()
}

/// Our reading of a deck against pyNastran's.
fn assert_deck_matches_pynastran(
    deck: &Path,
    ours: &meshmorph_nastran::BulkData,
    theirs: &serde_json::Value,
) {
    let what = deck.display().to_string();
    let mesh = meshmorph_nastran::bulk_data_to_mesh(ours).unwrap_or_else(|e| panic!("{e}"));
    let nodes = theirs["nodes"].as_object().expect("nodes");
    assert_eq!(nodes.len(), mesh.points().len(), "{what}: node count");
    let scale = mesh.bounds().map_or(1.0, |b| {
        (0..3)
            .map(|k| (b[1][k] - b[0][k]).abs())
            .fold(1e-12, f64::max)
    });
    let ids = mesh.point_ids().expect("GRID ids");
    for (id, p) in ids.iter().zip(mesh.points()) {
        let q = floats(&nodes[&id.to_string()]);
        for k in 0..3 {
            assert!(
                (p[k] - q[k]).abs() <= 1e-12 * scale,
                "{what}: GRID {id}: ours {p:?}, pyNastran {q:?}"
            );
        }
    }
    let mut ours_count: BTreeMap<String, i64> = BTreeMap::new();
    for e in &ours.elements {
        *ours_count.entry(e.kind.name().to_string()).or_default() += 1;
    }
    for (card, n) in &ours_count {
        assert_eq!(
            theirs["card_count"][card].as_i64(),
            Some(*n),
            "{what}: {card} count"
        );
    }
    for kind in meshmorph_nastran::model::ElementKind::ALL {
        if let Some(n) = theirs["card_count"][kind.name()].as_i64() {
            assert_eq!(
                ours_count.get(kind.name()),
                Some(&n),
                "{what}: {} count",
                kind.name()
            );
        }
    }
}

#[test]
fn decks_read_like_pynastran() {
    let Some(python) = oracle_python() else {
        return;
    };
    let dir = tempfile::tempdir().expect("tempdir");
    let mut decks = gmsh_decks(&python, dir.path());
    let generated = decks.len();
    // Nine meshes, each in free, small and large field.
    assert_eq!(generated, 27, "gmsh wrote {generated} decks");
    decks.push(root().join("fixtures/bracket.bdf"));
    decks.push(root().join("fixtures/coords.bdf"));
    decks.extend(corpus_decks());
    let answers = oracle(&python, "nastran", &decks);
    for deck in &decks {
        let ours = meshmorph_nastran::read_bulk_data_file(deck).unwrap_or_else(|e| panic!("{e}"));
        assert_deck_matches_pynastran(deck, &ours, entry(&answers, deck));
    }
    eprintln!(
        "{} decks agree with pyNastran ({generated} from gmsh)",
        decks.len()
    );
}

#[test]
fn decks_we_write_read_in_pynastran() {
    let Some(python) = oracle_python() else {
        return;
    };
    let dir = tempfile::tempdir().expect("tempdir");
    let sources = gmsh_decks(&python, dir.path());
    let registry = Registry::default();
    let mut written = Vec::new();
    let mut meshes = Vec::new();
    for (i, src) in sources
        .iter()
        .enumerate()
        .filter(|(_, p)| p.to_string_lossy().ends_with("_free.bdf"))
    {
        let mesh = registry.read(src, None).unwrap_or_else(|e| panic!("{e}"));
        for field in ["small", "large", "free"] {
            let out = dir.path().join(format!("ours_{i}_{field}.bdf"));
            registry
                .write(&mesh, &out, None, &WriteOptions::new().with("field", field))
                .expect("write");
            written.push(out);
            meshes.push(mesh.clone());
        }
    }
    let answers = oracle(&python, "nastran", &written);
    let meshio = oracle(
        &python,
        "meshio",
        &written
            .iter()
            .filter(|p| p.to_string_lossy().ends_with("_small.bdf"))
            .cloned()
            .collect::<Vec<_>>(),
    );
    for (path, mesh) in written.iter().zip(&meshes) {
        let ours = meshmorph_nastran::read_bulk_data_file(path).unwrap_or_else(|e| panic!("{e}"));
        assert_deck_matches_pynastran(path, &ours, entry(&answers, path));
        let back = meshmorph_nastran::bulk_data_to_mesh(&ours).expect("mesh");
        assert_eq!(back.cell_count(), mesh.cell_count(), "{}", path.display());
        if path.to_string_lossy().ends_with("_small.bdf") {
            // meshio reads small field only (its large-field reader loses cells).
            assert_matches_meshio(
                &path.display().to_string(),
                &back,
                entry(&meshio, path),
                1e-12,
                MeshioSource::Nastran,
            );
        }
    }
}

/// The encodings each VTK writer has, as write options.
fn vtk_variants() -> Vec<(&'static str, Vec<(&'static str, &'static str)>)> {
    let mut v = Vec::new();
    for enc in ["base64", "raw", "appended-base64", "ascii"] {
        for compress in ["none", "zlib"] {
            if enc == "ascii" && compress == "zlib" {
                continue;
            }
            v.push(("vtu", vec![("encoding", enc), ("compress", compress)]));
        }
    }
    for format in ["binary", "ascii"] {
        for version in ["5.1", "4.2"] {
            v.push(("vtk", vec![("format", format), ("version", version)]));
        }
    }
    v
}

#[test]
fn vtk_files_we_write_load_in_pyvista_and_meshio() {
    let Some(python) = oracle_python() else {
        return;
    };
    let dir = tempfile::tempdir().expect("tempdir");
    let registry = Registry::default();
    let mut meshes: Vec<(String, Mesh)> = sample_meshes();
    for src in gmsh_decks(&python, dir.path())
        .iter()
        .filter(|p| p.to_string_lossy().ends_with("_large.bdf"))
    {
        meshes.push((
            src.display().to_string(),
            registry.read(src, None).expect("gmsh deck"),
        ));
    }
    for deck in corpus_decks() {
        meshes.push((
            deck.display().to_string(),
            registry.read(&deck, None).expect("corpus deck"),
        ));
    }
    // A structured grid (a 4 x 3 x 2 lattice, sheared), also written as .vts.
    let dims = [4, 3, 2];
    let lattice = meshmorph_vtk::VtkGrid {
        points: (0..24)
            .map(|n| {
                let (i, j, k) = ((n % 4) as f64, ((n / 4) % 3) as f64, (n / 12) as f64);
                [i + 0.25 * j, j + 0.1 * i * i, k]
            })
            .collect(),
        cells: meshmorph_vtk::grid::structured_cells(dims),
        structure: Some(dims),
        ..Default::default()
    }
    .into_mesh()
    .expect("lattice");
    meshes.push(("lattice".into(), lattice));
    let mut files: Vec<(PathBuf, usize, bool)> = Vec::new();
    for (m, (name, mesh)) in meshes.iter().enumerate() {
        let poly = mesh
            .cells()
            .iter()
            .any(|b| b.cell_type() == meshmorph_core::CellType::Polyhedron);
        for (v, (ext, opts)) in vtk_variants().into_iter().enumerate() {
            if poly && ext == "vtk" && opts.contains(&("version", "5.1")) {
                continue;
            }
            let path = dir.path().join(format!("m{m}_v{v}.{ext}"));
            let mut o = WriteOptions::new();
            for (k, val) in &opts {
                o.set(*k, *val);
            }
            registry
                .write(mesh, &path, None, &o)
                .unwrap_or_else(|e| panic!("{name} {opts:?}: {e}"));
            // meshio cannot read raw appended data (its reader expects base64), nor
            // polyhedra in legacy files; VTK checks those.
            // meshio 5.3.5's VTK readers fail on pyramid13 and wedge15 (KeyError).
            let meshio_lacks = mesh.cells().iter().any(|b| {
                matches!(
                    b.cell_type(),
                    meshmorph_core::CellType::Pyramid13 | meshmorph_core::CellType::Wedge15
                )
            });
            let meshio_reads =
                !(opts.contains(&("encoding", "raw")) || meshio_lacks || poly && ext == "vtk");
            files.push((path, m, meshio_reads));
        }
        if mesh.structure().is_some() {
            for enc in ["base64", "raw", "ascii"] {
                let path = dir.path().join(format!("m{m}_{enc}.vts"));
                registry
                    .write(
                        mesh,
                        &path,
                        None,
                        &WriteOptions::new().with("encoding", enc),
                    )
                    .unwrap_or_else(|e| panic!("{name} vts: {e}"));
                // meshio has no .vts reader.
                files.push((path, m, false));
            }
        }
        let surface = mesh.cells().iter().all(|b| {
            b.cell_type().dimension() < 3
                && b.cell_type().node_count().is_none_or(|n| n <= 4)
                && !matches!(b.cell_type(), meshmorph_core::CellType::Line3)
        });
        if surface {
            let path = dir.path().join(format!("m{m}.vtp"));
            registry
                .write(mesh, &path, None, &WriteOptions::new())
                .unwrap_or_else(|e| panic!("{name} vtp: {e}"));
            // meshio has no .vtp reader.
            files.push((path, m, false));
        }
    }
    let paths: Vec<PathBuf> = files.iter().map(|f| f.0.clone()).collect();
    let pv = oracle(&python, "pyvista", &paths);
    let meshio_paths: Vec<PathBuf> = files.iter().filter(|f| f.2).map(|f| f.0.clone()).collect();
    let mi = oracle(&python, "meshio", &meshio_paths);
    for (path, m, meshio_reads) in &files {
        let (name, mesh) = &meshes[*m];
        let what = format!("{name} as {}", path.display());
        let ordered = if path.extension().and_then(|e| e.to_str()) == Some("vtp") {
            // .vtp stores vertices, lines, then polygons: compare with what we read.
            registry.read(path, None).expect("read back")
        } else {
            mesh.clone()
        };
        assert_matches_pyvista(&what, &ordered, entry(&pv, path), 0.0);
        let ids = entry(&pv, path)["point_data"]["node_id"].clone();
        if let Some(point_ids) = mesh.point_ids() {
            assert_eq!(
                ints(&ids),
                point_ids.iter().map(|&i| i as i64).collect::<Vec<_>>(),
                "{what}: node_id"
            );
        }
        if *meshio_reads {
            assert_matches_meshio(&what, mesh, entry(&mi, path), 0.0, MeshioSource::Vtk);
        }
    }
    eprintln!(
        "{} files checked with pyvista, {} with meshio",
        paths.len(),
        meshio_paths.len()
    );
}

/// Files VTK itself writes, in each of its XML data modes, compression and header
/// widths, and its legacy writer: we read the same points, cells and arrays as
/// VTK's readers do. (VTK puts `<InformationKey>` elements inside the points'
/// DataArray after the data; reading them as data was a bug.)
#[test]
fn vtk_files_vtk_writes_read_like_pyvista() {
    let Some(python) = oracle_python() else {
        return;
    };
    let dir = tempfile::tempdir().expect("tempdir");
    let registry = Registry::default();
    let written = oracle(&python, "vtk-xml", &[dir.path().to_path_buf()]);
    let paths: Vec<PathBuf> = written
        .as_array()
        .expect("paths")
        .iter()
        .filter_map(serde_json::Value::as_str)
        .map(PathBuf::from)
        .collect();
    assert_eq!(paths.len(), 48, "files written");
    let pv = oracle(&python, "pyvista", &paths);
    for path in &paths {
        let name = path.display().to_string();
        let mesh = registry
            .read(path, None)
            .unwrap_or_else(|e| panic!("{name}: {e}"));
        let theirs = entry(&pv, path);
        assert_matches_pyvista(&name, &mesh, theirs, 1e-12);
        if name.contains("lattice") || name.contains("rectilinear") || name.contains("image") {
            assert_eq!(mesh.structure(), Some([5, 4, 3]), "{name}: the lattice");
        }
        for (key, fields) in [
            ("point_data", mesh.point_data()),
            ("cell_data", mesh.cell_data()),
        ] {
            let Some(arrays) = theirs[key].as_object() else {
                continue;
            };
            for (array, values) in arrays {
                let f = fields
                    .iter()
                    .find(|f| f.name == *array)
                    .unwrap_or_else(|| panic!("{name}: {key} {array} read"));
                let want = floats(values);
                assert_eq!(f.values.len(), want.len(), "{name}: {array}");
                for (i, w) in want.iter().enumerate() {
                    assert!(
                        (f.values.get_f64(i) - w).abs() <= 1e-12 * w.abs().max(1.0),
                        "{name}: {array}[{i}]"
                    );
                }
            }
        }
    }
}

/// The names of a deck's bulk data cards, in file order (continuations and
/// comments skipped).
fn card_names(text: &str) -> Vec<String> {
    let upper = text.to_ascii_uppercase();
    let bulk = upper
        .find("BEGIN BULK")
        .map_or(upper.as_str(), |at| &upper[at..]);
    bulk.lines()
        .skip_while(|l| l.starts_with("BEGIN"))
        .filter(|l| !l.is_empty() && !l.starts_with(['$', '+', '*', ' ', '\t', ',']))
        .map(|l| {
            let end = l.find([',', ' ', '\t']).unwrap_or(l.len()).min(8);
            l[..end].trim_end_matches('*').to_string()
        })
        .filter(|n| n != "ENDDATA" && n != "BEGIN")
        .collect()
}

/// Issue 17: `convert deck.bdf out.bdf [-O field=...]` keeps every card of the deck,
/// in its order, with its executive and case control: pyNastran counts the same
/// cards in both, and finds the same nodes.
#[test]
fn deck_to_deck_keeps_every_card_in_order() {
    let Some(python) = oracle_python() else {
        return;
    };
    let registry = Registry::default();
    let dir = tempfile::tempdir().expect("tempdir");
    let mut decks = vec![
        root().join("fixtures/cards.bdf"),
        root().join("fixtures/bracket.bdf"),
        root().join("fixtures/coords.bdf"),
        root().join("fixtures/plate_spcd.bdf"),
    ];
    decks.extend(corpus_decks());
    let mut written = Vec::new();
    for (i, deck) in decks.iter().enumerate() {
        for field in ["small", "large", "free"] {
            let out = dir.path().join(format!("deck{i}_{field}.bdf"));
            let mut run = meshmorph_io::Outputs::new();
            let id = run.output(&out).expect("output");
            let converted = registry
                .convert_into_run(
                    &mut run,
                    deck,
                    None,
                    &Default::default(),
                    id,
                    None,
                    &WriteOptions::new().with("field", field),
                )
                .unwrap_or_else(|e| panic!("{}: {e}", deck.display()));
            run.commit().expect("commit");
            assert!(converted.left_out.is_empty(), "{:?}", converted.left_out);
            let before = std::fs::read_to_string(deck).expect("deck");
            let after = std::fs::read_to_string(&out).expect("written");
            // Cards split over INCLUDEs are inlined: compare the main file's own
            // cards only when it has no INCLUDE.
            if !before.to_ascii_uppercase().contains("INCLUDE") {
                assert_eq!(
                    card_names(&after),
                    card_names(&before),
                    "{} ({field}): cards in order",
                    deck.display()
                );
            }
            if before.contains("CEND") {
                assert!(after.contains("CEND"), "{}: case control", deck.display());
            }
            written.push((deck.clone(), out));
        }
    }
    let paths: Vec<PathBuf> = decks
        .iter()
        .cloned()
        .chain(written.iter().map(|(_, o)| o.clone()))
        .collect();
    let answers = oracle(&python, "nastran", &paths);
    for (deck, out) in &written {
        let a = entry(&answers, deck);
        let b = entry(&answers, out);
        // A deck without ENDDATA (bulk data to INCLUDE) is written with one.
        let cards = |v: &serde_json::Value| {
            let mut c = v["card_count"].as_object().expect("card counts").clone();
            c.remove("ENDDATA");
            c
        };
        assert_eq!(
            cards(a),
            cards(b),
            "{} -> {}: pyNastran's card counts",
            deck.display(),
            out.display()
        );
        assert_eq!(a["nodes"], b["nodes"], "{}: nodes", out.display());
    }
    eprintln!("{} decks rewritten in 3 field formats", decks.len());
}

/// Cells as (VTK type, point indices).
type VtkCellList = Vec<(u8, Vec<usize>)>;

/// Twelve points of a poly-line, a triangle strip and a poly-vertex, then a
/// pentagonal prism (10 points) and a hexagonal prism (12 points) of unit height.
fn composite_cells() -> (Vec<[f64; 3]>, VtkCellList) {
    let mut points: Vec<[f64; 3]> = (0..12)
        .map(|k| [(k % 4) as f64, ((k / 4) % 2) as f64, (k / 8) as f64])
        .collect();
    let mut cells = vec![
        (4u8, vec![0, 1, 2, 3]),
        (6, vec![4, 5, 6, 7, 3, 2]),
        (2, vec![8, 9, 10]),
    ];
    for n in [5usize, 6] {
        let base = points.len();
        for z in [0.0, 1.0] {
            for k in 0..n {
                let a = std::f64::consts::TAU * k as f64 / n as f64;
                points.push([10.0 + n as f64 + a.cos(), a.sin(), z]);
            }
        }
        cells.push((if n == 5 { 15 } else { 16 }, (base..base + 2 * n).collect()));
    }
    (points, cells)
}

/// Issue 17: poly-lines (4), triangle strips (6) and poly-vertices (2) are split
/// into lines, triangles and vertices, and pentagonal and hexagonal prisms (15,
/// 16) become polyhedra, alike in legacy `.vtk` and in `.vtu`, with their cell data
/// repeated for each piece and the reading said; each prism has VTK's volume.
#[test]
fn composite_vtk_cells_are_split_alike_in_both_readers() {
    let Some(python) = oracle_python() else {
        return;
    };
    let (points, cells) = composite_cells();
    let dir = tempfile::tempdir().expect("tempdir");
    let coords: Vec<String> = points
        .iter()
        .map(|p| format!("{} {} {}", p[0], p[1], p[2]))
        .collect();
    let size: usize = cells.iter().map(|(_, c)| c.len() + 1).sum();
    let mut legacy = format!(
        "# vtk DataFile Version 4.2\ncomposite\nASCII\nDATASET UNSTRUCTURED_GRID\nPOINTS {} double\n{}\nCELLS {} {size}\n",
        points.len(),
        coords.join("\n"),
        cells.len()
    );
    for (_, c) in &cells {
        let ids: Vec<String> = c.iter().map(|i| i.to_string()).collect();
        legacy.push_str(&format!("{} {}\n", c.len(), ids.join(" ")));
    }
    legacy.push_str(&format!("CELL_TYPES {}\n", cells.len()));
    for (t, _) in &cells {
        legacy.push_str(&format!("{t}\n"));
    }
    legacy.push_str("CELL_DATA 5\nSCALARS tag int 1\nLOOKUP_TABLE default\n1 2 3 4 5\n");
    let conn: Vec<String> = cells
        .iter()
        .flat_map(|(_, c)| c.iter().map(|i| i.to_string()))
        .collect();
    let mut end = 0;
    let offsets: Vec<String> = cells
        .iter()
        .map(|(_, c)| {
            end += c.len();
            end.to_string()
        })
        .collect();
    let types: Vec<String> = cells.iter().map(|(t, _)| t.to_string()).collect();
    let vtu = format!(
        r#"<?xml version="1.0"?>
<VTKFile type="UnstructuredGrid" version="1.0" byte_order="LittleEndian">
<UnstructuredGrid><Piece NumberOfPoints="{}" NumberOfCells="{}">
<Points><DataArray type="Float64" NumberOfComponents="3" format="ascii">{}</DataArray></Points>
<CellData><DataArray type="Int32" Name="tag" format="ascii">1 2 3 4 5</DataArray></CellData>
<Cells>
<DataArray type="Int64" Name="connectivity" format="ascii">{}</DataArray>
<DataArray type="Int64" Name="offsets" format="ascii">{}</DataArray>
<DataArray type="UInt8" Name="types" format="ascii">{}</DataArray>
</Cells></Piece></UnstructuredGrid></VTKFile>
"#,
        points.len(),
        cells.len(),
        coords.join(" "),
        conn.join(" "),
        offsets.join(" "),
        types.join(" ")
    );
    let legacy_path = dir.path().join("composite.vtk");
    let vtu_path = dir.path().join("composite.vtu");
    std::fs::write(&legacy_path, legacy).expect("write");
    std::fs::write(&vtu_path, vtu).expect("write");
    let registry = Registry::default();
    let a = registry.read(&legacy_path, None).expect("legacy");
    let b = registry.read(&vtu_path, None).expect("vtu");
    for (what, m) in [("legacy", &a), ("vtu", &b)] {
        let counts = m.cell_counts();
        assert_eq!(counts[&meshmorph_core::CellType::Line], 3, "{what}");
        assert_eq!(counts[&meshmorph_core::CellType::Triangle], 4, "{what}");
        assert_eq!(counts[&meshmorph_core::CellType::Vertex], 3, "{what}");
        assert_eq!(counts[&meshmorph_core::CellType::Polyhedron], 2, "{what}");
        let tag = m.cell_field("tag").expect("tag");
        let tags: Vec<f64> = (0..m.cell_count()).map(|i| tag.values.get_f64(i)).collect();
        assert_eq!(
            tags,
            [1.0, 1.0, 1.0, 2.0, 2.0, 2.0, 2.0, 3.0, 3.0, 3.0, 4.0, 5.0],
            "{what}: cell data per piece"
        );
    }
    assert_eq!(a.points(), b.points());
    assert_eq!(a.cells(), b.cells());
    // Each prism as a polyhedron: its volume by the divergence theorem over its
    // faces (positive only if they face outward) is VTK's volume of the prism.
    let pv = oracle(&python, "pyvista", std::slice::from_ref(&legacy_path));
    let vtk_volumes = floats(&entry(&pv, &legacy_path)["volumes"]);
    let poly = a
        .cells()
        .iter()
        .find(|c| c.cell_type() == meshmorph_core::CellType::Polyhedron)
        .expect("polyhedra");
    let faces = poly.faces().expect("faces");
    for (k, vtk) in [(0, vtk_volumes[3]), (1, vtk_volumes[4])] {
        let mut volume = 0.0;
        for f in faces.cell_faces(k) {
            for i in 1..f.len() - 1 {
                let (p, q, r) = (a.points()[f[0]], a.points()[f[i]], a.points()[f[i + 1]]);
                volume += (p[0] * (q[1] * r[2] - q[2] * r[1]) - p[1] * (q[0] * r[2] - q[2] * r[0])
                    + p[2] * (q[0] * r[1] - q[1] * r[0]))
                    / 6.0;
            }
        }
        assert!(vtk > 1.0, "VTK's prism volume {vtk}");
        assert!(
            (volume - vtk).abs() < 1e-9 * vtk,
            "prism {k}: {volume} vs VTK {vtk}"
        );
    }
}

/// Issue 17: element cards keep their kind through Nastran -> VTU -> Nastran, CBAR
/// and CBEAM with their orientation (vector or grid) and end offsets: pyNastran
/// reads the same cards, vectors and offsets from the deck and from its round trip.
#[test]
fn element_cards_keep_their_kind_through_vtu() {
    let Some(python) = oracle_python() else {
        return;
    };
    let registry = Registry::default();
    let dir = tempfile::tempdir().expect("tempdir");
    let deck = root().join("fixtures/beams.bdf");
    let mut written = Vec::new();
    for encoding in ["ascii", "base64"] {
        let vtu = dir.path().join(format!("beams_{encoding}.vtu"));
        let mesh = registry.read(&deck, None).expect("deck");
        assert!(mesh.cell_field("nastran:card").is_some(), "cards kept");
        registry
            .write(
                &mesh,
                &vtu,
                None,
                &WriteOptions::new().with("encoding", encoding),
            )
            .expect("vtu");
        let back = dir.path().join(format!("beams_{encoding}.bdf"));
        let from_vtu = registry.read(&vtu, None).expect("vtu back");
        registry
            .write(&from_vtu, &back, None, &WriteOptions::new())
            .expect("deck back");
        written.push(back);
    }
    // A deck of the default cards only reads with no card array.
    let plain = registry
        .read(&root().join("fixtures/plate_spcd.bdf"), None)
        .expect("plate");
    assert!(plain.cell_field("nastran:card").is_none());
    let mut paths = vec![deck.clone()];
    paths.extend(written.iter().cloned());
    let answers = oracle(&python, "nastran", &paths);
    let original = entry(&answers, &deck);
    assert_eq!(original["element_types"]["21"], "CBEAM");
    assert_eq!(original["bars"]["21"]["g0"], 4);
    for back in &written {
        let b = entry(&answers, back);
        assert_eq!(
            b["element_types"],
            original["element_types"],
            "{}: cards",
            back.display()
        );
        for (eid, bar) in original["bars"].as_object().expect("bars") {
            let other = &b["bars"][eid];
            assert_eq!(other["g0"], bar["g0"], "{eid}: G0");
            for key in ["x", "wa", "wb"] {
                if bar[key].is_null() {
                    assert!(other[key].is_null(), "{eid}: {key}");
                    continue;
                }
                let (p, q) = (floats(&bar[key]), floats(&other[key]));
                assert_eq!(p.len(), q.len());
                for (x, y) in p.iter().zip(&q) {
                    assert!((x - y).abs() < 1e-12, "{eid}: {key} {p:?} vs {q:?}");
                }
            }
        }
    }
}

/// Issue 17: a deck written from another format is a deck: pyNastran reads it and
/// cross-references it (xref) — every element's PID has a property card of its
/// kind (PSOLID for solids, PSHELL for shells, PROD for rods) and every property
/// its MAT1. From every Gmsh mesh Gmsh writes here (physical groups as PIDs) and
/// every Fluent corpus file (zones as PIDs), with and without material values.
#[test]
fn decks_written_from_other_formats_cross_reference_in_pynastran() {
    let Some(python) = oracle_python() else {
        return;
    };
    let dir = tempfile::tempdir().expect("tempdir");
    let gm = oracle(&python, "gmsh-msh", &[dir.path().join("gmsh")]);
    let mut sources: Vec<PathBuf> = gm
        .as_array()
        .expect("paths")
        .iter()
        .filter_map(serde_json::Value::as_str)
        .filter(|p| p.ends_with("_v4.1_ascii.msh"))
        // Quad9 and the 18-node wedge have no card here (an error, not a loss).
        .filter(|p| !p.contains("quad2") && !p.contains("wedge2"))
        .map(PathBuf::from)
        .collect();
    assert_eq!(sources.len(), 5);
    if let Some(c) = corpus() {
        for f in [
            "elbow.msh",
            "mesh.msh",
            "rotateSphere.msh",
            "wedge_cylinder.cas",
        ] {
            sources.push(c.join("fluent").join(f));
        }
    }
    // The corpus decks through a mesh (as from a VTU): their PIDs, new properties.
    sources.extend(corpus_decks());
    let registry = Registry::default();
    let mut written = Vec::new();
    for (i, src) in sources.iter().enumerate() {
        let mesh = registry.read(src, None).unwrap_or_else(|e| panic!("{e}"));
        let options = if i % 2 == 0 {
            WriteOptions::new()
        } else {
            WriteOptions::new()
                .with("material", "2.1e11,0.3,7850")
                .with("thickness", "0.002")
                .with("field", "large")
        };
        let out = dir.path().join(format!("deck{i}.bdf"));
        let mut run = meshmorph_io::Outputs::new();
        let id = run.output(&out).expect("output");
        registry
            .stage(&mesh, &mut run, id, None, &options)
            .unwrap_or_else(|e| panic!("{}: {e}", src.display()));
        let notes = run.take_notes();
        run.commit().expect("commit");
        assert_eq!(
            notes.iter().any(|n| n.contains("placeholder values")),
            i % 2 == 0,
            "{}: {notes:?}",
            src.display()
        );
        written.push((src.clone(), out, mesh));
    }
    let paths: Vec<PathBuf> = written.iter().map(|(_, p, _)| p.clone()).collect();
    let answers = oracle(&python, "nastran-xref", &paths);
    for (src, out, mesh) in &written {
        let a = entry(&answers, out);
        assert!(a["error"].is_null(), "{}: {}", src.display(), a["error"]);
        let vertices = mesh
            .cells()
            .iter()
            .filter(|b| b.cell_type() == meshmorph_core::CellType::Vertex)
            .map(|b| b.len())
            .sum::<usize>();
        assert_eq!(
            a["elements"].as_u64().expect("count") as usize
                + a["masses"].as_u64().unwrap_or(0) as usize,
            mesh.cell_count(),
            "{}: elements",
            src.display()
        );
        assert_eq!(a["masses"].as_u64().unwrap_or(0) as usize, vertices);
        let properties = a["properties"].as_object().expect("properties");
        let materials: Vec<u64> = a["materials"]
            .as_array()
            .expect("materials")
            .iter()
            .filter_map(|m| m.as_u64())
            .collect();
        // A MAT1 per property (a damper's has none; a CONROD's has no property).
        let with_material = properties.values().filter(|k| *k != "PVISC").count();
        assert!(
            materials.len() >= with_material,
            "{}: a MAT1 per PID",
            src.display()
        );
        for (eid, pid) in a["element_pids"].as_object().expect("pids") {
            let kind = properties
                .get(&pid.to_string())
                .unwrap_or_else(|| panic!("{}: element {eid}'s PID {pid}", src.display()));
            assert!(
                ["PSOLID", "PSHELL", "PSHEAR", "PBAR", "PBEAM", "PROD", "PTUBE", "PVISC"]
                    .contains(&kind.as_str().unwrap_or("")),
                "{kind}"
            );
        }
    }
}

/// Issue 17: names survive VTK files. Point and cell sets go into VTU and legacy
/// VTK files as `meshmorph:point_set` / `meshmorph:cell_set` arrays with their
/// names in FieldData, which pyvista (VTK) reads as such and we read back as the
/// sets; `.cas -> .vtu -> .cas` keeps velocity-inlet-5 a velocity inlet; `.bdf ->
/// .vtu -> .bdf` keeps the SPC1 set and the PIDs, as pyNastran reads them; Fluent
/// -> Gmsh keeps the zones as physical groups, as Gmsh reads them.
#[test]
fn names_survive_vtk_files() {
    let Some(python) = oracle_python() else {
        return;
    };
    let registry = Registry::default();
    let dir = tempfile::tempdir().expect("tempdir");
    let mut sources = vec![root().join("fixtures/bracket.bdf")];
    if let Some(c) = corpus() {
        sources.push(c.join("fluent/elbow.msh"));
    }
    let variants: [(&str, &[(&str, &str)]); 6] = [
        ("vtu", &[("encoding", "ascii")]),
        ("vtu", &[("encoding", "base64"), ("compress", "zlib")]),
        ("vtu", &[("encoding", "raw")]),
        ("vtk", &[("format", "ascii")]),
        ("vtk", &[("format", "binary")]),
        ("vtp", &[]),
    ];
    let mut written = Vec::new();
    for (i, src) in sources.iter().enumerate() {
        let mesh = registry.read(src, None).expect("source");
        assert!(!mesh.cell_sets().is_empty(), "{}: sets", src.display());
        for (j, (ext, options)) in variants.iter().enumerate() {
            if *ext == "vtp" && mesh.dimension() == 3 {
                continue;
            }
            let out = dir.path().join(format!("names{i}_{j}.{ext}"));
            let mut o = WriteOptions::new();
            for (k, v) in options.iter() {
                o.set(*k, *v);
            }
            registry.write(&mesh, &out, None, &o).expect("write");
            let back = registry.read(&out, None).expect("read back");
            if *ext == "vtp" {
                // PolyData orders cells by kind: the same sets of other indices.
                let sizes = |m: &Mesh| -> Vec<(String, usize)> {
                    m.cell_sets()
                        .iter()
                        .map(|(k, v)| (k.clone(), v.len()))
                        .collect()
                };
                assert_eq!(sizes(&back), sizes(&mesh), "{}: cell sets", out.display());
            } else {
                assert_eq!(
                    back.cell_sets(),
                    mesh.cell_sets(),
                    "{}: cell sets",
                    out.display()
                );
            }
            assert_eq!(
                back.point_sets(),
                mesh.point_sets(),
                "{}: point sets",
                out.display()
            );
            assert!(back.cell_field("meshmorph:cell_set").is_none());
            written.push((out, back));
        }
    }
    let paths: Vec<PathBuf> = written.iter().map(|(p, _)| p.clone()).collect();
    let pv = oracle(&python, "pyvista", &paths);
    for (path, mesh) in &written {
        let v = entry(&pv, path);
        let what = path.display().to_string();
        let layer = ints(&v["cell_data"]["meshmorph:cell_set"]);
        assert_eq!(layer.len(), mesh.cell_count(), "{what}: the cell set array");
        let names = v["field_data"]["meshmorph:cell_set_names"]
            .as_array()
            .unwrap_or_else(|| panic!("{what}: no names in FieldData: {}", v["field_data"]));
        // Each named set holds the cells VTK reads with its position.
        for (k, name) in names.iter().enumerate() {
            let name = name.as_str().expect("a name");
            let cells: Vec<usize> = (0..layer.len())
                .filter(|&c| layer[c] == k as i64 + 1)
                .collect();
            assert_eq!(&cells, &mesh.cell_sets()[name], "{what}: set {name}");
        }
    }
    let Some(c) = corpus() else { return };
    // .cas -> .vtu -> .cas, and Fluent -> Gmsh.
    let elbow = registry
        .read(&c.join("fluent/elbow.msh"), None)
        .expect("elbow");
    let vtu = dir.path().join("elbow.vtu");
    registry
        .write(&elbow, &vtu, None, &WriteOptions::new())
        .expect("vtu");
    let cas = dir.path().join("elbow.cas");
    let from_vtu = registry.read(&vtu, None).expect("vtu");
    registry
        .write(
            &from_vtu,
            &cas,
            None,
            &WriteOptions::new().with("format", "ascii"),
        )
        .expect("cas");
    let text = std::fs::read_to_string(&cas).expect("cas text");
    assert!(
        text.contains("velocity-inlet velocity-inlet-5)"),
        "the zone keeps its name and type"
    );
    let msh = dir.path().join("elbow_from_fluent.msh");
    registry
        .write(&elbow, &msh, None, &WriteOptions::new())
        .expect("msh");
    // .bdf -> .vtu -> .bdf, with partial SPC components too.
    let partial = root().join("fixtures/spc_components.bdf");
    let pvtu = dir.path().join("spc.vtu");
    registry
        .write(
            &registry.read(&partial, None).expect("deck"),
            &pvtu,
            None,
            &WriteOptions::new(),
        )
        .expect("vtu");
    let pback = dir.path().join("spc_back.bdf");
    registry
        .write(
            &registry.read(&pvtu, None).expect("vtu"),
            &pback,
            None,
            &WriteOptions::new(),
        )
        .expect("deck back");
    let spcs = oracle(&python, "nastran", &[partial.clone(), pback.clone()]);
    let (p, q) = (entry(&spcs, &partial), entry(&spcs, &pback));
    assert_eq!(
        p["spc_components"]["1"]["2"], "123",
        "the oracle sees the partial set"
    );
    assert_eq!(p["spc_components"], q["spc_components"], "SPC components");
    let bracket = root().join("fixtures/bracket.bdf");
    let bvtu = dir.path().join("bracket.vtu");
    registry
        .write(
            &registry.read(&bracket, None).expect("deck"),
            &bvtu,
            None,
            &WriteOptions::new(),
        )
        .expect("vtu");
    let bdf = dir.path().join("bracket_back.bdf");
    registry
        .write(
            &registry.read(&bvtu, None).expect("vtu"),
            &bdf,
            None,
            &WriteOptions::new(),
        )
        .expect("deck back");
    let g = oracle(&python, "gmsh", std::slice::from_ref(&msh));
    let groups = entry(&g, &msh)["groups"]
        .as_object()
        .expect("groups")
        .clone();
    for (name, members) in elbow.cell_sets() {
        assert_eq!(
            groups.get(name).and_then(|n| n.as_u64()),
            Some(members.len() as u64),
            "Gmsh's physical group {name}"
        );
    }
    let decks = oracle(&python, "nastran", &[bracket.clone(), bdf.clone()]);
    let (a, b) = (entry(&decks, &bracket), entry(&decks, &bdf));
    assert_eq!(a["spc_nodes"], b["spc_nodes"], "SPC sets");
    assert_eq!(a["spc_components"], b["spc_components"], "SPC components");
    assert_eq!(a["element_pids"], b["element_pids"], "PIDs");
    let xref = oracle(&python, "nastran-xref", std::slice::from_ref(&bdf));
    assert!(
        entry(&xref, &bdf)["error"].is_null(),
        "{}",
        entry(&xref, &bdf)["error"]
    );
}

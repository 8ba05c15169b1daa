//! VTK's `vtkFLUENTReader` as the oracle for Fluent meshes:
//! - every file of the Fluent corpus reads with VTK's cell counts by zone and type,
//!   VTK's points, and, cell by cell, VTK's nodes; VTK measures every cell we
//!   rebuild (written out as `.vtu`) with positive volume or area;
//! - VTK reads every Fluent file we write (ASCII and binary; from the corpus and
//!   from gmsh-generated tet, hex and wedge meshes, and a block of hexes with one
//!   hex split into six pyramids, in one mixed zone) with our cells, and
//!   rebuilds each of them with positive volume, which only holds when every face's
//!   c0 / c1 follows Fluent's right-hand rule.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use meshmorph_core::{CellType, Mesh, WriteOptions};
use meshmorph_io::Registry;
use meshmorph_tests::*;
use serde_json::Value;

/// A corpus file, its point count and its cells by type.
type Expected = (&'static str, usize, &'static [(CellType, usize)]);

/// A cell as (VTK type, sorted nodes).
type CellKey = (i64, Vec<i64>);

/// The corpus, with the counts its README gives (from the files' declarations).
const CORPUS: &[Expected] = &[
    ("elbow.msh", 537, &[(CellType::Triangle, 918)]),
    (
        "mesh.msh",
        43507,
        &[(CellType::Quad, 42479), (CellType::Triangle, 12)],
    ),
    ("rotateSphere.msh", 1887, &[(CellType::Hexahedron, 1664)]),
    (
        "wedge_cylinder.cas",
        104,
        &[(CellType::Hexahedron, 42), (CellType::Wedge, 42)],
    ),
];

/// Our cells of the mesh's own dimension, by zone name: (VTK type, sorted nodes).
fn zone_cells(mesh: &Mesh) -> BTreeMap<String, Vec<CellKey>> {
    let dim = mesh.dimension();
    let mut flat: Vec<Option<(i64, Vec<i64>)>> = Vec::new();
    for b in mesh.cells() {
        for c in b.iter() {
            flat.push((b.cell_type().dimension() == dim).then(|| {
                let mut nodes: Vec<i64> = c.iter().map(|&p| p as i64).collect();
                nodes.sort_unstable();
                (b.cell_type().vtk_id() as i64, nodes)
            }));
        }
    }
    let mut out = BTreeMap::new();
    for (name, members) in mesh.cell_sets() {
        let cells: Vec<(i64, Vec<i64>)> = members.iter().filter_map(|&m| flat[m].clone()).collect();
        if !cells.is_empty() {
            out.insert(name.clone(), cells);
        }
    }
    out
}

/// VTK's cell-zone blocks (named `zone:fluid` or `zone:solid`): name -> cells.
fn vtk_zone_cells(v: &Value) -> BTreeMap<String, (Vec<CellKey>, Vec<f64>)> {
    let mut out = BTreeMap::new();
    for b in v["blocks"].as_array().expect("blocks") {
        let name = b["name"].as_str().expect("name");
        let Some(zone) = name
            .strip_suffix(":fluid")
            .or_else(|| name.strip_suffix(":solid"))
        else {
            continue;
        };
        let types = ints(&b["types"]);
        let offsets = ints(&b["offsets"]);
        let conn = ints(&b["connectivity"]);
        let cells = (0..types.len())
            .map(|j| {
                let mut nodes = conn[offsets[j] as usize..offsets[j + 1] as usize].to_vec();
                nodes.sort_unstable();
                (types[j], nodes)
            })
            .collect();
        out.insert(zone.to_string(), (cells, floats(&b["sizes"])));
    }
    out
}

fn counts(cells: &[(i64, Vec<i64>)]) -> BTreeMap<i64, usize> {
    let mut c = BTreeMap::new();
    for (t, _) in cells {
        *c.entry(*t).or_default() += 1;
    }
    c
}

/// VTK's zones, cells and positive sizes agree with ours. Cells are compared in
/// order (both sides list a zone's cells by Fluent index).
fn assert_vtk_agrees(what: &str, mesh: &Mesh, vtk: &Value) {
    let ours = zone_cells(mesh);
    let theirs = vtk_zone_cells(vtk);
    assert_eq!(
        ours.keys().filter(|k| theirs.contains_key(*k)).count(),
        theirs.len(),
        "{what}: VTK's cell zones {:?} vs ours {:?}",
        theirs.keys().collect::<Vec<_>>(),
        ours.keys().collect::<Vec<_>>()
    );
    for (zone, (cells, sizes)) in &theirs {
        let mine = &ours[zone];
        assert_eq!(
            counts(mine),
            counts(cells),
            "{what}: zone {zone}: cells by type"
        );
        for (j, (a, b)) in mine.iter().zip(cells).enumerate() {
            assert_eq!(a, b, "{what}: zone {zone}: cell {j}");
        }
        if let Some((j, s)) = sizes.iter().enumerate().find(|(_, s)| **s <= 0.0) {
            panic!("{what}: zone {zone}: VTK measures cell {j} at {s}");
        }
    }
    let points = floats(&vtk["points"]);
    assert_points_close(what, mesh.points(), &points, 1e-6);
}

fn cell_counts(mesh: &Mesh) -> Vec<(CellType, usize)> {
    let dim = mesh.dimension();
    mesh.cell_counts()
        .into_iter()
        .filter(|(t, _)| t.dimension() == dim)
        .collect()
}

#[test]
fn corpus_reads_with_vtk_cells() {
    let (Some(corpus), Some(python)) = (corpus(), oracle_python()) else {
        return;
    };
    let dir = corpus.join("fluent");
    let paths: Vec<PathBuf> = CORPUS.iter().map(|(f, _, _)| dir.join(f)).collect();
    let vtk = oracle(&python, "fluent", &paths);
    let registry = Registry::default();
    let tmp = tempfile::tempdir().expect("tmp");
    let mut vtus = Vec::new();
    for ((file, points, expected), path) in CORPUS.iter().zip(&paths) {
        let mesh = registry.read(path, None).expect(file);
        assert_eq!(mesh.points().len(), *points, "{file}: points");
        let mut want = expected.to_vec();
        want.sort();
        assert_eq!(cell_counts(&mesh), want, "{file}: cells by type");
        let v = entry(&vtk, path);
        if *file == "elbow.msh" {
            // vtkFLUENTReader stops at this TGrid 2D file ("Error parsing file": its
            // cell zone has no element type) and yields zones without cells; the
            // counts above are the file's own declarations.
            assert!(vtk_zone_cells(v).values().all(|(c, _)| c.is_empty()));
        } else {
            assert_vtk_agrees(file, &mesh, v);
        }
        let vtu = tmp.path().join(format!("{file}.vtu"));
        registry
            .write(&mesh, &vtu, None, &WriteOptions::new())
            .expect("vtu");
        vtus.push(vtu);
    }
    // VTK measures the cells we rebuilt: positive volumes, counter-clockwise 2D cells.
    let pv = oracle(&python, "pyvista", &vtus);
    for vtu in &vtus {
        let v = entry(&pv, vtu);
        let sizes = signed_sizes(v);
        assert!(!sizes.is_empty());
        if let Some((j, s)) = sizes.iter().enumerate().find(|(_, s)| **s <= 0.0) {
            panic!("{}: cell {j} has signed size {s}", vtu.display());
        }
    }
}

/// The signed area (2D cells, shoelace over VTK's connectivity) or the signed
/// tetrahedral-decomposition volume of each cell of the file's top dimension.
fn signed_sizes(v: &Value) -> Vec<f64> {
    let p = floats(&v["points"]);
    let types = ints(&v["types"]);
    let offsets = ints(&v["offsets"]);
    let conn = ints(&v["connectivity"]);
    let pt = |i: i64| {
        [
            p[3 * i as usize],
            p[3 * i as usize + 1],
            p[3 * i as usize + 2],
        ]
    };
    let solid = types.iter().any(|&t| matches!(t, 10 | 12 | 13 | 14));
    let mut out = Vec::new();
    for j in 0..types.len() {
        let c: Vec<[f64; 3]> = conn[offsets[j] as usize..offsets[j + 1] as usize]
            .iter()
            .map(|&i| pt(i))
            .collect();
        let t = types[j];
        if solid {
            // VTK's own face lists for each type, normals inward, apex at the centroid.
            let faces: &[&[usize]] = match t {
                10 => &[&[0, 1, 2], &[0, 3, 1], &[0, 2, 3], &[1, 3, 2]],
                14 => &[
                    &[0, 1, 2, 3],
                    &[0, 4, 1],
                    &[1, 4, 2],
                    &[2, 4, 3],
                    &[3, 4, 0],
                ],
                13 => &[
                    &[0, 1, 2],
                    &[3, 5, 4],
                    &[0, 3, 4, 1],
                    &[1, 4, 5, 2],
                    &[2, 5, 3, 0],
                ],
                12 => &[
                    &[0, 1, 2, 3],
                    &[4, 7, 6, 5],
                    &[0, 4, 5, 1],
                    &[1, 5, 6, 2],
                    &[2, 6, 7, 3],
                    &[3, 7, 4, 0],
                ],
                _ => continue,
            };
            let n = c.len() as f64;
            let centre = [0, 1, 2].map(|k| c.iter().map(|q| q[k]).sum::<f64>() / n);
            let mut vol = 0.0;
            for f in faces {
                for k in 1..f.len() - 1 {
                    let (a, b, d) = (c[f[0]], c[f[k]], c[f[k + 1]]);
                    vol += det(sub(b, a), sub(d, a), sub(centre, a)) / 6.0;
                }
            }
            out.push(vol);
        } else if matches!(t, 5 | 9 | 7) {
            let m = c.len();
            out.push(
                (0..m)
                    .map(|k| c[k][0] * c[(k + 1) % m][1] - c[(k + 1) % m][0] * c[k][1])
                    .sum::<f64>()
                    / 2.0,
            );
        }
    }
    out
}

fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn det(a: [f64; 3], b: [f64; 3], c: [f64; 3]) -> f64 {
    a[0] * (b[1] * c[2] - b[2] * c[1]) - a[1] * (b[0] * c[2] - b[2] * c[0])
        + a[2] * (b[0] * c[1] - b[1] * c[0])
}

#[test]
fn vtk_reads_what_we_write() {
    let Some(python) = oracle_python() else {
        return;
    };
    let tmp = tempfile::tempdir().expect("tmp");
    let registry = Registry::default();
    let mut sources: Vec<(String, Mesh)> = Vec::new();
    if let Some(corpus) = corpus() {
        for (file, _, _) in CORPUS {
            let mesh = registry
                .read(&corpus.join("fluent").join(file), None)
                .expect(file);
            sources.push((file.to_string(), mesh));
        }
    }
    sources.push(("hexes around six pyramids".into(), hexes_and_pyramids()));
    let gm = oracle(&python, "gmsh-msh", &[tmp.path().join("gmsh")]);
    for shape in ["tet1", "hex1", "wedge1"] {
        let path = gm
            .as_array()
            .expect("paths")
            .iter()
            .filter_map(Value::as_str)
            .find(|p| p.contains(&format!("{shape}_v4.1_ascii")))
            .expect("a gmsh file")
            .to_string();
        sources.push((
            format!("gmsh {shape}"),
            registry.read(Path::new(&path), None).expect(shape),
        ));
    }
    sources.push(("hex block".into(), hex_block(4)));

    let fluent = registry.by_name("fluent").expect("fluent");
    let mut written = Vec::new();
    for (i, (what, mesh)) in sources.iter().enumerate() {
        for encoding in ["ascii", "binary"] {
            let path = tmp.path().join(format!("out{i}_{encoding}.msh"));
            let mut buf = Vec::new();
            fluent
                .write(
                    mesh,
                    &mut buf,
                    &WriteOptions::new().with("format", encoding),
                )
                .unwrap_or_else(|e| panic!("{what}: {e}"));
            std::fs::write(&path, &buf).expect("write");
            // Our own reader gives back the same cells and points, exactly.
            let back = registry.read(&path, None).expect("read back");
            assert_eq!(back.points(), mesh.points(), "{what} {encoding}: points");
            assert_eq!(
                cell_counts(&back),
                cell_counts(mesh),
                "{what} {encoding}: cells"
            );
            written.push((format!("{what} ({encoding})"), path, back));
        }
    }
    let paths: Vec<PathBuf> = written.iter().map(|(_, p, _)| p.clone()).collect();
    let vtk = oracle(&python, "fluent", &paths);
    for (what, path, back) in &written {
        let v = entry(&vtk, path);
        let zones = vtk_zone_cells(v);
        let total: usize = zones.values().map(|(c, _)| c.len()).sum();
        let ours: usize = cell_counts(back).iter().map(|(_, n)| n).sum();
        assert_eq!(total, ours, "{what}: VTK's cell count");
        assert_vtk_agrees(what, back, v);
    }
}

/// The bundled block with a cavity (a Gmsh tet mesh) written as a Fluent case
/// `name` in `dir`, in `format` (ascii or binary).
fn cavity_as_fluent(registry: &Registry, dir: &Path, name: &str, format: &str) -> (Mesh, PathBuf) {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let mesh = registry
        .read(&root.join("examples/hole3d/block_with_cavity.msh"), None)
        .expect("gmsh");
    let path = dir.join(name);
    registry
        .write(
            &mesh,
            &path,
            Some("fluent"),
            &WriteOptions::new().with("format", format),
        )
        .expect("write");
    (mesh, path)
}

/// Issue 17: real Fluent versions end binary sections as `End of Binary Section
/// 3012)` with several blanks before the number; such a file reads as the one with one
/// blank does.
#[test]
fn binary_section_ends_with_any_blanks_read_alike() {
    let registry = Registry::default();
    let dir = tempfile::tempdir().expect("tempdir");
    let (mesh, one) = cavity_as_fluent(&registry, dir.path(), "one.cas", "binary");
    let bytes = std::fs::read(&one).expect("read back");
    let marker = b"End of Binary Section ";
    let mut wide = Vec::with_capacity(bytes.len() + 64);
    let mut i = 0;
    let mut replaced = 0;
    while i < bytes.len() {
        if bytes[i..].starts_with(marker) {
            wide.extend_from_slice(b"End of Binary Section   ");
            i += marker.len();
            replaced += 1;
        } else {
            wide.push(bytes[i]);
            i += 1;
        }
    }
    assert!(replaced >= 3, "{replaced} binary sections");
    let three = dir.path().join("three.cas");
    std::fs::write(&three, &wide).expect("write");
    let a = registry.read(&one, None).expect("one blank");
    let b = registry.read(&three, None).expect("three blanks");
    assert_eq!(a.points(), b.points());
    assert_eq!(a.cell_counts(), b.cell_counts());
    assert_eq!(a.points().len(), mesh.points().len());
}

/// Issue 17: GAMBIT writes boundary faces with `c0 = 0` and their cell as `c1`
/// (nodes ordered so the normal points out of the domain). Such a file reads as the
/// same mesh as the usual orientation, with VTK's cells and positive volumes.
#[test]
fn gambit_boundary_faces_with_c0_zero_orient_from_c1() {
    let registry = Registry::default();
    let dir = tempfile::tempdir().expect("tempdir");
    let (_, usual) = cavity_as_fluent(&registry, dir.path(), "usual.cas", "ascii");
    // Turn every boundary face (a face line ending in c1 = 0) around.
    let text = std::fs::read_to_string(&usual).expect("read back");
    let mut turned = 0;
    let gambit: String = text
        .lines()
        .map(|line| {
            let words: Vec<&str> = line.split_whitespace().collect();
            let is_face = words.len() >= 5
                && words.iter().all(|w| u32::from_str_radix(w, 16).is_ok())
                && words.last() == Some(&"0");
            if !is_face {
                return format!("{line}\n");
            }
            turned += 1;
            // Triangle faces (the writer's face type 3): n0 n1 n2 c0 c1.
            let (nodes, cells) = words.split_at(words.len() - 2);
            let mut nodes = nodes.to_vec();
            nodes.reverse();
            format!("{} 0 {}\n", nodes.join(" "), cells[0])
        })
        .collect();
    assert!(turned > 500, "{turned} boundary faces turned");
    let gambit_path = dir.path().join("gambit.cas");
    std::fs::write(&gambit_path, &gambit).expect("write");
    let a = registry.read(&usual, None).expect("usual");
    let b = registry.read(&gambit_path, None).expect("c0 = 0 faces");
    assert_eq!(a.points(), b.points());
    assert_eq!(cell_counts(&a), cell_counts(&b));
    assert_eq!(zone_cells(&a), zone_cells(&b));
    let Some(python) = oracle_python() else {
        return;
    };
    let vtk = oracle(&python, "fluent", std::slice::from_ref(&gambit_path));
    assert_vtk_agrees("c0 = 0 faces", &b, entry(&vtk, &gambit_path));
}

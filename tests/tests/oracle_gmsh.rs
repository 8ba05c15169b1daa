//! Gmsh as the oracle for `.msh`: every file gmsh writes (2.2 and 4.1, ASCII and
//! binary; linear and quadratic tetrahedra and hexahedra, wedges, quad9) reads with
//! gmsh's node tags, coordinates, element tags and nodes, and physical groups; and
//! gmsh itself opens every file we write, in all four variants, with the same.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use meshmorph_core::{Mesh, WriteOptions};
use meshmorph_io::Registry;
use meshmorph_tests::*;
use serde_json::Value;

/// Each element as gmsh lists it: `[type, node tags in gmsh order...]`, by tag.
fn gmsh_view(mesh: &Mesh) -> BTreeMap<u64, Vec<i64>> {
    let ids = mesh.point_ids().expect("node tags");
    let element_ids = mesh.element_ids().expect("element tags");
    let mut out = BTreeMap::new();
    let mut cell = 0;
    for b in mesh.cells() {
        let (gmsh_type, order): (i64, Option<&[usize]>) = gmsh_type(b.cell_type());
        for nodes in b.iter() {
            let mut g = vec![0i64; nodes.len()];
            for (k, &p) in nodes.iter().enumerate() {
                g[order.map_or(k, |o| o[k])] = ids[p] as i64;
            }
            let mut row = vec![gmsh_type];
            row.extend(g);
            out.insert(element_ids[cell], row);
            cell += 1;
        }
    }
    out
}

/// Gmsh's type number and node order (`vtk[k] = gmsh[order[k]]`), written out here
/// independently of the crate's table.
fn gmsh_type(t: meshmorph_core::CellType) -> (i64, Option<&'static [usize]>) {
    use meshmorph_core::CellType::*;
    match t {
        Vertex => (15, None),
        Line => (1, None),
        Line3 => (8, None),
        Triangle => (2, None),
        Triangle6 => (9, None),
        Quad => (3, None),
        Quad8 => (16, None),
        Quad9 => (10, None),
        Tetra => (4, None),
        Tetra10 => (11, Some(&[0, 1, 2, 3, 4, 5, 6, 7, 9, 8])),
        Hexahedron => (5, None),
        Hexahedron20 => (
            17,
            Some(&[
                0, 1, 2, 3, 4, 5, 6, 7, 8, 11, 13, 9, 16, 18, 19, 17, 10, 12, 14, 15,
            ]),
        ),
        Wedge => (6, None),
        // VTK's bi-quadratic wedge: the quadratic wedge's edges, then the centres of
        // its faces (0 1 4 3), (1 2 5 4), (2 0 3 5), which Gmsh numbers 15, 17, 16.
        Wedge18 => (
            13,
            Some(&[0, 1, 2, 3, 4, 5, 6, 9, 7, 12, 14, 13, 8, 10, 11, 15, 17, 16]),
        ),
        Pyramid => (7, None),
        other => panic!("no gmsh type in this test for {other}"),
    }
}

/// Each 18-node wedge's nodes 15, 16, 17 are the centres of VTK's faces (0 1 4 3),
/// (1 2 5 4), (2 0 3 5): each is nearer its face's corners' centroid than the other
/// faces' (VTK's `vtkBiQuadraticQuadraticWedge` node order).
fn assert_wedge18_faces(what: &str, mesh: &Mesh) {
    let faces = [[0, 1, 4, 3], [1, 2, 5, 4], [2, 0, 3, 5]];
    for b in mesh.cells() {
        if b.cell_type() != meshmorph_core::CellType::Wedge18 {
            continue;
        }
        for c in b.iter() {
            let p = |k: usize| mesh.points()[c[k]];
            let centroid = |f: &[usize; 4]| -> [f64; 3] {
                std::array::from_fn(|a| f.iter().map(|&k| p(k)[a]).sum::<f64>() / 4.0)
            };
            let d = |x: [f64; 3], y: [f64; 3]| (0..3).map(|a| (x[a] - y[a]).powi(2)).sum::<f64>();
            for (k, f) in faces.iter().enumerate() {
                let mine = d(p(15 + k), centroid(f));
                for (j, g) in faces.iter().enumerate() {
                    assert!(
                        j == k || mine < d(p(15 + k), centroid(g)),
                        "{what}: node {} is not face {f:?}'s centre",
                        15 + k
                    );
                }
            }
        }
    }
}

fn assert_matches_gmsh(what: &str, mesh: &Mesh, g: &Value) {
    let nodes = g["nodes"].as_object().expect("nodes");
    assert_eq!(nodes.len(), mesh.points().len(), "{what}: node count");
    for (id, p) in mesh.point_ids().expect("ids").iter().zip(mesh.points()) {
        let q = floats(&nodes[&id.to_string()]);
        assert_eq!(&q, p, "{what}: node {id}");
    }
    let ours = gmsh_view(mesh);
    let theirs = g["elements"].as_object().expect("elements");
    assert_eq!(ours.len(), theirs.len(), "{what}: element count");
    for (tag, row) in &ours {
        assert_eq!(
            &ints(&theirs[&tag.to_string()]),
            row,
            "{what}: element {tag}"
        );
    }
    for (name, count) in g["groups"].as_object().expect("groups") {
        let n = mesh.cell_sets().get(name).map_or(0, Vec::len);
        assert_eq!(
            Some(n as u64),
            count.as_u64(),
            "{what}: physical group {name}"
        );
    }
}

#[test]
fn gmsh_files_read_as_gmsh_reads_them_and_ours_open_in_gmsh() {
    let Some(python) = oracle_python() else {
        return;
    };
    let dir = tempfile::tempdir().expect("tempdir");
    let generated: Vec<PathBuf> = oracle(&python, "gmsh-msh", &[dir.path().to_path_buf()])
        .as_array()
        .expect("paths")
        .iter()
        .map(|p| PathBuf::from(p.as_str().expect("path")))
        .collect();
    assert_eq!(generated.len(), 42, "seven meshes in six variants");
    let registry = Registry::default();
    let mut ours: Vec<(PathBuf, Mesh)> = Vec::new();
    for (i, src) in generated.iter().enumerate() {
        let mesh = registry.read(src, None).unwrap_or_else(|e| panic!("{e}"));
        if src.to_string_lossy().ends_with("_v4.0_bin.msh") {
            // meshio numbers elements from 0, a tag Gmsh drops: refused, not lost.
            let out = dir.path().join(format!("ours_{i}.msh"));
            let e = registry
                .write(&mesh, &out, None, &WriteOptions::new())
                .expect_err("element 0");
            assert!(e.to_string().contains("must be positive"), "{e}");
            continue;
        }
        for (version, format) in [
            ("4.1", "ascii"),
            ("4.1", "binary"),
            ("2.2", "ascii"),
            ("2.2", "binary"),
        ] {
            let out = dir.path().join(format!("ours_{i}_{version}_{format}.msh"));
            registry
                .write(
                    &mesh,
                    &out,
                    None,
                    &WriteOptions::new()
                        .with("version", version)
                        .with("format", format),
                )
                .unwrap_or_else(|e| panic!("{}: {e}", out.display()));
            ours.push((out, mesh.clone()));
        }
    }
    // Gmsh writes and reads MSH 4.0 in ASCII only: the binary 4.0 files, which
    // meshio writes, are held to meshio's reading of them, and to Gmsh's reading of
    // the 4.1 file they were written from.
    let binary40 = |p: &PathBuf| p.to_string_lossy().ends_with("_v4.0_bin.msh");
    let all: Vec<PathBuf> = generated
        .iter()
        .filter(|p| !binary40(p))
        .cloned()
        .chain(ours.iter().map(|(p, _)| p.clone()))
        .collect();
    let answers = oracle(&python, "gmsh", &all);
    let meshio_40: Vec<PathBuf> = generated.iter().filter(|p| binary40(p)).cloned().collect();
    assert_eq!(meshio_40.len(), 7);
    let meshio = oracle(&python, "meshio", &meshio_40);
    for src in &generated {
        let mesh = registry.read(src, None).expect("read");
        let what = src.display().to_string();
        assert_wedge18_faces(&what, &mesh);
        if binary40(src) {
            // meshio keeps the 18-node prism in Gmsh's order, not VTK's: that file
            // is held to Gmsh's reading of its 4.1 source below only.
            if !what.contains("wedge2") {
                assert_matches_meshio(&what, &mesh, entry(&meshio, src), 0.0, MeshioSource::Gmsh);
            }
            let source = PathBuf::from(what.replace("_v4.0_bin", "_v4.1_ascii"));
            let gmsh41 = registry.read(&source, None).expect("4.1");
            assert_eq!(
                mesh.points(),
                gmsh41.points(),
                "{what}: points of the 4.1 file"
            );
            assert_eq!(mesh.cell_counts(), gmsh41.cell_counts(), "{what}: cells");
            // meshio numbers the elements anew: compare their nodes.
            let nodes = |m: &Mesh| -> Vec<(meshmorph_core::CellType, Vec<usize>)> {
                m.cells()
                    .iter()
                    .map(|b| (b.cell_type(), b.connectivity().to_vec()))
                    .collect()
            };
            assert_eq!(
                nodes(&mesh),
                nodes(&gmsh41),
                "{what}: cells of the 4.1 file"
            );
        } else {
            assert_matches_gmsh(&what, &mesh, entry(&answers, src));
        }
    }
    for (path, mesh) in &ours {
        assert_matches_gmsh(&path.display().to_string(), mesh, entry(&answers, path));
        // And we read back what we wrote: same mesh.
        let back = registry.read(path, None).expect("read back");
        assert_eq!(gmsh_view(&back), gmsh_view(mesh), "{}", path.display());
        assert_eq!(back.cell_sets(), mesh.cell_sets(), "{}", path.display());
    }
    eprintln!(
        "{} gmsh files, {} written by us, agree with gmsh",
        generated.len(),
        ours.len()
    );
}

#[test]
fn gmsh_detection_tells_msh_by_content() {
    let dir = tempfile::tempdir().expect("tempdir");
    let p = dir.path().join("x.msh");
    std::fs::write(
        &p,
        "$MeshFormat\n4.1 0 8\n$EndMeshFormat\n$Nodes\n1 1 1 1\n0 1 0 1\n1\n0 0 0\n$EndNodes\n\
         $Elements\n0 0 0 0\n$EndElements\n",
    )
    .expect("write");
    let m = Registry::default().read(Path::new(&p), None).expect("read");
    assert_eq!(m.points(), &[[0.0, 0.0, 0.0]]);
    // Without its $Elements section the file was cut short (issue 16).
    let text = std::fs::read_to_string(&p).expect("read back");
    std::fs::write(&p, &text[..text.find("$Elements").expect("elements")]).expect("cut");
    let e = Registry::default()
        .read(Path::new(&p), None)
        .expect_err("cut short");
    assert!(e.to_string().contains("no $Elements section"), "{e}");
}

/// Issue 17: the 18-node prism Gmsh writes reads as VTK's bi-quadratic wedge (type
/// 32), which VTK measures with a positive volume once we write it to VTU.
#[test]
fn gmsh_18_node_prisms_are_vtk_biquadratic_wedges() {
    let Some(python) = oracle_python() else {
        return;
    };
    let dir = tempfile::tempdir().expect("tempdir");
    let generated = oracle(&python, "gmsh-msh", &[dir.path().join("gmsh")]);
    let src = generated
        .as_array()
        .expect("paths")
        .iter()
        .filter_map(Value::as_str)
        .find(|p| p.ends_with("wedge2_v4.1_ascii.msh"))
        .map(PathBuf::from)
        .expect("the second-order wedge");
    let registry = Registry::default();
    let mesh = registry.read(&src, None).expect("read");
    let wedges = mesh.cell_counts()[&meshmorph_core::CellType::Wedge18];
    assert!(wedges > 10, "{wedges} wedges");
    let vtu = dir.path().join("wedge18.vtu");
    registry
        .write(&mesh, &vtu, None, &WriteOptions::new())
        .expect("vtu");
    let pv = oracle(&python, "pyvista", std::slice::from_ref(&vtu));
    let v = entry(&pv, &vtu);
    let types = ints(&v["types"]);
    let volumes = floats(&v["volumes"]);
    let mut seen = 0;
    for (t, vol) in types.iter().zip(&volumes) {
        if *t == 32 {
            seen += 1;
            assert!(*vol > 0.0, "VTK measures a wedge at {vol}");
        }
    }
    assert_eq!(seen, wedges);
}

/// Issue 17: a 14-node pyramid (Gmsh type 14, as Gmsh reads `fixtures/pyramid14.msh`)
/// reads as VTK's 13-node pyramid, each edge node the midpoint of VTK's edge
/// (0 1), (1 2), (2 3), (3 0), then (0 4) ... (3 4); the base's centre stays a point.
#[test]
fn gmsh_14_node_pyramids_read_as_13_node_pyramids() {
    let path = root().join("fixtures/pyramid14.msh");
    let mesh = Registry::default().read(&path, None).expect("read");
    assert_eq!(mesh.points().len(), 14);
    let b = &mesh.cells()[0];
    assert_eq!(b.cell_type(), meshmorph_core::CellType::Pyramid13);
    let c = b.cell(0);
    let edges = [
        [0, 1],
        [1, 2],
        [2, 3],
        [3, 0],
        [0, 4],
        [1, 4],
        [2, 4],
        [3, 4],
    ];
    for (k, [a, e]) in edges.iter().enumerate() {
        let (p, q, m) = (
            mesh.points()[c[*a]],
            mesh.points()[c[*e]],
            mesh.points()[c[5 + k]],
        );
        for d in 0..3 {
            assert!(
                (m[d] - (p[d] + q[d]) / 2.0).abs() < 1e-12,
                "edge node {}",
                5 + k
            );
        }
    }
    if let Some(python) = oracle_python() {
        let g = oracle(&python, "gmsh", std::slice::from_ref(&path));
        let element = ints(&entry(&g, &path)["elements"]["1"]);
        assert_eq!(element.len(), 15, "Gmsh's type and 14 nodes");
        assert_eq!(element[0], 14);
    }
}

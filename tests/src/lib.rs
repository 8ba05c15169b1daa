//! Helpers shared by the workspace tests: sample meshes of every cell type, the
//! oracle runner (independent Python readers, see `scripts/oracle.py`), and mesh
//! comparisons.

use std::path::{Path, PathBuf};
use std::process::Command;

use meshmorph_core::{CellBlock, CellType, Field, Mesh, MeshParts, PolyhedronFaces};
use serde_json::Value;

/// The workspace root.
pub fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .map(Path::to_path_buf)
        .unwrap_or_default()
}

/// `../shared/corpus`, when this checkout has one beside it.
pub fn corpus() -> Option<PathBuf> {
    let c = root().join("../shared/corpus");
    if c.is_dir() {
        Some(c)
    } else {
        eprintln!("skipped: ../shared/corpus is not present beside this checkout");
        None
    }
}

/// The oracle interpreter: `MESHMORPH_ORACLE_PYTHON` (set by scripts/test.sh), or
/// the repository's `.venv`. When neither exists the oracle tests skip, saying so;
/// under scripts/test.sh (and so in CI) they always run.
pub fn oracle_python() -> Option<PathBuf> {
    if let Ok(p) = std::env::var("MESHMORPH_ORACLE_PYTHON") {
        return Some(PathBuf::from(p));
    }
    let venv = root().join(".venv/bin/python");
    if venv.exists() {
        return Some(venv);
    }
    eprintln!("skipped: no oracle Python (run scripts/test.sh, which builds .venv)");
    None
}

/// Run `scripts/oracle.py CMD ARGS...` and parse its JSON.
pub fn oracle(python: &Path, cmd: &str, args: &[PathBuf]) -> Value {
    let out = Command::new(python)
        .arg(root().join("scripts/oracle.py"))
        .arg(cmd)
        .args(args)
        .output()
        .expect("run the oracle");
    assert!(
        out.status.success(),
        "oracle {cmd} failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("oracle JSON")
}

/// The oracle's answer for one file; fails the test if the oracle could not read it.
pub fn entry<'a>(all: &'a Value, path: &Path) -> &'a Value {
    let v = &all[path.to_string_lossy().as_ref()];
    assert!(v.is_object(), "oracle gave nothing for {}", path.display());
    if let Some(e) = v.get("error") {
        panic!("the oracle could not read {}: {e}", path.display());
    }
    v
}

pub fn floats(v: &Value) -> Vec<f64> {
    v.as_array()
        .expect("array")
        .iter()
        .map(|x| x.as_f64().expect("number"))
        .collect()
}

pub fn ints(v: &Value) -> Vec<i64> {
    v.as_array()
        .expect("array")
        .iter()
        .map(|x| x.as_i64().expect("integer"))
        .collect()
}

/// Every coordinate equal to `rel` relative to the mesh size.
pub fn assert_points_close(what: &str, ours: &[[f64; 3]], theirs: &[f64], rel: f64) {
    assert_eq!(ours.len() * 3, theirs.len(), "{what}: point count");
    let scale = ours
        .iter()
        .flatten()
        .fold(0.0f64, |m, x| m.max(x.abs()))
        .max(1e-300);
    for (i, (p, q)) in ours.iter().zip(theirs.chunks_exact(3)).enumerate() {
        for k in 0..3 {
            assert!(
                (p[k] - q[k]).abs() <= rel * scale,
                "{what}: point {i} coordinate {k}: ours {} theirs {}",
                p[k],
                q[k]
            );
        }
    }
}

/// Compare a mesh with pyvista's reading of a file: points, VTK types, connectivity.
pub fn assert_matches_pyvista(what: &str, mesh: &Mesh, pv: &Value, rel: f64) {
    assert_points_close(what, mesh.points(), &floats(&pv["points"]), rel);
    let mut types = Vec::new();
    let mut cells: Vec<Vec<i64>> = Vec::new();
    for b in mesh.cells() {
        for c in b.iter() {
            types.push(b.cell_type().vtk_id() as i64);
            cells.push(c.iter().map(|&p| p as i64).collect());
        }
    }
    assert_eq!(ints(&pv["types"]), types, "{what}: cell types");
    let conn = ints(&pv["connectivity"]);
    let offsets = ints(&pv["offsets"]);
    assert_eq!(offsets.len(), cells.len() + 1, "{what}: cell count");
    for (i, ours) in cells.iter().enumerate() {
        let mut theirs = conn[offsets[i] as usize..offsets[i + 1] as usize].to_vec();
        let mut ours = ours.clone();
        // A polyhedron's point list is derived from its faces, in no fixed order
        // (VTK's legacy reader sorts it): compare as sets.
        if types[i] == CellType::Polyhedron.vtk_id() as i64 {
            theirs.sort_unstable();
            ours.sort_unstable();
        }
        assert_eq!(theirs, ours, "{what}: cell {i} (VTK type {})", types[i]);
    }
}

/// Which reader of meshio's produced its answer: its VTK readers permute linear
/// wedges ([0, 2, 1, 3, 5, 4]) into what they take for gmsh's order, its Nastran
/// reader does not. (VTK 9.7's own reference wedge, `vtkWedge::GetParametricCoords`,
/// has the same order as gmsh and Nastran; meshio's permutation predates that.)
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MeshioSource {
    Vtk,
    Nastran,
    /// meshio keeps Gmsh's wedge order, which is ours.
    Gmsh,
}

/// Compare with meshio's reading: points, and blocks by type (consecutive blocks of
/// one type merged, since meshio and meshmorph split runs differently).
pub fn assert_matches_meshio(what: &str, mesh: &Mesh, mi: &Value, rel: f64, source: MeshioSource) {
    assert_points_close(what, mesh.points(), &floats(&mi["points"]), rel);
    let mut ours: Vec<(String, usize, Vec<i64>)> = Vec::new();
    for b in mesh.cells() {
        let name = b.cell_type().name().to_string();
        let data: Vec<i64> = if b.cell_type() == CellType::Wedge && source == MeshioSource::Vtk {
            b.iter()
                .flat_map(|c| [0, 2, 1, 3, 5, 4].map(|k| c[k] as i64))
                .collect()
        } else {
            b.connectivity().iter().map(|&p| p as i64).collect()
        };
        match ours.last_mut() {
            Some(last) if last.0 == name => {
                last.1 += b.len();
                last.2.extend(data);
            }
            _ => ours.push((name, b.len(), data)),
        }
    }
    let mut theirs: Vec<(String, usize, Vec<i64>)> = Vec::new();
    for b in mi["blocks"].as_array().expect("blocks") {
        let name = b["type"].as_str().expect("type").to_string();
        let name = if name.starts_with("polyhedron") {
            "polyhedron".to_string()
        } else {
            name
        };
        let n = b["n"].as_u64().expect("n") as usize;
        let data = ints(&b["data"]);
        match theirs.last_mut() {
            Some(last) if last.0 == name => {
                last.1 += n;
                last.2.extend(data);
            }
            _ => theirs.push((name, n, data)),
        }
    }
    assert_eq!(
        ours.len(),
        theirs.len(),
        "{what}: blocks {:?} vs {:?}",
        ours.iter().map(|b| (&b.0, b.1)).collect::<Vec<_>>(),
        theirs.iter().map(|b| (&b.0, b.1)).collect::<Vec<_>>()
    );
    for (o, t) in ours.iter().zip(&theirs) {
        assert_eq!((&o.0, o.1), (&t.0, t.1), "{what}: block type and count");
        if o.0 != "polygon" && o.0 != "polyhedron" {
            assert_eq!(o.2, t.2, "{what}: {} connectivity", o.0);
        }
    }
}

fn grid_points(nx: usize, ny: usize, nz: usize) -> Vec<[f64; 3]> {
    let mut pts = Vec::new();
    for k in 0..nz {
        for j in 0..ny {
            for i in 0..nx {
                // Irrational-looking offsets so that binary round trips are tested on
                // values that need all 17 digits.
                pts.push([
                    i as f64 * 0.5 + (j as f64 * 0.1).sin() * 0.01,
                    j as f64 * 0.5 + (k as f64 * 0.3).cos() * 0.01,
                    k as f64 * 0.5 + 1.0 / 3.0 * (i as f64 * 0.01),
                ]);
            }
        }
    }
    pts
}

/// One cell of `cell_type` on the first nodes of a small point cloud, repeated
/// twice, with ids, a point field and a cell field.
fn single_type(cell_type: CellType) -> Mesh {
    let points = grid_points(4, 4, 3);
    let block = match cell_type {
        // Five and six sides: a 4-sided polygon reads back from .vtp as a quad.
        CellType::Polygon => {
            CellBlock::polygons(vec![0, 1, 5, 6, 2, 1, 2, 3, 7, 6, 5], vec![0, 5, 11])
        }
        CellType::Polyhedron => {
            // A cube (0,1,5,4 / 16,17,21,20) given by its six faces, and a pyramid.
            let faces = vec![
                vec![0, 4, 5, 1],
                vec![16, 17, 21, 20],
                vec![0, 1, 17, 16],
                vec![1, 5, 21, 17],
                vec![5, 4, 20, 21],
                vec![4, 0, 16, 20],
                vec![2, 3, 7, 6],
                vec![2, 3, 22],
                vec![3, 7, 22],
                vec![7, 6, 22],
                vec![6, 2, 22],
            ];
            let mut f = PolyhedronFaces {
                face_offsets: vec![0],
                cell_face_offsets: vec![0, 6, 11],
                ..PolyhedronFaces::default()
            };
            for face in faces {
                f.face_connectivity.extend(face);
                f.face_offsets.push(f.face_connectivity.len());
            }
            CellBlock::polyhedra(f)
        }
        t => {
            let n = t.node_count().expect("fixed size");
            let conn: Vec<usize> = (0..n).chain((0..n).map(|i| i + 2)).collect();
            CellBlock::new(t, conn)
        }
    }
    .expect("sample block")
    .with_ids(vec![7, 42])
    .expect("ids");
    let npoints = points.len();
    Mesh::try_new(MeshParts {
        point_ids: Some((0..npoints as u64).map(|i| 100 + 3 * i).collect()),
        point_data: vec![Field::f64(
            "temperature",
            1,
            (0..npoints).map(|i| i as f64 * 0.25 - 1.0 / 7.0).collect(),
        )],
        cell_data: vec![
            Field::i64("property_id", 1, vec![3, 4]),
            Field::f64("velocity", 3, vec![1.0, 2.0, 3.0, -1.0 / 3.0, 0.5, 1e-300]),
        ],
        points,
        cells: vec![block],
        ..MeshParts::default()
    })
    .expect("sample mesh")
}

/// meshio's sample set in spirit: one mesh per cell type, and a mixed one.
pub fn sample_meshes() -> Vec<(String, Mesh)> {
    let mut out: Vec<(String, Mesh)> = CellType::ALL
        .iter()
        .map(|&t| (t.name().to_string(), single_type(t)))
        .collect();
    let points = grid_points(3, 3, 2);
    let mixed = Mesh::try_new(MeshParts {
        points,
        point_ids: Some((1..=18).collect()),
        cells: vec![
            CellBlock::new(CellType::Hexahedron, vec![0, 1, 4, 3, 9, 10, 13, 12])
                .expect("hex")
                .with_ids(vec![1])
                .expect("ids"),
            CellBlock::new(CellType::Wedge, vec![1, 2, 4, 10, 11, 13])
                .expect("wedge")
                .with_ids(vec![2])
                .expect("ids"),
            CellBlock::new(CellType::Tetra, vec![4, 5, 7, 13])
                .expect("tet")
                .with_ids(vec![3])
                .expect("ids"),
            CellBlock::new(CellType::Quad, vec![9, 10, 13, 12, 10, 11, 14, 13])
                .expect("quad")
                .with_ids(vec![10, 11])
                .expect("ids"),
            CellBlock::new(CellType::Triangle, vec![12, 13, 16])
                .expect("tri")
                .with_ids(vec![12])
                .expect("ids"),
            CellBlock::new(CellType::Line, vec![0, 1, 1, 2])
                .expect("line")
                .with_ids(vec![20, 21])
                .expect("ids"),
        ],
        cell_data: vec![Field::i64("property_id", 1, vec![1, 1, 1, 2, 2, 2, 3, 3])],
        ..MeshParts::default()
    })
    .expect("mixed");
    out.push(("mixed".into(), mixed));
    out
}

/// `n`^3 hexahedra on an irregularly spaced grid (reals that need several digits),
/// with node ids, element ids and a property id per cell.
pub fn hex_block(n: usize) -> Mesh {
    let m = n + 1;
    let mut points = Vec::with_capacity(m * m * m);
    for k in 0..m {
        for j in 0..m {
            for i in 0..m {
                points.push([
                    i as f64 * 0.01 + 0.003 * (j as f64 * 0.7).sin(),
                    j as f64 * 0.01 + 0.002 * (k as f64 * 0.3).cos(),
                    k as f64 * 0.01 + 0.001 * (i as f64 * 1.1).sin(),
                ]);
            }
        }
    }
    let mut conn = Vec::with_capacity(n * n * n * 8);
    for k in 0..n {
        for j in 0..n {
            for i in 0..n {
                let b = k * m * m + j * m + i;
                conn.extend([
                    b,
                    b + 1,
                    b + 1 + m,
                    b + m,
                    b + m * m,
                    b + m * m + 1,
                    b + m * m + 1 + m,
                    b + m * m + m,
                ]);
            }
        }
    }
    let cells = n * n * n;
    Mesh::try_new(MeshParts {
        point_ids: Some((1..=points.len() as u64).collect()),
        points,
        cells: vec![CellBlock::new(CellType::Hexahedron, conn)
            .and_then(|b| b.with_ids((1..=cells as u64).collect()))
            .expect("hexes")],
        cell_data: vec![Field::i64("property_id", 1, vec![1; cells])],
        ..MeshParts::default()
    })
    .expect("mesh")
}

/// `hex_block(3)` with its middle hex split into six pyramids around its centre:
/// conforming, since each pyramid's base is one of the hex's faces.
pub fn hexes_and_pyramids() -> Mesh {
    let block = hex_block(3);
    let hexes = &block.cells()[0];
    let middle = 13;
    let corners = hexes.cell(middle).to_vec();
    let mut points = block.points().to_vec();
    let centre = [0, 1, 2].map(|k| corners.iter().map(|&p| points[p][k]).sum::<f64>() / 8.0);
    points.push(centre);
    let apex = points.len() - 1;
    let hex_conn: Vec<usize> = hexes
        .iter()
        .enumerate()
        .filter(|(i, _)| *i != middle)
        .flat_map(|(_, c)| c.to_vec())
        .collect();
    let mut pyramids = Vec::new();
    for face in meshmorph_core::surface::outward_faces(CellType::Hexahedron) {
        // The base's normal must point at the apex: the outward face reversed.
        pyramids.extend(face.iter().rev().map(|&k| corners[k]));
        pyramids.push(apex);
    }
    Mesh::try_new(MeshParts {
        points,
        cells: vec![
            CellBlock::new(CellType::Hexahedron, hex_conn).expect("hexes"),
            CellBlock::new(CellType::Pyramid, pyramids).expect("pyramids"),
        ],
        ..MeshParts::default()
    })
    .expect("mesh")
}

/// A small deterministic generator (no dependency, same numbers everywhere).
pub struct Lcg(pub u64);

impl Lcg {
    pub fn uniform(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((self.0 >> 11) as f64) / ((1u64 << 53) as f64)
    }
    pub fn point(&mut self, dim: usize) -> [f64; 3] {
        let mut p = [self.uniform(), self.uniform(), self.uniform()];
        if dim == 2 {
            p[2] = 0.0;
        }
        p
    }
}

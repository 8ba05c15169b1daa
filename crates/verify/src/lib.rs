//! # meshmorph-verify
//!
//! A mesh file read twice, by meshmorph and by an independent reader in a child
//! process (VTK's own readers through pyvista, plain VTK or ParaView's pvpython,
//! or meshio), and the two readings
//! compared: points and their coordinates, the bounds, cells by type and connectivity (cell by
//! cell for VTK, which keeps the file's order; as multisets for meshio, which groups
//! cells by type), every array meshmorph reads (ids included) by name and value, and
//! for every linear 3D cell whether VTK's volume and meshmorph agree on its sign.
//! The first differences are named.
//!
//! The reference loader is a small Python program (`reference.py`, in the binary)
//! run as `python - KIND PATH`; it prints JSON. Which Python: the one given, else
//! `MESHMORPH_PYTHON`, else `python3` on PATH; ParaView's loader runs in `pvpython`
//! (`MESHMORPH_PVPYTHON`, else on PATH).

use std::collections::BTreeMap;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

use meshmorph_core::{CellType, Mesh};
use serde::{Deserialize, Serialize};

const LOADER: &str = include_str!("reference.py");

/// The independent readers.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Reference {
    /// pyvista: VTK's readers, as pyvista picks them.
    Pyvista,
    /// VTK's readers, called directly (a Python with `vtk` and no pyvista).
    Vtk,
    /// ParaView's readers, in its `pvpython`.
    Paraview,
    Meshio,
}

/// Each reader: its name, and the command that installs it. One table; the names
/// `--reference` takes and the install hints both come from it.
const READERS: &[(Reference, &str, &str)] = &[
    (
        Reference::Pyvista,
        "pyvista",
        "python3 -m pip install pyvista",
    ),
    (Reference::Vtk, "vtk", "python3 -m pip install vtk"),
    (
        Reference::Paraview,
        "paraview",
        "apt-get install paraview python3-paraview (for pvpython)",
    ),
    (Reference::Meshio, "meshio", "python3 -m pip install meshio"),
];

impl Reference {
    fn row(self) -> &'static (Reference, &'static str, &'static str) {
        READERS.iter().find(|r| r.0 == self).unwrap_or(&READERS[0])
    }

    pub fn name(self) -> &'static str {
        self.row().1
    }

    /// Every reader's name, for `--reference`.
    pub fn names() -> impl Iterator<Item = &'static str> {
        READERS.iter().map(|r| r.1)
    }

    pub fn from_name(name: &str) -> Option<Reference> {
        READERS.iter().find(|r| r.1 == name).map(|r| r.0)
    }

    /// Whether the reader keeps the file's cells in order and reads every array
    /// (VTK's readers do; meshio groups cells by type and skips some arrays).
    pub fn is_vtk(self) -> bool {
        self != Reference::Meshio
    }

    /// The readers to try for a file, best first: VTK's own for the formats VTK
    /// reads (through pyvista, plain VTK, then ParaView), meshio for the others.
    pub fn for_path(path: &Path) -> &'static [Reference] {
        let ext = path
            .extension()
            .and_then(|e| e.to_str())
            .unwrap_or("")
            .to_ascii_lowercase();
        match ext.as_str() {
            "vtu" | "vtk" | "vtp" | "vts" | "vtr" | "vti" | "stl" | "obj" => &[
                Reference::Pyvista,
                Reference::Vtk,
                Reference::Paraview,
                Reference::Meshio,
            ],
            _ => &[Reference::Meshio],
        }
    }

    /// The readers `--reference NAME` asks for: the one named, or for `auto` those
    /// of [`Reference::for_path`].
    pub fn candidates(name: &str, path: &Path) -> Vec<Reference> {
        match Reference::from_name(name) {
            Some(r) => vec![r],
            None => Reference::for_path(path).to_vec(),
        }
    }

    /// The command that installs this reader.
    pub fn install(self) -> String {
        self.row().2.to_string()
    }

    /// The program that runs this reader's loader: ParaView's `pvpython`
    /// (`MESHMORPH_PVPYTHON`, else on PATH), else [`python`]`(explicit)`.
    pub fn interpreter(self, explicit: Option<&Path>) -> Option<PathBuf> {
        match self {
            Reference::Paraview => std::env::var_os("MESHMORPH_PVPYTHON")
                .map(PathBuf::from)
                .or_else(|| on_path("pvpython")),
            _ => python(explicit),
        }
    }
}

fn on_path(program: &str) -> Option<PathBuf> {
    let path = std::env::var_os("PATH")?;
    std::env::split_paths(&path)
        .map(|d| d.join(program))
        .find(|p| p.is_file())
}

/// What the reference reader read.
#[derive(Debug, Clone, Deserialize)]
pub struct Loaded {
    pub reader: String,
    pub points: Vec<f64>,
    pub types: Vec<u8>,
    pub offsets: Vec<usize>,
    pub connectivity: Vec<usize>,
    pub volumes: Option<Vec<f64>>,
    pub arrays: BTreeMap<String, Vec<f64>>,
}

#[derive(Debug, thiserror::Error)]
pub enum VerifyError {
    #[error(
        "no Python found (give one, or set MESHMORPH_PYTHON); install a reader with: {install}"
    )]
    NoPython { install: String },
    #[error("no pvpython found (set MESHMORPH_PVPYTHON, or put it on PATH); install ParaView with: {install}")]
    NoPvpython { install: String },
    #[error("{reference} is not installed in {python}: {message}; install it with: {install}")]
    Missing {
        reference: &'static str,
        python: String,
        message: String,
        install: String,
    },
    #[error("{path}: {reference} cannot read it: {message}")]
    Unreadable {
        path: String,
        reference: &'static str,
        message: String,
    },
    #[error("{python}: {message}")]
    Child { python: String, message: String },
}

/// The Python to run: `explicit`, else `MESHMORPH_PYTHON`, else `python3` on PATH.
pub fn python(explicit: Option<&Path>) -> Option<PathBuf> {
    if let Some(p) = explicit {
        return Some(p.to_path_buf());
    }
    if let Some(p) = std::env::var_os("MESHMORPH_PYTHON") {
        return Some(PathBuf::from(p));
    }
    on_path("python3")
}

/// Read `path` with `reference` in `python`.
pub fn load(python: &Path, reference: Reference, path: &Path) -> Result<Loaded, VerifyError> {
    let child_error = |message: String| VerifyError::Child {
        python: python.display().to_string(),
        message,
    };
    let mut child = Command::new(python)
        .arg("-")
        .arg(reference.name())
        .arg(path)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .map_err(|e| child_error(e.to_string()))?;
    if let Some(mut stdin) = child.stdin.take() {
        stdin
            .write_all(LOADER.as_bytes())
            .map_err(|e| child_error(e.to_string()))?;
    }
    let out = child
        .wait_with_output()
        .map_err(|e| child_error(e.to_string()))?;
    let text = String::from_utf8_lossy(&out.stdout);
    let value: serde_json::Value = serde_json::from_str(text.trim()).map_err(|_| {
        let stderr = String::from_utf8_lossy(&out.stderr);
        child_error(format!(
            "the reference loader failed: {}",
            stderr.lines().last().unwrap_or("no output")
        ))
    })?;
    if let Some(m) = value.get("missing").and_then(|m| m.as_str()) {
        return Err(VerifyError::Missing {
            reference: reference.name(),
            python: python.display().to_string(),
            message: m.to_string(),
            install: reference.install(),
        });
    }
    if let Some(m) = value.get("error").and_then(|m| m.as_str()) {
        return Err(VerifyError::Unreadable {
            path: path.display().to_string(),
            reference: reference.name(),
            message: m.to_string(),
        });
    }
    serde_json::from_value(value).map_err(|e| child_error(e.to_string()))
}

/// How two readings of a file compare.
#[derive(Debug, Clone, Serialize)]
pub struct Comparison {
    pub reference: &'static str,
    pub reader: String,
    pub points: usize,
    pub cells: usize,
    pub arrays: usize,
    /// The first differences, each a sentence (empty: the readings agree).
    pub differences: Vec<String>,
}

/// The most differences of one kind named.
const FIRST: usize = 5;

/// Compare meshmorph's reading with the reference's.
pub fn compare(ours: &Mesh, theirs: &Loaded, reference: Reference) -> Comparison {
    let mut d = Vec::new();
    let n = ours.points().len();
    if theirs.points.len() != 3 * n {
        d.push(format!(
            "{} points, {} reads {}",
            n,
            reference.name(),
            theirs.points.len() / 3
        ));
    } else {
        let scale = ours.bounds().map_or(1.0, |b| {
            (0..3)
                .map(|k| b[1][k] - b[0][k])
                .fold(f64::MIN_POSITIVE, f64::max)
        });
        let far: Vec<usize> = (0..n)
            .filter(|&i| {
                (0..3)
                    .any(|k| (ours.points()[i][k] - theirs.points[3 * i + k]).abs() > 1e-9 * scale)
            })
            .take(FIRST)
            .collect();
        for i in far {
            d.push(format!(
                "point {i} is {:?}, {} reads {:?}",
                ours.points()[i],
                reference.name(),
                &theirs.points[3 * i..3 * i + 3]
            ));
        }
    }
    compare_bounds(ours, theirs, reference, &mut d);
    compare_cells(ours, theirs, reference, &mut d);
    let arrays = compare_arrays(ours, theirs, reference, &mut d);
    if let Some(volumes) = &theirs.volumes {
        compare_volumes(ours, volumes, &mut d);
    }
    Comparison {
        reference: reference.name(),
        reader: theirs.reader.clone(),
        points: n,
        cells: ours.cell_count(),
        arrays,
        differences: d,
    }
}

/// The bounding boxes, which say how far apart two readings are even when their
/// point counts differ (and the points cannot be compared one by one).
fn compare_bounds(ours: &Mesh, theirs: &Loaded, reference: Reference, d: &mut Vec<String>) {
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for p in theirs.points.chunks_exact(3) {
        for k in 0..3 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    let Some([a, b]) = ours.bounds() else {
        return;
    };
    let scale = (0..3)
        .map(|k| b[k] - a[k])
        .fold(f64::MIN_POSITIVE, f64::max);
    let off =
        (0..3).any(|k| (a[k] - lo[k]).abs() > 1e-9 * scale || (b[k] - hi[k]).abs() > 1e-9 * scale);
    if off {
        d.push(format!(
            "bounds {a:?} .. {b:?}, {} reads {lo:?} .. {hi:?}",
            reference.name()
        ));
    }
}

fn our_cells(ours: &Mesh) -> Vec<(u8, &[usize])> {
    ours.cells()
        .iter()
        .flat_map(|b| b.iter().map(move |c| (b.cell_type().vtk_id(), c)))
        .collect()
}

fn compare_cells(ours: &Mesh, theirs: &Loaded, reference: Reference, d: &mut Vec<String>) {
    let mine = our_cells(ours);
    let count = theirs.types.len();
    if mine.len() != count || theirs.offsets.len() != count + 1 {
        d.push(format!(
            "{} cells, {} reads {count}",
            mine.len(),
            reference.name()
        ));
        return;
    }
    let cell = |i: usize| -> &[usize] {
        theirs
            .connectivity
            .get(theirs.offsets[i]..theirs.offsets[i + 1])
            .unwrap_or(&[])
    };
    match reference {
        // VTK keeps the file's cell order: cell by cell.
        r if r.is_vtk() => {
            let wrong = (0..count)
                .filter(|&i| mine[i].0 != theirs.types[i] || mine[i].1 != cell(i))
                .take(FIRST);
            for i in wrong {
                d.push(format!(
                    "cell {i} is VTK type {} {:?}, {} reads type {} {:?}",
                    mine[i].0,
                    mine[i].1,
                    reference.name(),
                    theirs.types[i],
                    cell(i)
                ));
            }
        }
        // meshio groups cells by type, and orders some nodes its own way: the same
        // cells, each as its set of nodes.
        _ => {
            let key = |t: u8, c: &[usize]| {
                let mut c = c.to_vec();
                c.sort_unstable();
                (t, c)
            };
            let mut a: Vec<(u8, Vec<usize>)> = mine.iter().map(|&(t, c)| key(t, c)).collect();
            let mut b: Vec<(u8, Vec<usize>)> =
                (0..count).map(|i| key(theirs.types[i], cell(i))).collect();
            a.sort();
            b.sort();
            if let Some((x, y)) = a.iter().zip(&b).find(|(x, y)| x != y) {
                d.push(format!(
                    "the cells differ: VTK type {} on nodes {:?} here, type {} on {:?} in {}'s reading",
                    x.0,
                    x.1,
                    y.0,
                    y.1,
                    reference.name()
                ));
            }
        }
    }
}

/// Every array meshmorph reads, ids included, against the reference's of that name.
fn compare_arrays(
    ours: &Mesh,
    theirs: &Loaded,
    reference: Reference,
    d: &mut Vec<String>,
) -> usize {
    let mut mine: Vec<(String, Vec<f64>)> = Vec::new();
    if let Some(ids) = ours.point_ids() {
        mine.push((
            format!("point:{}", meshmorph_core::names::NODE_ID),
            ids.iter().map(|&i| i as f64).collect(),
        ));
    }
    if let Some(ids) = ours.element_ids() {
        mine.push((
            format!("cell:{}", meshmorph_core::names::ELEMENT_ID),
            ids.iter().map(|&i| i as f64).collect(),
        ));
    }
    for (where_, fields) in [("point", ours.point_data()), ("cell", ours.cell_data())] {
        for f in fields {
            let n = f.values.len();
            mine.push((
                format!("{where_}:{}", f.name),
                (0..n).map(|i| f.values.get_f64(i)).collect(),
            ));
        }
    }
    for (name, values) in &mine {
        // A format without arrays (STL, OBJ) has none to compare for meshio.
        let Some(other) = theirs.arrays.get(name) else {
            if reference.is_vtk() {
                d.push(format!(
                    "array {name} is not in {}'s reading",
                    reference.name()
                ));
            }
            continue;
        };
        if other.len() != values.len() {
            d.push(format!(
                "array {name} has {} values, {} reads {}",
                values.len(),
                reference.name(),
                other.len()
            ));
        } else if let Some(i) = (0..values.len()).find(|&i| {
            let (x, y) = (values[i], other[i]);
            !(x == y || (x - y).abs() <= 1e-12 * x.abs().max(y.abs()) || (x.is_nan() && y.is_nan()))
        }) {
            d.push(format!(
                "array {name} value {i} is {}, {} reads {}",
                values[i],
                reference.name(),
                other[i]
            ));
        }
    }
    mine.len()
}

/// Each linear 3D cell: VTK's volume positive exactly when meshmorph finds it not
/// inverted.
fn compare_volumes(ours: &Mesh, volumes: &[f64], d: &mut Vec<String>) {
    if volumes.len() != ours.cell_count() {
        return;
    }
    let inverted = meshmorph_quality::inverted_cells(ours);
    let types: Vec<CellType> = ours
        .cells()
        .iter()
        .flat_map(|b| std::iter::repeat_n(b.cell_type(), b.len()))
        .collect();
    let disagree = (0..volumes.len())
        .filter(|&i| {
            matches!(
                types[i],
                CellType::Tetra | CellType::Pyramid | CellType::Wedge | CellType::Hexahedron
            ) && (volumes[i] > 0.0) == inverted[i]
        })
        .take(FIRST);
    for i in disagree {
        d.push(format!(
            "cell {i}: VTK measures its volume {:e}, meshmorph finds it {}",
            volumes[i],
            if inverted[i] {
                "inverted"
            } else {
                "not inverted"
            }
        ));
    }
}

/// How an output compares with the input it was made from (`--against`).
#[derive(Debug, Clone, Serialize)]
pub struct Against {
    /// The largest distance a point moved.
    pub max_move: f64,
    pub min_scaled_jacobian_before: Option<f64>,
    pub min_scaled_jacobian_after: Option<f64>,
    pub inverted_before: usize,
    pub inverted_after: usize,
    /// What differs besides the points' positions (ids, cells).
    pub differences: Vec<String>,
}

/// Compare an output with its input: the same point and element ids and the same
/// cells node for node (a morph or a conversion moves points only), and what the
/// change did to the points and the cells' quality.
pub fn against(output: &Mesh, input: &Mesh) -> Against {
    let mut d = Vec::new();
    let (a, b) = (output.points(), input.points());
    if a.len() != b.len() {
        d.push(format!("{} points, the input has {}", a.len(), b.len()));
    }
    let max_move = a
        .iter()
        .zip(b)
        .map(|(p, q)| (0..3).map(|k| (p[k] - q[k]).powi(2)).sum::<f64>().sqrt())
        .fold(0.0, f64::max);
    if output.point_ids() != input.point_ids() {
        d.push("the point ids differ from the input's".into());
    }
    if output.element_ids() != input.element_ids() {
        d.push("the element ids differ from the input's".into());
    }
    let (mine, theirs) = (our_cells(output), our_cells(input));
    if mine.len() != theirs.len() {
        d.push(format!(
            "{} cells, the input has {}",
            mine.len(),
            theirs.len()
        ));
    } else {
        let wrong = (0..mine.len())
            .filter(|&i| mine[i] != theirs[i])
            .take(FIRST);
        for i in wrong {
            d.push(format!(
                "cell {i} is VTK type {} {:?}, in the input type {} {:?}",
                mine[i].0, mine[i].1, theirs[i].0, theirs[i].1
            ));
        }
    }
    let (before, after) = (
        meshmorph_quality::summary(input),
        meshmorph_quality::summary(output),
    );
    Against {
        max_move,
        min_scaled_jacobian_before: before.min_scaled_jacobian,
        min_scaled_jacobian_after: after.min_scaled_jacobian,
        inverted_before: before.inverted,
        inverted_after: after.inverted,
        differences: d,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use meshmorph_core::{CellBlock, MeshParts};

    fn triangle() -> Mesh {
        Mesh::try_new(MeshParts {
            points: vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 2.0, 0.0]],
            cells: vec![CellBlock::new(CellType::Triangle, vec![0, 1, 2]).expect("cells")],
            ..MeshParts::default()
        })
        .expect("mesh")
    }

    fn reading(points: Vec<f64>) -> Loaded {
        Loaded {
            reader: "test".into(),
            points,
            types: vec![5],
            offsets: vec![0, 3],
            connectivity: vec![0, 1, 2],
            volumes: None,
            arrays: BTreeMap::new(),
        }
    }

    #[test]
    fn the_same_reading_agrees() {
        let c = compare(
            &triangle(),
            &reading(vec![0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 2.0, 0.0]),
            Reference::Vtk,
        );
        assert!(c.differences.is_empty(), "{:?}", c.differences);
    }

    #[test]
    fn a_point_too_few_is_named_with_the_bounds() {
        let c = compare(
            &triangle(),
            &reading(vec![0.0, 0.0, 0.0, 1.0, 0.0, 0.0]),
            Reference::Vtk,
        );
        assert_eq!(c.differences[0], "3 points, vtk reads 2");
        assert!(
            c.differences[1].starts_with("bounds [0.0, 0.0, 0.0] .. [1.0, 2.0, 0.0], vtk reads"),
            "{:?}",
            c.differences
        );
    }

    #[test]
    fn reader_names_parse_back() {
        for n in Reference::names() {
            assert_eq!(Reference::from_name(n).map(Reference::name), Some(n));
        }
        assert_eq!(
            Reference::candidates("auto", Path::new("a.msh")),
            vec![Reference::Meshio]
        );
        assert_eq!(Reference::candidates("auto", Path::new("a.VTU")).len(), 4);
    }
}

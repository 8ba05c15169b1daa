//! The `meshmorph._meshmorph` extension: meshmorph's mesh model, readers, writers,
//! quality measures and morphs for Python, on numpy arrays. The Python package
//! (`python/meshmorph/__init__.py`) wraps it with the conversions to and from
//! meshio and pyvista.
//!
//! Work runs with the interpreter detached (other Python threads go on), a morph on a
//! thread of its own so that Ctrl-C returns at once (`interruptible`); errors are
//! exceptions of the package's own classes, a file's error with its path (and line
//! where the reader knows it).

use std::collections::HashMap;
use std::path::PathBuf;

use meshmorph_core::{CellBlock, CellType, Field, FieldValues, FormatOptions, MeshParts};
use meshmorph_morph::{BoundaryMotion, Choice, MethodOptions, Motion};
use numpy::{IntoPyArray, PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray2};
use pyo3::exceptions::PyException;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

pyo3::create_exception!(
    meshmorph,
    MeshmorphError,
    PyException,
    "Any meshmorph error."
);
pyo3::create_exception!(
    meshmorph,
    FormatError,
    MeshmorphError,
    "A file that cannot be read or written: `.path` and, where known, `.line`."
);
pyo3::create_exception!(
    meshmorph,
    MorphError,
    MeshmorphError,
    "A morph that cannot be done, or whose result cannot be right."
);
pyo3::create_exception!(
    meshmorph,
    OptionError,
    MeshmorphError,
    "An option with a value its method cannot take: `.option` names it."
);

/// A file error as `FormatError` with `.path` and `.line` set (None when unknown).
fn format_error(py: Python<'_>, e: &meshmorph_io::IoError) -> PyErr {
    use meshmorph_core::FormatError as F;
    let (path, line) = match e {
        meshmorph_io::IoError::Format(F::Parse { location, .. }) => (
            location.file.as_ref().map(|p| p.display().to_string()),
            location.line,
        ),
        meshmorph_io::IoError::Format(F::InvalidMesh { file: p, .. })
        | meshmorph_io::IoError::Format(F::Io { path: p, .. }) => {
            (p.as_ref().map(|p| p.display().to_string()), None)
        }
        meshmorph_io::IoError::Undetected { path } | meshmorph_io::IoError::NoMesh { path, .. } => {
            (Some(path.clone()), None)
        }
        _ => (None, None),
    };
    located(py, e.to_string(), path, line)
}

/// A `FormatError` with `message` and its `.path` and `.line` (None when unknown).
fn located(py: Python<'_>, message: String, path: Option<String>, line: Option<u64>) -> PyErr {
    let err = FormatError::new_err(message);
    let value = err.value(py);
    let _ = value.setattr("path", path);
    let _ = value.setattr("line", line);
    err
}

fn api_error(py: Python<'_>, e: meshmorph_api::ApiError) -> PyErr {
    use meshmorph_api::ApiError;
    match &e {
        ApiError::Io(io) => format_error(py, io),
        ApiError::Read { path, .. }
        | ApiError::Row { path, .. }
        | ApiError::InFile { path, .. } => {
            let line = match &e {
                ApiError::Row { source, .. } => Some(source.line),
                _ => None,
            };
            located(py, e.to_string(), Some(path.display().to_string()), line)
        }
        ApiError::Morph(m) => {
            let err = MorphError::new_err(e.to_string());
            let value = err.value(py);
            let kind = match m.kind {
                meshmorph_morph::ErrorKind::Input => "input",
                meshmorph_morph::ErrorKind::IllPosed => "ill_posed",
                meshmorph_morph::ErrorKind::Singular => "singular",
                meshmorph_morph::ErrorKind::Spec => "spec",
            };
            let _ = value.setattr("kind", kind);
            let _ = value.setattr("group", m.group);
            let _ = value.setattr("step", m.step);
            err
        }
        _ => MorphError::new_err(e.to_string()),
    }
}

/// Set when the caller stopped waiting (Ctrl-C): the work's next progress report
/// ends it ([`Cancel::check`]).
#[derive(Clone, Default)]
struct Cancel(std::sync::Arc<std::sync::atomic::AtomicBool>);

/// The unwind payload of a cancelled work: caught on the work's thread, never
/// seen.
struct Cancelled;

impl Cancel {
    /// Unwind out of the work when cancelled. `resume_unwind` runs no panic hook,
    /// so nothing is printed; the work's thread catches it and ends.
    fn check(&self) {
        if self.0.load(std::sync::atomic::Ordering::Relaxed) {
            std::panic::resume_unwind(Box::new(Cancelled));
        }
    }
}

/// Run `work` on a thread of its own while this one waits with the interpreter
/// detached, looking at Python's signals every 50 ms: Ctrl-C raises
/// `KeyboardInterrupt` at once, and the work stops at its next progress report
/// (a morph's next phase or increment: [`Cancel::check`] in its progress
/// callback); what it was computing then is dropped.
fn interruptible<T: Send + 'static>(
    py: Python<'_>,
    work: impl FnOnce(&Cancel) -> T + Send + 'static,
) -> PyResult<T> {
    use std::sync::mpsc::{channel, RecvTimeoutError};
    let (tx, rx) = channel();
    let cancel = Cancel::default();
    let theirs = cancel.clone();
    std::thread::Builder::new()
        .name("meshmorph-work".into())
        .spawn(move || {
            let done = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| work(&theirs)));
            match done {
                Ok(value) => {
                    let _ = tx.send(value);
                }
                Err(payload) if payload.is::<Cancelled>() => {}
                Err(payload) => std::panic::resume_unwind(payload),
            }
        })
        .map_err(|e| MeshmorphError::new_err(format!("cannot start the work: {e}")))?;
    let mut rx = rx;
    loop {
        // The receiver goes into the detached wait and comes back (it is Send, not
        // Sync).
        let (got, back) = py.detach(move || {
            let got = rx.recv_timeout(std::time::Duration::from_millis(50));
            (got, rx)
        });
        rx = back;
        match got {
            Ok(value) => return Ok(value),
            Err(RecvTimeoutError::Timeout) => {
                if let Err(e) = py.check_signals() {
                    cancel.0.store(true, std::sync::atomic::Ordering::Relaxed);
                    return Err(e);
                }
            }
            Err(RecvTimeoutError::Disconnected) => {
                return Err(MeshmorphError::new_err("the work stopped without a result"))
            }
        }
    }
}

fn options_of(kwargs: Option<&Bound<'_, PyDict>>) -> PyResult<FormatOptions> {
    let mut o = FormatOptions::new();
    if let Some(kw) = kwargs {
        for (k, v) in kw.iter() {
            o.set(k.extract::<String>()?, python_text(&v)?);
        }
    }
    Ok(o)
}

/// A keyword's value as the text an option takes: `True`/`False` as yes/no.
fn python_text(v: &Bound<'_, PyAny>) -> PyResult<String> {
    if let Ok(b) = v.extract::<bool>() {
        return Ok(if b { "yes" } else { "no" }.into());
    }
    Ok(v.str()?.to_string())
}

/// A mesh: points, cells in blocks of one type, point and cell arrays, sets, ids.
#[pyclass(module = "meshmorph", name = "Mesh", frozen)]
struct PyMesh {
    inner: meshmorph_core::Mesh,
}

fn array_of(py: Python<'_>, field: &Field) -> PyResult<Py<PyAny>> {
    let n = field.entities();
    let c = field.components.max(1);
    let a = match &field.values {
        FieldValues::F64(v) => v.clone().into_pyarray(py).into_any(),
        FieldValues::I64(v) => v.clone().into_pyarray(py).into_any(),
    };
    Ok(if c == 1 {
        a.unbind()
    } else {
        a.call_method1("reshape", ((n, c),))?.unbind()
    })
}

/// Arrays by name, as numpy arrays.
fn fields_dict<'py>(py: Python<'py>, fields: &[Field]) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    for f in fields {
        d.set_item(&f.name, array_of(py, f)?)?;
    }
    Ok(d)
}

/// Named index sets, as int64 arrays.
fn sets_dict<'py>(
    py: Python<'py>,
    sets: &std::collections::BTreeMap<String, Vec<usize>>,
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    for (k, v) in sets {
        let v: Vec<i64> = v.iter().map(|&i| i as i64).collect();
        d.set_item(k, v.into_pyarray(py))?;
    }
    Ok(d)
}

/// A numpy array (1D, or 2D with components) as a field.
fn field_of(name: &str, a: &Bound<'_, PyAny>, entities: usize) -> PyResult<Field> {
    let np = a.py().import("numpy")?;
    let arr = np.call_method1("asarray", (a,))?;
    let kind: String = arr.getattr("dtype")?.getattr("kind")?.extract()?;
    let shape: Vec<usize> = arr.getattr("shape")?.extract()?;
    let components = match shape.as_slice() {
        [n] if *n == entities => 1,
        [n, c] if *n == entities => *c,
        _ => {
            return Err(MeshmorphError::new_err(format!(
                "array {name:?} has shape {shape:?}, not ({entities},) or ({entities}, k)"
            )))
        }
    };
    let flat = arr.call_method0("ravel")?;
    Ok(if kind == "i" || kind == "u" || kind == "b" {
        Field::i64(
            name,
            components,
            flat.call_method1("astype", ("int64",))?.extract()?,
        )
    } else {
        Field::f64(
            name,
            components,
            flat.call_method1("astype", ("float64",))?.extract()?,
        )
    })
}

/// A read-only numpy view of `values` (rows of `width`), kept alive by `owner`,
/// the frozen `Mesh` that holds them: no copy, as issue 20 asks where the layout
/// allows. Read-only because the mesh is shared (a morph reads it with the
/// interpreter detached); `.copy()` gives an array to change.
fn view_of<'py, T: numpy::Element>(
    owner: &Bound<'py, PyMesh>,
    values: &[T],
    width: usize,
) -> PyResult<Bound<'py, numpy::PyArray2<T>>> {
    let rows = values.len().checked_div(width).unwrap_or(0);
    let view = numpy::ndarray::ArrayView2::from_shape((rows, width), values)
        .map_err(|e| MeshmorphError::new_err(e.to_string()))?;
    // SAFETY: `owner` is frozen, so the vectors behind `values` are never changed
    // or reallocated while it lives, and it is the array's base, kept alive by it.
    let array = unsafe { PyArray2::borrow_from_array(&view, owner.clone().into_any()) };
    array.try_readwrite()?.make_nonwriteable();
    Ok(array)
}

/// Indices as an (n, width) int64 array: on a 64-bit host they are the same bytes
/// (below isize::MAX), so a view; elsewhere a copy.
fn indices_view<'py>(
    owner: &Bound<'py, PyMesh>,
    v: &[usize],
    width: usize,
) -> PyResult<Bound<'py, PyArray2<i64>>> {
    #[cfg(target_pointer_width = "64")]
    return view_of(owner, bytemuck::cast_slice::<usize, i64>(v), width);
    #[cfg(not(target_pointer_width = "64"))]
    return v
        .iter()
        .map(|&x| x as i64)
        .collect::<Vec<_>>()
        .into_pyarray(owner.py())
        .reshape([v.len() / width, width]);
}

#[pymethods]
impl PyMesh {
    /// Mesh(points, cells, point_data=None, cell_data=None, point_ids=None,
    /// cell_ids=None): points an (n, 3) (or (n, 2)) array, cells a list of
    /// (type, (k, nodes) int array) with VTK's type names and node order
    /// ("triangle", "tetra", "hexahedron", ...; see `meshmorph.cell_types()`).
    #[new]
    #[pyo3(signature = (points, cells, point_data=None, cell_data=None, point_ids=None, cell_ids=None))]
    fn new(
        points: PyReadonlyArray2<'_, f64>,
        cells: Vec<(String, PyReadonlyArray2<'_, i64>)>,
        point_data: Option<HashMap<String, Bound<'_, PyAny>>>,
        cell_data: Option<HashMap<String, Bound<'_, PyAny>>>,
        point_ids: Option<Vec<u64>>,
        cell_ids: Option<Vec<u64>>,
    ) -> PyResult<Self> {
        let p = points.as_array();
        if p.ncols() != 2 && p.ncols() != 3 {
            return Err(MeshmorphError::new_err(format!(
                "points have {} columns, not 3 (or 2)",
                p.ncols()
            )));
        }
        let pts: Vec<[f64; 3]> = p
            .rows()
            .into_iter()
            .map(|r| [r[0], r[1], if r.len() > 2 { r[2] } else { 0.0 }])
            .collect();
        let mut blocks = Vec::new();
        for (name, conn) in &cells {
            let t = CellType::from_name(name)
                .ok_or_else(|| MeshmorphError::new_err(format!("{name:?} is not a cell type")))?;
            let c = conn.as_array();
            let mut nodes = Vec::with_capacity(c.len());
            for &v in c.iter() {
                nodes.push(usize::try_from(v).map_err(|_| {
                    MeshmorphError::new_err(format!("{name}: node index {v} is negative"))
                })?);
            }
            let block = if t == CellType::Polygon {
                let k = c.ncols();
                let offsets = (0..=c.nrows()).map(|i| i * k).collect();
                CellBlock::polygons(nodes, offsets)
            } else {
                CellBlock::new(t, nodes)
            }
            .map_err(|e| MeshmorphError::new_err(e.to_string()))?;
            blocks.push(block);
        }
        let cell_count: usize = blocks.iter().map(CellBlock::len).sum();
        let mut parts = MeshParts {
            points: pts,
            cells: blocks,
            point_ids,
            ..MeshParts::default()
        };
        if let Some(ids) = cell_ids {
            if ids.len() != cell_count {
                return Err(MeshmorphError::new_err(format!(
                    "{} cell ids for {cell_count} cells",
                    ids.len()
                )));
            }
            let mut at = 0;
            let blocks = std::mem::take(&mut parts.cells);
            for b in blocks {
                let n = b.len();
                parts.cells.push(
                    b.with_ids(ids[at..at + n].to_vec())
                        .map_err(|e| MeshmorphError::new_err(e.to_string()))?,
                );
                at += n;
            }
        }
        let n = parts.points.len();
        for (k, v) in point_data.unwrap_or_default() {
            parts.point_data.push(field_of(&k, &v, n)?);
        }
        for (k, v) in cell_data.unwrap_or_default() {
            parts.cell_data.push(field_of(&k, &v, cell_count)?);
        }
        let inner = meshmorph_core::Mesh::try_new(parts)
            .map_err(|e| MeshmorphError::new_err(e.to_string()))?;
        Ok(PyMesh { inner })
    }

    /// The points, an (n, 3) float64 array: a read-only view of the mesh's own
    /// (`.copy()` to change it, `with_points` for a mesh with other points).
    #[getter]
    fn points<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        view_of(slf, slf.get().inner.points().as_flattened(), 3)
    }

    /// The cells, a list of (type, array): a (k, nodes) int64 array per block of a
    /// fixed type (a read-only view of the mesh's own); for polygons and polyhedra
    /// a list of 1D arrays (a polyhedron's nodes, its faces in `cell_faces`).
    #[getter]
    fn cells<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, PyList>> {
        let py = slf.py();
        let out = PyList::empty(py);
        for b in slf.get().inner.cells() {
            let name = b.cell_type().name();
            match b.cell_type().node_count() {
                Some(k) => out.append((name, indices_view(slf, b.connectivity(), k)?))?,
                None => {
                    let cells = PyList::empty(py);
                    for c in b.iter() {
                        let v: Vec<i64> = c.iter().map(|&v| v as i64).collect();
                        cells.append(v.into_pyarray(py))?;
                    }
                    out.append((name, cells))?;
                }
            }
        }
        Ok(out)
    }

    /// Point arrays by name: (n,) or (n, components).
    #[getter]
    fn point_data<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        fields_dict(py, self.inner.point_data())
    }

    /// Cell arrays by name, over all cells in block order.
    #[getter]
    fn cell_data<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        fields_dict(py, self.inner.cell_data())
    }

    /// Named sets of point indices.
    #[getter]
    fn point_sets<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        sets_dict(py, self.inner.point_sets())
    }

    /// Named sets of cell indices (over all cells in block order).
    #[getter]
    fn cell_sets<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        sets_dict(py, self.inner.cell_sets())
    }

    /// The points' ids (a deck's GRID ids), or None.
    #[getter]
    fn point_ids<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray1<u64>>> {
        self.inner.point_ids().map(|v| v.to_vec().into_pyarray(py))
    }

    /// The cells' ids (a deck's element ids), or None.
    #[getter]
    fn cell_ids<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray1<u64>>> {
        self.inner.element_ids().map(|v| v.into_pyarray(py))
    }

    #[getter]
    fn n_points(&self) -> usize {
        self.inner.points().len()
    }

    #[getter]
    fn n_cells(&self) -> usize {
        self.inner.cell_count()
    }

    /// The mesh with other points (the same cells, ids and arrays): an (n, 3) array.
    fn with_points(&self, points: PyReadonlyArray2<'_, f64>) -> PyResult<PyMesh> {
        let p = points.as_array();
        if p.nrows() != self.inner.points().len() || p.ncols() != 3 {
            return Err(MeshmorphError::new_err(format!(
                "points of shape ({}, {}), the mesh has ({}, 3)",
                p.nrows(),
                p.ncols(),
                self.inner.points().len()
            )));
        }
        let mut inner = self.inner.clone();
        inner
            .set_points(p.rows().into_iter().map(|r| [r[0], r[1], r[2]]).collect())
            .map_err(|e| MeshmorphError::new_err(e.to_string()))?;
        Ok(PyMesh { inner })
    }

    /// write(path, format=None, **options): the format from the extension (or
    /// `format`), options as `meshmorph formats` lists them (`field="large"`). The
    /// file is replaced atomically.
    #[pyo3(signature = (path, format=None, **options))]
    fn write(
        &self,
        py: Python<'_>,
        path: PathBuf,
        format: Option<String>,
        options: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<()> {
        let options = options_of(options)?;
        let registry = meshmorph_io::Registry::default();
        py.detach(|| registry.write(&self.inner, &path, format.as_deref(), &options))
            .map_err(|e| format_error(py, &e))
    }

    fn __repr__(&self) -> String {
        let counts: Vec<String> = self
            .inner
            .cell_counts()
            .iter()
            .map(|(t, n)| format!("{n} {}", t.name()))
            .collect();
        format!(
            "<meshmorph.Mesh: {} points, {}>",
            self.inner.points().len(),
            if counts.is_empty() {
                "no cells".to_string()
            } else {
                counts.join(", ")
            }
        )
    }
}

/// read(path, format=None, **options) -> Mesh: the format from the extension and
/// content (or `format`), read options as `meshmorph formats` lists them.
#[pyfunction]
#[pyo3(signature = (path, format=None, **options))]
fn read(
    py: Python<'_>,
    path: PathBuf,
    format: Option<String>,
    options: Option<&Bound<'_, PyDict>>,
) -> PyResult<PyMesh> {
    let options = options_of(options)?;
    let registry = meshmorph_io::Registry::default();
    let inner = py
        .detach(|| registry.read_with(&path, format.as_deref(), &options))
        .map_err(|e| format_error(py, &e))?;
    Ok(PyMesh { inner })
}

/// quality(mesh, metrics=None) -> dict of name -> (cells,) float64 array: VTK's
/// measures and the CFD checks (NaN where a measure is not defined for a cell).
#[pyfunction]
#[pyo3(signature = (mesh, metrics=None))]
fn quality<'py>(
    py: Python<'py>,
    mesh: &PyMesh,
    metrics: Option<Vec<String>>,
) -> PyResult<Bound<'py, PyDict>> {
    let names: Vec<String> = metrics.unwrap_or_else(|| {
        [
            "scaled_jacobian",
            "aspect_ratio",
            "skew",
            "min_angle",
            "max_angle",
        ]
        .map(String::from)
        .to_vec()
    });
    let refs: Vec<&str> = names.iter().map(String::as_str).collect();
    let values = py
        .detach(|| meshmorph_quality::evaluate(&mesh.inner, &refs))
        .map_err(|e| MeshmorphError::new_err(e.to_string()))?;
    let d = PyDict::new(py);
    for (name, v) in values {
        d.set_item(name, v.into_pyarray(py))?;
    }
    Ok(d)
}

/// _audit(paths, metrics, fail_if, cells, format, strict, **read_options) -> str:
/// the audit's report as the command line's JSON (`audit` in Python parses it).
#[pyfunction]
#[pyo3(signature = (paths, metrics=None, fail_if=None, cells="volume", format=None, strict=false, **read_options))]
#[allow(clippy::too_many_arguments)]
fn _audit(
    py: Python<'_>,
    paths: Vec<PathBuf>,
    metrics: Option<Vec<String>>,
    fail_if: Option<Vec<String>>,
    cells: &str,
    format: Option<String>,
    strict: bool,
    read_options: Option<&Bound<'_, PyDict>>,
) -> PyResult<String> {
    use meshmorph_api::audit::AuditOptions;
    let thresholds = fail_if
        .unwrap_or_default()
        .iter()
        .map(|t| t.parse::<meshmorph_quality::audit::Threshold>())
        .collect::<Result<Vec<_>, _>>()
        .map_err(MeshmorphError::new_err)?;
    let scope = match cells {
        "volume" => meshmorph_quality::audit::CellScope::Volume,
        "all" => meshmorph_quality::audit::CellScope::All,
        c => {
            return Err(MeshmorphError::new_err(format!(
                "cells must be \"volume\" or \"all\", not {c:?}"
            )))
        }
    };
    let options = AuditOptions {
        metrics: metrics.unwrap_or_else(|| {
            meshmorph_api::audit::DEFAULT_METRICS
                .iter()
                .map(|m| m.to_string())
                .collect()
        }),
        thresholds,
        scope,
        format,
        read_options: options_of(read_options)?,
        strict,
    };
    let registry = meshmorph_io::Registry::default();
    let audited = py
        .detach(|| meshmorph_api::audit::audit(&registry, &paths, &options, None, &|_| {}))
        .map_err(|e| api_error(py, e))?;
    serde_json::to_string(&audited.report).map_err(|e| MeshmorphError::new_err(e.to_string()))
}

/// The extensions (with the dot) of the format `name`, as the registry detects it.
#[pyfunction]
fn _format_extensions(name: &str) -> PyResult<Vec<String>> {
    let registry = meshmorph_io::Registry::default();
    let format = registry
        .by_name(name)
        .map_err(|e| MeshmorphError::new_err(e.to_string()))?;
    Ok(format
        .info()
        .extensions
        .iter()
        .map(|e| format!(".{e}"))
        .collect())
}

/// Every quality measure's name.
#[pyfunction]
fn measures() -> Vec<&'static str> {
    meshmorph_quality::all_names()
}

/// Every morphing method's name.
#[pyfunction]
fn methods() -> Vec<&'static str> {
    meshmorph_morph::METHODS.to_vec()
}

/// Every cell type's name, in VTK's node order.
#[pyfunction]
fn cell_types() -> Vec<&'static str> {
    (0..=255u8)
        .filter_map(CellType::from_vtk_id)
        .map(CellType::name)
        .collect()
}

/// The method options from keywords (`kernel="wendland-c2"`, `radius=1.5`), each
/// checked by its field's type; an unknown keyword is an `OptionError`.
fn method_options(kwargs: Option<&Bound<'_, PyDict>>) -> PyResult<MethodOptions> {
    let mut o = MethodOptions::default();
    let Some(kw) = kwargs else { return Ok(o) };
    for (k, v) in kw.iter() {
        let key: String = k.extract()?;
        let text = python_text(&v)?;
        o.set(&key, &text).map_err(|e| option_error(kw.py(), &e))?;
    }
    Ok(o)
}

/// _morph(mesh, spec_json, base, sources, displacements, method, steps, **options)
/// -> (Mesh, report JSON): the package's `morph` calls this.
#[pyfunction]
#[pyo3(signature = (mesh, spec_json, spec_path, sources, displacements, method, steps, **options))]
#[allow(clippy::too_many_arguments)]
fn _morph(
    py: Python<'_>,
    mesh: &PyMesh,
    spec_json: Option<String>,
    spec_path: Option<PathBuf>,
    sources: Option<Vec<usize>>,
    displacements: Option<PyReadonlyArray2<'_, f64>>,
    method: String,
    steps: Option<usize>,
    options: Option<&Bound<'_, PyDict>>,
) -> PyResult<(PyMesh, String)> {
    let options = method_options(options)?;
    let registry = meshmorph_io::Registry::default();
    let m = &mesh.inner;
    // A spec's `then = "rbf"` makes `ffd` mean `ffd+rbf`.
    let mut then: Option<String> = None;
    let motion: BoundaryMotion =
        match (spec_json, spec_path, sources, displacements) {
            (Some(json), None, None, None) => {
                let toml = json_to_toml(&json).map_err(MeshmorphError::new_err)?;
                let spec = py
                    .detach(|| {
                        meshmorph_api::motion_from_toml(
                            &registry,
                            &toml,
                            std::path::Path::new("<motion dict>"),
                            std::path::Path::new("."),
                            m,
                            steps,
                        )
                    })
                    .map_err(|e| api_error(py, e))?;
                then = spec.then;
                spec.motion
            }
            (None, Some(path), None, None) => {
                let spec = py
                    .detach(|| meshmorph_api::motion_from_spec(&registry, &path, m, steps))
                    .map_err(|e| api_error(py, e))?;
                then = spec.then;
                spec.motion
            }
            (None, None, Some(sources), Some(d)) => {
                let d = d.as_array();
                if d.nrows() != sources.len() || d.ncols() != 3 {
                    return Err(MorphError::new_err(format!(
                        "{} sources but displacements of shape ({}, {})",
                        sources.len(),
                        d.nrows(),
                        d.ncols()
                    )));
                }
                let n = m.points().len();
                if let Some(&bad) = sources.iter().find(|&&i| i >= n) {
                    return Err(MorphError::new_err(format!(
                        "source {bad} is past the mesh's {n} points"
                    )));
                }
                BoundaryMotion {
                    prescribed: sources
                        .iter()
                        .zip(d.rows())
                        .map(|(&i, r)| (i, Motion::Displacement([r[0], r[1], r[2]])))
                        .collect(),
                    steps: steps.unwrap_or(1).max(1),
                    ..BoundaryMotion::default()
                }
            }
            _ => return Err(MorphError::new_err(
                "give the motion as a spec (a path or a dict), or as sources with displacements",
            )),
        };
    let method = meshmorph_morph::spec::method_after_ffd(then.as_deref(), &method);
    let choice =
        Choice::new(&method, &options, m.dimension() as usize).map_err(|e| option_error(py, &e))?;
    let owned = m.clone();
    let morphed = interruptible(py, move |cancel| {
        meshmorph_api::morph(&owned, &choice, &motion, None, &|_| cancel.check())
    })?
    .map_err(|e| api_error(py, e))?;
    let mut report = serde_json::to_value(&morphed.report)
        .map_err(|e| MeshmorphError::new_err(e.to_string()))?;
    if let Some(r) = report.as_object_mut() {
        r.insert("max_displacement".into(), morphed.max_displacement.into());
        r.insert(
            "final_source_error".into(),
            morphed.final_source_error.into(),
        );
        let q = meshmorph_quality::summary(&morphed.mesh);
        r.insert("inverted".into(), q.inverted.into());
        r.insert("min_scaled_jacobian".into(), q.min_scaled_jacobian.into());
    }
    Ok((
        PyMesh {
            inner: morphed.mesh,
        },
        report.to_string(),
    ))
}

/// Morpher(mesh, sources, method="rbf", **options): an RBF morph of `mesh` from
/// fixed `sources` (point indices), fitted once; `morph(displacements)` moves
/// the mesh for each new `(len(sources), 3)` array of the sources' displacements
/// at the cost of one solve (the same answer as `meshmorph.morph` of them).
#[pyclass(module = "meshmorph", name = "Morpher", frozen)]
struct PyMorpher {
    mesh: meshmorph_core::Mesh,
    morpher: meshmorph_morph::morpher::Morpher,
}

#[pymethods]
impl PyMorpher {
    #[new]
    #[pyo3(signature = (mesh, sources, method="rbf".to_string(), **options))]
    fn new(
        py: Python<'_>,
        mesh: &PyMesh,
        sources: Vec<usize>,
        method: String,
        options: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<Self> {
        let options = method_options(options)?;
        let choice = Choice::new(&method, &options, mesh.inner.dimension() as usize)
            .map_err(|e| option_error(py, &e))?;
        let settings = match choice {
            Choice::Meshless(meshmorph_morph::Method::Rbf {
                settings,
                greedy: None,
            }) => settings,
            _ => {
                return Err(MorphError::new_err(
                    "a Morpher keeps an RBF system with a global kernel factored: \
                     method=\"rbf\" without greedy; other methods through morph()",
                ))
            }
        };
        let points = mesh.inner.points().to_vec();
        let morpher = interruptible(py, move |_| {
            meshmorph_morph::morpher::Morpher::new(&points, sources, &settings)
        })?
        .map_err(|e| MorphError::new_err(e.to_string()))?;
        Ok(PyMorpher {
            mesh: mesh.inner.clone(),
            morpher,
        })
    }

    /// The mesh moved by `displacements` of the sources, with its `displacement`
    /// point array.
    fn morph(&self, py: Python<'_>, displacements: PyReadonlyArray2<'_, f64>) -> PyResult<PyMesh> {
        let d = displacements.as_array();
        let k = self.morpher.sources().len();
        if d.nrows() != k || d.ncols() != 3 {
            return Err(MorphError::new_err(format!(
                "{k} sources but displacements of shape ({}, {})",
                d.nrows(),
                d.ncols()
            )));
        }
        let d: Vec<[f64; 3]> = d.rows().into_iter().map(|r| [r[0], r[1], r[2]]).collect();
        let mesh = py
            .detach(|| -> Result<meshmorph_core::Mesh, String> {
                let points = self.morpher.morph(&d).map_err(|e| e.to_string())?;
                let original = self.mesh.points();
                let shift: Vec<f64> = points
                    .iter()
                    .zip(original)
                    .flat_map(|(p, q)| [p[0] - q[0], p[1] - q[1], p[2] - q[2]])
                    .collect();
                let mut m = self.mesh.clone();
                m.set_points(points).map_err(|e| e.to_string())?;
                m.set_point_field(Field::f64("displacement", 3, shift))
                    .map_err(|e| e.to_string())?;
                Ok(m)
            })
            .map_err(MorphError::new_err)?;
        Ok(PyMesh { inner: mesh })
    }
}

fn option_error(py: Python<'_>, e: &meshmorph_morph::OptionError) -> PyErr {
    let err = OptionError::new_err(e.to_string());
    let _ = err.value(py).setattr("option", e.option);
    err
}

/// A motion spec given as JSON (a Python dict) as the TOML text the spec parser
/// reads, so both spellings go through one parser and its checks.
fn json_to_toml(json: &str) -> Result<String, String> {
    let value: serde_json::Value = serde_json::from_str(json).map_err(|e| e.to_string())?;
    toml::to_string(&value).map_err(|e| format!("the motion dict cannot be a spec: {e}"))
}

#[pymodule]
fn _meshmorph(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add_class::<PyMesh>()?;
    m.add_class::<PyMorpher>()?;
    m.add_function(wrap_pyfunction!(read, m)?)?;
    m.add_function(wrap_pyfunction!(quality, m)?)?;
    m.add_function(wrap_pyfunction!(_audit, m)?)?;
    m.add_function(wrap_pyfunction!(_format_extensions, m)?)?;
    m.add_function(wrap_pyfunction!(measures, m)?)?;
    m.add_function(wrap_pyfunction!(methods, m)?)?;
    m.add_function(wrap_pyfunction!(cell_types, m)?)?;
    m.add_function(wrap_pyfunction!(_morph, m)?)?;
    m.add("MeshmorphError", py.get_type::<MeshmorphError>())?;
    m.add("FormatError", py.get_type::<FormatError>())?;
    m.add("MorphError", py.get_type::<MorphError>())?;
    m.add("OptionError", py.get_type::<OptionError>())?;
    Ok(())
}

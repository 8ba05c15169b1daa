"""meshmorph: convert, audit and morph computational meshes, on numpy arrays.

    import meshmorph
    mesh = meshmorph.read("fixtures/bracket.bdf")
    moved, report = meshmorph.morph(mesh, motion="examples/hole2d/motion.toml")
    moved.write("moved.vtu")

The work is meshmorph's Rust library (the same code as the `meshmorph` command);
it runs with the interpreter released. Errors are `FormatError` (with `.path` and
`.line`), `MorphError` and `OptionError` (with `.option`), all `MeshmorphError`.
"""
import json
import os

import numpy as np

from ._meshmorph import (
    FormatError,
    Mesh,
    MeshmorphError,
    Morpher,
    MorphError,
    OptionError,
    _audit,
    _format_extensions,
    _morph,
    cell_types,
    measures,
    methods,
    quality,
    read,
)

__all__ = [
    "FormatError", "Mesh", "MeshmorphError", "Morpher", "MorphError", "OptionError", "audit",
    "cell_types",
    "register_meshio", "register_pyvista",
    "from_meshio", "from_pyvista", "measures", "methods", "morph", "quality", "read",
    "to_meshio", "to_pyvista",
]


def audit(paths, metrics=None, fail_if=(), cells="volume", format=None, strict=False,
          **read_options):
    """Audit mesh files; returns the report as `meshmorph audit --json` writes it.

    `paths` are files (a str or a list of them); `metrics` the measures (default:
    the command's list; `["all"]` for every one); `fail_if` thresholds such as
    `"scaled_jacobian<0.2"`; `cells` is `"volume"` (the cells of the highest
    dimension) or `"all"`. A file that cannot be read is reported with status
    `"error"`; `report["summary"]` counts files ok, failed and in error.
    """
    if isinstance(paths, (str, os.PathLike)):
        paths = [paths]
    return json.loads(_audit([os.fspath(p) for p in paths], metrics, list(fail_if), cells,
                             format, strict, **read_options))


def morph(mesh, motion=None, method="rbf", sources=None, displacements=None, steps=None,
          **options):
    """Morph `mesh`; returns `(moved_mesh, report)`.

    The motion is a motion spec (a path to its TOML, or a dict with the same schema:
    `{"group": [{"select": {...}, "motion": ...}]}`), or per-node displacements:
    `sources` (point indices, or a boolean mask over the points) with
    `displacements`, a `(len(sources), 3)` array; the other points are free (give
    the fixed boundary as sources with zero displacement). `method` is one of
    `methods()`; `options` are the method's (`kernel="wendland-c2"`, `radius=1.5`,
    `poly="none"`), as the command line's flags with `_` for `-`.

    The moved mesh has a `displacement` point array; the report is the command's
    (`max_displacement`, `final_source_error`, `inverted`, ...). A result that
    cannot be right raises `MorphError`.
    """
    spec_json = spec_path = None
    src = None
    if motion is not None:
        if sources is not None or displacements is not None:
            raise MorphError("give motion, or sources with displacements, not both")
        if isinstance(motion, dict):
            spec_json = json.dumps(motion)
        else:
            spec_path = os.fspath(motion)
    else:
        if sources is None or displacements is None:
            raise MorphError("give motion, or sources with displacements")
        s = np.asarray(sources)
        if s.dtype == bool:
            if s.shape != (mesh.n_points,):
                raise MorphError(f"a mask of {s.shape[0]} for {mesh.n_points} points")
            s = np.flatnonzero(s)
        src = [int(i) for i in s.ravel()]
        displacements = np.ascontiguousarray(displacements, dtype=np.float64).reshape(-1, 3)
    moved, report = _morph(mesh, spec_json, spec_path, src, displacements, method, steps,
                           **options)
    return moved, json.loads(report)


# meshio's cell type names are VTK's (meshmorph's) for every type both know.
def from_meshio(m):
    """A `meshio.Mesh` as a meshmorph `Mesh` (points, cells, point and cell data)."""
    cells = [(block.type, np.asarray(block.data, dtype=np.int64)) for block in m.cells]
    names = {b.type for b in m.cells}
    unknown = names - set(cell_types())
    if unknown:
        raise MeshmorphError(f"meshio cell types meshmorph has no name for: {sorted(unknown)}")
    cell_data = {}
    for k, blocks in m.cell_data.items():
        arrays = [np.asarray(b) for b in blocks]
        if all(a.dtype.kind in "iufb" for a in arrays):
            cell_data[k] = np.concatenate(arrays)
    point_data = {k: np.asarray(v) for k, v in m.point_data.items()
                  if np.asarray(v).dtype.kind in "iufb"}
    points = np.asarray(m.points, dtype=np.float64)
    return Mesh(points, cells, point_data=point_data, cell_data=cell_data)


def to_meshio(mesh):
    """A meshmorph `Mesh` as a `meshio.Mesh` (fixed-type blocks; polygons by size)."""
    import meshio
    cells, sizes = [], []
    for t, data in mesh.cells:
        if isinstance(data, list):
            if t != "polygon":
                raise MeshmorphError(f"meshio has no {t} blocks of lists")
            by_size = {}
            for c in data:
                by_size.setdefault(len(c), []).append(c)
            for k, cs in by_size.items():
                cells.append(("polygon", np.asarray(cs)))
        else:
            # meshio's users change a mesh's arrays in place; ours are read-only views.
            cells.append((t, data.copy()))
        sizes.append(len(data))
    cell_data = {}
    for k, v in mesh.cell_data.items():
        split, at = [], 0
        for n in sizes:
            split.append(v[at:at + n])
            at += n
        cell_data[k] = split
    return meshio.Mesh(mesh.points.copy(), cells, point_data=dict(mesh.point_data),
                       cell_data=cell_data if len(sizes) == len(cells) else {})


def from_pyvista(grid):
    """A pyvista (VTK) dataset as a meshmorph `Mesh`, through VTK's own cells."""
    import pyvista as pv
    if not isinstance(grid, pv.UnstructuredGrid):
        grid = grid.cast_to_unstructured_grid()
    names = {v: k for k, v in _VTK_IDS.items()}
    types = np.asarray(grid.celltypes)
    # pyvista 0.47 renamed `offset` to `cell_offsets`.
    offsets = np.asarray(grid.cell_offsets if hasattr(type(grid), "cell_offsets") else grid.offset)
    conn = np.asarray(grid.cell_connectivity, dtype=np.int64)
    cells = []
    start = 0
    # Blocks of consecutive cells of one type keep VTK's cell order.
    while start < len(types):
        t = types[start]
        end = start
        while end < len(types) and types[end] == t:
            end += 1
        if int(t) not in names:
            raise MeshmorphError(f"VTK cell type {int(t)} has no meshmorph name")
        rows = [conn[offsets[i]:offsets[i + 1]] for i in range(start, end)]
        cells.append((names[int(t)], np.asarray(rows, dtype=np.int64)))
        start = end
    point_data = {k: np.asarray(grid.point_data[k]) for k in grid.point_data.keys()
                  if np.asarray(grid.point_data[k]).dtype.kind in "iufb"}
    cell_data = {k: np.asarray(grid.cell_data[k]) for k in grid.cell_data.keys()
                 if np.asarray(grid.cell_data[k]).dtype.kind in "iufb"}
    return Mesh(np.asarray(grid.points, dtype=np.float64), cells, point_data=point_data,
                cell_data=cell_data)


def to_pyvista(mesh):
    """A meshmorph `Mesh` as a `pyvista.UnstructuredGrid` (VTK's cell types)."""
    import pyvista as pv
    cells, types = [], []
    for t, data in mesh.cells:
        if isinstance(data, list):
            for c in data:
                cells.append(np.concatenate(([len(c)], c)).astype(np.int64))
            types.append(np.full(len(data), _VTK_IDS[t], dtype=np.uint8))
        else:
            # VTK's legacy cell array: each row led by its node count.
            cells.append(np.column_stack((np.full(len(data), data.shape[1]), data)).ravel())
            types.append(np.full(len(data), _VTK_IDS[t], dtype=np.uint8))
    # VTK owns the grid's arrays and pyvista's users change them: copies, not our
    # read-only views.
    grid = pv.UnstructuredGrid(np.concatenate(cells).astype(np.int64) if cells else
                               np.zeros(0, dtype=np.int64),
                               np.concatenate(types) if types else np.zeros(0, dtype=np.uint8),
                               mesh.points.copy())
    for k, v in mesh.point_data.items():
        grid.point_data[k] = v
    for k, v in mesh.cell_data.items():
        grid.cell_data[k] = v
    return grid


# The formats meshio reads through meshmorph after `register_meshio()`: Nastran
# (meshio's own reader keeps no CORD systems, INCLUDEs or continuations of every
# kind) and Fluent (which meshio does not read). Gmsh's `.msh` stays meshio's.
_MESHIO_FORMATS = {
    "nastran": [".bdf", ".nas", ".dat", ".fem", ".blk", ".bulk", ".pch"],
    "fluent": [".cas"],
}


def register_meshio(formats=("nastran", "fluent")):
    """Let `meshio.read` and `meshio.write` use meshmorph's readers and writers
    for `formats` (by extension): one call, then `meshio.read("deck.bdf")` and
    `meshio.read("case.cas")` read as meshmorph does. pyvista, which has no Nastran
    reader and hands such files to meshio, then reads decks through meshmorph too
    (`.cas` stays VTK's own Fluent reader in pyvista). Returns the format names
    registered with meshio (`meshmorph-nastran`, ...)."""
    import meshio
    names = []
    for f in formats:
        if f not in _MESHIO_FORMATS:
            raise MeshmorphError(f"{f!r} is not one of {sorted(_MESHIO_FORMATS)}")
        name = f"meshmorph-{f}"

        def reader(path, _f=f):
            return to_meshio(read(path, format=_f))

        def writer(path, mesh, _f=f, **options):
            from_meshio(mesh).write(path, format=_f, **options)

        meshio.register_format(name, _MESHIO_FORMATS[f], reader, {name: writer})
        # register_format appends: meshio would still try its own Nastran reader
        # first (and read a deck's CORD2C points as if Cartesian). Put ours first.
        from meshio import _helpers
        for ext in _MESHIO_FORMATS[f]:
            kinds = _helpers.extension_to_filetypes.setdefault(ext, [])
            if name in kinds:
                kinds.remove(name)
            kinds.insert(0, name)
        names.append(name)
    return names


def register_pyvista(formats=("nastran", "fluent")):
    """Give pyvista's reader registry meshmorph's readers for `formats` (by
    extension; pyvista 0.48 or later): then `pyvista.read("deck.bdf")` and
    `pyvista.read("case.cas")` read as meshmorph does (a deck's CORD2C points
    converted, a case's zones as cell data). `.cas` replaces VTK's own Fluent
    reader there; `.msh` reads as Fluent or Gmsh by its content; `.dat` stays
    pyvista's Tecplot reader. Returns the extensions registered."""
    import pyvista
    if not hasattr(pyvista, "register_reader"):
        raise MeshmorphError(
            f"pyvista {pyvista.__version__} has no register_reader (0.48 or later has); "
            "register_meshio() reads decks through pyvista's meshio fallback instead")
    from pyvista.core.utilities.reader import CLASS_READERS
    done = []
    for f in formats:
        for ext in _format_extensions(f):
            builtin = ext in CLASS_READERS
            if builtin and ext != ".cas":
                continue

            def reader(path, _ext=ext, **_options):
                # By content: a .msh is Fluent's or Gmsh's.
                return to_pyvista(read(path))

            pyvista.register_reader(ext, reader, override=True)
            done.append(ext)
    return done


_VTK_IDS = {
    "vertex": 1, "line": 3, "triangle": 5, "polygon": 7, "quad": 9, "tetra": 10,
    "hexahedron": 12, "wedge": 13, "pyramid": 14, "line3": 21, "triangle6": 22,
    "quad8": 23, "tetra10": 24, "hexahedron20": 25, "wedge15": 26, "pyramid13": 27,
    "quad9": 28, "hexahedron27": 29, "wedge18": 32,
}

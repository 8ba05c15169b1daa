# meshmorph verify's reference loader: reads one mesh file with an independent reader
# and prints what meshmorph compares, as JSON on standard output.
#   python reference.py pyvista|meshio PATH
import json
import sys


def pyvista_load(path):
    import numpy as np
    import pyvista as pv
    mesh = pv.read(path)
    if not isinstance(mesh, pv.UnstructuredGrid):
        mesh = mesh.cast_to_unstructured_grid()
    types = np.asarray(mesh.celltypes).astype(int).copy()
    offsets = np.asarray(mesh.offset).astype(int)
    conn = np.asarray(mesh.cell_connectivity).astype(int).copy()
    # Voxels and pixels (rectilinear and image grids) as the hexahedra and quads
    # they are, in those cells' node order.
    for voxel, cell, order in [(11, 12, [0, 1, 3, 2, 4, 5, 7, 6]), (8, 9, [0, 1, 3, 2])]:
        for i in np.flatnonzero(types == voxel):
            nodes = conn[offsets[i]:offsets[i + 1]]
            conn[offsets[i]:offsets[i + 1]] = nodes[order]
            types[i] = cell
    sizes = mesh.compute_cell_sizes(length=False, area=False, volume=True).cell_data["Volume"]
    arrays = {}
    for where, data in (("point", mesh.point_data), ("cell", mesh.cell_data)):
        for k in data.keys():
            a = np.asarray(data[k])
            if a.dtype.kind in "iuf":
                arrays[f"{where}:{k}"] = a.astype(float).ravel().tolist()
    return {
        "reader": f"pyvista {pv.__version__}",
        "points": np.asarray(mesh.points, dtype=float).ravel().tolist(),
        "types": types.tolist(),
        "offsets": offsets.tolist(),
        "connectivity": conn.tolist(),
        "volumes": np.asarray(sizes, dtype=float).tolist(),
        "arrays": arrays,
    }


def meshio_load(path):
    import meshio
    import numpy as np
    m = meshio.read(path)
    names = {"vertex": 1, "line": 3, "triangle": 5, "polygon": 7, "quad": 9, "tetra": 10,
             "hexahedron": 12, "wedge": 13, "pyramid": 14, "line3": 21, "triangle6": 22,
             "quad8": 23, "tetra10": 24, "hexahedron20": 25, "wedge15": 26,
             "pyramid13": 27, "quad9": 28, "hexahedron27": 29, "wedge18": 32}
    types, offsets, conn = [], [0], []
    for block in m.cells:
        t = names.get(block.type)
        if t is None:
            raise SystemExit(f"meshio cell type {block.type} has no VTK type here")
        for c in block.data:
            types.append(t)
            conn.extend(int(x) for x in c)
            offsets.append(len(conn))
    arrays = {}
    for k, v in m.point_data.items():
        a = np.asarray(v)
        if a.dtype.kind in "iuf":
            arrays[f"point:{k}"] = a.astype(float).ravel().tolist()
    for k, blocks in m.cell_data.items():
        a = [np.asarray(b) for b in blocks]
        if all(x.dtype.kind in "iuf" for x in a):
            arrays[f"cell:{k}"] = [float(y) for x in a for y in x.ravel()]
    import meshio as _m
    return {
        "reader": f"meshio {_m.__version__}",
        "points": np.asarray(m.points, dtype=float)[:, :3].ravel().tolist() if m.points.shape[1] >= 3
        else np.column_stack([m.points, np.zeros(len(m.points))]).ravel().tolist(),
        "types": types,
        "offsets": offsets,
        "connectivity": conn,
        "volumes": None,
        "arrays": arrays,
    }


def main():
    kind, path = sys.argv[1], sys.argv[2]
    import contextlib
    try:
        with contextlib.redirect_stdout(sys.stderr):
            out = {"pyvista": pyvista_load, "meshio": meshio_load}[kind](path)
    except ImportError as e:
        print(json.dumps({"missing": str(e)}))
        return
    except BaseException as e:  # meshio exits on files it cannot read
        print(json.dumps({"error": f"{type(e).__name__}: {e}"}))
        return
    print(json.dumps(out))


main()

# meshmorph verify's reference loader: reads one mesh file with an independent reader
# and prints what meshmorph compares, as JSON on standard output.
#   python - pyvista|vtk|paraview|meshio PATH   (this file on standard input)
import json
import sys


def vtk_payload(grid, reader):
    """What meshmorph compares, from any VTK dataset (pyvista's are VTK's own),
    through VTK's API only: it serves pyvista, plain VTK and ParaView alike."""
    import numpy as np
    from vtkmodules.util.numpy_support import vtk_to_numpy
    from vtkmodules.vtkCommonDataModel import vtkUnstructuredGrid
    from vtkmodules.vtkFiltersCore import vtkAppendFilter
    from vtkmodules.vtkFiltersVerdict import vtkCellSizeFilter
    if not isinstance(grid, vtkUnstructuredGrid):
        # VTK's own cast (pyvista's cast_to_unstructured_grid is this filter):
        # polydata's cells come out verts, lines, polys, strips, as VTK orders them.
        append = vtkAppendFilter()
        append.AddInputData(grid)
        append.Update()
        grid = append.GetOutput()
    n = grid.GetNumberOfCells()
    if n:
        import warnings
        with warnings.catch_warnings():
            # GetCellTypesArray is GetCellTypes from VTK 9.6 on, and ParaView's
            # older VTK has only the first.
            warnings.simplefilter("ignore", DeprecationWarning)
            types = vtk_to_numpy(grid.GetCellTypesArray()).astype(int).copy()
        offsets = vtk_to_numpy(grid.GetCells().GetOffsetsArray()).astype(int)
        conn = vtk_to_numpy(grid.GetCells().GetConnectivityArray()).astype(int).copy()
    else:
        types, offsets, conn = np.zeros(0, int), np.zeros(1, int), np.zeros(0, int)
    # Voxels and pixels (rectilinear and image grids) as the hexahedra and quads
    # they are, in those cells' node order.
    for voxel, cell, order in [(11, 12, [0, 1, 3, 2, 4, 5, 7, 6]), (8, 9, [0, 1, 3, 2])]:
        for i in np.flatnonzero(types == voxel):
            nodes = conn[offsets[i]:offsets[i + 1]]
            conn[offsets[i]:offsets[i + 1]] = nodes[order]
            types[i] = cell
    sizes = vtkCellSizeFilter()
    sizes.SetInputData(grid)
    for off in (sizes.ComputeVertexCountOff, sizes.ComputeLengthOff, sizes.ComputeAreaOff):
        off()
    sizes.ComputeVolumeOn()
    sizes.Update()
    volumes = sizes.GetOutput().GetCellData().GetArray("Volume")
    arrays = {}
    for where, data in (("point", grid.GetPointData()), ("cell", grid.GetCellData())):
        for k in range(data.GetNumberOfArrays()):
            a = data.GetArray(k)
            if a is None or a.GetName() is None:
                continue
            v = vtk_to_numpy(a)
            if v.dtype.kind in "iuf":
                arrays[f"{where}:{a.GetName()}"] = v.astype(float).ravel().tolist()
    points = grid.GetPoints()
    xyz = vtk_to_numpy(points.GetData()).astype(float) if points is not None else np.zeros((0, 3))
    return {
        "reader": reader,
        "points": xyz.ravel().tolist(),
        "types": types.tolist(),
        "offsets": offsets.tolist(),
        "connectivity": conn.tolist(),
        "volumes": vtk_to_numpy(volumes).astype(float).tolist() if volumes is not None else None,
        "arrays": arrays,
    }


def pyvista_load(path):
    import pyvista as pv
    return vtk_payload(pv.read(path), f"pyvista {pv.__version__}")


# VTK's reader of each format it reads, by extension: the classes pyvista picks.
VTK_READERS = {
    ".vtu": ("vtkIOXML", "vtkXMLUnstructuredGridReader"),
    ".vtp": ("vtkIOXML", "vtkXMLPolyDataReader"),
    ".vts": ("vtkIOXML", "vtkXMLStructuredGridReader"),
    ".vtr": ("vtkIOXML", "vtkXMLRectilinearGridReader"),
    ".vti": ("vtkIOXML", "vtkXMLImageDataReader"),
    ".vtk": ("vtkIOLegacy", "vtkDataSetReader"),
    ".stl": ("vtkIOGeometry", "vtkSTLReader"),
    ".obj": ("vtkIOGeometry", "vtkOBJReader"),
}


def vtk_load(path):
    import importlib
    import os
    from vtkmodules.vtkCommonCore import vtkVersion
    ext = os.path.splitext(path)[1].lower()
    if ext not in VTK_READERS:
        raise ValueError(f"VTK has no reader of {ext} files")
    module, name = VTK_READERS[ext]
    reader = getattr(importlib.import_module(f"vtkmodules.{module}"), name)()
    reader.SetFileName(path)
    if name == "vtkDataSetReader":
        # Every array of a legacy file, not only the first of each kind.
        for on in ("ReadAllScalarsOn", "ReadAllVectorsOn", "ReadAllNormalsOn",
                   "ReadAllTensorsOn", "ReadAllColorScalarsOn", "ReadAllTCoordsOn",
                   "ReadAllFieldsOn"):
            getattr(reader, on)()
    reader.Update()
    if reader.GetErrorCode() if hasattr(reader, "GetErrorCode") else 0:
        raise ValueError(f"{name} failed (error code {reader.GetErrorCode()})")
    return vtk_payload(reader.GetOutput(), f"vtk {vtkVersion.GetVTKVersion()} {name}")


def paraview_load(path):
    from paraview import servermanager, simple
    source = simple.OpenDataFile(path)
    if source is None:
        raise ValueError("ParaView has no reader of this file")
    source.UpdatePipeline()
    data = servermanager.Fetch(source)
    if data.IsA("vtkMultiBlockDataSet") or data.IsA("vtkPartitionedDataSetCollection"):
        raise ValueError("ParaView read a multiblock dataset; compare one block at a time")
    version = servermanager.vtkSMProxyManager.GetParaViewSourceVersion()
    return vtk_payload(data, f"{version} {source.GetXMLName()}")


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
            out = {"pyvista": pyvista_load, "vtk": vtk_load, "paraview": paraview_load,
                   "meshio": meshio_load}[kind](path)
    except ImportError as e:
        print(json.dumps({"missing": str(e)}))
        return
    except BaseException as e:  # meshio exits on files it cannot read
        print(json.dumps({"error": f"{type(e).__name__}: {e}"}))
        return
    print(json.dumps(out))


main()

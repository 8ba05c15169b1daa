#!/usr/bin/env python3
"""Independent readers for meshmorph's oracle tests.

Each command reads files with a program that is not meshmorph and prints JSON on
stdout, so that the Rust tests can compare. Several files go in one call, since
importing VTK and pyNastran is the slow part.

  oracle.py pyvista FILE...    points, cell types and connectivity, arrays (VTK's readers)
  oracle.py meshio FILE...     points, cell blocks, arrays (meshio)
  oracle.py nastran FILE...    node positions in the basic system, card counts (pyNastran)
  oracle.py gmsh-decks DIR     generate meshes with gmsh and write them as Nastran decks
                               in free, small and large field; print their paths
  oracle.py gmsh-msh DIR       generate meshes with gmsh and write them as .msh 2.2 and
                               4.1, ASCII and binary; print their paths
  oracle.py vtk-xml DIR         VTK's own XML and legacy writers: unstructured grids (hexes; a
                               mixed tet/pyramid/wedge/hex grid with point and cell arrays)
                               and a polydata in every data mode (inline binary, appended raw
                               and base64, ascii), zlib or none, 32- or 64-bit headers, and
                               legacy ASCII and binary; prints their paths
  oracle.py vtk-stl IN OUT B   VTK writes IN's surface, triangulated, as STL (B: 1 binary)
  oracle.py vtk-obj IN OUT     VTK writes IN's surface as OBJ
  oracle.py trimesh FILE...    trimesh's reading of a glTF (unprocessed) and pygltflib's counts
  oracle.py trimesh-scene OUT  trimesh writes a scene (a transformed icosphere and a box) as
                               .gltf or .glb; prints the world-space vertices and faces
  oracle.py fluent FILE...     VTK's vtkFLUENTReader: per zone block, its name, cell types,
                               connectivity, and each cell's signed size (VTK's volume
                               measure for 3D cells, the shoelace area for 2D ones)
  oracle.py rbf CASE.json      scipy's RBFInterpolator (global kernels) or a dense numpy
                               solve of the saddle system (Wendland kernels) for each
                               case: sources, displacements, targets, kernel, epsilon,
                               degree; prints the values at the targets
  oracle.py quality FILE M...  VTK's vtkMeshQuality (through pyvista's cell_quality) for each
                               measure M, per cell
  oracle.py quality-all FILE...  vtkMeshQuality itself, every measure it offers for each cell
                               type in the file: per type, the cells' indices and each
                               measure's values at them; NaN-free JSON (1e30 stays 1e30)
  oracle.py fem CASE.json       scikit-fem's solution of the same problem: a mesh (points,
                               triangles, quads, tets or hexes), prescribed nodes and their
                               displacements, and either linear elasticity (E, nu; plane stress
                               in 2D) or the Laplacian per component; prints every node's
                               displacement
  oracle.py gmsh FILE...       what gmsh itself reads: node tags and coordinates, each
                               element's type, tag and node tags, physical group names
"""
import json
import os
import sys


def as_list(a):
    import numpy as np
    return np.asarray(a).ravel().tolist()


def field_strings(values):
    import numpy as np
    a = np.asarray(values)
    if a.dtype.kind in "US":
        return [str(x) for x in a]
    if a.dtype.kind in "iuf":
        return [p.decode("utf-8", "replace") for p in bytes(a.astype(np.uint8).ravel()).split(b"\0")[:-1]]
    return None


def read_pyvista(path):
    import numpy as np
    import pyvista as pv
    if str(path).endswith(".pvtp"):
        # pyvista has no reader for parallel polydata; VTK's own.
        import vtk
        r = vtk.vtkXMLPPolyDataReader()
        r.SetFileName(str(path))
        r.Update()
        mesh = pv.wrap(r.GetOutput())
    else:
        mesh = pv.read(path)
    if not isinstance(mesh, pv.UnstructuredGrid):
        mesh = mesh.cast_to_unstructured_grid()
    types = np.asarray(mesh.celltypes).copy()
    offsets = np.asarray(mesh.offset)
    conn = np.asarray(mesh.cell_connectivity).copy()
    # Voxels and pixels (rectilinear and image grids cast) as the hexahedra and
    # quads they are, in those cells' node order.
    for voxel, cell, order in [(11, 12, [0, 1, 3, 2, 4, 5, 7, 6]), (8, 9, [0, 1, 3, 2])]:
        for i in np.flatnonzero(types == voxel):
            nodes = conn[offsets[i]:offsets[i + 1]]
            conn[offsets[i]:offsets[i + 1]] = nodes[order]
            types[i] = cell
    return {
        "points": as_list(mesh.points.astype(float)),
        "types": as_list(types),
        "offsets": as_list(offsets),
        "connectivity": as_list(conn),
        "point_data": {k: as_list(mesh.point_data[k]) for k in mesh.point_data.keys()},
        "cell_data": {k: as_list(mesh.cell_data[k]) for k in mesh.cell_data.keys()},
        # String tables: VTK's string arrays, or bytes with a 0 after each string.
        "field_data": {k: field_strings(mesh.field_data[k]) for k in mesh.field_data.keys()},
        # VTK's own measure of every 3D cell (0 for the others).
        "volumes": as_list(mesh.compute_cell_sizes(length=False, area=False, volume=True)
                           .cell_data["Volume"]),
    }


def read_meshio(path):
    import meshio
    m = meshio.read(path)
    blocks = []
    for b in m.cells:
        if b.type.startswith("polyhedron") or b.type == "polygon":
            blocks.append({"type": b.type, "n": len(b.data), "data": []})
        else:
            blocks.append({"type": b.type, "n": len(b.data), "data": as_list(b.data)})
    points = m.points.astype(float)
    if points.shape[1] == 2:  # 2D formats (SU2's NDIME= 2): z = 0, as meshmorph reads them
        import numpy as np
        points = np.hstack([points, np.zeros((len(points), 1))])
    return {
        "points": as_list(points),
        "blocks": blocks,
        "point_data": {k: as_list(v) for k, v in m.point_data.items()},
        "cell_data": {k: [x for block in v for x in as_list(block)] for k, v in m.cell_data.items()},
    }


def read_nastran(path):
    from pyNastran.bdf.bdf import BDF
    model = BDF(debug=None)
    model.log.level = "error"
    punch = not any(line.upper().startswith("BEGIN") for line in open(path, errors="replace"))
    model.read_bdf(path, xref=False, punch=punch, validate=False)
    model.safe_cross_reference()
    nodes = {}
    for nid, node in model.nodes.items():
        nodes[str(nid)] = [float(x) for x in node.get_position()]
    bars = {}
    for eid, e in model.elements.items():
        if e.type in ("CBAR", "CBEAM"):
            bars[str(eid)] = {
                "x": None if e.x is None else [float(v) for v in e.x],
                "g0": e.g0,
                "wa": [float(v) for v in e.wa],
                "wb": [float(v) for v in e.wb],
            }
    return {
        "nodes": nodes,
        "card_count": {k: int(v) for k, v in model.card_count.items()},
        "element_types": {str(eid): e.type for eid, e in model.elements.items()},
        "bars": bars,
        **constraints_and_pids(model),
    }


def constraints_and_pids(model):
    """Each SPC set's grids (SPC and SPC1 cards alike) and each element's PID."""
    spc_nodes = {}
    spc_components = {}
    for sid, cards in model.spcs.items():
        nodes = set()
        comps = {}
        for card in cards:
            ids = [int(n) for n in getattr(card, "node_ids", getattr(card, "nodes", []))]
            nodes.update(ids)
            c = card.components
            per = c if isinstance(c, list) else [c] * len(ids)
            for n, k in zip(ids, per):
                comps[str(n)] = "".join(sorted(set(comps.get(str(n), "") + str(k))))
        spc_nodes[str(sid)] = sorted(nodes)
        spc_components[str(sid)] = comps
    return {
        "spc_nodes": spc_nodes,
        "spc_components": spc_components,
        # CONROD's pid is pyNastran's flag -10: it has no property.
        "element_pids": {str(eid): int(e.pid) for eid, e in model.elements.items()
                         if hasattr(e, "pid") and int(e.pid) > 0},
    }


def nastran_xref(path):
    """pyNastran reads the deck and cross-references it (every element's property
    and material, every property's material, must exist)."""
    from pyNastran.bdf.bdf import read_bdf
    model = read_bdf(path, xref=True, debug=None, validate=True)
    return {
        "elements": len(model.elements),
        "masses": len(model.masses),
        "properties": {str(pid): p.type for pid, p in model.properties.items()},
        "materials": sorted(int(m) for m in model.materials),
        **constraints_and_pids(model),
    }


def gmsh_decks(out):
    import gmsh
    os.makedirs(out, exist_ok=True)
    paths = []

    def save(name):
        for fmt, label in [(0, "free"), (1, "small"), (2, "large")]:
            gmsh.option.setNumber("Mesh.BdfFieldFormat", fmt)
            p = os.path.join(out, f"{name}_{label}.bdf")
            gmsh.write(p)
            paths.append(p)

    def start(name):
        gmsh.initialize()
        gmsh.option.setNumber("General.Terminal", 0)
        gmsh.model.add(name)

    # Tetrahedra in a unit box with a cylindrical hole, linear and quadratic.
    for order in (1, 2):
        start("tets")
        box = gmsh.model.occ.addBox(0, 0, 0, 1, 1, 1)
        hole = gmsh.model.occ.addCylinder(0.5, 0.5, -0.1, 0, 0, 1.2, 0.2)
        gmsh.model.occ.cut([(3, box)], [(3, hole)])
        gmsh.model.occ.synchronize()
        gmsh.model.addPhysicalGroup(3, [v[1] for v in gmsh.model.getEntities(3)], 1)
        gmsh.option.setNumber("Mesh.MeshSizeMax", 0.15)
        gmsh.model.mesh.generate(3)
        gmsh.model.mesh.setOrder(order)
        save(f"tet_order{order}")
        gmsh.finalize()
    # Structured hexahedra (transfinite, recombined), linear and 20-node.
    for order in (1, 2):
        start("hexes")
        gmsh.model.occ.addBox(0, 0, 0, 2, 1, 0.5)
        gmsh.model.occ.synchronize()
        for dim, tag in gmsh.model.getEntities(1):
            gmsh.model.mesh.setTransfiniteCurve(tag, 5)
        for dim, tag in gmsh.model.getEntities(2):
            gmsh.model.mesh.setTransfiniteSurface(tag)
            gmsh.model.mesh.setRecombine(2, tag)
        gmsh.model.mesh.setTransfiniteVolume(1)
        gmsh.model.addPhysicalGroup(3, [1], 2)
        gmsh.option.setNumber("Mesh.SecondOrderIncomplete", 1)
        gmsh.model.mesh.generate(3)
        gmsh.model.mesh.setOrder(order)
        save(f"hex_order{order}")
        gmsh.finalize()
    # Wedges: an extruded triangulated disc.
    start("wedges")
    disk = gmsh.model.occ.addDisk(0, 0, 0, 1, 1)
    gmsh.model.occ.extrude([(2, disk)], 0, 0, 0.5, numElements=[3], recombine=True)
    gmsh.model.occ.synchronize()
    gmsh.model.addPhysicalGroup(3, [1], 3)
    gmsh.option.setNumber("Mesh.MeshSizeMax", 0.3)
    gmsh.model.mesh.generate(3)
    save("wedge")
    gmsh.finalize()
    # Shells: triangles, then quads, then 8-node quads on a curved surface.
    for name, recombine, order in [("tri", False, 1), ("quad", True, 1), ("quad8", True, 2), ("tri6", False, 2)]:
        start(name)
        gmsh.model.occ.addDisk(0, 0, 0, 1, 0.6)
        gmsh.model.occ.synchronize()
        if recombine:
            gmsh.model.mesh.setRecombine(2, 1)
        gmsh.model.addPhysicalGroup(2, [1], 4)
        gmsh.option.setNumber("Mesh.MeshSizeMax", 0.2)
        gmsh.option.setNumber("Mesh.SecondOrderIncomplete", 1)
        gmsh.model.mesh.generate(2)
        gmsh.model.mesh.setOrder(order)
        save(name)
        gmsh.finalize()
    return paths


def gmsh_msh(out):
    import gmsh
    os.makedirs(out, exist_ok=True)
    paths = []
    # The quad and the second-order wedge are complete (quad9, the 18-node prism).
    cases = [("tet", 1), ("tet", 2), ("hex", 1), ("hex", 2), ("wedge", 1), ("quad", 2),
             ("wedge", 2)]
    for shape, order in cases:
        gmsh.initialize()
        gmsh.option.setNumber("General.Terminal", 0)
        complete = shape == "quad" or (shape, order) == ("wedge", 2)
        gmsh.option.setNumber("Mesh.SecondOrderIncomplete", 0 if complete else 1)
        if shape == "tet":
            gmsh.model.occ.addBox(0, 0, 0, 1, 0.5, 0.5)
            gmsh.model.occ.synchronize()
            gmsh.model.addPhysicalGroup(3, [1], 11, "body")
            gmsh.model.addPhysicalGroup(2, [1, 2], 12, "ends")
            gmsh.option.setNumber("Mesh.MeshSizeMax", 0.25)
            gmsh.model.mesh.generate(3)
        elif shape == "hex":
            gmsh.model.occ.addBox(0, 0, 0, 1, 1, 0.5)
            gmsh.model.occ.synchronize()
            for _, t in gmsh.model.getEntities(1):
                gmsh.model.mesh.setTransfiniteCurve(t, 3)
            for _, t in gmsh.model.getEntities(2):
                gmsh.model.mesh.setTransfiniteSurface(t)
                gmsh.model.mesh.setRecombine(2, t)
            gmsh.model.mesh.setTransfiniteVolume(1)
            gmsh.model.addPhysicalGroup(3, [1], 21, "block")
            gmsh.model.mesh.generate(3)
        elif shape == "wedge":
            d = gmsh.model.occ.addDisk(0, 0, 0, 1, 1)
            gmsh.model.occ.extrude([(2, d)], 0, 0, 0.3, numElements=[2], recombine=True)
            gmsh.model.occ.synchronize()
            gmsh.option.setNumber("Mesh.MeshSizeMax", 0.4)
            gmsh.model.addPhysicalGroup(3, [1], 31, "disc")
            gmsh.model.mesh.generate(3)
        else:
            gmsh.model.occ.addRectangle(0, 0, 0, 1, 1)
            gmsh.model.occ.synchronize()
            gmsh.model.mesh.setRecombine(2, 1)
            gmsh.model.addPhysicalGroup(2, [1], 41)
            gmsh.option.setNumber("Mesh.MeshSizeMax", 0.3)
            gmsh.model.mesh.generate(2)
        gmsh.model.mesh.setOrder(order)
        for version in (2.2, 4.0, 4.1):
            for binary in (0, 1):
                p = os.path.join(out, f"{shape}{order}_v{version}_{'bin' if binary else 'ascii'}.msh")
                if version == 4.0 and binary:
                    continue  # Gmsh writes 4.0 in ASCII only: meshio writes it below.
                gmsh.option.setNumber("Mesh.MshFileVersion", version)
                gmsh.option.setNumber("Mesh.Binary", binary)
                gmsh.write(p)
                paths.append(p)
        gmsh.finalize()
        # Binary 4.0, as meshio writes it (from the 4.1 file: meshio takes "4" for 4.1).
        import meshio
        ascii41 = os.path.join(out, f"{shape}{order}_v4.1_ascii.msh")
        binary40 = os.path.join(out, f"{shape}{order}_v4.0_bin.msh")
        m = meshio.read(ascii41)
        m.point_data = {}  # gmsh:dim_tags has two components, which meshio will not write
        meshio.gmsh.write(binary40, m, fmt_version="4.0", binary=True)
        paths.append(binary40)
    return paths


def gmsh_model(shape, size):
    """One of the exchange formats' test models in an initialised gmsh: an OCC box
    of tetrahedra or (transfinite, recombined) hexahedra with physical groups "body",
    "ends" (x faces) and "sides"; an extruded disc of prisms ("disc", "skin"); a unit
    square of triangles or quads ("plate", "bottom_top", "sides"). Meshed."""
    import gmsh
    gmsh.option.setNumber("Mesh.MeshSizeMax", size)
    if shape in ("tet", "hex"):
        gmsh.model.occ.addBox(0, 0, 0, 1, 0.5, 0.5)
        gmsh.model.occ.synchronize()
        if shape == "hex":
            for _, t in gmsh.model.getEntities(1):
                gmsh.model.mesh.setTransfiniteCurve(t, 4)
            for _, t in gmsh.model.getEntities(2):
                gmsh.model.mesh.setTransfiniteSurface(t)
                gmsh.model.mesh.setRecombine(2, t)
            gmsh.model.mesh.setTransfiniteVolume(1)
        gmsh.model.addPhysicalGroup(3, [1], 1, "body")
        gmsh.model.addPhysicalGroup(2, [1, 2], 2, "ends")
        gmsh.model.addPhysicalGroup(2, [3, 4, 5, 6], 3, "sides")
        gmsh.model.mesh.generate(3)
    elif shape == "wedge":
        d = gmsh.model.occ.addDisk(0, 0, 0, 1, 1)
        gmsh.model.occ.extrude([(2, d)], 0, 0, 0.3, numElements=[2], recombine=True)
        gmsh.model.occ.synchronize()
        gmsh.model.addPhysicalGroup(3, [1], 1, "disc")
        gmsh.model.addPhysicalGroup(2, [t for _, t in gmsh.model.getEntities(2)], 2, "skin")
        gmsh.model.mesh.generate(3)
    else:
        gmsh.model.occ.addRectangle(0, 0, 0, 1, 1)
        gmsh.model.occ.synchronize()
        if shape == "quad":
            gmsh.model.mesh.setRecombine(2, 1)
        gmsh.model.addPhysicalGroup(2, [1], 1, "plate")
        gmsh.model.addPhysicalGroup(1, [1, 3], 2, "bottom_top")
        gmsh.model.addPhysicalGroup(1, [2, 4], 3, "sides")
        gmsh.model.mesh.generate(2)


def gmsh_files(out, ext, cases, options=()):
    """Each of `cases` ((shape, order, mesh size)) meshed by gmsh_model and written
    by gmsh as `out/SHAPEORDER.ext`, with gmsh's `options` set."""
    import gmsh
    os.makedirs(out, exist_ok=True)
    paths = []
    for shape, order, size in cases:
        gmsh.initialize()
        gmsh.option.setNumber("General.Terminal", 0)
        for name, value in options:
            gmsh.option.setNumber(name, value)
        gmsh_model(shape, size)
        if order > 1:
            gmsh.model.mesh.setOrder(order)
        p = os.path.join(out, f"{shape}{order if order > 1 or ext == 'inp' else ''}.{ext}")
        gmsh.write(p)
        paths.append(p)
        gmsh.finalize()
    return paths


def gmsh_su2(out):
    """SU2 files written by gmsh: tetrahedra, hexahedra and prisms in 3D, triangles
    and quads in 2D, each with its physical surfaces (curves) as markers."""
    return gmsh_files(out, "su2", [("tet", 1, 0.25), ("hex", 1, 0.25), ("wedge", 1, 0.4),
                                   ("tri", 1, 0.2), ("quad", 1, 0.2)],
                      [("Mesh.SaveAll", 0)])


def gmsh_inp(out):
    """Abaqus decks written by gmsh: first- and second-order tetrahedra and
    hexahedra, prisms, and a 2D plate of triangles, each with physical groups as
    element and node sets."""
    return gmsh_files(out, "inp", [("tet", 1, 0.3), ("tet", 2, 0.3), ("hex", 1, 0.3), ("hex", 2, 0.3),
                                   ("wedge", 1, 0.4), ("tri", 1, 0.2)],
                      [("Mesh.SecondOrderIncomplete", 1), ("Mesh.SaveGroupsOfNodes", 1)])


def gmsh_cgns(out):
    """CGNS files written by gmsh: tetrahedra, hexahedra and prisms, each with
    physical surfaces."""
    return gmsh_files(out, "cgns", [("tet", 1, 0.3), ("hex", 1, 0.3), ("wedge", 1, 0.4)])


def read_cgns_vtk(path):
    """vtkCGNSReader (through pyvista): the first zone's interior cells and its
    boundary patches' cell counts."""
    import pyvista as pv
    r = pv.CGNSReader(path)
    r.load_boundary_patch = True
    zone = r.read()[0][0]
    out = {"patches": {}}
    # A zone without patches comes as its interior alone.
    parts = [("Internal", zone)] if not hasattr(zone, "n_blocks") else \
        [(zone.get_block_name(i), zone[i]) for i in range(zone.n_blocks)]
    for name, b in parts:
        if name == "Internal":
            conn, offsets, types = [], [0], []
            for j in range(b.n_cells):
                c = b.get_cell(j)
                types.append(int(c.type))
                conn.extend(int(k) for k in c.point_ids)
                offsets.append(len(conn))
            out.update({"points": as_list(b.points.astype(float)), "types": types,
                        "offsets": offsets, "connectivity": conn})
        elif name == "Patches" and b is not None:
            for j in range(b.n_blocks):
                out["patches"][b.get_block_name(j)] = int(b[j].n_cells)
    return out


def read_gmsh(path):
    import gmsh
    gmsh.initialize()
    gmsh.option.setNumber("General.Terminal", 0)
    try:
        gmsh.open(path)
        tags, coords, _ = gmsh.model.mesh.getNodes()
        elements = {}
        types, etags, enodes = gmsh.model.mesh.getElements()
        for t, e, n in zip(types, etags, enodes):
            k = len(n) // max(len(e), 1)
            for i, tag in enumerate(e):
                elements[str(int(tag))] = [int(t)] + [int(x) for x in n[i * k:(i + 1) * k]]
        groups = {}
        for dim, tag in gmsh.model.getPhysicalGroups():
            name = gmsh.model.getPhysicalName(dim, tag) or f"gmsh_physical_{dim}_{tag}"
            count = 0
            for ent in gmsh.model.getEntitiesForPhysicalGroup(dim, tag):
                _, et, _ = gmsh.model.mesh.getElements(dim, ent)
                count += sum(len(x) for x in et)
            groups[name] = count
        return {"nodes": {str(int(t)): [float(c) for c in coords[3 * i:3 * i + 3]] for i, t in enumerate(tags)},
                "elements": elements, "groups": groups}
    finally:
        gmsh.finalize()


def read_fluent(path):
    import numpy as np
    import vtk
    from vtk.util.numpy_support import vtk_to_numpy
    reader = vtk.vtkFLUENTReader()
    reader.SetFileName(path)
    reader.Update()
    out = reader.GetOutput()
    blocks = []
    points = []
    for i in range(out.GetNumberOfBlocks()):
        b = out.GetBlock(i)
        if b is None:
            continue
        name = out.GetMetaData(i).Get(vtk.vtkCompositeDataSet.NAME())
        pts = vtk_to_numpy(b.GetPoints().GetData()).astype(float) if b.GetPoints() else np.zeros((0, 3))
        if len(points) == 0:
            points = as_list(pts)
        n = b.GetNumberOfCells()
        types = [b.GetCellType(j) for j in range(n)]
        conn, offsets = [], [0]
        for j in range(n):
            ids = b.GetCell(j).GetPointIds()
            conn.extend(ids.GetId(k) for k in range(ids.GetNumberOfIds()))
            offsets.append(len(conn))
        sizes = []
        if n and b.GetCell(0).GetCellDimension() == 3:
            q = vtk.vtkMeshQuality()
            q.SetInputData(b)
            for setter in ("SetTetQualityMeasureToVolume", "SetHexQualityMeasureToVolume",
                           "SetWedgeQualityMeasureToVolume", "SetPyramidQualityMeasureToVolume"):
                getattr(q, setter)()
            q.Update()
            sizes = as_list(vtk_to_numpy(q.GetOutput().GetCellData().GetArray("Quality")))
        elif n and b.GetCell(0).GetCellDimension() == 2:
            for j in range(n):
                c = pts[conn[offsets[j]:offsets[j + 1]]]
                x, y = c[:, 0], c[:, 1]
                sizes.append(float(0.5 * np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y)))
        blocks.append({"name": name, "types": types, "offsets": offsets,
                       "connectivity": conn, "sizes": sizes})
    return {"points": points, "blocks": blocks}


def read_openfoam(path):
    """vtkOpenFOAMReader (through pyvista) on a case's .foam file: the internal
    mesh's points and cells (polyhedra not decomposed), each cell's volume, and
    each patch's face count."""
    import pyvista as pv
    reader = pv.OpenFOAMReader(path)
    try:  # VTK 9.3 and later keep polyhedra whole and dropped the switch
        reader.decompose_polyhedra = False
    except AttributeError:
        pass
    reader.enable_all_patch_arrays()
    out = reader.read()
    internal = out["internalMesh"]
    conn, offsets, types = [], [0], []
    for j in range(internal.n_cells):
        cell = internal.get_cell(j)
        types.append(int(cell.type))
        conn.extend(int(k) for k in cell.point_ids)
        offsets.append(len(conn))
    volumes = as_list(internal.compute_cell_sizes(length=False, area=False, volume=True)
                      .cell_data["Volume"])
    patches = {}
    if "boundary" in out.keys():
        b = out["boundary"]
        for name in b.keys():
            patches[name] = int(b[name].n_cells)
    return {"points": as_list(internal.points), "types": types, "offsets": offsets,
            "connectivity": conn, "volumes": volumes, "patches": patches}


SCIPY_KERNELS = {"linear": "linear", "cubic": "cubic", "quintic": "quintic",
                 "tps": "thin_plate_spline", "mq": "multiquadric", "imq": "inverse_multiquadric",
                 "iq": "inverse_quadratic", "gaussian": "gaussian"}


def wendland(name, r, radius):
    import numpy as np
    q = r / radius
    s = np.clip(1.0 - q, 0.0, None)
    if name == "wendland-c0":
        return s ** 2
    if name == "wendland-c2":
        return s ** 4 * (4 * q + 1)
    if name == "wendland-c4":
        return s ** 6 * (35 * q ** 2 + 18 * q + 3) / 3
    return s ** 8 * (32 * q ** 3 + 25 * q ** 2 + 8 * q + 1)


def delaunay_cases(path):
    """scipy's Delaunay (qhull) of each case's points, its simplices as sorted corner
    lists, the hull's volume, and LinearNDInterpolator's field at the targets."""
    import numpy as np
    from scipy.interpolate import LinearNDInterpolator
    from scipy.spatial import ConvexHull, Delaunay
    out = []
    for c in json.load(open(path)):
        dim = c["dim"]
        y = np.array(c["points"], float)[:, :dim]
        t = Delaunay(y)
        f = LinearNDInterpolator(t, np.array(c["values"], float))
        out.append({
            "simplices": sorted(sorted(int(v) for v in s) for s in t.simplices),
            "hull_volume": float(ConvexHull(y).volume),
            "field": as_list(f(np.array(c["targets"], float)[:, :dim])),
        })
    return out


def rbf_cases(path):
    import warnings
    import numpy as np
    from scipy.interpolate import RBFInterpolator
    from scipy.spatial.distance import cdist
    cases = json.load(open(path))
    out = []
    for c in cases:
        y = np.array(c["sources"], float)
        d = np.array(c["displacements"], float)
        x = np.array(c["targets"], float)
        if c["kernel"] in SCIPY_KERNELS:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                f = RBFInterpolator(y, d, kernel=SCIPY_KERNELS[c["kernel"]], epsilon=c["epsilon"],
                                    degree=c["degree"])
            out.append(as_list(f(x)))
        else:
            # Wendland: phi(|y_i - y_j|), polynomial 1, x, y[, z] (degree 1) or 1.
            m = wendland(c["kernel"], cdist(y, y), c["radius"])
            n, dim = y.shape
            if c["degree"] == 1:
                p = np.hstack([np.ones((n, 1)), y])
            elif c["degree"] == 0:
                p = np.ones((n, 1))
            else:
                p = np.zeros((n, 0))
            k = p.shape[1]
            a = np.block([[m, p], [p.T, np.zeros((k, k))]])
            sol = np.linalg.solve(a, np.vstack([d, np.zeros((k, d.shape[1]))]))
            mx = wendland(c["kernel"], cdist(x, y), c["radius"])
            px = np.hstack([np.ones((len(x), 1)), x])[:, :k] if k else np.zeros((len(x), 0))
            out.append(as_list(mx @ sol[:n] + px @ sol[n:]))
    return out


def ffd_cases(path):
    """Free-form deformation by its formula (Sederberg and Parry): each box's local
    coordinates by numpy's solve, Bernstein polynomials from math.comb, B-splines
    from scipy's design matrix on clamped uniform knots; displacements summed over
    the boxes that hold a point."""
    import math
    import numpy as np
    from scipy.interpolate import BSpline
    case = json.load(open(path))
    x = np.array(case["points"], float)
    total = np.zeros_like(x)
    for b in case["boxes"]:
        axes = np.array(b["axes"], float)
        axes = axes / np.linalg.norm(axes, axis=1)[:, None]
        m = (axes * np.array(b["lengths"], float)[:, None]).T
        local = np.linalg.solve(m, (x - np.array(b["origin"], float)).T).T
        inside = np.all((local >= -1e-12) & (local <= 1 + 1e-12), axis=1)
        local = np.clip(local, 0.0, 1.0)
        degrees = b["lattice"]
        basis = []
        for k, l in enumerate(degrees):
            s = local[:, k]
            if b.get("blending", "bernstein") == "bernstein":
                basis.append(np.stack([math.comb(l, i) * s**i * (1 - s)**(l - i)
                                       for i in range(l + 1)], axis=1))
            else:
                p = min(3, l)
                if p == 0:
                    basis.append(np.ones((len(s), 1)))
                    continue
                interior = np.linspace(0, 1, l - p + 2)[1:-1]
                t = np.concatenate([np.zeros(p + 1), interior, np.ones(p + 1)])
                basis.append(BSpline.design_matrix(s, t, p).toarray())
        moves = np.zeros((degrees[0] + 1, degrees[1] + 1, degrees[2] + 1, 3))
        for mv in b["moves"]:
            i, j, k = mv["at"]
            moves[i, j, k] += mv["by"]
        d = np.einsum("ni,nj,nk,ijkc->nc", basis[0], basis[1], basis[2], moves)
        total += np.where(inside[:, None], d, 0.0)
    return as_list(total)


def pygem_ffd(path):
    """PyGeM's FFD (mathLab's; distributed from its repository, not a package
    registry, so often absent) on one Bernstein box turned by `rot_angle` (degrees
    about x, y, z, PyGeM's convention): its weights are each control point's move in
    the box's frame over the box's lengths. None when PyGeM cannot be imported (the
    registry's `pygem` is another project, without FFD)."""
    import numpy as np
    try:
        from pygem import FFD
    except Exception:
        return None
    case = json.load(open(path))
    b = case["box"]
    ffd = FFD([l + 1 for l in b["lattice"]])
    ffd.box_origin = np.array(b["origin"], float)
    ffd.box_length = np.array(b["lengths"], float)
    ffd.rot_angle = np.array(b["rot_angle"], float)
    turn = ffd.rotation_matrix
    for mv in b["moves"]:
        w = turn.T @ np.array(mv["by"], float) / ffd.box_length
        i, j, k = mv["at"]
        ffd.array_mu_x[i, j, k] += w[0]
        ffd.array_mu_y[i, j, k] += w[1]
        ffd.array_mu_z[i, j, k] += w[2]
    return as_list(ffd(np.array(case["points"], float)))


VTK_SHAPES = {5: "Triangle", 9: "Quad", 10: "Tet", 14: "Pyramid", 13: "Wedge", 12: "Hex"}


def quality_all(path):
    """Every vtkMeshQuality measure for every cell type present in the file."""
    import re
    import numpy as np
    import pyvista as pv
    import vtk
    mesh = pv.read(path)
    if not isinstance(mesh, pv.UnstructuredGrid):
        mesh = mesh.cast_to_unstructured_grid()
    types = np.asarray(mesh.celltypes)
    measures = {}
    for attr in dir(vtk.vtkMeshQuality):
        m = re.match(r"Set(Triangle|Quad|Tet|Pyramid|Wedge|Hex)QualityMeasureTo(\w+)$", attr)
        if m:
            name = re.sub(r"([a-z])([A-Z])", r"\1_\2", m.group(2)).lower()
            measures.setdefault(m.group(1), []).append((name, attr))
    out = {}
    for code, shape in VTK_SHAPES.items():
        cells = np.flatnonzero(types == code)
        if len(cells) == 0:
            continue
        values = {}
        for name, setter in measures[shape]:
            q = vtk.vtkMeshQuality()
            q.AddObserver(vtk.vtkCommand.WarningEvent, lambda *_: None)
            q.SetInputData(mesh)
            getattr(q, setter)()
            q.Update()
            arr = np.asarray(pv.wrap(q.GetOutput()).cell_data["Quality"], dtype=float)[cells]
            values[name] = [None if not np.isfinite(v) else float(v) for v in arr]
        out[shape] = {"cells": cells.tolist(), "values": values}
    return out


def vtk_xml(out):
    """Files as VTK itself writes them, in each of its XML modes."""
    import numpy as np
    import pyvista as pv
    import vtk
    os.makedirs(out, exist_ok=True)
    rng = np.random.default_rng(5)
    x, y, z = np.meshgrid(np.arange(5.0), np.arange(4.0), np.arange(3.0), indexing="ij")
    hexes = pv.StructuredGrid(x, y, z).cast_to_unstructured_grid()
    hexes.points = hexes.points + rng.uniform(-0.1, 0.1, hexes.points.shape)
    hexes.point_data["temperature"] = rng.uniform(size=hexes.n_points)
    hexes.cell_data["zone"] = np.arange(hexes.n_cells, dtype=np.int32)
    pts = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [0, 0, 1], [1, 0, 1], [1, 1, 1],
                    [0, 1, 1], [0.5, 0.5, 2], [2, 0, 0], [2, 1, 0]], float)
    mixed = pv.UnstructuredGrid({pv.CellType.HEXAHEDRON: np.array([[0, 1, 2, 3, 4, 5, 6, 7]]),
                                 pv.CellType.PYRAMID: np.array([[4, 5, 6, 7, 8]]),
                                 pv.CellType.WEDGE: np.array([[1, 9, 2, 5, 10, 6]]),
                                 pv.CellType.TETRA: np.array([[9, 10, 2, 1]])}, pts)
    mixed.point_data["velocity"] = rng.uniform(size=(mixed.n_points, 3))
    surface = pv.Sphere(theta_resolution=8, phi_resolution=6)
    paths = []
    for name, grid in [("hexes", hexes), ("mixed", mixed)]:
        for mode in ["binary", "appended-raw", "appended-base64", "ascii"]:
            for zlib in ([True, False] if mode != "ascii" else [False]):
                for header in (["UInt32", "UInt64"] if mode != "ascii" else ["UInt32"]):
                    w = vtk.vtkXMLUnstructuredGridWriter()
                    path = os.path.join(out, f"{name}_{mode}_{'zlib' if zlib else 'none'}_{header}.vtu")
                    w.SetFileName(path)
                    w.SetInputData(grid)
                    {"binary": w.SetDataModeToBinary, "ascii": w.SetDataModeToAscii}.get(mode, w.SetDataModeToAppended)()
                    w.SetEncodeAppendedData(1 if mode == "appended-base64" else 0)
                    (w.SetCompressorTypeToZLib if zlib else w.SetCompressorTypeToNone)()
                    getattr(w, "SetHeaderTypeTo" + header)()
                    w.Write()
                    paths.append(path)
        for binary in [True, False]:
            path = os.path.join(out, f"{name}_legacy_{'binary' if binary else 'ascii'}.vtk")
            grid.save(path, binary=binary)
            paths.append(path)
    def three_modes(writer, data, stem, ext):
        for mode in ["binary", "appended-raw", "ascii"]:
            w = writer()
            path = os.path.join(out, f"{stem}_{mode}.{ext}")
            w.SetFileName(path)
            w.SetInputData(data)
            {"binary": w.SetDataModeToBinary, "ascii": w.SetDataModeToAscii}.get(mode, w.SetDataModeToAppended)()
            w.SetEncodeAppendedData(0)
            w.Write()
            paths.append(path)

    three_modes(vtk.vtkXMLPolyDataWriter, surface, "sphere", "vtp")
    # A structured grid: .vts in three modes and legacy STRUCTURED_GRID.
    lattice = pv.StructuredGrid(x, y, z)
    lattice.points = lattice.points + rng.uniform(-0.1, 0.1, lattice.points.shape)
    lattice.point_data["temperature"] = rng.uniform(size=lattice.n_points)
    lattice.cell_data["zone"] = np.arange(lattice.n_cells, dtype=np.int32)
    three_modes(vtk.vtkXMLStructuredGridWriter, lattice, "lattice", "vts")
    for binary in [True, False]:
        path = os.path.join(out, f"lattice_legacy_{'binary' if binary else 'ascii'}.vtk")
        lattice.save(path, binary=binary)
        paths.append(path)
    # A rectilinear grid and an image (its extent not starting at 0, its direction
    # turned): .vtr / .vti in three modes, legacy RECTILINEAR_GRID / STRUCTURED_POINTS.
    rect = pv.RectilinearGrid(np.array([0.0, 0.5, 2.0, 3.5, 4.0]), np.array([0.0, 1.0, 3.0, 3.2]),
                              np.array([-1.0, 0.0, 2.5]))
    image = vtk.vtkImageData()
    image.SetExtent(2, 6, -1, 2, 0, 2)
    image.SetOrigin(1.0, -2.0, 0.5)
    image.SetSpacing(0.5, 2.0, 1.5)
    image.SetDirectionMatrix(0.0, -1.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0)
    image = pv.wrap(image)
    for grid in (rect, image):
        grid.point_data["temperature"] = rng.uniform(size=grid.n_points)
        grid.cell_data["zone"] = np.arange(grid.n_cells, dtype=np.int32)
    three_modes(vtk.vtkXMLRectilinearGridWriter, rect, "rectilinear", "vtr")
    three_modes(vtk.vtkXMLImageDataWriter, image, "image", "vti")
    # Legacy STRUCTURED_POINTS holds no direction nor extent: an upright image at 0.
    upright = pv.ImageData(dimensions=(5, 4, 3), spacing=(0.5, 2.0, 1.5), origin=(1.0, -2.0, 0.5))
    upright.point_data["temperature"] = rng.uniform(size=upright.n_points)
    for name, grid in [("rectilinear", rect), ("image", upright)]:
        for binary in [True, False]:
            path = os.path.join(out, f"{name}_legacy_{'binary' if binary else 'ascii'}.vtk")
            grid.save(path, binary=binary)
            paths.append(path)
    return paths


def vtk_pvtu(out):
    """Parallel files as VTK writes them: an unstructured grid cut into three pieces
    by vtkExtractUnstructuredGridPiece, without and with a ghost level (its ghost
    cells flagged in vtkGhostType), and a sphere's polydata in two pieces."""
    import numpy as np
    import pyvista as pv
    import vtk
    os.makedirs(out, exist_ok=True)
    rng = np.random.default_rng(11)
    grid = pv.ImageData(dimensions=(7, 6, 5)).triangulate().cast_to_unstructured_grid()
    grid.points = grid.points + rng.uniform(-0.05, 0.05, grid.points.shape)
    grid.point_data["velocity"] = rng.uniform(size=(grid.n_points, 3))
    grid.cell_data["zone"] = np.arange(grid.n_cells, dtype=np.int32) % 5
    paths = []
    for ghost in (0, 1):
        piece = vtk.vtkExtractUnstructuredGridPiece()
        piece.SetInputData(grid)
        w = vtk.vtkXMLPUnstructuredGridWriter()
        w.SetInputConnection(piece.GetOutputPort())
        path = os.path.join(out, f"tets_ghost{ghost}.pvtu")
        w.SetFileName(path)
        w.SetNumberOfPieces(3)
        w.SetStartPiece(0)
        w.SetEndPiece(2)
        w.SetGhostLevel(ghost)
        w.Write()
        paths.append(path)
    sphere = pv.Sphere(theta_resolution=12, phi_resolution=8)
    sphere.point_data["height"] = np.asarray(sphere.points)[:, 2].copy()
    piece = vtk.vtkExtractPolyDataPiece()
    piece.SetInputData(sphere)
    w = vtk.vtkXMLPPolyDataWriter()
    w.SetInputConnection(piece.GetOutputPort())
    path = os.path.join(out, "sphere.pvtp")
    w.SetFileName(path)
    w.SetNumberOfPieces(2)
    w.SetStartPiece(0)
    w.SetEndPiece(1)
    w.Write()
    paths.append(path)
    return paths


def fem_case(path):
    """scikit-fem: P1/Q1 elasticity or Laplacian with prescribed displacements."""
    import numpy as np
    import skfem
    from skfem.models.elasticity import lame_parameters, linear_elasticity
    from skfem.models.poisson import laplace
    case = json.load(open(path))
    p = np.asarray(case["points"], float)
    dim = case["dim"]
    cells = np.asarray(case["cells"], int)
    kind = case["kind"]
    mesh_cls, elem = {"tri": (skfem.MeshTri, skfem.ElementTriP1), "quad": (skfem.MeshQuad, skfem.ElementQuad1),
                      "tet": (skfem.MeshTet, skfem.ElementTetP1), "hex": (skfem.MeshHex, skfem.ElementHex1)}[kind]
    if kind == "hex":
        # scikit-fem's hexahedron numbers its corners differently from VTK.
        cells = cells[:, [0, 1, 3, 4, 2, 5, 7, 6]]
    mesh = mesh_cls(p[:, :dim].T.copy(), cells.T.copy())
    nodes = np.asarray(case["nodes"], int)
    values = np.asarray(case["values"], float)[:, :dim]
    out = np.zeros((len(p), dim))
    if case["method"] == "elastic":
        basis = skfem.Basis(mesh, skfem.ElementVector(elem()))
        if "E_cells" in case:
            # Per-element E and nu: Lame fields, constant on each element.
            from skfem.helpers import ddot, eye, sym_grad, trace
            E = np.asarray(case["E_cells"], float)
            nu = np.asarray(case["nu_cells"], float)
            lam, mu = lame_parameters(E, nu)
            if dim == 2:
                lam = 2 * lam * mu / (lam + 2 * mu)
            zero = {"tri": skfem.ElementTriP0, "quad": skfem.ElementQuad0,
                    "tet": skfem.ElementTetP0, "hex": skfem.ElementHex0}[kind]
            basis0 = basis.with_element(zero())

            @skfem.BilinearForm
            def varying(u, v, w):
                e = sym_grad(u)
                return ddot(2.0 * w["mu"] * e + w["lam"] * eye(trace(e), e.shape[0]), sym_grad(v))

            K = skfem.asm(varying, basis, lam=basis0.interpolate(lam), mu=basis0.interpolate(mu))
        else:
            lam, mu = lame_parameters(case["E"], case["nu"])
            if dim == 2:
                lam = 2 * lam * mu / (lam + 2 * mu)
            K = skfem.asm(linear_elasticity(lam, mu), basis)
        x = np.zeros(K.shape[0])
        dofs = basis.nodal_dofs
        D = np.concatenate([dofs[c, nodes] for c in range(dim)])
        for c in range(dim):
            x[dofs[c, nodes]] = values[:, c]
        x = skfem.solve(*skfem.condense(K, x=x, D=D))
        for c in range(dim):
            out[:, c] = x[dofs[c]]
    else:
        basis = skfem.Basis(mesh, elem())
        K = skfem.asm(laplace, basis)
        for c in range(dim):
            x = np.zeros(K.shape[0])
            x[basis.nodal_dofs[0, nodes]] = values[:, c]
            x = skfem.solve(*skfem.condense(K, x=x, D=basis.nodal_dofs[0, nodes]))
            out[:, c] = x[basis.nodal_dofs[0]]
    return {"displacements": out.tolist()}


def read_trimesh(path):
    import pygltflib
    import trimesh
    m = trimesh.load(path, force="mesh", process=False)
    g = pygltflib.GLTF2().load(path)
    return {"vertices": as_list(m.vertices), "faces": as_list(m.faces),
            "accessor_counts": [a.count for a in g.accessors]}


def trimesh_scene(out):
    import numpy as np
    import trimesh
    scene = trimesh.Scene()
    ico = trimesh.creation.icosphere(subdivisions=1)
    m = trimesh.transformations.compose_matrix(scale=[2, 2, 2], angles=[0.3, 0.2, 0.1], translate=[1, 2, 3])
    scene.add_geometry(ico, node_name="ico", geom_name="ico", transform=m)
    scene.add_geometry(trimesh.creation.box(extents=[1, 2, 3]), node_name="box", geom_name="box")
    scene.export(out)
    world = scene.dump(concatenate=True)
    return {"vertices": as_list(np.asarray(world.vertices)), "faces": int(len(world.faces)),
            "bounds": as_list(world.bounds)}


def main():
    cmd, args = sys.argv[1], sys.argv[2:]
    if cmd == "gmsh-decks":
        print(json.dumps(gmsh_decks(args[0])))
        return
    if cmd == "vtk-xml":
        print(json.dumps(vtk_xml(args[0])))
        return
    if cmd == "vtk-pvtu":
        print(json.dumps(vtk_pvtu(args[0])))
        return
    if cmd == "vtk-stl":
        import pyvista as pv
        surf = pv.read(args[0]).extract_surface().triangulate()
        surf.save(args[1], binary=args[2] == "1")
        print(json.dumps({"triangles": int(surf.n_cells)}))
        return
    if cmd == "vtk-obj":
        import pyvista as pv
        surf = pv.read(args[0]).extract_surface()
        surf.save(args[1])
        print(json.dumps({"cells": int(surf.n_cells), "points": int(surf.n_points)}))
        return
    if cmd == "trimesh-scene":
        print(json.dumps(trimesh_scene(args[0])))
        return
    if cmd == "quality":
        import pyvista as pv
        mesh = pv.read(args[0])
        out = {}
        for m in args[1:]:
            q = mesh.cell_quality(m)
            out[m] = as_list(q.cell_data[m])
        print(json.dumps(out))
        return
    if cmd == "quality-all":
        print(json.dumps({p: quality_all(p) for p in args}))
        return
    if cmd == "fem":
        print(json.dumps(fem_case(args[0])))
        return
    if cmd == "rbf":
        print(json.dumps(rbf_cases(args[0])))
        return
    if cmd == "delaunay":
        print(json.dumps(delaunay_cases(args[0])))
        return
    if cmd == "ffd":
        print(json.dumps(ffd_cases(args[0])))
        return
    if cmd == "pygem-ffd":
        print(json.dumps(pygem_ffd(args[0])))
        return
    if cmd == "gmsh-cgns":
        print(json.dumps(gmsh_cgns(args[0])))
        return
    if cmd == "gmsh-inp":
        print(json.dumps(gmsh_inp(args[0])))
        return
    if cmd == "gmsh-su2":
        print(json.dumps(gmsh_su2(args[0])))
        return
    if cmd == "gmsh-msh":
        print(json.dumps(gmsh_msh(args[0])))
        return
    reader = {"pyvista": read_pyvista, "meshio": read_meshio, "nastran": read_nastran,
              "nastran-xref": nastran_xref, "gmsh": read_gmsh, "trimesh": read_trimesh, "fluent": read_fluent,
              "openfoam": read_openfoam, "cgns-vtk": read_cgns_vtk}[cmd]
    out = {}
    import contextlib
    for path in args:
        try:
            # Readers that print (pyNastran's "problem adding ...") keep stdout JSON.
            with contextlib.redirect_stdout(sys.stderr):
                out[path] = reader(path)
        except BaseException as e:  # meshio calls sys.exit on some files; report them all
            out[path] = {"error": f"{type(e).__name__}: {e}"}
    json.dump(out, sys.stdout)


if __name__ == "__main__":
    main()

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
"""
import json
import os
import sys


def as_list(a):
    import numpy as np
    return np.asarray(a).ravel().tolist()


def read_pyvista(path):
    import numpy as np
    import pyvista as pv
    mesh = pv.read(path)
    if not isinstance(mesh, pv.UnstructuredGrid):
        mesh = mesh.cast_to_unstructured_grid()
    types = np.asarray(mesh.celltypes)
    offsets = np.asarray(mesh.offset)
    conn = np.asarray(mesh.cell_connectivity)
    return {
        "points": as_list(mesh.points.astype(float)),
        "types": as_list(types),
        "offsets": as_list(offsets),
        "connectivity": as_list(conn),
        "point_data": {k: as_list(mesh.point_data[k]) for k in mesh.point_data.keys()},
        "cell_data": {k: as_list(mesh.cell_data[k]) for k in mesh.cell_data.keys()},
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
    return {
        "points": as_list(m.points.astype(float)),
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
    return {"nodes": nodes, "card_count": {k: int(v) for k, v in model.card_count.items()}}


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


def main():
    cmd, args = sys.argv[1], sys.argv[2:]
    if cmd == "gmsh-decks":
        print(json.dumps(gmsh_decks(args[0])))
        return
    reader = {"pyvista": read_pyvista, "meshio": read_meshio, "nastran": read_nastran}[cmd]
    out = {}
    for path in args:
        try:
            out[path] = reader(path)
        except BaseException as e:  # meshio calls sys.exit on some files; report them all
            out[path] = {"error": f"{type(e).__name__}: {e}"}
    json.dump(out, sys.stdout)


if __name__ == "__main__":
    main()

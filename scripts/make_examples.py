#!/usr/bin/env python3
"""Generate the meshes in examples/ with gmsh (run from examples/: python ../scripts/make_examples.py)."""
import gmsh, sys, math
def start():
    gmsh.initialize(); gmsh.option.setNumber("General.Terminal", 0)
def finish(path):
    gmsh.option.setNumber("Mesh.MshFileVersion", 4.1)
    gmsh.write(path); gmsh.finalize()

# hole2d: unit square, hole of radius 0.15 with 12 nodes on it.
start()
r = gmsh.model.occ.addRectangle(0, 0, 0, 1, 1)
d = gmsh.model.occ.addDisk(0.5, 0.5, 0, 0.15, 0.15)
gmsh.model.occ.cut([(2, r)], [(2, d)])
gmsh.model.occ.synchronize()
for dim, tag in gmsh.model.getEntities(1):
    xmin, ymin, _, xmax, ymax, _ = gmsh.model.getBoundingBox(dim, tag)
    if xmax - xmin < 0.5:  # the hole
        gmsh.model.mesh.setTransfiniteCurve(tag, 13)
gmsh.option.setNumber("Mesh.MeshSizeMax", 0.06)
gmsh.model.addPhysicalGroup(2, [1], 1, "plate")
gmsh.model.mesh.generate(2)
finish("hole2d/plate_with_hole.msh")

# sphere_shell: shell between r = 0.5 and r = 1.
start()
a = gmsh.model.occ.addSphere(0, 0, 0, 1)
b = gmsh.model.occ.addSphere(0, 0, 0, 0.5)
gmsh.model.occ.cut([(3, a)], [(3, b)])
gmsh.model.occ.synchronize()
gmsh.option.setNumber("Mesh.MeshSizeMax", 0.2)
gmsh.model.addPhysicalGroup(3, [1], 1, "shell")
gmsh.model.mesh.generate(3)
finish("sphere_shell/shell.msh")

# hole3d: unit cube with a spherical cavity of radius 0.2 at its centre.
start()
a = gmsh.model.occ.addBox(0, 0, 0, 1, 1, 1)
b = gmsh.model.occ.addSphere(0.5, 0.5, 0.5, 0.2)
gmsh.model.occ.cut([(3, a)], [(3, b)])
gmsh.model.occ.synchronize()
gmsh.option.setNumber("Mesh.MeshSizeMax", 0.12)
gmsh.model.addPhysicalGroup(3, [1], 1, "block")
gmsh.model.mesh.generate(3)
finish("hole3d/block_with_cavity.msh")

# cylinder_slide: cylinder r = 1, h = 1 with an off-centre hole r = 0.2 at x = 0.3.
start()
a = gmsh.model.occ.addCylinder(0, 0, 0, 0, 0, 1, 1)
b = gmsh.model.occ.addCylinder(0.3, 0, 0, 0, 0, 1, 0.2)
gmsh.model.occ.cut([(3, a)], [(3, b)])
gmsh.model.occ.synchronize()
gmsh.option.setNumber("Mesh.MeshSizeMax", 0.15)
gmsh.model.addPhysicalGroup(3, [1], 1, "cylinder")
gmsh.model.mesh.generate(3)
finish("cylinder_slide/cylinder_with_hole.msh")

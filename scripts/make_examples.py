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

# rotating_block, unstructured: the survey's 4 x 1 (x 1) block in a 20-wide box, as
# gmsh meshes it: sizes graded from `near` on the block to `far` 6 units out.
def graded(dim, near, far):
    block = [t for d, t in gmsh.model.getEntities(dim - 1)
             if max(abs(v) for v in gmsh.model.getBoundingBox(d, t)) < 5]
    f = gmsh.model.mesh.field
    f.add("Distance", 1)
    f.setNumbers(1, "CurvesList" if dim == 2 else "SurfacesList", block)
    f.add("Threshold", 2)
    f.setNumber(2, "InField", 1)
    f.setNumber(2, "SizeMin", near)
    f.setNumber(2, "SizeMax", far)
    f.setNumber(2, "DistMin", 0.0)
    f.setNumber(2, "DistMax", 6.0)
    f.setAsBackgroundMesh(2)
    for o in ["Mesh.MeshSizeExtendFromBoundary", "Mesh.MeshSizeFromPoints", "Mesh.MeshSizeFromCurvature"]:
        gmsh.option.setNumber(o, 0)
start()
r = gmsh.model.occ.addRectangle(-10, -10, 0, 20, 20)
b = gmsh.model.occ.addRectangle(-2, -0.5, 0, 4, 1)
gmsh.model.occ.cut([(2, r)], [(2, b)])
gmsh.model.occ.synchronize()
graded(2, 0.1, 1.0)
gmsh.model.addPhysicalGroup(2, [1], 1, "box")
gmsh.model.mesh.generate(2)
finish("rotating_block/block2d_tri.msh")
start()
r = gmsh.model.occ.addBox(-10, -10, -10, 20, 20, 20)
b = gmsh.model.occ.addBox(-2, -0.5, -0.5, 4, 1, 1)
gmsh.model.occ.cut([(3, r)], [(3, b)])
gmsh.model.occ.synchronize()
graded(3, 0.15, 1.5)
gmsh.model.addPhysicalGroup(3, [1], 1, "box")
gmsh.model.mesh.generate(3)
finish("rotating_block/block3d_tet.msh")

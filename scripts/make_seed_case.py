#!/usr/bin/env python3
"""The small end of issue 22: the seed's own case, a deck that drives its own morph.

A unit box with a spherical hole (radius 0.2 at the centre), tetrahedra by gmsh
(18,549 nodes, 97,032 tetrahedra at the default --size, gmsh 4.15.2), written as a Nastran
deck in large-field GRID* cards with CTETRA, PSOLID and MAT1. Its case control asks
for SPC = 1: SPC1 1 holds the box's eight corners fixed and the sphere's nodes, and
SPCD 2 moves each sphere node by a rigid motion (0.05 along x and 10 degrees about
z through the centre), about 500 sources in all. Deterministic: the same gmsh
version gives the same deck.

  scripts/make_seed_case.py OUT_DIR [--size 0.036]
  target/release/meshmorph morph OUT_DIR/seed.bdf -o OUT_DIR/morphed.bdf --kernel cubic --report r.json

Run with the oracle venv (gmsh, numpy).
"""
import argparse
import math
import os

import gmsh
import numpy as np


def mesh_box_with_hole(size):
    gmsh.initialize()
    gmsh.option.setNumber("General.Terminal", 0)
    gmsh.option.setNumber("General.NumThreads", 1)
    gmsh.option.setNumber("Mesh.RandomSeed", 1)
    gmsh.model.add("seed")
    box = gmsh.model.occ.addBox(0, 0, 0, 1, 1, 1)
    ball = gmsh.model.occ.addSphere(0.5, 0.5, 0.5, 0.2)
    gmsh.model.occ.cut([(3, box)], [(3, ball)])
    gmsh.model.occ.synchronize()
    gmsh.option.setNumber("Mesh.MeshSizeMin", size)
    gmsh.option.setNumber("Mesh.MeshSizeMax", size)
    gmsh.model.mesh.generate(3)
    tags, coords, _ = gmsh.model.mesh.getNodes()
    points = coords.reshape(-1, 3)
    types, _, nodes = gmsh.model.mesh.getElements(3)
    tets = nodes[list(types).index(4)].reshape(-1, 4)
    gmsh.finalize()
    index = {int(t): k for k, t in enumerate(tags)}
    tets = np.vectorize(index.get)(tets)
    # Only the nodes the tetrahedra use, numbered from 1.
    used = np.unique(tets)
    renumber = np.full(len(points), -1)
    renumber[used] = np.arange(len(used))
    return points[used], renumber[tets]


def large(x):
    """A real in 16 columns, as large-field cards hold it."""
    return f"{x:16.9E}"


def write_deck(path, points, tets):
    centre = np.array([0.5, 0.5, 0.5])
    radius = np.linalg.norm(points - centre, axis=1)
    on_sphere = np.flatnonzero(np.abs(radius - 0.2) < 1e-6)
    on_face = (np.abs(points) < 1e-9) | (np.abs(points - 1) < 1e-9)
    corners = np.flatnonzero(on_face.sum(axis=1) == 3)
    angle = math.radians(10)
    c, s = math.cos(angle), math.sin(angle)
    with open(path, "w") as f:
        f.write("$ meshmorph: the seed's case (scripts/make_seed_case.py)\n")
        f.write("SOL 101\nCEND\nSPC = 1\nLOAD = 2\nBEGIN BULK\n")
        for k, (x, y, z) in enumerate(points, start=1):
            f.write(f"GRID*   {k:<16d}{0:<16d}{large(x)}{large(y)}\n*       {large(z)}\n")
        for k, t in enumerate(tets, start=1):
            a, b, cc, d = (int(v) + 1 for v in t)
            f.write(f"CTETRA  {k:<8d}{1:<8d}{a:<8d}{b:<8d}{cc:<8d}{d:<8d}\n")
        f.write("PSOLID  1       1\nMAT1    1       7.0+4           .33\n")
        held = np.concatenate([corners, on_sphere]) + 1
        for i in range(0, len(held), 6):
            ids = "".join(f"{int(g):<8d}" for g in held[i:i + 6])
            f.write(f"SPC1    1       123     {ids}\n")
        for g in on_sphere:
            x, y, z = points[g] - centre
            move = np.array([c * x - s * y - x + 0.05, s * x + c * y - y, 0.0])
            for comp, v in enumerate(move, start=1):
                if abs(v) > 0:
                    f.write(f"SPCD*   {2:<16d}{int(g) + 1:<16d}{comp:<16d}{large(v)}\n*\n")
        f.write("ENDDATA\n")
    return len(corners), len(on_sphere)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("out")
    ap.add_argument("--size", type=float, default=0.036)
    a = ap.parse_args()
    os.makedirs(a.out, exist_ok=True)
    points, tets = mesh_box_with_hole(a.size)
    corners, sphere = write_deck(os.path.join(a.out, "seed.bdf"), points, tets)
    print(f"{len(points)} nodes, {len(tets)} tetrahedra, {corners} corners fixed, "
          f"{sphere} sphere nodes moved: {corners + sphere} sources")


if __name__ == "__main__":
    main()

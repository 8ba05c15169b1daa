#!/usr/bin/env python3
"""Elasticity and Laplacian morph benchmark: meshmorph against scikit-fem.

A tet mesh (VTK's triangulation of a jittered N^3 voxel grid, 6 tets per voxel) is
written once as VTU; its bottom face (z = 0) is fixed and its top face translated.
meshmorph runs `meshmorph morph FILE -o OUT.vtu --method elastic|laplacian` as a whole
process (its solver chosen automatically: Cholesky up to 20,000 unknowns in 3D, else
block-Jacobi CG to 1e-10). scikit-fem runs in its own process: read the VTU with
meshio, P1 assembly, `condense`, scipy's sparse solver (`skfem.solve`, which is
`scipy.sparse.linalg.spsolve`), write the moved mesh. One run each; ratio =
scikit-fem / meshmorph.

  scripts/bench_fem.py [--sizes 30,56] [--methods elastic,laplacian] [--keep DIR]

Run from the repository root after `cargo build --release -p meshmorph`; uses the
oracle venv (scikit-fem is pinned there).
"""
import argparse
import os
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
PY = os.environ.get("MESHMORPH_ORACLE_PYTHON", os.path.join(ROOT, ".venv/bin/python"))
BIN = os.path.join(ROOT, "target/release/meshmorph")

MAKE = r"""
import sys, numpy as np, pyvista as pv
n, path = int(sys.argv[1]), sys.argv[2]
g = pv.ImageData(dimensions=(n + 1, n + 1, n + 1)).cast_to_unstructured_grid().triangulate()
rng = np.random.default_rng(3)
p = g.points.copy()
inner = (p > 0.5).all(axis=1) & (p < n - 0.5).all(axis=1)
p[inner] += rng.uniform(-0.15, 0.15, (inner.sum(), 3))
g.points = p
pv.UnstructuredGrid(g).save(path)
print(g.n_points, g.n_cells)
"""

SKFEM = r"""
import sys, numpy as np, meshio, skfem
from skfem.models.elasticity import lame_parameters, linear_elasticity
from skfem.models.poisson import laplace
path, method, out, top, dx, dy = sys.argv[1], sys.argv[2], sys.argv[3], float(sys.argv[4]), float(sys.argv[5]), float(sys.argv[6])
m = meshio.read(path)
p = m.points
t = m.cells_dict["tetra"]
mesh = skfem.MeshTet(p.T.copy(), t.T.copy())
bottom = np.flatnonzero(np.abs(p[:, 2]) < 1e-9)
upper = np.flatnonzero(np.abs(p[:, 2] - top) < 1e-9)
nodes = np.concatenate([bottom, upper])
vals = np.zeros((len(nodes), 3))
vals[len(bottom):, 0] = dx
vals[len(bottom):, 1] = dy
u = np.zeros((len(p), 3))
if method == "elastic":
    basis = skfem.Basis(mesh, skfem.ElementVector(skfem.ElementTetP1()))
    lam, mu = lame_parameters(1.0, 0.3)
    K = skfem.asm(linear_elasticity(lam, mu), basis)
    x = np.zeros(K.shape[0])
    dofs = basis.nodal_dofs
    D = np.concatenate([dofs[c, nodes] for c in range(3)])
    for c in range(3):
        x[dofs[c, nodes]] = vals[:, c]
    x = skfem.solve(*skfem.condense(K, x=x, D=D))
    for c in range(3):
        u[:, c] = x[dofs[c]]
else:
    basis = skfem.Basis(mesh, skfem.ElementTetP1())
    K = skfem.asm(laplace, basis)
    for c in range(3):
        x = np.zeros(K.shape[0])
        x[basis.nodal_dofs[0, nodes]] = vals[:, c]
        x = skfem.solve(*skfem.condense(K, x=x, D=basis.nodal_dofs[0, nodes]))
        u[:, c] = x[basis.nodal_dofs[0]]
meshio.write(out, meshio.Mesh(p + u, [("tetra", t)]))
"""


def timed(cmd):
    t = time.perf_counter()
    r = subprocess.run(cmd, capture_output=True, text=True)
    if r.returncode not in (0, 1):
        sys.exit(f"{cmd[0]} failed: {r.stderr[-2000:]}")
    return time.perf_counter() - t, r.stdout


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--sizes", default="30,56")
    ap.add_argument("--methods", default="elastic,laplacian")
    ap.add_argument("--keep")
    ap.add_argument("--skip-skfem-above", type=int, default=10**9,
                    help="run scikit-fem only up to this many nodes")
    a = ap.parse_args()
    folder = a.keep or tempfile.mkdtemp(prefix="bench-fem-")
    os.makedirs(folder, exist_ok=True)
    print(f"{'nodes':>9} {'tets':>9} {'method':<10} {'meshmorph s':>12} {'scikit-fem s':>13} {'ratio':>6}")
    for n in [int(s) for s in a.sizes.split(",")]:
        path = os.path.join(folder, f"tets{n}.vtu")
        if not os.path.exists(path):
            subprocess.run([PY, "-c", MAKE, str(n), path], check=True, capture_output=True)
        counts = subprocess.run([PY, "-c", "import pyvista as pv, sys; g = pv.read(sys.argv[1]); print(g.n_points, g.n_cells)", path],
                                capture_output=True, text=True, check=True).stdout.split()
        points, cells = int(counts[0]), int(counts[1])
        top, dx, dy = float(n), 0.02 * n, 0.01 * n
        spec = os.path.join(folder, f"motion{n}.toml")
        with open(spec, "w") as f:
            f.write(f"[[group]]\nselect = {{ plane = {{ point = [0, 0, 0], normal = [0, 0, 1], tolerance = 1e-9 }} }}\n"
                    f"motion = \"fixed\"\n[[group]]\nselect = {{ plane = {{ point = [0, 0, {top}], normal = [0, 0, 1], tolerance = 1e-9 }} }}\n"
                    f"motion = {{ translate = [{dx}, {dy}, 0] }}\n")
        for method in a.methods.split(","):
            ours, _ = timed([BIN, "morph", path, "-o", os.path.join(folder, f"o_{method}{n}.vtu"),
                             "--motion", spec, "--method", method, "--allow-inverted"])
            if points <= a.skip_skfem_above:
                theirs, _ = timed([PY, "-c", SKFEM, path, method, os.path.join(folder, f"s_{method}{n}.vtu"),
                                   str(top), str(dx), str(dy)])
                print(f"{points:>9} {cells:>9} {method:<10} {ours:>12.2f} {theirs:>13.2f} {theirs / ours:>6.1f}", flush=True)
            else:
                print(f"{points:>9} {cells:>9} {method:<10} {ours:>12.2f} {'(skipped)':>13} {'-':>6}", flush=True)


if __name__ == "__main__":
    main()

#!/usr/bin/env python3
"""Quality benchmark: meshmorph against VTK's vtkMeshQuality on the same meshes.

Two meshes are generated once as VTU, jittered so that no two cells are alike:
1,053,696 tetrahedra (VTK's triangulation of a 56^3 grid of voxels, 6 tets each)
and 1,000,000 hexahedra (a 100^3 structured grid). Then, in the same run:

* per measure, in process: VTK's vtkMeshQuality on the mesh already in memory
  (pyvista's reader; the filter's Update timed) against meshmorph's
  `cell_values` (benches/src/bin/quality_timing.rs, the mesh read once);
* whole process: `meshmorph audit FILE --metrics LIST --json OUT` against a Python
  process that reads the file with VTK and runs vtkMeshQuality for each measure
  of the list and takes the same statistics with numpy.

Medians of --repeat runs; ratio = VTK time / meshmorph time (above 1: meshmorph is
faster).

  scripts/bench_quality.py [--repeat 3] [--only tets|hexes] [--measures a,b,c]

Run from the repository root after `cargo build --release -p meshmorph
-p meshmorph-benches`; uses the oracle venv.
"""
import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
PY = os.environ.get("MESHMORPH_ORACLE_PYTHON", os.path.join(ROOT, ".venv/bin/python"))
BIN = os.path.join(ROOT, "target/release/meshmorph")
TIMING = os.path.join(ROOT, "target/release/quality_timing")

TET = ["scaled_jacobian", "aspect_ratio", "condition", "shape", "min_angle", "jacobian", "volume",
       "radius_ratio", "aspect_frobenius", "collapse_ratio", "equiangle_skew", "relative_size_squared"]
HEX = ["scaled_jacobian", "jacobian", "condition", "shape", "skew", "taper", "oddy", "stretch",
       "volume", "distortion", "max_aspect_frobenius", "relative_size_squared"]
VTK_NAME = {"tets": "Tet", "hexes": "Hex"}


def camel(name):
    return "".join(w.capitalize() for w in name.split("_"))


def make_meshes(folder):
    import numpy as np
    import pyvista as pv
    rng = np.random.default_rng(7)
    out = {}
    tets = pv.ImageData(dimensions=(57, 57, 57)).cast_to_unstructured_grid().triangulate()
    tets.points = tets.points + rng.uniform(-0.15, 0.15, tets.points.shape)
    out["tets"] = os.path.join(folder, "tets.vtu")
    pv.UnstructuredGrid(tets).save(out["tets"])
    # A structured grid, not ImageData: the latter casts to voxels, which
    # vtkMeshQuality skips.
    c = np.arange(101.0)
    x, y, z = np.meshgrid(c, c, c, indexing="ij")
    hexes = pv.StructuredGrid(x, y, z).cast_to_unstructured_grid()
    hexes.points = hexes.points + rng.uniform(-0.15, 0.15, hexes.points.shape)
    out["hexes"] = os.path.join(folder, "hexes.vtu")
    hexes.save(out["hexes"])
    return out


VTK_PER_MEASURE = r"""
import json, sys, time
import pyvista as pv, vtk
path, shape, repeat = sys.argv[1], sys.argv[2], int(sys.argv[3])
mesh = pv.read(path)
out = {"cells": mesh.n_cells, "measures": {}}
for name in sys.argv[4:]:
    times = []
    for _ in range(repeat):
        q = vtk.vtkMeshQuality()
        q.SetInputData(mesh)
        getattr(q, "Set%sQualityMeasureTo%s" % (shape, name))()
        t = time.perf_counter(); q.Update(); times.append(time.perf_counter() - t)
    times.sort()
    out["measures"][name] = times[len(times) // 2]
print(json.dumps(out))
"""

VTK_WHOLE = r"""
import json, sys
import numpy as np, pyvista as pv, vtk
path, shape, report = sys.argv[1], sys.argv[2], sys.argv[3]
mesh = pv.read(path)
stats = {}
for name in sys.argv[4:]:
    q = vtk.vtkMeshQuality()
    q.SetInputData(mesh)
    getattr(q, "Set%sQualityMeasureTo%s" % (shape, name))()
    q.Update()
    v = np.asarray(pv.wrap(q.GetOutput()).cell_data["Quality"])
    counts, edges = np.histogram(v, bins=20)
    stats[name] = {"min": float(v.min()), "max": float(v.max()), "mean": float(v.mean()),
                   "p": np.percentile(v, [1, 50, 99]).tolist(), "counts": counts.tolist()}
json.dump(stats, open(report, "w"))
"""


def timed(cmd):
    t = time.perf_counter()
    r = subprocess.run(cmd, capture_output=True, text=True)
    dt = time.perf_counter() - t
    if r.returncode not in (0, 1):
        sys.exit(f"{cmd[0]} failed ({r.returncode}): {r.stderr[-2000:]}")
    return dt, r.stdout


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--only", choices=["tets", "hexes"])
    ap.add_argument("--measures")
    ap.add_argument("--keep", help="folder for the generated meshes (reused when present)")
    a = ap.parse_args()
    folder = a.keep or tempfile.mkdtemp(prefix="bench-quality-")
    os.makedirs(folder, exist_ok=True)
    paths = {k: os.path.join(folder, f"{k}.vtu") for k in ("tets", "hexes")}
    if not all(os.path.exists(p) for p in paths.values()):
        print("generating meshes in", folder, file=sys.stderr)
        subprocess.run([PY, "-c", "import sys; sys.path.insert(0, %r); import bench_quality as b; b.make_meshes(%r)"
                        % (os.path.dirname(os.path.abspath(__file__)), folder)], check=True)
    rows = []
    for kind in ["tets", "hexes"]:
        if a.only and kind != a.only:
            continue
        path = paths[kind]
        measures = a.measures.split(",") if a.measures else (TET if kind == "tets" else HEX)
        shape = VTK_NAME[kind]
        ours = json.loads(timed([TIMING, path, str(a.repeat)] + measures)[1])
        theirs = json.loads(timed([PY, "-c", VTK_PER_MEASURE, path, shape, str(a.repeat)]
                                  + [camel(m) for m in measures])[1])
        print(f"\n{kind}: {ours['cells']} cells; per measure, in process (median of {a.repeat})")
        print(f"  {'measure':<24}{'meshmorph s':>12}{'VTK s':>10}{'ratio':>8}")
        for m in measures:
            o, t = ours["measures"][m], theirs["measures"][camel(m)]
            rows.append((kind, m, o, t))
            print(f"  {m:<24}{o:>12.4f}{t:>10.4f}{t / o:>8.1f}")
        total_o = sum(ours["measures"][m] for m in measures)
        total_t = sum(theirs["measures"][camel(m)] for m in measures)
        print(f"  {'all of the above':<24}{total_o:>12.4f}{total_t:>10.4f}{total_t / total_o:>8.1f}")
        whole_o, whole_t = [], []
        with tempfile.TemporaryDirectory() as tmp:
            for _ in range(a.repeat):
                whole_o.append(timed([BIN, "audit", path, "--metrics", ",".join(measures),
                                      "--json", os.path.join(tmp, "o.json")])[0])
                whole_t.append(timed([PY, "-c", VTK_WHOLE, path, shape, os.path.join(tmp, "t.json")]
                                     + [camel(m) for m in measures])[0])
        mo, mt = statistics.median(whole_o), statistics.median(whole_t)
        print(f"  whole process (read, {len(measures)} measures, statistics): meshmorph audit {mo:.2f} s, "
              f"VTK {mt:.2f} s, ratio {mt / mo:.1f}")


if __name__ == "__main__":
    main()

#!/usr/bin/env python3
"""Picture benchmark: `meshmorph render` against pyvista (VTK's OpenGL renderer,
off screen) drawing the same file to an 800x600 PNG.

Each side is one process that reads the file and writes the picture, so the times
are what a user waits for: meshmorph's whole command, and pyvista's read, add_mesh
and screenshot (its interpreter start and imports excluded, as they are not the
work). Inputs: the format benchmark's 1,000,000-hexahedron block (boundary drawn,
30,000 faces) and a 1000 x 1000 quad plate (1,000,000 faces drawn), written here.
Medians of --repeat runs; the ratio is pyvista's time over meshmorph's.

  scripts/bench_render.py [--repeat 3]

Run from the repository root after `cargo build --release`. Uses the oracle venv.
"""
import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
PY = os.environ.get("MESHMORPH_ORACLE_PYTHON", os.path.join(ROOT, ".venv/bin/python"))
BIN = os.path.join(ROOT, "target/release/meshmorph")
DATA = os.path.join(ROOT, "target/bench-data")


def plate(path, n):
    """n x n unit quads in z = 0 as a VTU (pyvista writes it)."""
    code = f"""
import numpy as np, pyvista as pv
g = pv.ImageData(dimensions=({n + 1}, {n + 1}, 1)).cast_to_unstructured_grid()
g.cell_data["v"] = np.arange(g.n_cells, dtype=float)
g.save({path!r})
"""
    subprocess.run([PY, "-c", code], check=True)


def time_meshmorph(path, out, repeat, extra):
    times = []
    for _ in range(repeat):
        t = time.perf_counter()
        subprocess.run([BIN, "--quiet", "render", path, "-o", out, "--size", "800x600", *extra],
                       check=True)
        times.append(time.perf_counter() - t)
    return statistics.median(times)


def time_pyvista(path, out, repeat, scalars):
    code = f"""
import sys, time
import pyvista as pv
t = time.perf_counter()
m = pv.read({path!r})
p = pv.Plotter(off_screen=True, window_size=(800, 600))
p.add_mesh(m, scalars={scalars!r})
p.screenshot({out!r})
print(time.perf_counter() - t)
"""
    times = []
    for _ in range(repeat):
        r = subprocess.run([PY, "-c", code], check=True, capture_output=True, text=True)
        times.append(float(r.stdout.strip().splitlines()[-1]))
    return statistics.median(times)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeat", type=int, default=3)
    a = ap.parse_args()
    hexes = os.path.join(DATA, "hex100_raw.vtu")
    if not os.path.exists(hexes):
        subprocess.run([PY, os.path.join(ROOT, "scripts/bench_formats.py"), "--only", "zzz"], check=True)
    quads = os.path.join(DATA, "plate1000.vtu")
    if not os.path.exists(quads):
        plate(quads, 1000)
    with tempfile.TemporaryDirectory() as tmp:
        print(f"{'case':<34} {'meshmorph s':>12} {'pyvista s':>10} {'ratio':>7}")
        for name, path, ours, scalars in [
            ("1M hexahedra, boundary, plain", hexes, [], None),
            ("1M quads, cell array v", quads, ["--color", "v"], "v"),
        ]:
            m = time_meshmorph(path, os.path.join(tmp, "m.png"), a.repeat, ours)
            p = time_pyvista(path, os.path.join(tmp, "p.png"), a.repeat, scalars)
            print(f"{name:<34} {m:>12.2f} {p:>10.2f} {p / m:>7.2f}")
            sys.stdout.flush()


if __name__ == "__main__":
    main()

#!/usr/bin/env python3
"""Python package benchmark: `meshmorph.read` of a 1,026,895-tetrahedron VTU (with
its points and cells handed to numpy) against `meshmorph info` on the same file
(the whole command) and against `meshio.read`, in the same run: the file as
pyvista writes it (inline base64, zlib-compressed: pyvista's default) and as meshmorph writes it by default
(inline base64).

The package is built as a release wheel (maturin) into target/bench-venv, beside
numpy and meshio at the oracle venv's versions, so the debug build the tests use
does not count. Medians of --repeat runs; each Python read in a fresh interpreter,
timed inside it (interpreter start and imports left out).

  scripts/bench_python.py [--repeat 3] [--read-only] [--evals 20] [--lattice 20] [--fresh N] [--ascii] [--deck]
  scripts/bench_python.py --morpher-only --lattice 42 --evals 100 --fresh 10

The Morpher part: --evals re-evaluations of one Morpher against --fresh fresh
morphs (default: as many) on a --lattice^3 grid of hexahedra whose boundary nodes
are the sources (42: 74,088 points, 10,088 sources); per-step medians are printed
too, so a run of fewer fresh morphs than evaluations compares step for step.

Run from the repository root after `cargo build --release`. Uses the oracle venv
for maturin and pyvista (which writes the input).
"""
import argparse
import os
import statistics
import subprocess
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
ORACLE = os.environ.get("MESHMORPH_ORACLE_PYTHON", os.path.join(ROOT, ".venv/bin/python"))
BIN = os.path.join(ROOT, "target/release/meshmorph")
DATA = os.path.join(ROOT, "target/bench-data")
VENV = os.path.join(ROOT, "target/bench-venv")
PY = os.path.join(VENV, "bin/python")


def setup():
    os.makedirs(DATA, exist_ok=True)
    tets = os.path.join(DATA, "tet1m.vtu")
    if not os.path.exists(tets):
        subprocess.run([ORACLE, "-c", f"""
import pyvista as pv
g = pv.ImageData(dimensions=(60, 60, 60)).triangulate()
g = g.cast_to_unstructured_grid() if not isinstance(g, pv.UnstructuredGrid) else g
g.save({tets!r})
print(g.n_cells, "tetrahedra")
"""], check=True)
    setup_venv()
    inline = os.path.join(DATA, "tet1m_base64.vtu")
    if not os.path.exists(inline):
        subprocess.run([BIN, "--quiet", "convert", tets, inline, "-O", "encoding=base64"],
                       check=True)
    return [tets, inline]


def setup_venv():
    """The release wheel, built and installed into the benchmark venv."""
    os.makedirs(DATA, exist_ok=True)
    wheels = os.path.join(ROOT, "target/wheels")
    subprocess.run([os.path.join(os.path.dirname(ORACLE), "maturin"), "build", "--release",
                    "--locked", "-q", "-m", os.path.join(ROOT, "python/Cargo.toml"), "-o", wheels],
                   check=True)
    if not os.path.exists(PY):
        subprocess.run([ORACLE, "-m", "venv", VENV], check=True)
        subprocess.run([PY, "-m", "pip", "install", "-q", "numpy==1.26.4", "meshio==5.3.5"],
                       check=True)
    wheel = sorted(os.path.join(wheels, w) for w in os.listdir(wheels) if w.endswith(".whl"))[-1]
    subprocess.run([PY, "-m", "pip", "install", "-q", "--force-reinstall", "--no-deps", wheel],
                   check=True)


def inner(code, repeat):
    times = []
    for _ in range(repeat):
        r = subprocess.run([PY, "-c", code], check=True, capture_output=True, text=True,
                           cwd="/")
        times.append(float(r.stdout.strip().splitlines()[-1]))
    return statistics.median(times)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--evals", type=int, default=20)
    ap.add_argument("--lattice", type=int, default=20)
    ap.add_argument("--fresh", type=int, default=None)
    ap.add_argument("--morpher-only", action="store_true")
    ap.add_argument("--read-only", action="store_true", help="the reads, not the Morpher")
    ap.add_argument("--ascii", action="store_true",
                    help="also the mesh as ASCII VTU (meshio's text path)")
    ap.add_argument("--deck", action="store_true",
                    help="also the same mesh as a Nastran deck (meshio parses it in Python)")
    a = ap.parse_args()
    if a.morpher_only:
        setup_venv()
        morpher(a.evals, a.lattice, a.fresh or a.evals)
        return
    print(f"{'file':<22} {'meshmorph info s':>17} {'meshmorph.read s':>17} {'meshio.read s':>14}"
          f" {'read / info':>12} {'meshio / read':>14}")
    files = setup()
    if a.ascii:
        text = os.path.join(DATA, "tet1m_ascii.vtu")
        if not os.path.exists(text):
            subprocess.run([BIN, "--quiet", "convert", files[0], text, "-O", "encoding=ascii"],
                           check=True)
        files.append(text)
    if a.deck:
        deck = os.path.join(DATA, "tet1m.bdf")
        if not os.path.exists(deck):
            subprocess.run([BIN, "--quiet", "convert", files[0], deck], check=True)
        files.append(deck)
    for tets in files:
        info = []
        for _ in range(a.repeat):
            t = time.perf_counter()
            subprocess.run([BIN, "info", tets], check=True, capture_output=True)
            info.append(time.perf_counter() - t)
        info = statistics.median(info)
        ours = inner(f"""
import time, meshmorph
t = time.perf_counter()
m = meshmorph.read({tets!r})
points, cells = m.points, m.cells
assert cells[-1][1].shape[1] == 4
print(time.perf_counter() - t)
""", a.repeat)
        theirs = inner(f"""
import time, meshio
t = time.perf_counter()
m = meshio.read({tets!r})
print(time.perf_counter() - t)
""", a.repeat)
        print(f"{os.path.basename(tets):<22} {info:>17.3f} {ours:>17.3f} {theirs:>14.3f}"
              f" {ours / info:>12.2f} {theirs / ours:>14.2f}")
    if not a.read_only:
        morpher(a.evals, a.lattice, a.fresh or a.evals)


def morpher(evals, lattice, fresh_count):
    """`evals` re-evaluations of one Morpher against `fresh_count` fresh morphs: a
    `lattice`^3 grid of hexahedra, its boundary nodes the sources, their
    displacements changing each time."""
    grid = os.path.join(DATA, f"lattice{lattice}.vtu")
    if not os.path.exists(grid):
        subprocess.run([ORACLE, "-c", f"""
import pyvista as pv
pv.ImageData(dimensions=({lattice}, {lattice}, {lattice})).cast_to_unstructured_grid().save({grid!r})
"""], check=True)
    code = f"""
import time, statistics, numpy as np, meshmorph
m = meshmorph.read({grid!r})
p = m.points
lo, hi = p.min(axis=0), p.max(axis=0)
sources = np.flatnonzero(((p == lo) | (p == hi)).any(axis=1))
def d(k):
    out = np.zeros((len(sources), 3))
    out[:, 2] = 0.1 * np.sin(p[sources, 0] * 0.3 + k)
    return out
t = time.perf_counter()
mo = meshmorph.Morpher(m, sources)
fit = time.perf_counter() - t
steps = []
for k in range({evals}):
    s = time.perf_counter()
    a = mo.morph(d(k))
    steps.append(time.perf_counter() - s)
again = time.perf_counter() - t
fresh = []
for k in range({fresh_count}):
    s = time.perf_counter()
    b, _ = meshmorph.morph(m, sources=sources, displacements=d(k))
    fresh.append(time.perf_counter() - s)
b, _ = meshmorph.morph(m, sources=sources, displacements=d({evals} - 1))
assert np.abs(a.points - b.points).max() < 1e-9
print(len(p), len(sources), fit, again, statistics.median(steps), sum(fresh), statistics.median(fresh))
"""
    r = subprocess.run([PY, "-c", code], check=True, capture_output=True, text=True, cwd="/")
    points, n, fit, again, step, fresh, fresh_step = r.stdout.split()
    fit, again, step, fresh, fresh_step = map(float, (fit, again, step, fresh, fresh_step))
    print(f"Morpher, {points} points, {n} sources: fit {fit:.2f} s, then {evals} evaluations, "
          f"{again:.2f} s in all with the fit (median step {step:.3f} s); {fresh_count} fresh "
          f"morphs {fresh:.2f} s (median {fresh_step:.2f} s); per step {fresh_step / step:.1f}x, "
          f"{evals} steps with the fit against {evals} fresh morphs at the median "
          f"{evals * fresh_step / again:.1f}x")


if __name__ == "__main__":
    main()

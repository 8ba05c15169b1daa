#!/usr/bin/env python3
"""The seed's case (issue 22's small end): a deck that drives its own morph,
meshmorph's whole process against a Python process doing the same job with meshio
and scipy.

The case is scripts/make_seed_case.py's (made in --case if it is not there).
meshmorph: `meshmorph morph seed.bdf -o out.bdf --kernel cubic --report r.json`,
the deck's SPC/SPCD nodes the sources, GRIDs rewritten in place. The peer: a
Python process that reads the deck with meshio, takes the same sources and
displacements from the SPC1/SPCD cards (parsed in the script: meshio keeps no
constraints), fits scipy's RBFInterpolator (cubic kernel, degree 1, as meshmorph
does) and evaluates it at every node, and writes the GRID* cards' new coordinates
into the deck's text (meshio's Nastran writer fails on these values: a field over
16 characters). Medians of
--repeat runs of each, interleaved; the ratio is peer / meshmorph.

  scripts/bench_seed.py [--case /tmp/seed] [--repeat 5]

Run from the repository root after `cargo build --release`; uses the oracle venv.
"""
import argparse
import json
import os
import statistics
import subprocess
import sys
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
PY = os.environ.get("MESHMORPH_ORACLE_PYTHON", os.path.join(ROOT, ".venv/bin/python"))
BIN = os.path.join(ROOT, "target/release/meshmorph")

PEER = r"""
import sys, time
import numpy as np, meshio
from scipy.interpolate import RBFInterpolator
deck, out = sys.argv[1], sys.argv[2]
t0 = time.perf_counter()
m = meshio.read(deck, file_format="nastran")
ids = {}
held, moved = set(), {}
with open(deck) as f:
    lines = f.read().splitlines()
i = 0
while i < len(lines):
    l = lines[i]
    if l.startswith("SPC1 "):
        held.update(int(l[k:k + 8]) for k in range(24, len(l), 8) if l[k:k + 8].strip())
    elif l.startswith("SPCD*"):
        g, c, v = int(l[24:40]), int(l[40:56]), float(l[56:72])
        moved.setdefault(g, [0.0, 0.0, 0.0])[c - 1] = v
        i += 1
    i += 1
t1 = time.perf_counter()
# GRID ids are 1..n in file order (the case numbers them so).
src = np.array(sorted(held)) - 1
disp = np.array([moved.get(g + 1, [0.0, 0.0, 0.0]) for g in src])
rbf = RBFInterpolator(m.points[src], disp, kernel="cubic", degree=1)
t2 = time.perf_counter()
d = rbf(m.points)
t3 = time.perf_counter()
p = m.points + d
# meshio's Nastran writer asserts on some of these reals (a field over 16
# characters), so the GRID* cards are rewritten in the text, 10 digits a field.
k = 0
for i, l in enumerate(lines):
    if l.startswith("GRID*"):
        x, y, z = p[k]
        lines[i] = f"{l[:40]}{x:16.9E}{y:16.9E}"
        lines[i + 1] = f"*       {z:16.9E}"
        k += 1
with open(out, "w") as f:
    f.write("\n".join(lines) + "\n")
t4 = time.perf_counter()
print(t1 - t0, t2 - t1, t3 - t2, t4 - t3)
"""


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--case", default="/tmp/seed")
    ap.add_argument("--repeat", type=int, default=5)
    a = ap.parse_args()
    deck = os.path.join(a.case, "seed.bdf")
    if not os.path.exists(deck):
        subprocess.run([PY, os.path.join(ROOT, "scripts/make_seed_case.py"), a.case], check=True)
    ours, theirs, phases, inner = [], [], [], []
    report = os.path.join(a.case, "r.json")
    for _ in range(a.repeat):
        t = time.perf_counter()
        subprocess.run([BIN, "--quiet", "morph", deck, "-o", os.path.join(a.case, "out.bdf"),
                        "--kernel", "cubic", "--report", report], check=True)
        ours.append(time.perf_counter() - t)
        phases.append(json.load(open(report))["seconds"])
        t = time.perf_counter()
        r = subprocess.run([PY, "-c", PEER, deck, os.path.join(a.case, "peer.bdf")],
                           check=True, capture_output=True, text=True)
        theirs.append(time.perf_counter() - t)
        inner.append([float(x) for x in r.stdout.split()])
    med = statistics.median
    print(f"meshmorph process {med(ours):.3f} s; phases (medians):",
          ", ".join(f"{k} {med(p[k] for p in phases):.3f}" for k in sorted(phases[0])))
    names = ["read", "fit", "evaluate", "write"]
    print(f"meshio + scipy process {med(theirs):.3f} s; inside it:",
          ", ".join(f"{n} {med(x[i] for x in inner):.3f}" for i, n in enumerate(names)))
    print(f"ratio (peer / meshmorph): {med(theirs) / med(ours):.1f}")
    # The same work: both decks' nodes where the other put them.
    check = ("import meshio, numpy as np, sys; r = lambda f: meshio.read(f, file_format='nastran').points; "
             "print(np.abs(r(sys.argv[1]) - r(sys.argv[2])).max())")
    r = subprocess.run([PY, "-c", check, os.path.join(a.case, "out.bdf"), os.path.join(a.case, "peer.bdf")],
                       check=True, capture_output=True, text=True)
    print(f"largest difference between the two decks' nodes: {float(r.stdout):.1e}")


if __name__ == "__main__":
    sys.exit(main())

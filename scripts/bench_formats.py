#!/usr/bin/env python3
"""Format benchmark: meshmorph against meshio, pyNastran and VTK on the same files.

Generates a structured block of N^3 hexahedra (default N=100: 1,000,000 cells,
1,030,301 nodes) once, as a small-field Nastran deck and as VTU files (inline base64,
which meshio reads, and appended raw, which VTK writes by default), then runs each
reader as its own process, several times, and prints medians of wall time, throughput
and peak resident memory, with the ratio to meshmorph.

  scripts/bench_formats.py [--n 100] [--repeat 3] [--peer-repeat 1] [--only TASK]

Run from the repository root after `cargo build --release` (with `--features
meshmorph/cgns` for the CGNS task). Uses the oracle venv.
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


def generate_deck(path, n):
    import numpy as np
    m = n + 1
    ids = np.arange(1, m ** 3 + 1)
    k, j, i = np.meshgrid(np.arange(m), np.arange(m), np.arange(m), indexing="ij")
    # Irregular spacing so that the reals need several digits.
    x = (i * 0.01 + 0.003 * np.sin(j * 0.7)).ravel()
    y = (j * 0.01 + 0.002 * np.cos(k * 0.3)).ravel()
    z = (k * 0.01 + 0.001 * np.sin(i * 1.1)).ravel()
    with open(path, "w") as f:
        f.write("SOL 101\nCEND\nBEGIN BULK\n")
        lines = [f"GRID    {g:8d}        {a:8.5f}{b:8.5f}{c:8.5f}\n" for g, a, b, c in zip(ids, x, y, z)]
        f.writelines(lines)
        del lines
        c = np.arange(n)
        K, J, I = np.meshgrid(c, c, c, indexing="ij")
        base = (K * m * m + J * m + I).ravel() + 1
        nodes = np.stack([base, base + 1, base + 1 + m, base + m,
                          base + m * m, base + m * m + 1, base + m * m + 1 + m, base + m * m + m], axis=1)
        out = []
        for e, row in enumerate(nodes, start=1):
            out.append("CHEXA   %8d       1%8d%8d%8d%8d%8d%8d+\n+       %8d%8d\n" % (e, *row))
            if len(out) >= 100000:
                f.writelines(out)
                out = []
        f.writelines(out)
        f.write("PSOLID         1       1\nMAT1           1  2.1+05             0.3\nENDDATA\n")


def timed_py(code, repeat):
    """Run Python code in a fresh interpreter; it prints the seconds of its own read."""
    cmd = [PY, "-c", code]
    times, inner, rss = [], [], []
    for _ in range(repeat):
        t = time.perf_counter()
        p = subprocess.run(["/usr/bin/time", "-f", "%M"] + cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
        times.append(time.perf_counter() - t)
        if p.returncode != 0:
            raise SystemExit(f"{code} failed: {p.stderr.decode()[-2000:]}")
        inner.append(float(p.stdout.decode().split()[-1]))
        rss.append(int(p.stderr.decode().split()[-1]) / 1024.0)
    return statistics.median(times), statistics.median(inner), max(rss)


def timed_bin(args, repeat):
    times, rss = [], []
    for _ in range(repeat):
        t = time.perf_counter()
        p = subprocess.run(["/usr/bin/time", "-f", "%M", BIN] + args, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
        times.append(time.perf_counter() - t)
        if p.returncode != 0:
            raise SystemExit(f"{args} failed: {p.stderr.decode()[-2000:]}")
        rss.append(int(p.stderr.decode().split()[-1]) / 1024.0)
    return statistics.median(times), max(rss), p.stdout.decode()


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--n", type=int, default=100)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--peer-repeat", type=int, default=1)
    ap.add_argument("--data", default=os.path.join(ROOT, "target/bench-data"))
    ap.add_argument("--only", action="append", default=[],
                    help="run only the tasks whose name contains this (repeatable), e.g. --only fluent")
    args = ap.parse_args()
    os.makedirs(args.data, exist_ok=True)
    n = args.n
    deck = os.path.join(args.data, f"hex{n}.bdf")
    vtu64 = os.path.join(args.data, f"hex{n}_base64.vtu")
    vturaw = os.path.join(args.data, f"hex{n}_raw.vtu")
    if not os.path.exists(deck):
        print(f"generating {deck}", file=sys.stderr)
        generate_deck(deck, n)
    for path, enc in [(vtu64, "base64"), (vturaw, "raw")]:
        if not os.path.exists(path):
            subprocess.run([BIN, "convert", deck, path, "-O", f"encoding={enc}"], check=True, stderr=subprocess.DEVNULL)
    cells = n ** 3
    # The mesh itself, as meshmorph holds it: points (24 bytes), node ids (8),
    # connectivity (8 x 8), element ids, property ids and the pid_1 cell set (8 each).
    mesh_mib = ((n + 1) ** 3 * (24 + 8) + cells * (8 * 8 + 8 + 8 + 8)) / 2 ** 20
    rows = []

    def size(p):
        if os.path.isdir(p):
            return sum(os.path.getsize(os.path.join(p, f)) for f in os.listdir(p)) / 1e6
        return os.path.getsize(p) / 1e6

    def wanted(task):
        return not args.only or any(o in task for o in args.only)

    def ours(task, args_, mb_path):
        if not wanted(task):
            return
        t, rss, _ = timed_bin(args_, args.repeat)
        rows.append((task, "meshmorph", t, t, size(mb_path), rss))

    def peer(task, tool, code, mb_path):
        if not wanted(task):
            return
        t, inner, rss = timed_py(code, args.peer_repeat)
        rows.append((task, tool, t, inner, size(mb_path), rss))

    out = os.path.join(args.data, "out")
    ours("nastran read", ["info", "--json", deck], deck)
    peer("nastran read", "meshio", f"import time,meshio; t=time.perf_counter(); m=meshio.read({deck!r}); print(time.perf_counter()-t)", deck)
    peer("nastran read", "pyNastran", "import time; from pyNastran.bdf.bdf import BDF; b=BDF(debug=None); b.log.level='error'; "
         f"t=time.perf_counter(); b.read_bdf({deck!r}, xref=False); print(time.perf_counter()-t)", deck)
    ours("vtu raw read", ["info", "--json", vturaw], vturaw)
    peer("vtu raw read", "VTK", "import time,vtk; r=vtk.vtkXMLUnstructuredGridReader(); r.SetFileName(%r); "
         "t=time.perf_counter(); r.Update(); print(time.perf_counter()-t)" % vturaw, vturaw)
    ours("vtu base64 read", ["info", "--json", vtu64], vtu64)
    peer("vtu base64 read", "meshio", f"import time,meshio; t=time.perf_counter(); m=meshio.read({vtu64!r}); print(time.perf_counter()-t)", vtu64)
    peer("vtu base64 read", "VTK", "import time,vtk; r=vtk.vtkXMLUnstructuredGridReader(); r.SetFileName(%r); "
         "t=time.perf_counter(); r.Update(); print(time.perf_counter()-t)" % vtu64, vtu64)
    # Issue 3's formats, written once by meshmorph; both tools read the same file.
    msh = os.path.join(args.data, f"hex{n}_41bin.msh")
    stl = os.path.join(args.data, f"hex{n}_surface.stl")
    obj = os.path.join(args.data, f"hex{n}_surface.obj")
    flu_bin = os.path.join(args.data, f"hex{n}_fluent_bin.msh")
    flu_ascii = os.path.join(args.data, f"hex{n}_fluent.msh")
    for path, extra in [(msh, ["-O", "format=binary"]), (stl, []), (obj, [])]:
        if not os.path.exists(path):
            subprocess.run([BIN, "convert", vturaw, path] + extra, check=True, stderr=subprocess.DEVNULL)
    for task, path in [("gmsh 4.1 bin read", msh), ("stl bin read", stl), ("obj read", obj)]:
        ours(task, ["info", "--json", path], path)
        peer(task, "meshio", f"import time,meshio; t=time.perf_counter(); m=meshio.read({path!r}); print(time.perf_counter()-t)", path)
    # glTF: meshio has no reader; VTK's vtkGLTFReader is the peer.
    glb = os.path.join(args.data, f"hex{n}_surface.glb")
    if not os.path.exists(glb):
        subprocess.run([BIN, "convert", vturaw, glb], check=True, stderr=subprocess.DEVNULL)
    ours("glb read", ["info", "--json", glb], glb)
    peer("glb read", "VTK", "import time,vtk; r=vtk.vtkGLTFReader(); r.SetFileName(%r); "
         "t=time.perf_counter(); r.Update(); print(time.perf_counter()-t)" % glb, glb)
    # Fluent: VTK's reader rebuilds the cells from the faces as meshmorph does;
    # meshio's "ansys" reader returns the faces only, so it is not the same work.
    for path, extra in [(flu_bin, ["-O", "format=binary"]), (flu_ascii, [])]:
        if not os.path.exists(path):
            subprocess.run([BIN, "convert", vturaw, path, "--to", "fluent"] + extra, check=True, stderr=subprocess.DEVNULL)
    for task, path in [("fluent bin read", flu_bin), ("fluent ascii read", flu_ascii)]:
        ours(task, ["info", "--json", path], path)
        peer(task, "VTK", "import time,vtk; r=vtk.vtkFLUENTReader(); r.SetFileName(%r); "
             "t=time.perf_counter(); r.Update(); print(time.perf_counter()-t)" % path, path)
    ours("fluent bin write", ["convert", vturaw, out + "_fluent.cas", "-O", "format=binary"], out + "_fluent.cas")
    # Issue 21's exchange formats: SU2 and Abaqus against meshio, OpenFOAM cases
    # (which meshio does not read) against VTK's vtkOpenFOAMReader. A case's size
    # is its polyMesh files'.
    su2 = os.path.join(args.data, f"hex{n}.su2")
    inp = os.path.join(args.data, f"hex{n}.inp")
    cases = [(os.path.join(args.data, f"hex{n}_foam_{enc}"), enc) for enc in ("ascii", "binary")]
    for path in (su2, inp):
        if not os.path.exists(path):
            subprocess.run([BIN, "convert", vturaw, path], check=True, stderr=subprocess.DEVNULL)
    for case, enc in cases:
        if not os.path.exists(case):
            subprocess.run([BIN, "convert", vturaw, case, "--to", "openfoam", "-O", f"format={enc}"],
                           check=True, stderr=subprocess.DEVNULL)
            open(os.path.join(case, "case.foam"), "w").close()
    for task, path in [("su2 read", su2), ("abaqus read", inp)]:
        ours(task, ["info", "--json", path], path)
        peer(task, "meshio", f"import time,meshio; t=time.perf_counter(); m=meshio.read({path!r}); print(time.perf_counter()-t)", path)
    for case, enc in cases:
        task = f"openfoam {enc} read"
        poly = os.path.join(case, "constant", "polyMesh")
        ours(task, ["info", "--json", case], poly)
        peer(task, "VTK", "import time,vtk; r=vtk.vtkOpenFOAMReader(); r.SetFileName(%r); "
             "t=time.perf_counter(); r.Update(); print(time.perf_counter()-t)" % os.path.join(case, "case.foam"), poly)
    # CGNS (a release build with `--features meshmorph/cgns`): meshio reads CGNS
    # through h5py, which the venv does not have, so VTK's vtkCGNSReader is the peer.
    cgns = os.path.join(args.data, f"hex{n}.cgns")
    if wanted("cgns read"):
        if not os.path.exists(cgns):
            subprocess.run([BIN, "convert", vturaw, cgns], check=True, stderr=subprocess.DEVNULL)
        ours("cgns read", ["info", "--json", cgns], cgns)
        peer("cgns read", "VTK", "import time,vtk; r=vtk.vtkCGNSReader(); r.SetFileName(%r); r.UpdateInformation(); "
             "t=time.perf_counter(); r.Update(); print(time.perf_counter()-t)" % cgns, cgns)
    # Writes: ours is the whole convert process (its read included); the peers' time
    # is their write call alone.
    ours("nastran write", ["convert", vturaw, out + ".bdf"], out + ".bdf")
    peer("nastran write", "meshio", f"import time,meshio; m=meshio.read({vtu64!r}); t=time.perf_counter(); "
         f"meshio.write({out + '_meshio.bdf'!r}, m); print(time.perf_counter()-t)", out + "_meshio.bdf")
    ours("vtu raw write", ["convert", deck, out + ".vtu", "-O", "encoding=raw"], out + ".vtu")
    peer("vtu raw write", "VTK", "import time,vtk; r=vtk.vtkXMLUnstructuredGridReader(); r.SetFileName(%r); r.Update(); "
         "w=vtk.vtkXMLUnstructuredGridWriter(); w.SetInputData(r.GetOutput()); w.SetFileName(%r); w.SetDataModeToAppended(); "
         "w.EncodeAppendedDataOff(); w.SetCompressorTypeToNone(); t=time.perf_counter(); w.Write(); print(time.perf_counter()-t)"
         % (vturaw, out + "_vtk.vtu"), out + "_vtk.vtu")
    ours("vtu base64 write", ["convert", deck, out + "_b64.vtu"], out + "_b64.vtu")
    peer("vtu base64 write", "meshio", f"import time,meshio; m=meshio.read({vtu64!r}); t=time.perf_counter(); "
         f"meshio.write({out + '_meshio.vtu'!r}, m, binary=True, compression=None); print(time.perf_counter()-t)", out + "_meshio.vtu")

    print(f"\n{cells} hexahedra, {(n + 1) ** 3} nodes; the mesh itself: {mesh_mib:.0f} MiB")
    print("meshmorph: whole process, median of %d; peers: their own read/write call, median of %d" % (args.repeat, args.peer_repeat))
    print(f"{'task':<18} {'tool':<10} {'process s':>10} {'call s':>8} {'MB/s':>8} {'peak MiB':>9} {'x mesh':>7} {'speed-up':>9}")
    base = {}
    for task, tool, t, inner, mb, rss in rows:
        if tool == "meshmorph":
            base[task] = t
        ratio = inner / base[task] if task in base else float("nan")
        print(f"{task:<18} {tool:<10} {t:>10.2f} {inner:>8.2f} {mb / inner:>8.0f} {rss:>9.0f} {rss / mesh_mib:>7.2f} {ratio:>8.1f}x")
    with open(os.path.join(args.data, "last.json"), "w") as f:
        json.dump({"rows": rows, "mesh_mib": mesh_mib}, f)


if __name__ == "__main__":
    main()

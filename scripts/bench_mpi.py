#!/usr/bin/env python3
"""MPI morph benchmark: the scale issue's wing (scripts/make_large_case.py) morphed
by one process and by `mpirun -n K` for each K asked, in the same run, medians of
--repeat whole processes; the ratio to the single process, the bytes each rank sent,
and the morph's phases from rank 0's --report. Last, a paper estimate for --estimate
ranks on the 8.5 M case from the measured phases (see BENCHMARKS.md for the model).
Each rank holds only its part of the mesh: its run of the pieces with --parts, else
the part it cuts from the whole it reads.

  scripts/bench_mpi.py CASE_DIR [--ranks 2 4] [--method rbf-msa] [--repeat 3] [--parts 4]

With --parts P the input is the wing cut into a .pvtu of P pieces (made once, not
timed): each rank then reads only its run of the pieces. Each rank's peak memory
(GNU time's maximum resident set) is shown, the largest of the ranks.

Run from the repository root; builds target/release/meshmorph with the mpi feature.
Ranks past the cores are oversubscribed (this machine has 2).
"""
import argparse
import json
import os
import statistics
import subprocess
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
BIN = os.path.join(ROOT, "target/release/meshmorph")
ENV = dict(os.environ, OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1",
           OMPI_MCA_rmaps_base_oversubscribe="1")


def once(case, source, out_dir, ranks, method):
    out = os.path.join(out_dir, f"out_{ranks}.pvtu")
    report = os.path.join(out_dir, f"report_{ranks}.json")
    cmd = ["/usr/bin/time", "-f", "peak-kb %M", BIN, "morph", source, "-o", out, "--motion",
           os.path.join(case, "motion.toml"), "--method", method, "--report", report]
    env = dict(ENV)
    if ranks > 1:
        cmd = ["mpirun", "-n", str(ranks)] + cmd
        # The machine's cores shared among the ranks (at least one thread each).
        env["RAYON_NUM_THREADS"] = str(max(1, (os.cpu_count() or 1) // ranks))
    t = time.perf_counter()
    r = subprocess.run(cmd, env=env, capture_output=True, text=True)
    took = time.perf_counter() - t
    if r.returncode not in (0, 1):
        raise SystemExit(f"{' '.join(cmd)} failed:\n{r.stderr[-2000:]}")
    sent = None
    peak = 0
    for line in r.stderr.splitlines():
        if "MB to the others" in line:
            sent = float(line.split("sent ")[1].split(" MB")[0])
        if line.startswith("peak-kb "):
            peak = max(peak, int(line.split()[1]))
    with open(report) as f:
        rep = json.load(f)
    return took, sent, rep, peak


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("case")
    ap.add_argument("--ranks", type=int, nargs="+", default=[2, 4])
    ap.add_argument("--method", default="rbf-msa")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--estimate", type=int, default=64)
    ap.add_argument("--parts", type=int, default=0)
    a = ap.parse_args()
    subprocess.run(["cargo", "build", "--release", "--locked", "-q", "-p", "meshmorph",
                    "--features", "mpi"], cwd=ROOT, check=True)
    results = {}
    with tempfile.TemporaryDirectory() as d:
        source = os.path.join(a.case, "wing.vtu")
        if a.parts:
            pieces = os.path.join(d, "wing.pvtu")
            subprocess.run([BIN, "--quiet", "convert", source, pieces, "--pieces",
                            str(a.parts), "-O", "encoding=raw"], check=True)
            source = pieces
        for k in [1] + a.ranks:
            runs = [once(a.case, source, d, k, a.method) for _ in range(a.repeat)]
            times = [r[0] for r in runs]
            results[k] = (statistics.median(times), runs[-1][1], runs[-1][2], runs[-1][3])
    base = results[1][0]
    print(f"input {os.path.basename(source)}")
    print(f"{'ranks':>5} {'median s':>9} {'speed-up':>9} {'MB sent (rank 0)':>17} "
          f"{'peak MB (largest rank)':>23}  phases of rank 0 (s)")
    for k, (t, sent, rep, peak) in results.items():
        phases = rep["seconds"]
        shown = ", ".join(f"{p} {phases[p]:.2f}" for p in ("read", "motion", "fit", "evaluate",
                                                            "correct", "exchange", "quality",
                                                            "write") if p in phases)
        print(f"{k:>5} {t:>9.2f} {base / t:>9.2f} {sent if sent is not None else 0:>17.1f} "
              f"{peak / 1024:>23.0f}  {shown}")
    # The estimate, for ranks that each read their pieces of a .pvtu: what every rank
    # makes whole (the fit, over every source) at its measured cost times the growth
    # of the sources, what each makes of its part (read, motion, evaluate, correct,
    # quality, write) times the growth of the points divided by the ranks, and the
    # gathers of the sources (rank 0's measured bytes at the most ranks, times the
    # sources' growth) at a cluster's 10 GB/s.
    rep = results[1][2]
    s = rep["seconds"]
    points = 8.5e6 / 1.05e6
    sources = 135e3 / rep["sources"]
    whole = s.get("fit", 0) * sources
    shared = sum(s.get(p, 0) for p in ("read", "motion", "evaluate", "correct", "quality",
                                       "write")) * points / a.estimate
    most = results[max(results)][1] or 0.0
    exchange = most * 1e6 * sources / 10e9
    print(f"estimate, {a.estimate} ranks on the 8.5 M case, each reading its pieces: "
          f"{whole:.1f} s on every rank (fit) + {shared:.1f} s of its part (read, motion, "
          f"evaluate, correct, quality, write) + {exchange:.2f} s gathers = "
          f"{whole + shared + exchange:.1f} s")

if __name__ == "__main__":
    main()

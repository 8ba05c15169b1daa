#!/usr/bin/env python3
"""MPI morph benchmark: the scale issue's wing (scripts/make_large_case.py) morphed
by one process and by `mpirun -n K` for each K asked, in the same run, medians of
--repeat whole processes; the ratio to the single process, the bytes each rank sent,
and the morph's phases from rank 0's --report. Last, a paper estimate for --estimate
ranks on the 8.5 M case from the measured phases (see BENCHMARKS.md for the model).

  scripts/bench_mpi.py CASE_DIR [--ranks 2 4] [--method rbf-msa] [--repeat 3]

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


def once(case, out_dir, ranks, method):
    out = os.path.join(out_dir, f"out_{ranks}.pvtu")
    report = os.path.join(out_dir, f"report_{ranks}.json")
    cmd = [BIN, "morph", os.path.join(case, "wing.vtu"), "-o", out, "--motion",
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
    for line in r.stderr.splitlines():
        if "MB to the others" in line:
            sent = float(line.split("sent ")[1].split(" MB")[0])
    with open(report) as f:
        rep = json.load(f)
    return took, sent, rep


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("case")
    ap.add_argument("--ranks", type=int, nargs="+", default=[2, 4])
    ap.add_argument("--method", default="rbf-msa")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--estimate", type=int, default=64)
    a = ap.parse_args()
    subprocess.run(["cargo", "build", "--release", "--locked", "-q", "-p", "meshmorph",
                    "--features", "mpi"], cwd=ROOT, check=True)
    results = {}
    with tempfile.TemporaryDirectory() as d:
        for k in [1] + a.ranks:
            runs = [once(a.case, d, k, a.method) for _ in range(a.repeat)]
            times = [r[0] for r in runs]
            results[k] = (statistics.median(times), runs[-1][1], runs[-1][2])
    base = results[1][0]
    print(f"{'ranks':>5} {'median s':>9} {'speed-up':>9} {'MB sent (rank 0)':>17}  phases of rank 0 (s)")
    for k, (t, sent, rep) in results.items():
        phases = rep["seconds"]
        shown = ", ".join(f"{p} {phases[p]:.2f}" for p in ("read", "motion", "fit", "evaluate",
                                                            "correct", "exchange", "quality",
                                                            "write") if p in phases)
        print(f"{k:>5} {t:>9.2f} {base / t:>9.2f} {sent if sent is not None else 0:>17.1f}  {shown}")
    # The estimate: what stays whole on every rank (read, motion, fit, quality) at
    # its measured cost times the case's growth, what is shared divided by the ranks,
    # and the all-gather's bytes at a cluster's 10 GB/s.
    rep = results[1][2]
    s = rep["seconds"]
    points = 8.5e6 / 1.05e6
    sources = 135e3 / rep["sources"]
    whole = (s.get("read", 0) + s.get("motion", 0)) * points + s.get("fit", 0) * sources
    shared = (s.get("evaluate", 0) + s.get("correct", 0) + s.get("quality", 0)
              + s.get("write", 0)) * points / a.estimate
    steps = rep["steps"]
    exchange = steps * 8.5e6 * 24 / 10e9
    print(f"estimate, {a.estimate} ranks on the 8.5 M case: {whole:.1f} s on every rank "
          f"(read, motion, fit) + {shared:.1f} s shared (evaluate, correct, quality, write) + "
          f"{exchange:.2f} s all-gather = {whole + shared + exchange:.1f} s")


if __name__ == "__main__":
    main()

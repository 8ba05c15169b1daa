#!/usr/bin/env python3
"""Issue 22's phase table: each method on the scale case (scripts/make_large_case.py)
at each size, whole processes, the phases from `--report` and the peak memory from
GNU time; then how each method's time grows with the mesh (the exponent fitted to
the sizes it ran at).

  scripts/bench_scale.py [--scales 100k,1m] [--methods rbf-msa,greedy,rbf,laplacian,elastic]
                         [--cases target/bench-data/scale] [--skip METHOD@SCALE ...]

A method at a size it cannot run here is skipped by --skip (say why in
BENCHMARKS.md): full RBF needs a dense system of every source (104 k sources at 1 m:
87 GB). Prints one markdown row per run. Run from the repository root after
`cargo build --release`; the cases are made once (numpy, from the oracle venv).
"""
import argparse
import json
import math
import os
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
PY = os.environ.get("MESHMORPH_ORACLE_PYTHON", os.path.join(ROOT, ".venv/bin/python"))
BIN = os.path.join(ROOT, "target/release/meshmorph")
METHODS = {
    "rbf-msa": ["--method", "rbf-msa"],
    "greedy": ["--greedy", "1e-3"],
    "rbf": ["--method", "rbf"],
    "laplacian": ["--method", "laplacian"],
    "elastic": ["--method", "elastic"],
}


def case(folder, scale):
    out = os.path.join(folder, scale)
    if not os.path.exists(os.path.join(out, "wing.vtu")):
        subprocess.run([PY, os.path.join(ROOT, "scripts/make_large_case.py"), out, "--scale", scale],
                       check=True)
    return out


def run(case_dir, method):
    with tempfile.TemporaryDirectory() as tmp:
        report = os.path.join(tmp, "r.json")
        cmd = ["/usr/bin/time", "-f", "%e %M", BIN, "--quiet", "morph",
               os.path.join(case_dir, "wing.vtu"), "-o", os.path.join(tmp, "out.vtu"),
               "--motion", os.path.join(case_dir, "motion.toml"), "--report", report] + METHODS[method]
        r = subprocess.run(cmd, capture_output=True, text=True)
        wall, peak = r.stderr.strip().splitlines()[-1].split()
        out = {"exit": r.returncode, "wall": float(wall), "peak": int(peak)}
        # A run that ends non-zero after its morph (inverted cells) still reports.
        if os.path.exists(report):
            out["report"] = json.load(open(report))
        return out


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--scales", default="100k,1m")
    ap.add_argument("--methods", default=",".join(METHODS))
    ap.add_argument("--cases", default=os.path.join(ROOT, "target/bench-data/scale"))
    ap.add_argument("--skip", action="append", default=[])
    a = ap.parse_args()
    times = {}
    print("| method | scale | exit | s | peak GiB | sources | centres | source error | inverted after"
          " | min SJ after | phases (s) |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for scale in a.scales.split(","):
        folder = case(a.cases, scale)
        for method in a.methods.split(","):
            if f"{method}@{scale}" in a.skip:
                print(f"| {method} | {scale} | skipped | | | | | | | | |")
                continue
            r = run(folder, method)
            peak = r["peak"] / 2**20
            if "report" not in r:
                print(f"| {method} | {scale} | {r['exit']} | {r['wall']:.1f} | {peak:.2f} | | | | | | |")
                continue
            rep = r["report"]
            seconds = rep["seconds"]
            phases = ", ".join(f"{k} {v:.2f}" for k, v in sorted(seconds.items()) if k != "since_start")
            q = rep["quality_after"]
            print(f"| {method} | {scale} | {r['exit']} | {r['wall']:.1f} | {peak:.2f} | {rep.get('sources', '')} "
                  f"| {rep.get('centres', '')} | {rep.get('max_source_error', 0):.1e} | {q.get('inverted')} "
                  f"| {q.get('min_scaled_jacobian', float('nan')):.4f} | {phases} |", flush=True)
            times.setdefault(method, {})[scale] = r["wall"]
    # Growth: t ~ n^p between the smallest and largest size a method ran at.
    sizes = {"100k": 106932, "1m": 1048905, "8.5m": 8517300}
    for method, by_scale in times.items():
        ran = [s for s in a.scales.split(",") if s in by_scale]
        if len(ran) >= 2:
            lo, hi = ran[0], ran[-1]
            p = math.log(by_scale[hi] / by_scale[lo]) / math.log(sizes[hi] / sizes[lo])
            print(f"{method}: time grows as n^{p:.2f} from {lo} to {hi}")


if __name__ == "__main__":
    sys.exit(main())

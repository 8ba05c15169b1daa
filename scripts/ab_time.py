#!/usr/bin/env python3
"""Interleaved A/B timing of whole commands on a noisy machine: runs each command in
turn, N rounds, and prints the median and minimum wall time of each.

  scripts/ab_time.py 15 "/tmp/old/meshmorph info block.vtu" "target/release/meshmorph info block.vtu"

Alternating the commands spreads the machine's load over both; quote medians.
"""
import statistics
import subprocess
import sys
import time


def main():
    if len(sys.argv) < 3:
        raise SystemExit(__doc__)
    rounds, commands = int(sys.argv[1]), sys.argv[2:]
    times = {c: [] for c in commands}
    for _ in range(rounds):
        for c in commands:
            start = time.perf_counter()
            subprocess.run(c, shell=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
            times[c].append(time.perf_counter() - start)
    for c in commands:
        print(f"median {statistics.median(times[c]):.4f} s  min {min(times[c]):.4f} s  {c}")


if __name__ == "__main__":
    main()

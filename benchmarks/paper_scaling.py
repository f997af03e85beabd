"""Wall time of ``tableclear bench paper`` against the number of scenes (target: linear).

Each size runs the real command in a fresh process (interpreter start and process pool
included), writing to a temporary directory; printed: wall time, time per scene, the time per
scene beyond the smallest run (the marginal cost, which should stay flat), the peak resident
memory of the largest process in the run's tree (the command or one of its workers), and a
least-squares line ``wall = fixed + per_scene * scenes`` through all runs.

Run: ``python benchmarks/paper_scaling.py [--scenes 25 100 200] [--jobs 2]``
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time

import numpy as np

from _machine import machine


def run(n: int, jobs: int, out: str) -> tuple[float, float]:
    """Wall time (s) and peak RSS (MiB) of one ``bench paper`` run of ``n`` scenes."""
    cli = [sys.executable, "-c", "from tableclear.cli import main; main()", "bench", "paper"]
    t0 = time.perf_counter()
    proc = subprocess.Popen(
        [*cli, "--scenes", str(n), "--jobs", str(jobs), "--out", out],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    # wait4's usage covers the child and the workers it waited for; ru_maxrss is in KiB on
    # Linux and is the largest single process's peak.
    _, status, usage = os.wait4(proc.pid, 0)
    wall = time.perf_counter() - t0
    proc.returncode = os.waitstatus_to_exitcode(status)
    if proc.returncode != 0:
        raise SystemExit(f"bench paper --scenes {n} failed with exit code {proc.returncode}")
    return wall, usage.ru_maxrss / 1024


def main() -> None:
    """Time each size and print a Markdown table."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenes", type=int, nargs="+", default=[25, 100, 200])
    ap.add_argument("--jobs", type=int, default=2)
    args = ap.parse_args()
    print(machine(), f"load average {os.getloadavg()[0]:.2f}, jobs {args.jobs}")
    print("| scenes | wall (s) | per scene (s) | marginal per scene (s) | peak RSS (MiB) |")
    print("|---:|---:|---:|---:|---:|")
    first: tuple[int, float] | None = None
    sizes, walls = [], []
    with tempfile.TemporaryDirectory() as tmp:
        for n in sorted(args.scenes):
            t, rss = run(n, args.jobs, os.path.join(tmp, str(n)))
            marginal = "-" if first is None else f"{(t - first[1]) / (n - first[0]):.4f}"
            first = first or (n, t)
            sizes.append(n)
            walls.append(t)
            print(f"| {n} | {t:.2f} | {t / n:.4f} | {marginal} | {rss:.0f} |", flush=True)
    if len(set(sizes)) >= 2:
        per_scene, fixed = np.polyfit(sizes, walls, 1)
        print(f"least squares: wall = {fixed:.2f} s + {per_scene:.4f} s x scenes")


if __name__ == "__main__":
    main()

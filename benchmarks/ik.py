"""Batch inverse kinematics throughput of the Rust core (issue: at least 2 M targets/s).

Run: ``python benchmarks/ik.py [--targets 1000000]``. Prints the machine, the median of 5
runs of ``ArmKinematics.ik`` (fresh and reused outputs), and then the same batch solved with
every vector unit this CPU has and with the scalar reference inverse (``inverse_all`` one
target at a time, libm atan2/acos), all in this process, with ratios against the scalar one.
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))
from _machine import machine, median_time
from tableclear import _core
from tableclear.robot import ArmKinematics, default_robot


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--targets", type=int, default=1_000_000)
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    n = args.targets
    kin = ArmKinematics.of(default_robot())
    rng = np.random.default_rng(args.seed)
    targets = kin.fk(rng.uniform(-np.pi, np.pi, size=(n, 6)))
    print(f"machine: {machine()}")
    print(
        f"load average before: {os.getloadavg()[0]:.2f} (other work on the cores lowers every figure)"
    )
    isas = _core.ik_isas()
    print(f"vector unit: {isas[0]} (of {', '.join(isas)})")
    batch = median_time(lambda: kin.ik(targets), runs=5)
    sols = kin.ik(targets)
    print(
        f"batch IK: {n} targets, median of 5: {batch * 1e3:.1f} ms "
        f"-> {n / batch / 1e6:.2f} M targets/s, {sols.count().mean():.2f} solutions/target"
    )
    out = kin.ik(targets)
    reused = median_time(lambda: kin.ik(targets, out=out), runs=5)
    print(
        f"batch IK into reused outputs (ik(..., out=)): median of 5: {reused * 1e3:.1f} ms "
        f"-> {n / reused / 1e6:.2f} M targets/s"
    )

    # The same batch through the core with each instruction set, into reused outputs.
    dh, lower, upper = kin._dh, kin._lower, kin._upper
    t = np.ascontiguousarray(targets)

    def solve(isa: str) -> float:
        return median_time(
            lambda: _core.ur_ik_into(dh, t, lower, upper, out.q, out.valid, kin.tol, isa=isa),
            runs=5,
        )

    scalar = solve("scalar")
    for isa in isas:
        s = scalar if isa == "scalar" else solve(isa)
        print(
            f"  {isa:>8}: {s * 1e3:7.1f} ms -> {n / s / 1e6:5.2f} M targets/s, "
            f"{scalar / s:4.1f}x the scalar inverse"
        )
    lanes, ok = _core.ur_ik(dh, t[:20000], lower, upper, kin.tol)
    ref, ok_ref = _core.ur_ik(dh, t[:20000], lower, upper, kin.tol, isa="scalar")
    gap = np.abs(np.angle(np.exp(1j * (lanes - ref))))[ok & ok_ref].max()
    print(
        f"lanes against scalar, first 20,000 targets: {int((ok != ok_ref).sum())} slots differ in "
        f"validity, largest joint difference {gap:.1e} rad"
    )

    few = targets[:2000]

    def loop() -> None:
        for ti in few:
            kin.ik(ti)

    per_call = median_time(loop, runs=5) / len(few)
    print(
        f"one target per call (Python loop over the same core): {per_call * 1e6:.2f} us "
        f"-> {1 / per_call / 1e6:.3f} M targets/s"
    )
    print(f"ratio batch / per-call: {per_call / (batch / n):.0f}x")
    fk = median_time(lambda: kin.fk(np.zeros((n, 6))), runs=5)
    print(f"batch FK: {n / fk / 1e6:.2f} M poses/s")


if __name__ == "__main__":
    main()

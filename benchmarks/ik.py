"""Batch inverse kinematics throughput of the Rust core (issue: at least 2 M targets/s).

Run: ``python benchmarks/ik.py [--targets 1000000] [--only ur|numeric]``. Prints the
machine, the median of 5 runs of ``ArmKinematics.ik`` (fresh and reused outputs), and then
the same batch solved with every vector unit this CPU has and with the scalar reference
inverse (``inverse_all`` one target at a time, libm atan2/acos), all in this process, with
ratios against the scalar one.

Then the numerical IK of URDF chains (issue 16, ``robot/urdf.py``; needs yourdfpy): the
Franka Panda's batch IK in targets/s (median of 5) on targets made from random joint angles
within the limits, with its success rate, against the previous default seed table (256) and
beside the analytic UR kernel in the same process, and the UR5e loaded from URDF against the
analytic UR kernel: the share of ``--agreement-targets`` random targets (half FK of random
joints, half random poses in a 1.1 m ball) on which both agree whether the target is
reachable.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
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
    ap.add_argument("--panda-targets", type=int, default=100_000)
    ap.add_argument("--agreement-targets", type=int, default=100_000)
    ap.add_argument("--only", choices=["ur", "numeric"], default=None)
    args = ap.parse_args()
    if args.only != "numeric":
        ur_kernel(args)
    else:
        print(f"machine: {machine()}")
    if args.only != "ur":
        numeric(args)


def ur_kernel(args: argparse.Namespace) -> None:
    """The analytic UR batch IK (the kernel of the reachability stage)."""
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


def numeric(args: argparse.Namespace) -> None:
    """Numerical IK of URDF chains: Panda throughput and success, UR5e agreement."""
    from scipy.spatial.transform import Rotation

    from tableclear.robot.urdf import load_urdf_chain

    data = Path(__file__).parents[1] / "tests" / "data" / "urdf"
    print(
        f"load average before the numerical IK: {os.getloadavg()[0]:.2f} "
        f"(on {os.cpu_count()} cores; other work lowers every figure)"
    )
    panda = load_urdf_chain(data / "panda.urdf", "panda_link0", "panda_hand_tcp")
    rng = np.random.default_rng(args.seed)
    n = args.panda_targets
    targets = panda.fk(rng.uniform(panda.lower, panda.upper, size=(n, 7)))
    rates = {}
    rows = ((1, False, n, 4096), (1, True, n, 4096), (4, True, n // 10, 4096), (1, False, n, 256))
    for max_solutions, warm, k, table in rows:
        sub = targets[:k]

        def solve(
            s: np.ndarray = sub, ms: int = max_solutions, w: bool = warm, ts: int = table
        ) -> object:
            return panda.ik(s, ms, warm_start=w, table_size=ts)

        t = median_time(solve, runs=5)
        sols = panda.ik(sub, max_solutions, warm_start=warm, table_size=table)
        rates[max_solutions, warm, table] = k / t
        print(
            f"Panda numerical IK, max_solutions={max_solutions}, warm_start={warm}, "
            f"table_size={table}: {k} targets, median of 5: {t * 1e3:.0f} ms -> "
            f"{k / t:,.0f} targets/s; solved {(sols.count > 0).mean() * 100:.2f} %, "
            f"{sols.count.mean():.2f} solutions/target"
        )
    best = rates[1, False, 4096]
    print(
        f"default table (4096) against the previous default (256), same process: "
        f"{best / rates[1, False, 256]:.2f}x"
    )
    # The UR kernel beside it: the analytic batch IK on as many targets from random joints.
    kin = ArmKinematics.of(default_robot())
    ur_q = rng.uniform(-np.pi, np.pi, size=(n, 6))
    ur_fk = kin.fk(ur_q)
    ur_rate = n / median_time(lambda: kin.ik(ur_fk), runs=5)
    print(
        f"UR analytic kernel (ArmKinematics.ik, all 8 branches): {n} targets, median of 5 -> "
        f"{ur_rate:,.0f} targets/s; Panda numerical (one solution) is {ur_rate / best:.0f}x "
        f"slower"
    )
    verdict = "met" if best >= 200_000 else f"not met ({200_000 / best:.1f}x short)"
    print(f"issue 16 target, 200,000 Panda targets/s: {verdict}")

    ur = load_urdf_chain(data / "ur5e.urdf", "base_link", "tool0")
    n = args.agreement_targets
    ur_t = np.tile(np.eye(4), (n, 1, 1))
    ur_t[: n // 2] = ur.fk(rng.uniform(ur.lower, ur.upper, size=(n // 2, 6)))
    m = n - n // 2
    p = rng.normal(size=(m, 3))
    p *= 1.1 * rng.uniform(0, 1, (m, 1)) ** (1 / 3) / np.linalg.norm(p, axis=1, keepdims=True)
    ur_t[n // 2 :, :3, 3] = p + np.array([0.0, 0.0, 0.1625])
    ur_t[n // 2 :, :3, :3] = Rotation.random(m, random_state=args.seed).as_matrix()
    rz_pi = np.diag([-1.0, -1.0, 1.0, 1.0])  # URDF base_link -> DH frame 0
    ana_t = median_time(
        lambda: _core.ur_ik(kin._dh, np.ascontiguousarray(rz_pi @ ur_t), ur.lower, ur.upper), runs=1
    )
    _, valid = _core.ur_ik(kin._dh, np.ascontiguousarray(rz_pi @ ur_t), ur.lower, ur.upper)
    reach_ana = valid.any(axis=1)
    t0 = time.perf_counter()
    sols = ur.ik(ur_t, 1)
    num_t = time.perf_counter() - t0
    reach_num = sols.count > 0
    agree = (reach_ana == reach_num).mean()
    print(
        f"UR5e from URDF vs the analytic kernel, {n} targets ({reach_ana.mean() * 100:.1f} % "
        f"reachable): reachable sets agree on {agree * 100:.3f} % "
        f"({int((reach_ana & ~reach_num).sum())} missed by the numerical IK, "
        f"{int((reach_num & ~reach_ana).sum())} only numerical); numerical "
        f"{n / num_t:,.0f} targets/s, analytic {n / ana_t:,.0f} targets/s"
    )


if __name__ == "__main__":
    main()

"""URDF arms in the planner: reachability and whole plans against the UR DH kernel.

Run ``python benchmarks/urdf_arm.py`` (``--runs``). Median of ``--runs`` (default 5), same
process, reachability cache off:

* the candidates of every grasp of a 5-object ``bench paper``-style scene (seed 3) at
  λ = 0.25 m, φ = 45°, for the shipped UR5e (DH kernel, with the URDF's +-180° elbow limit)
  and the same UR5e read from ``tests/data/urdf/ur5e.urdf`` (numerical and tracking IK), with
  the ratio;
* how far the two agree: candidate base poses and their pick times;
* ``plan_scene`` (costs + DP, with the capsule and object sweeps) of the UR5e on that scene and
  of the Panda example (``examples/data/panda_holonomic.yaml`` on ``panda_scene.yaml``);
* the tracking IK (``ik_near``) on 2,000 Panda poses moved 5 cm: how far the joints move.
"""

from __future__ import annotations

import argparse
import copy
import math
import os
import tempfile
from pathlib import Path

import numpy as np
import yaml

from _machine import machine, median_time
from tableclear import load_library, load_robot, load_scene, plan_scene
from tableclear.reachability.cache import NpzCache
from tableclear.reachability.candidates import GridSpec
from tableclear.reachability.evaluator import CandidateEvaluator
from tableclear.robot.kinematics import kinematics_of
from tableclear.robot.model import _default_data
from tableclear.scene import default_library, random_scene

ROOT = Path(__file__).resolve().parents[1]


def ur5e_from_urdf(folder: Path) -> Path:
    """The shipped robot without capsules with its arm read from ur5e.urdf (the mount turned
    by pi: base_link is DH frame 0 turned by pi about z)."""
    data = copy.deepcopy(_default_data())
    data.pop("collision")
    arm = data["arm"]
    data["arm"] = {
        "model": "UR5e",
        "urdf": str(ROOT / "tests/data/urdf/ur5e.urdf"),
        "base_link": "base_link",
        "tip_link": "tool0",
        **{k: arm[k] for k in ("home", "max_velocity", "max_acceleration", "max_jerk")},
        "mount": {"position": arm["mount"]["position"], "orientation": [0.0, 0.0, 1.0, 0.0]},
    }
    p = folder / "ur5e_urdf.yaml"
    p.write_text(yaml.safe_dump(data))
    return p


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=5)
    args = ap.parse_args()
    print(f"machine: {machine()}")
    print(f"load average before: {os.getloadavg()[0]:.2f}")
    scene = random_scene(seed=3, num_objects=5)
    lib = default_library()
    Ts = [
        o.T_world_object @ g.T_object_tcp for o in scene.objects for g in lib[o.class_name].grasps
    ]
    grid = GridSpec(0.25, math.radians(45.0))
    dh_data = copy.deepcopy(_default_data())
    dh_data.pop("collision")
    # The ROS description limits the UR5e's elbow to +-180 deg: the DH model gets the same.
    dh_data["arm"]["lower"][2], dh_data["arm"]["upper"][2] = -math.pi, math.pi
    with tempfile.TemporaryDirectory() as tmp:
        (Path(tmp) / "dh.yaml").write_text(yaml.safe_dump(dh_data))
        dh = load_robot(Path(tmp) / "dh.yaml")
        urdf = load_robot(ur5e_from_urdf(Path(tmp)))
    times = {}
    for name, rob in (("UR5e, DH kernel", dh), ("UR5e from URDF", urdf)):
        t = median_time(
            lambda rob=rob: CandidateEvaluator(rob, scene.table, grid).evaluate(Ts), args.runs
        )
        n = sum(len(c.time) for c in CandidateEvaluator(rob, scene.table, grid).evaluate(Ts))
        times[name] = t
        print(f"candidates of {len(Ts)} grasps, {name}: {t * 1e3:.1f} ms ({n} candidates)")
    print(
        "URDF / DH time ratio: "
        f"{times['UR5e from URDF'] / times['UR5e, DH kernel']:.1f}x (same process)"
    )
    # Agreement of the two: candidate base poses per grasp, and their pick times.
    a = CandidateEvaluator(dh, scene.table, grid).evaluate(Ts)
    b = CandidateEvaluator(urdf, scene.table, grid).evaluate(Ts)
    same = both = either = 0
    for ca, cb in zip(a, b, strict=True):
        ka = {tuple(x): t for x, t in zip(ca.index, ca.time, strict=True)}
        kb = {tuple(x): t for x, t in zip(cb.index, cb.time, strict=True)}
        common = ka.keys() & kb.keys()
        both, either = both + len(common), either + len(ka.keys() | kb.keys())
        same += sum(abs(ka[k] - kb[k]) < 1e-6 for k in common)
    print(
        f"candidates in both models: {both} of {either}; same pick time (1e-6 s): "
        f"{same} ({100 * same / max(both, 1):.1f} %)"
    )
    cold = NpzCache(enabled=False)
    t_ur = median_time(lambda: plan_scene(scene, cache=cold), args.runs)
    print(f"plan_scene, shipped UR5e + MiR100, 5 objects: {t_ur:.3f} s")
    data = ROOT / "examples/data"
    panda = load_robot(data / "panda_holonomic.yaml")
    plib = load_library(data / "panda_tableware.yaml")
    pscene = load_scene(str(data / "panda_scene.yaml"), library=plib, robot=panda)
    t_p = median_time(lambda: plan_scene(pscene, robot=panda, library=plib, cache=cold), args.runs)
    sp = plan_scene(pscene, robot=panda, library=plib, cache=cold)
    print(
        f"plan_scene, Panda (URDF, 7 joints) + holonomic base, {len(pscene.objects)} objects: "
        f"{t_p:.3f} s ({len(sp.costs.bases)} candidate bases, {sp.plan.cost:.2f} s plan, "
        f"optimal {sp.plan.optimal}); {t_p / t_ur:.1f}x the UR5e plan"
    )
    assert np.isfinite(sp.plan.cost)
    # The tracking IK (ik_near): joint change for 5 cm moves of random Panda poses.
    kin = kinematics_of(panda)
    rng = np.random.default_rng(3)
    mid = (kin.lower + kin.upper) / 2
    q0 = mid + 0.7 * (rng.uniform(kin.lower, kin.upper, (2000, kin.dof)) - mid)
    T = kin.fk(q0)
    T[:, 2, 3] -= 0.05
    q, ok = kin.ik_near(T, q0)
    step = np.abs(q[ok] - q0[ok]).max(axis=1)
    print(
        f"tracking IK, 2000 Panda poses moved 5 cm down: solved {100 * ok.mean():.1f} %, "
        f"largest joint change median {np.median(step):.3f} rad, 99th percentile "
        f"{np.percentile(step, 99):.3f} rad"
    )


if __name__ == "__main__":
    main()

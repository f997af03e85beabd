"""``bench clutter``: geometry-aware plans never touch an object still on the table.

The claim is checked against an independent model: each step's five legs sampled densely,
the capsules placed with the oracle's own DH chain (``tests/ur5e_oracle.py``) and tested
against the objects still on the table with python-fcl.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import fcl
import numpy as np
import pytest

from tableclear.costs.collisions import plan_motions
from tableclear.costs.problem import compute_costs, to_problem
from tableclear.experiments.clutter import run_clutter, summarize
from tableclear.planning import solve
from tableclear.reachability.collision import CapsuleModel
from tableclear.reachability.objects import (
    ObjectObstacles,
    PickChecker,
    grasp_width,
    payload_box,
)
from tableclear.robot import default_robot
from tableclear.scene import default_library, random_scene
from ur5e_oracle import ALPHA, A, D

SHRINK = 1e-3  # shapes shrunk by 1 mm: what fcl still finds is a penetration deeper than that


def _frames(q: np.ndarray) -> np.ndarray:
    out = [np.eye(4)]
    for qi, a, d, al in zip(q, A, D, ALPHA, strict=True):
        c, s, ca, sa = np.cos(qi), np.sin(qi), np.cos(al), np.sin(al)
        out.append(
            out[-1] @ np.array([[c, -s * ca, s * sa, a * c], [s, c * ca, -c * sa, a * s],
                                [0, sa, ca, d], [0, 0, 0, 1]])
        )  # fmt: skip
    return np.stack(out)


def _z_to(v: np.ndarray) -> np.ndarray:
    z = v / np.linalg.norm(v)
    x = np.cross([0.0, 1.0, 0.0] if abs(z[0]) > 0.9 else [1.0, 0.0, 0.0], z)
    x /= np.linalg.norm(x)
    return np.column_stack([x, np.cross(z, x), z])


def _capsule(pa: np.ndarray, pb: np.ndarray, r: float) -> fcl.CollisionObject:
    length = float(np.linalg.norm(pb - pa))
    rot = _z_to(pb - pa) if length > 1e-12 else np.eye(3)
    return fcl.CollisionObject(fcl.Capsule(r, length), fcl.Transform(rot, (pa + pb) / 2))


def _shape(T: np.ndarray, kind: int, size: np.ndarray) -> fcl.CollisionObject:
    s = size - SHRINK
    geom = fcl.Box(*(2 * s)) if kind == 0 else fcl.Cylinder(s[0], 2 * s[2])
    return fcl.CollisionObject(geom, fcl.Transform(T[:3, :3], T[:3, 3]))


def _dense_contacts(scene_costs: object, plan: object) -> list[list[int]]:
    """Per step, the objects still on the table that fcl finds the robot penetrating at any
    of 80 samples per leg (capsules, fingers open or closed, and the carried box)."""
    costs = scene_costs
    robot = default_robot()
    lib = default_library()
    caps = CapsuleModel.of(robot)
    assert caps is not None
    checker = PickChecker(robot)
    scene = costs.scene  # type: ignore[attr-defined]
    motions = plan_motions(costs, [s.action for s in plan.sequence])  # type: ignore[arg-type,attr-defined]
    objs = ObjectObstacles.from_scene(scene, lib, 0.0)
    gone: set[int] = set()
    out: list[list[int]] = []
    for k, n in enumerate(motions.obj):
        cls = lib[scene.objects[int(n)].class_name]
        T_arm_world = np.linalg.inv(motions.T_world_arm[k])
        still = [j for j in range(len(objs)) if j != int(n) and j not in gone]
        fo = {
            j: _shape(T_arm_world @ objs.T_world_centre[j], objs.kind[j], objs.size[j])
            for j in still
        }
        closed = checker.closed_capsules(
            grasp_width(cls, motions.T_object_tcp[k], lib.gripper_stroke)
        )[0]
        T_fl_box, half = payload_box(cls, motions.T_object_tcp[k], robot.T_flange_tcp)
        home, tray = checker.home, checker.tray_q[motions.tray[k]]
        way = [home, motions.q_pre[k], motions.q_grasp[k], motions.q_lift[k], tray, home]
        hit: set[int] = set()
        for leg, mode in enumerate(("open", "open", "closed", "carrying", "open")):
            rows = caps.packed() if mode == "open" else closed
            for s in np.linspace(0.0, 1.0, 80):
                f = _frames(way[leg] + s * (way[leg + 1] - way[leg]))
                bodies = []
                for c in range(len(rows)):
                    fr = int(rows[c, 0])
                    pa = (f[fr] @ np.r_[rows[c, 1:4], 1.0])[:3]
                    pb = (f[fr] @ np.r_[rows[c, 4:7], 1.0])[:3]
                    bodies.append(_capsule(pa, pb, rows[c, 7] - SHRINK))
                if mode == "carrying":
                    Tb = f[6] @ T_fl_box
                    bodies.append(
                        fcl.CollisionObject(
                            fcl.Box(*(2 * (half - SHRINK))), fcl.Transform(Tb[:3, :3], Tb[:3, 3])
                        )
                    )
                for j in still:
                    if j in hit:
                        continue
                    for b in bodies:
                        if fcl.collide(b, fo[j], fcl.CollisionRequest(), fcl.CollisionResult()):
                            hit.add(j)
                            break
        out.append(sorted(hit))
        gone.add(int(n))
    return out  # fmt: skip


@pytest.mark.parametrize("seed", [0, 1])
def test_aware_plans_of_dense_tables_touch_nothing_by_an_independent_check(seed: int) -> None:
    scene = random_scene(seed, 8, clutter="dense")
    aware = compute_costs(scene)
    plan = solve(to_problem(aware))
    # Objects pressed together may block each other for good; those are left, with reasons.
    assert len(plan.sequence) + len(plan.left) == len(aware.object_rows)
    assert all("every grasp of" in x["reason"] for x in plan.left)
    assert all(not h for h in _dense_contacts(aware, plan))
    # The geometry-blind plan of the same table does touch objects (else nothing is tested).
    blind = compute_costs(scene, object_collisions=False)
    bplan = solve(to_problem(blind))
    assert any(_dense_contacts(blind, bplan)), "the blind plan touches nothing"


def test_bench_clutter_reports_contacts_of_blind_plans_only() -> None:
    report = run_clutter(n_scenes=2, n_objects=8, seed=0)
    assert not report.violations
    s = summarize(report)
    assert s["variants"]["aware"]["steps_with_contact"] == 0
    assert s["variants"]["blind"]["steps_with_contact"] > 0
    assert s["variants"]["blind"]["plans_with_contact"] >= 1
    # The safe plan never beats the blind one where both clear the same objects.
    assert s["safety_cost"]["extra_time_s"]["min"] >= -1e-9
    again = summarize(run_clutter(n_scenes=2, n_objects=8, seed=0))
    for v in ("blind", "aware"):
        assert again["variants"][v]["cost"] == s["variants"][v]["cost"]


def test_cli_bench_clutter(tmp_path: Path) -> None:
    run = [sys.executable, "-c", "from tableclear.cli import main; main()", "bench", "clutter"]
    out = tmp_path / "out"
    r = subprocess.run(
        [*run, "--scenes", "1", "--objects", "6", "--out", str(out)],
        capture_output=True, text=True, timeout=300,
    )  # fmt: skip
    assert r.returncode == 0, r.stderr
    assert "checks passed" in r.stdout
    summary = json.loads((out / "summary.json").read_text())
    assert summary["config"]["clutter"] == "dense"
    assert (out / "clutter.png").stat().st_size > 10_000 and (out / "results.csv").exists()
    bad = subprocess.run(
        [*run, "--objects", "0", "--out", str(tmp_path / "x")], capture_output=True, text=True
    )
    assert bad.returncode == 2 and "--objects" in bad.stderr and "Traceback" not in bad.stderr

"""A :class:`~tableclear.costs.problem.CostModel` as a ``tableclear-problem/1`` problem: the
plain data of the format (:func:`problem_dict`), its binary columns (:func:`npz_columns`),
the file (:func:`write_problem`) and the planner's :class:`~tableclear.planning.Problem`
(:func:`to_problem`). Importable from :mod:`tableclear.costs.problem` as before."""

from __future__ import annotations

import json
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from tableclear._core import __version__
from tableclear._io import atomic_write
from tableclear.geometry import matrix_to_quat, pose_to_list
from tableclear.planning.problem import PROBLEM_FORMAT, Action, Dropoff, Problem
from tableclear.planning.problem_npz import (
    Columns,
    add_dropoffs,
    add_top_extra,
    blocker_columns,
    is_npz,
    write_columns,
)
from tableclear.robot.model import RobotModel, UrdfArmSpec

if TYPE_CHECKING:
    from tableclear.costs.problem import CostModel


def _geometry_fields(costs: CostModel) -> dict[str, Any]:
    """The problem's top-level geometry: bases, objects, the robot's frames, grid, warnings."""
    rob, scene = costs.robot, costs.scene
    objects = [
        {
            "index": n,
            "id": scene.objects[row].id,
            "class": scene.objects[row].class_name,
            "pose": pose_to_list(scene.objects[row].T_world_object),
        }
        for n, row in enumerate(costs.object_rows)
    ]
    return {
        "bases": [[float(x) for x in b] for b in costs.bases],
        "objects": objects,
        "unreachable": [
            {"id": o.id, "class": o.class_name, "reason": o.reason} for o in costs.unreachable
        ],
        "robot": _robot_fields(rob),
        "start": [float(x) for x in scene.robot.start],
        "grid": {"lambda": costs.grid.lam, "phi_deg": float(np.degrees(costs.grid.phi))},
        "nav_closed": costs.nav_closed,
        "collisions": dict(costs.collisions),
        "warnings": list(costs.warnings),
        "generator": f"tableclear {__version__}",
    }


def _robot_fields(rob: RobotModel) -> dict[str, Any]:
    """The ``robot`` block: its name, mount and TCP, and the arm (a UR arm's DH lengths, or
    a URDF arm's file, links and chain digest), with the joint limits."""
    out: dict[str, Any] = {
        "name": rob.name,
        "mount": pose_to_list(rob.T_base_arm),
        "tcp": pose_to_list(rob.T_flange_tcp),
    }
    arm = rob.arm
    if isinstance(arm, UrdfArmSpec):
        c = arm.chain
        out["urdf"] = {
            "file": arm.urdf,
            "base_link": arm.base_link,
            "tip_link": arm.tip_link,
            "joints": list(c.joint_names),
            "digest": c.digest(),
        }
        out["lower"], out["upper"] = [float(x) for x in c.lower], [float(x) for x in c.upper]
    else:
        out["dh"] = arm.dh.model_dump()
        out["lower"], out["upper"] = list(arm.lower), list(arm.upper)
    return out


def _tray_fields(costs: CostModel) -> dict[str, Any]:
    """The optional tray fields of ``tableclear-problem/1``: ``capacity`` (only when the tray
    is not unlimited) and ``dropoffs`` (only when the scene has some). A ``/1`` scene has
    neither, so its export is unchanged."""
    out: dict[str, Any] = {}
    if costs.capacity is not None:
        out["capacity"] = int(costs.capacity)
    if costs.dropoffs:
        out["dropoffs"] = [
            {
                "id": d.id,
                "pose": [float(x) for x in d.pose],
                "start_nav": float(d.start_nav),
                "to_nav": [float(x) for x in d.to_nav],
                "from_nav": [float(x) for x in d.from_nav],
                "unload_time": float(d.unload_time),
            }
            for d in costs.dropoffs
        ]
    return out


def _load_field(costs: CostModel, a: int) -> dict[str, Any]:
    """An action's optional ``load``: only with a finite tray, and only when it is not 1."""
    if costs.capacity is None or not len(costs.action_load) or int(costs.action_load[a]) == 1:
        return {}
    return {"load": int(costs.action_load[a])}


def problem_dict(costs: CostModel, include_nav: bool = True) -> dict[str, Any]:
    """The cost model as plain ``tableclear-problem/1`` data, with its geometry fields.

    ``robot.mount`` is the arm's DH base frame (frame 0) in the mobile base frame, and
    ``robot.tcp`` the TCP in the DH flange frame (frame 6), each [x, y, z, qx, qy, qz, qw];
    every action's ``q`` uses UR's joint zeros, so ``T_world_base(x, y, yaw) · mount ·
    FK(q) · tcp`` is its ``grasp_pose``. ``include_nav=False`` leaves ``nav`` as None (for
    streaming a large matrix, see :func:`write_problem`).
    """
    actions = [
        {
            "object": int(costs.action_object[a]),
            "base": int(costs.action_base[a]),
            "cost": float(costs.action_time[a]),
            "grasp": costs.action_grasp[a],
            "q": [float(x) for x in costs.action_q[a]],
            "q_pregrasp": [float(x) for x in costs.action_q_pre[a]],
            "q_lift": [float(x) for x in costs.action_q_lift[a]],
            "grasp_pose": pose_to_list(costs.action_T_world_tcp[a]),
            "manipulability": float(costs.action_manipulability[a]),
            **({"blockers": list(costs.action_blockers[a])} if costs.action_blockers[a] else {}),
            **_load_field(costs, a),
        }
        for a in range(len(costs.action_time))
    ]
    return {
        "format": PROBLEM_FORMAT,
        "num_objects": len(costs.object_rows),
        "num_bases": len(costs.bases),
        "start_nav": [float(x) for x in costs.start_nav],
        "nav": [[float(x) for x in r] for r in costs.nav] if include_nav else None,
        "actions": actions,
        "end_nav": None,
        **_tray_fields(costs),
        **_geometry_fields(costs),
    }


def npz_columns(costs: CostModel) -> Columns:
    """The export of :func:`problem_dict` as the binary container's columns, straight from
    the cost model's arrays (no per-action dicts, no nested lists of ``nav``)."""
    cols = Columns(
        {
            "format": PROBLEM_FORMAT,
            "num_objects": len(costs.object_rows),
            "num_bases": len(costs.bases),
        }
    )
    tray = _tray_fields(costs)
    if "capacity" in tray:
        cols.meta["capacity"] = tray["capacity"]
    n_act = len(costs.action_time)
    load = np.ones(n_act, dtype=np.int64)
    if costs.capacity is not None and len(costs.action_load):
        load = costs.action_load.astype(np.int64)
    poses = costs.action_T_world_tcp.reshape(-1, 4, 4)
    grasp_pose = np.concatenate([poses[:, :3, 3], matrix_to_quat(poses[:, :3, :3])], axis=1)
    cols.arrays.update(
        {
            "start_nav": np.asarray(costs.start_nav, dtype=np.float64),
            "nav": np.asarray(costs.nav, dtype=np.float64),
            "actions/object": costs.action_object.astype(np.int64),
            "actions/base": costs.action_base.astype(np.int64),
            "actions/cost": costs.action_time.astype(np.float64),
            "actions/load": load,
            **blocker_columns(costs.action_blockers),
            "actions/grasp": np.array(costs.action_grasp, dtype=str).reshape(n_act),
            "actions/q": costs.action_q.reshape(n_act, 6),
            "actions/q_pregrasp": costs.action_q_pre.reshape(n_act, 6),
            "actions/q_lift": costs.action_q_lift.reshape(n_act, 6),
            "actions/grasp_pose": grasp_pose.reshape(n_act, 7),
            "actions/manipulability": costs.action_manipulability.astype(np.float64),
        }
    )
    extra = ["grasp", "q", "q_pregrasp", "q_lift", "grasp_pose", "manipulability"]
    cols.meta["actions"] = {
        "count": n_act,
        "layouts": [extra] if n_act else [],
        "columns": extra if n_act else [],
        "json": {},
        "sparse": {},
    }
    if "dropoffs" in tray:
        add_dropoffs(tray["dropoffs"], cols)
    add_top_extra(_geometry_fields(costs), cols)
    return cols


def write_problem(costs: CostModel, path: str | Path) -> Path:
    """Write the problem atomically: the binary container when ``path`` ends in ``.npz``
    (:mod:`tableclear.planning.problem_npz`), else JSON with the navigation matrix streamed
    row by row.

    A K×K matrix as nested Python lists holds a float object and a list slot per entry
    (tens of bytes, against numpy's 8); streaming keeps that overhead at one row.
    """
    if is_npz(path):
        return write_columns(path, npz_columns(costs))
    marker = "__nav_rows__"
    head = problem_dict(costs, include_nav=False)
    head["nav"] = marker
    text = json.dumps(head, separators=(",", ":"))
    before, after = text.split(json.dumps(marker), 1)

    def write(f: Any) -> None:
        f.write(before)
        f.write("[")
        for i, row in enumerate(costs.nav):
            if i:
                f.write(",")
            f.write(json.dumps([float(x) for x in row], separators=(",", ":")))
        f.write("]")
        f.write(after)
        f.write("\n")

    return atomic_write(path, write)


def to_problem(costs: CostModel) -> Problem:
    """The cost model as a validated :class:`~tableclear.planning.Problem`, geometry kept."""
    # Only the grasp name rides along per action: the joint solutions and grasp poses stay
    # in the cost model's arrays, so nothing is converted to lists just to be dropped.
    actions = [
        Action(
            int(costs.action_object[a]),
            int(costs.action_base[a]),
            float(costs.action_time[a]),
            {"grasp": costs.action_grasp[a]},
            blockers=costs.action_blockers[a],
            load=int(_load_field(costs, a).get("load", 1)),
        )
        for a in range(len(costs.action_time))
    ]
    dropoffs = [
        Dropoff(
            float(d.start_nav),
            np.asarray(d.to_nav, dtype=np.float64),
            np.asarray(d.from_nav, dtype=np.float64),
            float(d.unload_time),
            {"id": d.id, "pose": [float(x) for x in d.pose]},
        )
        for d in costs.dropoffs
    ]
    return Problem(
        len(costs.object_rows),
        len(costs.bases),
        costs.start_nav,
        costs.nav,
        actions,
        extra=_geometry_fields(costs),
        source=f"costs of the scene (λ = {costs.grid.lam:g} m)",
        capacity=costs.capacity,
        dropoffs=dropoffs,
    )

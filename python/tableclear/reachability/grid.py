"""The base pose grid: its steps, what a grid costs before it is built, and regions of it.

:class:`GridSpec` is the world-aligned grid of floor poses ``(i λ, j λ, k φ)`` that the
candidates of every grasp are drawn from (:mod:`tableclear.reachability.candidates`);
:func:`grid_problems` checks its steps and :func:`grid_budget_problem` refuses a grid whose
reach check would be too large, before any pose is built; a :class:`Region` restricts it
to boxes around some poses (the coarse-to-fine planner, :mod:`tableclear.refine`).
"""

from __future__ import annotations

import math
import os
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from tableclear.errors import UserInputError
from tableclear.geometry import FloatArray, IntArray
from tableclear.robot.model import RobotModel


def grid_problems(lam: float, phi: float) -> list[tuple[str, str]]:
    """What is wrong with a grid step ``lam`` (m) and yaw step ``phi`` (rad), as pairs of
    the parameter's name (``lambda``, ``phi``) and a message; empty when both are valid."""
    problems = []
    if not (math.isfinite(lam) and lam > 0):
        problems.append(("lambda", f"must be a positive length in m, got {lam:g}"))
    n = 2 * math.pi / phi if phi > 0 else math.nan
    if not (math.isfinite(n) and abs(n - round(n)) < 1e-6 and round(n) >= 1):
        problems.append(
            (
                "phi",
                f"must divide 360° into whole steps (e.g. 45, 22.5), got {math.degrees(phi):g}°",
            )
        )
    return problems


MAX_GRID_POSES = 500_000
"""Most grid poses checked for reach, summed over the objects (``TABLECLEAR_MAX_GRID_POSES``
raises it). Measured with the shipped robot: about 20 KB and 0.3 ms per pose and object
(about 17 grasps each), so the cap is about 10 GB and a few minutes."""
MAX_GRID_POSES_ENV = "TABLECLEAR_MAX_GRID_POSES"
BYTES_PER_GRID_POSE = 20_000
SECONDS_PER_GRID_POSE = 3e-4


def reach_radius(robot: RobotModel) -> float:
    """Farthest horizontal distance from a base pose to the point of the flange that the
    arm's reach bound is about (a UR arm's wrist centre), m: the bound's radius plus the
    horizontal offset of its centre from the base (see
    :meth:`~tableclear.robot.kinematics.Kinematics.reach_bound`)."""
    from tableclear.robot.kinematics import kinematics_of

    p, _, r = kinematics_of(robot).reach_bound()
    centre = robot.T_base_arm @ np.r_[p, 1.0]
    return r + float(np.hypot(centre[0], centre[1]))


def grid_budget_problem(
    robot: RobotModel, lam: float, phi: float, n_objects: int, region: Region | None = None
) -> str | None:
    """A message when the reach check of this grid would be too large, else None.

    Around each grasp, :meth:`CandidateEvaluator.prefilter` builds about
    ``pi (r + lam)^2 / lam^2`` positions times ``2 pi / phi`` yaws, ``r`` the reach radius;
    within a ``region``, at most the grid poses of its boxes.
    """
    env = os.environ.get(MAX_GRID_POSES_ENV)
    try:
        cap = int(env) if env else MAX_GRID_POSES
    except ValueError:
        cap = 0
    if cap < 1:
        raise UserInputError(f"{MAX_GRID_POSES_ENV}={env!r}: must be an integer >= 1")
    r = reach_radius(robot)
    n_yaw = round(2 * math.pi / phi)
    per_grasp = math.pi * (r + lam) ** 2 / lam**2 * n_yaw
    if region is not None:
        in_boxes = sum(
            (2 * hx / lam + 1) ** 2 * min(n_yaw, 2 * hy / phi + 1)
            for (_, _, _, hx, hy) in region.boxes
        )
        per_grasp = min(per_grasp, in_boxes)
    total = per_grasp * max(n_objects, 1)
    if total <= cap:
        return None
    # lam at which per_grasp * n_objects == cap: (r + lam) / lam = sqrt(cap / (pi n_yaw n))
    ratio = math.sqrt(cap / (math.pi * n_yaw * max(n_objects, 1)))
    lam_min = f"{r / (ratio - 1):.3g}" if ratio > 1 else "(none: fewer objects)"
    return (
        f"λ = {lam:g} m and φ = {math.degrees(phi):g}° give about {per_grasp:,.0f} base poses "
        f"to check around each grasp of {n_objects} objects (reach {r:.2f} m): about "
        f"{total * BYTES_PER_GRID_POSE / 1e9:,.1f} GB and {total * SECONDS_PER_GRID_POSE:,.0f} s,"
        f" past the cap of {cap:,} poses x objects; use --lambda {lam_min} or more, a coarser "
        f"--phi, or raise the cap with {MAX_GRID_POSES_ENV}=<n> (docs/errors.md)"
    )


@dataclass(frozen=True)
class GridSpec:
    """The base pose grid: translation step ``lam`` (m) and yaw step ``phi`` (rad).

    Grid poses are ``(i lam, j lam, k phi)`` for integers i, j and k = 0 .. n_yaw - 1, aligned
    with the world frame so that every object sees the same poses.
    """

    lam: float
    phi: float

    def __post_init__(self) -> None:
        if problems := grid_problems(self.lam, self.phi):
            raise UserInputError(*(f"{name} {msg}" for name, msg in problems))

    @property
    def n_yaw(self) -> int:
        """Number of yaw steps."""
        return round(2 * np.pi / self.phi)

    def pose(self, ix: IntArray, iy: IntArray, iyaw: IntArray) -> FloatArray:
        """Planar poses (M, 3) of grid indices."""
        return np.column_stack([ix * self.lam, iy * self.lam, iyaw * self.phi])


@dataclass(frozen=True)
class Region:
    """Base poses near some centres: the union of boxes ``(x, y, yaw, half_xy, half_yaw)``,
    each the poses within ``half_xy`` (m) of the centre in x and in y and within
    ``half_yaw`` (rad, wrapped) of its yaw.

    The cost computation's ``region`` option (:func:`tableclear.costs.problem.compute_costs`):
    only the grid poses inside it are candidates, so a fine grid is evaluated only there (the
    coarse-to-fine planner, :mod:`tableclear.refine`). Bounds are inclusive, with a 1e-9
    slack so that poses exactly on a box's edge belong to it; a box of zero half-widths is
    its centre alone (when that is a grid pose).

    ``objects`` (None: every box holds candidates of every object) gives, per box, the scene
    object rows whose grasps are evaluated in it (``()``: all of them), e.g. to move a base
    pose with the objects grasped from it fixed. ``grasps`` (None: every grasp) gives, per
    box, ``(object row, grasp name)`` pairs: the objects named there are evaluated in it with
    those grasps only, the others with all of theirs (``()``: no restriction).
    """

    boxes: tuple[tuple[float, float, float, float, float], ...]
    objects: tuple[tuple[int, ...], ...] | None = None
    grasps: tuple[tuple[tuple[int, str], ...], ...] | None = None

    def __post_init__(self) -> None:
        if self.objects is not None and len(self.objects) != len(self.boxes):
            raise ValueError("Region.objects needs one entry per box")
        if self.grasps is not None and len(self.grasps) != len(self.boxes):
            raise ValueError("Region.grasps needs one entry per box")
        for b in self.boxes:
            if len(b) != 5 or not all(math.isfinite(v) for v in b):
                raise UserInputError(f"region box must be 5 finite numbers, got {b!r}")
            if b[3] < 0 or b[4] < 0:
                raise UserInputError(f"region half-widths must be >= 0, got {b[3]!r}, {b[4]!r}")

    @classmethod
    def around(cls, centres: Iterable[Sequence[float]], half_xy: float, half_yaw: float) -> Region:
        """Boxes of the same half-widths (m, rad) around poses (x, y, yaw)."""
        return cls(
            tuple(
                (float(c[0]), float(c[1]), float(c[2]), float(half_xy), float(half_yaw))
                for c in centres
            )
        )

    def __or__(self, other: Region) -> Region:
        if self.per_box is None and other.per_box is None:
            return Region(tuple(dict.fromkeys((*self.boxes, *other.boxes))))
        uniq = list(
            dict.fromkeys(
                (
                    *zip(self.boxes, self.object_sets, self.grasp_sets, strict=True),
                    *zip(other.boxes, other.object_sets, other.grasp_sets, strict=True),
                )
            )
        )
        grasps = (
            None if self.grasps is None and other.grasps is None else tuple(g for *_, g in uniq)
        )
        return Region(tuple(b for b, _, _ in uniq), tuple(o for _, o, _ in uniq), grasps)

    @property
    def per_box(self) -> str | None:
        """Which per-box restriction the region has (``"objects"``, ``"grasps"``), if any."""
        if self.grasps is not None:
            return "grasps"
        return "objects" if self.objects is not None else None

    @property
    def object_sets(self) -> list[tuple[int, ...]]:
        """Per box, the object rows it is for (``()``: all)."""
        return list(self.objects) if self.objects is not None else [()] * len(self.boxes)

    @property
    def grasp_sets(self) -> list[tuple[tuple[int, str], ...]]:
        """Per box, the (object row, grasp name) pairs its named objects are limited to."""
        return list(self.grasps) if self.grasps is not None else [()] * len(self.boxes)

    def for_object(self, n: int) -> Region:
        """The boxes that hold candidates of scene object ``n`` (with any of its grasps), as
        a region for all."""
        if self.objects is None:
            return Region(self.boxes)
        return Region(
            tuple(b for b, o in zip(self.boxes, self.objects, strict=True) if not o or n in o)
        )

    def for_grasp(self, n: int, grasp: str) -> Region:
        """The boxes that hold candidates of scene object ``n`` with grasp ``grasp``, as a
        region for all."""
        out = []
        for b, o, g in zip(self.boxes, self.object_sets, self.grasp_sets, strict=True):
            if (not o or n in o) and ((n, grasp) in g or all(m != n for m, _ in g)):
                out.append(b)
        return Region(tuple(out))

    @property
    def centres(self) -> list[tuple[float, float, float]]:
        """The boxes' centres (x, y, yaw)."""
        return [(b[0], b[1], b[2]) for b in self.boxes]

    def contains(self, poses: FloatArray) -> npt.NDArray[np.bool_]:
        """Which of the poses (M, 3) lie in the region."""
        p = np.asarray(poses, dtype=np.float64).reshape(-1, 3)
        out = np.zeros(len(p), dtype=bool)
        for cx, cy, cyaw, hxy, hyaw in self.boxes:
            dyaw = np.abs((p[:, 2] - cyaw + np.pi) % (2 * np.pi) - np.pi)
            out |= (
                (np.abs(p[:, 0] - cx) <= hxy + 1e-9)
                & (np.abs(p[:, 1] - cy) <= hxy + 1e-9)
                & (dyaw <= hyaw + 1e-9)
            )
        return out

    def indices(self, grid: GridSpec) -> IntArray:
        """The grid indices (U, 3) of every grid pose in the region, sorted, distinct."""
        parts = []
        for cx, cy, _, hxy, _ in self.boxes:
            ix = np.arange(
                math.ceil((cx - hxy) / grid.lam - 1e-9),
                math.floor((cx + hxy) / grid.lam + 1e-9) + 1,
            )
            iy = np.arange(
                math.ceil((cy - hxy) / grid.lam - 1e-9),
                math.floor((cy + hxy) / grid.lam + 1e-9) + 1,
            )
            mx, my, mk = np.meshgrid(ix, iy, np.arange(grid.n_yaw), indexing="ij")
            parts.append(np.column_stack([mx.ravel(), my.ravel(), mk.ravel()]).astype(np.int64))
        if not parts:
            return np.zeros((0, 3), dtype=np.int64)
        idx = np.unique(np.vstack(parts), axis=0)
        out: IntArray = idx[self.contains(grid.pose(idx[:, 0], idx[:, 1], idx[:, 2]))]
        return out

    def key(self) -> list[list[float]]:
        """The region as plain numbers (for cache keys)."""
        if self.per_box is not None:
            raise ValueError(
                f"a region with per-box {self.per_box} has no single cache key: split it"
            )
        return [[round(float(v), 9) for v in b] for b in self.boxes]

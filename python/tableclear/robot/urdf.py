"""Any serial arm from a URDF: the chain between two links, its FK and its numerical IK.

The URDF is parsed with `yourdfpy <https://github.com/clemense/yourdfpy>`_ (imported on first
use; install it with ``pip install yourdfpy``). :func:`load_urdf_chain` extracts the unique
path from ``base_link`` to ``tip_link`` as a :class:`SerialChain`: per movable joint the fixed
transform before it (its ``origin``, with the fixed joints before it folded in), its axis,
its type and its limits, then the fixed transform to the tip. FK and IK run in the Rust core
(``_core.chain_fk``, ``_core.numeric_ik``; see ``src/kinematics/numeric/`` and
``docs/kinematics.md``).

A robot file names such an arm as ``arm: {urdf: path, base_link: ..., tip_link: ...}`` with
its mount, home and acceleration and jerk limits (:class:`~tableclear.robot.model.UrdfArmSpec`;
a relative ``urdf`` path is taken from the robot file's directory), and
:class:`~tableclear.robot.kinematics.ChainKinematics` plans with it.
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from tableclear import _core
from tableclear.errors import UserInputError
from tableclear.geometry import FloatArray

MIN_DOF = 6
MAX_DOF = 7

_MOVABLE = ("revolute", "continuous", "prismatic")


@dataclass(frozen=True)
class NumericIkSolutions:
    """Distinct IK solutions of a batch of targets.

    Attributes
    ----------
    q
        (N, S, D) joint values (rad or m); slots past ``count[i]`` hold NaN.
    count
        (N,) number of solutions found for each target.
    """

    q: FloatArray
    count: np.ndarray[tuple[int], np.dtype[np.int64]]

    @property
    def valid(self) -> np.ndarray[tuple[int, int], np.dtype[np.bool_]]:
        """(N, S) True for the slots that hold a solution."""
        slots = np.arange(self.q.shape[1])
        out: np.ndarray[tuple[int, int], np.dtype[np.bool_]] = slots[None, :] < self.count[:, None]
        return out


@dataclass(frozen=True, eq=False)
class SerialChain:
    """A serial chain of 6 or 7 movable joints from a URDF.

    Attributes
    ----------
    source
        The URDF file it was read from.
    base_link, tip_link
        The chain's end links; poses are of ``tip_link`` in ``base_link``.
    joint_names
        The movable joints, base first.
    origins
        (D, 4, 4) fixed transform from the previous joint's child frame (or ``base_link``) to
        joint ``i``'s frame, fixed joints in between folded in.
    tip
        (4, 4) fixed transform from the last joint's child link to ``tip_link``.
    axes
        (D, 3) unit joint axes in their joint frames.
    prismatic
        (D,) True for prismatic joints (else revolute or continuous).
    lower, upper
        (D,) position limits (continuous joints: -inf, inf).
    velocity
        (D,) velocity limits (inf where the URDF gives none for a continuous joint).
    """

    source: str
    base_link: str
    tip_link: str
    joint_names: tuple[str, ...]
    origins: FloatArray
    tip: FloatArray
    axes: FloatArray
    prismatic: np.ndarray[tuple[int], np.dtype[np.bool_]]
    lower: FloatArray
    upper: FloatArray
    velocity: FloatArray

    @property
    def dof(self) -> int:
        """Number of movable joints."""
        return len(self.joint_names)

    def digest(self) -> str:
        """A hash of the chain's geometry and limits (for cache keys)."""
        h = hashlib.sha256()
        for a in (self.origins, self.tip, self.axes, self.prismatic, self.lower, self.upper):
            h.update(np.ascontiguousarray(a).tobytes())
        h.update(self.velocity.tobytes())
        h.update("\0".join(self.joint_names).encode())
        return h.hexdigest()[:16]

    def frames(self, q: FloatArray) -> FloatArray:
        """Link frames for joints (N, D): (N, D + 1, 4, 4) poses in ``base_link``.

        Frame 0 is ``base_link``, frame ``i`` (1 <= i < D) the child link of the ``i``-th
        movable joint, and frame D ``tip_link`` (the child of the last joint times ``tip``).
        """
        qa = np.asarray(q, dtype=np.float64).reshape(-1, self.dof)
        n, d = qa.shape
        out = np.empty((n, d + 1, 4, 4))
        out[:, 0] = np.eye(4)
        m = np.broadcast_to(np.eye(4), (n, 4, 4))
        for i in range(d):
            j = np.broadcast_to(np.eye(4), (n, 4, 4)).copy()
            if self.prismatic[i]:
                j[:, :3, 3] = qa[:, i, None] * self.axes[i]
            else:
                j[:, :3, :3] = _rotations(self.axes[i], qa[:, i])
            m = m @ self.origins[i] @ j
            out[:, i + 1] = m
        out[:, d] = m @ self.tip
        return out

    def joint_frames_before_tip(self, frames: FloatArray) -> FloatArray:
        """(N, D, 4, 4): the child frame of every joint (frame D without ``tip``)."""
        out = frames[:, 1:].copy()
        out[:, -1] = frames[:, -1] @ np.linalg.inv(self.tip)
        return out

    def fk(self, q: FloatArray) -> FloatArray:
        """Poses of ``tip_link`` in ``base_link``: (N, 4, 4) for (N, D), or (4, 4) for (D,)."""
        qa = np.asarray(q, dtype=np.float64)
        single = qa.ndim == 1
        q2 = np.ascontiguousarray(qa.reshape(-1, self.dof))
        if not np.isfinite(q2).all():
            raise UserInputError("fk: joint values must be finite")
        out = _core.chain_fk(
            self.origins, self.axes, self.prismatic, self.tip, self.lower, self.upper, q2
        )
        return out[0] if single else out

    def ik(
        self,
        targets: FloatArray,
        max_solutions: int = 8,
        *,
        n_seeds: int = 48,
        max_iters: int = 20,
        tol: float = 1e-6,
        min_distance: float = 1e-3,
        warm_start: bool = True,
        redundant_joint: int | None = None,
        redundant_samples: int = 8,
        table_size: int = 4096,
    ) -> NumericIkSolutions:
        """Distinct IK solutions within the limits for poses of ``tip_link`` (N, 4, 4).

        Levenberg-Marquardt from deterministic seeds (the previous target's first solution
        when ``warm_start``, then the ``n_seeds`` of ``table_size`` Halton configurations
        whose tip poses are nearest the target); every solution is re-checked by
        FK within ``tol`` m and ``tol`` rad. For 7 joints, after the first solution the
        ``redundant_joint`` (default: the last) is locked at ``redundant_samples`` values
        and the other six solved. See ``docs/kinematics.md``.
        """
        t = np.ascontiguousarray(np.asarray(targets, dtype=np.float64).reshape(-1, 4, 4))
        if not np.isfinite(t).all():
            raise UserInputError("ik: targets must be finite")
        r = -1 if redundant_joint is None else redundant_joint
        q, count = _core.numeric_ik(
            self.origins,
            self.axes,
            self.prismatic,
            self.tip,
            self.lower,
            self.upper,
            t,
            max_solutions=max_solutions,
            n_seeds=n_seeds,
            max_iters=max_iters,
            tol=tol,
            min_distance=min_distance,
            warm_start=warm_start,
            redundant_joint=r,
            redundant_samples=redundant_samples,
            table_size=table_size,
        )
        return NumericIkSolutions(q, count)


def _rotations(axis: FloatArray, angle: FloatArray) -> FloatArray:
    """(N, 3, 3) rotations about a unit ``axis`` by ``angle`` (N,) (Rodrigues)."""
    k = np.array([[0.0, -axis[2], axis[1]], [axis[2], 0.0, -axis[0]], [-axis[1], axis[0], 0.0]])
    s, c = np.sin(angle)[:, None, None], np.cos(angle)[:, None, None]
    out: FloatArray = np.eye(3) + s * k + (1.0 - c) * (k @ k)
    return out


def _load_urdf(path: Path) -> Any:
    try:
        import yourdfpy
    except ImportError as e:  # pragma: no cover - depends on the installation
        raise UserInputError(
            f"{path}: reading a URDF needs the yourdfpy package (pip install yourdfpy)"
        ) from e
    if not path.is_file():
        raise UserInputError(f"{path}: no such URDF file")
    from lxml import etree  # a dependency of yourdfpy

    try:
        # yourdfpy recovers from malformed XML; a robot file must be well-formed.
        etree.parse(str(path))
    except etree.XMLSyntaxError as e:
        raise UserInputError(f"{path}: not a well-formed URDF (XML): {e}") from e
    try:
        return yourdfpy.URDF.load(str(path), build_scene_graph=False, load_meshes=False)
    except Exception as e:  # yourdfpy raises bare exceptions of several kinds on bad XML
        raise UserInputError(f"{path}: not a readable URDF ({type(e).__name__}: {e})") from e


def load_urdf_chain(path: str | Path, base_link: str, tip_link: str) -> SerialChain:
    """The serial chain from ``base_link`` to ``tip_link`` of a URDF file.

    Raises
    ------
    UserInputError
        Naming the file and the element: a missing link, a link with two parents (a closed
        loop), no path from base to tip, a mimic, floating or planar joint on the path, a
        revolute or prismatic joint without ``<limit lower upper velocity>``, or fewer than 6
        or more than 7 movable joints.
    """
    path = Path(path)
    robot = _load_urdf(path).robot
    src = str(path)
    links = {link.name for link in robot.links}
    for role, name in (("base_link", base_link), ("tip_link", tip_link)):
        if name not in links:
            raise UserInputError(f"{src}: {role} {name!r} is not a <link> of robot {robot.name!r}")
    parent_joint: dict[str, Any] = {}
    for j in robot.joints:
        for end in (j.parent, j.child):
            if end not in links:
                raise UserInputError(f"{src}: joint {j.name!r} names link {end!r}, not a <link>")
        if j.child in parent_joint:
            raise UserInputError(
                f"{src}: link {j.child!r} is the child of joints {parent_joint[j.child].name!r} "
                f"and {j.name!r}: a closed loop, not a tree"
            )
        parent_joint[j.child] = j
    # Walk from the tip to the base: every link has at most one parent, so the path is unique.
    path_joints: list[Any] = []
    link, seen = tip_link, {tip_link}
    while link != base_link:
        j = parent_joint.get(link)
        if j is None:
            raise UserInputError(
                f"{src}: no path from base_link {base_link!r} to tip_link {tip_link!r} "
                f"(link {link!r} has no parent joint)"
            )
        link = j.parent
        if link in seen:  # pragma: no cover - excluded by the one-parent check
            raise UserInputError(f"{src}: joint {j.name!r} closes a loop")
        seen.add(link)
        path_joints.append(j)
    path_joints.reverse()

    names: list[str] = []
    origins: list[FloatArray] = []
    axes: list[FloatArray] = []
    prismatic: list[bool] = []
    lower: list[float] = []
    upper: list[float] = []
    velocity: list[float] = []
    pending = np.eye(4)
    for j in path_joints:
        origin = np.eye(4) if j.origin is None else np.asarray(j.origin, dtype=np.float64)
        pending = pending @ origin
        if j.type == "fixed":
            continue
        if j.type not in _MOVABLE:
            raise UserInputError(
                f"{src}: joint {j.name!r} has type {j.type!r}; a chain takes revolute, "
                "continuous, prismatic and fixed joints"
            )
        if j.mimic is not None:
            raise UserInputError(
                f"{src}: joint {j.name!r} mimics {j.mimic.joint!r}; mimic joints are not "
                "supported on the arm chain"
            )
        axis = np.asarray(j.axis if j.axis is not None else (1.0, 0.0, 0.0), dtype=np.float64)
        norm = float(np.linalg.norm(axis))
        if not (np.isfinite(axis).all() and norm > 1e-9):
            raise UserInputError(f"{src}: joint {j.name!r} has a zero or invalid <axis>")
        lim = j.limit
        if j.type == "continuous":
            lo, hi = -np.inf, np.inf
            vel = np.inf if lim is None or lim.velocity is None else float(lim.velocity)
        else:
            if lim is None or lim.lower is None or lim.upper is None:
                raise UserInputError(
                    f"{src}: {j.type} joint {j.name!r} has no <limit lower=... upper=...>"
                )
            if lim.velocity is None:
                raise UserInputError(f"{src}: joint {j.name!r}: <limit> has no velocity")
            lo, hi, vel = float(lim.lower), float(lim.upper), float(lim.velocity)
            if not (np.isfinite([lo, hi]).all() and lo <= hi):
                raise UserInputError(
                    f"{src}: joint {j.name!r}: limits [{lo}, {hi}] are not an interval"
                )
        if not vel > 0:
            raise UserInputError(f"{src}: joint {j.name!r}: velocity limit {vel} is not > 0")
        names.append(j.name)
        origins.append(pending)
        pending = np.eye(4)
        axes.append(axis / norm)
        prismatic.append(j.type == "prismatic")
        lower.append(lo)
        upper.append(hi)
        velocity.append(vel)
    if not MIN_DOF <= len(names) <= MAX_DOF:
        raise UserInputError(
            f"{src}: the chain {base_link!r} -> {tip_link!r} has {len(names)} movable joints "
            f"({', '.join(names) or 'none'}); 6 or 7 are supported"
        )
    return SerialChain(
        source=src,
        base_link=base_link,
        tip_link=tip_link,
        joint_names=tuple(names),
        origins=np.ascontiguousarray(origins, dtype=np.float64),
        tip=np.ascontiguousarray(pending, dtype=np.float64),
        axes=np.ascontiguousarray(axes, dtype=np.float64),
        prismatic=np.asarray(prismatic, dtype=bool),
        lower=np.asarray(lower, dtype=np.float64),
        upper=np.asarray(upper, dtype=np.float64),
        velocity=np.asarray(velocity, dtype=np.float64),
    )

"""Collision capsules fitted to a URDF arm's link geometry (``tableclear robot capsules``).

For each link frame of the chain ``base_link`` -> ``tip_link`` (frame 0 is ``base_link``,
frame ``i`` the child link of the ``i``-th movable joint, the last ``tip_link``; see
:class:`~tableclear.robot.urdf.SerialChain`), the ``<collision>`` geometry of every link
rigidly attached to it (through fixed joints) is gathered as points in that frame, and one
capsule bounds them all:

* a box contributes its 8 corners; a cylinder two polygons of :data:`CIRCLE_POINTS` corners
  drawn around its circles (so that the polygons' hull holds the circles); a sphere the 8
  corners of its bounding cube; a mesh (read with trimesh; the ``mesh`` extra) its vertices;
* a capsule is convex, so a capsule that holds those points holds their convex hull, and so
  the geometry: the fit is conservative by construction;
* the capsule's axis starts as the points' principal axis and is turned and moved while that
  lowers the capsule's volume; its radius is the largest distance of a point from that axis (plus
  ``padding``); its ends are pulled in as far as the end caps still hold every point.

Links behind a movable joint that is not on the chain (a gripper's fingers) are left out and
listed: the robot file's ``finger-*`` capsules model the fingers, open and closed. A link with
no ``<collision>`` uses its ``<visual>`` geometry, and one with neither gets no capsule.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from tableclear.errors import UserInputError
from tableclear.geometry import FloatArray
from tableclear.robot.urdf import _load_urdf, load_urdf_chain

CIRCLE_POINTS = 32
"""Corners of the polygon drawn around each circle of a cylinder."""


@dataclass(frozen=True)
class FittedCapsule:
    """One fitted capsule: segment ``a``-``b`` and ``radius`` in link frame ``frame``."""

    name: str
    frame: int
    a: FloatArray
    b: FloatArray
    radius: float
    links: tuple[str, ...]

    def to_spec(self) -> dict[str, Any]:
        """The robot file's capsule entry (``collision.capsules``)."""

        def r(v: FloatArray) -> list[float]:
            return [round(float(x), 6) for x in v]

        return {
            "name": self.name,
            "frame": self.frame,
            "a": r(self.a),
            "b": r(self.b),
            "radius": round(float(self.radius) + 5e-7, 6),  # rounded up: stays conservative
        }


@dataclass(frozen=True)
class CapsuleFit:
    """The capsules of a chain, and the links left out (behind joints off the chain)."""

    capsules: list[FittedCapsule]
    skipped: list[str] = field(default_factory=list)
    no_geometry: list[str] = field(default_factory=list)


def _along(d: FloatArray, u: FloatArray) -> tuple[float, float, float]:
    """The capsule about the line through the centroid along unit ``u``: (lo, hi, r)."""
    t = d @ u
    radial = np.linalg.norm(d - t[:, None] * u, axis=1)
    r = float(radial.max())
    # Every point must lie within r of the segment [lo, hi] along u: beyond an end it is in
    # the cap when (t - end)^2 + radial^2 <= r^2.
    slack = np.sqrt(np.maximum(r * r - radial * radial, 0.0))
    hi = float((t - slack).max())
    lo = float((t + slack).min())
    if lo > hi:  # a ball holds them all
        lo = hi = 0.5 * (lo + hi)
    return lo, hi, r


def _volume(lo: float, hi: float, r: float) -> float:
    return math.pi * r * r * (hi - lo) + 4.0 / 3.0 * math.pi * r**3


def fit_capsule(points: FloatArray, padding: float = 0.0) -> tuple[FloatArray, FloatArray, float]:
    """A capsule ``(a, b, radius)`` holding every point (N, 3), the radius grown by ``padding``.

    The axis starts as the principal axis of the points through their centroid and is then
    turned and moved across, in shrinking steps, while that lowers the capsule's volume; the radius is the largest distance from
    the axis; each end is pulled in to where its cap still holds the points beyond it.
    """
    p = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    if not len(p) or not np.isfinite(p).all():
        raise ValueError("fit_capsule needs finite points")
    c = p.mean(axis=0)
    d = p - c
    if len(p) > 1 and np.abs(d).max() > 0:
        _, _, vt = np.linalg.svd(d, full_matrices=False)
        u = vt[0]
    else:
        u = np.array([0.0, 0.0, 1.0])
    best = _along(d, u)
    o = np.zeros(3)  # the line's offset from the centroid, across u
    size = float(np.abs(d).max()) or 1.0
    for step in (0.1, 0.03, 0.01, 0.003, 0.001):
        improved = True
        while improved:
            improved = False
            e1 = np.cross(u, [1.0, 0.0, 0.0] if abs(u[0]) < 0.9 else [0.0, 1.0, 0.0])
            e1 /= np.linalg.norm(e1)
            e2 = np.cross(u, e1)
            for k in range(16):
                e = e1 * math.cos(k * math.pi / 4) + e2 * math.sin(k * math.pi / 4)
                if k < 8:  # turn the axis
                    v, o2 = u * math.cos(step) + e * math.sin(step), o
                else:  # move the line across it
                    v, o2 = u, o + e * step * size
                cand = _along(d - o2, v)
                if _volume(*cand) < _volume(*best) * (1 - 1e-9):
                    u, o, best, improved = v, o2, cand, True
                    break
    lo, hi, r = best
    c = c + o
    return c + lo * u, c + hi * u, r + padding


def _geometry_points(geom: Any, base_dir: Path, src: str, link: str) -> FloatArray:
    """Points whose convex hull holds one URDF geometry, in its own frame."""
    if geom.box is not None:
        h = np.asarray(geom.box.size, dtype=np.float64) / 2
        corners: FloatArray = np.array(
            [[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)], dtype=np.float64
        )
        return corners * h
    if geom.cylinder is not None:
        r = float(geom.cylinder.radius) / math.cos(math.pi / CIRCLE_POINTS)
        half = float(geom.cylinder.length) / 2
        ang = np.arange(CIRCLE_POINTS) * 2 * math.pi / CIRCLE_POINTS
        ring = np.column_stack([r * np.cos(ang), r * np.sin(ang)])
        return np.vstack([np.c_[ring, np.full(len(ring), z)] for z in (-half, half)])
    if geom.sphere is not None:
        r = float(geom.sphere.radius)
        return np.array([[sx, sy, sz] for sx in (-r, r) for sy in (-r, r) for sz in (-r, r)])
    if geom.mesh is not None:
        return _mesh_points(geom.mesh, base_dir, src, link)
    raise UserInputError(
        f"{src}: link {link!r}: a <geometry> with no box, cylinder, sphere or mesh"
    )


def _mesh_points(mesh: Any, base_dir: Path, src: str, link: str) -> FloatArray:
    try:
        import trimesh
    except ImportError as e:  # pragma: no cover - depends on the installation
        raise UserInputError(
            f"{src}: link {link!r} has a mesh; reading it needs trimesh (pip install trimesh)"
        ) from e
    name = str(mesh.filename)
    for prefix in ("package://", "file://"):
        if name.startswith(prefix):
            name = name[len(prefix) :]
    path = Path(name)
    candidates = [path] if path.is_absolute() else [base_dir / path]
    if not path.is_absolute() and len(path.parts) > 1:  # package://pkg/meshes/x.stl
        candidates.append(base_dir / Path(*path.parts[1:]))
    found = next((c for c in candidates if c.is_file()), None)
    if found is None:
        raise UserInputError(
            f"{src}: link {link!r}: mesh {mesh.filename!r} not found (looked for "
            + ", ".join(str(c) for c in candidates)
            + "); give a path relative to the URDF"
        )
    try:
        loaded = trimesh.load(str(found), force="mesh")
    except Exception as e:  # trimesh raises many kinds on bad files
        raise UserInputError(f"{src}: link {link!r}: cannot read mesh {found}: {e}") from e
    v = np.asarray(getattr(loaded, "vertices", ()), dtype=np.float64).reshape(-1, 3)
    if not len(v):
        raise UserInputError(f"{src}: link {link!r}: mesh {found} has no vertices")
    scale = 1.0 if mesh.scale is None else np.asarray(mesh.scale, dtype=np.float64)
    out: FloatArray = v * scale
    return out


def fit_chain_capsules(
    urdf: str | Path, base_link: str, tip_link: str, padding: float = 0.005
) -> CapsuleFit:
    """One capsule per link frame of the chain that carries any geometry (see the module
    docstring), each grown by ``padding`` (m)."""
    if not (math.isfinite(padding) and padding >= 0):
        raise UserInputError(f"padding must be a length >= 0 in m, got {padding!r}")
    path = Path(urdf)
    src = str(path)
    chain = load_urdf_chain(path, base_link, tip_link)
    robot = _load_urdf(path).robot
    parent: dict[str, Any] = {j.child: j for j in robot.joints}
    child_of = {j.name: j.child for j in robot.joints}
    links = {k.name: k for k in robot.links}
    # Which frame each link rides on, and the link's pose in that frame (a fixed transform).
    frame_link = {base_link: 0}
    for i, name in enumerate(chain.joint_names[:-1], start=1):
        frame_link[child_of[name]] = i
    d = chain.dof
    last_child = child_of[chain.joint_names[-1]]
    carried: dict[int, list[tuple[str, FloatArray]]] = {}
    skipped: list[str] = []
    for link in robot.links:
        T = np.eye(4)
        at, ok = link.name, True
        while at not in frame_link and at != last_child and at != tip_link:
            j = parent.get(at)
            # The walk stops at the chain's links, so a movable joint here is off the chain.
            if j is None or j.type != "fixed":
                ok = False
                if j is not None:
                    skipped.append(link.name)
                break
            T = (np.eye(4) if j.origin is None else np.asarray(j.origin)) @ T
            at = j.parent
        if not ok:
            continue
        if at in frame_link:
            frame, T_frame_link = frame_link[at], T
        elif at == tip_link:
            frame, T_frame_link = d, T
        else:  # the last joint's child: frame D is it times tip
            frame, T_frame_link = d, np.linalg.inv(chain.tip) @ T
        carried.setdefault(frame, []).append((link.name, T_frame_link))
    capsules, empty = [], []
    base_dir = path.parent
    for frame in sorted(carried):
        pts, names = [], []
        for name, T in carried[frame]:
            link = links[name]
            shapes = link.collisions or link.visuals
            if not shapes:
                empty.append(name)
                continue
            names.append(name)
            for s in shapes:
                local = _geometry_points(s.geometry, base_dir, src, name)
                origin = np.eye(4) if s.origin is None else np.asarray(s.origin)
                M = T @ origin
                pts.append(local @ M[:3, :3].T + M[:3, 3])
        if not pts:
            continue
        a, b, r = fit_capsule(np.vstack(pts), padding)
        capsules.append(FittedCapsule(names[0], frame, a, b, r, tuple(names)))
    return CapsuleFit(capsules, sorted(skipped), sorted(empty))

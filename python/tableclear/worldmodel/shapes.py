"""Ray casting against the object library's shapes (boxes, upright cylinders) and the table.

Used for the simulated detector's occlusion test: a surface point is seen by a camera when
the segment from the camera to it enters no shape before reaching it. Vectorised over shapes
and rays.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from tableclear.geometry import FloatArray
from tableclear.scene.library import ObjectClass, ObjectLibrary
from tableclear.scene.schema import Scene, Table
from tableclear.worldmodel.rig import Camera

ENTRY_TOLERANCE = 1e-6
"""A segment entering a shape within this fraction of its length of its end point reaches
the point first: the point is on that shape's camera-facing surface."""


@dataclass(frozen=True)
class ShapeSet:
    """Shapes in the world: boxes (``box_*``) and upright cylinders (``cyl_*``).

    Each shape has a frame (rotation ``R``, origin ``t``) in the world; boxes span
    ``[lo, hi]`` in it, cylinders ``x**2 + y**2 <= r**2, 0 <= z <= h``. ``box_owner`` and
    ``cyl_owner`` give the index of the object each shape belongs to (-1 for the table).
    """

    box_R: FloatArray
    box_t: FloatArray
    box_lo: FloatArray
    box_hi: FloatArray
    box_owner: np.ndarray
    cyl_R: FloatArray
    cyl_t: FloatArray
    cyl_r: FloatArray
    cyl_h: FloatArray
    cyl_owner: np.ndarray

    @classmethod
    def from_scene(cls, scene: Scene, library: ObjectLibrary) -> ShapeSet:
        """The scene's objects (by index in ``scene.objects``) and its table (owner -1)."""
        return cls.from_objects(
            [(o.class_name, o.T_world_object) for o in scene.objects], library, scene.table
        )

    @classmethod
    def from_objects(
        cls,
        objects: Sequence[tuple[str, FloatArray]],
        library: ObjectLibrary,
        table: Table | Sequence[Table] | None = None,
    ) -> ShapeSet:
        """Shapes of objects given as (class name, ``T_world_object``), and the table (or
        tables) if given."""
        box: list[tuple[FloatArray, FloatArray, FloatArray, FloatArray, int]] = []
        cyl: list[tuple[FloatArray, FloatArray, float, float, int]] = []
        tables = [] if table is None else [table] if isinstance(table, Table) else list(table)
        for table in tables:
            t_table = table.T_world_table
            length, width, height = table.size
            box.append(
                (
                    t_table[:3, :3],
                    t_table[:3, 3],
                    np.array([-length / 2, -width / 2, 0.0]),
                    np.array([length / 2, width / 2, height]),
                    -1,
                )
            )
        for i, (name, t) in enumerate(objects):
            oc = library[name]
            if oc.shape == "box":
                hx, hy = oc.size[0] / 2, oc.size[1] / 2
                lo, hi = np.array([-hx, -hy, 0.0]), np.array([hx, hy, oc.height])
                box.append((t[:3, :3], t[:3, 3], lo, hi, i))
            else:
                cyl.append((t[:3, :3], t[:3, 3], oc.size[0] / 2, oc.height, i))
        return cls(
            np.array([b[0] for b in box]).reshape(-1, 3, 3),
            np.array([b[1] for b in box]).reshape(-1, 3),
            np.array([b[2] for b in box]).reshape(-1, 3),
            np.array([b[3] for b in box]).reshape(-1, 3),
            np.array([b[4] for b in box], dtype=np.int64),
            np.array([c[0] for c in cyl]).reshape(-1, 3, 3),
            np.array([c[1] for c in cyl]).reshape(-1, 3),
            np.array([c[2] for c in cyl], dtype=np.float64),
            np.array([c[3] for c in cyl], dtype=np.float64),
            np.array([c[4] for c in cyl], dtype=np.int64),
        )

    def entry_params(
        self, origin: FloatArray, targets: FloatArray
    ) -> tuple[FloatArray, np.ndarray]:
        """Where segments from ``origin`` (3,) to ``targets`` (n, 3) enter each shape.

        Returns
        -------
        t_enter : (S, n)
            Segment parameter in [0, 1] at which segment k enters shape s, ``inf`` if it misses.
        owner : (S,)
            Owning object index of each shape, -1 for the table.
        """
        parts = []
        if len(self.box_R):
            parts.append(_boxes_entry(self, origin, targets))
        if len(self.cyl_R):
            parts.append(_cylinders_entry(self, origin, targets))
        owner = np.concatenate([self.box_owner, self.cyl_owner])
        return np.vstack(parts), owner


def _local_rays(
    R: FloatArray, t: FloatArray, origin: FloatArray, targets: FloatArray
) -> tuple[FloatArray, FloatArray]:
    # o_shape (S, 1, 3) and d_shape (S, n, 3): the segments in each shape's frame.
    o_shape = np.einsum("sji,sj->si", R, origin[None, :] - t)[:, None, :]
    d_shape = np.einsum("sji,nj->sni", R, targets - origin[None, :])
    return o_shape, d_shape


def _clip_segment(t_in: FloatArray, t_out: FloatArray) -> FloatArray:
    hit = (t_in <= t_out) & (t_out >= 0.0) & (t_in <= 1.0)
    return np.where(hit, np.maximum(t_in, 0.0), np.inf)


def _boxes_entry(s: ShapeSet, origin: FloatArray, targets: FloatArray) -> FloatArray:
    o, d = _local_rays(s.box_R, s.box_t, origin, targets)
    with np.errstate(divide="ignore", invalid="ignore"):
        inv = 1.0 / d
        t1 = (s.box_lo[:, None, :] - o) * inv
        t2 = (s.box_hi[:, None, :] - o) * inv
    # A ray parallel to a slab (d = 0) is inside it for all t or for none.
    par = d == 0.0
    inside = (o >= s.box_lo[:, None, :]) & (o <= s.box_hi[:, None, :])
    lo = np.where(par, np.where(inside, -np.inf, np.inf), np.minimum(t1, t2))
    hi = np.where(par, np.where(inside, np.inf, -np.inf), np.maximum(t1, t2))
    return _clip_segment(lo.max(axis=2), hi.min(axis=2))


def _cylinders_entry(s: ShapeSet, origin: FloatArray, targets: FloatArray) -> FloatArray:
    o, d = _local_rays(s.cyl_R, s.cyl_t, origin, targets)
    ox, oy, oz = o[..., 0], o[..., 1], o[..., 2]
    dx, dy, dz = d[..., 0], d[..., 1], d[..., 2]
    r = s.cyl_r[:, None]
    a = dx * dx + dy * dy
    b = 2.0 * (ox * dx + oy * dy)
    c = ox * ox + oy * oy - r * r
    disc = b * b - 4.0 * a * c
    with np.errstate(divide="ignore", invalid="ignore"):
        sq = np.sqrt(np.maximum(disc, 0.0))
        r_in = np.where(a > 0, (-b - sq) / (2 * a), np.where(c <= 0, -np.inf, np.inf))
        r_out = np.where(a > 0, (-b + sq) / (2 * a), np.where(c <= 0, np.inf, -np.inf))
        r_in = np.where((a > 0) & (disc < 0), np.inf, r_in)
        z1 = (0.0 - oz) / dz
        z2 = (s.cyl_h[:, None] - oz) / dz
    zpar = dz == 0.0
    zin = (oz >= 0.0) & (oz <= s.cyl_h[:, None])
    z_lo = np.where(zpar, np.where(zin, -np.inf, np.inf), np.minimum(z1, z2))
    z_hi = np.where(zpar, np.where(zin, np.inf, -np.inf), np.maximum(z1, z2))
    return _clip_segment(np.maximum(r_in, z_lo), np.minimum(r_out, z_hi))


def surface_samples(oc: ObjectClass, grid: int) -> FloatArray:
    """Points (m, 3) on the surface of a class's shape, in the object frame, bottom excluded.

    The bottom face rests on the table and is never seen.
    """
    g = max(grid, 2)
    u = (np.arange(g) + 0.5) / g - 0.5  # cell centres in (-0.5, 0.5)
    grid_u, grid_v = np.meshgrid(u, u, indexing="ij")
    uu, vv = grid_u.ravel(), grid_v.ravel()
    sx, sy, h = oc.size
    if oc.shape == "box":
        faces = [
            np.column_stack([np.full_like(uu, sx / 2), uu * sy, (vv + 0.5) * h]),
            np.column_stack([np.full_like(uu, -sx / 2), uu * sy, (vv + 0.5) * h]),
            np.column_stack([uu * sx, np.full_like(uu, sy / 2), (vv + 0.5) * h]),
            np.column_stack([uu * sx, np.full_like(uu, -sy / 2), (vv + 0.5) * h]),
            np.column_stack([uu * sx, vv * sy, np.full_like(uu, h)]),
        ]
        return np.vstack(faces)
    r = sx / 2
    n_around = 4 * g
    ang = 2 * np.pi * (np.arange(n_around) + 0.5) / n_around
    heights = (np.arange(g) + 0.5) / g * h
    aa, hh = np.meshgrid(ang, heights, indexing="ij")
    side = np.column_stack([r * np.cos(aa.ravel()), r * np.sin(aa.ravel()), hh.ravel()])
    rings = [np.zeros((1, 2))]
    for k in range(1, g):
        rr = r * k / g
        m = 4 * k
        a = 2 * np.pi * np.arange(m) / m
        rings.append(np.column_stack([rr * np.cos(a), rr * np.sin(a)]))
    disc = np.vstack(rings)
    top = np.column_stack([disc, np.full(len(disc), h)])
    return np.vstack([side, top])


def visible_fractions(
    objects: Sequence[tuple[str, FloatArray]],
    camera: Camera,
    library: ObjectLibrary,
    grid: int,
    table: Table | Sequence[Table] | None = None,
    targets: Sequence[int] | None = None,
    samples: Mapping[str, FloatArray] | None = None,
) -> FloatArray:
    """Fraction of each target object's camera-facing surface that the camera sees.

    A surface sample counts as camera-facing when its own shape does not hide it, and as
    seen when it is also inside the image and depth range and no other object (or the
    table) hides it.

    Parameters
    ----------
    objects
        Every object as (class name, ``T_world_object``): all of them can occlude.
    targets
        Indices of the objects to evaluate (default: all).
    samples
        Precomputed :func:`surface_samples` per class name (for repeated calls).
    """
    idx = list(range(len(objects))) if targets is None else list(targets)
    if not idx:
        return np.zeros(0)
    shapes = ShapeSet.from_objects(objects, library, table)
    pts, owner = [], []
    for i in idx:
        name, t = objects[i]
        local = samples[name] if samples is not None else surface_samples(library[name], grid)
        pts.append(local @ t[:3, :3].T + t[:3, 3])
        owner.append(np.full(len(local), i))
    p_world = np.vstack(pts)
    point_owner = np.concatenate(owner)
    origin = camera.T_world_camera[:3, 3]
    t_enter, shape_owner = shapes.entry_params(origin, p_world)
    blocks = t_enter < 1.0 - ENTRY_TOLERANCE
    own = shape_owner[:, None] == point_owner[None, :]
    facing = ~(blocks & own).any(axis=0)
    hidden = (blocks & ~own).any(axis=0)
    t_cw = camera.T_camera_world
    p_camera = p_world @ t_cw[:3, :3].T + t_cw[:3, 3]
    seen = facing & ~hidden & camera.in_view(p_camera)
    n = len(objects)
    n_facing = np.bincount(point_owner[facing], minlength=n)[idx]
    n_seen = np.bincount(point_owner[seen], minlength=n)[idx]
    return np.asarray(n_seen / np.maximum(n_facing, 1), dtype=np.float64)

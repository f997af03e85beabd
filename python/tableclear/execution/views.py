"""Visual exploration with the wrist camera: a next-best-view sequence per look (paper Sec. 6).

The paper's demonstrator moves its wrist camera at each base pose until it has a good view
of the object to grasp and a pose estimate with low uncertainty. Here a *view* puts the wrist
camera (:func:`wrist_camera`, a RealSense D405-like :class:`~tableclear.worldmodel.rig.Camera`)
on a circle around the believed object centre, ``view_standoff`` from it and
``view_elevation_deg`` above the table plane, looking at the centre. The circle has
:data:`N_AZIMUTHS` azimuths counted from the direction from the object to the base; only those
within ±90° of it (the robot's side of the object) are candidates (:func:`candidate_views`).

Each view measures the object's floor-plane position ``(x, y)`` with covariance
(:func:`measurement_covariance`)::

    R = Rot(azimuth) diag(sigma_depth**2, sigma_lat**2) Rot(azimuth)^T / visible

``sigma_lat = wrist_position_sigma`` across the optical axis, ``sigma_depth =
wrist_depth_factor * sigma_lat`` along it (projected on the floor); ``visible`` is the fraction
of the object's camera-facing surface the view sees (ray casting against the objects on the
table and the table itself, :func:`~tableclear.worldmodel.shapes.visible_fractions`). Below
``min_visible_fraction`` a view gives no measurement, but still costs ``look_time``.

:func:`explore` starts from the world model's estimate with the isotropic prior
``position_sigma**2 I`` (``view_prior_sigma`` when the scene has none) and repeatedly takes
the unused candidate with the largest expected information gain (:func:`information_gain`)
computed with the *believed* scene's visibility, simulates its measurement from the *true*
scene, and fuses it (Kalman update, :func:`fuse`; a measurement that contradicts the
world model's estimate, :func:`consistent`, drops the prior for the measurements alone: the
object was moved), until the largest standard deviation
``sqrt(lambda_max(P))`` is at most ``view_sigma_threshold``, ``max_views`` views were taken or
no candidate adds information. Ties go to the view nearest the base direction, so that on an
unoccluded table the first view is the one straight from the base: the single look the
executor used to take.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from tableclear.geometry import FloatArray
from tableclear.scene.library import ObjectLibrary
from tableclear.scene.schema import Scene, Table
from tableclear.worldmodel.rig import Camera, CameraPose, DepthNoise, Intrinsics
from tableclear.worldmodel.shapes import surface_samples, visible_fractions

if TYPE_CHECKING:
    from tableclear.execution.records import ExecutionParams

# Intel RealSense D405 (Intel, "Intel RealSense Product Family D400 Series Datasheet",
# rev. 015 and later, D405 section): depth resolution up to 1280x720, depth field of view
# 87° x 58°, ideal range 7 cm to 50 cm, stereo baseline 18 mm. Focal lengths from the field of
# view: fx = 640 / tan(87°/2), fy = 360 / tan(58°/2).
_HFOV, _VFOV = np.radians(87.0), np.radians(58.0)
WRIST_INTRINSICS = Intrinsics(
    width=1280,
    height=720,
    fx=float(640.0 / np.tan(_HFOV / 2)),
    fy=float(360.0 / np.tan(_VFOV / 2)),
    cx=640.0,
    cy=360.0,
)
"""Pinhole intrinsics of the wrist camera (D405 depth stream, 1280x720, 87° x 58°)."""
WRIST_DEPTH = DepthNoise(
    baseline=0.018, subpixel=0.08, lateral_px=1.0, min_depth=0.07, max_depth=0.5
)
"""The wrist camera's depth range (D405: 7-50 cm) and stereo noise. Only the range is used
here (:meth:`Camera.in_view`); the measurement noise is the executor's
``wrist_position_sigma`` (a pose estimate, not one depth pixel)."""
N_AZIMUTHS = 8
"""Azimuths on the view circle, evenly spaced, the first towards the base."""
SURFACE_GRID = 6
"""Surface samples per face side for the visible fraction (as the external detector's)."""
CONSISTENCY_CHI2 = 13.816
"""99.9 % quantile of the chi-square distribution with 2 degrees of freedom: a measurement
whose innovation ``nu^T (P + R)^-1 nu`` exceeds it contradicts the prior (the object is not
where the world model put it, e.g. it was bumped): the estimate restarts from the
measurements alone."""
GAIN_TOL = 1e-9
"""Least information gain (nats) for a view to count as adding information."""


def object_centre(
    class_name: str, T_world_object: FloatArray, library: ObjectLibrary
) -> FloatArray:
    """Centre (3,) of an object's shape: its frame origin (on the table) raised half its height."""
    T = np.asarray(T_world_object, dtype=np.float64)
    out: FloatArray = T[:3, 3] + T[:3, 2] * (library[class_name].height / 2)
    return out


def wrist_camera(centre: FloatArray, azimuth: float, standoff: float, elevation: float) -> Camera:
    """The wrist camera ``standoff`` (m) from ``centre``, at ``azimuth`` and ``elevation`` (rad)
    above the horizontal, looking at ``centre`` with level image rows."""
    c = np.asarray(centre, dtype=np.float64)
    d = np.array(
        [
            np.cos(elevation) * np.cos(azimuth),
            np.cos(elevation) * np.sin(azimuth),
            np.sin(elevation),
        ]
    )
    pos = c + standoff * d
    pose = CameraPose(position=tuple(pos), look_at=tuple(c))
    return Camera("wrist", WRIST_INTRINSICS, pose.matrix(), WRIST_DEPTH)


@dataclass(frozen=True)
class View:
    """A candidate view: ``offset`` azimuth steps from the base direction, world ``azimuth``
    (rad, from the object to the camera) and the camera there."""

    offset: int
    azimuth: float
    camera: Camera


def candidate_views(
    centre: FloatArray, base_xy: FloatArray, standoff: float, elevation: float
) -> list[View]:
    """The views on the robot's side of the object, nearest the base direction first.

    Azimuths ``phi_base + k * 2 pi / N_AZIMUTHS`` with ``|k * 2 pi / N_AZIMUTHS| <= pi / 2``,
    in the order k = 0, -1, +1, -2, +2, ... (ties of the next-best view go to the first).
    """
    c = np.asarray(centre, dtype=np.float64)
    to_base = np.asarray(base_xy, dtype=np.float64)[:2] - c[:2]
    phi = float(np.arctan2(to_base[1], to_base[0]))
    step = 2 * np.pi / N_AZIMUTHS
    half = N_AZIMUTHS // 4  # ±90°
    ks = [0] + [s * k for k in range(1, half + 1) for s in (-1, 1)]
    return [
        View(k, phi + k * step, wrist_camera(c, phi + k * step, standoff, elevation)) for k in ks
    ]


def measurement_covariance(
    azimuth: float, sigma_depth: float, sigma_lat: float, visible: float
) -> FloatArray:
    """Covariance (2, 2) of a view's floor-plane position measurement (see the module)."""
    c, s = np.cos(azimuth), np.sin(azimuth)
    rot = np.array([[c, -s], [s, c]])
    R: FloatArray = rot @ np.diag([sigma_depth**2, sigma_lat**2]) @ rot.T / visible
    return R


def information_gain(P: FloatArray, R: FloatArray) -> float:
    """Expected information gain (nats) of fusing a measurement of covariance ``R`` into ``P``:
    ``0.5 log det P - 0.5 log det (P^-1 + R^-1)^-1 = 0.5 log det(P + R) - 0.5 log det R``.

    ``inf`` for an exact measurement (singular ``R``) of an uncertain position, 0 when ``P``
    is already zero.
    """
    if not np.any(P):
        return 0.0
    sign_r, logdet_r = np.linalg.slogdet(R)
    if sign_r <= 0:
        return float("inf")
    _, logdet_s = np.linalg.slogdet(P + R)
    return float(0.5 * (logdet_s - logdet_r))


def fuse(
    x: FloatArray, P: FloatArray, z: FloatArray, R: FloatArray
) -> tuple[FloatArray, FloatArray]:
    """Kalman update of the estimate ``x`` (2,) with covariance ``P`` by a measurement ``z``
    of covariance ``R``: the posterior mean and covariance (``(P^-1 + R^-1)^-1``)."""
    S = P + R
    if not np.any(R):
        return np.asarray(z, dtype=np.float64).copy(), np.zeros((2, 2))
    K = np.linalg.solve(S.T, P.T).T  # P S^-1 (S symmetric)
    x_new: FloatArray = x + K @ (z - x)
    P_new = P - K @ P
    return x_new, 0.5 * (P_new + P_new.T)


def consistent(x: FloatArray, P: FloatArray, z: FloatArray, R: FloatArray) -> bool:
    """Whether ``z`` agrees with the estimate ``x`` (covariance ``P``): the squared
    Mahalanobis distance of the innovation is at most :data:`CONSISTENCY_CHI2`."""
    nu = np.asarray(z, dtype=np.float64) - x
    S = P + R
    if abs(float(np.linalg.det(S))) < 1e-300:
        return bool(np.allclose(nu, 0.0))
    return float(nu @ np.linalg.solve(S, nu)) <= CONSISTENCY_CHI2


def max_sigma(P: FloatArray) -> float:
    """Largest standard deviation of ``P``: ``sqrt(lambda_max(P))``, m."""
    return float(np.sqrt(max(float(np.linalg.eigvalsh(P)[-1]), 0.0)))


def view_visibility(
    camera: Camera,
    objects: Sequence[tuple[str, FloatArray]],
    target: int,
    library: ObjectLibrary,
    table: Table | None,
    samples: Mapping[str, FloatArray] | None = None,
) -> float:
    """Visible fraction of ``objects[target]`` from ``camera``, every object and the table
    occluding."""
    return float(
        visible_fractions(objects, camera, library, SURFACE_GRID, table, [target], samples)[0]
    )


@dataclass(frozen=True)
class ViewRecord:
    """One view taken: its azimuth (world and from the base direction, rad), the visible
    fraction the robot expected (believed scene) and got (true scene), whether it measured
    the object (``restarted``: its measurement contradicted the world model's estimate, which
    was dropped for the measurements so far, :func:`consistent`), the expected gain (nats), the largest standard deviation after
    it (m) and the covariance after it (``Pxx, Pxy, Pyy``, m²). ``look`` numbers the look sequences of the object (a retry looks again)."""

    look: int
    azimuth: float
    offset: float
    planned_visible: float
    visible: float
    measured: bool
    restarted: bool
    gain: float
    sigma: float
    covariance: tuple[float, float, float]

    def to_json(self) -> dict[str, Any]:
        """The view as a JSON object (``gain`` None when infinite: an exact measurement)."""
        return {
            "look": self.look,
            "azimuth": self.azimuth,
            "offset": self.offset,
            "planned_visible": self.planned_visible,
            "visible": self.visible,
            "measured": self.measured,
            "restarted": self.restarted,
            "gain": self.gain if np.isfinite(self.gain) else None,
            "sigma": self.sigma,
            "covariance": list(self.covariance),
        }

    def describe(self, object_id: str) -> str:
        """One line for the log."""
        seen = "measured" if self.measured else "no measurement"
        if self.restarted:
            seen += " (far from the world model's estimate: measurements only)"
        return (
            f"wrist view of {object_id} at {np.degrees(self.offset):+.0f}°: visible "
            f"{self.visible:.2f} (expected {self.planned_visible:.2f}), {seen}, "
            f"σ {1000 * self.sigma:.2f} mm"
        )


@dataclass(frozen=True)
class Exploration:
    """A look sequence: the views taken, the fused estimate (None: nothing measured) and
    its covariance (2, 2)."""

    views: list[ViewRecord]
    estimate: FloatArray | None
    covariance: FloatArray

    @property
    def sigma(self) -> float:
        """Largest standard deviation of the final estimate, m."""
        return max_sigma(self.covariance)


def explore(
    believed: Sequence[tuple[str, FloatArray]],
    target: int,
    prior_sigma: float | None,
    truth: Sequence[tuple[str, FloatArray]],
    true_target: int | None,
    base_xy: FloatArray,
    params: ExecutionParams,
    rng: np.random.Generator,
    library: ObjectLibrary,
    table: Table | None,
    gate_xy: FloatArray | None = None,
) -> Exploration:
    """The next-best-view sequence of one look at ``believed[target]``.

    Parameters
    ----------
    believed, target
        The objects on the table as the world model believes them (class, ``T_world_object``)
        and the index of the one to grasp: the views, their order and the prior mean.
    prior_sigma
        The world model's position standard deviation of the target (m); None uses
        ``params.view_prior_sigma``.
    truth, true_target
        The true objects on the table and the index of the target's true object (None: a
        false anchor, nothing to measure).
    base_xy
        The base position: candidate views face it.
    params, rng
        Noise, thresholds and the seeded generator of the measurement noise.
    gate_xy
        A measurement farther than ``params.wrist_gate`` from it is not of this object and is
        dropped (default: the prior mean).
    """
    p = params
    cls, T_b = believed[target]
    centre = object_centre(cls, T_b, library)
    views = candidate_views(
        centre, base_xy, p.view_standoff, float(np.radians(p.view_elevation_deg))
    )
    samples = {
        name: surface_samples(library[name], SURFACE_GRID) for name, _ in (*believed, *truth)
    }
    planned = [view_visibility(v.camera, believed, target, library, table, samples) for v in views]
    sigma_lat = p.wrist_position_sigma
    sigma_depth = p.wrist_depth_factor * sigma_lat
    s0 = p.view_prior_sigma if prior_sigma is None else prior_sigma
    x = np.asarray(T_b, dtype=np.float64)[:2, 3].copy()
    gate = x.copy() if gate_xy is None else np.asarray(gate_xy, dtype=np.float64)[:2]
    P = s0**2 * np.eye(2)
    true_xy = None if true_target is None else np.asarray(truth[true_target][1])[:2, 3]
    used: set[int] = set()
    taken: list[ViewRecord] = []
    measured, with_prior = False, True
    seen: list[tuple[FloatArray, FloatArray]] = []
    while len(taken) < p.max_views and len(used) < len(views):
        gains = []
        for i, v in enumerate(views):
            if i in used:
                continue
            g = 0.0
            if planned[i] >= p.min_visible_fraction:
                R_b = measurement_covariance(v.azimuth, sigma_depth, sigma_lat, planned[i])
                g = information_gain(P, R_b)
            gains.append((-g, i))
        top = -min(gains)[0]
        # Ties (to rounding): the candidate nearest the base direction.
        tol = 0.0 if np.isinf(top) else 1e-9 * max(abs(top), GAIN_TOL)
        best = min(i for g, i in gains if -g >= top - tol)
        gain = top
        if taken and gain <= GAIN_TOL:
            break  # no candidate adds information
        used.add(best)
        v = views[best]
        visible = 0.0
        if true_target is not None:
            visible = view_visibility(v.camera, truth, true_target, library, table, samples)
        got = restarted = False
        if true_xy is not None and visible >= p.min_visible_fraction:
            c, s = np.cos(v.azimuth), np.sin(v.azimuth)
            scale = np.array([sigma_depth, sigma_lat]) / np.sqrt(visible)
            z = true_xy + np.array([[c, -s], [s, c]]) @ (scale * rng.normal(0.0, 1.0, 2))
            if float(np.hypot(*(z - gate))) <= p.wrist_gate:
                R = measurement_covariance(v.azimuth, sigma_depth, sigma_lat, visible)
                seen.append((z, R))
                if with_prior and not consistent(x, P, z, R):
                    # The world model's estimate is wrong: the measurements alone from here.
                    x, P, with_prior, restarted = z.copy(), R.copy(), False, True
                    for z_k, R_k in seen[:-1]:
                        x, P = fuse(x, P, z_k, R_k)
                else:
                    x, P = fuse(x, P, z, R)
                got = measured = True
        taken.append(
            ViewRecord(
                1, float(v.azimuth), float(v.offset * 2 * np.pi / N_AZIMUTHS), planned[best],
                visible, got, restarted, gain, max_sigma(P),
                (float(P[0, 0]), float(P[0, 1]), float(P[1, 1])),
            )
        )  # fmt: skip
        if measured and max_sigma(P) <= p.view_sigma_threshold:
            break
    return Exploration(taken, x if measured else None, P)


def explore_scene(
    believed: Scene,
    object_id: str,
    gone: set[str],
    true_objects: Mapping[str, tuple[str, FloatArray]],
    true_id: str | None,
    base_xy: FloatArray,
    params: ExecutionParams,
    rng: np.random.Generator,
    library: ObjectLibrary,
    gate_xy: FloatArray,
) -> Exploration:
    """:func:`explore` of ``believed``'s object ``object_id`` (the objects of ids ``gone``
    are off the table) against the true objects on the table, (class, ``T_world_object``)
    by true id."""
    objs = [o for o in believed.objects if o.id not in gone]
    target = next(i for i, o in enumerate(objs) if o.id == object_id)
    ids = list(true_objects)
    return explore(
        [(o.class_name, o.T_world_object) for o in objs],
        target,
        objs[target].position_sigma,
        [true_objects[i] for i in ids],
        ids.index(true_id) if true_id is not None and true_id in true_objects else None,
        base_xy,
        params,
        rng,
        library,
        believed.table_of(objs[target]),
        gate_xy,
    )

"""Simulated detector: ray casting against an oracle, occlusion, seeding, noise level."""

from __future__ import annotations

import numpy as np
import pytest

from tableclear.scene import default_library, random_scene
from tableclear.scene.schema import SceneObject
from tableclear.worldmodel import SimulatedDetector, default_rig
from tableclear.worldmodel.detector import visible_fractions
from tableclear.worldmodel.shapes import ShapeSet


def _inside(scene_shapes: ShapeSet, p: np.ndarray) -> np.ndarray:
    """Oracle: is each point (n, 3) inside any shape? (n, S) by direct containment tests."""
    s = scene_shapes
    box = np.einsum("sji,snj->sni", s.box_R, p[None] - s.box_t[:, None])
    in_box = ((box >= s.box_lo[:, None]) & (box <= s.box_hi[:, None])).all(axis=2)
    cyl = np.einsum("sji,snj->sni", s.cyl_R, p[None] - s.cyl_t[:, None])
    in_cyl = (cyl[..., 0] ** 2 + cyl[..., 1] ** 2 <= s.cyl_r[:, None] ** 2) & (
        (cyl[..., 2] >= 0) & (cyl[..., 2] <= s.cyl_h[:, None])
    )
    return np.vstack([in_box, in_cyl]).T


@pytest.mark.parametrize("seed", range(3))
def test_entry_parameter_matches_dense_sampling(seed: int) -> None:
    scene = random_scene(seed, 6)
    shapes = ShapeSet.from_scene(scene, default_library())
    rng = np.random.default_rng(seed)
    origin = np.array([-2.0, 1.7, 2.2])
    targets = np.column_stack(
        [rng.uniform(-0.9, 0.9, 60), rng.uniform(-0.5, 0.5, 60), rng.uniform(0.0, 1.0, 60)]
    )
    t_enter, _ = shapes.entry_params(origin, targets)
    ts = np.linspace(0.0, 1.0, 4001)
    for k in range(len(targets)):
        pts = origin + ts[:, None] * (targets[k] - origin)
        inside = _inside(shapes, pts)  # (len(ts), S)
        for s in range(inside.shape[1]):
            first = ts[inside[:, s]].min() if inside[:, s].any() else np.inf
            if np.isinf(first):
                # Tangent grazes can be missed by sampling but must then be (near) empty.
                assert np.isinf(t_enter[s, k]) or t_enter[s, k] > 0
                if np.isfinite(t_enter[s, k]):
                    # A hit the samples missed is a chord shorter than one step (convex
                    # shapes): one step past its entry the ray is outside again.
                    past = origin + (t_enter[s, k] + 1.0 / 4000) * (targets[k] - origin)
                    assert not _inside(shapes, past[None])[0, s]
            else:
                assert abs(t_enter[s, k] - first) <= 1.0 / 4000 + 1e-9


def test_tall_box_hides_the_mug_behind_it() -> None:
    rig = default_rig()
    cam = rig.cameras[0]
    base = random_scene(0, 0)
    # The mug at the table centre; the box between it and cam0, close to the mug.
    to_cam = cam.T_world_camera[:2, 3] / np.linalg.norm(cam.T_world_camera[:2, 3])
    box_xy = 0.12 * to_cam
    yaw = np.arctan2(to_cam[1], to_cam[0])
    q_box = (0.0, 0.0, float(np.sin(yaw / 2)), float(np.cos(yaw / 2)))
    scene = base.model_copy(
        update={
            "objects": [
                SceneObject.model_validate(
                    {
                        "id": "mug",
                        "class": "025_mug",
                        "position": (0, 0, 0.75),
                        "orientation": (0, 0, 0, 1),
                    }
                ),
                SceneObject.model_validate(
                    {
                        "id": "box",
                        "class": "003_cracker_box",
                        "position": (*box_xy, 0.75),
                        "orientation": q_box,
                    }
                ),
            ]
        }
    )
    vis0 = visible_fractions(scene, cam, default_library(), 5)
    vis1 = visible_fractions(scene, rig.cameras[1], default_library(), 5)
    assert vis0[0] < 0.25 and vis0[1] == 1.0
    assert vis1[0] > 0.5
    sim = SimulatedDetector(scene, rig, seed=0)
    assert not sim.detectable("cam0")[0] and sim.detectable("cam1")[0]


def test_same_seed_same_frames_and_noise_level() -> None:
    scene = random_scene(5)
    rig = default_rig()
    a = [f.to_json() for s in SimulatedDetector(scene, rig, seed=7).frames(5) for f in s]
    b = [f.to_json() for s in SimulatedDetector(scene, rig, seed=7).frames(5) for f in s]
    c = [f.to_json() for s in SimulatedDetector(scene, rig, seed=8).frames(5) for f in s]
    assert a == b and a != c
    # Reported covariances are consistent with the actual errors (chi-square per axis ~ 1).
    sim = SimulatedDetector(scene, rig, seed=1)
    sim.bias = {k: np.zeros_like(v) for k, v in sim.bias.items()}
    z2 = []
    for step in sim.frames(200):
        for fr in step:
            t = rig.camera(fr.camera).T_camera_world
            truth = np.array([o.position for o in scene.objects]) @ t[:3, :3].T + t[:3, 3]
            for i in range(len(fr)):
                errs = fr.p_camera[i] - truth
                err = errs[np.argmin(np.linalg.norm(errs, axis=1))]
                z2.append(err @ np.linalg.solve(fr.cov_camera[i], err))
    # The median is robust to the few false positives; chi-square(3) has median 2.366.
    assert np.median(z2) == pytest.approx(2.366, rel=0.08)

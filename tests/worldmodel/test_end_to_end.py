"""Simulated detector → world model → scene: each object anchored once, scene valid."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
import yaml

from tableclear.errors import UserInputError
from tableclear.scene import check_scene, random_scene
from tableclear.scene.schema import Scene, SceneObject
from tableclear.worldmodel import (
    Frame,
    SimulatedDetector,
    WorldModel,
    default_detector_params,
    default_rig,
    load_rig,
)
from tableclear.worldmodel.metrics import match_final


@pytest.mark.parametrize("seed", range(6))
def test_thirty_frames_anchor_every_object_once(seed: int) -> None:
    scene = random_scene(100 + seed, 5 + seed % 3)
    rig = default_rig()
    sim = SimulatedDetector(scene, rig, seed=seed)
    wm = WorldModel(rig)
    for step in sim.frames(30):
        wm.update(step)
    seen = np.zeros(len(scene.objects), dtype=bool)
    for c in rig.ids:
        seen |= sim.detectable(c)
    m = match_final(wm.anchors(), scene)
    assert m.duplicates == 0 and m.false_anchors == 0
    assert m.misses == int((~seen).sum())
    assert m.class_correct.all()
    assert np.sqrt(np.mean(m.errors**2)) < 0.02
    result = wm.to_scene(scene.table, scene.robot, scene.room)
    check_scene(result.scene)
    assert len(result.scene.objects) == len(m.pairs)


def test_to_scene_resolves_overlap_and_overhang() -> None:
    """Anchors of touching, overhanging objects still give a scene that check_scene accepts."""
    base = random_scene(0, 0)
    rig = default_rig()
    # Two mugs 5 cm apart (they are 8 cm wide) and a box hanging over the table's edge.
    truth = base.model_copy(
        update={
            "objects": [
                SceneObject.model_validate(
                    {"id": i, "class": c, "position": p, "orientation": (0, 0, 0, 1)}
                )
                for i, c, p in [
                    ("m1", "025_mug", (0.1, 0.0, 0.75)),
                    ("m2", "025_mug", (0.1, 0.05, 0.75)),
                    ("b", "003_cracker_box", (0.79, 0.0, 0.75)),
                ]
            ]
        }
    )
    sim = SimulatedDetector(truth, rig, default_detector_params(), seed=3)
    wm = WorldModel(rig)
    for step in sim.frames(30):
        wm.update(step)
    result = wm.to_scene(truth.table, truth.robot, truth.room)
    check_scene(result.scene)
    assert result.notes  # the changes are reported
    assert {o.class_name for o in result.scene.objects} <= {"025_mug", "003_cracker_box"}


def test_empty_world_gives_an_empty_valid_scene() -> None:
    base = random_scene(0, 0)
    wm = WorldModel(default_rig())
    for k in range(5):
        wm.update([Frame.from_detections("cam0", k * 0.1, [])])
    scene: Scene = wm.to_scene(base.table, base.robot, base.room).scene
    assert scene.objects == []
    check_scene(scene)


def test_default_rig_is_rep103_optical_and_sees_the_table() -> None:
    rig = default_rig()
    assert rig.ids == ["cam0", "cam1"]
    for cam in rig.cameras:
        T = cam.T_world_camera
        assert np.allclose(T[:3, :3] @ T[:3, :3].T, np.eye(3))
        assert np.linalg.det(T[:3, :3]) == pytest.approx(1.0)
        # z forward to the table centre, image x horizontal, image y pointing down.
        target = np.array([0.0, 0.0, 0.75])
        z = (target - T[:3, 3]) / np.linalg.norm(target - T[:3, 3])
        assert np.allclose(T[:3, 2], z)
        assert abs(T[2, 0]) < 1e-12 and T[2, 1] < 0
        corners = np.array([[x, y, 0.75] for x in (-0.8, 0.8) for y in (-0.45, 0.45)])
        t_cw = cam.T_camera_world
        assert cam.in_view(corners @ t_cw[:3, :3].T + t_cw[:3, 3]).all()
        uv = cam.project((target @ t_cw[:3, :3].T + t_cw[:3, 3])[None])
        assert np.allclose(uv, [[cam.intrinsics.cx, cam.intrinsics.cy]])


def test_depth_noise_grows_quadratically() -> None:
    cam = default_rig().cameras[0]
    p = np.array([[0.0, 0.0, 1.0], [0.0, 0.0, 2.0], [0.0, 0.0, 4.0]])
    sigma_z = np.sqrt(cam.position_covariance(p)[:, 2, 2])
    assert sigma_z[1] / sigma_z[0] == pytest.approx(4.0)
    assert sigma_z[2] / sigma_z[0] == pytest.approx(16.0)
    n = cam.depth_noise
    assert sigma_z[2] == pytest.approx(16 * n.subpixel / (cam.intrinsics.fx * n.baseline))


def test_rig_loader_errors_name_the_field(tmp_path: Path) -> None:
    data = yaml.safe_load(
        (Path(__file__).parents[2] / "python/tableclear/data/cameras.yaml").read_text()
    )
    data["cameras"][0]["intrinsics"]["fx"] = -1
    del data["cameras"][0]["pose"]["look_at"]
    path = tmp_path / "rig.yaml"
    path.write_text(yaml.safe_dump(data))
    with pytest.raises(UserInputError) as exc:
        load_rig(path)
    text = str(exc.value)
    assert "cameras[0].intrinsics.fx" in text
    assert "cameras[0].pose" in text and "look_at" in text
    data = yaml.safe_load(
        (Path(__file__).parents[2] / "python/tableclear/data/cameras.yaml").read_text()
    )
    data["cameras"][1]["id"] = "cam0"
    path.write_text(yaml.safe_dump(data))
    with pytest.raises(UserInputError, match="unique; repeated: cam0"):
        load_rig(path)
    path.write_text("format: tableclear-cameras/1\ncameras: [\n")
    with pytest.raises(UserInputError, match="not valid YAML"):
        load_rig(path)


def test_to_scene_on_a_rotated_table_keeps_objects_inside() -> None:
    """Objects near the edge of a table turned by 0.4 rad: snapped inside, scene valid."""
    from tableclear.geometry import planar_matrix, quat_from_yaw
    from tableclear.scene.schema import Table

    base = random_scene(0, 0)
    table = Table(pose=(0.1, -0.05, 0.4), size=(1.6, 0.9, 0.75))
    T = planar_matrix(*table.pose)
    local = [
        ("003_cracker_box", 0.77, 0.0, 0.0),
        ("025_mug", -0.2, 0.43, 0.0),
        ("024_bowl", 0.0, 0.0, 0.0),
    ]
    objects = []
    for k, (cls, x, y, yaw) in enumerate(local):
        p = T @ np.array([x, y, 0.0, 1.0])
        q = quat_from_yaw(0.4 + yaw)
        objects.append(
            SceneObject.model_validate(
                {
                    "id": f"o{k}",
                    "class": cls,
                    "position": (p[0], p[1], 0.75),
                    "orientation": tuple(q),
                }
            )
        )
    truth = base.model_copy(update={"table": table, "objects": objects})
    rig = default_rig()
    wm = WorldModel(rig)
    for step in SimulatedDetector(truth, rig, seed=2).frames(30):
        wm.update(step)
    result = wm.to_scene(table, truth.robot, truth.room)
    check_scene(result.scene)
    assert len(result.scene.objects) == 3


def _mug_and_box(box_offset: float) -> Scene:
    """A mug at the table centre and a cracker box ``box_offset`` m from it towards cam0."""
    cam = default_rig().cameras[0]
    to_cam = cam.T_world_camera[:2, 3] / np.linalg.norm(cam.T_world_camera[:2, 3])
    yaw = float(np.arctan2(to_cam[1], to_cam[0]))
    box_xy = box_offset * to_cam
    objs = [
        SceneObject.model_validate(
            {"id": "mug", "class": "025_mug", "position": (0, 0, 0.75), "orientation": (0, 0, 0, 1)}
        ),
        SceneObject.model_validate(
            {
                "id": "box",
                "class": "003_cracker_box",
                "position": (float(box_xy[0]), float(box_xy[1]), 0.75),
                "orientation": (0.0, 0.0, float(np.sin(yaw / 2)), float(np.cos(yaw / 2))),
            }
        ),
    ]
    return random_scene(0, 0).model_copy(update={"objects": objs})


@pytest.mark.parametrize("hidden", [True, False])
def test_hidden_object_is_kept_and_taken_object_removed(hidden: bool) -> None:
    rig = default_rig()
    scene = _mug_and_box(0.12 if hidden else -0.3)
    wm = WorldModel(rig)
    for step in SimulatedDetector(scene, rig, seed=1).frames(10):
        wm.update(step)
    assert sorted(a.class_name for a in wm.anchors()) == ["003_cracker_box", "025_mug"]
    if hidden:
        # cam1 goes offline; cam0 cannot see the mug behind the box: the mug must stay.
        later = SimulatedDetector(scene, rig, seed=2)
        assert not later.detectable("cam0")[0]
    else:
        # The mug, in plain view of cam0, is taken away: its anchor must go after ~1 s.
        later = SimulatedDetector(
            scene.model_copy(update={"objects": scene.objects[1:]}), rig, seed=2
        )
    for k, step in enumerate(later.frames(20)):
        wm.update([replace(f, stamp=1.0 + f.stamp) for f in step if f.camera == "cam0"])
        if k == 5:
            assert len(wm.anchors()) == 2  # not yet: 0.5 s unseen
    names = sorted(a.class_name for a in wm.anchors())
    assert names == (["003_cracker_box", "025_mug"] if hidden else ["003_cracker_box"])


@pytest.mark.parametrize("seed", [0, 1])
def test_a_canteen_is_anchored_table_by_table(seed: int) -> None:
    from tableclear.execution import match_truth
    from tableclear.scene.layouts import canteen_scene
    from tableclear.worldmodel.rig import rig_for_tables

    truth = canteen_scene(seed, 3, 9)
    rig = rig_for_tables(truth.tables)
    sim = SimulatedDetector(truth, rig, seed=seed)
    wm = WorldModel(rig)
    for step in sim.frames(30):
        wm.update(step)
    result = wm.to_room_scene(truth.model_copy(update={"objects": []}))
    est = check_scene(result.scene, "world model")
    # The room is the template's; each estimate stands on (and names) its true object's table.
    assert est.tables == truth.tables and est.dropoffs == truth.dropoffs
    assert est.obstacles == truth.obstacles
    match = match_truth(est, truth, 0.05)
    assert len(match) >= len(truth.objects) - 1
    for oid, tid in match.items():
        o, t = est.object(oid), truth.object(tid)
        assert o.table == t.table
        assert o.position[2] == est.table_by_id(o.table).top_height
        assert np.hypot(*np.subtract(o.position[:2], t.position[:2])) < 0.03

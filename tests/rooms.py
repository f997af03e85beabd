"""Room scenes (tableclear-scene/2) shared by the scene, costs and CLI tests."""

from __future__ import annotations

from typing import Any

from tableclear.scene.schema import SCENE_FORMAT_V2


def mug(oid: str, x: float, y: float, **extra: Any) -> dict[str, Any]:
    return {
        "id": oid,
        "class": "025_mug",
        "position": [x, y, 0.75],
        "orientation": [0.0, 0.0, 0.0, 1.0],
        **extra,
    }


def room_scene() -> dict[str, Any]:
    """Two tables 1.8 m apart, a chair between them, a drop-off, a tray of 3."""
    return {
        "format": SCENE_FORMAT_V2,
        "tables": [
            {"id": "t1", "pose": [0.0, 0.0, 0.0], "size": [1.2, 0.8, 0.75]},
            {"id": "t2", "pose": [3.0, 0.0, 0.0], "size": [1.2, 0.8, 0.75]},
        ],
        "dropoffs": [{"id": "hatch", "pose": [1.5, -1.3, 0.0], "unload_time_s": 6.0}],
        "obstacles": [
            {
                "id": "chair-1",
                "polygon": [[1.3, 0.6], [1.7, 0.6], [1.7, 1.0], [1.3, 1.0]],
                "height": 0.9,
            }
        ],
        "objects": [mug("mug-1", 0.2, 0.1), mug("mug-2", 3.1, -0.1, table="t2")],
        "robot": {"start": [1.5, 1.6, 0.0], "tray_slots": 3},
        "room": {"bounds": [[-2.0, -2.2], [5.0, -2.2], [5.0, 2.2], [-2.0, 2.2]]},
    }

"""The scene file format ``tableclear-scene/1`` (YAML or JSON): table, objects, robot start, room.

All poses are in the world frame (REP-103: metres, radians, z up, yaw counter-clockwise,
quaternions as (x, y, z, w)). See ``docs/scene-format.md``.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any, Literal

import numpy as np
import yaml
from pydantic import BaseModel, ConfigDict, Field, field_validator
from shapely.geometry import Polygon

from tableclear._files import read_yaml, validate_file_data
from tableclear._io import atomic_write_text
from tableclear.geometry import FloatArray, planar_matrix, pose_matrix

SCENE_FORMAT = "tableclear-scene/1"
QUATERNION_TOLERANCE = 1e-3
"""A quaternion whose norm is within this of 1 is normalised; anything else is an error."""

Vec2 = tuple[float, float]
Vec3 = tuple[float, float, float]
Quat = tuple[float, float, float, float]
Pose2D = tuple[float, float, float]


class _Model(BaseModel):
    model_config = ConfigDict(extra="forbid", allow_inf_nan=False, populate_by_name=True)


class Table(_Model):
    """A rectangular table: its centre pose (x, y, yaw) and size (length, width, height).

    ``length`` runs along the table's own x axis; the top surface is at z = ``height``.
    """

    pose: Pose2D
    size: Vec3

    @field_validator("size")
    @classmethod
    def _positive(cls, v: Vec3) -> Vec3:
        if min(v) <= 0:
            raise ValueError(f"every dimension must be > 0 m, got {list(v)}")
        return v

    @property
    def top_height(self) -> float:
        """Height of the table top above the floor, m."""
        return self.size[2]

    @property
    def T_world_table(self) -> FloatArray:
        """Pose of the table's centre, on the floor, in the world frame."""
        return planar_matrix(*self.pose)

    def polygon(self, inflate: float = 0.0) -> Polygon:
        """The table's footprint in the world xy plane, optionally grown by ``inflate`` m."""
        hx, hy = self.size[0] / 2 + inflate, self.size[1] / 2 + inflate
        corners = np.array([[-hx, -hy, 0, 1], [hx, -hy, 0, 1], [hx, hy, 0, 1], [-hx, hy, 0, 1]])
        world = corners @ self.T_world_table.T
        return Polygon(world[:, :2])


class SceneObject(_Model):
    """An object on the table: id, class, and pose of its frame in the world frame.

    ``position_sigma`` (optional, m) is the standard deviation of the estimated position
    along its least certain direction in the floor plane, as the world model writes it; the
    collision checks grow the object by a multiple of it.
    """

    id: str = Field(min_length=1)
    class_name: str = Field(alias="class", min_length=1)
    position: Vec3
    orientation: Quat
    position_sigma: float | None = Field(default=None, ge=0.0, le=1.0)

    @field_validator("orientation")
    @classmethod
    def _unit_quaternion(cls, q: Quat) -> Quat:
        n = math.sqrt(sum(c * c for c in q))
        if abs(n - 1.0) > QUATERNION_TOLERANCE:
            raise ValueError(
                f"quaternion (x, y, z, w) must have unit norm, got norm {n:.6g}; "
                "normalise it (norms within 1e-3 of 1 are normalised automatically)"
            )
        if n == 1.0:
            return q
        x, y, z, w = (c / n for c in q)
        return (x, y, z, w)

    @property
    def T_world_object(self) -> FloatArray:
        """Pose of the object frame in the world frame."""
        return pose_matrix(self.position, self.orientation)


class RobotStart(_Model):
    """The robot's base pose (x, y, yaw) in the world frame at the start of the task."""

    start: Pose2D


class Room(_Model):
    """Optional room bounds (a polygon the base must stay inside) and obstacles (polygons)."""

    bounds: list[Vec2] | None = None
    obstacles: list[list[Vec2]] = Field(default_factory=list)

    @field_validator("bounds")
    @classmethod
    def _bounds_polygon(cls, v: list[Vec2] | None) -> list[Vec2] | None:
        # Length first: shapely itself refuses rings of fewer than 3 points, less clearly.
        if v is not None and (len(v) < 3 or not Polygon(v).is_valid):
            raise ValueError("bounds must be a simple polygon with at least 3 vertices")
        return v

    @field_validator("obstacles")
    @classmethod
    def _obstacle_polygons(cls, v: list[list[Vec2]]) -> list[list[Vec2]]:
        for i, poly in enumerate(v):
            if len(poly) < 3 or not Polygon(poly).is_valid:
                raise ValueError(f"obstacle {i} must be a simple polygon with at least 3 vertices")
        return v

    def bounds_polygon(self) -> Polygon | None:
        """The room's bounds as a polygon, or None when the room is unbounded."""
        return Polygon(self.bounds) if self.bounds is not None else None

    def obstacle_polygons(self) -> list[Polygon]:
        """The obstacles as polygons."""
        return [Polygon(p) for p in self.obstacles]


class Scene(_Model):
    """A table-clearing scene, the planner's input (format ``tableclear-scene/1``)."""

    format: Literal["tableclear-scene/1"]
    table: Table
    objects: list[SceneObject]
    robot: RobotStart
    room: Room | None = None

    def object(self, object_id: str) -> SceneObject:
        """The object with id ``object_id``."""
        for o in self.objects:
            if o.id == object_id:
                return o
        raise KeyError(object_id)

    def to_dict(self) -> dict[str, Any]:
        """Plain data (lists, floats, strings) in the file's key names and order."""
        return self.model_dump(mode="json", by_alias=True, exclude_none=True)

    def to_yaml(self) -> str:
        """The scene as YAML text; floats keep their exact value, so a round trip is lossless."""
        return yaml.safe_dump(self.to_dict(), sort_keys=False, default_flow_style=None, width=100)

    def save(self, path: str | Path) -> Path:
        """Write the scene (YAML, or JSON for a ``.json`` path) atomically."""
        p = Path(path)
        text = (
            json.dumps(self.to_dict(), indent=2) + "\n" if p.suffix == ".json" else self.to_yaml()
        )
        return atomic_write_text(p, text)


def parse_scene(data: object, source: str = "<scene>") -> Scene:
    """Validate plain data against the schema; errors name ``source``, the field and the value.

    Raises
    ------
    UserInputError
        One message per schema violation.
    """
    return validate_file_data(Scene, data, SCENE_FORMAT, source)


def read_scene(path: str | Path) -> Scene:
    """Read a scene file (YAML or JSON) and check its schema; see :func:`load_scene`."""
    return parse_scene(read_yaml(path, "scene file"), str(path))

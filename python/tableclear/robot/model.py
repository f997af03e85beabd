"""The robot model file ``tableclear-robot/1``: arm, mobile base, gripper and tray.

The shipped default (``data/robot.yaml``) is a UR5e on a MiR100-class base with a Robotiq
2F-85; a user file with the same schema replaces it.
"""

from __future__ import annotations

import copy
import json
from functools import cache, cached_property
from importlib import resources
from pathlib import Path
from typing import Any, Literal

import numpy as np
from pydantic import (
    Field,
    StrictFloat,
    StrictInt,
    field_validator,
    model_validator,
)
from shapely.geometry import Polygon

from tableclear._files import parse_yaml, read_yaml, validate_file_data
from tableclear.errors import UserInputError
from tableclear.geometry import FloatArray, planar_matrix
from tableclear.robot._spec import (
    QUATERNION_TOLERANCE as QUATERNION_TOLERANCE,
)
from tableclear.robot._spec import Joints as Joints
from tableclear.robot._spec import PoseSpec as PoseSpec
from tableclear.robot._spec import Quat as Quat
from tableclear.robot._spec import Vec3, _Model
from tableclear.robot.arm_spec import AnyArm as AnyArm
from tableclear.robot.arm_spec import ArmSpec as ArmSpec
from tableclear.robot.arm_spec import DhLengths as DhLengths
from tableclear.robot.arm_spec import UrdfArmSpec as UrdfArmSpec
from tableclear.robot.arm_spec import _urdf_chain
from tableclear.robot.presets import expand_preset, preset_names, preset_tray_place

ROBOT_FORMAT = "tableclear-robot/1"


class BaseSpec(_Model):
    """A mobile base: rectangular footprint, speed limits and its drive.

    ``drive: differential`` (the default, e.g. a MiR100) turns on the spot and drives
    straight along its heading; ``holonomic`` (omnidirectional, e.g. mecanum wheels)
    translates in any direction and rotates while it drives. Both are timed with the same
    four limits (see :mod:`tableclear.costs.navigation`).
    """

    model: str
    drive: Literal["differential", "holonomic"] = "differential"
    footprint: dict[Literal["length", "width"], StrictFloat]

    @field_validator("footprint")
    @classmethod
    def _footprint(cls, fp: dict[str, float]) -> dict[str, float]:
        missing = [k for k in ("length", "width") if k not in fp]
        if missing:
            raise ValueError(f"give both length and width in m; missing {', '.join(missing)}")
        bad = [f"{k} {v:g}" for k, v in fp.items() if not v > 0]
        if bad:
            raise ValueError(f"length and width must be > 0 m, got {', '.join(bad)}")
        return fp

    max_linear_speed: StrictFloat = Field(gt=0)
    max_angular_speed: StrictFloat = Field(gt=0)
    max_linear_acceleration: StrictFloat = Field(gt=0)
    max_angular_acceleration: StrictFloat = Field(gt=0)

    @property
    def length(self) -> float:
        """Footprint extent along the base's x axis (forward), m."""
        return self.footprint["length"]

    @property
    def width(self) -> float:
        """Footprint extent along the base's y axis (left), m."""
        return self.footprint["width"]

    @property
    def limits(self) -> tuple[float, float, float, float]:
        """(linear speed m/s, linear acceleration m/s², angular speed rad/s, angular
        acceleration rad/s²): the limits every drive is timed with."""
        return (
            self.max_linear_speed,
            self.max_linear_acceleration,
            self.max_angular_speed,
            self.max_angular_acceleration,
        )

    @property
    def circumradius(self) -> float:
        """Radius of the circle around the footprint, centred on the base frame, m."""
        return float(np.hypot(self.length / 2, self.width / 2))

    def footprint_polygon(self, x: float, y: float, yaw: float) -> Polygon:
        """The footprint rectangle in the world xy plane at base pose (x, y, yaw)."""
        hx, hy = self.length / 2, self.width / 2
        corners = np.array([[-hx, -hy, 0, 1], [hx, -hy, 0, 1], [hx, hy, 0, 1], [-hx, hy, 0, 1]])
        world = corners @ planar_matrix(x, y, yaw).T
        return Polygon(world[:, :2])


class GripperSpec(_Model):
    """A parallel gripper: TCP offset from the flange and its timings."""

    model: str
    tcp: PoseSpec = Field(description="T_flange_tcp: the TCP in the DH flange frame (frame 6).")
    close_time: StrictFloat = Field(ge=0)
    open_time: StrictFloat = Field(ge=0)
    pregrasp_offset: StrictFloat = Field(ge=0)
    lift_height: StrictFloat = Field(ge=0)


TraySlots = int | Literal["unlimited"]
"""A tray capacity in slots: an integer >= 1, or ``"unlimited"``."""


def check_tray_slots(v: object) -> object:
    """A tray capacity's check before its type (one clear message for any bad value; shared
    by the robot file's ``tray.slots`` and a scene's ``robot.tray_slots``)."""
    if v is None or v == "unlimited":
        return v
    if isinstance(v, bool) or not isinstance(v, int):
        raise ValueError(f"must be an integer >= 1 or 'unlimited', got {v!r}")
    if v < 1:
        raise ValueError(
            f"a tray holds at least 1 slot, got {v}; give an integer >= 1 or 'unlimited'"
        )
    return v


class TraySpec(_Model):
    """The tray: where grasped objects are released (the TCP pose in the mobile base frame)
    and how many slots it has (an integer >= 1, or ``"unlimited"``)."""

    place: PoseSpec
    slots: TraySlots = 4

    @field_validator("slots", mode="before")
    @classmethod
    def _slots(cls, v: object) -> object:
        return check_tray_slots(v)


class CapsuleSpec(_Model):
    """A capsule: every point within ``radius`` of the segment ``a``-``b`` in link frame
    ``frame``: 0 is the arm base, ``i`` the link moved by joint ``i`` (a UR arm's DH frame
    ``i``, a URDF arm's child link of its ``i``-th movable joint), and the last (6, or 7 for a
    7-joint arm) the flange (the URDF ``tip_link``)."""

    name: str
    frame: StrictInt = Field(ge=0, le=7, description="Link frame: 0 = arm base ... flange.")
    a: Vec3
    b: Vec3
    radius: StrictFloat = Field(gt=0)


class CollisionSpec(_Model):
    """A capsule model of the arm and gripper, for collision checks against the table and base."""

    capsules: tuple[CapsuleSpec, ...] = Field(min_length=1)
    base_exempt: tuple[str, ...] = ()
    base_height: StrictFloat = Field(ge=0, description="Height of the mobile base's body box, m.")

    @model_validator(mode="after")
    def _names(self) -> CollisionSpec:
        names = [c.name for c in self.capsules]
        unknown = [n for n in self.base_exempt if n not in names]
        if unknown:
            raise ValueError(f"base_exempt names unknown capsules: {unknown}")
        return self


class RobotModel(_Model):
    """A mobile manipulator (format ``tableclear-robot/1``).

    ``collision`` is optional: without it, reachability skips the arm's collision checks.
    """

    format: Literal["tableclear-robot/1"]
    name: str
    arm: AnyArm
    base: BaseSpec
    gripper: GripperSpec
    tray: TraySpec
    collision: CollisionSpec | None = None

    @model_validator(mode="after")
    def _capsule_frames(self) -> RobotModel:
        dof = 6 if isinstance(self.arm, ArmSpec) else self.arm.chain.dof
        if self.collision is not None:
            for c in self.collision.capsules:
                if c.frame > dof:
                    raise ValueError(
                        f"collision: capsule {c.name!r}: frame {c.frame} is past the flange "
                        f"(frame {dof} of this {dof}-joint arm)"
                    )
        return self

    @cached_property
    def T_base_arm(self) -> FloatArray:
        """Pose of the arm's DH base frame in the mobile base frame."""
        return self.arm.mount.matrix

    @cached_property
    def T_flange_tcp(self) -> FloatArray:
        """Pose of the TCP in the flange frame."""
        return self.gripper.tcp.matrix

    @cached_property
    def _fingerprint(self) -> str:
        data = self.model_dump(mode="json")
        if isinstance(self.arm, UrdfArmSpec):
            # The chain itself, not only the file's name: an edited URDF is another arm.
            data["arm"]["chain"] = self.arm.chain.digest()
        return json.dumps(data, sort_keys=True)

    def fingerprint(self) -> str:
        """A stable text of the whole model, for cache keys (computed once: the model is
        frozen)."""
        return self._fingerprint


def load_robot(path: str | Path | None = None) -> RobotModel:
    """Load a robot model file, a preset by name, or the shipped default when ``path`` is None.

    ``path`` names a file; if no such file exists and it is an arm preset's name
    (``ur3e``, ``ur5e``, ``ur10e``, ``ur16e``, ``ur20``, ``ur30``; case-insensitive), the
    result is the shipped robot with that arm (:func:`preset_robot`). In a file,
    ``arm: {preset: ur10e}`` picks a preset arm (see :mod:`tableclear.robot.presets`).

    Raises
    ------
    UserInputError
        When the file cannot be read or breaks the schema, or for an unknown preset.
    """
    if path is None:
        return default_robot()
    p = Path(path)
    if not p.exists() and str(path).strip().lower() in preset_names():
        return preset_robot(str(path))
    if (
        not p.exists()
        and p.suffix.lower() not in (".yaml", ".yml", ".json")
        and "/" not in str(path)
    ):
        raise UserInputError(
            f"{path}: no such robot file, and not an arm preset; presets: "
            + ", ".join(preset_names())
        )
    return _robot_from_data(read_yaml(path, "robot file"), str(path))


def _robot_from_data(data: object, source: str) -> RobotModel:
    if isinstance(data, dict) and data.get("format") == ROBOT_FORMAT:
        arm = data.get("arm")
        if isinstance(arm, dict) and "urdf" in arm:
            data = {**data, "arm": _resolve_urdf(arm, source)}
        if isinstance(arm, dict) and "preset" in arm:
            try:
                data = expand_preset(data, _default_data().get("collision"))
            except UserInputError as exc:
                raise UserInputError(
                    *(f"{source}: arm.preset: {m}" for m in exc.messages)
                ) from None
    return validate_file_data(RobotModel, data, ROBOT_FORMAT, source)


def _resolve_urdf(arm: dict[str, Any], source: str) -> dict[str, Any]:
    """The ``arm`` mapping of a URDF arm with its ``urdf`` path made absolute (relative to the
    robot file) and its chain read, so that a bad URDF is reported with both file names."""
    urdf, base, tip = arm.get("urdf"), arm.get("base_link"), arm.get("tip_link")
    if not all(isinstance(v, str) for v in (urdf, base, tip)):
        missing = [k for k in ("urdf", "base_link", "tip_link") if not isinstance(arm.get(k), str)]
        raise UserInputError(
            f"{source}: arm: a URDF arm needs string fields urdf, base_link and tip_link; "
            f"missing or not a string: {', '.join(missing)}"
        )
    assert isinstance(urdf, str) and isinstance(base, str) and isinstance(tip, str)
    path = Path(urdf).expanduser()
    if not path.is_absolute():
        path = Path(source).parent / path
    try:
        _urdf_chain(str(path), base, tip)
    except UserInputError as exc:
        raise UserInputError(*(f"{source}: arm.urdf: {m}" for m in exc.messages)) from None
    return {**arm, "urdf": str(path)}


def preset_robot(name: str) -> RobotModel:
    """The shipped robot (MiR100, 2F-85, tray) with arm preset ``name`` and its capsules (and
    the preset's tray release pose, where it has one: the UR3e's)."""
    data = dict(_default_data())
    data["name"] = f"{name.strip().lower()}-mir100-2f85"
    data["arm"] = {"preset": name}
    data.pop("collision", None)
    place = preset_tray_place(name)
    if place is not None:
        data["tray"] = {**data["tray"], "place": place}
    out = dict(expand_preset(data, _default_data().get("collision")))
    return validate_file_data(RobotModel, out, ROBOT_FORMAT, f"preset {name}")


@cache
def _default_data() -> dict[str, Any]:
    text = resources.files("tableclear").joinpath("data/robot.yaml").read_text()
    data = parse_yaml(text)
    assert isinstance(data, dict), "the shipped robot file is a mapping"
    return data


@cache
def default_robot() -> RobotModel:
    """The shipped UR5e + MiR100 + 2F-85 model."""
    return validate_file_data(
        RobotModel, copy.deepcopy(_default_data()), ROBOT_FORMAT, "tableclear/data/robot.yaml"
    )

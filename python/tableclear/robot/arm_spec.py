"""The robot file's ``arm``: a UR-family arm by its DH lengths (:class:`ArmSpec`), or any
serial arm of 6 or 7 joints from a URDF (:class:`UrdfArmSpec`); :data:`AnyArm` tells them
apart by the ``urdf`` key."""

from __future__ import annotations

from functools import cache
from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import numpy as np
from pydantic import Discriminator, Field, StrictFloat, Tag, model_validator

from tableclear.geometry import FloatArray
from tableclear.robot._spec import Joints, PoseSpec, _Model

if TYPE_CHECKING:
    from tableclear.robot.urdf import SerialChain


class DhLengths(_Model):
    """UR-type standard DH lengths, m (``alpha`` is fixed by the UR structure)."""

    d1: StrictFloat
    a2: StrictFloat
    a3: StrictFloat
    d4: StrictFloat
    d5: StrictFloat
    d6: StrictFloat

    def array(self) -> FloatArray:
        """[d1, a2, a3, d4, d5, d6] as the native core expects it."""
        return np.array([self.d1, self.a2, self.a3, self.d4, self.d5, self.d6])


class ArmSpec(_Model):
    """A UR-family arm: DH lengths, joint limits and the pose of its base on the mobile base."""

    model: str
    dh: DhLengths
    lower: Joints
    upper: Joints
    max_velocity: Joints
    max_acceleration: Joints
    max_jerk: Joints
    home: Joints
    mount: PoseSpec = Field(description="T_base_arm: the DH base frame in the mobile base frame.")

    @model_validator(mode="after")
    def _limits(self) -> ArmSpec:
        for j in range(6):
            if not self.lower[j] < self.upper[j]:
                raise ValueError(
                    f"joint {j + 1}: lower limit {self.lower[j]} must be below upper {self.upper[j]}"
                )
            if not self.lower[j] <= self.home[j] <= self.upper[j]:
                raise ValueError(f"home: joint {j + 1} = {self.home[j]} is outside its limits")
        for name in ("max_velocity", "max_acceleration", "max_jerk"):
            if min(getattr(self, name)) <= 0:
                raise ValueError(f"{name}: every entry must be > 0")
        return self


class UrdfArmSpec(_Model):
    """Any serial arm of 6 or 7 joints from a URDF: the chain ``base_link`` -> ``tip_link``.

    The joint limits and velocity limits come from the URDF (``max_velocity`` may lower
    them); URDF has no acceleration or jerk limits, so the file gives them. ``mount`` is the
    pose of ``base_link`` on the mobile base, and the gripper's ``tcp`` is relative to
    ``tip_link`` (the flange). A relative ``urdf`` path is taken from the robot file's
    directory (:func:`load_robot` resolves it).
    """

    model: str = "URDF arm"
    urdf: str
    base_link: str
    tip_link: str
    home: tuple[StrictFloat, ...]
    max_velocity: tuple[StrictFloat, ...] | None = None
    max_acceleration: tuple[StrictFloat, ...]
    max_jerk: tuple[StrictFloat, ...]
    mount: PoseSpec = Field(description="T_base_arm: the base_link frame in the mobile base frame.")

    @property
    def chain(self) -> SerialChain:
        """The kinematic chain, read from the URDF once per file version."""
        return _urdf_chain(self.urdf, self.base_link, self.tip_link)

    @model_validator(mode="after")
    def _lengths(self) -> UrdfArmSpec:
        chain = self.chain
        d = chain.dof
        for name in ("home", "max_velocity", "max_acceleration", "max_jerk"):
            v = getattr(self, name)
            if v is not None and len(v) != d:
                raise ValueError(
                    f"{name}: the chain {self.base_link} -> {self.tip_link} has {d} joints "
                    f"({', '.join(chain.joint_names)}), {name} gives {len(v)} values"
                )
            if name != "home" and v is not None and min(v) <= 0:
                raise ValueError(f"{name}: every entry must be > 0")
        for j, (name, q) in enumerate(zip(chain.joint_names, self.home, strict=True)):
            if not chain.lower[j] <= q <= chain.upper[j]:
                raise ValueError(
                    f"home: joint {j + 1} ({name}) = {q} is outside its URDF limits "
                    f"[{chain.lower[j]:g}, {chain.upper[j]:g}]"
                )
        return self


def _urdf_chain(urdf: str, base_link: str, tip_link: str) -> SerialChain:
    p = Path(urdf)
    try:
        st = p.stat()
        stamp = (st.st_mtime_ns, st.st_size)
    except OSError:
        stamp = (0, 0)
    return _urdf_chain_cached(str(p), base_link, tip_link, stamp)


@cache
def _urdf_chain_cached(
    urdf: str, base_link: str, tip_link: str, stamp: tuple[int, int]
) -> SerialChain:
    from tableclear.robot.urdf import load_urdf_chain

    return load_urdf_chain(urdf, base_link, tip_link)


def _arm_kind(v: object) -> str:
    if isinstance(v, UrdfArmSpec) or (isinstance(v, dict) and "urdf" in v):
        return "~urdf"
    return "~dh"


# Tags start with _files.UNION_TAG: messages name "arm.home", not "arm.~urdf.home".
AnyArm = Annotated[
    Annotated[ArmSpec, Tag("~dh")] | Annotated[UrdfArmSpec, Tag("~urdf")],
    Discriminator(_arm_kind),
]
"""A robot file's ``arm``: UR-family DH lengths (or a preset), or a URDF chain."""

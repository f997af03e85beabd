"""Shared pieces of the robot file's schema: the frozen model base and a 6-D pose."""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any, Self

import numpy as np
from pydantic import BaseModel, ConfigDict, StrictFloat, field_validator

from tableclear.geometry import FloatArray, pose_matrix

Vec3 = tuple[StrictFloat, StrictFloat, StrictFloat]
Quat = tuple[StrictFloat, StrictFloat, StrictFloat, StrictFloat]
QUATERNION_TOLERANCE = 1e-3
"""As a scene's: a quaternion whose norm is within this of 1 is accepted (and normalised)."""
Joints = tuple[StrictFloat, StrictFloat, StrictFloat, StrictFloat, StrictFloat, StrictFloat]


class _Model(BaseModel):
    model_config = ConfigDict(extra="forbid", allow_inf_nan=False, frozen=True)

    def model_copy(self, *, update: Mapping[str, Any] | None = None, deep: bool = False) -> Self:
        """A copy, without the values cached from this model (``cached_property``: pydantic
        copies them along, and with ``update`` they would be stale)."""
        out = super().model_copy(update=update, deep=deep)
        fields = type(out).model_fields
        for name in [k for k in out.__dict__ if k not in fields]:
            del out.__dict__[name]
        return out


class PoseSpec(_Model):
    """A 6-D pose as a position and a unit quaternion (x, y, z, w)."""

    position: Vec3
    orientation: Quat

    @field_validator("orientation")
    @classmethod
    def _unit(cls, q: Quat) -> Quat:
        n = math.sqrt(sum(v * v for v in q))
        if abs(n - 1.0) > QUATERNION_TOLERANCE:
            raise ValueError(
                f"must be a unit quaternion (qx, qy, qz, qw), got norm {n:.6g}; "
                "for no rotation give [0, 0, 0, 1]"
            )
        return q

    @property
    def matrix(self) -> FloatArray:
        """The pose as a 4x4 matrix."""
        q = np.asarray(self.orientation, dtype=float)
        return pose_matrix(self.position, q / np.linalg.norm(q))

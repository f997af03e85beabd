"""Values computed from a robot model alone, built once per model.

A :class:`~tableclear.robot.model.RobotModel` is frozen, so what depends on it alone (its
grasp timer, its self-collision pairs) can be shared by every cost stage that needs it
instead of being rebuilt per call: the coarse-to-fine planner computes the costs four or
five times per plan, and these made up about a fifth of a small stage's time. Entries are
keyed by the model's fingerprint and the kind of value; at most :data:`MAX_ENTRIES` are
kept. Builders that raise store nothing.
"""

from __future__ import annotations

import threading
from collections import OrderedDict
from collections.abc import Callable
from typing import TYPE_CHECKING, Any, TypeVar

import numpy as np

if TYPE_CHECKING:
    from tableclear.robot.model import RobotModel

T = TypeVar("T")

MAX_ENTRIES = 64
"""Entries kept (robot models x kinds of value), least recently used dropped first."""

_lock = threading.Lock()
_memo: OrderedDict[tuple[str, str], Any] = OrderedDict()


def derived(robot: RobotModel, kind: str, build: Callable[[], T]) -> T:
    """``build()`` for ``robot``, computed once per model and ``kind``. Callers must not
    mutate the value (an array is made read-only here)."""
    key = (robot.fingerprint(), kind)
    with _lock:
        if key in _memo:
            _memo.move_to_end(key)
            hit: T = _memo[key]
            return hit
    value = build()
    if isinstance(value, np.ndarray):
        value.setflags(write=False)
    with _lock:
        _memo[key] = value
        while len(_memo) > MAX_ENTRIES:
            _memo.popitem(last=False)
    return value

"""The abstract sequencing problem, format ``tableclear-problem/1``.

Objects ``0..N-1`` are grasped once each through one of their actions ``(object, base,
cost)``; the robot starts at a pose with ``start_nav[k]`` seconds to base ``k``, moves
between bases with ``nav[i][j]`` (``nav[i][i] = 0``, possibly asymmetric) and, when
``end_nav`` is given, finishes at a final pose. An action may list ``blockers``: objects
that must all be grasped before it can be taken. Extra fields on actions and at the top
level (geometry written by the cost pipeline) are kept verbatim.

Optional tray fields: ``capacity`` (slots; absent or null = unlimited), a per-action
``load`` (slots the object takes, default 1) and ``dropoffs``, each ``{"start_nav": t,
"to_nav": [K times], "from_nav": [K times], "unload_time": t, ...}``. A drop-off visit
between two grasps replaces ``nav[b][b']`` by ``to_nav[b] + unload_time + from_nav[b']``
and empties the tray; with drop-offs the job ends with a final visit (and ``end_nav``
must be absent). Files without these fields mean what they always meant.
"""

from __future__ import annotations

import math
import os
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import numpy.typing as npt

from tableclear._files import read_json
from tableclear.errors import UserInputError
from tableclear.planning._fields import _as_list, _Errors, _frozen, _matrix, _vector
from tableclear.planning._io import (
    is_index,
    is_number,
    is_time,
    write_json_atomic,
)

PROBLEM_FORMAT = "tableclear-problem/1"
_CORE_FIELDS = (
    "format",
    "num_objects",
    "num_bases",
    "start_nav",
    "nav",
    "actions",
    "end_nav",
    "capacity",
    "dropoffs",
)
_OPTIONAL_FIELDS = ("end_nav", "capacity", "dropoffs")
_ACTION_FIELDS = ("object", "base", "cost")
_OPTIONAL_ACTION_FIELDS = ("blockers", "load")
_DROPOFF_FIELDS = ("start_nav", "to_nav", "from_nav", "unload_time")


@dataclass(frozen=True)
class Action:
    """One way to grasp an object.

    Parameters
    ----------
    object
        Object index, ``0 <= object < num_objects``.
    base
        Base pose index, ``0 <= base < num_bases``.
    cost
        Grasp time in seconds (finite, non-negative).
    blockers
        Objects that must all have been grasped before this action can be taken (the arm
        would otherwise sweep through them); never ``object`` itself, each listed once.
    extra
        Any other fields of the action (grasp id, arm configuration, ...), kept as is.
    load
        Tray slots the object takes (an integer >= 1).
    """

    object: int
    base: int
    cost: float
    extra: Mapping[str, Any] = field(default_factory=dict)
    blockers: tuple[int, ...] = ()
    load: int = 1

    def to_json(self) -> dict[str, Any]:
        """The action as a JSON object (``blockers`` and ``load`` only when not default)."""
        out: dict[str, Any] = {"object": self.object, "base": self.base, "cost": self.cost}
        if self.blockers:
            out["blockers"] = list(self.blockers)
        if self.load != 1:
            out["load"] = self.load
        return {**out, **self.extra}


@dataclass(frozen=True, eq=False)
class Dropoff:
    """A place where the tray is emptied (a bin, a dishwasher, ...).

    Parameters
    ----------
    start_nav
        Time from the start pose (kept for completeness: no plan visits a drop-off first).
    to_nav, from_nav
        ``K`` times from each base to the drop-off, and back to each base.
    unload_time
        Time spent emptying the tray there.
    extra
        Any other fields (``id``, ``pose``, ...), kept as is.
    """

    start_nav: float
    to_nav: npt.NDArray[np.float64]
    from_nav: npt.NDArray[np.float64]
    unload_time: float
    extra: Mapping[str, Any] = field(default_factory=dict)

    def to_json(self) -> dict[str, Any]:
        """The drop-off as a JSON object."""
        out: dict[str, Any] = {
            "start_nav": self.start_nav,
            "to_nav": self.to_nav.tolist(),
            "from_nav": self.from_nav.tolist(),
            "unload_time": self.unload_time,
        }
        return {**out, **self.extra}


class Problem:
    """A validated ``tableclear-problem/1`` instance.

    Parameters
    ----------
    num_objects
        Number of objects ``N``.
    num_bases
        Number of base poses ``K``.
    start_nav
        ``K`` times from the start pose to each base.
    nav
        ``K x K`` times between bases, zero diagonal.
    actions
        Actions, as :class:`Action` or mappings with ``object``, ``base``, ``cost``.
    end_nav
        Optional ``K`` times from each base to a final pose (not with drop-offs).
    extra
        Other top-level fields (geometry), kept verbatim.
    capacity
        Tray slots (an integer >= 1), or None for an unlimited tray.
    dropoffs
        Drop-offs, as :class:`Dropoff` or mappings with ``start_nav``, ``to_nav``,
        ``from_nav`` and ``unload_time``; empty for none.
    source
        Name used in error messages (a file name, say).

    Raises
    ------
    UserInputError
        Listing every problem found, each naming the field and object.
    """

    def __init__(
        self,
        num_objects: int,
        num_bases: int,
        start_nav: Sequence[float] | npt.NDArray[np.float64],
        nav: Sequence[Sequence[float]] | npt.NDArray[np.float64],
        actions: Iterable[Action | Mapping[str, Any]],
        end_nav: Sequence[float] | npt.NDArray[np.float64] | None = None,
        extra: Mapping[str, Any] | None = None,
        source: str = "problem",
        capacity: int | None = None,
        dropoffs: Iterable[Dropoff | Mapping[str, Any]] | None = None,
    ) -> None:
        err = _Errors(source)
        if not is_index(num_objects) or num_objects < 0:
            err.add(f"num_objects = {num_objects!r} must be an integer >= 0")
        if not is_index(num_bases) or num_bases < 0:
            err.add(f"num_bases = {num_bases!r} must be an integer >= 0")
        err.raise_if_any()
        k = num_bases
        sn = _vector("start_nav", start_nav, k, err)
        nv = _matrix(nav, k, err)
        en = None if end_nav is None else _vector("end_nav", end_nav, k, err)
        acts: list[Action] = []
        if isinstance(actions, str | bytes | Mapping) or not isinstance(actions, Iterable):
            err.add(f"actions must be a list of actions, got {type(actions).__name__}")
            actions = []
        for i, a in enumerate(actions):
            act = self._action(i, a, num_objects, k, err)
            if act is not None:
                acts.append(act)
        cap = _capacity(capacity, err)
        drops = _dropoffs(dropoffs, k, err)
        if drops and end_nav is not None:
            err.add(
                "end_nav is given, but with drop-offs the job ends at the final drop-off "
                "visit; remove end_nav"
            )
        if cap is not None:
            for i, a in enumerate(acts):
                if a.load > cap:
                    err.add(
                        f"actions[{i}].load = {a.load} (object {a.object}) exceeds the tray "
                        f"capacity {cap}: that action can never be taken"
                    )
        if not err.messages and num_objects > len(acts):
            # checked before listing the objects: num_objects = 10**30 must not loop
            err.add(
                f"num_objects = {num_objects} but there are only {len(acts)} actions: every "
                "object needs at least one"
            )
        if not err.messages:
            covered = {a.object for a in acts}
            missing = [n for n in range(num_objects) if n not in covered]
            for n in missing[:20]:
                err.add(f"object {n} has no action (every object needs at least one)")
            if len(missing) > 20:
                err.add(f"... and {len(missing) - 20} more objects without an action")
        err.raise_if_any()
        assert sn is not None and nv is not None
        self.num_objects: int = num_objects
        self.num_bases: int = num_bases
        self.start_nav: npt.NDArray[np.float64] = sn
        # Read-only, so that the Rust core can hold this very matrix instead of a copy.
        self.nav: npt.NDArray[np.float64] = _frozen(nv)
        self.end_nav: npt.NDArray[np.float64] | None = en
        self.actions: list[Action] = acts
        self.capacity: int | None = cap
        self.dropoffs: list[Dropoff] = drops
        self.extra: dict[str, Any] = dict(extra or {})
        self.source = source
        self._native: Any = None

    @staticmethod
    def _action(
        i: int, a: Action | Mapping[str, Any], n: int, k: int, err: _Errors
    ) -> Action | None:
        if isinstance(a, Action):
            a = a.to_json()
        if not isinstance(a, Mapping):
            err.add(f"actions[{i}] must be an object with object, base and cost")
            return None
        missing = [f for f in _ACTION_FIELDS if f not in a]
        if missing:
            err.add(f"actions[{i}] lacks {', '.join(missing)}")
            return None
        obj, base, cost = a["object"], a["base"], a["cost"]
        ok = True
        if not is_index(obj) or not 0 <= obj < n:
            err.add(f"actions[{i}].object = {obj!r} is out of range 0..{n - 1} (num_objects = {n})")
            ok = False
        if not is_index(base) or not 0 <= base < k:
            err.add(
                f"actions[{i}].base = {base!r} (object {obj!r}) is out of range 0..{k - 1} "
                f"(num_bases = {k})"
            )
            ok = False
        if not is_number(cost) or not math.isfinite(cost) or cost < 0:
            err.add(
                f"actions[{i}].cost = {cost!r} (object {obj!r}) is not a finite non-negative "
                "grasp time"
            )
            ok = False
        blockers = Problem._blockers(i, a.get("blockers", ()), obj, n, err)
        load = a.get("load", 1)
        if not is_index(load) or load < 1:
            err.add(
                f"actions[{i}].load = {load!r} (object {obj!r}) must be an integer >= 1 "
                "(tray slots the object takes)"
            )
            ok = False
        if not ok or blockers is None:
            return None
        extra = {
            key: v
            for key, v in a.items()
            if key not in _ACTION_FIELDS and key not in _OPTIONAL_ACTION_FIELDS
        }
        return Action(int(obj), int(base), float(cost), extra, blockers, int(load))

    @staticmethod
    def _blockers(
        i: int, value: object, obj: object, n: int, err: _Errors
    ) -> tuple[int, ...] | None:
        value = _as_list(value)
        if isinstance(value, tuple):
            value = list(value)
        if not isinstance(value, list):
            err.add(
                f"actions[{i}].blockers = {value!r} (object {obj!r}) must be a list of object "
                f"indices 0..{n - 1}"
            )
            return None
        ok, seen = True, set()
        for j, m in enumerate(value):
            where = f"actions[{i}].blockers[{j}] = {m!r} (object {obj!r})"
            if not is_index(m):
                err.add(f"{where} is not an integer; blockers are object indices 0..{n - 1}")
                ok = False
            elif not 0 <= m < n:
                err.add(f"{where} is out of range 0..{n - 1} (num_objects = {n})")
                ok = False
            elif m == obj:
                err.add(f"{where}: an object cannot block its own grasp; remove it from the list")
                ok = False
            elif m in seen:
                err.add(f"{where} is listed twice; list each blocking object once")
                ok = False
            else:
                seen.add(m)
        return tuple(int(m) for m in value) if ok else None

    # -- JSON ------------------------------------------------------------------------
    @classmethod
    def from_json(cls, data: object, source: str = "problem") -> Problem:
        """Build a problem from parsed ``tableclear-problem/1`` JSON.

        Parameters
        ----------
        data
            The parsed JSON document.
        source
            Name used in error messages.
        """
        if not isinstance(data, Mapping):
            raise UserInputError(f"{source}: a problem must be a JSON object")
        fmt = data.get("format")
        if fmt != PROBLEM_FORMAT:
            raise UserInputError(f"{source}: format = {fmt!r}, expected {PROBLEM_FORMAT!r}")
        missing = [f for f in _CORE_FIELDS if f not in data and f not in _OPTIONAL_FIELDS]
        if missing:
            raise UserInputError(f"{source}: missing field(s) {', '.join(missing)}")
        extra = {key: v for key, v in data.items() if key not in _CORE_FIELDS}
        return cls(
            data["num_objects"],
            data["num_bases"],
            data["start_nav"],
            data["nav"],
            data["actions"],
            end_nav=data.get("end_nav"),
            extra=extra,
            source=source,
            capacity=data.get("capacity"),
            dropoffs=data.get("dropoffs"),
        )

    def to_json(self) -> dict[str, Any]:
        """The problem as ``tableclear-problem/1`` JSON (extra fields included; the tray
        fields only when set)."""
        out: dict[str, Any] = {
            "format": PROBLEM_FORMAT,
            "num_objects": self.num_objects,
            "num_bases": self.num_bases,
            "start_nav": self.start_nav.tolist(),
            "nav": self.nav.tolist(),
            "actions": [a.to_json() for a in self.actions],
            "end_nav": None if self.end_nav is None else self.end_nav.tolist(),
        }
        if self.capacity is not None:
            out["capacity"] = self.capacity
        if self.dropoffs:
            out["dropoffs"] = [d.to_json() for d in self.dropoffs]
        return {**out, **self.extra}

    @classmethod
    def load(cls, path: str | os.PathLike[str]) -> Problem:
        """Read and validate a problem file: ``.npz`` the binary container, else JSON."""
        if str(path).lower().endswith(".npz"):
            from tableclear.planning.problem_npz_read import load_npz

            return load_npz(path)
        return cls.from_json(read_json(path, "problem file"), source=str(path))

    def save(self, path: str | os.PathLike[str]) -> None:
        """Write the problem atomically (temporary file, then rename); as the binary
        container (:mod:`tableclear.planning.problem_npz`) when ``path`` ends in ``.npz``."""
        if str(path).lower().endswith(".npz"):
            from tableclear.planning.problem_npz import save_npz

            save_npz(self, path)
            return
        write_json_atomic(path, self.to_json())

    @property
    def has_tray(self) -> bool:
        """Whether the problem has a capacity or drop-offs."""
        return self.capacity is not None or bool(self.dropoffs)

    @property
    def has_blockers(self) -> bool:
        """Whether any action has blockers."""
        return any(a.blockers for a in self.actions)

    def object_name(self, n: int) -> str:
        """``extra["objects"][n]["id"]`` when the problem has it, else ``object n``."""
        objs = self.extra.get("objects")
        if isinstance(objs, Sequence) and 0 <= n < len(objs):
            o = objs[n]
            if isinstance(o, Mapping) and isinstance(o.get("id"), str) and o["id"]:
                return str(o["id"])
        return f"object {n}"

    def clearable(self) -> list[int]:
        """Objects some plan can grasp (the clearable closure, computed in Rust), ascending.

        From nothing grasped, any object with an action whose blockers are all grasped is
        added, until nothing changes: the largest set of objects that can be cleared.
        """
        return list(self.native().clearable())

    # -- native side -----------------------------------------------------------------
    def native(self) -> Any:
        """The problem as a ``tableclear._core.SolverProblem`` (built once, cached)."""
        if self._native is None:
            from tableclear import _core

            indptr = np.zeros(len(self.actions) + 1, dtype=np.int64)
            indptr[1:] = np.cumsum([len(a.blockers) for a in self.actions])
            indices = np.array([m for a in self.actions for m in a.blockers], dtype=np.int64)
            k, drops = self.num_bases, self.dropoffs
            tray: dict[str, Any] = {}
            if self.capacity is not None or any(a.load != 1 for a in self.actions):
                tray["capacity"] = self.capacity
                tray["action_load"] = np.array([a.load for a in self.actions], dtype=np.int64)
            if drops:
                tray["dropoff_start_nav"] = np.array([d.start_nav for d in drops])
                tray["dropoff_to_nav"] = np.array([d.to_nav for d in drops]).reshape(-1, k)
                tray["dropoff_from_nav"] = np.array([d.from_nav for d in drops]).reshape(-1, k)
                tray["dropoff_unload"] = np.array([d.unload_time for d in drops])
            self._native = _core.SolverProblem(
                self.num_objects,
                self.start_nav,
                self.nav,
                self.end_nav,
                np.array([a.object for a in self.actions], dtype=np.int64),
                np.array([a.base for a in self.actions], dtype=np.int64),
                np.array([a.cost for a in self.actions], dtype=np.float64),
                blockers_indptr=indptr,
                blockers_indices=indices,
                **tray,
            )
        return self._native

    def __repr__(self) -> str:
        end = "" if self.end_nav is None else ", end_nav"
        if self.capacity is not None:
            end += f", capacity={self.capacity}"
        if self.dropoffs:
            end += f", dropoffs={len(self.dropoffs)}"
        return (
            f"Problem(num_objects={self.num_objects}, num_bases={self.num_bases}, "
            f"actions={len(self.actions)}{end})"
        )


def _capacity(value: object, err: _Errors) -> int | None:
    if value is None:
        return None
    if not isinstance(value, int) or isinstance(value, bool) or value < 1:
        err.add(
            f"capacity = {value!r} must be an integer >= 1 (tray slots), or absent/null for "
            "an unlimited tray"
        )
        return None
    return int(value)


def _dropoffs(value: object, k: int, err: _Errors) -> list[Dropoff]:
    if value is None:
        return []
    if isinstance(value, str | bytes | Mapping) or not isinstance(value, Iterable):
        err.add(f"dropoffs must be a list of drop-offs, got {type(value).__name__}")
        return []
    out: list[Dropoff] = []
    for d, x in enumerate(value):
        if isinstance(x, Dropoff):
            x = x.to_json()
        if not isinstance(x, Mapping):
            err.add(f"dropoffs[{d}] must be an object with {', '.join(_DROPOFF_FIELDS)}")
            continue
        missing = [f for f in _DROPOFF_FIELDS if f not in x]
        if missing:
            err.add(f"dropoffs[{d}] lacks {', '.join(missing)}")
            continue
        ok = True
        for key in ("start_nav", "unload_time"):
            if not is_time(x[key]):
                err.add(f"dropoffs[{d}].{key} = {x[key]!r} is not a finite non-negative time")
                ok = False
        to = _vector(f"dropoffs[{d}].to_nav", x["to_nav"], k, err)
        back = _vector(f"dropoffs[{d}].from_nav", x["from_nav"], k, err)
        if not ok or to is None or back is None:
            continue
        extra = {key: v for key, v in x.items() if key not in _DROPOFF_FIELDS}
        out.append(Dropoff(float(x["start_nav"]), to, back, float(x["unload_time"]), extra))
    return out

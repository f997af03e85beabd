"""The field checks of :class:`tableclear.planning.problem.Problem`: each problem found is
collected with its field and value (:class:`_Errors`), so one error lists them all."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
import numpy.typing as npt

from tableclear.errors import UserInputError
from tableclear.planning._io import is_time

_MAX_MESSAGES = 20
"""Problems listed in one error: enough to show what is wrong without flooding the
terminal (one more line says there are more)."""


class _Errors:
    def __init__(self, source: str) -> None:
        self.source = source
        self.messages: list[str] = []

    def add(self, msg: str) -> None:
        if len(self.messages) < _MAX_MESSAGES:
            self.messages.append(f"{self.source}: {msg}")
        elif len(self.messages) == _MAX_MESSAGES:
            self.messages.append(f"{self.source}: ... (further errors not shown)")

    def raise_if_any(self) -> None:
        if self.messages:
            raise UserInputError(*self.messages)


def _vector(name: str, value: object, k: int, err: _Errors) -> npt.NDArray[np.float64] | None:
    arr = _numeric_array(value)
    if arr is not None and arr.shape == (k,):
        return arr if _first_bad(name, arr, err) else None
    value = _as_list(value)
    if not isinstance(value, Sequence) or isinstance(value, str):
        err.add(f"{name} must be a list of {k} times, got {type(value).__name__}")
        return None
    if len(value) != k:
        err.add(f"{name} has {len(value)} entries, expected num_bases = {k}")
        return None
    ok = True
    for i, x in enumerate(value):
        if not is_time(x):
            err.add(f"{name}[{i}] = {x!r} is not a finite non-negative time")
            ok = False
    return np.asarray(value, dtype=np.float64) if ok else None


def _numeric_array(value: object) -> npt.NDArray[np.float64] | None:
    # Fast path for arrays from the cost pipeline; JSON lists go element by element so
    # that bools, strings and nulls are named exactly.
    if isinstance(value, np.ndarray) and value.dtype.kind in "iuf":
        return np.asarray(value, dtype=np.float64)
    return None


def _first_bad(name: str, arr: npt.NDArray[np.float64], err: _Errors) -> bool:
    # Fast path without K x K temporaries: a NaN makes the minimum NaN, failing the test.
    if arr.size == 0 or (float(arr.min()) >= 0 and float(arr.max()) < math.inf):
        return True
    bad = np.argwhere(~np.isfinite(arr) | (arr < 0))
    for idx in bad[:5]:
        where = "".join(f"[{i}]" for i in idx)
        err.add(f"{name}{where} = {float(arr[tuple(idx)])!r} is not a finite non-negative time")
    return len(bad) == 0


def _matrix(value: object, k: int, err: _Errors) -> npt.NDArray[np.float64] | None:
    arr = _numeric_array(value)
    if arr is not None and arr.shape == (k, k):
        ok = _first_bad("nav", arr, err)
        for i in np.flatnonzero(np.diag(arr) != 0)[:5]:
            err.add(f"nav[{i}][{i}] = {float(arr[i, i])!r}, but staying at a base must cost 0")
            ok = False
        return arr if ok else None
    if isinstance(value, np.ndarray):
        value = value.tolist()
    if not isinstance(value, Sequence) or isinstance(value, str):
        err.add(f"nav must be a {k} x {k} list of lists, got {type(value).__name__}")
        return None
    if len(value) != k:
        err.add(f"nav has {len(value)} rows, expected num_bases = {k} (a {k} x {k} matrix)")
        return None
    ok = True
    for i, row in enumerate(value):
        if not isinstance(row, Sequence) or isinstance(row, str) or len(row) != k:
            got = len(row) if isinstance(row, Sequence) else type(row).__name__
            err.add(f"nav[{i}] has {got} entries, expected num_bases = {k}")
            ok = False
            continue
        for j, x in enumerate(row):
            if not is_time(x):
                err.add(f"nav[{i}][{j}] = {x!r} is not a finite non-negative time")
                ok = False
            elif i == j and float(x) != 0.0:
                err.add(f"nav[{i}][{i}] = {x!r}, but staying at a base must cost 0")
                ok = False
    return np.asarray(value, dtype=np.float64) if ok else None


def _frozen(arr: npt.NDArray[np.float64]) -> npt.NDArray[np.float64]:
    # A read-only C-contiguous view (a copy only when the input is not contiguous).
    view = np.ascontiguousarray(arr).view()
    view.flags.writeable = False
    return view


def _as_list(a: object) -> object:
    return a.tolist() if isinstance(a, np.ndarray) else a

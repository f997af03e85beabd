"""An on-disk cache of reachability results: one ``.npz`` per key, written atomically.

The directory is ``$TABLECLEAR_CACHE_DIR`` when set, else ``~/.cache/tableclear``. Keys are
SHA-256 hashes of everything a result depends on (see
:func:`tableclear.reachability.candidates.grasp_key`), so a stale entry can never be hit;
deleting the directory is always safe.
"""

from __future__ import annotations

import contextlib
import hashlib
import io
import json
import os
import zipfile
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import numpy.typing as npt

from tableclear._io import atomic_write_bytes
from tableclear.robot._derived import derived

if TYPE_CHECKING:
    from tableclear.robot.model import RobotModel

CACHE_ENV = "TABLECLEAR_CACHE_DIR"


def cache_dir() -> Path:
    """The cache directory (not created)."""
    env = os.environ.get(CACHE_ENV)
    return Path(env) if env else Path.home() / ".cache" / "tableclear"


def hash_key(payload: object) -> str:
    """A stable hex key of JSON-serialisable ``payload``."""
    text = json.dumps(payload, sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()[:32]


def robot_digest(robot: RobotModel) -> str:
    """:func:`hash_key` of the robot's fingerprint, computed once per robot model (the
    reachability cache's and the pose memo's keys)."""
    return derived(robot, "fingerprint-digest", lambda: hash_key(robot.fingerprint()))


class NpzCache:
    """Arrays stored under string keys in a directory; ``None`` disables the cache.

    Parameters
    ----------
    root
        Directory; defaults to :func:`cache_dir`.
    enabled
        False makes every lookup miss and every store a no-op (for cold measurements).
    """

    def __init__(self, root: Path | None = None, enabled: bool = True) -> None:
        self.root = root if root is not None else cache_dir()
        self.enabled = enabled
        self.hits = 0
        self.misses = 0

    def _path(self, kind: str, key: str) -> Path:
        return self.root / kind / f"{key}.npz"

    def load(self, kind: str, key: str) -> dict[str, npt.NDArray[np.generic]] | None:
        """The arrays stored under ``key``, or None (a miss, also for unreadable files)."""
        if not self.enabled:
            self.misses += 1
            return None
        p = self._path(kind, key)
        try:
            with np.load(p, allow_pickle=False) as z:
                out = {k: z[k] for k in z.files}
        except (OSError, ValueError, zipfile.BadZipFile):
            self.misses += 1
            return None
        self.hits += 1
        return out

    def store(self, kind: str, key: str, arrays: dict[str, npt.NDArray[np.generic]]) -> None:
        """Store ``arrays`` under ``key`` (atomically: readers never see a partial file)."""
        if not self.enabled:
            return
        buf = io.BytesIO()
        np.savez(buf, **arrays)  # type: ignore[arg-type]
        # A read-only or full cache directory costs speed, not correctness.
        with contextlib.suppress(OSError):
            atomic_write_bytes(self._path(kind, key), buf.getvalue())

"""An independent UR5e forward model for the tests, written from UR's published DH table.

It shares no code with the library (not the Rust core, not ``tableclear.reachability``), so
tests can check kinematics, reachability and plans against it.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

# UR5e DH table (Universal Robots, "DH parameters for calculations of kinematics and
# dynamics"): a, d, alpha per joint, written out again here.
A = [0.0, -0.425, -0.3922, 0.0, 0.0, 0.0]
D = [0.1625, 0.0, 0.0, 0.1333, 0.0997, 0.0996]
ALPHA = [np.pi / 2, 0.0, 0.0, np.pi / 2, -np.pi / 2, 0.0]


def oracle_fk(q: Sequence[float] | np.ndarray) -> np.ndarray:
    """Flange pose in the DH base frame: the textbook product Rz(q) Tz(d) Tx(a) Rx(alpha)."""
    t = np.eye(4)
    for qi, a, d, al in zip(q, A, D, ALPHA, strict=True):
        rz = np.array(
            [
                [np.cos(qi), -np.sin(qi), 0, 0],
                [np.sin(qi), np.cos(qi), 0, 0],
                [0, 0, 1, 0],
                [0, 0, 0, 1],
            ]
        )
        tz = np.eye(4)
        tz[2, 3] = d
        tx = np.eye(4)
        tx[0, 3] = a
        rx = np.array(
            [
                [1, 0, 0, 0],
                [0, np.cos(al), -np.sin(al), 0],
                [0, np.sin(al), np.cos(al), 0],
                [0, 0, 0, 1],
            ]
        )
        t = t @ rz @ tz @ tx @ rx
    return t

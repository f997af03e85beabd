"""A numpy reference of the Rust capsule-versus-box check (``CapsuleModel.clear``).

Kept with the tests: the library only ever runs the Rust check; this is what the tests
compare it with.
"""

from __future__ import annotations

import numpy as np

from tableclear.geometry import BoolArray, FloatArray
from tableclear.reachability.collision import CapsuleModel, dh_frames


def clear_numpy(
    caps: CapsuleModel,
    dh: FloatArray,
    samples: FloatArray,
    T_table_arm: FloatArray,
    T_base_arm: FloatArray,
    table_box: tuple[FloatArray, FloatArray],
    base_box: tuple[FloatArray, FloatArray],
) -> BoolArray:
    """The same test as :meth:`CapsuleModel.clear`, in numpy."""
    m, ns = samples.shape[:2]
    frames = dh_frames(dh, samples.reshape(-1, 6)).reshape(m, ns, 7, 4, 4)
    ta, tb = segments(caps, (T_table_arm[:, None, None] @ frames).reshape(-1, 7, 4, 4))
    hit = segments_hit_box(ta, tb, caps.radius, *table_box).reshape(m, -1).any(axis=1)
    sel = caps.base_checked
    if sel.any():
        ba, bb = segments(caps, (T_base_arm @ frames).reshape(-1, 7, 4, 4))
        hb = segments_hit_box(ba[:, sel], bb[:, sel], caps.radius[sel], *base_box)
        hit |= hb.reshape(m, -1).any(axis=1)
    return np.asarray(~hit, dtype=bool)


def segments(caps: CapsuleModel, frames: FloatArray) -> tuple[FloatArray, FloatArray]:
    """End points (N, C, 3) of every capsule's segment in the frame ``frames`` are given in."""
    n, c = frames.shape[0], len(caps.frame)
    pa = np.empty((n, c, 3))
    pb = np.empty((n, c, 3))
    for i in range(c):
        t = frames[:, caps.frame[i]]
        # p = origin + sum_k a_k axis_k, skipping zero coordinates (most of them).
        for out, pt in ((pa, caps.a[i]), (pb, caps.b[i])):
            acc = t[:, :3, 3].copy()
            for k in range(3):
                if pt[k] != 0.0:
                    acc += pt[k] * t[:, :3, k]
            out[:, i] = acc
    return pa, pb


def segments_hit_box(
    pa: FloatArray,
    pb: FloatArray,
    radius: FloatArray,
    lo: FloatArray,
    hi: FloatArray,
) -> BoolArray:
    """Whether segments meet the axis-aligned box [lo, hi] grown by their radius.

    Parameters
    ----------
    pa, pb
        (..., C, 3) segment end points in the box's frame.
    radius
        (C,) growth per segment, m.
    lo, hi
        (3,) box corners.

    Returns
    -------
    (..., C) bool: a slab (Liang-Barsky) test of each segment against its grown box.
    """
    lo_g = lo - radius[:, None]
    hi_g = hi + radius[:, None]
    d = pb - pa
    t0 = np.zeros(pa.shape[:-1])
    t1 = np.ones(pa.shape[:-1])
    with np.errstate(divide="ignore", invalid="ignore"):
        for k in range(3):
            dk, ak = d[..., k], pa[..., k]
            parallel = np.abs(dk) < 1e-15
            ta = (lo_g[:, k] - ak) / dk
            tb = (hi_g[:, k] - ak) / dk
            tmin = np.where(parallel, -np.inf, np.minimum(ta, tb))
            tmax = np.where(parallel, np.inf, np.maximum(ta, tb))
            outside = parallel & ((ak < lo_g[:, k]) | (ak > hi_g[:, k]))
            t0 = np.maximum(t0, tmin)
            t1 = np.where(outside, -1.0, np.minimum(t1, tmax))
    hit: BoolArray = t0 <= t1
    return hit

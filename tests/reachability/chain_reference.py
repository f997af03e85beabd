"""numpy references of the chain collision checks (``capsules_clear_chain``,
``CollisionRobot.from_chain``): the chain link frames, the UR5e DH arm written as a chain, and
a dense-sampling oracle of whole picks with exact point-to-obstacle distances.

Kept with the tests: the library only ever runs the Rust checks; this is what the tests
compare them with.
"""

from __future__ import annotations

import numpy as np

from tableclear.reachability.objects import BOX, CYLINDER


def rodrigues(u: np.ndarray, q: np.ndarray) -> np.ndarray:
    """(N, 4, 4) rotations about unit ``u`` by angles ``q`` (N,)."""
    k = np.array([[0, -u[2], u[1]], [u[2], 0, -u[0]], [-u[1], u[0], 0]])
    out = np.tile(np.eye(4), (len(q), 1, 1))
    s, c = np.sin(q)[:, None, None], np.cos(q)[:, None, None]
    out[:, :3, :3] = np.eye(3) + s * k + (1 - c) * (k @ k)
    return out


def chain_frames(
    origins: np.ndarray, axes: np.ndarray, prismatic: np.ndarray, tip: np.ndarray, q: np.ndarray
) -> np.ndarray:
    """(N, D + 1, 4, 4) link frames: frame 0 = I, frame i = prod_{k < i} origins[k] J_k(q_k),
    frame D = that product through joint D - 1 times ``tip``."""
    n, d = q.shape
    m = np.tile(np.eye(4), (n, 1, 1))
    out = [m]
    for i in range(d):
        u = axes[i] / np.linalg.norm(axes[i])
        if prismatic[i]:
            j = np.tile(np.eye(4), (n, 1, 1))
            j[:, :3, 3] = q[:, i, None] * u
        else:
            j = rodrigues(u, q[:, i])
        m = m @ origins[i] @ j
        out.append(m)
    out[d] = out[d] @ tip
    return np.stack(out, axis=1)


def tz(z: float) -> np.ndarray:
    t = np.eye(4)
    t[2, 3] = z
    return t


def ur_links(dh: np.ndarray) -> list[np.ndarray]:
    """The fixed parts Tz(d_k) Tx(a_k) Rx(alpha_k) of the six UR DH links (0-based k)."""
    d1, a2, a3, d4, d5, d6 = dh
    d = [d1, 0, 0, d4, d5, d6]
    a = [0, a2, a3, 0, 0, 0]
    alpha = [np.pi / 2, 0, 0, np.pi / 2, -np.pi / 2, 0]
    out = []
    for k in range(6):
        t = tz(d[k])
        t[0, 3] = a[k]
        c, s = np.cos(alpha[k]), np.sin(alpha[k])
        rx = np.eye(4)
        rx[1:3, 1:3] = [[c, -s], [s, c]]
        out.append(t @ rx)
    return out


def ur_chain(links: list[np.ndarray]) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The UR arm as a chain (origins, axes, prismatic, tip): joint k turns about z after the
    fixed part of DH link k - 1; the tip is the fixed part of link 6."""
    f = np.ascontiguousarray
    origins = f(np.stack([np.eye(4), *links[:5]]))
    return origins, f(np.tile([0.0, 0.0, 1.0], (6, 1))), np.zeros(6, dtype=bool), f(links[5])


def to_chain_rows(rows: np.ndarray, links: list[np.ndarray]) -> np.ndarray:
    """Capsule rows (..., C, 8) in DH frames -> the same capsules in the chain's link frames:
    DH frame i (1..5) = chain frame i @ links[i - 1]; frames 0 and 6 coincide."""
    out = np.array(rows, dtype=np.float64, copy=True)
    for i in range(1, 6):
        sel = out[..., 0] == i
        t = links[i - 1]
        for cols in (slice(1, 4), slice(4, 7)):
            p = out[..., cols][sel]
            out[..., cols][sel] = p @ t[:3, :3].T + t[:3, 3]
    return out


def point_distance(p: np.ndarray, kind: int, size: np.ndarray) -> np.ndarray:
    """Exact distances (...) of points (..., 3), in an obstacle's centre frame, to it."""
    if kind == BOX:
        return np.linalg.norm(np.maximum(np.abs(p) - size, 0.0), axis=-1)
    assert kind == CYLINDER
    radial = np.maximum(np.hypot(p[..., 0], p[..., 1]) - size[0], 0.0)
    axial = np.maximum(np.abs(p[..., 2]) - size[2], 0.0)
    return np.hypot(radial, axial)


def local(T: np.ndarray, p: np.ndarray) -> np.ndarray:
    """Points (..., 3) of the arm frame in the frame posed by ``T`` (4, 4)."""
    inv = np.linalg.inv(T)
    return p @ inv[:3, :3].T + inv[:3, 3]


LEG_MODES = ("open", "open", "closed", "carrying", "open")


def dense_oracle(
    frames: np.ndarray,
    rows: list[np.ndarray],
    payload: tuple[np.ndarray, np.ndarray],
    obstacles: list[tuple[np.ndarray, int, np.ndarray, float]],
    fixed: list[tuple[np.ndarray, np.ndarray, np.ndarray]],
    tol: float,
) -> tuple[np.ndarray, bool]:
    """Object hits and whether a fixed box is hit, from densely sampled legs.

    ``frames`` (L, N, D + 1, 4, 4) link frames of N samples of each of L legs; ``rows`` the
    capsule rows of each leg; ``payload`` (T_flange_box, half) carried on leg 3 (half all
    zero: none); ``obstacles`` (T_arm_centre, kind, size, margin) the objects to check (None
    entries skipped); ``fixed`` (T_arm_centre, half, capsule mask) boxes that exclude. A hit is
    a sampled point of a capsule's segment closer than radius + margin - ``tol``, or a payload
    point closer than margin - ``tol``.
    """
    s = np.linspace(0.0, 1.0, 11)[None, :, None]
    hits = np.zeros(len(obstacles), dtype=bool)
    excluded = False
    d = frames.shape[2] - 1
    grid = np.stack(np.meshgrid(*[np.linspace(-1, 1, 3)] * 3, indexing="ij"), -1).reshape(-1, 3)
    for leg, mode in enumerate(LEG_MODES):
        r = rows[leg]
        fr = frames[leg][:, r[:, 0].astype(int)]  # (N, C, 4, 4)
        loc = r[:, None, 1:4] + s * (r[:, None, 4:7] - r[:, None, 1:4])  # (C, 11, 3)
        pts = np.einsum("ncij,ckj->ncki", fr[..., :3, :3], loc) + fr[:, :, None, :3, 3]
        pay = None
        if mode == "carrying" and payload[1].any():
            q = payload[0][:3, :3] @ (grid * payload[1]).T + payload[0][:3, 3:4]  # (3, 27)
            fl = frames[leg][:, d]
            pay = np.einsum("nij,jk->nki", fl[:, :3, :3], q) + fl[:, None, :3, 3]
        for j, (T, kind, size, margin) in enumerate(obstacles):
            if T is None or hits[j]:
                continue
            dist = point_distance(local(T, pts), kind, size)
            hits[j] = bool((dist < r[None, :, 7, None] + margin - tol).any())
            if pay is not None and not hits[j]:
                hits[j] = bool((point_distance(local(T, pay), kind, size) < margin - tol).any())
        for T, half, mask in fixed:
            dist = point_distance(local(T, pts[:, mask]), BOX, half)
            excluded |= bool((dist < r[None, mask, 7, None] - tol).any())
    return hits, excluded


def legs(way: np.ndarray, n: int = 100) -> np.ndarray:
    """(5, n, D) samples of the five legs between six waypoints."""
    t = np.linspace(0.0, 1.0, n)[None, :, None]
    return way[:-1, None] + t * (way[1:, None] - way[:-1, None])

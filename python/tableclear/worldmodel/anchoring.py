"""Anchoring: keep one stable, identified anchor per object over time (paper Sec. 4.1).

Each time step, fused candidates are matched to the anchors by JV on the same similarity as
the cross-camera association (:mod:`tableclear.worldmodel.association`). A matched anchor
fuses the candidate in (a Kalman update of a static position with a small random-walk
process noise, a running Markley average of orientation, added class evidence). An
unmatched candidate starts a *tentative* anchor, which is *confirmed* once it has been
matched in ``confirm_hits`` of its first ``confirm_window`` time steps, and dropped
otherwise: a false positive seldom repeats at the same place. A confirmed anchor that is in
view of a camera but goes unmatched for ``removal_time`` seconds is removed (the object was
taken away). Ids are never reused.

State is held as arrays (one row per anchor) so that an update costs a few vectorised
operations, not a Python loop over anchors.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from tableclear.geometry import FloatArray
from tableclear.worldmodel.association import Similarity, assign
from tableclear.worldmodel.fusion import (
    SYM_CYLINDER,
    SYM_NONE,
    Candidates,
    align_symmetric,
)


@dataclass(frozen=True)
class AnchoringParams:
    """Parameters of the anchoring process.

    Parameters
    ----------
    similarity
        Cost and gate for matching candidates to anchors.
    confirm_hits, confirm_window
        A tentative anchor is confirmed after ``confirm_hits`` matches within its first
        ``confirm_window`` time steps (k of n), else dropped.
    removal_time
        Seconds a confirmed anchor may go unmatched while in view before it is removed.
    process_noise
        Random-walk variance rate (m^2/s) of an anchor's position: lets a nudged object's
        anchor follow it instead of growing over-confident.
    orientation_memory
        Forgetting factor per update of the accumulated orientation matrix.
    merge_distance
        Anchors (or a new candidate and an anchor) of one class closer than this (m) are the
        same object: the younger is merged into the older, or the candidate is not anchored.
    """

    similarity: Similarity = field(default_factory=Similarity)
    confirm_hits: int = 4
    confirm_window: int = 5
    removal_time: float = 1.0
    process_noise: float = 1e-5
    orientation_memory: float = 0.95
    merge_distance: float = 0.05

    def __post_init__(self) -> None:
        if not 1 <= self.confirm_hits <= self.confirm_window <= 30:
            raise ValueError(
                "need 1 <= confirm_hits <= confirm_window <= 30, got "
                f"{self.confirm_hits} of {self.confirm_window}"
            )


@dataclass(frozen=True)
class Anchor:
    """A snapshot of one anchor: an object in the world model."""

    id: str
    class_name: str
    class_probabilities: dict[str, float]
    position: FloatArray
    """World position (3,) of the object frame's origin (bottom-face centre)."""
    covariance: FloatArray
    """Position covariance (3, 3), m^2."""
    orientation: FloatArray | None
    """World orientation (x, y, z, w), symmetry-reduced, or None if never observed."""
    first_seen: float
    last_seen: float
    n_observations: int
    confirmed: bool


def _dominant_eigenvector(m: FloatArray, start: FloatArray, iterations: int = 4) -> FloatArray:
    """Markley's average (the dominant eigenvector of ``m`` (n, 4, 4)) by power iteration.

    Warm-started from the latest aligned observation ``start`` (n, 4), which lies close to
    the accumulated mean, so that a few iterations suffice: the error shrinks by the ratio
    of the two largest eigenvalues per step, about the orientation variance (< 0.01).
    """
    v = start
    for _ in range(iterations):
        v = np.einsum("nij,nj->ni", m, v)
        v /= np.linalg.norm(v, axis=1, keepdims=True)
    return np.asarray(np.where(v[:, 3:4] < 0, -v, v), dtype=np.float64)


_FIELDS = (
    "number",
    "pos",
    "cov",
    "quat",
    "quat_m",
    "class_ll",
    "first_seen",
    "last_seen",
    "n_obs",
    "hits",
    "age",
    "confirmed",
    "unseen",
)


class Anchoring:
    """The anchor set and its update.

    Parameters
    ----------
    params
        Anchoring parameters.
    class_names
        Names of the K classes, indexing the candidates' class evidence.
    class_symmetry
        Symmetry code (K,) per class (see :mod:`tableclear.worldmodel.fusion`).
    """

    def __init__(
        self, params: AnchoringParams, class_names: list[str], class_symmetry: np.ndarray
    ) -> None:
        self.params = params
        self.class_names = list(class_names)
        self.class_symmetry = np.asarray(class_symmetry)
        k = len(class_names)
        self.number = np.zeros(0, dtype=np.int64)
        self.pos = np.zeros((0, 3))
        self.cov = np.zeros((0, 3, 3))
        self.quat = np.zeros((0, 4))
        self.quat_m = np.zeros((0, 4, 4))
        self.class_ll = np.zeros((0, k))
        self.first_seen = np.zeros(0)
        self.last_seen = np.zeros(0)
        self.n_obs = np.zeros(0, dtype=np.int64)
        self.hits = np.zeros(0, dtype=np.int64)
        self.age = np.zeros(0, dtype=np.int64)
        self.confirmed = np.zeros(0, dtype=bool)
        self.unseen = np.zeros(0)
        self._next_number = 1
        self._last_stamp: float | None = None
        window = params.confirm_window
        self._window_mask = (1 << window) - 1
        self._popcount = np.array([bin(i).count("1") for i in range(1 << window)], dtype=np.int64)

    def __len__(self) -> int:
        return int(self.number.shape[0])

    @property
    def class_idx(self) -> np.ndarray:
        """Most likely class (A,) of each anchor."""
        return np.asarray(self.class_ll.argmax(axis=1), dtype=np.int64)

    def _keep(self, mask: np.ndarray) -> None:
        for name in _FIELDS:
            setattr(self, name, getattr(self, name)[mask])

    def update(
        self,
        cands: Candidates,
        stamp: float,
        in_view: Callable[[FloatArray, np.ndarray], np.ndarray],
    ) -> np.ndarray:
        """Match, fuse, confirm, remove and create anchors for one time step.

        Parameters
        ----------
        cands
            This step's fused candidates.
        stamp
            Time of the step, s.
        in_view
            ``in_view(positions, rows)``: mask (n,) of the anchors in rows ``rows`` (n,), at
            ``positions`` (n, 3), that some camera of this step looks at.

        Returns
        -------
        numpy.ndarray
            Anchor number (C,) each candidate ended up in, 0 for candidates not anchored.
        """
        prm = self.params
        dt = 0.0 if self._last_stamp is None else max(stamp - self._last_stamp, 0.0)
        self._last_stamp = stamp
        n_a, n_c = len(self), len(cands)
        cand_cls = cands.class_idx
        rows = cols = np.zeros(0, dtype=np.int64)
        if n_a and n_c:
            cost = prm.similarity.cost(self.pos, self.class_idx, cands.position, cand_cls)
            rows, cols = assign(cost, prm.similarity.gate)
        result = np.zeros(n_c, dtype=np.int64)
        if len(rows):
            self._fuse(rows, cands, cols, stamp, dt)
            result[cols] = self.number[rows]
        matched = np.zeros(n_a, dtype=bool)
        matched[rows] = True

        # k-of-n confirmation over the first n steps of each anchor.
        self.hits = ((self.hits << 1) | matched) & self._window_mask
        self.age += 1
        self.confirmed |= self._popcount[self.hits] >= prm.confirm_hits
        # Removal: time unmatched while some camera looks at the anchor.
        self.unseen[matched] = 0.0
        # Only confirmed anchors can be removed, so only they need the (costlier) view test.
        lost = np.flatnonzero(~matched & self.confirmed)
        if len(lost) and dt > 0:
            self.unseen[lost] += np.where(in_view(self.pos[lost], lost), dt, 0.0)
        expired = ~self.confirmed & (self.age >= prm.confirm_window)
        gone = self.confirmed & (self.unseen > prm.removal_time)
        if (expired | gone).any():
            self._keep(~(expired | gone))

        unmatched = np.ones(n_c, dtype=bool)
        unmatched[cols] = False
        new = np.flatnonzero(unmatched)
        if len(new) and len(self):
            # An unmatched candidate on top of an anchor of its class is a second view of
            # that object which lost the JV assignment, not a new object.
            d = np.sqrt(((cands.position[new][:, None, :] - self.pos[None]) ** 2).sum(axis=2))
            same = cand_cls[new][:, None] == self.class_idx[None, :]
            near = ((d < prm.merge_distance) & same).any(axis=1)
            new = new[~near]
        if len(new):
            result[new] = self._create(cands, new, stamp)
        self._merge_duplicates()
        return result

    def _fuse(
        self, rows: np.ndarray, cands: Candidates, cols: np.ndarray, stamp: float, dt: float
    ) -> None:
        prm = self.params
        p_pred = self.cov[rows] + (prm.process_noise * dt) * np.eye(3)
        gain = np.linalg.solve((p_pred + cands.covariance[cols]).transpose(0, 2, 1), p_pred)
        gain = gain.transpose(0, 2, 1)  # K = P S^-1, with S symmetric
        innov = cands.position[cols] - self.pos[rows]
        self.pos[rows] += np.einsum("aij,aj->ai", gain, innov)
        self.cov[rows] = p_pred - gain @ p_pred
        self.class_ll[rows] += cands.class_loglik[cols]
        q_new = cands.orientation[cols]
        has_q = ~np.isnan(q_new).any(axis=1)
        if has_q.any():
            r, c = rows[has_q], cols[has_q]
            ref = np.where(np.isnan(self.quat[r]), q_new[has_q], self.quat[r])
            # A candidate of a cylinder class is already reduced to its tilt; everything
            # else is reduced under the anchor's class symmetry.
            sym = self.class_symmetry[self.class_idx[r]]
            done = (sym == SYM_CYLINDER) & (self.class_symmetry[cands.class_idx[c]] == SYM_CYLINDER)
            q = align_symmetric(q_new[has_q], ref, np.where(done, SYM_NONE, sym))
            w = cands.orientation_weight[c]
            self.quat_m[r] = prm.orientation_memory * self.quat_m[r] + w[:, None, None] * (
                q[:, :, None] * q[:, None, :]
            )
            self.quat[r] = _dominant_eigenvector(self.quat_m[r], q)
        self.last_seen[rows] = stamp
        self.n_obs[rows] += cands.n_views[cols]

    def _create(self, cands: Candidates, idx: np.ndarray, stamp: float) -> np.ndarray:
        n = len(idx)
        numbers = np.arange(self._next_number, self._next_number + n, dtype=np.int64)
        self._next_number += n
        q = cands.orientation[idx]
        has_q = ~np.isnan(q).any(axis=1)
        w = np.where(has_q, cands.orientation_weight[idx], 0.0)
        q0 = np.where(has_q[:, None], q, 0.0)
        single = self.params.confirm_hits <= 1
        new = {
            "number": numbers,
            "pos": cands.position[idx],
            "cov": cands.covariance[idx],
            "quat": np.where(has_q[:, None], q, np.nan),
            "quat_m": w[:, None, None] * (q0[:, :, None] * q0[:, None, :]),
            "class_ll": cands.class_loglik[idx],
            "first_seen": np.full(n, stamp),
            "last_seen": np.full(n, stamp),
            "n_obs": cands.n_views[idx].astype(np.int64),
            "hits": np.ones(n, dtype=np.int64),
            "age": np.ones(n, dtype=np.int64),
            "confirmed": np.full(n, single),
            "unseen": np.zeros(n),
        }
        for name in _FIELDS:
            setattr(self, name, np.concatenate([getattr(self, name), new[name]]))
        return numbers

    def _merge_duplicates(self) -> None:
        conf = np.flatnonzero(self.confirmed)
        if len(conf) < 2:
            return
        p = self.pos[conf]
        d = np.sqrt(((p[:, None, :] - p[None]) ** 2).sum(axis=2))
        cls = self.class_idx[conf]
        close = (d < self.params.merge_distance) & (cls[:, None] == cls[None, :])
        np.fill_diagonal(close, False)
        if not close.any():
            return
        drop = np.zeros(len(self), dtype=bool)
        for i, j in zip(*np.nonzero(np.triu(close)), strict=True):
            keep, gone = (
                (conf[i], conf[j])
                if self.number[conf[i]] < self.number[conf[j]]
                else (conf[j], conf[i])
            )
            if drop[keep] or drop[gone]:
                continue
            # Information fusion of the two position estimates; evidence and counts add up.
            info = np.linalg.inv(self.cov[keep]) + np.linalg.inv(self.cov[gone])
            cov = np.linalg.inv(info)
            self.pos[keep] = cov @ (
                np.linalg.solve(self.cov[keep], self.pos[keep])
                + np.linalg.solve(self.cov[gone], self.pos[gone])
            )
            self.cov[keep] = cov
            self.class_ll[keep] += self.class_ll[gone]
            self.n_obs[keep] += self.n_obs[gone]
            self.first_seen[keep] = min(self.first_seen[keep], self.first_seen[gone])
            self.last_seen[keep] = max(self.last_seen[keep], self.last_seen[gone])
            drop[gone] = True
        self._keep(~drop)

    def snapshot(self, confirmed_only: bool = True) -> list[Anchor]:
        """The anchors as :class:`Anchor` records, oldest first."""
        out = []
        ll = (
            self.class_ll - self.class_ll.max(axis=1, keepdims=True) if len(self) else self.class_ll
        )
        prob = np.exp(ll)
        prob /= np.maximum(prob.sum(axis=1, keepdims=True), 1e-300)
        for a in range(len(self)):
            if confirmed_only and not self.confirmed[a]:
                continue
            q = self.quat[a]
            out.append(
                Anchor(
                    id=f"anchor-{self.number[a]}",
                    class_name=self.class_names[int(self.class_ll[a].argmax())],
                    class_probabilities={
                        n: float(p) for n, p in zip(self.class_names, prob[a], strict=True)
                    },
                    position=self.pos[a].copy(),
                    covariance=self.cov[a].copy(),
                    orientation=None if np.isnan(q).any() else q.copy(),
                    first_seen=float(self.first_seen[a]),
                    last_seen=float(self.last_seen[a]),
                    n_observations=int(self.n_obs[a]),
                    confirmed=bool(self.confirmed[a]),
                )
            )
        return out

"""Evaluation of a world model against ground truth.

- Final anchors vs the true objects: a JV matching on 3-D distance with a gate; unmatched
  true objects are *misses*; unmatched anchors within ``duplicate_radius`` of a matched true
  object are *duplicates*, other unmatched anchors *false anchors*. Position RMSE and class
  accuracy are over the matched pairs.
- Tracking over time: CLEAR-MOT accuracy (MOTA) and the identity F1 score (IDF1) with
  ``motmetrics`` (Bernardin & Stiefelhagen 2008; Ristani et al. 2016), per time step, with
  the confirmed anchors as hypotheses.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from tableclear.geometry import FloatArray
from tableclear.scene.schema import Scene
from tableclear.worldmodel.anchoring import Anchor
from tableclear.worldmodel.association import assign

if TYPE_CHECKING:
    import motmetrics as mm


def _mm() -> Any:
    # motmetrics pulls in pandas and scipy.io (about 0.9 s): import it only when scoring.
    import motmetrics

    return motmetrics


MATCH_GATE = 0.10
"""Largest distance (m) at which an anchor counts as the estimate of a true object."""
DUPLICATE_RADIUS = 0.15
"""An unmatched anchor this close (m) to a matched true object is a duplicate of it."""


@dataclass(frozen=True)
class FinalMatch:
    """Final anchors matched to the true objects of a scene."""

    pairs: list[tuple[int, int]]
    """(true object index, anchor index) pairs."""
    errors: FloatArray
    """3-D position error (m) of each pair."""
    class_correct: np.ndarray
    """Whether each pair's anchor has the true class."""
    misses: int
    duplicates: int
    false_anchors: int

    @property
    def rmse(self) -> float:
        """3-D position RMSE (m) of the pairs; NaN without any."""
        return float(np.sqrt(np.mean(self.errors**2))) if len(self.errors) else float("nan")

    @property
    def class_accuracy(self) -> float:
        """Fraction of pairs whose anchor has the true class; NaN without any."""
        return float(self.class_correct.mean()) if len(self.class_correct) else float("nan")

    @property
    def exact(self) -> bool:
        """Every object anchored exactly once and nothing else anchored."""
        return self.misses == 0 and self.duplicates == 0 and self.false_anchors == 0


def _positions(anchors: Sequence[Anchor]) -> FloatArray:
    return np.array([a.position for a in anchors], dtype=np.float64).reshape(-1, 3)


def _distances(p_true: FloatArray, p_est: FloatArray) -> FloatArray:
    return np.asarray(
        np.sqrt(((p_true[:, None, :] - p_est[None, :, :]) ** 2).sum(axis=2)), dtype=np.float64
    )


def match_final(anchors: Sequence[Anchor], truth: Scene, gate: float = MATCH_GATE) -> FinalMatch:
    """Match anchors to the true objects by JV on 3-D distance within ``gate``."""
    p_true = np.array([o.position for o in truth.objects], dtype=np.float64).reshape(-1, 3)
    p_est = _positions(anchors)
    dist = _distances(p_true, p_est)
    rows, cols = assign(np.where(dist <= gate, dist, np.inf), gate)
    unmatched = np.setdiff1d(np.arange(len(anchors)), cols)
    dup = 0
    if len(unmatched) and len(rows):
        near = dist[rows][:, unmatched].min(axis=0) <= DUPLICATE_RADIUS
        dup = int(near.sum())
    return FinalMatch(
        pairs=[(int(r), int(c)) for r, c in zip(rows, cols, strict=True)],
        errors=dist[rows, cols],
        class_correct=np.array(
            [
                anchors[c].class_name == truth.objects[r].class_name
                for r, c in zip(rows, cols, strict=True)
            ],
            dtype=bool,
        ),
        misses=len(truth.objects) - len(rows),
        duplicates=dup,
        false_anchors=len(unmatched) - dup,
    )


class TrackingAccumulator:
    """MOT events of one run, one :meth:`add` per time step."""

    def __init__(self, truth: Scene, gate: float = MATCH_GATE) -> None:
        self._acc = _mm().MOTAccumulator(auto_id=True)
        # motmetrics 1.4 stores ids as floats: number the objects, and use anchor numbers.
        self._ids = list(range(1, len(truth.objects) + 1))
        self._p_true = np.array([o.position for o in truth.objects], dtype=np.float64).reshape(
            -1, 3
        )
        self._gate = gate

    def add(self, anchors: Sequence[Anchor]) -> None:
        """Record one time step's confirmed anchors as hypotheses."""
        dist = _distances(self._p_true, _positions(anchors))
        # motmetrics treats NaN as "cannot match"; its own distance helpers need numpy < 2.
        dist = np.where(dist <= self._gate, dist, np.nan)
        hyp = [int(a.id.rsplit("-", 1)[-1]) for a in anchors]
        self._acc.update(self._ids, hyp, dist)

    @property
    def accumulator(self) -> mm.MOTAccumulator:
        """The underlying motmetrics accumulator."""
        return self._acc


def mot_summary(accumulators: Sequence[TrackingAccumulator]) -> dict[str, float]:
    """MOTA, IDF1 and identity switches pooled over runs (motmetrics' "overall")."""
    mh = _mm().metrics.create()
    summary = mh.compute_many(
        [a.accumulator for a in accumulators],
        metrics=["mota", "idf1", "num_switches", "num_false_positives", "num_misses"],
        names=[str(i) for i in range(len(accumulators))],
        generate_overall=True,
    )
    overall = summary.loc["OVERALL"]
    return {k: float(overall[k]) for k in summary.columns}

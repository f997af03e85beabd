"""Data association by the Jonker-Volgenant algorithm on a distance-and-class cost.

The paper (Sec. 4.1) associates detections across cameras, and candidates to anchors, with
the Jonker-Volgenant algorithm (Crouse, "On implementing 2D rectangular assignment
algorithms", IEEE TAES 52(4), 2016) and a similarity of Euclidean distance and class.
``scipy.optimize.linear_sum_assignment`` implements Crouse's JV variant.

Cost of pairing i and j: ``||p_i - p_j|| + class_penalty * [class_i != class_j]`` (metres).
Pairs whose distance or cost exceed the gate are never paired. Among the admissible pairs,
the chosen pairing maximises the total saving ``sum(gate - cost)``: a pair is worth making
only if it is cheaper than leaving both unpaired.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from tableclear.geometry import FloatArray

IntArray = np.ndarray


@dataclass(frozen=True)
class Similarity:
    """The association cost and its gate.

    Parameters
    ----------
    gate
        Largest distance (m), and largest total cost, of a pair that may be associated.
    class_penalty
        Cost (m) added when the two classes differ.
    """

    gate: float = 0.12
    class_penalty: float = 0.06

    def cost(
        self, p_a: FloatArray, class_a: IntArray, p_b: FloatArray, class_b: IntArray
    ) -> FloatArray:
        """Cost matrix (n_a, n_b); ``inf`` where the distance is beyond the gate."""
        dist = np.sqrt(((p_a[:, None, :] - p_b[None, :, :]) ** 2).sum(axis=2))
        cost = dist + self.class_penalty * (class_a[:, None] != class_b[None, :])
        return np.where((dist <= self.gate) & (cost <= self.gate), cost, np.inf)


def assign(cost: FloatArray, gate: float) -> tuple[IntArray, IntArray]:
    """Rows and columns paired by JV, maximising ``sum(gate - cost)`` over admissible pairs.

    Entries that are ``inf`` or ``> gate`` are inadmissible. Returns index arrays
    ``(rows, cols)`` of the pairs, sorted by row.
    """
    if cost.size == 0:
        empty = np.zeros(0, dtype=np.int64)
        return empty, empty
    # Clipping the saving at zero makes an inadmissible pair worth exactly as much as no
    # pair, so a full rectangular assignment on it is an optimal partial matching.
    saving = np.where(np.isfinite(cost) & (cost <= gate), gate - cost, 0.0)
    # Imported here: scipy.optimize takes about 1 s to import, which every CLI
    # command would otherwise pay at start-up.
    from scipy.optimize import linear_sum_assignment

    rows, cols = linear_sum_assignment(saving, maximize=True)
    keep = saving[rows, cols] > 0.0
    return rows[keep].astype(np.int64), cols[keep].astype(np.int64)


@dataclass(frozen=True)
class Clusters:
    """Detections grouped across cameras: ``members[c, m]`` is the index (into the stacked
    detections of the time step) of cluster c's detection from camera m, or -1."""

    members: IntArray

    def __len__(self) -> int:
        return int(self.members.shape[0])


def associate_cameras(
    p_world: FloatArray,
    class_idx: IntArray,
    weights: FloatArray,
    camera_of: IntArray,
    n_cameras: int,
    similarity: Similarity,
) -> Clusters:
    """Group one time step's detections from several cameras into per-object clusters.

    Scheme for M cameras: sequential association into growing clusters. The first camera's
    detections seed the clusters; each further camera's detections are assigned by JV to
    the clusters so far, against each cluster's weighted mean position and the class of its
    heaviest member; unassigned detections seed new clusters. A cluster holds at most one
    detection per camera. For two cameras this is exactly one pairwise JV assignment.

    Parameters
    ----------
    p_world
        Detected positions (n, 3) in the world frame.
    class_idx
        Class index (n,) of each detection.
    weights
        Positive weight (n,) of each detection for the cluster means (e.g. inverse variance).
    camera_of
        Camera index (n,) of each detection, in ``range(n_cameras)``.
    """
    members = np.full((0, n_cameras), -1, dtype=np.int64)
    sum_wp = np.zeros((0, 3))
    sum_w = np.zeros(0)
    best_w = np.zeros(0)
    best_cls = np.zeros(0, dtype=np.int64)
    for m in range(n_cameras):
        det = np.flatnonzero(camera_of == m)
        if len(det) == 0:
            continue
        rows = cols = np.zeros(0, dtype=np.int64)
        if len(members):
            mean = sum_wp / sum_w[:, None]
            cost = similarity.cost(mean, best_cls, p_world[det], class_idx[det])
            rows, cols = assign(cost, similarity.gate)
        if len(rows):
            d = det[cols]
            members[rows, m] = d
            w = weights[d]
            sum_wp[rows] += w[:, None] * p_world[d]
            sum_w[rows] += w
            heavier = w > best_w[rows]
            best_cls[rows[heavier]] = class_idx[d[heavier]]
            best_w[rows[heavier]] = w[heavier]
        fresh = np.ones(len(det), dtype=bool)
        fresh[cols] = False
        if fresh.any():
            d = det[fresh]
            block = np.full((len(d), n_cameras), -1, dtype=np.int64)
            block[:, m] = d
            members = np.vstack([members, block])
            w = weights[d]
            sum_wp = np.vstack([sum_wp, w[:, None] * p_world[d]])
            sum_w = np.concatenate([sum_w, w])
            best_w = np.concatenate([best_w, w])
            best_cls = np.concatenate([best_cls, class_idx[d]])
    return Clusters(members)

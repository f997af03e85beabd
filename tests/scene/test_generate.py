"""The scene generator's dense clutter mode."""

from __future__ import annotations

import numpy as np
import pytest

from tableclear import UserInputError, check_scene, random_scene
from tableclear.scene.generate import DENSE_MAX_GAP, OBJECT_CLEARANCE
from tableclear.scene.library import default_library
from tableclear.scene.validate import object_footprint


def _gaps(scene_seed: int, n: int, clutter: str) -> list[float]:
    lib = default_library()
    scene = random_scene(scene_seed, n, clutter=clutter)  # type: ignore[arg-type]
    check_scene(scene, "<generated>")
    fps = [object_footprint(o, lib) for o in scene.objects]
    return [min(fps[i].distance(f) for j, f in enumerate(fps) if j != i) for i in range(n)]


@pytest.mark.parametrize("seed", range(6))
def test_dense_scenes_pack_objects_close_but_never_closer_than_the_clearance(seed: int) -> None:
    n = 10 + seed % 6  # 10 .. 15 objects
    gaps = _gaps(seed, n, "dense")
    assert len(gaps) == n
    assert min(gaps) >= OBJECT_CLEARANCE - 1e-9
    # Most objects stand against a neighbour (new clusters start now and then).
    assert np.median(gaps) <= DENSE_MAX_GAP + 0.005


def test_dense_is_denser_than_sparse_and_repeats_classes() -> None:
    dense = np.concatenate([_gaps(s, 12, "dense") for s in range(4)])
    sparse = np.concatenate([_gaps(s, 12, "sparse") for s in range(4)])
    assert np.median(dense) < 0.6 * np.median(sparse)
    scene = random_scene(0, 12, clutter="dense")
    classes = [o.class_name for o in scene.objects]
    assert max(classes.count(c) for c in set(classes)) >= 2


def test_dense_is_deterministic_and_rejects_unknown_modes() -> None:
    assert random_scene(5, 12, clutter="dense") == random_scene(5, 12, clutter="dense")
    assert random_scene(5, 12, clutter="dense") != random_scene(6, 12, clutter="dense")
    with pytest.raises(UserInputError, match="--clutter"):
        random_scene(0, 5, clutter="thick")  # type: ignore[arg-type]

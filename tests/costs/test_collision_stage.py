"""The collision stage's reductions against brute force, and the uncertainty margins."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from tableclear import load_scene, random_scene
from tableclear.costs.collisions import (
    UNCERTAINTY_SIGMAS,
    object_margins,
    pareto_reduce,
    settle_unreachable,
)
from tableclear.costs.problem import compute_costs
from tableclear.reachability.cache import NpzCache


@settings(max_examples=300, deadline=None)
@given(st.integers(0, 2**32 - 1))
def test_pareto_reduce_keeps_exactly_the_undominated_rows(seed: int) -> None:
    rng = np.random.default_rng(seed)
    n, m = int(rng.integers(1, 25)), int(rng.integers(1, 5))
    key = np.sort(rng.integers(0, 4, n))
    time = rng.integers(0, 4, n).astype(float)  # ties on purpose
    order = np.lexsort((time, key))
    key, time = key[order], time[order]
    hits = rng.random((n, m)) < 0.4
    kept = set(pareto_reduce(key, time, hits).tolist())
    for i in range(n):
        # Dominated: an earlier row of the same key (no slower) with a subset of the blockers.
        dominated = any(
            key[j] == key[i] and time[j] <= time[i] and not (hits[j] & ~hits[i]).any()
            for j in range(i)
        )
        assert (i in kept) == (not dominated), (i, key, time, hits)


@settings(max_examples=300, deadline=None)
@given(st.integers(0, 2**32 - 1))
def test_settle_unreachable_is_the_fixed_point(seed: int) -> None:
    rng = np.random.default_rng(seed)
    n_obj, n = int(rng.integers(1, 6)), int(rng.integers(0, 15))
    obj = rng.integers(0, n_obj, n)
    hits = rng.random((n, n_obj)) < 0.3
    hits[np.arange(n), obj] = False
    alive = settle_unreachable(obj, hits, n_obj)
    # Plain fixed point: drop rows that need an object with no live row, until stable.
    ref = np.ones(n, dtype=bool)
    changed = True
    while changed:
        changed = False
        for i in range(n):
            if ref[i] and any(hits[i, b] and not (ref & (obj == b)).any() for b in range(n_obj)):
                ref[i] = False
                changed = True
    assert (alive == ref).all()


def test_position_uncertainty_grows_the_objects_and_adds_blockers(tmp_path: object) -> None:
    scene = random_scene(2, 10, clutter="dense")
    assert all(o.position_sigma is None for o in scene.objects)
    assert (object_margins(scene, 0.01) == 0.01).all()
    unsure = scene.model_copy(
        update={"objects": [o.model_copy(update={"position_sigma": 0.01}) for o in scene.objects]}
    )
    assert np.allclose(object_margins(unsure, 0.01), 0.01 + UNCERTAINTY_SIGMAS * 0.01)
    cache = NpzCache(enabled=False)
    sure_costs = compute_costs(scene, cache=cache)
    unsure_costs = compute_costs(unsure, cache=cache)
    bigger = compute_costs(scene, cache=cache, margin=0.04)
    # Growing by 3 sigma is growing the margin by 3 cm: the same blockers.
    assert unsure_costs.action_blockers == bigger.action_blockers
    n_sure = sum(len(b) for b in sure_costs.action_blockers)
    assert sum(len(b) for b in unsure_costs.action_blockers) > n_sure


def test_world_model_scenes_carry_the_uncertainty_and_old_files_read_unchanged(
    tmp_path: object,
) -> None:
    from pathlib import Path

    d = Path(str(tmp_path))
    scene = random_scene(0)
    scene.save(d / "old.yaml")
    assert "position_sigma" not in (d / "old.yaml").read_text()
    assert load_scene(str(d / "old.yaml")) == scene
    sure = scene.objects[0].model_copy(update={"position_sigma": 0.004})
    scene2 = scene.model_copy(update={"objects": [sure, *scene.objects[1:]]})
    scene2.save(d / "new.yaml")
    assert load_scene(str(d / "new.yaml")).objects[0].position_sigma == 0.004

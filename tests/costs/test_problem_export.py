"""The tableclear-problem/1 export and the CLI commands."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from tableclear.costs.problem import compute_costs, problem_dict, write_problem
from tableclear.scene import random_scene

# Each test computes reachability afresh rather than reading an earlier test's cache.
pytestmark = pytest.mark.usefixtures("private_cache")


def test_problem_fields_and_shapes(tmp_path: Path) -> None:
    costs = compute_costs(random_scene(0))
    path = write_problem(costs, tmp_path / "p.json")
    p = json.loads(path.read_text())
    assert p["format"] == "tableclear-problem/1"
    n, k = p["num_objects"], p["num_bases"]
    assert n == 5 and k == len(p["bases"]) == len(p["start_nav"]) == len(p["nav"])
    assert all(len(r) == k for r in p["nav"])
    assert p["end_nav"] is None
    # Several grasps may share an (object, base) only when none dominates another: no
    # faster grasp there has a subset of its blockers.
    by_pair: dict[tuple[int, int], list[dict[str, Any]]] = {}
    for a in p["actions"]:
        by_pair.setdefault((a["object"], a["base"]), []).append(a)
    for acts in by_pair.values():
        for x in acts:
            for y in acts:
                if x is not y:
                    bx, by = set(x.get("blockers", [])), set(y.get("blockers", []))
                    assert not (y["cost"] <= x["cost"] and by <= bx), (x, y)
    assert {a["object"] for a in p["actions"]} == set(range(n))
    for a in p["actions"]:
        assert 0 <= a["base"] < k and a["cost"] > 0
        assert len(a["q"]) == len(a["q_pregrasp"]) == len(a["q_lift"]) == 6
        assert all(0 <= b < n and b != a["object"] for b in a.get("blockers", []))
    assert any(a.get("blockers") for a in p["actions"]), "objects stand in each other's way"
    assert p["collisions"]["objects"] and p["collisions"]["margin"] == 0.01
    blind = problem_dict(compute_costs(random_scene(0), object_collisions=False))
    pairs = {(a["object"], a["base"]) for a in blind["actions"]}
    assert len(pairs) == len(blind["actions"]), "blind: one action per (object, base)"
    assert not any("blockers" in a for a in blind["actions"]) and not blind["collisions"]["objects"]
    assert len(p["robot"]["mount"]) == 7 and len(p["robot"]["tcp"]) == 7
    assert [o["index"] for o in p["objects"]] == list(range(n))
    assert set(np.unique([a["base"] for a in p["actions"]])) == set(range(k)), "every base used"


def test_same_base_serves_several_objects() -> None:
    """The world grid lets one base pose serve several objects (what the sequencer exploits)."""
    p = problem_dict(compute_costs(random_scene(0)))
    per_base: dict[int, set[int]] = {}
    for a in p["actions"]:
        per_base.setdefault(a["base"], set()).add(a["object"])
    assert max(len(s) for s in per_base.values()) >= 2


def _cli(*args: str, env_dir: Path) -> subprocess.CompletedProcess[str]:
    code = "from tableclear.cli import main; main()"
    return subprocess.run(
        [sys.executable, "-c", code, *args],
        capture_output=True,
        text=True,
        env={"TABLECLEAR_CACHE_DIR": str(env_dir), "PATH": "/usr/bin:/bin", "COLUMNS": "120"},
        check=False,
    )


def test_cli_costs_problem_and_bad_options(tmp_path: Path) -> None:
    scene = tmp_path / "s.yaml"
    random_scene(0).save(scene)
    r = _cli("costs", str(scene), "--plot", str(tmp_path / "c.png"), env_dir=tmp_path / "c")
    assert r.returncode == 0, r.stderr
    assert "mug-1" in r.stdout and (tmp_path / "c.png").stat().st_size > 10_000
    r = _cli(
        "problem",
        str(scene),
        "-o",
        str(tmp_path / "p.json"),
        "--lambda",
        "0.3",
        env_dir=tmp_path / "c",
    )
    assert r.returncode == 0, r.stderr
    assert json.loads((tmp_path / "p.json").read_text())["grid"]["lambda"] == 0.3
    r = _cli("costs", str(scene), "--phi", "7", env_dir=tmp_path / "c")
    assert r.returncode == 2 and "--phi" in r.stderr and "Traceback" not in r.stderr
    r = _cli("costs", str(scene), "--lambda", "0", env_dir=tmp_path / "c")
    assert r.returncode == 2 and "--lambda" in r.stderr
    r = _cli("costs", str(scene), "--margin", "0.02", env_dir=tmp_path / "c")
    assert r.returncode == 0 and "have blockers" in r.stdout and "grown by 2 cm" in r.stdout
    for bad in ("-0.01", "nan", "5"):
        r = _cli("plan", str(scene), "--margin", bad, env_dir=tmp_path / "c")
        assert r.returncode == 2 and "--margin" in r.stderr and "Traceback" not in r.stderr
    r = _cli("problem", str(scene), "-o", str(tmp_path / "b.json"), "--geometry-blind",
             env_dir=tmp_path / "c")  # fmt: skip
    assert r.returncode == 0, r.stderr
    blind = json.loads((tmp_path / "b.json").read_text())
    assert not blind["collisions"]["objects"] and not any("blockers" in a for a in blind["actions"])


def test_streamed_file_equals_the_problem_dict(tmp_path: Path) -> None:
    costs = compute_costs(random_scene(2), lam=0.3)
    p = json.loads(write_problem(costs, tmp_path / "p.json").read_text())
    assert p == json.loads(json.dumps(problem_dict(costs)))

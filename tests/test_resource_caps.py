"""Resource estimates before work (issue 17): each absurd size is refused up front, fast,
with what it would need and what to change."""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path

import pytest
import yaml
from shapely.geometry import Polygon

from tableclear.cli import _app
from tableclear.costs.problem import compute_costs
from tableclear.errors import UserInputError
from tableclear.planning import Problem
from tableclear.planning.synthetic import table_problem
from tableclear.reachability.candidates import grid_budget_problem
from tableclear.robot.model import default_robot
from tableclear.scene import random_scene, validate
from tableclear.scene.schema import parse_scene
from tableclear.scene.schema import read_scene as parse_scene_file


def run_main(monkeypatch: pytest.MonkeyPatch, *args: str) -> int:
    monkeypatch.setattr(sys, "argv", ["tableclear", *args])
    try:
        _app.main()
    except SystemExit as exc:
        return int(exc.code or 0)
    return 0


def test_a_fine_grid_is_refused_before_it_is_built() -> None:
    scene = random_scene(0, 3)
    t0 = time.perf_counter()
    with pytest.raises(UserInputError) as info:
        compute_costs(scene, lam=0.001)
    assert time.perf_counter() - t0 < 5
    msg = str(info.value)
    assert "λ = 0.001 m and φ = 45° give about" in msg
    assert "GB" in msg and "use --lambda 0.0" in msg and "TABLECLEAR_MAX_GRID_POSES" in msg


def test_the_grid_budget_passes_the_grids_in_use(monkeypatch: pytest.MonkeyPatch) -> None:
    rob = default_robot()
    # the default, the fine-grid benchmark (docs/solver.md) and the paper's ablation
    for lam, phi_deg, n in [(0.25, 45, 12), (0.05, 22.5, 5), (0.1, 45, 12)]:
        assert grid_budget_problem(rob, lam, phi_deg * 3.141592653589793 / 180, n) is None
    monkeypatch.setenv("TABLECLEAR_MAX_GRID_POSES", "10")
    assert grid_budget_problem(rob, 0.25, 0.7853981633974483, 1) is not None
    monkeypatch.setenv("TABLECLEAR_MAX_GRID_POSES", "x")
    with pytest.raises(UserInputError, match="TABLECLEAR_MAX_GRID_POSES='x'"):
        grid_budget_problem(rob, 0.25, 0.7853981633974483, 1)


def test_1000_identical_objects_are_checked_fast_with_a_short_report(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    data = random_scene(0, 1).to_dict()
    data["objects"] = [dict(data["objects"][0], id=f"o{i}") for i in range(1000)]
    p = tmp_path / "many.yaml"
    p.write_text(yaml.safe_dump(data))
    t0 = time.perf_counter()
    assert run_main(monkeypatch, "scene", "check", str(p)) == 2
    assert time.perf_counter() - t0 < 20  # was 112 s
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == _app.MAX_ERROR_LINES + 1  # was 499,500 lines
    assert err[-1].startswith("error: ... and ") and err[-1].endswith(" more problems")
    # at most MAX_OVERLAPS_REPORTED per object, the last saying how many more; the scan
    # stops after MAX_OVERLAPPING_REPORTED objects and says so
    with pytest.raises(UserInputError) as info:
        from tableclear.scene.validate import check_scene

        check_scene(parse_scene(data, "m"), "m")
    msgs = info.value.messages
    n = validate.MAX_OVERLAPPING_REPORTED
    assert len(msgs) <= validate.MAX_OVERLAPS_REPORTED * n + 1
    assert f"object 'o{n}' overlaps objects[2] ('o2') (and {n - 3} more objects)" in msgs[-2]
    assert f"stopped checking for overlaps after {n} overlapping objects" in msgs[-1]


def test_overlap_check_refuses_past_its_pair_budget_before_the_work() -> None:
    # 400 needles crossing one spot: every pair of bounding boxes meets (79,800 pairs).
    needles = [Polygon([(-1, -1e-4), (1, -1e-4), (1, 1e-4), (-1, 1e-4)]) for _ in range(400)]
    with pytest.raises(UserInputError, match="too close together to check for overlaps"):
        validate.overlapping_pairs(needles, max_pairs=10_000)
    found = validate.overlapping_pairs(needles, max_reported=5)
    assert found.stopped and [i for i, _, _ in found] == [1, 2, 3, 4, 5]
    assert found[-1] == (5, [0, 1, 2], 2)


def test_overlaps_are_still_all_found_when_spread_out() -> None:
    data = random_scene(3, 8).to_dict()
    data["objects"].append(dict(data["objects"][2], id="copy-of-2"))
    data["objects"].append(dict(data["objects"][5], id="copy-of-5"))
    from tableclear.scene.validate import scene_problems

    msgs = [m for m in scene_problems(parse_scene(data, "s"), "s") if "overlaps" in m]
    assert any("'copy-of-2' overlaps objects[2]" in m for m in msgs)
    assert any("'copy-of-5' overlaps objects[5]" in m for m in msgs)


def test_num_objects_beyond_the_actions_is_refused_without_looping(tmp_path: Path) -> None:
    d = table_problem(2, 6, 40).to_json()
    d["num_objects"] = 10**30
    p = tmp_path / "p.json"
    p.write_text(json.dumps(d))
    t0 = time.perf_counter()
    with pytest.raises(UserInputError, match=r"but there are only .* actions"):
        Problem.load(p)
    assert time.perf_counter() - t0 < 2


def test_a_huge_scene_is_refused_before_it_is_parsed(tmp_path: Path) -> None:
    """388,361 objects (44 MB) hung for minutes in the YAML parser; 20,000 are enough here."""
    obj = "- id: o{i}\n  class: 003_cracker_box\n  position: [0.1, 0.2, 0.75]\n"
    p = tmp_path / "huge.yaml"
    p.write_text(
        "format: tableclear-scene/1\nobjects:\n" + "".join(obj.format(i=i) for i in range(20_000))
    )
    t0 = time.perf_counter()
    with pytest.raises(
        UserInputError, match=r"about 20,000 objects .* more than the cap of 10,000"
    ):
        parse_scene_file(p)
    assert time.perf_counter() - t0 < 2

"""``tableclear demo``: the files exist and are what they claim; the report adds up."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest
from PIL import Image


@pytest.fixture(scope="module")
def demo(tmp_path_factory: pytest.TempPathFactory) -> tuple[subprocess.CompletedProcess[str], Path]:
    out = tmp_path_factory.mktemp("demo") / "out"
    proc = subprocess.run(
        [
            sys.executable,
            "-c",
            "from tableclear.cli import main; main()",
            "demo",
            "--out",
            str(out),
        ],
        capture_output=True,
        text=True,
        timeout=300,
        env=None,
    )
    return proc, out


def test_demo_prints_every_stage(demo: tuple[subprocess.CompletedProcess[str], Path]) -> None:
    proc, _ = demo
    assert proc.returncode == 0, proc.stderr
    for stage in ("1. world model", "2. costs", "3. plan", "4. execution", "planned against"):
        assert stage in proc.stdout
    assert "wrist-camera views:" in proc.stdout and "wrist view of" in proc.stdout


def test_demo_writes_valid_png_and_gif(demo: tuple[subprocess.CompletedProcess[str], Path]) -> None:
    _, out = demo
    for name in ("scene.png", "plan.png"):
        data = (out / name).read_bytes()
        assert data[:8] == b"\x89PNG\r\n\x1a\n"
        with Image.open(out / name) as im:
            im.verify()
    gif = out / "execution.gif"
    assert gif.read_bytes()[:6] in (b"GIF89a", b"GIF87a")
    assert gif.stat().st_size < 2 * 1024 * 1024
    with Image.open(gif) as im:
        n_frames = int(getattr(im, "n_frames", 1))
        assert im.format == "GIF" and n_frames >= 12
        im.seek(n_frames - 1)  # every frame decodes


def test_report_numbers_are_consistent(demo: tuple[subprocess.CompletedProcess[str], Path]) -> None:
    _, out = demo
    rep: dict[str, Any] = json.loads((out / "report.json").read_text())
    assert rep["format"] == "tableclear-demo-report/1"
    ex = rep["execution"]
    anchors = [a["id"] for a in rep["world_model"]["anchors"]]
    planned_ids = [s["object_id"] for s in rep["plan"]["steps"]]
    # Every planned object is dealt with once; each grasped one exactly once.
    assert sorted(s["object_id"] for s in ex["steps"]) == sorted(planned_ids)
    assert len(set(ex["grasped"])) == len(ex["grasped"])
    assert set(ex["grasped"]) | set(ex["left_on_table"]) == set(planned_ids) <= set(anchors)
    assert sum(a["success"] for a in ex["attempts"]) == len(ex["grasped"])
    for s in ex["steps"]:
        assert (s["outcome"] == "grasped") == (s["object_id"] in ex["grasped"])
    assert rep["plan"]["cost"] == pytest.approx(ex["planned_cost"])
    # Executed times: within the simulated speed deviations of the modelled ones.
    rel = ex["max_relative_deviation"]
    for d in ex["drives"]:
        assert abs(d["executed"] - d["planned"]) <= rel * d["planned"] + 1e-6
    for a in ex["attempts"]:
        assert abs(a["executed"] - a["expected"]) <= rel * a["expected"] + 1e-6
    looks = sum(s["look_time"] for s in ex["steps"])
    # Every view costs one look time; the report's view counts are the steps'.
    look_time = ex["params"]["look_time"]
    assert looks == pytest.approx(look_time * sum(s["views"] for s in ex["steps"]))
    assert (
        rep["views"]["per_object"]
        == ex["views"]
        == {s["object_id"]: s["views"] for s in ex["steps"]}
    )
    assert (
        rep["views"]["count"]
        == sum(ex["views"].values())
        >= len(ex["steps"]) - len(ex["left_on_table"])
    )
    for s in ex["steps"]:
        assert len(s["view_log"]) == s["views"]
    trips = ex.get("dropoffs", [])
    total = sum(d["executed"] for d in ex["drives"]) + sum(a["executed"] for a in ex["attempts"])
    total += sum(d["executed"] + d["unload"] for d in trips)
    assert ex["total_time"] == pytest.approx(total + looks, abs=1e-6)
    assert abs(ex["total_time"] - ex["modelled_time"]) <= rel * ex["modelled_time"] + 1e-6
    # Without replans or failures the modelled time is the plan's plus the wrist looks.
    if not ex["replans"] and all(a["success"] for a in ex["attempts"]):
        picks = sum(a["expected"] for a in ex["attempts"])
        navs = sum(d["planned"] for d in ex["drives"])
        navs += sum(d["planned"] + d["unload"] for d in trips)
        assert navs + picks == pytest.approx(ex["planned_cost"], abs=0.5)


def test_demo_rejects_bad_options(tmp_path: Path) -> None:
    run = [sys.executable, "-c", "from tableclear.cli import main; main()", "demo"]
    bad = [["--grasp-failure-prob", "2"], ["--frames", "0"], ["--frames", "1"]]
    for args, word in zip(bad, ("grasp-failure-prob", "--frames", "more --frames"), strict=True):
        proc = subprocess.run(
            [*run, *args, "--out", str(tmp_path)], capture_output=True, text=True, timeout=120
        )
        assert proc.returncode == 2 and word in proc.stderr, (args, proc.stderr)
        assert "Traceback" not in proc.stderr
    assert not (tmp_path / "report.json").exists()


def test_demo_runs_on_a_scene_file(tmp_path: Path) -> None:
    run = [sys.executable, "-c", "from tableclear.cli import main; main()"]
    scene = tmp_path / "s.yaml"
    assert (
        subprocess.run(
            [*run, "scene", "random", "--objects", "3", "--seed", "7", "-o", str(scene)],
            capture_output=True,
            timeout=120,
        ).returncode
        == 0
    )
    out = tmp_path / "out"
    proc = subprocess.run(
        [*run, "demo", "--scene", str(scene), "--seed", "3", "--out", str(out)],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert proc.returncode == 0, proc.stderr
    rep = json.loads((out / "report.json").read_text())
    assert rep["ground_truth"]["source"] == str(scene) and rep["seed"] == 3
    assert len(rep["ground_truth"]["objects"]) == 3


def test_a_bumped_object_forces_a_replan(tmp_path: Path) -> None:
    run = [sys.executable, "-c", "from tableclear.cli import main; main()", "demo"]
    out = tmp_path / "out"
    proc = subprocess.run(
        [*run, "--bump", "cracker-box-1:-0.08,0.05,1.0", "--out", str(out)],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert proc.returncode == 0, proc.stderr
    ex = json.loads((out / "report.json").read_text())["execution"]
    assert ex["replans"], "moving an object after planning must change the plan"
    assert len(ex["grasped"]) + len(ex["left_on_table"]) == 5
    for spec, word in (
        ("nobody:0.1,0", "no object 'nobody'"),
        ("mug-1:x", "DX,DY"),
        ("mug-1:0.5,0.5", "overhangs"),
    ):
        bad = subprocess.run(
            [*run, "--bump", spec, "--out", str(tmp_path / "bad")],
            capture_output=True,
            text=True,
            timeout=300,
        )
        assert bad.returncode == 2 and word in bad.stderr and "Traceback" not in bad.stderr, spec


def test_demo_clutter_runs_a_dense_table_without_contacts(tmp_path: Path) -> None:
    out = tmp_path / "out"
    proc = subprocess.run(
        [sys.executable, "-c", "from tableclear.cli import main; main()", "demo", "--clutter",
         "--frames", "10", "--out", str(out)],
        capture_output=True, text=True, timeout=300,
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    assert 'clutter="dense"' in proc.stdout
    assert "contacts with the true scene: 0" in proc.stdout
    rep: dict[str, Any] = json.loads((out / "report.json").read_text())
    assert len(rep["ground_truth"]["objects"]) == 12
    assert rep["contacts"] == {"count": 0, "touched": []}
    assert rep["execution"]["num_contacts"] == 0 and rep["execution"]["contacts"] == []


def test_demo_in_a_canteen_delivers_everything_within_the_tray(tmp_path: Path) -> None:
    out = tmp_path / "out"
    proc = subprocess.run(
        [sys.executable, "-c", "from tableclear.cli import main; main()", "demo", "--scene",
         "canteen", "--grasp-failure-prob", "0", "--out", str(out)],
        capture_output=True, text=True, timeout=600,
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    text = " ".join(proc.stdout.split())
    assert "canteen_scene(0, 3, 9)" in text and "6 cameras" in text
    assert "drop-off trips" in text
    rep: dict[str, Any] = json.loads((out / "report.json").read_text())
    ex = rep["execution"]
    capacity = ex["capacity"]
    assert capacity == 4  # the robot file's tray
    trips = ex["dropoffs"]
    assert trips and sum(d["slots"] for d in trips) == sum(
        1 + (s["class"] == "024_bowl") for s in ex["steps"] if s["outcome"] == "grasped"
    )
    assert all(d["slots"] <= capacity for d in trips)
    # The plan's visits are in the plan JSON, and the execution ends at a drop-off.
    assert rep["plan"]["visits"] and rep["plan"]["sequence"][-1]["kind"] == "dropoff"
    last_grasp = max(a["start"] + a["executed"] for a in ex["attempts"])
    assert max(d["start"] for d in trips) >= last_grasp - 1e-9
    with Image.open(out / "execution.gif") as gif:
        assert gif.n_frames > 10

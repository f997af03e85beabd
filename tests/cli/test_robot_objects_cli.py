"""``--robot`` and ``--objects`` on the commands that cost or plan, ``objects show`` and
``robot show PRESET``, and bad robots and libraries exiting 2 with the file and element named."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

ROOT = Path(__file__).resolve().parents[2]
TABLEWARE = ROOT / "examples/data/tableware.yaml"
SCENE = ROOT / "examples/data/tableware_scene.yaml"
COARSE = ("--lambda", "0.5", "--phi", "90")


def run(*args: str | Path, cwd: Path | None = None) -> subprocess.CompletedProcess[str]:
    env = {**os.environ, "PYTHONPATH": str(ROOT / "python"), "COLUMNS": "200"}
    return subprocess.run(
        [sys.executable, "-c", "from tableclear.cli import main; main()", *map(str, args)],
        capture_output=True,
        text=True,
        cwd=cwd,
        env=env,
        timeout=300,
    )


def ok(out: subprocess.CompletedProcess[str]) -> str:
    assert out.returncode == 0, out.stderr
    return out.stdout


def bad(out: subprocess.CompletedProcess[str], *needles: str) -> None:
    assert out.returncode == 2, (out.returncode, out.stdout, out.stderr)
    assert "Traceback" not in out.stderr
    for n in needles:
        assert n in out.stderr, (n, out.stderr)


@pytest.mark.parametrize(
    ("cmd", "options"),
    [
        ("costs", ["--robot", "--objects"]),
        ("problem", ["--robot", "--objects"]),
        ("plan", ["--robot", "--objects"]),
        ("demo", ["--robot", "--objects"]),
        ("perceive", ["--robot", "--objects"]),
        ("view", ["--robot", "--objects"]),
        ("bench paper", ["--robot", "--library"]),
        ("bench ablation", ["--robot", "--library"]),
        ("bench clutter", ["--robot", "--library"]),
        ("bench rooms", ["--robot", "--library"]),
        ("bench perception", ["--library"]),
    ],
)
def test_every_costing_command_offers_the_options(cmd: str, options: list[str]) -> None:
    text = ok(run(*cmd.split(), "--help"))
    for o in options:
        assert o in text, (cmd, o)
    assert "FILE" in text


def test_costs_with_a_preset_and_a_library() -> None:
    text = ok(run("costs", SCENE, "--robot", "UR10e", "--objects", TABLEWARE, *COARSE))
    for oid in ("plate-1", "mug-2", "tumbler-1", "fork-2"):
        assert oid in text
    assert "unreachable" not in text


def test_plan_with_a_preset_and_a_library_is_valid() -> None:
    out = run(
        "plan", SCENE, "--robot", "ur16e", "--library", TABLEWARE, *COARSE, "--json", "--no-cache"
    )
    plan = json.loads(ok(out))
    assert len(plan["steps"]) == 7 and not plan["unreachable"]
    assert {s["object_id"] for s in plan["steps"]} >= {"plate-1", "fork-1"}


def test_plan_with_a_robot_file(tmp_path: Path) -> None:
    data = yaml.safe_load((ROOT / "python/tableclear/data/robot.yaml").read_text())
    data["arm"] = {"preset": "ur10e"}
    del data["collision"]
    f = tmp_path / "ur10e.yaml"
    f.write_text(yaml.safe_dump(data))
    ok(run("plan", SCENE, "--robot", f, "--objects", TABLEWARE, *COARSE))


def test_problem_with_a_preset_and_a_library(tmp_path: Path) -> None:
    out = tmp_path / "p.json"
    text = ok(run("problem", SCENE, "-o", out, "--robot", "ur20", "--objects", TABLEWARE, *COARSE))
    assert "wrote" in text and out.exists()
    problem = json.loads(out.read_text())
    assert problem["format"].startswith("tableclear-problem/")


def test_bench_paper_carries_robot_and_library_to_workers(tmp_path: Path) -> None:
    out = run(
        "bench", "paper", "--scenes", "2", "--objects", "3", *COARSE, "--jobs", "2",
        "--robot", "ur10e", "--library", TABLEWARE, "--out", tmp_path / "b",
    )  # fmt: skip
    ok(out)
    rows = (tmp_path / "b" / "results.csv").read_text()
    assert rows.count("\n") >= 3


def test_objects_show() -> None:
    text = ok(run("objects", "show", TABLEWARE))
    for s in ("dinner_plate", "cylinder", "rim@45", "20 mm", "any yaw", "yaw 180°", "fork"):
        assert s in text, s
    assert "025_mug" in ok(run("objects", "show"))


def test_robot_show_preset() -> None:
    text = ok(run("robot", "show", "ur30"))
    assert "UR30" in text and "120, 120, 150, 210, 210, 210 deg/s" in text
    assert "datasheet reach 1.30 m" in text and "11 capsules" in text


def test_unknown_preset_exits_2() -> None:
    bad(run("costs", SCENE, "--robot", "ur11e", "--objects", TABLEWARE), "ur11e", "ur10e")
    bad(run("robot", "show", "panda"), "panda", "not an arm preset")


def test_unknown_preset_in_a_robot_file_exits_2(tmp_path: Path) -> None:
    data = yaml.safe_load((ROOT / "python/tableclear/data/robot.yaml").read_text())
    data["arm"] = {"preset": "ur99"}
    f = tmp_path / "r.yaml"
    f.write_text(yaml.safe_dump(data))
    bad(run("plan", SCENE, "--robot", f, "--objects", TABLEWARE), str(f), "arm.preset", "ur99")


def test_scene_class_missing_from_the_library_exits_2() -> None:
    bad(run("plan", SCENE, *COARSE), "object 'plate-1'", "unknown class 'dinner_plate'")


def test_missing_library_file_exits_2(tmp_path: Path) -> None:
    bad(run("costs", SCENE, "--objects", tmp_path / "nope.yaml"), "nope.yaml", "cannot read")


LIB_CASES = {
    "no grasp": ({"shape": {"type": "box", "size": [0.1, 0.05, 0.1]}, "grasps": []}, "grasps"),
    "too wide": (
        {
            "shape": {"type": "cylinder", "radius": 0.03, "height": 0.1},
            "grasps": [
                {
                    "name": "top",
                    "position": [0, 0, 0.08],
                    "orientation": [1, 0, 0, 0],
                    "width": 0.09,
                }
            ],
        },
        "grasps[0] (top).width",
    ),
    "negative size": (
        {
            "shape": {"type": "box", "size": [0.1, -0.05, 0.1]},
            "grasps": [{"name": "top", "position": [0, 0, 0.08], "orientation": [1, 0, 0, 0]}],
        },
        "shape",
    ),
    "unknown shape": ({"shape": {"type": "torus"}, "grasps": []}, "shape"),
}


@pytest.mark.parametrize("case", list(LIB_CASES), ids=list(LIB_CASES))
def test_bad_library_exits_2_naming_file_class_and_element(case: str, tmp_path: Path) -> None:
    entry, element = LIB_CASES[case]
    f = tmp_path / "lib.yaml"
    f.write_text(yaml.safe_dump({"format": "tableclear-objects/1", "classes": {"saucer": entry}}))
    needles = (str(f), "classes.saucer", element)
    bad(run("objects", "show", f), *needles)
    bad(run("costs", SCENE, "--objects", f), *needles)


def test_preset_arm_that_cannot_reach_the_tray_exits_2(tmp_path: Path) -> None:
    # The UR3e preset in a robot file that keeps the shipped tray (0.55 m from its base).
    data = yaml.safe_load((ROOT / "python/tableclear/data/robot.yaml").read_text())
    data["arm"] = {"preset": "ur3e"}
    del data["collision"]
    f = tmp_path / "ur3e.yaml"
    f.write_text(yaml.safe_dump(data))
    bad(run("costs", SCENE, "--robot", f, "--objects", TABLEWARE, *COARSE), "tray release pose")


def test_perceive_with_a_library(tmp_path: Path) -> None:
    out = tmp_path / "seen.yaml"
    args = ("perceive", "--simulate", SCENE, "--frames", "8", "-o", out, "--objects", TABLEWARE)
    text = ok(run(*args, "--robot", "ur10e"))
    assert "wrote" in text
    seen = yaml.safe_load(out.read_text())
    assert {o["class"] for o in seen["objects"]} <= {"dinner_plate", "mug", "tumbler", "fork"}
    assert seen["objects"]


def test_scene_check_and_random_with_a_library(tmp_path: Path) -> None:
    bad(run("scene", "check", SCENE), "unknown class 'dinner_plate'")
    assert "valid" in ok(run("scene", "check", SCENE, "--objects", TABLEWARE))
    out = tmp_path / "s.yaml"
    ok(run("scene", "random", "--objects", "4", "--library", TABLEWARE, "-o", out))
    classes = {o["class"] for o in yaml.safe_load(out.read_text())["objects"]}
    assert classes == {"dinner_plate", "mug", "tumbler", "fork"}
    assert "valid" in ok(run("scene", "check", out, "--objects", TABLEWARE, "--robot", "ur10e"))


URDF_LIMIT = '<limit lower="-3" upper="3" effort="1" velocity="1"/>'


def _urdf_robot(tmp_path: Path, urdf_text: str, base: str, tip: str, dof: int) -> Path:
    (tmp_path / "arm.urdf").write_text(urdf_text)
    data = yaml.safe_load((ROOT / "examples/data/panda_holonomic.yaml").read_text())
    data.pop("collision")
    data["arm"].update(urdf="arm.urdf", base_link=base, tip_link=tip, home=[0.0] * dof)
    for k in ("max_acceleration", "max_jerk"):
        data["arm"][k] = [1.0] * dof
    f = tmp_path / "robot.yaml"
    f.write_text(yaml.safe_dump(data))
    return f


def _chain(n: int, limit: str = URDF_LIMIT, extra: str = "") -> str:
    links = "".join(f'<link name="l{i}"/>' for i in range(n + 1))
    joints = "".join(
        f'<joint name="j{i}" type="revolute"><parent link="l{i - 1}"/><child link="l{i}"/>'
        f'<origin xyz="0 0 0.1"/><axis xyz="0 0 1"/>{limit}</joint>'
        for i in range(1, n + 1)
    )
    return f'<?xml version="1.0"?><robot name="t">{links}{joints}{extra}</robot>'


@pytest.mark.parametrize(
    ("case", "needles"),
    [
        ("missing link", ["robot.yaml: arm.urdf", "arm.urdf", "tip_link 'l9' is not a <link>"]),
        ("not serial", ["robot.yaml: arm.urdf", "link 'l3' is the child of joints"]),
        ("no limits", ["robot.yaml: arm.urdf", "joint 'j1' has no <limit"]),
        ("too few joints", ["robot.yaml: arm.urdf", "has 5 movable joints", "6 or 7"]),
    ],
)
def test_bad_urdf_arms_exit_2_naming_the_files_and_element(
    case: str, needles: list[str], tmp_path: Path
) -> None:
    if case == "missing link":
        f = _urdf_robot(tmp_path, _chain(6), "l0", "l9", 6)
    elif case == "not serial":
        loop = '<joint name="loop" type="fixed"><parent link="l1"/><child link="l3"/></joint>'
        f = _urdf_robot(tmp_path, _chain(6, extra=loop), "l0", "l6", 6)
    elif case == "no limits":
        f = _urdf_robot(tmp_path, _chain(6, limit=""), "l0", "l6", 6)
    else:
        f = _urdf_robot(tmp_path, _chain(5), "l0", "l5", 5)
    bad(run("robot", "show", f), *needles)
    bad(run("plan", SCENE, "--robot", f, "--objects", TABLEWARE, *COARSE), *needles)


def test_a_urdf_robot_file_plans_from_the_command_line() -> None:
    text = ok(
        run(
            "plan",
            ROOT / "examples/data/panda_scene.yaml",
            "--robot",
            ROOT / "examples/data/panda_holonomic.yaml",
            "--objects",
            ROOT / "examples/data/panda_tableware.yaml",
        )
    )
    assert "optimal (proven)" in text and "cup-1" in text and "plate-2" in text

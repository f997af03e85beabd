"""The CLI on rooms: ``scene migrate``, ``scene check`` of both versions, ``costs`` of a
room, ``robot show``'s tray."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import yaml

from rooms import room_scene
from tableclear import load_scene
from tableclear.robot import default_robot
from tableclear.scene.schema import SCENE_FORMAT_V2


def run(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-c", "from tableclear.cli import main; main()", *args],
        capture_output=True,
        text=True,
        timeout=300,
        env={**os.environ, "COLUMNS": "200"},  # rich tables unwrapped
    )


def test_migrate_writes_v2_with_the_same_meaning(tmp_path: Path) -> None:
    src, dst = tmp_path / "s.yaml", tmp_path / "m.json"
    assert run("scene", "random", "--seed", "2", "-o", str(src)).returncode == 0
    out = run("scene", "migrate", str(src), "-o", str(dst))
    assert out.returncode == 0, out.stderr
    assert "tableclear-scene/1 -> tableclear-scene/2" in out.stdout
    v1, v2 = load_scene(str(src)), load_scene(str(dst))
    assert v2.format == SCENE_FORMAT_V2 and v2.robot.tray_slots == "unlimited"
    assert v2 == v1.migrated()
    check = run("scene", "check", str(dst))
    text = " ".join(check.stdout.split())  # rich wraps long lines
    assert check.returncode == 0
    assert "valid tableclear-scene/2 (1 table, 5 objects, 0 drop-offs, 0 obstacles)" in text


def test_migrate_bad_input_exits_2_and_writes_nothing(tmp_path: Path) -> None:
    src, dst = tmp_path / "s.yaml", tmp_path / "m.yaml"
    src.write_text("format: tableclear-scene/1\ntable: {pose: [0, 0, 0], size: [1, -1, 1]}\n")
    out = run("scene", "migrate", str(src), "-o", str(dst))
    assert out.returncode == 2 and "Traceback" not in out.stderr
    assert f"{src}: table.size" in " ".join(out.stderr.split())
    assert not dst.exists()
    missing = run("scene", "migrate", str(tmp_path / "nope.yaml"), "-o", str(dst))
    assert missing.returncode == 2 and "Traceback" not in missing.stderr


def test_check_of_a_bad_room_exits_2_naming_each_problem(tmp_path: Path) -> None:
    data = room_scene()
    data["tables"].append(dict(data["tables"][0]))  # duplicate id, overlapping
    data["robot"]["tray_slots"] = 0
    f = tmp_path / "r.yaml"
    f.write_text(yaml.safe_dump(data, sort_keys=False))
    out = run("scene", "check", str(f))
    assert out.returncode == 2 and "Traceback" not in out.stderr
    assert f"{f}: robot.tray_slots" in " ".join(out.stderr.split())
    data["robot"]["tray_slots"] = 2
    f.write_text(yaml.safe_dump(data, sort_keys=False))
    out = run("scene", "check", str(f))
    assert out.returncode == 2
    assert "tables: id 't1' is used 2 times" in " ".join(out.stderr.split())
    assert "tables[2]: table 't1' overlaps tables[0] ('t1')" in " ".join(out.stderr.split())


def test_costs_of_a_room_prints_every_table_and_plots_it(tmp_path: Path) -> None:
    f, png = tmp_path / "r.yaml", tmp_path / "r.png"
    f.write_text(yaml.safe_dump(room_scene(), sort_keys=False))
    out = run("costs", str(f), "--plot", str(png))
    assert out.returncode == 0, out.stderr
    text = " ".join(out.stdout.split())
    assert "mug-1 │ 025_mug │ t1" in text and "mug-2 │ 025_mug │ t2" in text
    assert "tray: 3 slots" in text and "drop-off hatch:" in text
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_costs_of_a_bad_room_exits_2(tmp_path: Path) -> None:
    data = room_scene()
    data["objects"][0]["table"] = "t2"
    f = tmp_path / "r.yaml"
    f.write_text(yaml.safe_dump(data, sort_keys=False))
    out = run("costs", str(f))
    assert out.returncode == 2 and "Traceback" not in out.stderr
    assert f"{f}: objects[0].table: object 'mug-1'" in " ".join(out.stderr.split())


def test_robot_show_prints_the_tray(tmp_path: Path) -> None:
    out = run("robot", "show")
    assert out.returncode == 0 and "4 slots" in out.stdout
    bad = tmp_path / "robot.yaml"
    data = default_robot().model_dump(mode="json")
    data["tray"]["slots"] = 0
    bad.write_text(yaml.safe_dump(data))
    out = run("robot", "show", str(bad))
    assert out.returncode == 2 and "Traceback" not in out.stderr
    assert f"{bad}: tray.slots" in " ".join(out.stderr.split())
    data["tray"]["slots"] = "unlimited"
    bad.write_text(yaml.safe_dump(data))
    assert "unlimited slots" in run("robot", "show", str(bad)).stdout


def test_scene_random_canteen_is_seeded_and_checked(tmp_path: Path) -> None:
    a, b = tmp_path / "a.yaml", tmp_path / "b.yaml"
    for p in (a, b):
        out = run(
            "scene", "random", "--layout", "canteen", "--tables", "4", "--objects", "16",
            "--seed", "3", "-o", str(p),
        )  # fmt: skip
        assert out.returncode == 0, out.stderr
    assert a.read_bytes() == b.read_bytes()
    assert "4 tables, 16 objects" in out.stdout
    assert run("scene", "check", str(a)).returncode == 0
    bad = run("scene", "random", "--tables", "2", "-o", str(tmp_path / "c.yaml"))
    assert bad.returncode == 2 and "--layout canteen" in bad.stderr
    assert "Traceback" not in bad.stderr
    bad = run("scene", "random", "--layout", "hall", "-o", str(tmp_path / "c.yaml"))
    assert bad.returncode == 2 and "--layout" in bad.stderr


def test_plan_of_a_canteen_lists_its_dropoff_visits(tmp_path: Path) -> None:
    scene = tmp_path / "c.yaml"
    assert run(
        "scene", "random", "--layout", "canteen", "--tables", "2", "--objects", "5",
        "--seed", "1", "-o", str(scene),
    ).returncode == 0  # fmt: skip
    data = yaml.safe_load(scene.read_text())
    data["robot"]["tray_slots"] = 2
    scene.write_text(yaml.safe_dump(data))
    out = run("plan", str(scene), "-o", str(tmp_path / "p.json"))
    assert out.returncode == 0, out.stderr
    text = " ".join(out.stdout.split())
    assert "drop-off counter" in text and "drop-off visits" in text
    plan = json.loads((tmp_path / "p.json").read_text())
    kinds = [s.get("kind", "grasp") for s in plan["sequence"]]
    assert kinds[-1] == "dropoff" and kinds.count("dropoff") >= 3  # 5 objects, 2 slots


def test_bench_rooms_runs_and_reports(tmp_path: Path) -> None:
    out = run(
        "bench", "rooms", "--scenes", "1", "--tables", "2", "--objects", "4",
        "--capacity", "2", "--out", str(tmp_path),
    )  # fmt: skip
    assert out.returncode == 0, out.stderr
    assert "checks passed" in " ".join(out.stdout.split())
    assert (tmp_path / "results.csv").exists() and (tmp_path / "rooms.png").exists()
    bad = run("bench", "rooms", "--capacity", "many", "--out", str(tmp_path))
    assert bad.returncode == 2 and "--capacity" in bad.stderr and "Traceback" not in bad.stderr

"""tableclear-scene/2: rooms with several tables, drop-offs, obstacles with heights, a tray;
/1 files read unchanged and migrate losslessly; every bad input names file, field and value."""

from __future__ import annotations

import copy
import json
import math
from pathlib import Path
from typing import Any

import pytest
import yaml

from rooms import mug, room_scene
from tableclear import UserInputError, load_scene, random_scene
from tableclear.scene import parse_scene
from tableclear.scene.schema import SCENE_FORMAT_V1, SCENE_FORMAT_V2


def write(tmp_path: Path, data: dict[str, Any], name: str = "room.yaml") -> Path:
    p = tmp_path / name
    p.write_text(
        yaml.safe_dump(data, sort_keys=False) if name.endswith(".yaml") else json.dumps(data)
    )
    return p


def errors_of(tmp_path: Path, data: dict[str, Any]) -> list[str]:
    path = write(tmp_path, data)
    with pytest.raises(UserInputError) as exc:
        load_scene(str(path))
    for msg in exc.value.messages:
        assert msg.startswith(f"{path}: "), msg  # every error names the file
    return exc.value.messages


def only_error(tmp_path: Path, data: dict[str, Any]) -> str:
    msgs = errors_of(tmp_path, data)
    assert len(msgs) == 1, msgs
    return msgs[0]


def test_a_room_parses_and_objects_find_their_tables(tmp_path: Path) -> None:
    scene = load_scene(str(write(tmp_path, room_scene())))
    assert scene.format == SCENE_FORMAT_V2
    assert [t.id for t in scene.tables] == ["t1", "t2"]
    assert scene.table_of("mug-1").id == "t1"  # inferred from its position
    assert scene.table_of(scene.objects[1]).id == "t2"  # named
    assert [scene.table_index(o) for o in scene.objects] == [0, 1]
    assert scene.obstacles[0].height == 0.9
    assert scene.dropoffs[0].unload_time_s == 6.0
    assert scene.tray_capacity(4) == 3
    with pytest.raises(ValueError, match="2 tables"):
        _ = scene.table


def test_a_room_round_trips_in_its_own_format(tmp_path: Path) -> None:
    scene = load_scene(str(write(tmp_path, room_scene())))
    for name in ("again.yaml", "again.json"):
        scene.save(tmp_path / name)
        again = load_scene(str(tmp_path / name))
        assert again == scene and again.format == SCENE_FORMAT_V2
    assert (tmp_path / "again.yaml").read_text() == scene.to_yaml()


def test_tray_capacity_defaults_and_overrides() -> None:
    data = room_scene()
    del data["robot"]["tray_slots"]
    assert parse_scene(data).tray_capacity(4) == 4  # the robot file's
    assert parse_scene(data).tray_capacity("unlimited") is None
    data["robot"]["tray_slots"] = "unlimited"
    assert parse_scene(data).tray_capacity(4) is None
    # A /1 scene's tray is unlimited whatever the robot says: its costs stay today's.
    assert random_scene(0).tray_capacity(4) is None


# -- /1 files ------------------------------------------------------------------------------------


def v1_with_everything() -> dict[str, Any]:
    data = random_scene(3, 6).to_dict()
    data["objects"][0]["position_sigma"] = 0.004
    data["room"]["obstacles"] = [
        [[2.0, 1.5], [2.5, 1.5], [2.5, 2.0], [2.0, 2.0]],
        [[-2.5, -2.0], [-2.0, -2.0], [-2.2, -1.6]],
    ]
    return data


@pytest.mark.parametrize("name", ["s.yaml", "s.json"])
def test_v1_reads_unchanged_and_writes_back_byte_identical(tmp_path: Path, name: str) -> None:
    data = v1_with_everything()
    p = tmp_path / name
    text = (
        json.dumps(data, indent=2) + "\n"
        if name.endswith(".json")
        else yaml.safe_dump(data, sort_keys=False, default_flow_style=None, width=100)
    )
    p.write_text(text)
    scene = load_scene(str(p))
    assert scene.format == SCENE_FORMAT_V1
    assert [t.id for t in scene.tables] == ["table"] and scene.table is scene.tables[0]
    assert [o.id for o in scene.obstacles] == ["obstacle-1", "obstacle-2"]
    assert all(o.height is None for o in scene.obstacles)  # floor to ceiling
    assert scene.room is not None and scene.room.obstacles == []
    assert scene.dropoffs == [] and scene.tray_capacity(4) is None
    assert scene.to_dict() == data
    out = tmp_path / f"out{p.suffix}"
    scene.save(out)
    assert out.read_text() == text


def test_migration_is_lossless(tmp_path: Path) -> None:
    v1 = parse_scene(v1_with_everything())
    v2 = v1.migrated()
    assert v2.format == SCENE_FORMAT_V2 and v2.robot.tray_slots == "unlimited"
    assert v2.tray_capacity(4) is None  # the same meaning: an unlimited tray
    v2.save(tmp_path / "m.yaml")
    back = load_scene(str(tmp_path / "m.yaml"))
    assert back == v2
    # Everything but the version and the explicit tray is the /1 scene's.
    same = back.model_copy(
        update={
            "format": SCENE_FORMAT_V1,
            "robot": back.robot.model_copy(update={"tray_slots": None}),
        }
    )
    assert same == v1 and same.to_dict() == v1.to_dict()
    assert v2.migrated() is v2


def test_a_v2_scene_refuses_to_be_written_as_v1() -> None:
    scene = parse_scene(room_scene())
    as_v1 = scene.model_copy(update={"format": SCENE_FORMAT_V1})
    with pytest.raises(ValueError, match=r"2 tables.*drop-offs.*migrated"):
        as_v1.to_dict()


def test_v1_fields_in_v2_and_v2_fields_in_v1_are_named(tmp_path: Path) -> None:
    v1 = random_scene(0).to_dict()
    v1["objects"][1]["table"] = "table"
    v1["robot"]["tray_slots"] = 2
    msgs = errors_of(tmp_path, v1)
    assert any("objects[1].table: is a tableclear-scene/2 field" in m for m in msgs)
    assert any(
        "robot.tray_slots: is a tableclear-scene/2 field" in m and "(value: 2)" in m for m in msgs
    )
    v2 = room_scene()
    v2["room"]["obstacles"] = []
    assert "room.obstacles: is the tableclear-scene/1 form" in only_error(tmp_path, v2)
    v2 = room_scene()
    v2["table"] = v2.pop("tables")[0]
    assert "table: is the tableclear-scene/1 form" in only_error(tmp_path, v2)


# -- bad inputs ----------------------------------------------------------------------------------


def test_overlapping_tables(tmp_path: Path) -> None:
    data = room_scene()
    data["tables"][1]["pose"] = [1.0, 0.2, 0.3]
    del data["objects"][1]
    msg = only_error(tmp_path, data)
    assert "tables[1]: table 't2' overlaps tables[0] ('t1')" in msg


def test_object_on_no_table(tmp_path: Path) -> None:
    data = room_scene()
    data["objects"][0]["position"] = [1.5, 0.0, 0.75]
    msg = only_error(tmp_path, data)
    assert "objects[0].position: object 'mug-1' at [1.5, 0.0] is on no table" in msg


def test_object_over_two_touching_tables_must_name_one(tmp_path: Path) -> None:
    data = room_scene()
    data["tables"][1]["pose"] = [1.2, 0.0, 0.0]  # touching t1 along x = 0.6, not overlapping
    data["obstacles"] = []
    data["objects"] = [mug("mug-1", 0.6, 0.0), mug("mug-2", 1.5, 0.0)]
    msg = only_error(tmp_path, data)
    assert "objects[0].position: object 'mug-1' at [0.6, 0.0] is over 2 tables (t1, t2)" in msg
    assert "objects[0].table" in msg
    # Naming a table settles it (the footprint still overhangs it, which is its own error).
    data["objects"][0]["table"] = "t1"
    assert "overhangs the top of table 't1'" in only_error(tmp_path, data)


def test_object_naming_a_table_it_is_not_on(tmp_path: Path) -> None:
    data = room_scene()
    data["objects"][0]["table"] = "t2"
    msg = only_error(tmp_path, data)
    assert "objects[0].table: object 'mug-1' at [0.2, 0.1] is not on table 't2'" in msg
    data["objects"][0]["table"] = "t9"
    assert "objects[0].table: 't9' is not a table of the scene; tables: t1, t2" in only_error(
        tmp_path, data
    )


def test_object_resting_height_is_its_own_tables(tmp_path: Path) -> None:
    data = room_scene()
    data["tables"][1]["size"] = [1.2, 0.8, 0.9]
    msg = only_error(tmp_path, data)
    assert "objects[1].position: object 'mug-2' does not rest on the top of table 't2'" in msg
    data["objects"][1]["position"][2] = 0.9
    load_scene(str(write(tmp_path, data)))


@pytest.mark.parametrize("field", ["tables", "dropoffs", "obstacles"])
def test_duplicate_ids(tmp_path: Path, field: str) -> None:
    data = room_scene()
    twin = copy.deepcopy(data[field][0])
    if field == "tables":
        twin["pose"] = [0.0, 1.6, 0.0]
    elif field == "dropoffs":
        twin["pose"] = [-1.2, 1.6, 0.0]
    else:
        twin["polygon"] = [[-1.8, -2.0], [-1.5, -2.0], [-1.5, -1.7]]
    data[field].append(twin)
    msg = only_error(tmp_path, data)
    assert f"{field}: id '{twin['id']}' is used 2 times; ids must be unique" in msg


def test_dropoff_inside_an_obstacle_or_a_table(tmp_path: Path) -> None:
    data = room_scene()
    data["dropoffs"][0]["pose"] = [1.5, 0.8, 0.0]
    msg = only_error(tmp_path, data)
    assert "dropoffs[0].pose: the base at [1.5, 0.8, 0.0] collides with obstacle 'chair-1'" in msg
    assert "move drop-off 'hatch'" in msg
    data["dropoffs"][0]["pose"] = [3.0, 0.0, 0.0]
    assert "collides with table 't2'" in only_error(tmp_path, data)


def test_dropoff_cut_off_from_the_start(tmp_path: Path) -> None:
    data = room_scene()
    data["room"]["bounds"] = [[-2.0, -2.2], [6.0, -2.2], [6.0, 2.2], [-2.0, 2.2]]
    # A wall from side to side at x = 4.2 .. 4.3: the floor beyond it is its own piece.
    data["obstacles"].append(
        {"id": "wall", "polygon": [[4.2, -2.2], [4.3, -2.2], [4.3, 2.2], [4.2, 2.2]]}
    )
    data["dropoffs"][0]["pose"] = [5.2, 0.0, 0.0]
    msg = only_error(tmp_path, data)
    assert (
        "dropoffs[0].pose: drop-off 'hatch' at [5.2, 0.0, 0.0] is cut off from the robot's start"
        in msg
    )
    # The same place with a gap in the wall is reachable.
    data["obstacles"][-1]["polygon"] = [[4.2, -2.2], [4.3, -2.2], [4.3, 0.5], [4.2, 0.5]]
    load_scene(str(write(tmp_path, data)))


def test_tray_capacity_zero(tmp_path: Path) -> None:
    data = room_scene()
    data["robot"]["tray_slots"] = 0
    msg = only_error(tmp_path, data)
    assert "robot.tray_slots" in msg and "at least 1 slot" in msg and "(value: 0)" in msg


@pytest.mark.parametrize("value", ["lots", 2.5, True, -3])
def test_tray_capacity_not_a_count(tmp_path: Path, value: object) -> None:
    data = room_scene()
    data["robot"]["tray_slots"] = value
    msg = only_error(tmp_path, data)
    assert msg.startswith(f"{tmp_path / 'room.yaml'}: robot.tray_slots: "), msg
    assert "'unlimited'" in msg and f"(value: {json.dumps(value)})" in msg


def test_object_needing_more_slots_than_the_tray_has(tmp_path: Path) -> None:
    data = room_scene()
    data["robot"]["tray_slots"] = 1
    data["objects"].append(
        {
            "id": "bowl-1",
            "class": "024_bowl",
            "position": [-0.3, -0.1, 0.75],
            "orientation": [0.0, 0.0, 0.0, 1.0],
        }
    )
    msg = only_error(tmp_path, data)
    assert "objects[2].class: a '024_bowl' takes 2 tray slots, the tray holds 1" in msg
    data["robot"]["tray_slots"] = 2
    load_scene(str(write(tmp_path, data)))


def test_start_colliding_with_an_obstacle_of_any_height(tmp_path: Path) -> None:
    data = room_scene()
    data["robot"]["start"] = [1.5, 1.0, math.pi / 2]
    assert (
        "robot.start: the base at [1.5, 1.0, 1.5707963267948966] collides with obstacle 'chair-1'"
        in (only_error(tmp_path, data))
    )


def test_tray_slots_of_the_library_and_the_robot_file(tmp_path: Path) -> None:
    from tableclear.robot import default_robot, load_robot
    from tableclear.scene import default_library

    lib = default_library()
    assert lib["024_bowl"].tray_slots == 2
    assert {n: lib[n].tray_slots for n in lib.names if n != "024_bowl"} == dict.fromkeys(
        [n for n in lib.names if n != "024_bowl"], 1
    )
    robot = default_robot().model_dump(mode="json")
    assert robot["tray"]["slots"] == 4
    del robot["tray"]["slots"]  # an older robot file: the default
    p = tmp_path / "robot.yaml"
    p.write_text(yaml.safe_dump(robot))
    assert load_robot(p).tray.slots == 4
    robot["tray"]["slots"] = -1
    p.write_text(yaml.safe_dump(robot))
    with pytest.raises(UserInputError, match=r"tray\.slots: a tray holds at least 1 slot"):
        load_robot(p)

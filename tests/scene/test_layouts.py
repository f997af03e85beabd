"""The canteen generator: valid, seeded, byte-identical, chairs that block the base only."""

from __future__ import annotations

from pathlib import Path

import pytest
from shapely.geometry import Polygon

from tableclear.errors import UserInputError
from tableclear.scene import check_scene, load_scene
from tableclear.scene.layouts import (
    BACKREST_DEPTH,
    CHAIR_HEIGHT,
    SEAT_HEIGHT,
    canteen_scene,
)
from tableclear.scene.schema import SCENE_FORMAT_V2


@pytest.mark.parametrize(("seed", "tables", "objects"), [(0, 3, 12), (1, 4, 16), (7, 1, 3)])
def test_canteens_are_valid_rooms(seed: int, tables: int, objects: int) -> None:
    scene = check_scene(canteen_scene(seed, tables, objects), "canteen")
    assert scene.format == SCENE_FORMAT_V2
    assert len(scene.tables) == tables and len(scene.objects) == objects
    assert [d.id for d in scene.dropoffs] == ["counter"]
    # Objects are spread: every table gets its share (within one).
    per_table = [sum(o.table == t.id for o in scene.objects) for t in scene.tables]
    assert max(per_table) - min(per_table) <= 1
    for o in scene.objects:
        assert scene.table_of(o).id == o.table
        assert scene.tables_under(o) == [scene.table_of(o)]


def test_the_same_seed_gives_the_same_bytes(tmp_path: Path) -> None:
    a, b, c = tmp_path / "a.yaml", tmp_path / "b.yaml", tmp_path / "c.yaml"
    canteen_scene(5, 4, 16).save(a)
    canteen_scene(5, 4, 16).save(b)
    canteen_scene(6, 4, 16).save(c)
    assert a.read_bytes() == b.read_bytes()
    assert a.read_bytes() != c.read_bytes()
    assert load_scene(str(a)) == canteen_scene(5, 4, 16)


def test_a_chair_is_a_low_seat_and_a_high_backrest_away_from_its_table() -> None:
    scene = canteen_scene(0, 4, 4)
    seats = [o for o in scene.obstacles if o.id.startswith("chair-") and "back" not in o.id]
    assert seats
    for seat in seats:
        back = next(o for o in scene.obstacles if o.id == f"{seat.id}-back")
        assert seat.height == SEAT_HEIGHT and back.height == CHAIR_HEIGHT
        table = scene.tables[int(seat.id.split("-")[1]) - 1]
        top = table.polygon()
        s, b = Polygon(seat.polygon), Polygon(back.polygon)
        assert s.intersects(top)  # tucked under the table
        assert not b.intersects(top)  # the backrest stays outside it
        assert b.within(s.buffer(1e-9))
        assert min(b.bounds[3] - b.bounds[1], b.bounds[2] - b.bounds[0]) == pytest.approx(
            BACKREST_DEPTH
        )
        assert top.distance(b) > top.distance(s)


def test_bad_counts_are_user_errors() -> None:
    with pytest.raises(UserInputError, match="--tables"):
        canteen_scene(0, 0, 3)
    with pytest.raises(UserInputError, match="--objects"):
        canteen_scene(0, 2, -1)
    with pytest.raises(UserInputError, match="cannot place"):
        canteen_scene(0, 1, 400)


def test_tray_slots_are_written_when_given() -> None:
    assert canteen_scene(0, 2, 2, tray_slots=3).robot.tray_slots == 3
    assert canteen_scene(0, 2, 2).robot.tray_slots is None

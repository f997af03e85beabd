"""Seeded random rooms (``tableclear-scene/2``): a canteen of tables in rows with chairs.

:func:`canteen_scene` lays ``tables`` restaurant tables out in rows, puts chairs at some of
their seats, a counter with a drop-off (a dish cart or a kitchen hatch) along the bottom wall,
spreads the objects over the tables and picks a free start pose near the counter. The same
seed and options give the same scene, byte for byte.

Dimensions (assumptions of this generator, typical of canteen furniture):

* tables of :data:`~tableclear.scene.generate.DEFAULT_TABLE_SIZE` (1.6 m x 0.9 m, 0.75 m);
* aisles of :data:`AISLE_X` between table ends and :data:`AISLE_Y` between chair rows, wide
  enough for the base to pass and to turn;
* four seats per table, two along each long side; each has a chair with probability
  :data:`CHAIR_PROBABILITY`, tucked :data:`CHAIR_TUCK` under the table. A chair is two
  obstacles: its seat, a :data:`CHAIR_SIZE` square :data:`SEAT_HEIGHT` high, and its
  backrest, :data:`BACKREST_DEPTH` thick on the side away from the table and
  :data:`CHAIR_HEIGHT` high. Both block the base; the arm only below their heights;
* a counter :data:`COUNTER_SIZE` along the bottom wall; the drop-off pose faces it, the
  base's front :data:`DROPOFF_GAP` from it, and unloading there takes
  :data:`UNLOAD_TIME_S`.
"""

from __future__ import annotations

import math

import numpy as np
from shapely.geometry import Point, Polygon, box

from tableclear.errors import UserInputError
from tableclear.robot.model import RobotModel, default_robot
from tableclear.scene.elements import (
    Dropoff,
    Obstacle,
    RobotStart,
    Room,
    SceneObject,
    Table,
    TraySlots,
)
from tableclear.scene.generate import (
    DEFAULT_TABLE_SIZE,
    EDGE_MARGIN,
    OBJECT_CLEARANCE,
    _object,
    _round,
)
from tableclear.scene.library import ObjectLibrary, default_library
from tableclear.scene.schema import SCENE_FORMAT_V2, Scene
from tableclear.scene.validate import object_footprint

AISLE_X = 1.8
"""Free floor (m) between the ends of two tables in a row."""
AISLE_Y = 1.6
"""Free floor (m) between the chair zones of two rows of tables."""
CHAIR_SIZE = 0.45
"""A chair's footprint (m, square)."""
CHAIR_HEIGHT = 0.9
"""A chair's height up to the top of its backrest, m."""
SEAT_HEIGHT = 0.45
"""A chair's seat height, m."""
BACKREST_DEPTH = 0.05
"""Thickness (m) of the backrest, at the chair's side away from the table."""
CHAIR_TUCK = 0.15
"""How far (m) a chair stands under the table's edge."""
CHAIR_PROBABILITY = 0.5
"""Probability that a seat has a chair."""
COUNTER_SIZE = (2.0, 0.6, 0.9)
"""The drop-off counter: length, depth, height (m)."""
DROPOFF_GAP = 0.10
"""Gap (m) between the counter and the front of the base at the drop-off."""
UNLOAD_TIME_S = 6.0
"""Time to empty the tray at the counter, s (an assumption: a person or a tilting tray)."""
WALL_MARGIN = 1.5
"""Free floor (m) between the furniture and the walls."""
MAX_TABLES = 12


def _rect(x0: float, y0: float, x1: float, y1: float) -> list[tuple[float, float]]:
    lo_x, hi_x = sorted((x0, x1))
    lo_y, hi_y = sorted((y0, y1))
    return [
        (_round(lo_x), _round(lo_y)),
        (_round(hi_x), _round(lo_y)),
        (_round(hi_x), _round(hi_y)),
        (_round(lo_x), _round(hi_y)),
    ]


def _chairs(rng: np.random.Generator, table: Table, index: int) -> list[Obstacle]:
    """The chairs at a table's seats: each a seat and a backrest on the side away from it."""
    length, width, _ = table.size
    tx, ty, _ = table.pose
    out = []
    seat = 0
    h = CHAIR_SIZE / 2
    for side in (-1.0, 1.0):
        for along in (-length / 4, length / 4):
            seat += 1
            if rng.uniform() >= CHAIR_PROBABILITY:
                continue
            inner = ty + side * (width / 2 - CHAIR_TUCK)
            outer = inner + side * CHAIR_SIZE
            cx = tx + along
            name = f"chair-{index + 1}-{seat}"
            out.append(
                Obstacle(id=name, polygon=_rect(cx - h, inner, cx + h, outer), height=SEAT_HEIGHT)
            )
            back = outer - side * BACKREST_DEPTH
            out.append(
                Obstacle(
                    id=f"{name}-back",
                    polygon=_rect(cx - h, back, cx + h, outer),
                    height=CHAIR_HEIGHT,
                )
            )
    return out


def canteen_scene(
    seed: int,
    tables: int = 3,
    objects: int = 12,
    library: ObjectLibrary | None = None,
    robot: RobotModel | None = None,
    tray_slots: TraySlots | None = None,
    max_tries: int = 10_000,
) -> Scene:
    """A random canteen: ``tables`` tables in rows with chairs, a drop-off counter, and
    ``objects`` objects spread over the tables (see the module documentation).

    Parameters
    ----------
    seed
        Seed of the generator; the same seed and options give the same scene.
    tables, objects
        How many tables and objects. Tables are laid out ``ceil(sqrt(tables))`` to a row;
        objects go to the tables in turn (in a seeded order), at uniform poses on the top.
    tray_slots
        The scene's tray capacity (``robot.tray_slots``); None leaves the robot file's.

    Raises
    ------
    UserInputError
        When the counts are out of range or the objects do not fit on the tables.
    """
    if not 1 <= tables <= MAX_TABLES:
        raise UserInputError(f"--tables: must be in 1..{MAX_TABLES}, got {tables}")
    if objects < 0:
        raise UserInputError(f"--objects: must be >= 0, got {objects}")
    lib = library or default_library()
    rob = robot or default_robot()
    rng = np.random.default_rng(seed)
    length, width, height = DEFAULT_TABLE_SIZE
    n_cols = math.ceil(math.sqrt(tables))
    n_rows = math.ceil(tables / n_cols)
    pitch_x = length + AISLE_X
    chair_zone = CHAIR_SIZE - CHAIR_TUCK
    pitch_y = width + 2 * chair_zone + AISLE_Y
    table_list: list[Table] = []
    for i in range(tables):
        r, c = divmod(i, n_cols)
        x = (c - (n_cols - 1) / 2) * pitch_x
        y = ((n_rows - 1) / 2 - r) * pitch_y
        table_list.append(
            Table(id=f"t{i + 1}", pose=(_round(x), _round(y), 0.0), size=DEFAULT_TABLE_SIZE)
        )
    chairs = [ch for i, t in enumerate(table_list) for ch in _chairs(rng, t, i)]

    # Room: the furniture's extent plus the wall margin, with the counter below it.
    hx = (n_cols - 1) / 2 * pitch_x + length / 2 + WALL_MARGIN
    top = (n_rows - 1) / 2 * pitch_y + width / 2 + chair_zone + WALL_MARGIN
    low = -((n_rows - 1) / 2 * pitch_y + width / 2 + chair_zone + WALL_MARGIN)
    cl, cd, ch = COUNTER_SIZE
    counter_y = low - rob.base.length / 2 - DROPOFF_GAP - 0.4
    bottom = counter_y - cd
    counter = Obstacle(
        id="counter",
        polygon=[
            (_round(-cl / 2), _round(bottom)),
            (_round(cl / 2), _round(bottom)),
            (_round(cl / 2), _round(counter_y)),
            (_round(-cl / 2), _round(counter_y)),
        ],
        height=ch,
    )
    drop_y = counter_y + DROPOFF_GAP + rob.base.length / 2
    dropoff = Dropoff(
        id="counter", pose=(0.0, _round(drop_y), _round(-math.pi / 2)), unload_time_s=UNLOAD_TIME_S
    )
    room = Room(
        bounds=[
            (_round(-hx), _round(bottom)),
            (_round(hx), _round(bottom)),
            (_round(hx), _round(top)),
            (_round(-hx), _round(top)),
        ]
    )

    # Objects: classes as in random_scene, tables in turn in a seeded order.
    names = lib.names
    classes = names[:objects] + [str(c) for c in rng.choice(names, max(0, objects - len(names)))]
    rng.shuffle(classes)
    order = rng.permutation(tables)
    placed: list[SceneObject] = []
    footprints: dict[int, list[Polygon]] = {}
    counts: dict[str, int] = {}
    for k, cls in enumerate(classes):
        ti = int(order[k % tables])
        t = table_list[ti]
        counts[cls] = counts.get(cls, 0) + 1
        oid = f"{cls.split('_', 1)[-1].replace('_', '-')}-{counts[cls]}"
        top_poly = t.polygon(inflate=-EDGE_MARGIN)
        mine = footprints.setdefault(ti, [])
        for _ in range(max_tries):
            yaw = _round(rng.uniform(-np.pi, np.pi))
            x = _round(t.pose[0] + rng.uniform(-length / 2, length / 2))
            y = _round(t.pose[1] + rng.uniform(-width / 2, width / 2))
            obj = _object(oid, cls, x, y, yaw, height).model_copy(update={"table": t.id})
            fp = object_footprint(obj, lib)
            if top_poly.contains(fp) and all(fp.distance(o) >= OBJECT_CLEARANCE for o in mine):
                placed.append(obj)
                mine.append(fp)
                break
        else:
            raise UserInputError(
                f"--objects: cannot place {objects} objects on {tables} tables; use fewer "
                "objects or more tables"
            )

    # Start: a free pose near the counter where the base can turn on the spot.
    blocked = [t.polygon() for t in table_list] + [Polygon(o.polygon) for o in [*chairs, counter]]
    bounds = Polygon(room.bounds or [])
    near = box(-hx, drop_y - 0.5, hx, low + WALL_MARGIN)
    for _ in range(max_tries):
        x = _round(rng.uniform(near.bounds[0], near.bounds[2]))
        y = _round(rng.uniform(near.bounds[1], near.bounds[3]))
        turn = Point(x, y).buffer(rob.base.circumradius)
        if bounds.contains(turn) and not any(turn.intersects(b) for b in blocked):
            break
    else:  # pragma: no cover - the aisle by the counter is far wider than the base
        raise UserInputError("cannot find a free start pose for the robot")
    start_yaw = _round(rng.uniform(-np.pi, np.pi))
    return Scene.model_validate(
        {
            "format": SCENE_FORMAT_V2,
            "tables": table_list,
            "dropoffs": [dropoff],
            "obstacles": [*chairs, counter],
            "objects": placed,
            "robot": RobotStart(start=(x, y, start_yaw), tray_slots=tray_slots),
            "room": room,
        }
    )

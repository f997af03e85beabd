"""Seeded random scenes in the paper's experimental setup (Sec. 5), sparse or cluttered.

``clutter="sparse"`` (the paper's setup) draws each object's pose uniformly on the table and
keeps it when it is at least :data:`OBJECT_CLEARANCE` from the others. ``clutter="dense"``
grows clusters instead: each new object is pushed against an object already placed, in a
random direction, until the gap between their footprints is a random width between
:data:`OBJECT_CLEARANCE` and :data:`DENSE_MAX_GAP`. Neighbours then stand between the base
and the objects behind them, which is what forces a removal order.
"""

from __future__ import annotations

from typing import Literal

import numpy as np
from shapely.geometry import Point, Polygon

from tableclear.errors import UserInputError
from tableclear.geometry import quat_from_yaw
from tableclear.robot.model import RobotModel, default_robot
from tableclear.scene.library import ObjectLibrary, default_library
from tableclear.scene.schema import RobotStart, Room, Scene, SceneObject, Table
from tableclear.scene.validate import object_footprint

DEFAULT_TABLE_SIZE = (1.6, 0.9, 0.75)
"""A four-seat restaurant table: 1.6 m x 0.9 m, 0.75 m high."""
DEFAULT_ROOM_MARGIN = 2.0
"""Free floor (m) around the table in generated scenes."""
OBJECT_CLEARANCE = 0.02
"""Minimum gap (m) between generated objects, so that fingers fit between them."""
EDGE_MARGIN = 0.03
"""Minimum gap (m) between a generated object and the table's edge."""
DENSE_MAX_GAP = 0.06
"""Widest gap (m) between an object of a dense scene and the neighbour it is placed against."""
DENSE_NEW_CLUSTER = 0.15
"""Probability that an object of a dense scene starts a new cluster at a uniform position."""
Clutter = Literal["sparse", "dense"]
CLUTTER_MODES: tuple[str, ...] = ("sparse", "dense")


def _round(v: float) -> float:
    # 0.1 mm / 0.1 mrad: far below any sensor's precision, and files stay readable.
    return round(float(v), 4)


def _object(oid: str, cls: str, x: float, y: float, yaw: float, height: float) -> SceneObject:
    return SceneObject.model_validate(
        {
            "id": oid,
            "class": cls,
            "position": (x, y, height),
            "orientation": tuple(float(c) for c in quat_from_yaw(yaw)),
        }
    )


def _placed_against(
    rng: np.random.Generator,
    oid: str,
    cls: str,
    yaw: float,
    height: float,
    anchor: SceneObject,
    lib: ObjectLibrary,
) -> SceneObject | None:
    """An object pushed towards ``anchor`` from a random direction until the gap between
    their footprints is a random width in [OBJECT_CLEARANCE, DENSE_MAX_GAP]; None when the
    gap cannot be met (the anchor is surrounded that way)."""
    gap = rng.uniform(OBJECT_CLEARANCE, DENSE_MAX_GAP)
    theta = rng.uniform(-np.pi, np.pi)
    ax, ay = float(anchor.position[0]), float(anchor.position[1])
    u = np.array([np.cos(theta), np.sin(theta)])
    anchor_fp = object_footprint(anchor, lib)

    def at(r: float) -> tuple[SceneObject, float]:
        o = _object(oid, cls, _round(ax + r * u[0]), _round(ay + r * u[1]), yaw, height)
        return o, object_footprint(o, lib).distance(anchor_fp)

    # The gap grows with r once the footprints are apart: bisect r for the gap wanted.
    lo, hi = 0.0, 0.5
    if at(hi)[1] < gap:
        return None
    for _ in range(30):
        mid = 0.5 * (lo + hi)
        if at(mid)[1] < gap:
            lo = mid
        else:
            hi = mid
    obj, d = at(hi)
    # Rounding to 0.1 mm may narrow the gap slightly; the caller's clearance check decides.
    return obj if d >= OBJECT_CLEARANCE else None


def random_scene(
    seed: int,
    num_objects: int = 5,
    table_size: tuple[float, float, float] = DEFAULT_TABLE_SIZE,
    library: ObjectLibrary | None = None,
    robot: RobotModel | None = None,
    max_tries: int = 10_000,
    clutter: Clutter = "sparse",
) -> Scene:
    """A random scene: objects at collision-free poses on the table, a free start pose.

    The first objects are one of each library class (the paper's five YCB objects); beyond
    that, classes are drawn with repetition. The table is centred at the world origin in a
    rectangular room with :data:`DEFAULT_ROOM_MARGIN` of floor around it.

    Parameters
    ----------
    seed
        Seed of the generator; the same seed and options give the same scene.
    num_objects
        Number of objects on the table.
    table_size
        (length, width, height) of the table, m.
    clutter
        ``"sparse"`` (uniform poses, the paper's setup) or ``"dense"`` (clusters with gaps of
        :data:`OBJECT_CLEARANCE` to :data:`DENSE_MAX_GAP`; meant for 10 to 15 objects).

    Raises
    ------
    UserInputError
        When the objects do not fit on the table.
    """
    if num_objects < 0:
        raise UserInputError(f"--objects: must be >= 0, got {num_objects}")
    if clutter not in CLUTTER_MODES:
        raise UserInputError(
            f"--clutter: {clutter!r} is unknown; choose one of {', '.join(CLUTTER_MODES)}"
        )
    lib = library or default_library()
    rob = robot or default_robot()
    rng = np.random.default_rng(seed)
    names = lib.names
    classes = names[:num_objects] + [
        str(c) for c in rng.choice(names, max(0, num_objects - len(names)))
    ]
    rng.shuffle(classes)
    length, width, height = table_size
    table = Table(pose=(0.0, 0.0, 0.0), size=(length, width, height))
    top = table.polygon(inflate=-EDGE_MARGIN)
    objects: list[SceneObject] = []
    footprints: list[Polygon] = []
    counts: dict[str, int] = {}
    for cls in classes:
        counts[cls] = counts.get(cls, 0) + 1
        oid = f"{cls.split('_', 1)[-1].replace('_', '-')}-{counts[cls]}"
        for _ in range(max_tries):
            yaw = _round(rng.uniform(-np.pi, np.pi))
            if clutter == "dense" and footprints and rng.uniform() >= DENSE_NEW_CLUSTER:
                obj = _placed_against(
                    rng, oid, cls, yaw, height, objects[int(rng.integers(len(objects)))], lib
                )
                if obj is None:
                    continue
            else:
                x = _round(rng.uniform(-length / 2, length / 2))
                y = _round(rng.uniform(-width / 2, width / 2))
                obj = _object(oid, cls, x, y, yaw, height)
            fp = object_footprint(obj, lib)
            if top.contains(fp) and all(fp.distance(o) >= OBJECT_CLEARANCE for o in footprints):
                objects.append(obj)
                footprints.append(fp)
                break
        else:
            raise UserInputError(
                f"--objects: cannot place {num_objects} objects on a {length} m x {width} m table; "
                "use fewer objects or a larger table"
            )
    hx, hy = length / 2 + DEFAULT_ROOM_MARGIN, width / 2 + DEFAULT_ROOM_MARGIN
    room = Room(bounds=[(-hx, -hy), (hx, -hy), (hx, hy), (-hx, hy)])
    bounds = room.bounds_polygon()
    assert bounds is not None
    table_poly = table.polygon()
    for _ in range(max_tries):
        x, y = _round(rng.uniform(-hx, hx)), _round(rng.uniform(-hy, hy))
        yaw = _round(rng.uniform(-np.pi, np.pi))
        # The base must also be able to turn on the spot there: its circumscribed circle is
        # clear, so that the first drive never starts boxed in against a wall or the table.
        turn = Point(x, y).buffer(rob.base.circumradius)
        if bounds.contains(turn) and not turn.intersects(table_poly):
            break
    else:  # pragma: no cover - the room is far larger than the base
        raise UserInputError("cannot find a free start pose for the robot")
    return Scene.from_v1(table, objects, RobotStart(start=(x, y, yaw)), room)

"""Checks of a scene's meaning that the schema alone cannot express."""

from __future__ import annotations

from collections import Counter

import numpy as np
import shapely
from shapely import STRtree
from shapely.geometry import MultiPoint, Polygon

from tableclear.errors import UserInputError
from tableclear.robot.model import RobotModel, default_robot
from tableclear.scene.library import ObjectLibrary, default_library
from tableclear.scene.schema import SCENE_FORMAT_V1, Scene, SceneObject, Table

REST_TOLERANCE = 0.005
"""How far (m) an object's lowest point may be from the table top and still rest on it."""
OVERLAP_AREA = 1e-6
"""Footprint intersection area (m^2) above which two objects overlap."""
MAX_OVERLAPS_REPORTED = 3
"""Overlaps reported per object (or table); past it, one line says how many more there are."""
MAX_OVERLAPPING_REPORTED = 50
"""Objects (or tables) reported as overlapping; past it the check stops and says so."""
MAX_OVERLAP_PAIRS = 2_000_000
"""Candidate pairs (bounding boxes that meet) the overlap check may test, about 2 s of work;
a file with more (thousands of objects stacked in one place) is refused before the work."""
_CHUNK = 256


class Overlaps(list[tuple[int, list[int], int]]):
    """:func:`overlapping_pairs`' result; ``stopped``: the scan stopped after
    :data:`MAX_OVERLAPPING_REPORTED` polygons, later ones were not checked."""

    stopped: bool = False


def overlapping_pairs(
    polys: list[Polygon],
    limit: int = MAX_OVERLAPS_REPORTED,
    max_reported: int = MAX_OVERLAPPING_REPORTED,
    max_pairs: int = MAX_OVERLAP_PAIRS,
    what: str = "objects",
) -> Overlaps:
    """Per polygon ``i`` that overlaps earlier ones: ``(i, up to limit earlier j, more)``,
    ``more`` counting its further overlaps. A spatial index (STRtree) keeps this
    near-linear for spread-out polygons; the polygons are queried in chunks, the scan stops
    after ``max_reported`` overlapping polygons (``Overlaps.stopped``), and more than
    ``max_pairs`` candidate pairs (bounding boxes that meet) is refused with a
    :class:`UserInputError` before they are tested: a file of thousands of copies of one
    object costs about what its first ``max_reported`` copies cost."""
    out = Overlaps()
    if len(polys) < 2:
        return out
    arr = np.asarray(polys, dtype=object)
    tree = STRtree(arr)
    pairs = 0
    for start in range(0, len(arr), _CHUNK):
        later, earlier = tree.query(arr[start : start + _CHUNK])
        later = later + start
        keep = earlier < later
        later, earlier = later[keep], earlier[keep]
        pairs += len(later)
        if pairs > max_pairs:
            raise UserInputError(
                f"the {what} are too close together to check for overlaps: more than "
                f"{max_pairs:,} pairs of them have touching bounding boxes (by the first "
                f"{min(start + _CHUNK, len(arr)):,} of {len(arr):,}); spread them out or "
                "split the scene"
            )
        if not len(later):
            continue
        hit = shapely.area(shapely.intersection(arr[later], arr[earlier])) > OVERLAP_AREA
        later, earlier = later[hit], earlier[hit]
        if not len(later):
            continue
        order = np.lexsort((earlier, later))
        later, earlier = later[order], earlier[order]
        starts = np.flatnonzero(np.r_[True, later[1:] != later[:-1]])
        ends = np.r_[starts[1:], len(later)]
        for a, b in zip(starts.tolist(), ends.tolist(), strict=True):
            n = min(b - a, limit)
            out.append((int(later[a]), [int(j) for j in earlier[a : a + n]], int(b - a - n)))
            if len(out) >= max_reported:
                out.stopped = True
                return out
    return out


def _stopped(found: Overlaps, what: str, source: str) -> list[str]:
    if not found.stopped:
        return []
    return [
        f"{source}: {what}: stopped checking for overlaps after {len(found)} overlapping "
        f"{what}; fix those and check again"
    ]


def _more(n: int, what: str) -> str:
    return f" (and {n} more {what})" if n else ""


def object_footprint(obj: SceneObject, library: ObjectLibrary) -> Polygon:
    """The convex footprint of an object's collision shape in the world xy plane."""
    pts = library[obj.class_name].hull_points()
    world = pts @ obj.T_world_object[:3, :3].T + obj.T_world_object[:3, 3]
    hull = MultiPoint(world[:, :2]).convex_hull
    assert isinstance(hull, Polygon)
    return hull


def object_bottom(obj: SceneObject, library: ObjectLibrary) -> float:
    """Height of the lowest point of an object's collision shape, m."""
    pts = library[obj.class_name].hull_points()
    return float((pts @ obj.T_world_object[:3, :3].T + obj.T_world_object[:3, 3])[:, 2].min())


def _duplicates(ids: list[str], field: str, source: str) -> list[str]:
    return [
        f"{source}: {field}: id '{i}' is used {n} times; ids must be unique"
        for i, n in Counter(ids).items()
        if n > 1
    ]


def _object_table(
    scene: Scene, i: int, obj: SceneObject, source: str
) -> tuple[Table | None, str | None]:
    """The table object ``i`` stands on, or None and the message saying why there is none."""
    where = f"{source}: objects[{i}]"
    if obj.table is not None:
        try:
            table = scene.table_by_id(obj.table)
        except KeyError:
            return None, (
                f"{where}.table: '{obj.table}' is not a table of the scene; "
                f"tables: {', '.join(t.id for t in scene.tables)}"
            )
        if table not in scene.tables_under(obj):
            return None, (
                f"{where}.table: object '{obj.id}' at {list(obj.position[:2])} is not on table "
                f"'{obj.table}'; move it onto that table's top or name the table it is on"
            )
        return table, None
    if len(scene.tables) == 1:  # its table (and if it is off it, the checks below say so)
        return scene.tables[0], None
    under = scene.tables_under(obj)
    if len(under) == 1:
        return under[0], None
    if not under:
        return None, (
            f"{where}.position: object '{obj.id}' at {list(obj.position[:2])} is on no table; "
            "move it onto a table's top"
        )
    return None, (
        f"{where}.position: object '{obj.id}' at {list(obj.position[:2])} is over "
        f"{len(under)} tables ({', '.join(t.id for t in under)}); name its table in "
        f"objects[{i}].table"
    )


def _table_problems(scene: Scene, source: str) -> list[str]:
    out = _duplicates([t.id for t in scene.tables], "tables", source)
    polys = [t.polygon() for t in scene.tables]
    found = overlapping_pairs(polys, what="tables")
    for j, earlier, more in found:
        for n, i in enumerate(earlier):
            tail = _more(more, "tables") if n == len(earlier) - 1 else ""
            out.append(
                f"{source}: tables[{j}]: table '{scene.tables[j].id}' overlaps tables[{i}] "
                f"('{scene.tables[i].id}'); move them apart{tail}"
            )
    return out + _stopped(found, "tables", source)


def _object_problems(
    scene: Scene, source: str, lib: ObjectLibrary, capacity: int | None
) -> list[str]:
    out = _duplicates([o.id for o in scene.objects], "objects", source)
    known: list[tuple[int, SceneObject, Polygon]] = []
    for i, obj in enumerate(scene.objects):
        where = f"{source}: objects[{i}]"
        if obj.class_name not in lib:
            out.append(
                f"{where}.class: object '{obj.id}' has unknown class '{obj.class_name}' (not in the object library "
                f"{lib.source}); known classes: {', '.join(lib.names)}"
            )
            continue
        slots = lib[obj.class_name].tray_slots
        if capacity is not None and slots > capacity:
            out.append(
                f"{where}.class: a '{obj.class_name}' takes {slots} tray slots, the tray holds "
                f"{capacity}; raise robot.tray_slots (or the robot file's tray.slots)"
            )
        table, problem = _object_table(scene, i, obj, source)
        if table is None:
            out.append(str(problem))
            continue
        top = "the table top" if len(scene.tables) == 1 else f"the top of table '{table.id}'"
        bottom = object_bottom(obj, lib)
        if abs(bottom - table.top_height) > REST_TOLERANCE:
            out.append(
                f"{where}.position: object '{obj.id}' does not rest on {top}: its lowest point is at "
                f"z = {bottom:.4f} m, the top at z = {table.top_height:.4f} m"
            )
        fp = object_footprint(obj, lib)
        if not table.polygon().buffer(1e-6).contains(fp):
            out.append(
                f"{where}.position: object '{obj.id}' at {list(obj.position[:2])} overhangs {top}; "
                "move it inside the table's outline"
            )
        known.append((i, obj, fp))
    found = overlapping_pairs([fp for _, _, fp in known])
    for k, earlier, more in found:
        i, obj, _ = known[k]
        for n, e in enumerate(earlier):
            j, other, _ = known[e]
            tail = _more(more, "objects") if n == len(earlier) - 1 else ""
            out.append(
                f"{source}: objects[{i}]: object '{obj.id}' overlaps objects[{j}] "
                f"('{other.id}'){tail}"
            )
    return out + _stopped(found, "objects", source)


def _blockers(scene: Scene) -> list[tuple[str, Polygon]]:
    """What the base's footprint must not touch: every table and obstacle (all heights)."""
    single = len(scene.tables) == 1 and scene.format == SCENE_FORMAT_V1
    out = [("the table" if single else f"table '{t.id}'", t.polygon()) for t in scene.tables]
    for k, ob in enumerate(scene.obstacles):
        name = f"room.obstacles[{k}]" if scene.format == SCENE_FORMAT_V1 else f"obstacle '{ob.id}'"
        out.append((name, ob.shape()))
    return out


def _pose_problems(
    scene: Scene, rob: RobotModel, pose: tuple[float, float, float], where: str
) -> list[str]:
    """A base pose whose footprint is not clear of the tables, obstacles and walls."""
    out: list[str] = []
    foot = rob.base.footprint_polygon(*pose)
    for name, poly in _blockers(scene):
        if foot.intersects(poly):
            out.append(f"{where}: the base at {list(pose)} collides with {name}")
    bounds = scene.room.bounds_polygon() if scene.room is not None else None
    if bounds is not None and not bounds.contains(foot):
        out.append(f"{where}: the base at {list(pose)} is not inside room.bounds")
    return out


def _dropoff_problems(scene: Scene, source: str, rob: RobotModel) -> list[str]:
    out = _duplicates([d.id for d in scene.dropoffs], "dropoffs", source)
    clear: list[int] = []
    for i, d in enumerate(scene.dropoffs):
        problems = _pose_problems(scene, rob, d.pose, f"{source}: dropoffs[{i}].pose")
        out += [f"{p}; move drop-off '{d.id}' to free floor" for p in problems]
        if not problems:
            clear.append(i)
    if clear:
        from tableclear.costs.navigation import NavWorld  # the navigation model decides

        world = NavWorld.of(scene, rob)
        poses = np.array([scene.dropoffs[i].pose for i in clear])
        dock, _, ok = world.docking(poses)
        start = world.start_point(np.asarray(scene.robot.start, dtype=np.float64))
        linked = world.connected(dock, start) & ok
        for i, reach, docked in zip(clear, linked, ok, strict=True):
            d = scene.dropoffs[i]
            if not docked:
                out.append(
                    f"{source}: dropoffs[{i}].pose: the base cannot reach drop-off '{d.id}' at "
                    f"{list(d.pose)}: it can neither turn there nor drive straight in along its "
                    "heading; give it more free floor or turn the pose"
                )
            elif not reach:
                out.append(
                    f"{source}: dropoffs[{i}].pose: drop-off '{d.id}' at {list(d.pose)} is cut off "
                    "from the robot's start by tables, obstacles or walls; move it or clear a way"
                )
    return out


def scene_problems(
    scene: Scene,
    source: str = "<scene>",
    library: ObjectLibrary | None = None,
    robot: RobotModel | None = None,
) -> list[str]:
    """Every semantic problem of a scene, one message each (empty when the scene is valid)."""
    lib = library or default_library()
    rob = robot or default_robot()
    out = _table_problems(scene, source)
    out += _duplicates([o.id for o in scene.obstacles], "obstacles", source)
    out += _object_problems(scene, source, lib, scene.tray_capacity(rob.tray.slots))
    out += _pose_problems(scene, rob, scene.robot.start, f"{source}: robot.start")
    out += _dropoff_problems(scene, source, rob)
    return out


def check_scene(
    scene: Scene,
    source: str = "<scene>",
    library: ObjectLibrary | None = None,
    robot: RobotModel | None = None,
) -> Scene:
    """Return ``scene`` unchanged if valid.

    Raises
    ------
    UserInputError
        With every problem found by :func:`scene_problems`.
    """
    problems = scene_problems(scene, source, library, robot)
    if problems:
        raise UserInputError(*problems)
    return scene

"""The scene file formats ``tableclear-scene/1`` and ``/2`` (YAML or JSON) and the one model
both read into, :class:`Scene`.

A ``/1`` file has one table, full-height room obstacles, no drop-off and an unlimited tray; a
``/2`` file has tables, drop-offs, obstacles with heights and a tray capacity. A scene
remembers the version it was read or made in and writes that version back;
:meth:`Scene.migrated` gives its ``/2`` form. See ``docs/scene-format.md``.
"""

from __future__ import annotations

import json
import os
import re
from pathlib import Path
from typing import Any, Literal

import yaml
from pydantic import Field, model_validator
from shapely.geometry import Point

from tableclear._files import (
    EXPONENT_FLOAT,
    BadText,
    parse_yaml,
    read_text,
    validate_file_data,
)
from tableclear._io import atomic_write_text
from tableclear.errors import UserInputError
from tableclear.scene.elements import (
    QUATERNION_TOLERANCE,
    V1_TABLE_ID,
    Dropoff,
    Obstacle,
    Pose2D,
    Quat,
    RobotStart,
    Room,
    SceneObject,
    Table,
    TraySlots,
    Vec2,
    Vec3,
    _Model,
    v1_obstacle_id,
)

SCENE_FORMAT_V1 = "tableclear-scene/1"
SCENE_FORMAT_V2 = "tableclear-scene/2"
SCENE_FORMATS = (SCENE_FORMAT_V1, SCENE_FORMAT_V2)
SCENE_FORMAT = SCENE_FORMAT_V2
"""The newest scene format."""
ON_TABLE_TOLERANCE = 0.005
"""How far (m) outside a table's outline an object's position may be and still be over it."""
MAX_OBJECTS = 10_000
"""Most objects (and, separately, tables, drop-offs or obstacles) a scene may hold; raise it
with the environment variable ``TABLECLEAR_MAX_OBJECTS``. Costs grow with objects times base
poses: far below this cap, a plan takes minutes."""
MAX_OBJECTS_ENV = "TABLECLEAR_MAX_OBJECTS"


class _NoAliasDumper(yaml.SafeDumper):
    """Writes shared values out in full: scene files never hold YAML anchors or aliases."""

    def ignore_aliases(self, data: Any) -> bool:
        return True


# Quote strings such as "1e5" that the reader takes for numbers.
_NoAliasDumper.add_implicit_resolver(
    "tag:yaml.org,2002:float", EXPONENT_FLOAT, list("-+0123456789.")
)


def max_objects() -> int:
    """:data:`MAX_OBJECTS`, or ``TABLECLEAR_MAX_OBJECTS`` when it is set."""
    env = os.environ.get(MAX_OBJECTS_ENV)
    if not env:
        return MAX_OBJECTS
    try:
        n = int(env)
    except ValueError:
        n = 0
    if n < 1:
        raise UserInputError(f"{MAX_OBJECTS_ENV}={env!r}: must be an integer >= 1")
    return n


def _count_problems(data: dict[str, Any], source: str) -> list[str]:
    cap = max_objects()
    out = []
    for key in ("objects", "tables", "dropoffs", "obstacles"):
        items = data.get(key)
        if isinstance(items, list) and len(items) > cap:
            out.append(
                f"{source}: {key}: {len(items):,} items, more than the cap of {cap:,}; split "
                f"the scene, or raise the cap with {MAX_OBJECTS_ENV}=<n> (docs/errors.md)"
            )
    return out


__all__ = [
    "ON_TABLE_TOLERANCE",
    "QUATERNION_TOLERANCE",
    "SCENE_FORMAT",
    "SCENE_FORMATS",
    "SCENE_FORMAT_V1",
    "SCENE_FORMAT_V2",
    "Dropoff",
    "Obstacle",
    "Pose2D",
    "Quat",
    "RobotStart",
    "Room",
    "Scene",
    "SceneObject",
    "Table",
    "TraySlots",
    "Vec2",
    "Vec3",
    "parse_scene",
    "read_scene",
]


class _SceneFileV1(_Model):
    """The ``tableclear-scene/1`` file, exactly: one table, objects, robot start, room."""

    format: Literal["tableclear-scene/1"]
    table: Table
    objects: list[SceneObject]
    robot: RobotStart
    room: Room | None = None


_V2_ONLY = "is a tableclear-scene/2 field; set format: tableclear-scene/2 to use it"


def _v1_form_problems(data: dict[str, Any], source: str) -> list[str]:
    """Fields of ``/2`` that a ``/1`` file carries (its strict schema would drop them)."""
    out: list[str] = []
    table = data.get("table")
    if isinstance(table, dict) and "id" in table:
        out.append(f"{source}: table.id: {_V2_ONLY} (value: {json.dumps(table['id'])})")
    objects = data.get("objects")
    for i, o in enumerate(objects if isinstance(objects, list) else []):
        if isinstance(o, dict) and "table" in o:
            out.append(
                f"{source}: objects[{i}].table: {_V2_ONLY} (value: {json.dumps(o['table'])})"
            )
    robot = data.get("robot")
    if isinstance(robot, dict) and "tray_slots" in robot:
        shown = json.dumps(robot["tray_slots"], default=str)
        out.append(f"{source}: robot.tray_slots: {_V2_ONLY} (value: {shown})")
    for key in ("tables", "dropoffs", "obstacles"):
        if key in data:
            out.append(f"{source}: {key}: {_V2_ONLY}")
    return out


def _v2_form_problems(data: dict[str, Any], source: str) -> list[str]:
    """``/1`` fields in a ``/2`` file, with what to write instead."""
    out: list[str] = []
    if "table" in data:
        out.append(
            f"{source}: table: is the tableclear-scene/1 form; "
            "write 'tables: [{id: ..., pose: ..., size: ...}]'"
        )
    room = data.get("room")
    if isinstance(room, dict) and "obstacles" in room:
        out.append(
            f"{source}: room.obstacles: is the tableclear-scene/1 form; list each obstacle "
            "under the top-level 'obstacles' as {id: ..., polygon: [[x, y], ...], height: ...}"
        )
    return out


class Scene(_Model):
    """A scene, the planner's input: tables, drop-offs, obstacles, objects, robot, room.

    ``format`` is the version the scene was read or made in, and the one :meth:`save` writes.
    Code may still build a scene in the ``/1`` form (``table=...``, obstacles in
    ``room.obstacles``); it is stored in this one model either way.
    """

    format: Literal["tableclear-scene/1", "tableclear-scene/2"]
    tables: list[Table] = Field(min_length=1)
    dropoffs: list[Dropoff] = Field(default_factory=list)
    obstacles: list[Obstacle] = Field(default_factory=list)
    objects: list[SceneObject]
    robot: RobotStart
    room: Room | None = None

    @model_validator(mode="before")
    @classmethod
    def _from_v1_form(cls, data: object) -> object:
        if not isinstance(data, dict) or "table" not in data or "tables" in data:
            return data
        if data.get("format") != SCENE_FORMAT_V1:
            return data  # the schema then refuses 'table' (a /2 scene lists its tables)
        out = {k: v for k, v in data.items() if k != "table"}
        out["tables"] = [data["table"]]
        room = data.get("room")
        polygons: list[Any] = []
        if isinstance(room, Room):
            polygons = list(room.obstacles)
            out["room"] = Room(bounds=room.bounds)
        elif isinstance(room, dict):
            polygons = list(room.get("obstacles", []))
            out["room"] = {k: v for k, v in room.items() if k != "obstacles"}
        out["obstacles"] = [
            {"id": v1_obstacle_id(i), "polygon": p} for i, p in enumerate(polygons)
        ] + list(data.get("obstacles", []))
        return out

    @model_validator(mode="after")
    def _room_has_bounds_only(self) -> Scene:
        if self.room is not None and self.room.obstacles:
            raise ValueError(
                "room.obstacles is the tableclear-scene/1 form; list obstacles in 'obstacles'"
            )
        return self

    @classmethod
    def from_v1(
        cls,
        table: Table,
        objects: list[SceneObject],
        robot: RobotStart,
        room: Room | None = None,
    ) -> Scene:
        """A ``tableclear-scene/1`` scene from its parts; ``room.obstacles`` become full-height
        obstacles (ids ``obstacle-1``, ...)."""
        return cls.model_validate(
            {
                "format": SCENE_FORMAT_V1,
                "table": table,
                "objects": objects,
                "robot": robot,
                "room": room,
            }
        )

    # -- tables -------------------------------------------------------------------------------

    @property
    def table(self) -> Table:
        """The scene's table, when it has exactly one (every ``/1`` scene).

        Raises
        ------
        ValueError
            When the scene has several tables: use :attr:`tables` or :meth:`table_of`.
        """
        if len(self.tables) != 1:
            raise ValueError(
                f"the scene has {len(self.tables)} tables; use scene.tables or "
                "scene.table_of(object)"
            )
        return self.tables[0]

    def table_by_id(self, table_id: str) -> Table:
        """The table with id ``table_id``."""
        for t in self.tables:
            if t.id == table_id:
                return t
        raise KeyError(table_id)

    def tables_under(self, obj: SceneObject) -> list[Table]:
        """The tables whose top the object's position is over (within the tolerance)."""
        p = Point(obj.position[0], obj.position[1])
        return [t for t in self.tables if t.polygon().distance(p) <= ON_TABLE_TOLERANCE]

    def table_of(self, obj: SceneObject | str) -> Table:
        """The table an object (or object id) stands on: its ``table`` if named, else the
        scene's only table, else the one whose top it is over.

        Raises
        ------
        UserInputError
            When the named table does not exist, or the object is over no table or several.
        """
        o = self.object(obj) if isinstance(obj, str) else obj
        if o.table is not None:
            try:
                return self.table_by_id(o.table)
            except KeyError:
                raise UserInputError(
                    f"object '{o.id}': table '{o.table}' is not a table of the scene "
                    f"(tables: {', '.join(t.id for t in self.tables)})"
                ) from None
        if len(self.tables) == 1:
            return self.tables[0]
        under = self.tables_under(o)
        if len(under) != 1:
            where = "no table" if not under else f"{len(under)} tables"
            raise UserInputError(
                f"object '{o.id}' at {list(o.position[:2])} is over {where}; "
                "place it on one table's top or name its table"
            )
        return under[0]

    def table_index(self, obj: SceneObject | str) -> int:
        """Index in :attr:`tables` of the table the object stands on."""
        return self.tables.index(self.table_of(obj))

    # -- objects, drop-offs, tray -------------------------------------------------------------

    def object(self, object_id: str) -> SceneObject:
        """The object with id ``object_id``."""
        for o in self.objects:
            if o.id == object_id:
                return o
        raise KeyError(object_id)

    def tray_capacity(self, robot_slots: TraySlots) -> int | None:
        """Slots on the tray for this scene (None: unlimited), given the robot's ``tray.slots``.

        A ``/1`` scene is always unlimited; a ``/2`` scene's ``robot.tray_slots`` overrides
        the robot's.
        """
        if self.format == SCENE_FORMAT_V1:
            return None
        slots = self.robot.tray_slots if self.robot.tray_slots is not None else robot_slots
        return None if slots == "unlimited" else slots

    # -- versions and files -------------------------------------------------------------------

    def migrated(self) -> Scene:
        """The scene in the ``/2`` format, with the same meaning (a ``/1`` scene's unlimited
        tray is written out as ``tray_slots: unlimited``)."""
        if self.format == SCENE_FORMAT_V2:
            return self
        robot = self.robot.model_copy(update={"tray_slots": "unlimited"})
        return self.model_copy(update={"format": SCENE_FORMAT_V2, "robot": robot})

    def v1_problems(self) -> list[str]:
        """Why the scene cannot be written as ``tableclear-scene/1`` (empty when it can)."""
        out: list[str] = []
        if len(self.tables) != 1:
            out.append(f"it has {len(self.tables)} tables (/1 has exactly one)")
        elif self.tables[0].id != V1_TABLE_ID:
            out.append(f"its table's id is '{self.tables[0].id}' (/1 has no table ids)")
        if self.dropoffs:
            out.append(f"it has {len(self.dropoffs)} drop-offs")
        for i, ob in enumerate(self.obstacles):
            if ob.height is not None or ob.id != v1_obstacle_id(i):
                out.append(f"obstacle '{ob.id}' has a height or a named id")
                break
        if any(o.table is not None for o in self.objects):
            out.append("objects name their tables")
        if self.robot.tray_slots is not None:
            out.append("robot.tray_slots is set")
        return out

    def to_dict(self) -> dict[str, Any]:
        """Plain data (lists, floats, strings) in the file's key names and order, in the
        scene's format.

        Raises
        ------
        ValueError
            When a ``/1`` scene has been given what ``/1`` cannot express.
        """
        if self.format == SCENE_FORMAT_V2:
            return self.model_dump(
                mode="json", by_alias=True, exclude_none=True, exclude={"room": {"obstacles"}}
            )
        problems = self.v1_problems()
        if problems:
            raise ValueError(
                "cannot write the scene as tableclear-scene/1: "
                + "; ".join(problems)
                + "; write scene.migrated() (tableclear-scene/2)"
            )
        out: dict[str, Any] = {
            "format": SCENE_FORMAT_V1,
            "table": self.tables[0].model_dump(mode="json", exclude={"id"}),
            "objects": [
                o.model_dump(mode="json", by_alias=True, exclude_none=True) for o in self.objects
            ],
            "robot": self.robot.model_dump(mode="json", exclude_none=True),
        }
        if self.room is not None or self.obstacles:
            room = (self.room or Room()).model_dump(mode="json", exclude_none=True)
            room["obstacles"] = [[list(v) for v in ob.polygon] for ob in self.obstacles]
            out["room"] = room
        return out

    def to_yaml(self) -> str:
        """The scene as YAML text; floats keep their exact value, so a round trip is lossless."""
        return yaml.dump(
            self.to_dict(),
            Dumper=_NoAliasDumper,
            sort_keys=False,
            default_flow_style=None,
            width=100,
        )

    def save(self, path: str | Path) -> Path:
        """Write the scene (YAML, or JSON for a ``.json`` path) atomically, in its format."""
        p = Path(path)
        text = (
            json.dumps(self.to_dict(), indent=2) + "\n" if p.suffix == ".json" else self.to_yaml()
        )
        return atomic_write_text(p, text)


def parse_scene(data: object, source: str = "<scene>") -> Scene:
    """Validate plain data (either format) against the schema; errors name ``source``, the
    field and the value.

    Raises
    ------
    UserInputError
        One message per schema violation.
    """
    if not isinstance(data, dict):
        raise UserInputError(
            f"{source}: expected a mapping with a 'format' key, got {type(data).__name__}"
        )
    if problems := _count_problems(data, source):
        raise UserInputError(*problems)
    fmt = data.get("format")
    if fmt == SCENE_FORMAT_V1:
        problems = _v1_form_problems(data, source)
        if problems:
            raise UserInputError(*problems)
        v1 = validate_file_data(_SceneFileV1, data, SCENE_FORMAT_V1, source)
        return Scene.from_v1(v1.table, v1.objects, v1.robot, v1.room)
    if fmt == SCENE_FORMAT_V2:
        problems = _v2_form_problems(data, source)
        if problems:
            raise UserInputError(*problems)
        return validate_file_data(Scene, data, SCENE_FORMAT_V2, source)
    raise UserInputError(
        f"{source}: format: expected '{SCENE_FORMAT_V1}' or '{SCENE_FORMAT_V2}', got {fmt!r}"
    )


_CLASS_KEY = re.compile(r"""(?:^|[\s{,])["']?class["']?\s*:""")


def read_scene(path: str | Path) -> Scene:
    """Read a scene file (YAML or JSON) and check its schema; see :func:`load_scene`.

    A file with more ``class:`` keys than :func:`max_objects` is refused before it is
    parsed: YAML reading costs about 10 µs a node even over libyaml (the pure-Python
    fallback, about 50), so a 44 MB scene of 388,361 objects would take a minute just to
    be read; the reader's node cap bounds the rest (``docs/errors.md``).
    """
    text = read_text(path, "scene file")
    cap = max_objects()
    if text.count("class") > cap and (n := len(_CLASS_KEY.findall(text))) > cap:
        raise UserInputError(
            f"{path}: objects: about {n:,} objects ('class' keys), more than the cap of "
            f"{cap:,}; split the scene, or raise the cap with {MAX_OBJECTS_ENV}=<n> "
            "(docs/errors.md)"
        )
    try:
        data = parse_yaml(text)
    except BadText as exc:
        raise UserInputError(f"{path}: {exc}") from None
    return parse_scene(data, str(path))

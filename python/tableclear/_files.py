"""Reading tableclear's YAML and JSON files with errors that name the file, the field and the value.

Every user file goes through this module, which treats its bytes as hostile: a size cap per
kind of file (``TABLECLEAR_MAX_FILE_MB`` raises it), UTF-8 only, a nesting-depth cap, a cap
on the nodes of a YAML file and on what its aliases expand to, no alias cycles, no
duplicate keys, and no integer longer than :data:`MAX_INT_DIGITS` digits. Each violation
is a :class:`UserInputError` naming the file (and the line where one is known); see
``docs/errors.md``.

YAML is parsed by libyaml's C parser, which PyYAML's wheels ship, with PyYAML's
pure-Python parser as the fallback (:data:`LOADERS`); the checks run in Python over the
parser's events either way (``benchmarks/yaml_read.py`` times both).
"""

from __future__ import annotations

import gc
import json
import os
import re
from collections.abc import Iterator
from pathlib import Path
from typing import IO, Any, ClassVar, TypeVar

import yaml
from pydantic import BaseModel, ValidationError

from tableclear.errors import UserInputError

M = TypeVar("M", bound=BaseModel)

MAX_FILE_MB_ENV = "TABLECLEAR_MAX_FILE_MB"
"""Environment variable: a size cap in MB for every file kind (overrides :data:`MAX_FILE_MB`)."""

MAX_FILE_MB: dict[str, float] = {
    "scene file": 16,
    "robot file": 4,
    "camera rig file": 4,
    "detector file": 4,
    "problem file": 1024,
    "plan file": 1024,
    "demo report": 64,
    "TSPLIB file": 1024,
}
"""Default size cap per kind of file, MB; kinds not listed get :data:`DEFAULT_MAX_FILE_MB`."""

DEFAULT_MAX_FILE_MB = 256.0
MAX_STREAM_LINE_MB = 16.0
"""Cap on one line of a JSON Lines detection stream, MB (``TABLECLEAR_MAX_FILE_MB`` too)."""

MAX_DEPTH = 64
"""Deepest nesting of lists and mappings accepted in a YAML or JSON file."""

MAX_ALIAS_NODES = 100_000
"""Most nodes YAML aliases may add to a file (a billion-laughs file would add 10**9)."""

MAX_INT_DIGITS = 64
"""Longest integer literal accepted (a 64-bit integer has at most 20 digits)."""

MAX_YAML_NODES = 600_000
"""Most nodes (scalars, lists, mappings) in one YAML file. Reading costs per node more than
per byte (about 12 µs a node with libyaml on a slow machine): a flat list of 8 million
``0,`` fits in 16 MB and would take minutes, while this cap refuses any file within about
8 s. A scene of 10,000 objects (the object cap) has 160,000 nodes; each table, drop-off
or obstacle adds 10 to 20."""


class BadText(ValueError):
    """A problem found while decoding or parsing text; ``line`` is 1-based, when known."""

    def __init__(self, msg: str, line: int | None = None, detail: str | None = None) -> None:
        self.msg = msg
        self.line = line
        self.detail = detail or msg
        super().__init__(msg if line is None else f"line {line}: {msg}")


def _field_path(loc: tuple[int | str, ...]) -> str:
    out = ""
    for part in loc:
        if isinstance(part, int):
            out += f"[{part}]"
        else:
            out += ("." if out else "") + part
    return out or "(top level)"


def validate_file_data(model: type[M], data: object, fmt: str, source: str) -> M:
    """Validate plain data read from a file against ``model``; ``fmt`` is the expected format.

    Raises
    ------
    UserInputError
        One message per violation, each naming ``source``, the field and the value.
    """
    if not isinstance(data, dict):
        raise UserInputError(
            f"{source}: expected a mapping with a 'format' key, got {type(data).__name__}"
        )
    got = data.get("format")
    if got != fmt:
        raise UserInputError(f"{source}: format: expected '{fmt}', got {_shown(got)}")
    try:
        return model.model_validate(data)
    except ValidationError as exc:
        msgs = []
        for err in exc.errors():
            text = err["msg"].removeprefix("Value error, ")
            msgs.append(
                f"{source}: {_field_path(err['loc'])}: {text} (value: {_shown(err.get('input'))})"
            )
        raise UserInputError(*msgs) from None


def _shown(value: object) -> str:
    """A short JSON-ish rendering of a value for an error message (never a huge string)."""
    if isinstance(value, dict):
        return "{...}"
    if isinstance(value, list | tuple) and len(value) > 8:
        return f"[... {len(value)} items]"
    try:
        shown = json.dumps(value, default=str)
    except (ValueError, RecursionError):
        shown = "..."
    return shown if len(shown) <= 80 else shown[:77] + "..."


# -- bytes ---------------------------------------------------------------------------------


def max_bytes(what: str) -> int:
    """The size cap of a kind of file, bytes: ``TABLECLEAR_MAX_FILE_MB`` or the default."""
    env = os.environ.get(MAX_FILE_MB_ENV)
    if env:
        try:
            mb = float(env)
        except ValueError:
            mb = float("nan")
        if not (mb > 0 and mb < 1e9):
            raise UserInputError(
                f"{MAX_FILE_MB_ENV}={env!r}: must be a size in MB > 0, for example 2048"
            )
    else:
        mb = MAX_FILE_MB.get(what, DEFAULT_MAX_FILE_MB)
    return int(mb * 1e6)


def _too_big(source: object, what: str, size: int, cap: int) -> UserInputError:
    return UserInputError(
        f"{source}: the {what} is {size / 1e6:.1f} MB, more than the cap of {cap / 1e6:g} MB; "
        f"if it is right, raise the cap with {MAX_FILE_MB_ENV}=<MB> (docs/errors.md)"
    )


def read_bytes(path: str | os.PathLike[str], what: str) -> bytes:
    """The bytes of a file, refused past the size cap of its kind without reading them all."""
    p = Path(path)
    cap = max_bytes(what)
    try:
        with p.open("rb") as f:
            size = os.fstat(f.fileno()).st_size
            if size > cap:
                raise _too_big(p, what, size, cap)
            data = f.read(cap + 1)  # a growing file or a pipe: read no more than the cap
    except OSError as exc:
        raise UserInputError(f"{p}: cannot read the {what}: {exc.strerror or exc}") from None
    if len(data) > cap:
        raise _too_big(p, what, len(data), cap)
    return data


def decode_utf8(data: bytes) -> str:
    """Decode UTF-8 (a leading byte-order mark is allowed); :class:`BadText` otherwise."""
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        line = data.count(b"\n", 0, exc.start) + 1
        raise BadText(
            f"not a text file (byte 0x{data[exc.start]:02x} at offset {exc.start}); "
            "tableclear reads UTF-8 text only",
            line,
        ) from None


def read_text(path: str | os.PathLike[str], what: str) -> str:
    """A file's text: size-capped and UTF-8, or a :class:`UserInputError` naming it."""
    data = read_bytes(path, what)
    try:
        return decode_utf8(data)
    except BadText as exc:
        raise UserInputError(f"{path}: {exc.msg}") from None


# -- YAML ----------------------------------------------------------------------------------


class _StrictResolver(yaml.resolver.Resolver):
    """PyYAML's resolver plus YAML 1.2 exponent floats (see :data:`EXPONENT_FLOAT`)."""


# YAML 1.2 floats: PyYAML (YAML 1.1) reads 1e9 and 1e-3 as strings; they are numbers.
EXPONENT_FLOAT = re.compile(r"^[-+]?(?:[0-9][0-9_]*(?:\.[0-9_]*)?|\.[0-9_]+)[eE][-+]?[0-9]+$")
"""Floats such as ``1e9`` that YAML 1.1 reads as strings; writers must quote such strings."""
_StrictResolver.add_implicit_resolver(
    "tag:yaml.org,2002:float", EXPONENT_FLOAT, list("-+0123456789.")
)


class _Strict(yaml.composer.Composer, yaml.constructor.SafeConstructor, _StrictResolver):
    """The checks of the strict loaders, over whichever parser gives them events: a depth
    cap, a cap on nodes and on what aliases add, no cycles, unique keys and sane integers.

    Aliases are allowed because PyYAML writes them for data that shares a list (``yaml.dump``
    of two tables with the same size list gives ``&id001`` and ``*id001``); what they expand
    to is counted, so a billion-laughs chain is refused after :data:`MAX_ALIAS_NODES` nodes
    instead of being expanded later by a validator.

    Composing stays in Python (this class) with either parser: libyaml's own composer
    recurses in C without a depth check, and the checks below must see every event.
    """

    def __init__(self) -> None:
        yaml.composer.Composer.__init__(self)
        yaml.constructor.SafeConstructor.__init__(self)
        _StrictResolver.__init__(self)
        self._depth = 0
        self._nodes = 0
        self._max_nodes = max_yaml_nodes()
        self._alias_nodes = 0
        self._expanded = 0  # nodes so far, counting what aliases expand to
        self._deepest = 0  # the deepest level reached within the node being composed
        self._sizes: dict[int, tuple[int, int]] = {}  # id(anchored node) -> (size, height)

    def compose_node(self, parent: Any, index: Any) -> Any:
        # Per node: the depth, the node count, and the running count of nodes including what
        # aliases expand to (``_expanded``). (expanded size, height) are kept for anchored
        # nodes only, the ones an alias can name; sizes and heights come from the counters,
        # so the common node costs a few additions (reading is Python-bound per node).
        event: Any = self.peek_event()  # type: ignore[attr-defined]
        mark = event.start_mark  # its line is counted from 0
        if isinstance(event, yaml.AliasEvent):
            target = self.anchors.get(event.anchor)
            if target is not None and id(target) not in self._sizes:
                raise BadText(
                    f"YAML alias *{event.anchor} is inside its own anchor (a cycle)",
                    mark.line + 1,
                )
            node = super().compose_node(parent, index)  # an undefined alias: ComposerError
            size, height = self._sizes[id(node)]
            self._alias_nodes += size
            self._expanded += size
            if self._alias_nodes > MAX_ALIAS_NODES:
                raise BadText(
                    f"YAML aliases expand to more than {MAX_ALIAS_NODES:,} nodes (an alias "
                    "bomb?); write the values out",
                    mark.line + 1,
                )
            if self._depth + height > MAX_DEPTH:
                raise BadText(
                    f"nested more than {MAX_DEPTH} levels deep (through aliases)",
                    mark.line + 1,
                )
            if self._depth + height > self._deepest:
                self._deepest = self._depth + height
            return node
        self._nodes += 1
        if self._nodes > self._max_nodes:
            raise BadText(_nodes_msg(self._max_nodes), mark.line + 1)
        depth = self._depth = self._depth + 1
        if depth > MAX_DEPTH:
            raise BadText(f"nested more than {MAX_DEPTH} levels deep", mark.line + 1)
        outer_deepest = self._deepest
        self._deepest = depth
        before = self._expanded
        self._expanded += 1
        try:
            node = super().compose_node(parent, index)
        finally:
            self._depth = depth - 1
        if event.anchor is not None:
            self._sizes[id(node)] = (self._expanded - before, self._deepest - depth + 1)
        if outer_deepest > self._deepest:
            self._deepest = outer_deepest
        return node

    def construct_mapping(self, node: Any, deep: bool = False) -> Any:
        seen: dict[Any, int] = {}
        if isinstance(node, yaml.MappingNode):
            for key_node, _ in node.value:
                if (
                    not isinstance(key_node, yaml.ScalarNode)
                    or key_node.tag == "tag:yaml.org,2002:merge"
                ):
                    continue  # unhashable keys (SafeConstructor names them), merge keys
                key = self.construct_object(key_node)
                line = key_node.start_mark.line + 1
                try:
                    first = seen.get(key)
                except TypeError:
                    continue
                if first is not None:
                    raise BadText(
                        f"duplicate key {_shown(key)} (first on line {first}); give each key once",
                        line,
                    )
                seen[key] = line
        return super().construct_mapping(node, deep=deep)

    def construct_yaml_int(self, node: Any) -> int:
        value = str(node.value)
        if len(value) > MAX_INT_DIGITS:  # count only then: a scalar may be megabytes long
            digits = sum(map(str.isdigit, value))
            if digits > MAX_INT_DIGITS:
                raise BadText(_int_msg(digits), node.start_mark.line + 1)
        result: int = super().construct_yaml_int(node)
        return result

    yaml_constructors: ClassVar[
        dict[Any, Any]
    ] = {  # what add_constructor would do (its stub wants a stock loader)
        **yaml.constructor.SafeConstructor.yaml_constructors,
        "tag:yaml.org,2002:int": construct_yaml_int,
    }


class _StrictLoader(yaml.reader.Reader, yaml.scanner.Scanner, yaml.parser.Parser, _Strict):
    """The strict loader over PyYAML's pure-Python reader, scanner and parser (the fallback:
    about 4x slower than :class:`_CStrictLoader`, see ``benchmarks/yaml_read.py``)."""

    def __init__(self, stream: str) -> None:
        yaml.reader.Reader.__init__(self, stream)
        yaml.scanner.Scanner.__init__(self)
        yaml.parser.Parser.__init__(self)
        _Strict.__init__(self)


LOADERS: dict[str, type[_Strict]] = {"python": _StrictLoader}
"""The strict loaders by parser: ``"libyaml"`` (when PyYAML has it) and ``"python"``."""

try:
    from yaml._yaml import CParser  # what yaml.cyaml re-exports
except ImportError:  # a PyYAML built without libyaml: the pure-Python parser does it all
    pass
else:

    class _CStrictLoader(_Strict, CParser):
        """The strict loader over libyaml's C scanner and parser (PyYAML's wheels ship it).

        ``_Strict`` comes first so that its Python composer, not CParser's C one, builds
        the nodes: CParser then only turns text into events.
        """

        def __init__(self, stream: str) -> None:
            CParser.__init__(self, stream)
            _Strict.__init__(self)

    LOADERS["libyaml"] = _CStrictLoader

LOADER: type[_Strict] = LOADERS.get("libyaml", _StrictLoader)
"""The loader :func:`parse_yaml` uses: libyaml's when there is one."""


def max_yaml_nodes() -> int:
    """The node cap of one YAML file: :data:`MAX_YAML_NODES`, raised in proportion when
    ``TABLECLEAR_MAX_FILE_MB`` lifts the size caps above the scene's 16 MB."""
    env = os.environ.get(MAX_FILE_MB_ENV)
    if not env:
        return MAX_YAML_NODES
    scale = max_bytes("scene file") / (MAX_FILE_MB["scene file"] * 1e6)
    return max(MAX_YAML_NODES, int(MAX_YAML_NODES * scale))


def _nodes_msg(cap: int) -> str:
    return (
        f"more than {cap:,} YAML nodes (values, lists and mappings); no tableclear file "
        f"needs that many: split it, or raise the cap with {MAX_FILE_MB_ENV}=<MB> "
        "(docs/errors.md)"
    )


def _int_msg(digits: int) -> str:
    return (
        f"an integer of {digits} digits is out of range (at most {MAX_INT_DIGITS} digits); "
        "no tableclear number is that large"
    )


_NON_PRINTABLE = yaml.reader.Reader.NON_PRINTABLE


def parse_yaml(text: str) -> object:
    """Parse YAML text with the strict loader (:data:`LOADER`); :class:`BadText` on any
    problem."""
    bad = _NON_PRINTABLE.search(text)  # what PyYAML's reader checks first, libyaml's later
    if bad is not None:
        raise BadText(
            _char_msg(ord(bad.group()), bad.start()), text.count("\n", 0, bad.start()) + 1
        )
    loader: _Strict | None = None
    # The cyclic garbage collector would walk the growing node tree again and again (it
    # doubles the time of a large scene); parsing makes no cycles, so it waits till the end.
    gc_was_enabled = gc.isenabled()
    gc.disable()
    try:
        loader = LOADER(text)  # type: ignore[call-arg]
        return loader.get_single_data()
    except yaml.reader.ReaderError as exc:
        line = text.count("\n", 0, exc.position) + 1
        raise BadText(_char_msg(exc.character, exc.position), line) from None
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        at = mark.line + 1 if mark is not None else None
        problem = getattr(exc, "problem", None) or exc
        if str(problem) == "exceeded maximum nesting depth":  # libyaml's own cap, 1000
            raise BadText(f"nested more than {MAX_DEPTH} levels deep", at) from None
        raise BadText(f"not valid YAML: {problem}", at) from None
    except RecursionError:  # belt and braces: the depth cap should come first
        raise BadText(f"nested more than {MAX_DEPTH} levels deep") from None
    finally:
        if gc_was_enabled:
            gc.enable()
        if loader is not None:
            loader.dispose()  # type: ignore[attr-defined]


def _char_msg(character: int, position: int) -> str:
    return (
        f"not valid YAML: character #x{character:04x} at offset {position} is "
        "not allowed (a binary or control character)"
    )


def read_yaml(path: str | os.PathLike[str], what: str) -> object:
    """Parse a YAML file; ``what`` names the file's role in error messages."""
    text = read_text(path, what)
    try:
        return parse_yaml(text)
    except BadText as exc:
        raise UserInputError(f"{path}: {exc}") from None


# -- JSON ----------------------------------------------------------------------------------

_JSON_STRING = re.compile(r'"[^"\\]*(?:\\.[^"\\]*)*"', re.DOTALL)
_NOT_BRACKET = re.compile(r"[^\[\]{}]+")
_INNERMOST = re.compile(r"\[\]|\{\}")


class _DuplicateKey(Exception):
    def __init__(self, key: str) -> None:
        self.key = key


def _json_depth_ok(text: str) -> None:
    """Refuse nesting deeper than :data:`MAX_DEPTH` before the recursive parser sees it."""
    if text.count("[") + text.count("{") <= MAX_DEPTH:
        return
    brackets = _NOT_BRACKET.sub("", _JSON_STRING.sub("", text))
    for _ in range(MAX_DEPTH):
        shorter = _INNERMOST.sub("", brackets)
        if shorter == brackets:
            return
        brackets = shorter
    if _INNERMOST.search(brackets):
        raise BadText(f"nested more than {MAX_DEPTH} levels deep")


def _pairs(pairs: list[tuple[str, Any]]) -> dict[str, Any]:
    out = dict(pairs)
    if len(out) != len(pairs):
        seen: set[str] = set()
        for k, _ in pairs:
            if k in seen:
                raise _DuplicateKey(k)
            seen.add(k)
    return out


def _parse_int(text: str) -> int:
    if len(text) > MAX_INT_DIGITS:
        raise BadText(_int_msg(len(text.lstrip("-"))))
    return int(text)


def _duplicate_line(text: str, key: str) -> int | None:
    """Line of the second occurrence of ``key`` in one JSON object (error path only)."""
    stack: list[set[str]] = []
    pos = 0
    n = len(text)
    token = re.compile(r'[\[\]{}]|"[^"\\]*(?:\\.[^"\\]*)*"\s*:?', re.DOTALL)
    while pos < n:
        m = token.search(text, pos)
        if m is None:
            return None
        tok = m.group()
        pos = m.end()
        if tok in "[{":
            stack.append(set())
        elif tok in "]}":
            if stack:
                stack.pop()
        elif tok.endswith(":") and stack:
            try:
                k = json.loads(tok[:-1].rstrip())
            except ValueError:
                continue
            if k == key and k in stack[-1]:
                return text.count("\n", 0, m.start()) + 1
            stack[-1].add(k)
    return None


def parse_json(text: str) -> object:
    """Parse JSON text: depth-capped, unique keys, sane ints; :class:`BadText` otherwise."""
    _json_depth_ok(text)
    try:
        return json.loads(text, object_pairs_hook=_pairs, parse_int=_parse_int)
    except json.JSONDecodeError as exc:
        raise BadText(
            f"not valid JSON (line {exc.lineno}, column {exc.colno}): {exc.msg}",
            detail=f"{exc.msg}, column {exc.colno}",
        ) from None
    except _DuplicateKey as exc:
        raise BadText(
            f"duplicate key {_shown(exc.key)}; give each key once", _duplicate_line(text, exc.key)
        ) from None
    except BadText as exc:
        # json.loads does not say where a number is; the first long run of digits will do.
        m = re.search(rf"\d{{{MAX_INT_DIGITS + 1},}}", text)
        line = text.count("\n", 0, m.start()) + 1 if m else None
        raise BadText(exc.msg, line) from None
    except RecursionError:
        raise BadText(f"nested more than {MAX_DEPTH} levels deep") from None


def read_json(path: str | os.PathLike[str], what: str = "file") -> object:
    """Parse a JSON file; syntax errors name the line and column."""
    text = read_text(path, what)
    try:
        return parse_json(text)
    except BadText as exc:
        raise UserInputError(f"{path}: {exc}") from None


def capped_lines(f: IO[bytes]) -> Iterator[tuple[int, str | BadText]]:
    """``(line number, text)`` of a binary file's lines; a :class:`BadText` for a line that is
    not UTF-8 or is longer than :data:`MAX_STREAM_LINE_MB` (the rest of it is skipped)."""
    env = os.environ.get(MAX_FILE_MB_ENV)
    cap = max_bytes("stream line") if env else int(MAX_STREAM_LINE_MB * 1e6)
    lineno = 0
    while True:
        raw = f.readline(cap + 1)
        if not raw:
            return
        lineno += 1
        if len(raw) > cap and not raw.endswith(b"\n"):
            size = len(raw)
            while raw and not raw.endswith(b"\n"):  # skip the rest without holding it
                raw = f.readline(cap + 1)
                size += len(raw)
            yield (
                lineno,
                BadText(
                    f"a line of {size / 1e6:.1f} MB, more than the cap of {cap / 1e6:g} MB "
                    f"({MAX_FILE_MB_ENV} raises it)",
                    lineno,
                ),
            )
            continue
        try:
            yield lineno, raw.decode("utf-8")
        except UnicodeDecodeError as exc:
            yield (
                lineno,
                BadText(
                    f"not UTF-8 text (byte 0x{raw[exc.start]:02x} at offset {exc.start} of the line)",
                    lineno,
                ),
            )

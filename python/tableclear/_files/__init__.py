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
from typing import IO, Any, TypeVar

import yaml
from pydantic import BaseModel, ValidationError

from tableclear._files._limits import MAX_ALIAS_NODES as MAX_ALIAS_NODES
from tableclear._files._limits import MAX_DEPTH as MAX_DEPTH
from tableclear._files._limits import MAX_FILE_MB_ENV as MAX_FILE_MB_ENV
from tableclear._files._limits import MAX_INT_DIGITS as MAX_INT_DIGITS
from tableclear._files._limits import MAX_YAML_NODES as MAX_YAML_NODES
from tableclear._files._limits import BadText as BadText
from tableclear._files._limits import _shown
from tableclear._files._yaml import EXPONENT_FLOAT as EXPONENT_FLOAT
from tableclear._files._yaml import LOADERS as LOADERS
from tableclear._files._yaml import _int_msg, _Strict, _StrictLoader
from tableclear.errors import UserInputError

M = TypeVar("M", bound=BaseModel)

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


UNION_TAG = "~"
"""A tagged union's tag that starts with this is left out of a field's path in messages
(``arm.~urdf.home`` reads ``arm.home``): the tag says which schema applied, not a field."""


def _field_path(loc: tuple[int | str, ...]) -> str:
    out = ""
    for part in loc:
        if isinstance(part, str) and part.startswith(UNION_TAG):
            continue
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
        loader = LOADER(text, max_yaml_nodes())  # type: ignore[call-arg, arg-type]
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

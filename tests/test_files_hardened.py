"""The one hardened reader (``tableclear._files``): every hostile byte is a clear error."""

from __future__ import annotations

import json
import time
from pathlib import Path

import pytest
import yaml

from tableclear import _files
from tableclear._files import (
    LOADERS,
    MAX_DEPTH,
    BadText,
    parse_json,
    parse_yaml,
    read_json,
    read_text,
    read_yaml,
)
from tableclear.errors import UserInputError
from tableclear.scene import random_scene
from tableclear.worldmodel.stream import StreamWarning, read_stream


def _err(fn, *args) -> str:  # type: ignore[no-untyped-def]
    with pytest.raises(UserInputError) as info:
        fn(*args)
    return str(info.value)


def test_bytes_that_are_not_utf8_name_the_byte_and_offset(tmp_path: Path, yaml_loader: str) -> None:
    p = tmp_path / "s.yaml"
    p.write_bytes(b"fo\x9cmat: x\n")
    assert _err(read_yaml, p, "scene file") == f"{p}: not a text file (byte 0x9c at offset 2); " + (
        "tableclear reads UTF-8 text only"
    )
    p.write_bytes("format: x".encode("utf-16"))
    assert "not a text file (byte 0xff at offset 0)" in _err(read_yaml, p, "scene file")
    p.write_bytes(b"\xef\xbb\xbfa: 1\n")  # a UTF-8 byte-order mark is fine
    assert read_yaml(p, "scene file") == {"a": 1}


def test_size_cap_per_kind_and_the_env_var_raises_it(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, yaml_loader: str
) -> None:
    p = tmp_path / "r.yaml"
    p.write_text("a: 1\n" + "#" * 5_000_000 + "\n")
    msg = _err(read_yaml, p, "robot file")
    assert "the robot file is 5.0 MB, more than the cap of 4 MB" in msg
    assert "TABLECLEAR_MAX_FILE_MB" in msg
    monkeypatch.setenv("TABLECLEAR_MAX_FILE_MB", "10")
    assert read_yaml(p, "robot file") == {"a": 1}
    monkeypatch.setenv("TABLECLEAR_MAX_FILE_MB", "nan")
    assert "must be a size in MB" in _err(read_yaml, p, "robot file")


@pytest.mark.parametrize("n", [MAX_DEPTH + 1, 1_000, 100_000])
def test_deep_nesting_is_refused_without_recursion_error(
    tmp_path: Path, n: int, yaml_loader: str
) -> None:
    p = tmp_path / "d.json"
    p.write_text("[" * n + "]" * n)
    assert "nested more than 64 levels deep" in _err(read_json, p, "problem file")
    p = tmp_path / "d.yaml"
    p.write_text("a: " + "[" * n + "]" * n)
    assert "nested more than 64 levels deep" in _err(read_yaml, p, "scene file")


def test_depth_within_the_cap_and_brackets_in_strings_are_fine() -> None:
    assert parse_json("[" * MAX_DEPTH + "]" * MAX_DEPTH) is not None
    assert parse_json(json.dumps({"a": "[" * 1000})) == {"a": "[" * 1000}
    assert parse_json(json.dumps({"a": '\\"[[[' * 100})) == {"a": '\\"[[[' * 100}


def test_yaml_alias_bombs_and_cycles_are_refused(yaml_loader: str) -> None:
    lol = "a: &a [lol, lol, lol, lol, lol, lol, lol, lol, lol, lol]\n" + "".join(
        f"{chr(98 + i)}: &{chr(98 + i)} [{', '.join(['*' + chr(97 + i)] * 10)}]\n" for i in range(9)
    )
    t0 = time.perf_counter()
    with pytest.raises(BadText, match="aliases expand to more than 100,000 nodes"):
        parse_yaml(lol)
    assert time.perf_counter() - t0 < 1.0
    with pytest.raises(BadText, match=r"line 1: YAML alias \*a is inside its own anchor"):
        parse_yaml("a: &a [1, *a]")
    with pytest.raises(BadText, match="through aliases"):
        parse_yaml("b: &b " + "[" * 40 + "]" * 40 + "\nc: " + "[" * 40 + "*b" + "]" * 40)
    with pytest.raises(BadText, match="undefined alias"):
        parse_yaml("a: *x")


def test_the_aliases_pyyaml_writes_for_shared_data_and_merge_keys_are_read(
    yaml_loader: str,
) -> None:
    shared = [1.0, 2.0]
    text = yaml.safe_dump({"tables": [{"size": shared}, {"size": shared}]})
    assert "&id001" in text
    assert parse_yaml(text) == {"tables": [{"size": shared}, {"size": shared}]}
    assert parse_yaml("b: &b {x: 1}\nd:\n  <<: *b\n  y: 2\n")["d"] == {"x": 1, "y": 2}  # type: ignore[index]


def test_duplicate_keys_name_the_key_and_line(yaml_loader: str) -> None:
    with pytest.raises(BadText, match=r'line 3: duplicate key "x" \(first on line 2\)'):
        parse_yaml("a:\n  x: 1\n  x: 2\n")
    with pytest.raises(BadText, match='line 4: duplicate key "x"'):
        parse_json('{"x": 1,\n "y": {"x": 1,\n  "z": 2,\n  "x": 3}}')
    # the same key in two objects is fine
    assert parse_json('[{"x": 1}, {"x": 2}]') == [{"x": 1}, {"x": 2}]


def test_huge_integers_are_a_clear_error(yaml_loader: str) -> None:
    with pytest.raises(BadText, match="line 2: an integer of 5000 digits is out of range"):
        parse_yaml("a: 1\nnum_bases: " + "9" * 5000)
    with pytest.raises(BadText, match="line 2: an integer of 5000 digits is out of range"):
        parse_json('{"a": 1,\n"n": ' + "9" * 5000 + "}")
    assert parse_json('{"n": 18446744073709551615}') == {"n": 2**64 - 1}


LOL = "a: &a [lol, lol, lol, lol, lol, lol, lol, lol, lol, lol]\n" + "".join(
    f"{chr(98 + i)}: &{chr(98 + i)} [{', '.join(['*' + chr(97 + i)] * 10)}]\n" for i in range(9)
)
HOSTILE_YAML = {
    "duplicate key": ("a:\n  x: 1\n  x: 2\n", 'line 3: duplicate key "x" (first on line 2)'),
    "duplicate key in a flow mapping": ("a: {x: 1, y: 2, x: 3}", 'line 1: duplicate key "x"'),
    "65 deep": ("a: " + "[" * 65 + "]" * 65, "line 1: nested more than 64 levels deep"),
    "1,000 deep": ("a: " + "[" * 1000 + "]" * 1000, "line 1: nested more than 64 levels deep"),
    "100,000 deep": ("a:\n" + "- " * 100_000 + "0", "line 2: nested more than 64 levels deep"),
    "deep block mappings": (
        "".join(" " * i + f"k{i}:\n" for i in range(70)),
        "line 64: nested more than 64 levels deep",
    ),
    "alias bomb": (LOL, "line 5: YAML aliases expand to more than 100,000 nodes"),
    "alias cycle": ("a: &a [1, *a]", "line 1: YAML alias *a is inside its own anchor"),
    "deep through aliases": (
        "b: &b " + "[" * 40 + "]" * 40 + "\nc: " + "[" * 40 + "*b" + "]" * 40,
        "line 2: nested more than 64 levels deep (through aliases)",
    ),
    "undefined alias": ("a: *x", "line 1: not valid YAML: found undefined alias 'x'"),
    "huge int": ("a: 1\nn: " + "9" * 5000, "line 2: an integer of 5000 digits is out of range"),
    "huge negative int": ("n: -" + "1_0" * 40, "line 1: an integer of 80 digits is out of range"),
    "huge hex int": ("n: 0x" + "9" * 70, "line 1: an integer of 71 digits is out of range"),
    "control character": ("a: 1\nb: \x10", "line 2: not valid YAML: character #x0010 at offset 8"),
    "null byte after a syntax error": ("a: [\n\x00", "line 2: not valid YAML: character #x0000"),
    "lone surrogate": ("a: \ud800", "line 1: not valid YAML: character #xd800 at offset 3"),
}


@pytest.mark.parametrize("case", list(HOSTILE_YAML))
def test_libyaml_refuses_what_the_python_parser_refuses_with_the_same_message(
    case: str, monkeypatch: pytest.MonkeyPatch
) -> None:
    text, expected = HOSTILE_YAML[case]
    messages = {}
    for name, loader in LOADERS.items():
        monkeypatch.setattr(_files, "LOADER", loader)
        with pytest.raises(BadText) as info:
            parse_yaml(text)
        messages[name] = str(info.value)
    assert messages["python"].startswith(expected)
    assert len(set(messages.values())) == 1, messages


def test_libyaml_is_the_loader_when_pyyaml_has_it() -> None:
    assert ("libyaml" in LOADERS) == yaml.__with_libyaml__
    assert _files.LOADER is LOADERS["libyaml" if yaml.__with_libyaml__ else "python"]


def test_both_parsers_read_the_same_data(monkeypatch: pytest.MonkeyPatch) -> None:
    data_dir = Path(_files.__file__).parent / "data"
    texts = [p.read_text() for p in sorted(data_dir.glob("*.yaml"))]
    texts.append(random_scene(3, 12).to_yaml())
    texts.append("a: [1e9, -2.5E-3, .5e1, 0x1f, 0o17, 1_000, ~, yes, '1e9', 2001-12-14]")
    texts.append("b: &b {x: 1}\nd:\n  <<: *b\n  y: 2\nt: !!str 12\n")
    for text in texts:
        got = []
        for loader in LOADERS.values():
            monkeypatch.setattr(_files, "LOADER", loader)
            got.append(parse_yaml(text))
        assert all(g == got[0] for g in got[1:])
    assert got[0] == {"b": {"x": 1}, "d": {"x": 1, "y": 2}, "t": "12"}


def test_syntax_errors_name_a_line_with_either_parser(yaml_loader: str) -> None:
    # The wording is each parser's own: libyaml says "did not find expected node content"
    # where PyYAML says "expected the node content, but found '<stream end>'".
    for text in ["a: [", "a: b: c", "a:\n\tb: 1", "- a\nb: c", "{a: 1"]:
        with pytest.raises(BadText, match=r"^line \d+: not valid YAML: "):
            parse_yaml(text)


def test_the_node_cap_bounds_the_work_per_file(
    monkeypatch: pytest.MonkeyPatch, yaml_loader: str
) -> None:
    monkeypatch.setattr(_files, "MAX_YAML_NODES", 1_000)
    assert len(parse_yaml("a: [" + ", ".join(["0"] * 997) + "]")["a"]) == 997  # type: ignore[index]
    with pytest.raises(BadText, match=r"^line 1: more than 1,000 YAML nodes"):
        parse_yaml("a: [" + ", ".join(["0"] * 998) + "]")
    with pytest.raises(BadText, match=r"^line 999: more than 1,000 YAML nodes"):
        parse_yaml("a:\n" + "- 0\n" * 10_000)
    # aliases do not count as nodes of the file (their own cap counts what they add)
    assert parse_yaml("a: &a [0]\nb: [" + ", ".join(["*a"] * 900) + "]") is not None
    monkeypatch.setenv("TABLECLEAR_MAX_FILE_MB", "64")  # four times the scene's cap
    assert _files.max_yaml_nodes() == 4_000
    monkeypatch.setenv("TABLECLEAR_MAX_FILE_MB", "1")  # never below the default
    assert _files.max_yaml_nodes() == 1_000


def test_read_text_checks_tsplib_too(tmp_path: Path) -> None:
    p = tmp_path / "x.tsp"
    p.write_bytes(b"NAME: x\n\xff\n")
    assert "not a text file (byte 0xff at offset 8)" in _err(read_text, p, "TSPLIB file")


def test_stream_lines_get_the_same_treatment(tmp_path: Path) -> None:
    p = tmp_path / "d.jsonl"
    good = json.dumps({"camera": "c", "stamp": 0.0, "detections": []})
    p.write_bytes(
        b"\n".join(
            [
                good.encode(),
                b"\x9c\x00",
                b"[" * 10_000 + b"]" * 10_000,
                b'{"camera": "c", "camera": "c", "stamp": 1, "detections": []}',
                b'{"camera": "c", "stamp": ' + b"9" * 5000 + b', "detections": []}',
                good.encode(),
            ]
        )
    )
    items = list(read_stream(p, ["c"]))
    warns = [w for w in items if isinstance(w, StreamWarning)]
    assert [w.line for w in warns] == [2, 3, 4, 5]
    text = [str(w) for w in warns]
    assert "not UTF-8 text (byte 0x9c at offset 0 of the line)" in text[0]
    assert "nested more than 64" in text[1]
    assert 'duplicate key "camera"' in text[2]
    assert "5000 digits" in text[3]
    assert len(items) - len(warns) == 2

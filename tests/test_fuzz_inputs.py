"""Fuzzing every file kind (issue 17): mutated files through the real readers.

Each valid seed file (scene YAML and JSON, problem JSON, plan JSON, robot, camera rig,
detector, JSON Lines detection stream, TSPLIB) is mutated by hypothesis -- byte flips,
truncations, hostile snippets (bad UTF-8, deep nesting, YAML aliases, 5,000-digit
numbers), duplicated lines (duplicate keys), and structural edits of the parsed data (a
field's value swapped for a hostile one, deleted, or nested deep) -- and read in-process.

Property: the reader returns, or raises :class:`UserInputError` whose message names the
file; never another exception, never more than :data:`TIME_LIMIT` seconds.

The CI mode is derandomised with a modest count; ``TABLECLEAR_FUZZ_DEEP=1`` runs
:data:`DEEP_EXAMPLES` per test (over 5,000 inputs in all), see ``docs/errors.md``.
"""

from __future__ import annotations

import copy
import json
import math
import os
import re
import time
from collections.abc import Callable
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from tableclear import _files
from tableclear.errors import UserInputError
from tableclear.planning import Plan, Problem, solve
from tableclear.planning.synthetic import table_problem
from tableclear.planning.tsplib import read_tsplib
from tableclear.robot.model import load_robot
from tableclear.scene import load_scene, random_scene
from tableclear.scene.library import default_library
from tableclear.worldmodel.detector import load_detector_params
from tableclear.worldmodel.rig import default_rig, load_rig
from tableclear.worldmodel.stream import read_stream

DEEP = bool(os.environ.get("TABLECLEAR_FUZZ_DEEP"))
CI_EXAMPLES = 60
DEEP_EXAMPLES = 320
TIME_LIMIT = 5.0
"""Seconds any one input may take (a hang would take minutes)."""

FUZZ = settings(
    max_examples=DEEP_EXAMPLES if DEEP else CI_EXAMPLES,
    derandomize=not DEEP,
    deadline=None,
    database=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture],
)
RUNS: dict[str, int] = {}
"""Inputs run per kind (printed by the last test: ``pytest -s``)."""


def _stream_seed() -> str:
    cams, classes = default_rig().ids, default_library().names
    lines = []
    for k in range(4):
        dets = [
            {
                "class": classes[(k + j) % len(classes)],
                "score": 0.9,
                "position": [0.1 * j, -0.05, 1.2],
                "orientation": [0.0, 0.0, 0.0, 1.0] if j else None,
                "covariance": [[1e-4, 0, 0], [0, 1e-4, 0], [0, 0, 4e-4]],
            }
            for j in range(2)
        ]
        lines.append(json.dumps({"camera": cams[k % 2], "stamp": 0.1 * k, "detections": dets}))
    return "\n".join(lines) + "\n"


def _shipped(name: str) -> str:
    return resources.files("tableclear").joinpath(f"data/{name}").read_text()


def _load_scene(path: Path) -> object:
    return load_scene(str(path))


@dataclass(frozen=True)
class Kind:
    suffix: str
    syntax: str  # "yaml", "json" or "text" (structural edits need a parsed form)
    seed: Callable[[], str]
    read: Callable[[Path], object]


KINDS: dict[str, Kind] = {
    "scene-yaml": Kind(".yaml", "yaml", lambda: random_scene(0, 3).to_yaml(), _load_scene),
    "scene-json": Kind(
        ".json", "json", lambda: json.dumps(random_scene(1, 3).to_dict(), indent=1), _load_scene
    ),
    "problem": Kind(
        ".json", "json", lambda: json.dumps(table_problem(2, 5, 12).to_json()), Problem.load
    ),
    "plan": Kind(
        ".json", "json", lambda: json.dumps(solve(table_problem(2, 4, 10)).to_json()), Plan.load
    ),
    "robot": Kind(".yaml", "yaml", lambda: _shipped("robot.yaml"), load_robot),
    "rig": Kind(".yaml", "yaml", lambda: _shipped("cameras.yaml"), load_rig),
    "detector": Kind(".yaml", "yaml", lambda: _shipped("detector.yaml"), load_detector_params),
    "stream": Kind(
        ".jsonl",
        "text",
        _stream_seed,
        lambda p: list(read_stream(p, default_rig().ids, default_library().names)),
    ),
    "tsplib": Kind(
        ".tsp",
        "text",
        lambda: (Path(__file__).parent / "data" / "five.tsp").read_text(),
        read_tsplib,
    ),
}

_SEEDS: dict[str, str] = {}


def seed_text(kind: str) -> str:
    if kind not in _SEEDS:
        _SEEDS[kind] = KINDS[kind].seed()
    return _SEEDS[kind]


def deep_list(n: int) -> Any:
    out: Any = 1
    for _ in range(n):
        out = [out]
    return out


HOSTILE_VALUES: list[Any] = [
    None,
    True,
    "480",
    "",
    "x" * 5_000,
    [],
    {},
    0,
    -1,
    2**63,
    10**30,
    10**100,
    1e308,
    -1e308,
    1e-320,
    math.inf,
    -math.inf,
    math.nan,
    [0.0] * 5_000,
    [[1e308] * 3] * 3,
    deep_list(50),
    {"a": {"b": {"c": deep_list(10)}}},
]

SNIPPETS: list[bytes] = [
    b"\xff",
    b"\x9c",
    b"\x00",
    b"\xef\xbb\xbf",
    b"\xff\xfe",
    b"\xc3",
    b"&a ",
    b"*a",
    b"*nope ",
    b"<<: *a\n",
    b"!!python/object:os.system ",
    b"!!binary ",
    b"[" * 200,
    b"{" * 200,
    b"]]]",
    b"9" * 5000,
    b"-" + b"9" * 400,
    b"1e308",
    b"-1e308",
    b"1e400",
    b".nan",
    b"NaN",
    b"-Infinity",
    b"'480'",
    b'"480"',
    b"\n",
    b": ",
    b"- ",
    b"\t",
    b"\r",
    b"#",
    b'"',
    b"'",
    b"\\u0000",
    b'\\ud800"',
    b", ",
    b"EOF\n",
    b"DIMENSION : 1000000000000\n",
    b"DIMENSION : -5\n",
]
BOMB = b"lol0: &l0 [lol, lol, lol, lol, lol, lol, lol, lol, lol, lol]\n" + b"".join(
    f"lol{i + 1}: &l{i + 1} [{', '.join([f'*l{i}'] * 10)}]\n".encode() for i in range(8)
)
NUMBER = re.compile(rb"-?\d+(?:\.\d+)?(?:[eE][-+]?\d+)?")
NUMBER_SWAPS = [b"9" * 5000, b"1e308", b"-1e308", b"nan", b"-1", b"0", b"1e-320", b"10" * 40]


@st.composite
def byte_mutations(draw: st.DrawFn, kind: str) -> bytes:
    data = bytearray(seed_text(kind).encode())
    for _ in range(draw(st.integers(1, 4))):
        op = draw(
            st.sampled_from(["flip", "truncate", "insert", "delete", "dup_line", "number", "bomb"])
        )
        pos = draw(st.integers(0, max(len(data) - 1, 0)))
        if op == "flip" and data:
            data[pos] ^= draw(st.integers(1, 255))
        elif op == "truncate":
            del data[pos:]
        elif op == "insert":
            data[pos:pos] = draw(st.sampled_from(SNIPPETS))
        elif op == "delete":
            del data[pos : pos + draw(st.integers(1, 40))]
        elif op == "dup_line":  # duplicate keys in YAML; repeated frames in a stream
            lines = bytes(data).split(b"\n")
            k = draw(st.integers(0, len(lines) - 1))
            lines.insert(k, lines[k])
            data = bytearray(b"\n".join(lines))
        elif op == "number":
            nums = list(NUMBER.finditer(bytes(data)))
            if nums:
                m = nums[draw(st.integers(0, len(nums) - 1))]
                data[m.start() : m.end()] = draw(st.sampled_from(NUMBER_SWAPS))
        elif op == "bomb" and KINDS[kind].syntax == "yaml":
            data[0:0] = BOMB
    return bytes(data)


def _parse(kind: str) -> Any:
    text = seed_text(kind)
    return yaml.safe_load(text) if KINDS[kind].syntax == "yaml" else json.loads(text)


@st.composite
def structural_mutations(draw: st.DrawFn, kind: str) -> bytes:
    data = copy.deepcopy(_parse(kind))
    for _ in range(draw(st.integers(1, 3))):
        node: Any = data
        parent: Any = None
        key: Any = None
        while isinstance(node, dict | list) and node and draw(st.booleans()):
            keys = list(node) if isinstance(node, dict) else list(range(len(node)))
            key = draw(st.sampled_from(keys))
            parent, node = node, node[key]
        if parent is None:
            continue
        op = draw(st.sampled_from(["swap", "swap", "swap", "delete", "nest", "extra"]))
        if op == "swap":
            parent[key] = copy.deepcopy(draw(st.sampled_from(HOSTILE_VALUES)))
        elif op == "delete":
            del parent[key]
        elif op == "nest":
            parent[key] = deep_list(draw(st.sampled_from([5, 63, 64, 65, 500])))
        elif op == "extra" and isinstance(parent, dict):
            parent[draw(st.sampled_from(["extra", "format", "id", "1"]))] = 1
    if KINDS[kind].syntax == "yaml":
        try:
            return yaml.safe_dump(data, sort_keys=False).encode()
        except RecursionError:
            return b"[" * 1000 + b"]" * 1000
    try:
        return json.dumps(data).encode()
    except RecursionError:
        return b"[" * 1000 + b"]" * 1000


def run_reader(kind: str, data: bytes, directory: Path) -> None:
    """The property: the reader returns, or raises a UserInputError naming the file; a YAML
    file is read with each YAML parser (libyaml's and the pure-Python fallback)."""
    k = KINDS[kind]
    path = directory / f"fuzz-{kind}{k.suffix}"
    path.write_bytes(data)
    RUNS[kind] = RUNS.get(kind, 0) + 1
    loaders = list(_files.LOADERS.values()) if k.syntax == "yaml" else [_files.LOADER]
    default = _files.LOADER
    try:
        for loader in loaders:
            _files.LOADER = loader
            t0 = time.perf_counter()
            try:
                k.read(path)
            except UserInputError as exc:
                assert str(path) in str(exc), f"the message does not name the file: {exc}"
            elapsed = time.perf_counter() - t0
            assert elapsed < TIME_LIMIT, (
                f"{kind} ({loader.__name__}): {elapsed:.1f} s on {data[:200]!r}"
            )
    finally:
        _files.LOADER = default


@pytest.fixture(scope="module")
def fuzz_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return tmp_path_factory.mktemp("fuzz")


@pytest.mark.parametrize("kind", list(KINDS))
def test_seeds_are_valid(kind: str, fuzz_dir: Path) -> None:
    k = KINDS[kind]
    path = fuzz_dir / f"seed-{kind}{k.suffix}"
    path.write_text(seed_text(kind))
    k.read(path)


@pytest.mark.parametrize("kind", list(KINDS))
def test_byte_mutations_never_crash_or_hang(kind: str, fuzz_dir: Path) -> None:
    @FUZZ
    @given(data=byte_mutations(kind))
    def run(data: bytes) -> None:
        run_reader(kind, data, fuzz_dir)

    run()


@pytest.mark.parametrize("kind", [k for k, v in KINDS.items() if v.syntax != "text"])
def test_structural_mutations_never_crash_or_hang(kind: str, fuzz_dir: Path) -> None:
    @FUZZ
    @given(data=structural_mutations(kind))
    def run(data: bytes) -> None:
        run_reader(kind, data, fuzz_dir)

    run()


def test_zz_report_counts() -> None:
    """Prints the inputs run per kind (``pytest -s``); runs last by name."""
    print(f"\nfuzz inputs: {sum(RUNS.values())} ({'deep' if DEEP else 'CI'} mode): {RUNS}")

"""The nastiest inputs found by hand and by the fuzzer (``tests/data/bad/``), each through
the real CLI: exit 2 with a message naming the file, never a traceback or a hang."""

from __future__ import annotations

import os
import subprocess
import sys
import time
from pathlib import Path

import pytest

import tableclear
from tableclear import _files
from tableclear.cli import _app
from tableclear.scene import random_scene

BAD = Path(__file__).parent / "data" / "bad"
CORPUS = sorted(p.name for p in BAD.iterdir())
PYTHONPATH = str(Path(tableclear.__file__).parents[1])


def argv(name: str, tmp: Path, scene: Path) -> list[str]:
    f, out = str(BAD / name), str(tmp / "out.yaml")
    kind = name.split("-", 1)[0]
    return {
        "scene": ["scene", "check", f],
        "problem": ["solve", f],
        "tsplib": ["solve", f],
        "robot": ["robot", "show", f],
        "rig": ["perceive", "--cameras", f, "--simulate", str(scene), "-o", out, "--frames", "2"],
        "detector": ["perceive", "--detector", f, "--simulate", str(scene), "-o", out],
        "stream": ["perceive", f, "-o", out],
    }[kind]


@pytest.fixture(scope="module")
def scene(tmp_path_factory: pytest.TempPathFactory) -> Path:
    p = tmp_path_factory.mktemp("corpus") / "truth.yaml"
    random_scene(0, 2).save(p)
    return p


def test_the_corpus_covers_every_kind() -> None:
    kinds = {n.split("-", 1)[0] for n in CORPUS}
    assert kinds == {"scene", "problem", "tsplib", "robot", "rig", "detector", "stream"}


DEFAULT_LOADER = next(k for k, v in _files.LOADERS.items() if v is _files.LOADER)
# YAML files once per YAML parser (libyaml's, and the pure-Python fallback)
BY_LOADER = [
    (n, loader)
    for n in CORPUS
    for loader in (_files.LOADERS if n.endswith(".yaml") else [DEFAULT_LOADER])
]


@pytest.mark.parametrize(("name", "loader"), BY_LOADER)
def test_each_bad_file_exits_2_naming_it(
    name: str,
    tmp_path: Path,
    scene: Path,
    monkeypatch: pytest.MonkeyPatch,
    capsys: pytest.CaptureFixture[str],
    loader: str,
) -> None:
    monkeypatch.setattr(_files, "LOADER", _files.LOADERS[loader])
    monkeypatch.setenv("COLUMNS", "200")
    monkeypatch.setattr(sys, "argv", ["tableclear", *argv(name, tmp_path, scene)])
    t0 = time.perf_counter()
    with pytest.raises(SystemExit) as info:
        _app.main()
        raise SystemExit(0)
    assert time.perf_counter() - t0 < 10
    err = capsys.readouterr().err
    if name.startswith("stream-"):  # a stream reader warns per line and goes on
        assert info.value.code in (0, 2)
        assert "stream-bad-lines.jsonl:1" in " ".join(err.split())
        return
    assert info.value.code == 2, err
    assert str(BAD / name) in err


@pytest.mark.parametrize(
    "name", ["scene-alias-bomb.yaml", "robot-footprint-no-width.yaml", "tsplib-binary.tsp"]
)
def test_as_a_subprocess_no_traceback(name: str, tmp_path: Path, scene: Path) -> None:
    r = subprocess.run(
        [
            sys.executable,
            "-c",
            "from tableclear.cli import main; main()",
            *argv(name, tmp_path, scene),
        ],
        capture_output=True,
        text=True,
        timeout=60,
        env={**os.environ, "PYTHONPATH": PYTHONPATH, "COLUMNS": "200"},
        check=False,
    )
    assert r.returncode == 2 and "Traceback" not in r.stderr, r.stderr
    assert str(BAD / name) in r.stderr

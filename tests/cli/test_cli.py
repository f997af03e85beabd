"""The command line: exit codes, messages without tracebacks, and CI running the README's tests."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parents[2]


def run(*args: str, cwd: Path | None = None) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-c", "from tableclear.cli import main; main()", *args],
        capture_output=True,
        text=True,
        cwd=cwd,
        timeout=300,
    )


def test_help_lists_the_stages() -> None:
    out = run("--help")
    assert out.returncode == 0
    for cmd in ("scene", "robot", "demo", "solve", "perceive"):
        assert cmd in out.stdout


def test_scene_random_then_check(tmp_path: Path) -> None:
    f = tmp_path / "s.yaml"
    assert run("scene", "random", "--objects", "7", "--seed", "5", "-o", str(f)).returncode == 0
    assert len(yaml.safe_load(f.read_text())["objects"]) == 7
    ok = run("scene", "check", str(f))
    assert ok.returncode == 0 and "valid" in ok.stdout


def test_scene_random_dense_then_check(tmp_path: Path) -> None:
    f = tmp_path / "d.yaml"
    args = ("scene", "random", "--objects", "12", "--clutter", "dense", "--seed", "3")
    assert run(*args, "-o", str(f)).returncode == 0
    assert len(yaml.safe_load(f.read_text())["objects"]) == 12
    assert run("scene", "check", str(f)).returncode == 0
    bad = run("scene", "random", "--clutter", "thick", "-o", str(tmp_path / "x.yaml"))
    assert bad.returncode == 2 and "--clutter" in bad.stderr and "Traceback" not in bad.stderr
    assert not (tmp_path / "x.yaml").exists()


def test_scene_check_reports_each_error_on_its_own_line(tmp_path: Path) -> None:
    f = tmp_path / "s.yaml"
    run("scene", "random", "--seed", "1", "-o", str(f))
    data = yaml.safe_load(f.read_text())
    data["objects"][0]["class"] = "nope"
    data["robot"]["start"] = [0.0, 0.0, 0.0]
    f.write_text(yaml.safe_dump(data))
    out = run("scene", "check", str(f))
    assert out.returncode == 2
    assert "Traceback" not in out.stderr
    lines = [ln for ln in out.stderr.splitlines() if ln.startswith("error:")]
    assert len(lines) == 2
    assert all(str(f) in ln for ln in lines)


def test_user_errors_exit_2_without_traceback(tmp_path: Path) -> None:
    for args in (
        ("scene", "check", str(tmp_path / "missing.yaml")),
        ("scene", "random", "--bogus"),
        ("robot", "show", str(tmp_path / "nope.yaml")),
    ):
        out = run(*args)
        assert out.returncode == 2, args
        assert "Traceback" not in out.stderr


def test_unwritable_outputs_and_non_finite_options_exit_2_without_traceback(
    tmp_path: Path,
) -> None:
    scene = tmp_path / "s.yaml"
    assert run("scene", "random", "-o", str(scene)).returncode == 0
    blocker = tmp_path / "file"
    blocker.write_text("x")
    for args, expected in (
        (("scene", "random", "-o", str(blocker / "s.yaml")), "cannot write"),
        (("scene", "random", "-o", str(tmp_path)), "cannot write"),
        (("scene", "random", "--table", "nan,1,1", "-o", str(tmp_path / "t.yaml")), "--table"),
        (("plan", str(scene), "--lambda", "inf"), "--lambda"),
        (("plan", str(scene), "--phi", "inf"), "--phi"),
        (("bench", "paper", "--phi", "1e400", "--out", str(tmp_path / "b")), "--phi"),
    ):
        out = run(*args)
        assert out.returncode == 2, args
        assert "Traceback" not in out.stderr
        assert expected in out.stderr, (args, out.stderr)
    # Nothing half-written is left behind.
    assert sorted(p.name for p in tmp_path.iterdir()) == ["file", "s.yaml"]


def test_robot_show_default() -> None:
    out = run("robot", "show")
    assert out.returncode == 0 and "UR5e" in out.stdout and "MiR100" in out.stdout


def test_ci_runs_the_readme_test_command() -> None:
    readme = (ROOT / "README.md").read_text()
    m = re.search(r"^(pip install .*&& pytest.*)$", readme, re.MULTILINE)
    assert m, "README has no one-line test command"
    ci = (ROOT / ".ci" / "run").read_text()
    assert m.group(1).strip() in ci.splitlines()


def test_a_plot_path_must_be_png_and_a_seed_non_negative(tmp_path: Path) -> None:
    scene = tmp_path / "s.yaml"
    assert run("scene", "random", "--seed", "0", "-o", str(scene)).returncode == 0
    for cmd in ("costs", "plan"):
        out = run(cmd, str(scene), "--plot", str(tmp_path / "p.xyz"))
        assert out.returncode == 2, out.stderr
        assert "--plot" in out.stderr and "p.xyz" in out.stderr and ".png" in out.stderr
        assert "Traceback" not in out.stderr
        assert not (tmp_path / "p.xyz").exists()  # nothing half-written
    out = run("plan", str(scene), "--plot", str(tmp_path / "p.PNG"))
    assert out.returncode == 0 and (tmp_path / "p.PNG").stat().st_size > 1000
    bad = run("scene", "random", "--seed", "-1", "-o", str(tmp_path / "n.yaml"))
    assert bad.returncode == 2 and "--seed" in bad.stderr and "Traceback" not in bad.stderr

"""``tableclear plan --refine``: the output says it refined, with both costs and the saving;
bad fine grids exit 2 with the option's name."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from tableclear.refine import DEFAULT_FINE


def run(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-c", "from tableclear.cli import main; main()", *args],
        capture_output=True,
        text=True,
        timeout=300,
    )


@pytest.fixture(scope="module")
def scene_file(tmp_path_factory: pytest.TempPathFactory) -> Path:
    f = tmp_path_factory.mktemp("refine") / "s.yaml"
    assert run("scene", "random", "--objects", "3", "--seed", "2", "-o", str(f)).returncode == 0
    return f


def test_plan_refine_reports_both_costs(scene_file: Path) -> None:
    out = run("plan", str(scene_file), "--refine", "--fine-lambda", "0.125", "--fine-phi", "22.5")
    assert out.returncode == 0, out.stderr
    text = " ".join(out.stdout.split())
    assert "refined" in text and "saving" in text and "coarse λ = 0.25 m" in text
    assert "fine λ = 0.125 m, φ = 22.5°" in text
    default = run("plan", str(scene_file), "--refine")
    assert default.returncode == 0, default.stderr
    assert "(3 intermediate levels)" in " ".join(default.stdout.split())
    pol = run("plan", str(scene_file), "--refine", "--polish")
    assert pol.returncode == 0, pol.stderr
    assert "polished" in " ".join(pol.stdout.split())
    js = run("plan", str(scene_file), "--refine", "--json")
    assert js.returncode == 0, js.stderr
    data = json.loads(js.stdout)["refine"]
    assert (data["fine"]["lambda"], data["fine"]["phi_deg"]) == DEFAULT_FINE
    assert data["cost"] <= data["coarse_cost"] + 1e-9
    assert data["saving"] == pytest.approx(data["coarse_cost"] - data["cost"])


@pytest.mark.parametrize(
    ("args", "name"),
    [
        (("--refine", "--fine-lambda", "0.5"), "--fine-lambda"),  # coarser than --lambda
        (("--refine", "--fine-lambda", "0.07"), "--fine-lambda"),  # does not divide 0.25
        (("--refine", "--fine-lambda", "-0.05"), "--fine-lambda"),
        (("--refine", "--fine-phi", "30"), "--fine-phi"),  # does not divide 45°
        (("--refine", "--fine-phi", "0"), "--fine-phi"),
        (("--refine", "--fine-lambda", "0.25", "--fine-phi", "45"), "--fine-lambda"),  # same
        (("--fine-lambda", "0.05"), "--fine-lambda"),  # without --refine
        (("--polish",), "--polish"),  # without --refine
    ],
)
def test_bad_refine_options_exit_2(scene_file: Path, args: tuple[str, ...], name: str) -> None:
    out = run("plan", str(scene_file), *args)
    assert out.returncode == 2, (args, out.stdout, out.stderr)
    assert name in out.stderr and "Traceback" not in out.stderr

"""``bench paper`` / ``bench ablation``: outputs, determinism, the self-checks, the CLI."""

from __future__ import annotations

import csv
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from tableclear.experiments import ablation, paper, reporting

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def _rows(path: Path) -> list[dict[str, str]]:
    with path.open() as f:
        return list(csv.DictReader(f))


def _untimed(rows: list[dict[str, str]]) -> list[dict[str, str]]:
    return [{k: v for k, v in r.items() if k not in paper.TIMING_COLUMNS} for r in rows]


def test_paper_writes_outputs_and_is_deterministic(tmp_path: Path) -> None:
    a, b = tmp_path / "a", tmp_path / "b"
    for d in (a, b):
        report = paper.run_paper(n_scenes=3, seed=7)
        assert report.violations == []
        paper.write_outputs(report, d, n_boot=500)
    rows = _rows(a / "results.csv")
    assert len(rows) == 3 * len(paper.METHODS)
    assert tuple(rows[0]) == paper.CSV_COLUMNS
    assert _untimed(rows) == _untimed(_rows(b / "results.csv"))
    for r in rows:
        assert float(r["cost"]) == pytest.approx(float(r["nav"]) + float(r["grasp"]))
        assert int(r["grasped"]) == int(r["reachable"])
    summary = json.loads((a / "summary.json").read_text())
    assert set(summary["methods"]) == set(paper.METHODS)
    assert summary["checks"]["dp_le_naive"] and summary["checks"]["dp_le_heuristic"]
    for b_ in paper.BASELINES:
        s = summary["dp_saving"][b_]
        assert s["ci95"][0] <= s["saving_pct"] <= s["ci95"][1]
        assert s["saving_pct"] >= 0.0
    png = (a / "fig6.png").read_bytes()
    assert png.startswith(PNG_MAGIC) and len(png) > 1000


def test_a_different_seed_gives_different_scenes() -> None:
    r0, r1 = paper.run_paper(n_scenes=1, seed=0), paper.run_paper(n_scenes=1, seed=1)
    assert r0.scenes[0].task.scene_seed != r1.scenes[0].task.scene_seed
    assert r0.costs("dp")[0] != r1.costs("dp")[0]


def test_scene_seeds_do_not_depend_on_the_number_of_scenes() -> None:
    few = [s.task.scene_seed for s in paper.run_paper(n_scenes=2, seed=3).scenes]
    assert few == [paper.scene_seed(3, i) for i in range(2)]


def test_process_pool_gives_the_same_results_as_in_process(tmp_path: Path) -> None:
    inline = paper.results_rows(paper.run_paper(n_scenes=2, seed=5, jobs=1))
    pooled = paper.results_rows(paper.run_paper(n_scenes=2, seed=5, jobs=2))
    assert _untimed(inline) == _untimed(pooled)


def test_bootstrap_interval_contains_the_estimate_and_is_seeded() -> None:
    rng = np.random.default_rng(0)
    base = rng.uniform(80, 100, 25)
    ours = base * rng.uniform(0.6, 0.8, 25)
    est, lo, hi = reporting.bootstrap_saving(ours, base, seed=1, n_boot=2000)
    assert lo < est < hi
    assert est == pytest.approx(100 * (1 - ours.mean() / base.mean()))
    assert reporting.bootstrap_saving(ours, base, seed=1, n_boot=2000) == (est, lo, hi)
    # Identical samples: no saving and no spread.
    assert reporting.bootstrap_saving(base, base, seed=1, n_boot=200) == (0.0, 0.0, 0.0)


def test_a_dp_loss_is_reported_as_a_violation(monkeypatch: pytest.MonkeyPatch) -> None:
    # Make the "heuristic" an impossible plan cheaper than DP: the check must catch it.
    from tableclear.planning import Plan

    real = paper.solve

    def fake(problem: object, method: str = "dp") -> Plan:
        p = real(problem, method=method)  # type: ignore[arg-type]
        if method == "heuristic":
            p.cost = 1.0
        return p

    monkeypatch.setattr(paper, "solve", fake)
    report = paper.run_paper(n_scenes=1, seed=0)
    msgs = report.violations
    assert any("> heuristic" in m for m in msgs)
    assert any("invalid plan" in m for m in msgs)
    assert not paper.summarize(report, n_boot=100)["checks"]["dp_le_heuristic"]


def test_ablation_outputs(tmp_path: Path) -> None:
    report = ablation.run_ablation(lambdas=(0.5, 0.25), n_scenes=2, seed=0)
    assert report.violations == []
    summary = ablation.write_outputs(report, tmp_path)
    per = {p["lambda"]: p for p in summary["per_lambda"]}
    assert set(per) == {0.5, 0.25}
    for p in per.values():
        assert 0 <= p["reachable"] <= p["objects"] == 10
    # A finer grid has more candidate base poses.
    assert per[0.25]["num_bases"]["median"] > per[0.5]["num_bases"]["median"]
    assert len(_rows(tmp_path / "ablation.csv")) == 4
    assert (tmp_path / "fig7.png").read_bytes().startswith(PNG_MAGIC)


def _cli(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-c", "from tableclear.cli import main; main()", *args],
        capture_output=True,
        text=True,
        timeout=300,
    )


@pytest.mark.parametrize(
    "args",
    [
        ("paper", "--scenes", "0"),
        ("paper", "--jobs", "0"),
        ("paper", "--lambda", "-1"),
        ("paper", "--phi", "50"),
        ("paper", "--q", "0"),
        ("ablation", "--lambda", "0.25", "--lambda", "0.25"),
    ],
)
def test_cli_rejects_bad_options_with_exit_2(tmp_path: Path, args: tuple[str, ...]) -> None:
    out = _cli("bench", *args, "--out", str(tmp_path / "o"))
    assert out.returncode == 2, out.stderr
    assert "Traceback" not in out.stderr
    assert not (tmp_path / "o" / "results.csv").exists()


def test_cli_paper_end_to_end(tmp_path: Path) -> None:
    out = _cli("bench", "paper", "--scenes", "2", "--seed", "1", "--out", str(tmp_path))
    assert out.returncode == 0, out.stderr
    assert "checks passed" in out.stdout
    for f in ("results.csv", "summary.json", "fig6.png"):
        assert (tmp_path / f).is_file()


def test_cli_turns_violations_into_exit_1() -> None:
    import typer

    from tableclear.cli._bench import _fail

    _fail([])  # nothing to report: returns
    with pytest.raises(typer.Exit) as exc:
        _fail(["scene 0 (seed 1): dp costs 2 s > heuristic 1 s"])
    assert exc.value.exit_code == 1

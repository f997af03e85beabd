"""What every bench reports the same way: statistics, DP's savings with bootstrap
intervals, the CSV and JSON files, the cost box plot and the results table."""

from __future__ import annotations

import csv
import io
import json
import math
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from tableclear._io import atomic_write_text

N_BOOTSTRAP = 10_000


def describe(x: Iterable[float]) -> dict[str, float]:
    """Mean, median, quartiles, extremes and standard deviation."""
    a = np.asarray(list(x), dtype=np.float64)
    if not len(a):
        return {k: math.nan for k in ("mean", "median", "q1", "q3", "min", "max", "std")}
    q1, med, q3 = np.percentile(a, [25, 50, 75])
    return {
        "mean": float(a.mean()),
        "median": float(med),
        "q1": float(q1),
        "q3": float(q3),
        "min": float(a.min()),
        "max": float(a.max()),
        "std": float(a.std(ddof=1)) if len(a) > 1 else 0.0,
    }


def saving_pct(ours: np.ndarray[Any, Any], base: np.ndarray[Any, Any]) -> float:
    """Percentage by which the mean of ``ours`` is below the mean of ``base``."""
    return float(100.0 * (1.0 - np.mean(ours) / np.mean(base)))


def bootstrap_saving(
    ours: np.ndarray[Any, Any],
    base: np.ndarray[Any, Any],
    seed: int,
    n_boot: int = N_BOOTSTRAP,
    level: float = 0.95,
) -> tuple[float, float, float]:
    """Saving of the means and its paired percentile bootstrap interval over scenes.

    Scenes are resampled with replacement, keeping each scene's pair of costs together.

    Returns
    -------
    estimate, low, high
        In percent.
    """
    ours, base = np.asarray(ours, dtype=np.float64), np.asarray(base, dtype=np.float64)
    if ours.shape != base.shape or not len(ours):
        raise ValueError("bootstrap needs two equally long, non-empty samples")
    rng = np.random.default_rng(seed)
    n = len(ours)
    stats = np.empty(n_boot)
    chunk = max(1, 2_000_000 // n)  # bounded memory for large runs
    for s in range(0, n_boot, chunk):
        idx = rng.integers(0, n, size=(min(chunk, n_boot - s), n))
        stats[s : s + len(idx)] = 100.0 * (1.0 - ours[idx].mean(axis=1) / base[idx].mean(axis=1))
    alpha = (1.0 - level) / 2
    lo, hi = np.percentile(stats, [100 * alpha, 100 * (1 - alpha)])
    return saving_pct(ours, base), float(lo), float(hi)


def dp_savings(
    dp: np.ndarray[Any, Any],
    baselines: dict[str, np.ndarray[Any, Any]],
    seed: int,
    n_boot: int = N_BOOTSTRAP,
) -> dict[str, dict[str, Any]]:
    """DP's saving against each baseline (costs per scene, in scene order): the saving of
    the means with its paired bootstrap interval, per-scene statistics and counts."""
    out: dict[str, dict[str, Any]] = {}
    for i, (b, base) in enumerate(baselines.items()):
        est, lo, hi = bootstrap_saving(dp, base, seed=seed * 1000 + i, n_boot=n_boot)
        out[b] = {
            "saving_pct": est,
            "ci95": [lo, hi],
            "per_scene_pct": describe((100.0 * (1.0 - dp / base)).tolist()),
            "scenes_strictly_better": int(np.sum(dp < base * (1 - 1e-9))),
            "scenes_equal": int(np.sum(np.isclose(dp, base, rtol=1e-9, atol=1e-9))),
        }
    return out


def csv_text(rows: list[dict[str, Any]], columns: Sequence[str]) -> str:
    """Rows as CSV text with a header."""
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=list(columns), lineterminator="\n")
    w.writeheader()
    w.writerows(rows)
    return buf.getvalue()


METHOD_LABELS = {"dp": "DP (ours)", "heuristic": "heuristic", "naive": "naive"}
METHOD_COLORS = {"dp": "#4a90d9", "heuristic": "#f5a623", "naive": "#d0021b"}


def cost_boxplot(ax: Any, costs: dict[str, np.ndarray[Any, Any]]) -> None:
    """Box plots of the execution cost per method on ``ax``, means as green triangles."""
    box = ax.boxplot(
        list(costs.values()),
        tick_labels=[METHOD_LABELS.get(m, m) for m in costs],
        showmeans=True,
        patch_artist=True,
        meanprops={"marker": "^", "markerfacecolor": "#2ca02c", "markeredgecolor": "#1a5e1a"},
        medianprops={"color": "k"},
    )
    for patch, m in zip(box["boxes"], costs, strict=True):
        patch.set_facecolor(METHOD_COLORS.get(m, "#999999"))
        patch.set_alpha(0.6)
    ax.set_ylabel("execution cost (s)")
    ax.grid(axis="y", alpha=0.3)


def write_bench_files(
    out: str | Path, rows: list[dict[str, Any]], columns: Sequence[str], summary: dict[str, Any]
) -> None:
    """A bench's ``results.csv`` (``rows`` under ``columns``) and ``summary.json``, each
    written atomically to the directory ``out``."""
    d = Path(out)
    atomic_write_text(d / "results.csv", csv_text(rows, columns))
    atomic_write_text(d / "summary.json", json.dumps(summary, indent=2) + "\n")


def results_table(title: str, columns: Sequence[str], caption: str | None = None) -> Any:
    """An empty rich table in the benches' style: the first column left, the rest right."""
    from rich import box
    from rich.table import Table

    t = Table(title=title, caption=caption, box=box.SIMPLE_HEAD, pad_edge=False)
    for i, col in enumerate(columns):
        t.add_column(col, justify="left" if i == 0 else "right", no_wrap=True)
    return t


def saving_cells(summary: dict[str, Any], method: str) -> list[str]:
    """DP's saving against ``method`` and its 95 % interval, as two table cells."""
    if method not in summary["dp_saving"]:
        return ["-", "-"]
    s = summary["dp_saving"][method]
    return [f"{s['saving_pct']:.1f}%", f"{s['ci95'][0]:.1f}-{s['ci95'][1]:.1f}"]

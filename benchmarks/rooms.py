"""Benchmark of ``tableclear costs`` on a room: 3 tables, 15 objects, chairs, a drop-off.

The room (``tableclear-scene/2``): three 1.6 m x 0.9 m tables in a row, 2.6 m apart centre to
centre, five objects on each (the generator's sparse layout of seeds 0, 1 and 2, one table
each), two 0.45 m chairs 0.9 m high at every table's +y side (the -y side is free), a
drop-off hatch, a tray of 4 slots. Measured:

* ``tableclear costs ROOM`` wall time as a user sees it (a fresh process: interpreter start,
  imports, reading, costs, printing), with a cold reachability cache (a new directory each
  run) and with a warm one;
* ``compute_costs`` in-process, per stage, warm and cold.

Each figure is the median of ``--runs`` runs (default 5). Usage:
``python benchmarks/rooms.py [--runs N] [--keep ROOM.yaml]``.
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

TABLE = (1.6, 0.9, 0.75)
PITCH = 2.6


def room() -> dict[str, Any]:
    """The benchmark room as ``tableclear-scene/2`` data."""
    from tableclear.scene import random_scene

    tables, objects, chairs = [], [], []
    for i in range(3):
        x0 = (i - 1) * PITCH
        tid = f"t{i + 1}"
        tables.append({"id": tid, "pose": [x0, 0.0, 0.0], "size": list(TABLE)})
        for o in random_scene(i, 5, TABLE).objects:
            d = o.model_dump(mode="json", by_alias=True, exclude_none=True)
            d["id"] = f"{tid}-{d['id']}"
            d["position"] = [d["position"][0] + x0, d["position"][1], d["position"][2]]
            objects.append(d)
        for k, (dx, side) in enumerate([(-0.45, 1), (0.45, 1)]):
            cx, cy = x0 + dx, side * (TABLE[1] / 2 + 0.3)
            h = 0.225
            chairs.append(
                {
                    "id": f"{tid}-chair-{k + 1}",
                    "polygon": [
                        [cx - h, cy - h],
                        [cx + h, cy - h],
                        [cx + h, cy + h],
                        [cx - h, cy + h],
                    ],
                    "height": 0.9,
                }
            )
    hx, hy = PITCH + TABLE[0] / 2 + 1.6, 3.0
    return {
        "format": "tableclear-scene/2",
        "tables": tables,
        "dropoffs": [{"id": "hatch", "pose": [0.0, -hy + 0.6, 0.0], "unload_time_s": 6.0}],
        "obstacles": chairs,
        "objects": objects,
        "robot": {"start": [-hx + 0.8, hy - 0.8, 0.0], "tray_slots": 4},
        "room": {"bounds": [[-hx, -hy], [hx, -hy], [hx, hy], [-hx, hy]]},
    }


def _cli(path: Path, cache_dir: Path) -> float:
    env = {**os.environ, "TABLECLEAR_CACHE_DIR": str(cache_dir)}
    t0 = time.perf_counter()
    subprocess.run(
        [sys.executable, "-c", "from tableclear.cli import main; main()", "costs", str(path)],
        check=True,
        capture_output=True,
        env=env,
    )
    return time.perf_counter() - t0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=5)
    ap.add_argument("--keep", type=Path, default=None, help="Also write the room here.")
    args = ap.parse_args()

    import yaml

    from tableclear.costs.problem import compute_costs
    from tableclear.reachability.cache import NpzCache
    from tableclear.scene import check_scene, parse_scene

    data = room()
    scene = check_scene(parse_scene(data, "benchmark room"))
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "room.yaml"
        path.write_text(yaml.safe_dump(data, sort_keys=False))
        if args.keep is not None:
            args.keep.write_text(path.read_text())
        cold = [_cli(path, Path(tmp) / f"cold-{i}") for i in range(args.runs)]
        _cli(path, Path(tmp) / "warm")
        warm = [_cli(path, Path(tmp) / "warm") for _ in range(args.runs)]

        stages: list[dict[str, float]] = []
        cold_stages: list[dict[str, float]] = []
        for i in range(args.runs):
            c = compute_costs(scene, cache=NpzCache(Path(tmp) / f"api-cold-{i}"))
            cold_stages.append(c.seconds)
            c = compute_costs(scene, cache=NpzCache(Path(tmp) / "api-cold-0"))
            stages.append(c.seconds)
    print(
        f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} CPUs, "
        f"{platform.system()} {platform.release()}, Python {platform.python_version()}"
    )
    print(
        f"room: {len(scene.tables)} tables, {len(scene.objects)} objects, "
        f"{len(scene.obstacles)} chairs, {len(scene.dropoffs)} drop-off; K = {len(c.bases)} "
        f"base poses, {len(c.action_time)} actions, {len(c.unreachable)} unreachable"
    )
    print(f"median of {args.runs} runs")
    print(f"  tableclear costs (fresh process), cold cache: {statistics.median(cold):.2f} s")
    print(f"  tableclear costs (fresh process), warm cache: {statistics.median(warm):.2f} s")
    for name, runs in (("cold", cold_stages), ("warm", stages)):
        parts = ", ".join(
            f"{k} {statistics.median(r[k] for r in runs) * 1e3:.0f} ms" for k in runs[0]
        )
        print(f"  compute_costs, {name} cache: {parts}")


if __name__ == "__main__":
    main()

"""Time to read YAML through tableclear's strict reader: libyaml's C parser against the
pure-Python one, on a large valid scene and on hostile files within the caps.

Run ``PYTHONPATH=python python benchmarks/yaml_read.py`` (``--runs``, ``--mb``,
``--worst-only``). Each case is parsed by ``tableclear._files.parse_yaml`` with the
``libyaml`` loader and with the ``python`` loader (the baseline, in the same process: the
parser every file went through before); the median of ``--runs`` runs is printed in s, s/MB
and µs per node, with the ratio. Then the worst cases at the caps, libyaml only (the
fallback costs the ratio more), one run each: the largest scene the object cap allows,
:data:`~tableclear._files.MAX_YAML_NODES` nodes as a flat list, nested as deep as allowed
and as a mapping, 16 MB of strings just under that cap, and a 16 MB flat list, which the
node cap refuses.
"""

from __future__ import annotations

import argparse
import copy
import time
from collections.abc import Callable

import yaml

from _machine import machine, median_time
from tableclear import _files
from tableclear._files import MAX_ALIAS_NODES, MAX_DEPTH, MAX_YAML_NODES, BadText
from tableclear.scene import random_scene


def scene_text(num_objects: int) -> str:
    """A scene with ``num_objects`` objects: a 20-object random scene's objects, repeated
    with fresh ids (placement does not matter to the reader)."""
    data = random_scene(0, 20).to_dict()
    objs = data["objects"]
    data["objects"] = [
        dict(copy.deepcopy(objs[i % len(objs)]), id=f"{objs[i % len(objs)]['id']}-{i}")
        for i in range(num_objects)
    ]  # copies: shared lists would be written as aliases
    return yaml.safe_dump(data, sort_keys=False, default_flow_style=None, width=100)


def deep_text(mb: float = 0.0, nodes: int = 0) -> str:
    """Items nested as deep as allowed (a top-level list, 62 lists, a scalar: 64 levels),
    ``mb`` MB of them or as many as make ``nodes``."""
    n = MAX_DEPTH - 2
    line = "- " + "[" * n + "0" + "]" * n + "\n"
    return line * (int(mb * 1e6 / len(line)) if mb else (nodes - 1) // (n + 1))


def flat_text(nodes: int) -> str:
    """One long flow list of ``0``: the most nodes per byte YAML allows (2 bytes each)."""
    return "a: [" + ",".join(["0"] * (nodes - 3)) + "]\n"


def mapping_text(nodes: int) -> str:
    """One flat block mapping of distinct short keys (each key checked for duplicates)."""
    return "".join(f"k{i}: {i}\n" for i in range(nodes // 2 - 1))


def strings_text(mb: float, nodes: int) -> str:
    """A block list of plain strings, as long as makes ``mb`` MB in just under ``nodes``."""
    n = nodes - 10
    width = max(int(mb * 1e6 / n) - 3, 1)
    return "a:\n" + f"- {'x' * width}\n" * n


def alias_text() -> str:
    """An anchored 100-item list and as many aliases to it as the alias cap allows."""
    n = MAX_ALIAS_NODES // 101
    return "a: &a [" + ", ".join(["0"] * 100) + "]\nb:\n" + "- *a\n" * n


def nodes_of(text: str) -> int:
    return sum(
        1 for e in yaml.parse(text, Loader=yaml.CSafeLoader) if isinstance(e, yaml.NodeEvent)
    )


def parse_with(loader: str, text: str) -> Callable[[], object]:
    def run() -> object:
        _files.LOADER = _files.LOADERS[loader]
        try:
            return _files.parse_yaml(text)
        except BadText as exc:
            return exc

    return run


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--runs", type=int, default=3, help="runs per case (the median is shown)")
    ap.add_argument("--mb", type=float, default=0.5, help="size of the hostile cases, MB")
    ap.add_argument("--worst-only", action="store_true", help="only the worst cases at the caps")
    args = ap.parse_args()
    print(machine())
    print(f"PyYAML {yaml.__version__}, libyaml: {'libyaml' in _files.LOADERS}")
    mb_nodes = int(args.mb * 1e6 / 2)
    cases = {
        "scene, 4,000 objects": scene_text(4_000),
        f"{MAX_DEPTH} levels deep (the cap)": deep_text(args.mb),
        f"flat list, {mb_nodes:,} nodes": flat_text(mb_nodes),
        f"{MAX_ALIAS_NODES // 101:,} aliases (alias cap)": alias_text(),
    }
    print(f"\nmedian of {args.runs} runs; s/MB and µs/node (file nodes, aliases count once)")
    for name, text in {} if args.worst_only else cases.items():
        mb, nodes = len(text.encode()) / 1e6, nodes_of(text)
        c = (
            median_time(parse_with("libyaml", text), args.runs)
            if "libyaml" in _files.LOADERS
            else 0.0
        )
        py = median_time(parse_with("python", text), args.runs, warmup=0)
        print(
            f"{name:28s} {mb:4.2f} MB {nodes:7,} nodes: libyaml {c:5.2f} s, {c / mb:5.2f} s/MB, "
            f"{1e6 * c / nodes:5.1f} µs/node; python {py:5.2f} s, {py / mb:5.2f} s/MB, "
            f"{1e6 * py / nodes:5.1f} µs/node: libyaml takes {c / py:.2f}x the time"
        )
    if "libyaml" not in _files.LOADERS:
        return
    print("\nworst cases at the caps (libyaml), one run each:")
    cap_mb = _files.MAX_FILE_MB["scene file"]
    worst = {
        "scene, 10,000 objects (object cap)": scene_text(10_000),
        f"flat list of {MAX_YAML_NODES:,} nodes (node cap)": flat_text(MAX_YAML_NODES),
        f"{MAX_DEPTH} levels deep, {MAX_YAML_NODES:,} nodes": deep_text(nodes=MAX_YAML_NODES),
        f"mapping of {MAX_YAML_NODES // 2:,} keys (node cap)": mapping_text(MAX_YAML_NODES),
        f"{cap_mb:g} MB of strings, under the node cap": strings_text(cap_mb, MAX_YAML_NODES),
        f"{cap_mb:g} MB flat list (refused)": flat_text(int(cap_mb * 1e6 / 2) - 4),
    }
    for name, text in worst.items():
        t0 = time.perf_counter()
        out = parse_with("libyaml", text)()
        dt = time.perf_counter() - t0
        what = f"refused: {str(out)[:60]}..." if isinstance(out, BadText) else "read"
        print(f"{name:40s} {len(text.encode()) / 1e6:5.2f} MB: {dt:6.2f} s, {what}")


if __name__ == "__main__":
    main()

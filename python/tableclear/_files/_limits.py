"""What the file readers of :mod:`tableclear._files` share: the error of a bad text and
the caps on its structure."""

from __future__ import annotations

import json

MAX_FILE_MB_ENV = "TABLECLEAR_MAX_FILE_MB"
"""Environment variable: a size cap in MB for every file kind (overrides
:data:`tableclear._files.MAX_FILE_MB`)."""

MAX_DEPTH = 64
"""Deepest nesting of lists and mappings accepted in a YAML or JSON file."""

MAX_ALIAS_NODES = 100_000
"""Most nodes YAML aliases may add to a file (a billion-laughs file would add 10**9)."""

MAX_INT_DIGITS = 64
"""Longest integer literal accepted (a 64-bit integer has at most 20 digits)."""

MAX_YAML_NODES = 600_000
"""Most nodes (scalars, lists, mappings) in one YAML file. Reading costs per node more than
per byte (about 12 µs a node with libyaml on a slow machine): a flat list of 8 million
``0,`` fits in 16 MB and would take minutes, while this cap refuses any file within about
8 s. A scene of 10,000 objects (the object cap) has 160,000 nodes; each table, drop-off
or obstacle adds 10 to 20. ``TABLECLEAR_MAX_FILE_MB`` raises it in proportion
(:func:`tableclear._files.max_yaml_nodes`)."""


class BadText(ValueError):
    """A problem found while decoding or parsing text; ``line`` is 1-based, when known."""

    def __init__(self, msg: str, line: int | None = None, detail: str | None = None) -> None:
        self.msg = msg
        self.line = line
        self.detail = detail or msg
        super().__init__(msg if line is None else f"line {line}: {msg}")


def _shown(value: object) -> str:
    """A short JSON-ish rendering of a value for an error message (never a huge string)."""
    if isinstance(value, dict):
        return "{...}"
    if isinstance(value, list | tuple) and len(value) > 8:
        return f"[... {len(value)} items]"
    try:
        shown = json.dumps(value, default=str)
    except (ValueError, RecursionError):
        shown = "..."
    return shown if len(shown) <= 80 else shown[:77] + "..."

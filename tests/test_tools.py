"""The derivation scripts in tools/ reproduce the constants the Rust core uses."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_atan_coefficients_are_the_ones_in_the_kernel() -> None:
    run = subprocess.run(
        [sys.executable, str(ROOT / "tools" / "atan_coefficients.py")],
        capture_output=True,
        text=True,
        check=True,
    )
    derived = [float(v) for v in re.findall(r"^\s+(-?[0-9.e-]+),$", run.stdout, re.M)]
    source = (ROOT / "src" / "kinematics" / "lanes.rs").read_text()
    table = source[source.index("const ATAN_G") : source.index("];", source.index("const ATAN_G"))]
    used = [float(v) for v in re.findall(r"^\s+(-?[0-9.e_-]+),$", table.replace("_", ""), re.M)]
    assert len(derived) == 11
    assert used == derived

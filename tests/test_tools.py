"""The derivation scripts in tools/ reproduce the constants the Rust core uses."""

from __future__ import annotations

import importlib.util
import re
import subprocess
import sys
from pathlib import Path

import numpy as np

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
    assert len(derived) == len(used) == 11
    # The fit is a least-squares solve in LAPACK whose result depends on the CPU kernel that
    # OpenBLAS picks, and the monomial coefficients of a degree-10 fit are ill-conditioned
    # (they differ by up to 4e-5 between an AVX-512 and an AVX2 machine while the polynomials
    # agree to float64 rounding). So the kernel's constants must meet the script's own
    # criterion: float64 atan within 5e-17 of the 50-digit series on the whole interval.
    spec = importlib.util.spec_from_file_location(
        "atan_coefficients", ROOT / "tools" / "atan_coefficients.py"
    )
    assert spec is not None and spec.loader is not None
    tool = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(tool)
    assert tool.worst_error(np.array(used)) < 5e-17
    assert tool.worst_error(np.array(used)[:-1]) > 5e-17  # no coefficient is superfluous

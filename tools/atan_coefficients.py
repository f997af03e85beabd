"""Derive the polynomial behind the batch IK's ``atan2`` (``src/kinematics/lanes.rs``).

After folding into the first octant and one more reduction, the kernel needs
``atan(u) = u + u z G(z)`` with ``z = u^2`` for ``|u| <= tan(pi/8)``, where
``G(z) = (atan(sqrt z) / sqrt z - 1) / z = sum_k (-1)^k z^(k-1) / (2k + 1)`` (k >= 1).

This script fits ``G`` with Chebyshev interpolation of increasing degree, converts it to
powers of ``z`` (what the Rust Horner loop evaluates), and measures the largest error of the
resulting ``atan(u)`` in float64 against the series summed to 50 significant digits. It
prints the smallest degree at float64 rounding and its coefficients, lowest power first.

Run: ``python tools/atan_coefficients.py``.
"""

from __future__ import annotations

from decimal import Decimal, getcontext

import numpy as np

getcontext().prec = 50
TAN_PI_8 = Decimal(2).sqrt() - 1
ZMAX = float(TAN_PI_8 * TAN_PI_8)


def g_exact(z: Decimal) -> Decimal:
    """``G(z)`` from its alternating series, to 45 digits (z <= 0.18 converges fast)."""
    total, power, k = Decimal(0), Decimal(1), 1
    while True:
        term = (-1) ** k * power / (2 * k + 1)
        total += term
        if abs(term) < Decimal(10) ** -45:
            return total
        power *= z
        k += 1


def fit(degree: int, nodes: int = 400) -> np.ndarray:
    """Monomial coefficients in ``z`` of the Chebyshev interpolant of ``G`` on [0, ZMAX]."""
    x = np.cos(np.pi * (np.arange(nodes) + 0.5) / nodes)
    z = (x + 1.0) / 2.0 * ZMAX
    g = np.array([float(g_exact(Decimal(float(v)))) for v in z])
    in_x = np.polynomial.chebyshev.cheb2poly(np.polynomial.chebyshev.chebfit(x, g, degree))
    # Substitute x = 2 z / ZMAX - 1.
    in_z = np.polynomial.Polynomial(in_x)(np.polynomial.Polynomial([-1.0, 2.0 / ZMAX]))
    return np.asarray(in_z.coef, dtype=np.float64)


def worst_error(coef: np.ndarray, samples: int = 3000) -> float:
    """Largest |float64 atan(u) - exact| over ``u`` spread across [-tan(pi/8), tan(pi/8)]."""
    worst = Decimal(0)
    for u in np.linspace(-(ZMAX**0.5), ZMAX**0.5, samples):
        z = u * u
        acc = 0.0
        for c in coef[::-1]:
            acc = acc * z + c
        value = u + u * z * acc
        ud = Decimal(float(u))
        exact = ud + ud**3 * g_exact(ud * ud)
        worst = max(worst, abs(Decimal(float(value)) - exact))
    return float(worst)


def main() -> None:
    for degree in range(6, 14):
        coef = fit(degree)
        err = worst_error(coef)
        print(f"degree {degree}: worst |error| {err:.2e}")
        if err < 5e-17:  # below half an ulp of the largest |atan(u)| (0.39)
            print("coefficients, lowest power first:")
            for c in coef:
                print(f"    {float(c)!r},")
            return
    raise SystemExit("no degree up to 13 reached float64 rounding")


if __name__ == "__main__":
    main()

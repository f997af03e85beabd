"""Seeded synthetic problems that look like table clearing (benchmarks and tests).

Base poses are sampled around a rectangular table, facing it; navigation is distance over
speed plus heading change over turn rate, with a small per-direction asymmetry, closed
under shortest paths; each
object can be grasped from its nearest 10-30 % of the bases, at 4-8 s per grasp.
"""

from __future__ import annotations

import numpy as np

from tableclear import _core
from tableclear.planning.problem import Action, Problem


def table_problem(
    seed: int,
    num_objects: int,
    num_bases: int,
    table: tuple[float, float] = (1.6, 0.9),
    speed: float = 0.5,
    turn_rate: float = 1.0,
    with_end: bool = True,
) -> Problem:
    """A random table-clearing problem.

    Parameters
    ----------
    seed
        Seed of the generator; equal seeds give equal problems.
    num_objects, num_bases
        Problem size.
    table
        Table length and width in metres (centred at the origin).
    speed, turn_rate
        Base speed in m/s and turning rate in rad/s.
    with_end
        Whether to add an end pose (back at the start).
    """
    rng = np.random.default_rng(seed)
    w, h = table
    # Points on the perimeter, pushed 0.45-0.7 m outwards, heading towards the table.
    per = 2 * (w + h)
    t = rng.uniform(0, per, num_bases)
    px = np.where(
        t < w,
        t - w / 2,
        np.where(t < w + h, w / 2, np.where(t < 2 * w + h, 1.5 * w + h - t, -w / 2)),
    )
    py = np.where(
        t < w,
        -h / 2,
        np.where(t < w + h, t - w - h / 2, np.where(t < 2 * w + h, h / 2, per - t - h / 2)),
    )
    normal = np.where(
        t < w, 3 * np.pi / 2, np.where(t < w + h, 0.0, np.where(t < 2 * w + h, np.pi / 2, np.pi))
    )
    off = rng.uniform(0.45, 0.7, num_bases)
    bx, by = px + off * np.cos(normal), py + off * np.sin(normal)
    heading = normal + np.pi

    def cost(
        x0: float, y0: float, th0: float, x1: np.ndarray, y1: np.ndarray, th1: np.ndarray
    ) -> np.ndarray:
        dist = np.hypot(x1 - x0, y1 - y0)
        dth = np.abs(np.angle(np.exp(1j * (th1 - th0))))
        return np.asarray(dist / speed + dth / turn_rate, dtype=np.float64)

    nav = np.stack([cost(bx[i], by[i], heading[i], bx, by, heading) for i in range(num_bases)])
    nav *= 1.0 + 0.1 * rng.random((num_bases, num_bases))
    np.fill_diagonal(nav, 0.0)
    # The robot may drive through other poses, so times are their own shortest paths.
    nav = _core.min_plus_closure(nav)
    sx, sy, sth = 0.0, -h / 2 - 2.0, np.pi / 2
    start = cost(sx, sy, sth, bx, by, heading)
    end = cost(sx, sy, sth + np.pi, bx, by, heading + np.pi) if with_end else None
    ox = rng.uniform(-w / 2 + 0.05, w / 2 - 0.05, num_objects)
    oy = rng.uniform(-h / 2 + 0.05, h / 2 - 0.05, num_objects)
    actions: list[Action] = []
    for n in range(num_objects):
        m = max(1, round(rng.uniform(0.1, 0.3) * num_bases))
        near = np.argsort(np.hypot(bx - ox[n], by - oy[n]), kind="stable")[:m]
        for b in sorted(int(x) for x in near):
            actions.append(Action(n, b, float(rng.uniform(4.0, 8.0))))
    return Problem(
        num_objects, num_bases, start, nav, actions, end_nav=end, source=f"table(seed={seed})"
    )

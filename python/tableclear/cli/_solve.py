"""``tableclear solve PROBLEM``: sequence a problem file (JSON, TSPLIB or GTSP-LIB)."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated

import typer
from rich.console import Console
from rich.table import Table

from tableclear.cli._app import app, console
from tableclear.errors import UserInputError
from tableclear.planning.plan import DropoffVisit, Plan
from tableclear.planning.problem import Problem
from tableclear.planning.solve import METHODS, solve
from tableclear.planning.tsplib import read_tsplib, solve_tsplib
from tableclear.planning.validate import check_plan

TSPLIB_SUFFIXES = (".tsp", ".atsp", ".gtsp", ".gtp")


def check_method(method: str) -> str:
    """Validate a ``--method`` value (shared with ``tableclear plan``)."""
    if method not in METHODS:
        raise UserInputError(f"--method {method!r} is unknown; choose one of {', '.join(METHODS)}")
    return method


def solve_file(
    path: Path,
    method: str = "dp",
    time_limit: float | None = None,
    memory_gib: float = 8.0,
) -> tuple[Problem, Plan]:
    """Load ``path`` (by suffix), solve it and validate the plan independently.

    Parameters
    ----------
    path
        A ``tableclear-problem/1`` ``.json`` file, or a TSPLIB / GTSP-LIB file.
    method, time_limit, memory_gib
        Solver, time limit in seconds, and the DP's memory budget in GiB.
    """
    check_method(method)
    if not memory_gib > 0:
        raise UserInputError(f"--memory-gib {memory_gib!r} must be positive")
    budget = int(memory_gib * (1 << 30))
    if not path.exists():
        raise UserInputError(f"{path}: no such file")
    suffix = path.suffix.lower()
    if suffix in TSPLIB_SUFFIXES:
        problem, plan = solve_tsplib(read_tsplib(path), method, time_limit, budget)
    elif suffix == ".json":
        problem = Problem.load(path)
        plan = solve(problem, method, time_limit=time_limit, memory_budget=budget)
    else:
        raise UserInputError(
            f"{path}: unknown suffix {path.suffix!r}; expected .json (tableclear-problem/1) "
            f"or one of {', '.join(TSPLIB_SUFFIXES)}"
        )
    check_plan(problem, plan)
    return problem, plan


def render_plan(plan: Plan, out: Console, title: str = "plan") -> None:
    """Print a plan as a table followed by its cost, bound and timing."""
    table = Table(title=title, show_lines=False)
    for col in ("#", "object", "base", "nav [s]", "grasp [s]", "elapsed [s]"):
        table.add_column(col, justify="right")
    elapsed = 0.0
    i = 0
    for s in plan.steps():
        if isinstance(s, DropoffVisit):
            elapsed += s.nav + s.unload
            table.add_row(
                "", f"drop-off {s.dropoff}", "", f"{s.nav:.3f}", f"{s.unload:.3f}", f"{elapsed:.3f}"
            )
            continue
        i += 1
        elapsed += s.nav + s.grasp
        table.add_row(
            str(i), str(s.object), str(s.base), f"{s.nav:.3f}", f"{s.grasp:.3f}", f"{elapsed:.3f}"
        )
    if plan.end_nav is not None:
        elapsed += plan.end_nav
        table.add_row("end", "", "", f"{plan.end_nav:.3f}", "", f"{elapsed:.3f}")
    out.print(table)
    proof = "optimal (proven)" if plan.optimal else f"gap ≤ {100 * plan.gap:.2f} %"
    out.print(
        f"[bold]cost {plan.cost:.6g}[/] · {proof} · lower bound {plan.lower_bound:.6g} · "
        f"method {plan.method} · {1000 * plan.solve_time_s:.1f} ms",
        highlight=False,
    )
    if "tour" in plan.stats:
        out.print("tour: " + " ".join(str(v) for v in plan.stats["tour"]), highlight=False)
    for x in plan.left:
        out.print(f"left on the table: object {x['object']}: {x['reason']}", highlight=False)


@app.command("solve")
def solve_command(
    problem: Annotated[
        Path, typer.Argument(help="Problem: .json (tableclear-problem/1), .tsp or .gtsp.")
    ],
    method: Annotated[
        str, typer.Option("--method", "-m", help=f"One of: {', '.join(METHODS)}.")
    ] = "dp",
    as_json: Annotated[bool, typer.Option("--json", help="Print the plan as JSON.")] = False,
    time_limit: Annotated[
        float | None,
        typer.Option(
            "--time-limit", help="Seconds; past it the DP returns its incumbent and a bound."
        ),
    ] = None,
    output: Annotated[
        Path | None, typer.Option("-o", "--output", help="Write the plan JSON here.")
    ] = None,
    memory_gib: Annotated[
        float, typer.Option("--memory-gib", help="Memory budget of the DP in GiB.")
    ] = 8.0,
) -> None:
    """Choose an action per object and the grasp order minimising navigation + grasp time."""
    if time_limit is not None and not time_limit >= 0:
        raise UserInputError(f"--time-limit {time_limit!r} must be >= 0 seconds")
    _, plan = solve_file(problem, method, time_limit, memory_gib)
    if output is not None:
        plan.save(output)
    if as_json:
        typer.echo(json.dumps(plan.to_json(), indent=1))
    else:
        render_plan(plan, console, title=str(problem))

"""``tableclear plan SCENE``: scene -> costs -> plan, with an optional Fig. 1c-style plot."""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Annotated, Any

import typer
from rich.console import Console
from rich.table import Table

from tableclear._io import atomic_write_text
from tableclear.cli._app import app, console, err_console
from tableclear.cli._costs import (
    BlindOpt,
    LambdaOpt,
    MarginOpt,
    NoCacheOpt,
    PhiOpt,
    check_grid,
    check_margin,
)
from tableclear.cli._options import (
    ObjectsOpt,
    RobotOpt,
    check_nonnegative,
    check_plot,
    check_seed,
    check_time_limit,
    robot_and_library,
)
from tableclear.cli._solve import (
    METHOD_HELP,
    SEED_HELP,
    THREADS_HELP,
    TIME_LIMIT_HELP,
    MetaProgress,
    check_method,
    method_text,
    proof_text,
)
from tableclear.costs.collisions import DEFAULT_MARGIN
from tableclear.errors import UserInputError
from tableclear.pipeline import PlannedVisit, ScenePlan, plan_scene
from tableclear.planning.solve import DEFAULT_METHOD
from tableclear.planning.validate import check_plan
from tableclear.plots import plot_plan
from tableclear.reachability.cache import NpzCache
from tableclear.refine import DEFAULT_FINE, RefinedPlan, polish_level, refine_plan, refine_problems
from tableclear.scene import load_scene

RefineOpt = Annotated[
    bool,
    typer.Option(
        "--refine",
        help="Coarse-to-fine: plan on the --lambda/--phi grid, then on the fine grid "
        "(--fine-lambda/--fine-phi) around that plan's base poses, and solve again.",
    ),
]
PolishOpt = Annotated[
    bool,
    typer.Option(
        "--polish",
        help="With --refine: then move each base pose on a grid of half the fine steps within "
        "one fine step, keeping the objects grasped from it.",
    ),
]
FineLambdaOpt = Annotated[
    float | None,
    typer.Option(
        "--fine-lambda",
        help=f"With --refine: translation step of the fine grid, m [default: {DEFAULT_FINE[0]:g}].",
    ),
]
FinePhiOpt = Annotated[
    float | None,
    typer.Option(
        "--fine-phi",
        help=f"With --refine: yaw step of the fine grid, degrees [default: {DEFAULT_FINE[1]:g}].",
    ),
]


def check_refine(
    refine: bool, lam: float, phi: float, fine_lam: float | None, fine_phi: float | None
) -> tuple[float, float]:
    """The fine grid of ``--refine`` (defaults filled in), validated against the coarse one."""
    if not refine:
        given = [
            n for n, v in (("--fine-lambda", fine_lam), ("--fine-phi", fine_phi)) if v is not None
        ]
        if given:
            raise UserInputError(f"{' and '.join(given)}: only with --refine")
        return DEFAULT_FINE
    fine = (
        DEFAULT_FINE[0] if fine_lam is None else fine_lam,
        DEFAULT_FINE[1] if fine_phi is None else fine_phi,
    )
    if problems := refine_problems((lam, phi), fine, ("--lambda", "--fine-lambda")):
        raise UserInputError(*problems)
    return fine


def _levels(n: int) -> str:
    return f"{n} intermediate level" + ("s" if n > 1 else "")


def render_refinement(rp: RefinedPlan, out: Console) -> None:
    """One line: the plan was refined, coarse and refined cost, the saving, the times."""
    assert rp.coarse is not None
    cg, s = rp.coarse.costs.grid, rp.seconds
    note = " (the fine plan was worse: kept the coarse one)" if rp.kept_coarse else ""
    if rp.fine_plan is not None:
        note += f" and polished (fine grid {rp.fine_plan.plan.cost:.2f} s)"
    out.print(
        f"[bold]refined[/]{note}: coarse λ = {cg.lam:g} m, φ = {math.degrees(cg.phi):g}° "
        f"cost {rp.coarse_cost:.2f} s → fine λ = {rp.fine[0]:g} m, φ = {rp.fine[1]:g}° "
        f"cost {rp.plan.cost:.2f} s: saving {rp.saving:.2f} s ({rp.saving_pct:.1f} %); "
        f"time {s.get('coarse', 0.0):.2f} s coarse + "
        f"{s.get('total', 0.0) - s.get('coarse', 0.0):.2f} s refining"
        + (f" ({_levels(len(rp.via))})" if rp.via else ""),
        highlight=False,
    )


def render_scene_plan(sp: ScenePlan, out: Console, title: str) -> None:
    """Print a scene plan: one row per grasp, with its base pose, grasp and times, and one
    per drop-off visit; with a finite tray, the load after each row."""
    t = Table(title=title)
    cols = ["#", "object", "base x y yaw", "grasp", "nav s", "pick s", "t s"]
    blocked = any(s.after for s in sp.steps)
    capacity = sp.problem.capacity
    if capacity is not None:
        cols.append("tray")
    if blocked:
        cols.append("after")
    for col in cols:
        t.add_column(
            col, justify="left" if col in ("object", "grasp", "after") else "right", no_wrap=True
        )
    elapsed = 0.0
    load = 0
    i = 0
    for s in sp.stops():
        if isinstance(s, PlannedVisit):
            elapsed += s.nav + s.unload
            load = 0
            x, y, yaw = s.pose
            t.add_row(
                "",
                f"[bold]drop-off {s.dropoff_id}[/]",
                f"{x:+.2f} {y:+.2f} {math.degrees(yaw):+4.0f}°",
                f"unload {s.load}",
                f"{s.nav:.2f}",
                f"{s.unload:.2f}",
                f"{elapsed:.2f}",
                *([f"0/{capacity}"] if capacity is not None else []),
                *([""] if blocked else []),
            )
            continue
        i += 1
        elapsed += s.nav + s.pick
        load += sp.problem.actions[s.action].load
        x, y, yaw = s.base
        t.add_row(
            str(i),
            s.object_id,
            f"{x:+.2f} {y:+.2f} {math.degrees(yaw):+4.0f}°",
            s.grasp,
            f"{s.nav:.2f}",
            f"{s.pick:.2f}",
            f"{elapsed:.2f}",
            *([f"{load}/{capacity}"] if capacity is not None else []),
            *([", ".join(s.after)] if blocked else []),
        )
    out.print(t)
    if blocked:
        out.print("after: the objects a grasp's motion would hit, so they are grasped before it")
    if sp.visits:
        out.print(
            f"{len(sp.visits)} drop-off visits; pick s of a visit is its unload time"
            + (f"; tray: slots used of {capacity}" if capacity is not None else ""),
            highlight=False,
        )
    p = sp.plan
    out.print(
        f"[bold]total {p.cost:.2f} s[/] · {proof_text(p)} · {method_text(p)} · solved in "
        f"{1000 * p.solve_time_s:.1f} ms · {len(sp.costs.bases)} candidate base poses",
        highlight=False,
    )
    for w in sp.costs.warnings:
        out.print(f"[yellow]warning:[/] {w}")
    for oid in sp.unreachable:
        rep = next(o for o in sp.costs.objects if o.id == oid)
        out.print(f"[yellow]not planned (unreachable):[/] {oid} ({rep.class_name}): {rep.reason}")
    for oid, why in sp.left:
        out.print(f"[yellow]left on the table:[/] {oid}: {why}", highlight=False)


@app.command("plan")
def plan_command(
    scene: Annotated[Path, typer.Argument(help="Scene file (.yaml or .json).")],
    method: Annotated[str, typer.Option("--method", "-m", help=METHOD_HELP)] = DEFAULT_METHOD,
    as_json: Annotated[bool, typer.Option("--json", help="Print the plan as JSON.")] = False,
    plot: Annotated[
        Path | None, typer.Option("--plot", help="Write a PNG of the plan (Fig. 1c style).")
    ] = None,
    output: Annotated[
        Path | None, typer.Option("-o", "--output", help="Write the plan JSON here.")
    ] = None,
    lam: LambdaOpt = 0.25,
    phi: PhiOpt = 45.0,
    time_limit: Annotated[float | None, typer.Option("--time-limit", help=TIME_LIMIT_HELP)] = None,
    seed: Annotated[int, typer.Option("--seed", help=SEED_HELP)] = 0,
    threads: Annotated[int, typer.Option("--threads", help=THREADS_HELP)] = 0,
    no_cache: NoCacheOpt = False,
    margin: MarginOpt = DEFAULT_MARGIN,
    geometry_blind: BlindOpt = False,
    refine: RefineOpt = False,
    fine_lam: FineLambdaOpt = None,
    fine_phi: FinePhiOpt = None,
    polish: PolishOpt = False,
    robot: RobotOpt = None,
    objects: ObjectsOpt = None,
) -> None:
    """Plan base poses, grasps and their order for a scene, minimising the total time.

    With --refine, --lambda/--phi give the coarse grid and the plan is refined on the fine
    grid around its base poses. The metaheuristic's progress goes to stderr, so --json
    output stays clean.
    """
    check_method(method)
    check_time_limit(time_limit)
    check_seed(seed)
    check_nonnegative(threads, "--threads")
    check_grid(lam, phi)
    check_plot(plot)
    check_margin(margin)
    fine = check_refine(refine, lam, phi, fine_lam, fine_phi)
    if polish and not refine:
        raise UserInputError("--polish: only with --refine")
    rob, lib = robot_and_library(robot, objects)
    sc = load_scene(str(scene), library=lib, robot=rob)
    with MetaProgress(err_console) as progress:
        opts: dict[str, Any] = {
            "robot": rob,
            "library": lib,
            "method": method,
            "time_limit": time_limit,
            "cache": NpzCache(enabled=not no_cache),
            "object_collisions": not geometry_blind,
            "margin": margin,
            "seed": seed,
            "threads": threads,
            "progress": progress,
        }
        sp: ScenePlan = (
            refine_plan(
                sc,
                coarse=(lam, phi),
                fine=fine,
                polish=polish_level(fine) if polish else None,
                **opts,
            )
            if refine
            else plan_scene(sc, lam=lam, phi_deg=phi, **opts)
        )
    check_plan(sp.problem, sp.plan)
    if output is not None:
        atomic_write_text(output, json.dumps(sp.to_json(), indent=1) + "\n")
    if plot is not None:
        plot_plan(sp, plot)
    if as_json:
        typer.echo(json.dumps(sp.to_json(), indent=1))
    else:
        render_scene_plan(sp, console, title=str(scene))
        if isinstance(sp, RefinedPlan):
            render_refinement(sp, console)
        if plot is not None:
            console.print(f"wrote {plot}")

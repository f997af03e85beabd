"""``tableclear robot show`` and ``tableclear objects show``: inspect a robot model file or
preset and an object library."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Annotated

import numpy as np
import typer
from rich.table import Table

from tableclear.cli._app import app, console
from tableclear.errors import UserInputError
from tableclear.robot import RobotModel, load_robot
from tableclear.robot.kinematics import kinematics_of
from tableclear.robot.model import UrdfArmSpec
from tableclear.robot.presets import preset_names, preset_reach
from tableclear.scene.library import ObjectClass, ObjectLibrary, load_library

robot_app = typer.Typer(
    help="Inspect robot model files (tableclear-robot/1).", no_args_is_help=True
)
app.add_typer(robot_app, name="robot")


def robot_summary(robot: RobotModel) -> Table:
    """A table of the robot's main figures."""
    kin = kinematics_of(robot)
    t = Table(title=f"robot {robot.name}", show_header=False)
    if isinstance(robot.arm, UrdfArmSpec):
        c = robot.arm.chain
        arm = (
            f"{robot.arm.model} from {c.source} ({c.base_link} -> {c.tip_link}, {c.dof} joints), "
            f"reach bound {kin.reach():.3f} m (first to last joint)"
        )
    else:
        arm = f"{robot.arm.model}, reach {kin.reach():.3f} m (shoulder to wrist)"
        if robot.arm.model.lower() in preset_names():
            arm += f"; datasheet reach {preset_reach(robot.arm.model):.2f} m"
    t.add_row("arm", arm)
    t.add_row("joint speed", ", ".join(f"{np.degrees(v):.0f}" for v in kin.velocity) + " deg/s")
    t.add_row(
        "joint accel / jerk",
        f"{max(kin.acceleration):g} rad/s², {max(kin.jerk):g} rad/s³",
    )
    m = robot.arm.mount.position
    t.add_row("arm mount (base frame)", f"x {m[0]:.3f}, y {m[1]:.3f}, z {m[2]:.3f} m")
    b = robot.base
    t.add_row(
        "base",
        f"{b.model} ({b.drive} drive), {b.length:.2f} m x {b.width:.2f} m, circumradius "
        f"{b.circumradius:.3f} m",
    )
    t.add_row("base speed", f"{b.max_linear_speed:g} m/s, {b.max_angular_speed:g} rad/s")
    g = robot.gripper
    t.add_row(
        "gripper",
        f"{g.model}, TCP {g.tcp.position[2]:.3f} m from flange, close {g.close_time:g} s, open {g.open_time:g} s",
    )
    t.add_row("tray", f"{robot.tray.slots} slots")
    caps = robot.collision.capsules if robot.collision is not None else ()
    t.add_row("collision", f"{len(caps)} capsules" if caps else "none (no collision checks)")
    return t


@robot_app.command("show")
def show_cmd(
    file: Annotated[
        str | None,
        typer.Argument(
            help="Robot file, or an arm preset ("
            + ", ".join(preset_names())
            + "); the shipped UR5e + MiR100 by default.",
            metavar="[FILE|PRESET]",
        ),
    ] = None,
) -> None:
    """Print a robot model's arm, base and gripper figures."""
    console.print(robot_summary(load_robot(file)))


@robot_app.command("capsules")
def capsules_cmd(
    file: Annotated[Path, typer.Argument(help="Robot file with a URDF arm (arm: {urdf: ...}).")],
    padding: Annotated[
        float, typer.Option(help="Grow every capsule's radius by this much, m.")
    ] = 0.005,
    out: Annotated[
        Path | None,
        typer.Option("--out", "-o", help="Write the collision section here (else print it)."),
    ] = None,
) -> None:
    """Fit collision capsules to a URDF arm's link geometry and print them as the robot
    file's ``collision`` section (conservative: each capsule holds its links' convex hull).

    The fingers (links behind the gripper's own joints) are left out: add ``finger-*``
    capsules, and list the capsules to exempt from the base check in ``base_exempt``."""
    import yaml

    from tableclear._io import atomic_write_text
    from tableclear.robot.capsule_fit import fit_chain_capsules

    robot = load_robot(file)
    if not isinstance(robot.arm, UrdfArmSpec):
        raise UserInputError(f"{file}: arm: not a URDF arm; capsules are fitted to URDF links")
    arm = robot.arm
    fit = fit_chain_capsules(arm.urdf, arm.base_link, arm.tip_link, padding)
    if not fit.capsules:
        raise UserInputError(
            f"{arm.urdf}: no link of the chain {arm.base_link} -> {arm.tip_link} has a "
            "<collision> or <visual> geometry to fit capsules to"
        )
    height = robot.collision.base_height if robot.collision is not None else 0.35
    section = {
        "collision": {
            "capsules": [c.to_spec() for c in fit.capsules],
            "base_exempt": [fit.capsules[0].name] if fit.capsules[0].frame == 0 else [],
            "base_height": height,
        }
    }
    notes = [
        f"# Fitted by `tableclear robot capsules {file}` to {arm.urdf} (padding {padding:g} m).",
        "# Each capsule holds the convex hull of its links' geometry in its link frame.",
    ]
    if fit.skipped:
        notes.append("# Left out (behind joints off the arm chain): " + ", ".join(fit.skipped))
    if fit.no_geometry:
        notes.append("# Links without geometry: " + ", ".join(fit.no_geometry))
    if robot.collision is None:
        notes.append("# base_height 0.35 m is a placeholder: give your base's body height.")
    text = "\n".join(notes) + "\n" + yaml.safe_dump(section, sort_keys=False)
    if out is None:
        console.print(text, markup=False, highlight=False, soft_wrap=True)
    else:
        atomic_write_text(out, text)
        console.print(f"wrote {len(fit.capsules)} capsules to {out}")


objects_app = typer.Typer(
    help="Inspect object library files (tableclear-objects/1).", no_args_is_help=True
)
app.add_typer(objects_app, name="objects")


def _symmetry_text(c: ObjectClass) -> str:
    n = c.yaw_symmetry
    turn = "any yaw" if math.isinf(n) else ("none" if n == 1 else f"yaw {360 / n:g}°")
    return turn + ("" if c.symmetry else " (shape default)")


def library_summary(lib: ObjectLibrary) -> Table:
    """A table of a library's classes: shape, size, grasps, tray slots and symmetry."""
    t = Table(
        title=f"object library {lib.source}: {len(lib.names)} classes, gripper stroke "
        f"{lib.gripper_stroke * 1000:g} mm"
    )
    for col in ("class", "shape", "size (m)", "grasps", "tray slots", "symmetry"):
        t.add_column(col, no_wrap=col != "grasps")
    for c in lib.classes.values():
        if c.shape == "cylinder":
            size = f"Ø {c.size[0]:.3f}, h {c.height:.3f}"
        else:
            size = " x ".join(f"{v:.3f}" for v in c.size)
        shape = c.shape if c.mesh is None else f"mesh → {c.shape} ({Path(c.mesh).name})"
        grasps = ", ".join(
            g.name + (f" ({g.width * 1000:.0f} mm)" if g.width is not None else "")
            for g in c.grasps
        )
        t.add_row(
            c.name, shape, size, f"{len(c.grasps)}: {grasps}", str(c.tray_slots), _symmetry_text(c)
        )
    return t


@objects_app.command("show")
def objects_show_cmd(
    file: Annotated[
        Path | None,
        typer.Argument(help="Object library file; the shipped YCB library by default."),
    ] = None,
) -> None:
    """Validate an object library and print its classes, shapes, grasps, tray slots and
    symmetry (grasps include the copies the symmetry adds)."""
    console.print(library_summary(load_library(file)))

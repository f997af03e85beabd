"""Draw ``docs/collisions.png``: the robot's capsule model at a grasp whose motion hits a
neighbour, on a dense table, and print what it shows.

The action is the first step of the geometry-blind DP plan of
``random_scene(seed, 10, clutter="dense")`` that touches an object still on the table. Left:
the arm's and gripper's capsules at the grasp, with the objects (the grasped one green, the
ones its five legs hit red). Right: the same seen from above, with the base's footprint.

Run: ``python tools/collision_figure.py [--seed 0] [--out docs/collisions.png]``.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

import numpy as np

from tableclear import random_scene
from tableclear.costs.collisions import plan_contacts, plan_motions
from tableclear.costs.problem import compute_costs, to_problem
from tableclear.planning import solve
from tableclear.plots import _pyplot, save_figure
from tableclear.reachability.collision import CapsuleModel, dh_frames
from tableclear.reachability.objects import PickChecker, shape_centre
from tableclear.robot import default_robot
from tableclear.scene import default_library


def _capsule_surface(
    ax: Any, a: np.ndarray, b: np.ndarray, r: float, color: str, alpha: float
) -> None:
    axis = b - a
    n = np.linalg.norm(axis)
    z = axis / n if n > 1e-9 else np.array([0.0, 0.0, 1.0])
    x = np.cross(z, [1.0, 0.0, 0.0] if abs(z[0]) < 0.9 else [0.0, 1.0, 0.0])
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    t = np.linspace(0, 2 * np.pi, 16)
    # Cylinder between the end points, and a sphere at each end.
    s = np.linspace(0, 1, 2)
    T, S = np.meshgrid(t, s)
    pts = (
        a[:, None, None]
        + axis[:, None, None] * S
        + r * (x[:, None, None] * np.cos(T) + y[:, None, None] * np.sin(T))
    )
    ax.plot_surface(*pts, color=color, alpha=alpha, linewidth=0)
    u, v = np.meshgrid(t, np.linspace(0, np.pi, 8))
    for c in (a, b):
        sph = c[:, None, None] + r * np.array(
            [np.cos(u) * np.sin(v), np.sin(u) * np.sin(v), np.cos(v)]
        )
        ax.plot_surface(*sph, color=color, alpha=alpha, linewidth=0)


def _object_outline(obj: Any, T_world_object: np.ndarray) -> np.ndarray:
    """(2, 8, 3) bottom and top rings of an object's shape in the world."""
    kind, T_oc, size = shape_centre(obj)
    T = T_world_object @ T_oc
    if kind == 0:
        hx, hy, hz = size
        ring = np.array([[-hx, -hy], [hx, -hy], [hx, hy], [-hx, hy], [-hx, -hy]])
    else:
        a = np.linspace(0, 2 * np.pi, 25)
        ring = np.column_stack([size[0] * np.cos(a), size[0] * np.sin(a)])
        hz = size[2]
    out = []
    for z in (-hz, hz):
        p = np.column_stack([ring, np.full(len(ring), z), np.ones(len(ring))]) @ T.T
        out.append(p[:, :3])
    return np.stack(out)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", type=Path, default=Path("docs/collisions.png"))
    args = ap.parse_args()
    robot, lib = default_robot(), default_library()
    scene = random_scene(args.seed, 10, clutter="dense")
    blind = compute_costs(scene, object_collisions=False)
    plan = solve(to_problem(blind))
    motions = plan_motions(blind, [s.action for s in plan.sequence])
    found = plan_contacts(PickChecker(robot), scene, lib, motions)
    step = next(i for i, h in enumerate(found.objects) if h)
    hit = found.objects[step]
    gone = {int(n) for n in motions.obj[:step]}
    n_obj = int(motions.obj[step])
    print(
        f"scene random_scene({args.seed}, 10, clutter='dense'): step {step} of the blind plan "
        f"grasps {scene.objects[n_obj].id} ({blind.action_grasp[plan.sequence[step].action]}) "
        f"and hits {', '.join(scene.objects[m].id for m in hit)}"
    )
    caps = CapsuleModel.of(robot)
    assert caps is not None
    f = dh_frames(robot.arm.dh.array(), motions.q_grasp[step][None])[0]
    T_wa = motions.T_world_arm[step]
    seg = []
    for c in range(len(caps.names)):
        fr = f[caps.frame[c]]
        pa = (T_wa @ fr @ np.r_[caps.a[c], 1.0])[:3]
        pb = (T_wa @ fr @ np.r_[caps.b[c], 1.0])[:3]
        seg.append((pa, pb, float(caps.radius[c])))

    plt = _pyplot()
    fig = plt.figure(figsize=(11, 5), dpi=100)
    ax = fig.add_subplot(1, 2, 1, projection="3d")
    for pa, pb, r in seg:
        _capsule_surface(ax, pa, pb, r, "#7a8fa6", 0.55)
    for m, o in enumerate(scene.objects):
        if m in gone:
            continue
        ring = _object_outline(lib[o.class_name], o.T_world_object)
        color = "#2ca02c" if m == n_obj else "#d62728" if m in hit else "#555555"
        for k in range(2):
            ax.plot(*ring[k].T, color=color, lw=1.2)
        for p, q in zip(ring[0][::3], ring[1][::3], strict=True):
            ax.plot(*np.stack([p, q]).T, color=color, lw=0.8)
    centre = np.mean([p for p, _, _ in seg], axis=0)
    for i, lim in enumerate((0.6, 0.6, 0.5)):
        getattr(ax, f"set_{'xyz'[i]}lim")(centre[i] - lim, centre[i] + lim)
    ax.set_box_aspect((1.2, 1.2, 1.0))
    ax.view_init(elev=22, azim=-60)
    ax.set_title("capsules at the grasp; grasped (green), hit along the pick (red)", fontsize=10)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")

    ax2 = fig.add_subplot(1, 2, 2)
    from tableclear.plots import draw_scene

    draw_scene(ax2, scene.model_copy(update={"objects": [
        o for m, o in enumerate(scene.objects) if m not in gone
    ]}), color="#bbbbbb")  # fmt: skip
    for m in [n_obj, *hit]:
        ring = _object_outline(lib[scene.objects[m].class_name], scene.objects[m].T_world_object)
        ax2.fill(*ring[1][:, :2].T, color="#2ca02c" if m == n_obj else "#d62728", zorder=4)
    for pa, pb, r in seg:
        ax2.plot([pa[0], pb[0]], [pa[1], pb[1]], color="#34495e", lw=max(1.0, 220 * r), alpha=0.5,
                 solid_capstyle="round", zorder=5)  # fmt: skip
    base = blind.bases[blind.action_base[plan.sequence[step].action]]
    b = robot.base
    corners = np.array([[-1, -1], [1, -1], [1, 1], [-1, 1], [-1, -1]]) * [b.length / 2, b.width / 2]
    c, s = np.cos(base[2]), np.sin(base[2])
    fp = corners @ np.array([[c, s], [-s, c]]) + base[:2]
    ax2.plot(*fp.T, color="#1f77b4", lw=1.5)
    ax2.set_aspect("equal")
    lo = np.minimum(fp.min(axis=0), [-scene.table.size[0] / 2, -scene.table.size[1] / 2]) - 0.2
    hi = np.maximum(fp.max(axis=0), [scene.table.size[0] / 2, scene.table.size[1] / 2]) + 0.2
    ax2.set_xlim(lo[0], hi[0])
    ax2.set_ylim(lo[1], hi[1])
    ax2.set_title("from above: base footprint (blue), arm at the grasp", fontsize=10)
    fig.tight_layout()
    save_figure(fig, args.out)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()

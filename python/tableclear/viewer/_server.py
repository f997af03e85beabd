"""The viewer: a viser server with the target drawn and its controls."""

from __future__ import annotations

import contextlib
import socket
import threading
import time
from collections.abc import Callable
from typing import Any

import numpy as np
import viser

from tableclear.errors import UserInputError
from tableclear.pipeline import ScenePlan, plan_scene
from tableclear.planning.solve import DEFAULT_METHOD, METHODS
from tableclear.robot.kinematics import kinematics_of
from tableclear.robot.model import RobotModel, default_robot
from tableclear.scene import check_scene
from tableclear.scene.schema import Scene
from tableclear.viewer._plan import (
    Candidate,
    add_candidates,
    add_path,
    add_plan,
    candidates,
    step_candidate,
)
from tableclear.viewer._replay import Replay, simulate_again
from tableclear.viewer._robot import RobotView
from tableclear.viewer._scene import add_cameras, add_object, add_objects, add_room
from tableclear.viewer._target import ViewTarget

PHASES = ("pre-grasp", "grasp", "lift")


def check_port(host: str, port: int) -> None:
    """Refuse a port out of range or already bound on ``host`` (viser would silently take
    the next one)."""
    if not 0 <= port <= 65535:
        raise UserInputError(f"--port: must be in 0..65535, got {port}")
    try:
        infos = socket.getaddrinfo(host, port, type=socket.SOCK_STREAM)
    except (socket.gaierror, UnicodeError) as exc:
        raise UserInputError(f"--host: cannot resolve '{host}': {exc}") from None
    if port == 0:
        return
    family, kind, proto, _, addr = infos[0]
    with socket.socket(family, kind, proto) as s:
        s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        try:
            s.bind(addr)
        except OSError as exc:
            raise UserInputError(
                f"--port: port {port} on {host} is in use or not available ({exc.strerror})"
            ) from None


def _phase_q(c: Candidate, phase: str) -> tuple[float, ...]:
    return {"pre-grasp": c.q_pre, "grasp": c.q, "lift": c.q_lift}[phase]


class Viewer:
    """A running viewer of one target.

    Parameters
    ----------
    target
        What to show (see :func:`tableclear.viewer.load_target`).
    host, port
        Where to listen: loopback by default; port 0 takes a free one.
    robot
        The robot model drawn (the shipped UR5e on a MiR100 by default).
    """

    def __init__(
        self,
        target: ViewTarget,
        host: str = "127.0.0.1",
        port: int = 8080,
        robot: RobotModel | None = None,
    ) -> None:
        check_port(host, port)
        self.target = target
        self.server = viser.ViserServer(host=host, port=port, label="tableclear", verbose=False)
        if port != 0 and self.server.get_port() != port:
            self.server.stop()
            raise UserInputError(f"--port: port {port} on {host} is in use")
        self.robot_model = robot or (
            target.plan.costs.robot if target.plan else (target.robot or default_robot())
        )
        self.nodes: dict[str, Any] = {}
        self._draw()

    @property
    def url(self) -> str:
        """The page's address."""
        host = self.server.get_host()
        shown = f"[{host}]" if ":" in host else host
        return f"http://{shown}:{self.server.get_port()}"

    # -- drawing --------------------------------------------------------------------------------

    def _draw(self) -> None:
        t = self.target
        s = self.server.scene
        s.set_up_direction("+z")
        s.add_grid(
            "/floor",
            width=20.0,
            height=20.0,
            cell_size=0.5,
            plane="xy",
            position=(0.0, 0.0, -0.001),
        )
        for root in ("/labels", "/objects", "/truth", "/cameras"):
            s.add_frame(root, show_axes=False)
        self.nodes.update(add_room(s, t.scene))
        for oid, h in add_objects(s, t.scene, library=t.library).items():
            self.nodes[f"/objects/{oid}"] = h
        if t.truth is not None:
            for oid, h in add_objects(
                s, t.truth, "/truth", opacity=0.35, label=False, library=t.library
            ).items():
                self.nodes[f"/truth/{oid}"] = h
        if t.rig is not None:
            for cid, h in add_cameras(s, t.rig).items():
                self.nodes[f"/cameras/{cid}"] = h
        self.robot = RobotView(s, self.robot_model)
        self.nodes["/robot"] = self.robot.root
        start = tuple(float(v) for v in t.scene.robot.start)
        self.robot.set(kinematics_of(self.robot_model).home, (start[0], start[1], start[2]))
        self._look_at_scene()
        gui = self.server.gui
        gui.add_markdown(f"**tableclear** · {t.title}")
        sp = t.plan
        if sp is None:
            gui.add_markdown("no plan: the scene has no object")
            return
        self._plan_folder: Any = None
        self._show_plan(sp)
        self._whatif_controls()
        self.replay: Replay | None = None
        if t.report is not None and t.truth is not None:
            res = simulate_again(sp, t.truth, t.report)
            self.replay = Replay(self.server, sp, t.truth, res, self.robot)
            was = t.report.get("execution", {}).get("total_time")
            gui.add_markdown(
                f"replay: simulated again from the report: {res.total_time:.2f} s"
                + (f" (the report: {was:.2f} s)" if isinstance(was, float) else "")
            )
        self._path = threading.Thread(target=self._draw_path, args=(sp,), daemon=True)
        self._path.start()

    def _show_plan(self, sp: ScenePlan) -> None:
        """Draw a plan and its controls, replacing the ones shown."""
        s = self.server.scene
        if self._plan_folder is not None:
            self._plan_folder.remove()
            for root in ("/plan", "/candidates", "/labels/plan"):
                h = s.get_handle_by_name(root)
                if h is not None:
                    h.remove()
            self.nodes = {
                k: v for k, v in self.nodes.items() if not k.startswith(("/plan", "/candidates"))
            }
        self.plan = sp
        self.nodes.update(add_plan(s, sp))
        self._plan_folder = self.server.gui.add_folder("Plan")
        with self._plan_folder:
            self._plan_controls(sp)

    def replan(
        self,
        scene: Scene | None = None,
        method: str = DEFAULT_METHOD,
        lam: float = 0.25,
        phi_deg: float = 45.0,
    ) -> ScenePlan:
        """Recompute the costs and the plan (of ``scene``, default: the one shown) and redraw
        them; returns the new plan."""
        sc = scene if scene is not None else self.plan.scene
        sp = plan_scene(sc, method=method, lam=lam, phi_deg=phi_deg)
        if scene is not None:
            for o in scene.objects:
                add_object(self.server.scene, "/objects", o, library=self.target.library)
        self._show_plan(sp)
        self.wait_drawn()
        self._path = threading.Thread(target=self._draw_path, args=(sp,), daemon=True)
        self._path.start()
        return sp

    def _whatif_controls(self) -> None:
        gui = self.server.gui
        with gui.add_folder("What if", expand_by_default=False):
            lam = gui.add_slider("λ (m)", 0.1, 0.5, 0.05, 0.25)
            phi = gui.add_slider("φ (°)", 15.0, 90.0, 15.0, 45.0)
            methods = [m for m in METHODS if m != "brute"]
            method = gui.add_dropdown("method", methods, initial_value=DEFAULT_METHOD)
            ids = [o.id for o in self.plan.scene.objects]
            which = gui.add_dropdown("move object", ids)
            delta = gui.add_vector2("by dx, dy (m)", (0.0, 0.0), step=0.01)
            go = gui.add_button("recompute costs and plan")
            status = gui.add_markdown("")

        def run(_: Any) -> None:
            go.disabled = True
            status.content = "planning ..."
            try:
                scene = None
                dx, dy = (float(v) for v in delta.value)
                if dx or dy:
                    scene = moved(self.plan.scene, which.value, dx, dy)
                t0 = time.perf_counter()
                sp = self.replan(scene, method.value, float(lam.value), float(phi.value))
                status.content = (
                    f"{sp.plan.cost:.2f} s ({sp.plan.method}) in {time.perf_counter() - t0:.2f} s"
                )
                delta.value = (0.0, 0.0)  # type: ignore[misc]
            except UserInputError as exc:
                status.content = "; ".join(exc.messages)
            finally:
                go.disabled = False

        go.on_click(run)

    def _draw_path(self, sp: ScenePlan) -> None:
        h = add_path(self.server.scene, sp)
        if h is not None:
            self.nodes["/plan/path"] = h

    def wait_drawn(self, timeout: float | None = None) -> bool:
        """Wait until everything is drawn (the path comes last); False on timeout."""
        path = getattr(self, "_path", None)
        if path is not None:
            path.join(timeout)
            return not path.is_alive()
        return True

    def _look_at_scene(self) -> None:
        pts = np.array([tb.pose[:2] for tb in self.target.scene.tables], dtype=np.float64)
        c = pts.mean(axis=0)
        span = float(np.ptp(pts, axis=0).max()) if len(pts) > 1 else 0.0
        d = 2.5 + 0.8 * span
        cam = self.server.initial_camera
        cam.look_at = (float(c[0]), float(c[1]), 0.7)
        cam.position = (float(c[0]) - 0.8 * d, float(c[1]) - d, 0.7 + 0.9 * d)

    def _plan_controls(self, sp: ScenePlan) -> None:
        gui = self.server.gui
        p = sp.plan
        gui.add_markdown(
            f"plan: {len(sp.steps)} grasps, {p.cost:.2f} s ({p.method}"
            f"{', optimal' if p.optimal else ''}); {len(sp.costs.bases)} candidate base poses"
        )
        cands = candidates(sp)
        self.candidates = cands
        steps = [step_candidate(sp, st) for st in sp.steps]
        labels = [f"{k}. {st.object_id} ({st.grasp})" for k, st in enumerate(sp.steps, start=1)]
        with gui.add_folder("Arm"):
            step = gui.add_dropdown("plan step", labels or ["(none)"])
            phase = gui.add_dropdown("phase", PHASES, initial_value="grasp")
            caps = gui.add_checkbox("collision capsules", False)
        shown: list[Candidate | None] = [steps[0] if steps else None]

        def redraw() -> None:
            c = shown[0]
            if c is not None:
                self.robot.set(_phase_q(c, phase.value), c.base)

        def on_step(_: Any) -> None:
            if step.value in labels:
                shown[0] = steps[labels.index(step.value)]
                redraw()

        step.on_update(on_step)
        phase.on_update(lambda _: redraw())
        caps.on_update(lambda _: self.robot.show_capsules(caps.value))
        self.capsule_toggle = caps
        self._candidate_controls(cands, shown, redraw)
        with gui.add_folder("Show"):
            for root, label in (
                ("/truth", "ground truth"),
                ("/cameras", "cameras"),
                ("/labels", "labels"),
            ):
                if root == "/truth" and self.target.truth is None:
                    continue
                if root == "/cameras" and self.target.rig is None:
                    continue
                box = gui.add_checkbox(label, True)
                box.on_update(_visibility(self.server.scene, root, box))
        redraw()

    def _candidate_controls(
        self,
        cands: dict[str, list[Candidate]],
        shown: list[Candidate | None],
        redraw: Callable[[], None],
    ) -> None:
        gui = self.server.gui
        handles = add_candidates(self.server.scene, cands)
        for oid, h in handles.items():
            self.nodes[f"/candidates/{oid}"] = h
        if not cands:
            return
        with gui.add_folder("Candidate base poses"):
            gui.add_markdown("coloured by pick time (viridis: dark = fast)")
            for oid, h in handles.items():
                n = len({c.base for c in cands[oid]})
                box = gui.add_checkbox(f"{oid} ({n} bases)", False)
                box.on_update(_toggle(h, box))
            ids = list(cands)
            which = gui.add_dropdown("arm at candidate of", ids)
            rank = gui.add_slider(
                "candidate (fastest first)", 0, max(len(cands[ids[0]]) - 1, 1), 1, 0
            )
            info = gui.add_markdown("")

            def show(_: Any) -> None:
                cs = cands[which.value]
                rank.max = max(len(cs) - 1, 1)
                c = cs[min(int(rank.value), len(cs) - 1)]
                shown[0] = c
                x, y, yaw = c.base
                info.content = (
                    f"{which.value}: {c.grasp} from ({x:+.2f}, {y:+.2f}, "
                    f"{np.degrees(yaw):+.0f}°), pick {c.time:.2f} s"
                )
                redraw()

            which.on_update(show)
            rank.on_update(show)

    # -- running --------------------------------------------------------------------------------

    def stop(self) -> None:
        """Stop the server (and the replay's player)."""
        replay = getattr(self, "replay", None)
        if replay is not None:
            replay.close()
        self.wait_drawn(10.0)  # so that the path is not sent to a stopped server
        self.server.stop()

    def serve_forever(self) -> None:
        """Block until Ctrl-C, then stop the server."""
        try:
            while True:
                time.sleep(0.5)
        except KeyboardInterrupt:
            pass
        finally:
            with contextlib.suppress(Exception):
                self.stop()


def moved(scene: Scene, object_id: str, dx: float, dy: float) -> Scene:
    """The scene with one object moved by (dx, dy) m, checked."""
    objects = [
        o.model_copy(update={"position": (o.position[0] + dx, o.position[1] + dy, o.position[2])})
        if o.id == object_id
        else o
        for o in scene.objects
    ]
    return check_scene(
        scene.model_copy(update={"objects": objects}), f"moving {object_id} by ({dx}, {dy}) m"
    )


def _toggle(handle: Any, box: viser.GuiCheckboxHandle) -> Callable[[Any], None]:
    def cb(_: Any) -> None:
        handle.visible = box.value

    return cb


def _visibility(
    scene_api: viser.SceneApi, root: str, box: viser.GuiCheckboxHandle
) -> Callable[[Any], None]:
    def cb(_: Any) -> None:
        h = scene_api.get_handle_by_name(root)
        if h is not None:
            h.visible = box.value

    return cb

"""Replay of a demo run: the execution is simulated again from the report's plan, ground
truth and parameters, and its timeline drives the base, the arm and the true objects.
The world model's objects are rebuilt from the report's positions and yaws, so the
re-simulation can differ from the report by a little (the viewer shows both totals), and a
run made with ``--bump`` replays without the bump (the report does not record it).

The simulation samples the base pose, the gripper's (x, y) and where each true object is;
it does not keep the arm's joint angles. The arm is therefore shown moving through each
grasp attempt's own configurations (home → pre-grasp → grasp → lift → home, interpolated in
joint space over the attempt's executed duration), and at home while the base drives.
"""

from __future__ import annotations

import bisect
import math
import threading
import time
from dataclasses import dataclass, fields
from typing import Any

import numpy as np
import viser

from tableclear.execution import ExecutionParams, ExecutionResult, execute
from tableclear.execution.records import Sample
from tableclear.geometry import FloatArray, planar_matrix
from tableclear.pipeline import ScenePlan
from tableclear.robot.kinematics import kinematics_of
from tableclear.scene.schema import Scene
from tableclear.viewer._frames import wxyz_of_xyzw
from tableclear.viewer._robot import RobotView

FPS = 30.0
# Fractions of an attempt's duration at which the arm reaches each configuration.
_KEYS = (0.0, 0.25, 0.4, 0.55, 0.65, 1.0)


@dataclass(frozen=True)
class _ArmMotion:
    start: float
    end: float
    qs: FloatArray  # (6, 6): home, pre, grasp, grasp (closed), lift, home


def replay_params(report: dict[str, Any]) -> ExecutionParams:
    """The execution parameters a demo report recorded."""
    raw = report.get("execution", {}).get("params", {})
    known = {f.name for f in fields(ExecutionParams)}
    return ExecutionParams(**{k: v for k, v in raw.items() if k in known})


def simulate_again(sp: ScenePlan, truth: Scene, report: dict[str, Any]) -> ExecutionResult:
    """The demo's execution, simulated again with its seed and parameters."""
    return execute(sp, truth, replay_params(report))


class Replay:
    """Timeline controls (slider, play/pause) and the drawing of one time.

    Parameters
    ----------
    server
        The viewer's server.
    sp, truth, res
        The plan, the true scene and the execution to replay.
    robot
        The robot's nodes, moved by the replay.
    """

    def __init__(
        self,
        server: viser.ViserServer,
        sp: ScenePlan,
        truth: Scene,
        res: ExecutionResult,
        robot: RobotView,
    ) -> None:
        self.server = server
        self.res = res
        self.robot = robot
        self.samples: list[Sample] = res.timeline
        self.times = [s.t for s in self.samples]
        rm = robot.robot
        self.home = np.asarray(kinematics_of(rm).home, dtype=np.float64)
        self.motions = self._arm_motions(sp)
        self.heights = {o.id: float(o.position[2]) for o in truth.objects}
        self.T_base_arm = rm.T_base_arm
        self.T_flange_tcp = rm.T_flange_tcp
        self.kin = kinematics_of(rm)
        self.tray_xy = rm.tray.place.matrix[:2, 3]
        hb = rm.collision.base_height if rm.collision is not None else 0.35
        self.tray_z = hb + 0.02
        self.dropoff = {d.id: d.pose for d in truth.dropoffs}
        self.objects = {
            oid: server.scene.get_handle_by_name(f"/truth/{oid}") for oid in self.heights
        }
        self._playing = threading.Event()
        self._stop = threading.Event()
        end = self.times[-1] if self.times else 0.0
        gui = server.gui
        with gui.add_folder("Replay"):
            marks = self._marks()
            self.slider = gui.add_slider(
                "time (s)", 0.0, max(end, 0.1), 0.01, 0.0, marks=marks or None
            )
            self.play = gui.add_button("play / pause")
            self.info = gui.add_markdown("")
            gui.add_markdown(
                "marks: L = wrist-camera look, R = replan, X = failed grasp; the arm moves "
                "through each attempt's pre-grasp, grasp and lift"
            )
        self.slider.on_update(lambda _: self.show(float(self.slider.value)))
        self.play.on_click(lambda _: self.toggle())
        self._thread = threading.Thread(target=self._run, daemon=True)
        self._thread.start()

    def _marks(self) -> tuple[tuple[float, str], ...]:
        out: list[tuple[float, str]] = []
        for t, msg in self.res.log:
            if msg.startswith("wrist camera on"):
                out.append((round(t, 1), "L"))
            elif "failed" in msg:
                out.append((round(t, 1), "X"))
        out += [(round(r.time, 1), "R") for r in self.res.replans]
        return tuple(sorted(set(out)))

    def _arm_motions(self, sp: ScenePlan) -> list[_ArmMotion]:
        c = sp.costs
        index: dict[tuple[str, int, str], int] = {}
        for a in range(len(c.action_time)):
            oid = sp.scene.objects[c.object_rows[int(c.action_object[a])]].id
            index.setdefault((oid, int(c.action_base[a]), c.action_grasp[a]), a)
        out = []
        for at in self.res.attempts:
            act = index.get((at.object_id, int(at.base), at.grasp))
            if act is None:
                continue
            q = np.asarray(c.action_q[act], dtype=np.float64)
            qs = np.stack(
                [self.home, c.action_q_pre[act], q, q, c.action_q_lift[act], self.home]
            ).astype(np.float64)
            out.append(_ArmMotion(at.start, at.start + at.executed, qs))
        return out

    def arm_at(self, t: float) -> FloatArray:
        """Joint angles shown at time ``t``."""
        for m in self.motions:
            if m.start <= t < m.end:
                u = (t - m.start) / max(m.end - m.start, 1e-9)
                k = min(bisect.bisect_right(_KEYS, u) - 1, len(_KEYS) - 2)
                w = (u - _KEYS[k]) / (_KEYS[k + 1] - _KEYS[k])
                out: FloatArray = (1 - w) * m.qs[k] + w * m.qs[k + 1]
                return out
        return self.home

    def show(self, t: float) -> None:
        """Draw the state at time ``t`` (s)."""
        if not self.samples:
            return
        i = max(bisect.bisect_right(self.times, t) - 1, 0)
        s = self.samples[i]
        q = self.arm_at(t)
        with self.server.atomic():
            self.robot.set(q, s.base)
            T_world_base = planar_matrix(*s.base)
            T_tcp = T_world_base @ self.T_base_arm @ self.kin.fk(q) @ self.T_flange_tcp
            gone = [oid for oid in self.heights if oid not in s.on_table and oid != s.carried]
            delivered = gone[: s.delivered]
            on_tray = gone[s.delivered :]
            for oid, h in self.objects.items():
                if h is None:
                    continue
                if oid in s.on_table:
                    x, y, yaw = s.on_table[oid]
                    pos = (x, y, self.heights[oid])
                elif oid == s.carried:
                    pos = (float(T_tcp[0, 3]), float(T_tcp[1, 3]), float(T_tcp[2, 3]) - 0.1)
                    yaw = s.base[2]
                elif oid in on_tray:
                    k = on_tray.index(oid)
                    p = T_world_base @ np.array(
                        [
                            self.tray_xy[0] + 0.1 * (k % 2) - 0.05,
                            self.tray_xy[1] + 0.12 * (k // 2 - 0.5),
                            self.tray_z,
                            1.0,
                        ]
                    )
                    pos, yaw = (float(p[0]), float(p[1]), float(p[2])), s.base[2]
                else:
                    k = delivered.index(oid)
                    dx, dy, _ = next(iter(self.dropoff.values()), (0.0, 0.0, 0.0))
                    pos, yaw = (dx + 0.12 * (k % 4), dy + 0.12 * (k // 4), 0.0), 0.0
                h.position = pos
                h.wxyz = wxyz_of_xyzw((0.0, 0.0, math.sin(yaw / 2), math.cos(yaw / 2)))
        self.info.content = f"t = {s.t:.1f} s · {s.label} · tray {s.tray}"

    def toggle(self) -> None:
        """Play or pause."""
        if self._playing.is_set():
            self._playing.clear()
        else:
            if float(self.slider.value) >= float(self.slider.max):
                self.slider.value = 0.0  # type: ignore[misc]
            self._playing.set()

    def _run(self) -> None:
        last = time.monotonic()
        while not self._stop.is_set():
            now = time.monotonic()
            if self._playing.is_set():
                t = min(float(self.slider.value) + (now - last), float(self.slider.max))
                # The slider's callback draws the new time.
                self.slider.value = round(t, 2)  # type: ignore[misc]
                if t >= float(self.slider.max):
                    self._playing.clear()
            last = now
            time.sleep(1.0 / FPS)

    def close(self) -> None:
        """Stop the playing thread."""
        self._stop.set()

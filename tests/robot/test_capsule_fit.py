"""Capsules fitted to URDF link geometry hold it: every point sampled on every link's box,
cylinder, sphere and mesh surface lies in its capsule, with the link posed by yourdfpy's own
forward kinematics and the capsule by the chain's frames, for random joint angles."""

from __future__ import annotations

import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

from tableclear import UserInputError
from tableclear.robot import ChainKinematics, kinematics_of, load_robot
from tableclear.robot.capsule_fit import fit_capsule, fit_chain_capsules

yourdfpy = pytest.importorskip("yourdfpy")
trimesh = pytest.importorskip("trimesh")

ROOT = Path(__file__).resolve().parents[2]
LIMIT = '<limit lower="-2.5" upper="2.5" effort="1" velocity="1"/>'


def seg_dist(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    d = b - a
    t = np.clip((p - a) @ d / max(float(d @ d), 1e-18), 0.0, 1.0)
    out: np.ndarray = np.linalg.norm(p - (a + t[:, None] * d), axis=1)
    return out


def test_a_fitted_capsule_holds_every_point_and_is_tight_on_a_cylinder() -> None:
    rng = np.random.default_rng(0)
    for _ in range(200):
        p = rng.normal(size=(int(rng.integers(1, 60)), 3)) * rng.uniform(0.01, 1.0, 3)
        a, b, r = fit_capsule(p)
        assert (seg_dist(p, a, b) <= r + 1e-9).all()
    # Points on a cylinder of radius 0.05 and length 0.4 along x: the capsule's radius is
    # the cylinder's, its segment shorter than the cylinder.
    ang = rng.uniform(0, 2 * math.pi, 2000)
    x = rng.uniform(-0.2, 0.2, 2000)
    p = np.column_stack([x, 0.05 * np.cos(ang), 0.05 * np.sin(ang)])
    a, b, r = fit_capsule(p, padding=0.0)
    assert r == pytest.approx(0.05, rel=1e-2)
    assert np.linalg.norm(b - a) < 0.4
    with pytest.raises(ValueError):
        fit_capsule(np.zeros((0, 3)))


def _urdf(folder: Path) -> Path:
    mesh = trimesh.creation.icosphere(subdivisions=2, radius=0.04)
    mesh.apply_translation([0.0, 0.0, 0.08])
    (folder / "meshes").mkdir()
    mesh.export(folder / "meshes" / "wrist.stl")

    def joint(i: int, parent: str, child: str, xyz: str, rpy: str, axis: str) -> str:
        return (
            f'<joint name="j{i}" type="revolute"><parent link="{parent}"/><child link="{child}"/>'
            f'<origin xyz="{xyz}" rpy="{rpy}"/><axis xyz="{axis}"/>{LIMIT}</joint>'
        )

    def coll(geom: str, xyz: str = "0 0 0", rpy: str = "0 0 0") -> str:
        return (
            f'<collision><origin xyz="{xyz}" rpy="{rpy}"/><geometry>{geom}</geometry></collision>'
        )

    text = f"""<?xml version="1.0"?>
<robot name="fit">
  <link name="world"/>
  <link name="base">{coll('<box size="0.2 0.2 0.1"/>', "0 0 0.05")}</link>
  <link name="l1">{coll('<cylinder radius="0.06" length="0.3"/>', "0 0 0.15")}</link>
  <link name="l2">{coll('<box size="0.4 0.08 0.08"/>', "0.2 0 0", "0.3 0 0.2")}</link>
  <link name="l3">{coll('<sphere radius="0.05"/>')}{coll('<cylinder radius="0.03" length="0.3"/>', "0.15 0 0", "0 1.5708 0")}</link>
  <link name="l3_cover">{coll('<box size="0.05 0.05 0.05"/>', "0.02 0 0")}</link>
  <link name="l4">{coll('<mesh filename="package://fit/meshes/wrist.stl"/>')}</link>
  <link name="l5"/>
  <link name="l6">{coll('<cylinder radius="0.035" length="0.04"/>', "0 0 0.02")}</link>
  <link name="tool">{coll('<box size="0.06 0.16 0.04"/>', "0 0 0.03")}</link>
  <link name="finger"><collision><geometry><box size="0.01 0.01 0.05"/></geometry></collision></link>
  <joint name="fix_world" type="fixed"><parent link="world"/><child link="base"/></joint>
  {joint(1, "base", "l1", "0 0 0.1", "0 0 0", "0 0 1")}
  {joint(2, "l1", "l2", "0 0 0.3", "0 1.5708 0", "0 1 0")}
  {joint(3, "l2", "l3", "0.4 0 0", "0 0 0", "0 1 0")}
  <joint name="fix_cover" type="fixed"><parent link="l3"/><child link="l3_cover"/><origin xyz="0.1 0 0.03"/></joint>
  {joint(4, "l3", "l4", "0.3 0 0", "0 0 0", "1 0 0")}
  {joint(5, "l4", "l5", "0 0 0.1", "0 0 0", "0 1 0")}
  {joint(6, "l5", "l6", "0 0 0.05", "0 0 0", "0 0 1")}
  <joint name="fix_tool" type="fixed"><parent link="l6"/><child link="tool"/><origin xyz="0 0 0.04" rpy="0 0 0.5"/></joint>
  <joint name="jf" type="prismatic"><parent link="tool"/><child link="finger"/><origin xyz="0 0 0.06"/><axis xyz="0 1 0"/><limit lower="0" upper="0.04" effort="1" velocity="0.1"/></joint>
</robot>
"""
    p = folder / "fit.urdf"
    p.write_text(text)
    return p


def _surface(geom: object, rng: np.random.Generator, folder: Path, n: int = 300) -> np.ndarray:
    g = geom  # yourdfpy Geometry
    if g.box is not None:  # type: ignore[attr-defined]
        h = np.asarray(g.box.size) / 2  # type: ignore[attr-defined]
        p = rng.uniform(-1, 1, (n, 3))
        k = rng.integers(0, 3, n)
        p[np.arange(n), k] = np.sign(p[np.arange(n), k])
        return p * h
    if g.cylinder is not None:  # type: ignore[attr-defined]
        r, length = g.cylinder.radius, g.cylinder.length  # type: ignore[attr-defined]
        ang = rng.uniform(0, 2 * math.pi, n)
        rad = np.where(rng.random(n) < 0.5, r, r * np.sqrt(rng.random(n)))
        z = np.where(rad < r, np.sign(rng.uniform(-1, 1, n)) * length / 2,
                     rng.uniform(-length / 2, length / 2, n))  # fmt: skip
        return np.column_stack([rad * np.cos(ang), rad * np.sin(ang), z])
    if g.sphere is not None:  # type: ignore[attr-defined]
        v = rng.normal(size=(n, 3))
        return v / np.linalg.norm(v, axis=1)[:, None] * g.sphere.radius  # type: ignore[attr-defined]
    mesh = trimesh.load(str(folder / "meshes" / "wrist.stl"), force="mesh")
    pts, _ = trimesh.sample.sample_surface(mesh, n, seed=int(rng.integers(1 << 31)))
    return np.vstack([np.asarray(pts), mesh.vertices])


def test_fitted_capsules_hold_every_link_surface_at_random_configurations(tmp_path: Path) -> None:
    path = _urdf(tmp_path)
    fit = fit_chain_capsules(path, "base", "tool", padding=0.0)
    by_frame = {c.frame: c for c in fit.capsules}
    assert sorted(by_frame) == [0, 1, 2, 3, 4, 6]  # l5 has no geometry; tool rides on 6
    assert by_frame[3].links == ("l3", "l3_cover") and by_frame[6].links == ("l6", "tool")
    assert fit.skipped == ["finger"] and fit.no_geometry == ["l5"]
    frame_of = {"base": 0, "l1": 1, "l2": 2, "l3": 3, "l3_cover": 3, "l4": 4, "l6": 6, "tool": 6}
    robot = yourdfpy.URDF.load(str(path), build_scene_graph=True, load_meshes=False)
    from tableclear.robot.urdf import load_urdf_chain

    chain = load_urdf_chain(path, "base", "tool")
    rng = np.random.default_rng(1)
    checked = 0
    for _ in range(25):
        q = rng.uniform(chain.lower, chain.upper)
        robot.update_cfg(dict(zip(chain.joint_names, q, strict=True)))
        frames = chain.frames(q[None])[0]
        for link in robot.robot.links:
            if link.name not in frame_of:
                continue
            cap = by_frame[frame_of[link.name]]
            T_base_link = robot.get_transform(link.name, "base")
            a = (frames[cap.frame] @ np.r_[cap.a, 1.0])[:3]
            b = (frames[cap.frame] @ np.r_[cap.b, 1.0])[:3]
            for c in link.collisions:
                local = _surface(c.geometry, rng, tmp_path)
                M = T_base_link @ (np.eye(4) if c.origin is None else c.origin)
                world = local @ M[:3, :3].T + M[:3, 3]
                assert (seg_dist(world, a, b) <= cap.radius + 1e-9).all(), link.name
                checked += len(world)
    assert checked > 50_000


def test_the_cli_prints_a_collision_section_a_robot_file_reads(tmp_path: Path) -> None:
    path = _urdf(tmp_path)
    data = yaml.safe_load((ROOT / "examples/data/panda_holonomic.yaml").read_text())
    data.pop("collision")
    data["arm"].update(urdf=str(path), base_link="base", tip_link="tool", home=[0.0] * 6)
    for k in ("max_acceleration", "max_jerk"):
        data["arm"][k] = data["arm"][k][:6]
    robot_file = tmp_path / "robot.yaml"
    robot_file.write_text(yaml.safe_dump(data))
    env = {**os.environ, "PYTHONPATH": str(ROOT / "python")}
    out = subprocess.run(
        [sys.executable, "-c", "from tableclear.cli import main; main()", "robot", "capsules", str(robot_file), "-o",
         str(tmp_path / "collision.yaml")],
        capture_output=True, text=True, env=env, timeout=120,
    )  # fmt: skip
    assert out.returncode == 0, out.stderr
    section = yaml.safe_load((tmp_path / "collision.yaml").read_text())
    assert "placeholder" in (tmp_path / "collision.yaml").read_text()
    data.update(section)
    robot_file.write_text(yaml.safe_dump(data))
    robot = load_robot(robot_file)
    assert isinstance(kinematics_of(robot), ChainKinematics)
    assert robot.collision is not None and len(robot.collision.capsules) == 6
    # Not a URDF arm: exit 2, no traceback.
    bad = subprocess.run(
        [sys.executable, "-c", "from tableclear.cli import main; main()", "robot", "capsules",
         str(ROOT / "python/tableclear/data/robot.yaml")],
        capture_output=True, text=True, env=env, timeout=120,
    )  # fmt: skip
    assert bad.returncode == 2 and "not a URDF arm" in bad.stderr
    assert "Traceback" not in bad.stderr


def test_a_missing_mesh_is_named(tmp_path: Path) -> None:
    path = _urdf(tmp_path)
    (tmp_path / "meshes" / "wrist.stl").unlink()
    with pytest.raises(UserInputError, match=r"link 'l4': mesh 'package://fit/meshes/wrist.stl'"):
        fit_chain_capsules(path, "base", "tool")

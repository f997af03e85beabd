"""Any arm from its URDF: a Franka Panda on an omnidirectional base clears plates and cups.

The robot file ``data/panda_holonomic.yaml`` names the arm's URDF (``data/panda.urdf``, the
chain ``panda_link0`` -> ``panda_link8``), its mount, home pose, acceleration and jerk
limits, the Franka Hand's TCP and capsules in the arm's link frames, and a holonomic base.
The object library ``data/panda_tableware.yaml`` adds side plates and cups for the hand's
80 mm stroke. Reading a URDF needs the ``urdf`` extra (``pip install 'tableclear[urdf]'``).
The same from the shell:

    tableclear robot show examples/data/panda_holonomic.yaml
    tableclear plan examples/data/panda_scene.yaml --robot examples/data/panda_holonomic.yaml \\
        --objects examples/data/panda_tableware.yaml
"""

from pathlib import Path

import tableclear
from tableclear.planning import check_plan
from tableclear.robot import kinematics_of

DATA = Path(__file__).resolve().parent / "data"

robot = tableclear.load_robot(DATA / "panda_holonomic.yaml")
library = tableclear.load_library(DATA / "panda_tableware.yaml")
scene = tableclear.load_scene(str(DATA / "panda_scene.yaml"), library=library, robot=robot)

sp = tableclear.plan_scene(scene, robot=robot, library=library)  # λ = 0.25 m, φ = 45°
check_plan(sp.problem, sp.plan)  # raises if the plan breaks any constraint

kin = kinematics_of(robot)
print(f"{robot.name}: a {kin.dof}-joint arm on a {robot.base.drive} base")
for i, step in enumerate(sp.steps, 1):
    x, y, yaw = step.base
    print(
        f"{i}. {step.object_id:8s} from ({x:+.2f}, {y:+.2f}, {yaw:+.2f}) grasp {step.grasp:7s} "
        f"nav {step.nav:5.2f} s pick {step.pick:5.2f} s"
    )
print(
    f"total {sp.plan.cost:.2f} s (optimal: {sp.plan.optimal}); "
    f"not planned: {', '.join(sp.unreachable) or 'none'}; "
    f"{sp.costs.collisions.get('picks_checked', 0)} picks swept against the other objects"
)

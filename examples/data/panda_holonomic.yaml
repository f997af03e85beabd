# tableclear robot model: a Franka Emika Panda (from its URDF, 7 joints) with the Franka Hand
# on an omnidirectional base (examples/06_panda_holonomic.py). Units: metres, radians,
# seconds; poses are [x, y, z] + quaternion [qx, qy, qz, qw].
format: tableclear-robot/1
name: panda-holonomic-hand

arm:
  model: Franka Emika Panda
  # The kinematic chain panda_link0 -> panda_link8 (the flange) of panda.urdf, beside this
  # file (franka_description, Apache-2.0). Joint limits and speeds come from the URDF.
  urdf: panda.urdf
  base_link: panda_link0
  tip_link: panda_link8
  # URDF has no acceleration or jerk limits. Franka's published limits are 7.5-20 rad/s^2
  # and 3750-10000 rad/s^3 (Franka Control Interface documentation, "Limits for Panda"); we
  # plan with the shipped UR5e's 2.5 rad/s^2 and 15 rad/s^3, so that the two robots' plans
  # compare.
  max_acceleration: [2.5, 2.5, 2.5, 2.5, 2.5, 2.5, 2.5]
  max_jerk: [15.0, 15.0, 15.0, 15.0, 15.0, 15.0, 15.0]
  # Franka's "ready" pose: elbow up, the hand pointing down.
  home: [0.0, -0.7853981633974483, 0.0, -2.356194490192345, 0.0, 1.5707963267948966, 0.7853981633974483]
  # panda_link0 on a 0.10 m pedestal on the base's 0.30 m top, 0.20 m ahead of its centre.
  mount: {position: [0.20, 0.0, 0.40], orientation: [0.0, 0.0, 0.0, 1.0]}

base:
  # A Clearpath Ridgeback-class omnidirectional base: 960 mm x 793 mm, 1.1 m/s (Clearpath
  # Robotics, Ridgeback datasheet). We plan at 1.0 m/s, as for the shipped MiR100.
  model: Ridgeback-class omnidirectional base
  drive: holonomic
  footprint: {length: 0.96, width: 0.793}
  max_linear_speed: 1.0
  max_angular_speed: 1.0
  max_linear_acceleration: 0.5
  max_angular_acceleration: 1.0

gripper:
  model: Franka Hand
  # The hand sits on panda_link8 turned by -45 deg about z; its TCP (between the fingertips)
  # is 0.1034 m along z (franka_description hand.xacro). The fingers close along its y axis.
  tcp: {position: [0.0, 0.0, 0.1034], orientation: [0.0, 0.0, -0.3826834323650898, 0.9238795325112867]}
  close_time: 0.5
  open_time: 0.5
  pregrasp_offset: 0.10
  lift_height: 0.10

tray:
  # The TCP pose for a release above a tray on the back half of the base, hand down.
  place: {position: [-0.20, 0.0, 0.62], orientation: [1.0, 0.0, 0.0, 0.0]}
  slots: 4

collision:
  # Capsules in the link frames (0 = panda_link0, i = panda_link<i> moved by joint i,
  # 7 = panda_link8, the flange). panda.urdf holds no meshes, so each link is a capsule from
  # its frame's origin to the next joint's origin (the URDF offsets: 0.333, 0.316, 0.0825,
  # 0.384, 0.088, 0.107 m), with radii from the Panda's datasheet drawing (links about
  # 0.12-0.13 m across, the wrist 0.09 m), rounded up. The hand (about 0.20 m across its
  # closing axis) is a capsule across it, and the two fingers are capsules at the TCP, 40 mm
  # either side when open (the hand's 80 mm stroke).
  capsules:
    - {name: link0, frame: 0, a: [0.0, 0.0, 0.0], b: [0.0, 0.0, 0.2], radius: 0.07}
    - {name: link1, frame: 1, a: [0.0, 0.0, -0.133], b: [0.0, 0.0, 0.0], radius: 0.065}
    - {name: link2, frame: 2, a: [0.0, 0.0, 0.0], b: [0.0, -0.316, 0.0], radius: 0.065}
    - {name: link3, frame: 3, a: [0.0, 0.0, 0.0], b: [0.0825, 0.0, 0.0], radius: 0.065}
    - {name: link4, frame: 4, a: [0.0, 0.0, 0.0], b: [-0.0825, 0.384, 0.0], radius: 0.06}
    - {name: link5, frame: 5, a: [0.0, 0.0, -0.1], b: [0.0, 0.0, 0.0], radius: 0.055}
    - {name: link6, frame: 6, a: [0.0, 0.0, 0.0], b: [0.088, 0.0, 0.0], radius: 0.05}
    - {name: hand, frame: 7, a: [-0.0566, -0.0566, 0.04], b: [0.0566, 0.0566, 0.04], radius: 0.04}
    - {name: finger-left, frame: 7, a: [0.0283, 0.0283, 0.06], b: [0.0283, 0.0283, 0.11], radius: 0.011}
    - {name: finger-right, frame: 7, a: [-0.0283, -0.0283, 0.06], b: [-0.0283, -0.0283, 0.11], radius: 0.011}
  base_exempt: [link0]
  base_height: 0.30

# tableclear robot model: a UR5e arm on a MiR100-class differential-drive base with a
# Robotiq 2F-85 gripper. Override it with your own file (`tableclear robot show FILE`).
# Units: metres, radians, seconds. Poses are [x, y, z] + quaternion [qx, qy, qz, qw].
format: tableclear-robot/1
name: ur5e-mir100-2f85

arm:
  model: UR5e
  # Standard DH lengths from Universal Robots, "DH parameters for calculations of kinematics
  # and dynamics" (universal-robots.com, UR5e row). alpha = [pi/2, 0, 0, pi/2, -pi/2, 0].
  dh: {d1: 0.1625, a2: -0.425, a3: -0.3922, d4: 0.1333, d5: 0.0997, d6: 0.0996}
  # UR5e technical specification: every joint has a +-360 degree working range and a
  # maximum speed of 180 degree/s.
  lower: [-6.283185307179586, -6.283185307179586, -6.283185307179586, -6.283185307179586, -6.283185307179586, -6.283185307179586]
  upper: [6.283185307179586, 6.283185307179586, 6.283185307179586, 6.283185307179586, 6.283185307179586, 6.283185307179586]
  max_velocity: [3.141592653589793, 3.141592653589793, 3.141592653589793, 3.141592653589793, 3.141592653589793, 3.141592653589793]
  # UR publishes no joint acceleration or jerk limits. 2.5 rad/s^2 is a little under twice
  # URScript's movej default (1.4 rad/s^2), a brisk but common choice for pick-and-place;
  # 15 rad/s^3 reaches it in ~0.17 s, which keeps motions smooth without dominating short legs.
  max_acceleration: [2.5, 2.5, 2.5, 2.5, 2.5, 2.5]
  max_jerk: [15.0, 15.0, 15.0, 15.0, 15.0, 15.0]
  # Home: upper arm up, forearm forward, tool pointing down, held above the base while driving.
  home: [0.0, -1.5707963267948966, 1.5707963267948966, -1.5707963267948966, -1.5707963267948966, 0.0]
  # Pose of the arm's DH base frame (frame 0) in the mobile base frame: on a 0.25 m pedestal on
  # top of the MiR100 (352 mm tall), 0.25 m ahead of the base centre.
  mount: {position: [0.25, 0.0, 0.60], orientation: [0.0, 0.0, 0.0, 1.0]}

base:
  model: MiR100
  # MiR100 specification: 890 mm x 580 mm; 1.5 m/s maximum speed. We plan at 1.0 m/s, a
  # typical limit near people; the angular and acceleration figures are our choice.
  footprint: {length: 0.89, width: 0.58}
  max_linear_speed: 1.0
  max_angular_speed: 1.0
  max_linear_acceleration: 0.5
  max_angular_acceleration: 1.0

gripper:
  model: Robotiq 2F-85
  # TCP: the finger pads' centre, ~0.15 m along the flange z axis for a 2F-85 with its
  # coupling (Robotiq 2F-85 manual, mechanical dimensions).
  tcp: {position: [0.0, 0.0, 0.15], orientation: [0.0, 0.0, 0.0, 1.0]}
  # Full 85 mm stroke at the 2F-85's 150 mm/s closing speed takes ~0.57 s.
  close_time: 0.6
  open_time: 0.6
  # Pre-grasp stand-off along the approach direction, and lift height after closing.
  pregrasp_offset: 0.10
  lift_height: 0.10

tray:
  # Where grasped objects are put: the TCP pose for a release, in the mobile base frame,
  # above a tray on the back half of the base's top (tool pointing down).
  place: {position: [-0.20, 0.0, 0.60], orientation: [1.0, 0.0, 0.0, 0.0]}
  # Slots on the tray (an integer >= 1, or "unlimited"): a mug or a box takes one, a bowl two
  # (the object library's tray_slots). A full tray must be emptied at a drop-off of the
  # scene. A tableclear-scene/1 scene ignores it (its tray is unlimited); a /2 scene's
  # robot.tray_slots overrides it.
  slots: 4

collision:
  # Capsules bounding the arm and gripper, for arm-vs-table and arm-vs-base checks. Each is
  # a segment between two points given in one DH frame ("frame": 0 = arm base ... 6 = flange)
  # and a radius; the body is every point within `radius` of the segment. Lengths follow the
  # UR5e DH table above and UR's UR5e drawings: joint housings of about 0.12 m diameter at the
  # shoulder and elbow, about 0.09 m at the wrists (UR5e technical specification: base
  # footprint 149 mm diameter), and the physical link offsets that the DH table folds away
  # (upper arm tube 0.138 m and forearm tube 0.007 m along the joint-2 axis, ur_description
  # "shoulder_offset"/"elbow_offset" for the UR5e). Radii are rounded up by ~5 mm.
  # The 2F-85 (Robotiq 2F-85 manual: body about 75 mm across, 85 mm stroke) is a body capsule
  # from the flange to 6 cm short of the TCP, and two open fingers 42.5 mm either side of the
  # TCP along its closing (y) axis, ending 1 cm beyond the pad centre.
  capsules:
    - {name: pan-housing, frame: 0, a: [0.0, 0.0, 0.0], b: [0.0, 0.0, 0.1625], radius: 0.075}
    - {name: shoulder, frame: 1, a: [0.0, 0.0, -0.06], b: [0.0, 0.0, 0.14], radius: 0.065}
    - {name: upper-arm, frame: 2, a: [0.425, 0.0, 0.138], b: [0.0, 0.0, 0.138], radius: 0.06}
    - {name: elbow, frame: 2, a: [0.0, 0.0, 0.0], b: [0.0, 0.0, 0.138], radius: 0.06}
    - {name: forearm, frame: 3, a: [0.3922, 0.0, 0.007], b: [0.0, 0.0, 0.007], radius: 0.05}
    - {name: wrist-1, frame: 3, a: [0.0, 0.0, 0.0], b: [0.0, 0.0, 0.1333], radius: 0.045}
    - {name: wrist-2, frame: 4, a: [0.0, 0.0, 0.0], b: [0.0, 0.0, 0.0997], radius: 0.045}
    - {name: wrist-3, frame: 6, a: [0.0, 0.0, -0.0996], b: [0.0, 0.0, 0.0], radius: 0.045}
    - {name: gripper-body, frame: 6, a: [0.0, 0.0, 0.0], b: [0.0, 0.0, 0.09], radius: 0.05}
    - {name: finger-left, frame: 6, a: [0.0, 0.0425, 0.10], b: [0.0, 0.0425, 0.16], radius: 0.012}
    - {name: finger-right, frame: 6, a: [0.0, -0.0425, 0.10], b: [0.0, -0.0425, 0.16], radius: 0.012}
  # Capsules that may touch the mobile base (the shoulder and upper arm sit on its pedestal).
  base_exempt: [pan-housing, shoulder, upper-arm, elbow]
  # The mobile base's body, a box over its footprint up to the MiR100's 352 mm top
  # (MiR100 specification).
  base_height: 0.352

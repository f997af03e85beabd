# tableclear object library: the five YCB classes of the paper (Sec. 5).
#
# Dimensions are the YCB object set's published sizes (Calli et al., "Benchmarking in
# Manipulation Research: The YCB Object and Model Set", IEEE RAM 2015, Table I), in metres.
# Collision shapes are the bounding box or cylinder of each object.
#
# Object frame: origin at the centre of the object's bottom face, z up, x along the first box
# dimension. Grasps are TCP poses in the object frame (grasp_in_object): the TCP's z axis is the
# approach direction (into the object) and its y axis the fingers' closing direction
# (Robotiq 2F-85 convention). Quaternions are (x, y, z, w).
format: tableclear-objects/1
gripper_stroke: 0.085      # Robotiq 2F-85 maximum opening, m (Robotiq 2F-85 datasheet)
classes:
  003_cracker_box:
    shape: {type: box, size: [0.060, 0.158, 0.210]}
    grasps:
      # Top grasp across the 60 mm thickness, 3 cm below the top face; and the same grasp
      # turned half a turn about the approach axis (a different IK branch for the arm).
      - {name: top, position: [0.0, 0.0, 0.180], orientation: [0.7071067811865476, 0.7071067811865476, 0.0, 0.0]}
      - {name: top-flipped, position: [0.0, 0.0, 0.180], orientation: [0.7071067811865476, -0.7071067811865476, 0.0, 0.0]}
      # Side grasps from the +y and the -y face, closing across the 60 mm thickness, at mid
      # height. A box looks the same turned half a turn, so both faces must be offered:
      # otherwise a 180-degree yaw ambiguity in perception would change what is reachable.
      - {name: side, position: [0.0, 0.050, 0.120], orientation: [0.5, -0.5, 0.5, 0.5]}
      - {name: side-back, position: [0.0, -0.050, 0.120], orientation: [-0.5, -0.5, -0.5, 0.5]}
  006_mustard_bottle:
    shape: {type: box, size: [0.058, 0.095, 0.190]}
    grasps:
      - {name: top, position: [0.0, 0.0, 0.165], orientation: [0.7071067811865476, 0.7071067811865476, 0.0, 0.0]}
      - {name: top-flipped, position: [0.0, 0.0, 0.165], orientation: [0.7071067811865476, -0.7071067811865476, 0.0, 0.0]}
      - {name: side, position: [0.0, 0.020, 0.100], orientation: [0.5, -0.5, 0.5, 0.5]}
      - {name: side-back, position: [0.0, -0.020, 0.100], orientation: [-0.5, -0.5, -0.5, 0.5]}
  021_bleach_cleanser:
    shape: {type: box, size: [0.065, 0.098, 0.250]}
    grasps:
      - {name: top, position: [0.0, 0.0, 0.225], orientation: [0.7071067811865476, 0.7071067811865476, 0.0, 0.0]}
      - {name: top-flipped, position: [0.0, 0.0, 0.225], orientation: [0.7071067811865476, -0.7071067811865476, 0.0, 0.0]}
      - {name: side, position: [0.0, 0.025, 0.150], orientation: [0.5, -0.5, 0.5, 0.5]}
      - {name: side-back, position: [0.0, -0.025, 0.150], orientation: [-0.5, -0.5, -0.5, 0.5]}
  024_bowl:
    shape: {type: cylinder, radius: 0.0795, height: 0.053}
    # A bowl is wide (159 mm): it takes two of the tray's slots (every other class takes one,
    # the default).
    tray_slots: 2
    grasps:
      # Rim grasps from above: the fingers pinch the bowl's wall 1 cm inside its rim, at four
      # places around it.
      - {name: rim-0, position: [0.0695, 0.0, 0.038], orientation: [0.7071067811865476, 0.7071067811865476, 0.0, 0.0]}
      - {name: rim-90, position: [0.0, 0.0695, 0.038], orientation: [1.0, 0.0, 0.0, 0.0]}
      - {name: rim-180, position: [-0.0695, 0.0, 0.038], orientation: [0.7071067811865476, -0.7071067811865476, 0.0, 0.0]}
      - {name: rim-270, position: [0.0, -0.0695, 0.038], orientation: [0.0, 1.0, 0.0, 0.0]}
  025_mug:
    shape: {type: cylinder, radius: 0.040, height: 0.082}
    grasps:
      # Top grasps across the 80 mm diameter, at two orientations.
      - {name: top-0, position: [0.0, 0.0, 0.060], orientation: [0.7071067811865476, 0.7071067811865476, 0.0, 0.0]}
      - {name: top-90, position: [0.0, 0.0, 0.060], orientation: [1.0, 0.0, 0.0, 0.0]}

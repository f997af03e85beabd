# tableclear object library (tableclear-objects/1): plates and cups for the Franka Hand
# (examples/06_panda_holonomic.py). Sizes are typical catalogue figures, rounded to the
# millimetre: a 21 cm side plate 2 cm tall and a 200 ml coffee cup of 7.2 cm x 7.5 cm (its
# handle ignored: the grasps stay clear of it). Object frame: origin at the centre of the
# bottom face, z up (docs/objects.md).
format: tableclear-objects/1
gripper_stroke: 0.08             # Franka Hand maximum opening, m (Franka Hand datasheet)
classes:
  side_plate:
    shape: {type: cylinder, radius: 0.105, height: 0.02}
    tray_slots: 2
    # Round: one rim grasp, repeated every 45 degrees around the plate.
    symmetry: {yaw: inf, copies: 8}
    grasps:
      - {name: rim, position: [0.095, 0.0, 0.021], approach: [0, 0, -1], closing: [1, 0, 0], width: 0.02}
  cup:
    shape: {type: cylinder, radius: 0.036, height: 0.075}
    symmetry: {yaw: inf, copies: 4}
    grasps:
      - {name: top, position: [0.0, 0.0, 0.06], approach: [0, 0, -1], closing: [0, 1, 0], width: 0.072}
      - {name: side, position: [0.0, 0.0, 0.04], approach: [1, 0, 0], closing: [0, 1, 0], width: 0.072}

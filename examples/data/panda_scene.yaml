# A café table for two (examples/06_panda_holonomic.py): side plates and cups from
# examples/data/panda_tableware.yaml. Units: m; orientations are quaternions (x, y, z, w).
format: tableclear-scene/1
table:
  pose: [0.0, 0.0, 0.0]
  size: [1.2, 0.8, 0.72]
objects:
  - {id: plate-1, class: side_plate, position: [-0.3, -0.15, 0.72], orientation: [0, 0, 0, 1]}
  - {id: plate-2, class: side_plate, position: [0.3, 0.15, 0.72], orientation: [0, 0, 0, 1]}
  - {id: cup-1, class: cup, position: [-0.05, -0.25, 0.72], orientation: [0, 0, 0, 1]}
  - {id: cup-2, class: cup, position: [0.05, 0.25, 0.72], orientation: [0, 0, 1, 0]}
robot:
  start: [1.4, -1.0, 0.0]
room:
  bounds: [[-2.5, -2.2], [2.5, -2.2], [2.5, 2.2], [-2.5, 2.2]]
  obstacles: []

# yaml-language-server: $schema=spec.schema.json
# Two TIAGo mobile manipulators (PAL Robotics; the URDF from example-robot-data, named portably:
# `robot: {example: ...}` needs `pip install 'ltlabs[robots]'`) swap their docks in a 3-D
# workspace and stay there. `tiago_no_hand` is TIAGo without the 36 finger joints of its hand
# (`example: tiago` loads the full robot: 47 coordinates instead of 11). Joints: torso lift
# (held at 0, part of the base), 7 arm and 2 head joints, all at 0 at the start; the 10 link pairs
# that touch at q = 0 are not monitored (SRDF convention, docs/robots.md).
# TIAGo's wrist links have inertias down to 1e-5 kg m²: under the paper's damping and adaptive
# terms the closed loop has modes near 2.5e5 /s, so every round is integrated with LSODA, chosen
# automatically (no integrator is named; docs/control.md, "Robot kinds").
name: tiago-swap
workspace: {radius: 15.0, dim: 3}
regions:
  west: {center: [-6, 0, 0], radius: 3.5}
  east: {center: [6, 0, 0], radius: 3.5}
agents:
  t1:
    robot: {example: tiago_no_hand}
    start: {base: [-6.5, 0.8, 0], joints: [0, 0, 0, 0, 0, 0, 0, 0, 0]}
    sensing_radius: 14.0
    connected_to: [t2]
    task: "F G east"
  t2:
    robot: {example: tiago_no_hand}
    start: {base: [6.5, -0.8, 0], joints: [0, 0, 0, 0, 0, 0, 0, 0, 0]}
    sensing_radius: 14.0
    connected_to: [t1]
    task: "F G west"
simulation:
  friction: {t1: 0.3, t2: 0.3}
  max_time_per_round: 120

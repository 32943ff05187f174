# yaml-language-server: $schema=spec.schema.json
# Two full TIAGo robots (tiago.urdf from example-robot-data with the hand: 2 base + 7 arm + 2 head
# + 36 hand joints; start.joints lists all 45) swap two regions 12 m apart and stay connected. No
# integrator or gains are named. Needs pip install 'ltlabs[robots]'.
# The hand's 36 joints are held rigid at their start angles by default (robot.hold_joints: its own
# servos drive it), so each robot has 11 coordinates; robot.hold_joints: [] controls all 47
# (0.05x real time: docs/control.md, "The full TIAGo").
name: tiago-full-swap
workspace: {radius: 15.0, dim: 3}
regions:
  west: {center: [-6, 0, 0], radius: 3.5}
  east: {center: [6, 0, 0], radius: 3.5}
agents:
  t1:
    robot: {example: tiago}
    start: {base: [-6.5, 0.8, 0], joints: [0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0]}
    sensing_radius: 14.0
    connected_to: [t2]
    task: "F G east"
  t2:
    robot: {example: tiago}
    start: {base: [6.5, -0.8, 0], joints: [0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0]}
    sensing_radius: 14.0
    connected_to: [t1]
    task: "F G west"
simulation:
  friction: {t1: 0.3, t2: 0.3}
  max_time_per_round: 120

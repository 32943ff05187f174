# yaml-language-server: $schema=spec.schema.json
# A heterogeneous 3-D team: TIAGo without its hand, a built-in spatial arm and a Franka Panda
# (example-robot-data, on the planar base). TIAGo crosses past the spatial arm's region to the
# region the Panda stays in; the spatial arm and the Panda stay where they are. Every pair must
# stay connected. No integrator or gains are named. Needs pip install 'ltlabs[robots]'.
name: mixed-team-3d
workspace: {radius: 16.0, dim: 3}
regions:
  west: {center: [-10.5, 0, 0], radius: 3.5}
  mid: {center: [0, 0, 0], radius: 3.0}
  east: {center: [10.5, 0, 0], radius: 4.0}
agents:
  tiago:
    robot: {example: tiago_no_hand}
    start: {base: [-10.5, 0.5, 0], joints: [0, 0, 0, 0, 0, 0, 0, 0, 0]}
    sensing_radius: 14.0
    connected_to: [arm]
    task: "F east"
  arm:
    robot: spatial_arm
    start: {base: [0.5, 0.8, 0], joints: [0.3, 0.4, 0.5]}
    sensing_radius: 14.0
    connected_to: [tiago, panda]
    task: "G mid"
  panda:
    robot: {example: panda}
    start: {base: [9.1, -0.6, 0], joints: [0, -0.5, 0, -2.0, 0, 1.6, 0.8]}
    sensing_radius: 14.0
    connected_to: [arm]
    task: "G east"
simulation:
  friction: {tiago: 0.3, arm: 0.3, panda: 0.3}
  max_time_per_round: 120

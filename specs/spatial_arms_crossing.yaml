# yaml-language-server: $schema=spec.schema.json
# Two spatial arms that must stay connected start 0.1 m inside their sensing radius and swap
# docks, so their paths cross. No integrator or gains are named.
name: spatial-arms-crossing
workspace: {radius: 12.0, dim: 3}
regions:
  dock_w: {center: [-4.75, 0, 0], radius: 3}
  dock_e: {center: [4.75, 0, 0], radius: 3}
agents:
  a:
    robot: spatial_arm
    start: {base: [-3.95, 0, 0], joints: [0.3, 0.4, 0.5]}
    sensing_radius: 8.0
    connected_to: [b]
    task: "F G dock_e"
  b:
    robot: spatial_arm
    start: {base: [3.95, 0, 0], joints: [2.0, 0.4, 0.5]}
    sensing_radius: 8.0
    connected_to: [a]
    task: "F G dock_w"
simulation:
  friction: {a: 0.3, b: 0.3}
  max_time_per_round: 60

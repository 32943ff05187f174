# yaml-language-server: $schema=spec.schema.json
# Two 3-link planar arms that must stay connected swap docks 9 m apart, then swap back, for ever.
# No integrator or gains are named.
name: planar-arm-swap
workspace: {radius: 10.0, dim: 2}
regions:
  west: {center: [-4.5, 0], radius: 2.5}
  east: {center: [4.5, 0], radius: 2.5}
agents:
  a:
    robot: planar_arm
    start: {base: [-4.5, 0.5], joints: [0.5, 0.5, 0.5]}
    sensing_radius: 10.0
    connected_to: [b]
    task: "G F east & G F west"
  b:
    robot: planar_arm
    start: {base: [4.5, -0.5], joints: [2.5, 0.5, 0.5]}
    sensing_radius: 10.0
    connected_to: [a]
    task: "G F east & G F west"
simulation:
  friction: {a: 0.3, b: 0.3}
  max_time_per_round: 60
  suffix_repeats: 1

# yaml-language-server: $schema=spec.schema.json
# A 2-link and a 3-link planar arm (built-in `planar_arm`, 0.5 m / 1 kg links) swap their docks
# and stay there. Their light distal links make the paper's damping λ = 10 a 570–1150 /s mode;
# the controller caps it per mode (controller.damping_rate_cap) and no integrator is named
# (docs/control.md, "Robot kinds").
name: planar-arms
workspace: {radius: 12.0, dim: 2}
regions:
  west: {center: [-5, 0], radius: 3}
  east: {center: [5, 0], radius: 3}
agents:
  two:
    robot:
      model: planar_arm
      links: [{length: 0.5, mass: 1.0, width: 0.05}, {length: 0.5, mass: 1.0, width: 0.05}]
    start: {base: [-4.5, 0.8], joints: [1.0, 0.5]}
    sensing_radius: 10.0
    connected_to: [three]
    task: "F G east"
  three:
    robot: planar_arm           # three 0.5 m links
    start: {base: [4.5, -0.8], joints: [-2.0, 0.5, 0.5]}
    sensing_radius: 10.0
    connected_to: [two]
    task: "F G west"
simulation:
  friction: {two: 0.3, three: 0.3}
  max_time_per_round: 120

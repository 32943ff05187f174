# yaml-language-server: $schema=spec.schema.json
# Two spatial arms (built-in `spatial_arm`: a base moving in the floor plane, a yaw joint with a
# vertical first link, then two pitch joints) swap docks in a 3-D workspace and stay there.
# The controller uses the pencil barrier, sound in 3-D (docs/geometry.md), and compensates gravity.
# No integrator is named: every round is integrated with RK45, or LSODA when its linearisation at
# the round start is stiff (docs/control.md, "Robot kinds").
name: spatial-arms-3d
workspace: {radius: 12.0, dim: 3}
regions:
  dock_w: {center: [-5, 0, 0], radius: 3}
  dock_e: {center: [5, 0, 0], radius: 3}
agents:
  a:
    robot: spatial_arm          # links 0.4 m / 2 kg, 0.5 m / 1 kg, 0.4 m / 0.5 kg
    start: {base: [-4.5, 0.5, 0], joints: [0.3, 0.4, 0.5]}
    sensing_radius: 10.0
    connected_to: [b]
    task: "F G dock_e"
  b:
    robot: spatial_arm
    start: {base: [4.5, -0.5, 0], joints: [2.0, 0.4, 0.5]}
    sensing_radius: 10.0
    connected_to: [a]
    task: "F G dock_w"
simulation:
  friction: {a: 0.3, b: 0.3}
  max_time_per_round: 60

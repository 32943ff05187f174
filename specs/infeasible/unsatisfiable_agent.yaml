# yaml-language-server: $schema=../spec.schema.json
# Infeasible kind 1: an agent's own task is unsatisfiable (a1 must reach east but never leave
# home), whatever the other agents do.
name: unsatisfiable-agent
workspace: {radius: 15.0, dim: 2}
regions:
  home: {center: [-6, 0], radius: 3}
  east: {center: [6, 0], radius: 3}
agents:
  a1:
    start: {base: [-6, 0], joints: [3.141592653589793]}
    sensing_radius: 8.0
    task: "F east & G home"
  a2:
    start: {base: [6, 0], joints: [0.0]}
    sensing_radius: 8.0
    task: "GF home"

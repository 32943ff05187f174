# yaml-language-server: $schema=../spec.schema.json
# Infeasible kind 2: each task is satisfiable alone, but not while a1 and a2 stay connected.
# a1 must end up in west for good, a2 in east; range 8 m, and west–east is 28 − 2·2 = 24 m
# > 7.9 m (existence test; even mid–west, 14 − 4 = 10 m, is out of range). Travelling
# together is feasible, settling apart is not.
name: infeasible-connectivity
workspace: {radius: 20.0, dim: 2}
regions:
  west: {center: [-14, 0], radius: 3}
  mid:  {center: [0, 0], radius: 3}
  east: {center: [14, 0], radius: 3}
agents:
  a1:
    start: {base: [-1, 0], joints: [3.141592653589793]}
    sensing_radius: 8.0
    connected_to: [a2]
    task: "F G west"
  a2:
    start: {base: [1, 0], joints: [0.0]}
    sensing_radius: 8.0
    task: "F G east"

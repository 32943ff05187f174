# Infeasible kind 2: each task is satisfiable alone, but not while a1 and a2 stay connected.
# Range 8 m; west and east are 14 m from mid: 14 − 2·2 = 10 m > 7.9 m (existence test), so
# neither agent can leave mid while the other is there, and west–east (28 − 4 = 24 m) is worse.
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
    task: "F west"
  a2:
    start: {base: [1, 0], joints: [0.0]}
    sensing_radius: 8.0
    task: "F east"

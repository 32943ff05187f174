# yaml-language-server: $schema=../spec.schema.json
# door_patrol.yaml without its assumption "GF !door": nothing promises that the store's door ever
# opens, so a1 cannot both visit pi3 infinitely often and never end a round in pi3 while the door
# is closed. ltlabs plan exits 2 (status unrealizable), names the group (a1, a2) and the task
# agents.a1.task, and prints the counter-strategy: the input lasso "door closed forever".
name: door-patrol-unrealizable
workspace: {radius: 12.0, dim: 2}
regions:
  pi1: {center: [-5, -5], radius: 4}
  pi2: {center: [6, -4], radius: 4}
  pi3: {center: [-3, 6], radius: 4}
agents:
  a1:
    start: {base: [-3, -4], joints: [0.7853981633974483]}
    sensing_radius: 8.0
    connected_to: [a2]
    task: "GF pi1 & GF pi3 & G (door -> X !pi3)"
  a2:
    start: {base: [3, -4], joints: [0.0]}
    sensing_radius: 8.0
    task: "G (call -> F pi2) & GF pi1"
environment:
  inputs: [door, call]

  random: {seed: 0, p: 0.5, length: 6}
planner: {connectivity: exists, connectivity_margin: 0.2}
controller: {k: 5, lambda: 10, rho: 1, sigma: 0.01, c_hat0: 0.0, epsilon: 0.25}
simulation:
  friction: {a1: 0.5, a2: 0.8}

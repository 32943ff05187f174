# yaml-language-server: $schema=../spec.schema.json
# A reactive patrol (issue 18) with the paper's agents and regions (specs/paper_cdc2017.yaml):
# a1 patrols the dock pi1 and the store pi3, whose door the environment may close; a2 serves the
# requests (input call) at the counter pi2 and returns to the dock. The two must stay connected.
#   door: at the start of a round, the store's door is closed: that round must not end in pi3
#         (G (door -> X !pi3)); the environment promises to open it infinitely often (assume).
#   call: a request at the counter: a2 must be at pi2 then or later (G (call -> F pi2)).
# The strategy of the pair is synthesized with Spot (ltlabs plan prints it); the inputs are drawn
# at random (seed 0, p 0.5, 4 rounds repeated), so the play closes a cycle and Spot verifies the
# executed run against assume -> tasks.
name: door-patrol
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
  assume: "GF !door"
  random: {seed: 0, p: 0.5, length: 4}
planner: {connectivity: exists, connectivity_margin: 0.2}
controller: {k: 5, lambda: 10, rho: 1, sigma: 0.01, c_hat0: 0.0, epsilon: 0.25}
simulation:
  friction: {a1: 0.5, a2: 0.8}

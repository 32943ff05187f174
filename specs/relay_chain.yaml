# yaml-language-server: $schema=spec.schema.json
# A radio relay of five agents: a1 (the base station) stays home, a5 (the tip) keeps going
# between the far site and home, and every consecutive pair must stay connected (range 14 m).
# The four regions are 12 m apart on a line: neighbouring regions are feasible for a pair
# (12 − 2·3 = 6 m ≤ 13.9 m, existence test), regions two apart are not (24 − 6 = 18 m > 13.9 m).
# So consecutive agents are always in the same or neighbouring regions: with a5 at far the chain
# must stretch over all four regions, and the agents in the middle have to follow the tip.
# Connectivity is listed one way (a1: [a2], a2: [a3], …); ltlabs makes it symmetric.
name: relay-chain
workspace: {radius: 26.0, dim: 2}
regions:
  home: {center: [-18, 0], radius: 4}
  m1:   {center: [-6, 0], radius: 4}
  m2:   {center: [6, 0], radius: 4}
  far:  {center: [18, 0], radius: 4}
agents:
  a1:
    start: {base: [-19, 0], joints: [3.141592653589793]}
    sensing_radius: 14.0
    connected_to: [a2]
    task: "G home"
  a2:
    start: {base: [-17, 0], joints: [0.0]}
    sensing_radius: 14.0
    connected_to: [a3]
  a3:
    start: {base: [-6, 0], joints: [1.5707963267948966]}
    sensing_radius: 14.0
    connected_to: [a4]
  a4:
    start: {base: [6, 0], joints: [1.5707963267948966]}
    sensing_radius: 14.0
    connected_to: [a5]
  a5:
    start: {base: [18, 0], joints: [1.5707963267948966]}
    sensing_radius: 14.0
    task: "GF far & GF home"
# a5's rounds are 36 m transits past the occupied regions m2 and m1; with the paper's damping
# (λ + ĉ‖q‖, ĉ adapting up to ≈ 4 here) they take a few minutes of simulated time (the cause:
# docs/control.md, "relay_chain: why a5 crawls").
simulation: {friction: 0.4, max_time_per_round: 400}

# A radio relay of five agents: a1 (the base station) stays home, a5 (the tip) keeps going
# between the far site and home, and every consecutive pair must stay connected (range 14 m).
# Adjacent regions are 12 m apart (12 − 2·3 = 6 m ≤ 13.9 m: feasible); home and far are 24 m apart
# (18 m > 13.9 m: infeasible), so consecutive agents are always in the same or adjacent regions
# and the middle of the chain has to follow the tip. Connectivity is listed one way
# (a1: [a2], a2: [a3], …); ltlabs makes it symmetric.
name: relay-chain
workspace: {radius: 20.0, dim: 2}
regions:
  home: {center: [-12, 0], radius: 4}
  mid:  {center: [0, 0], radius: 4}
  far:  {center: [12, 0], radius: 4}
agents:
  a1:
    start: {base: [-13, 0], joints: [3.141592653589793]}
    sensing_radius: 14.0
    connected_to: [a2]
    task: "G home"
  a2:
    start: {base: [-11, 0], joints: [0.0]}
    sensing_radius: 14.0
    connected_to: [a3]
  a3:
    start: {base: [-1.5, 0], joints: [3.141592653589793]}
    sensing_radius: 14.0
    connected_to: [a4]
  a4:
    start: {base: [1.5, 0], joints: [0.0]}
    sensing_radius: 14.0
    connected_to: [a5]
  a5:
    start: {base: [12, 0], joints: [1.5707963267948966]}
    sensing_radius: 14.0
    task: "GF far & GF home"
simulation: {friction: 0.4}

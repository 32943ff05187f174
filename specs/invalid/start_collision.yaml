# yaml-language-server: $schema=../spec.schema.json
# the two agents start with their links overlapping: the spec loads, check, plan and run refuse it.
name: bad
workspace: {radius: 15.0, dim: 2}
regions:
  pi1: {center: [-6, 0], radius: 3}
  pi2: {center: [6, 0], radius: 3}
agents:
  a1: {start: {base: [-6.5, 0], joints: [0.0]}, sensing_radius: 13}
  a2: {start: {base: [-5.5, 0], joints: [3.141592653589793]}, sensing_radius: 13}

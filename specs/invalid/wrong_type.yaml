# yaml-language-server: $schema=../spec.schema.json
# agents.a2.sensing_radius is a word, not a number.
name: bad
workspace: {radius: 15.0, dim: 2}
regions:
  pi1: {center: [-6, 0], radius: 3}
  pi2: {center: [6, 0], radius: 3}
agents:
  a1: {start: {base: [-6, 0], joints: [3.14]}, sensing_radius: 13, connected_to: [a2]}
  a2: {start: {base: [6, 0]}, sensing_radius: far}

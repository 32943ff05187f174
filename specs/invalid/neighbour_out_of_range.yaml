# yaml-language-server: $schema=../spec.schema.json
# a must-stay neighbour is out of sensing range at the start (12 m > 8 m).
name: bad
workspace: {radius: 15.0, dim: 2}
regions:
  pi1: {center: [-6, 0], radius: 3}
  pi2: {center: [6, 0], radius: 3}
agents:
  a1: {start: {base: [-6, 0]}, sensing_radius: 8, connected_to: [a2]}
  a2: {start: {base: [6, 0]}, sensing_radius: 8}

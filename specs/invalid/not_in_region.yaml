# yaml-language-server: $schema=../spec.schema.json
# a2 starts between the regions (Definition 1).
name: bad
workspace: {radius: 15.0, dim: 2}
regions:
  pi1: {center: [-6, 0], radius: 3}
  pi2: {center: [6, 0], radius: 3}
agents:
  a1: {start: {base: [-6, 0]}, sensing_radius: 13}
  a2: {start: {base: [3.5, 0]}, sensing_radius: 13}

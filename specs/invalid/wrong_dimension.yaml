# yaml-language-server: $schema=../spec.schema.json
# a region centre with three coordinates in a planar workspace.
name: bad
workspace: {radius: 15.0, dim: 2}
regions:
  pi1: {center: [-6, 0, 0], radius: 3}
agents:
  a1: {start: {base: [-6, 0]}, sensing_radius: 13}

# yaml-language-server: $schema=../spec.schema.json
# an unbalanced parenthesis in an LTL task.
name: bad
workspace: {radius: 15.0, dim: 2}
regions:
  pi1: {center: [-6, 0], radius: 3}
  pi2: {center: [6, 0], radius: 3}
agents:
  a1: {start: {base: [-6, 0]}, sensing_radius: 13, task: "F (pi2 & F pi1"}

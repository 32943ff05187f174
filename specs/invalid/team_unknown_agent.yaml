# yaml-language-server: $schema=../spec.schema.json
# the team task names an agent that does not exist.
name: bad
workspace: {radius: 15.0, dim: 2}
regions:
  pi1: {center: [-6, 0], radius: 3}
  pi2: {center: [6, 0], radius: 3}
agents:
  a1: {start: {base: [-6, 0]}, sensing_radius: 13}
  a2: {start: {base: [6, 0]}, sensing_radius: 13}
team_task: "G !(a1.pi2 & a3.pi2)"

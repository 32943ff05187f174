# yaml-language-server: $schema=../spec.schema.json
# Infeasible kind 3: the team task conflicts with the agent tasks. Both agents must end up in the
# dock for good, the team task forbids them to be in it together.
name: team-conflict
workspace: {radius: 15.0, dim: 2}
regions:
  dock:  {center: [0, -6], radius: 3}
  field: {center: [0, 6], radius: 3}
agents:
  a1:
    start: {base: [-1, -6], joints: [3.141592653589793]}
    sensing_radius: 8.0
    task: "F G dock"
  a2:
    start: {base: [0, 6], joints: [0.0]}
    sensing_radius: 8.0
    task: "F G dock"
team_task: "G !(a1.dock & a2.dock)"

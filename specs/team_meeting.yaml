# yaml-language-server: $schema=spec.schema.json
# Two agents share one dock (mutual exclusion: never both in it) and must meet once.
# Each keeps visiting its own field and the dock; the team task uses agent.label propositions.
name: team-meeting
workspace: {radius: 15.0, dim: 2}
regions:
  dock:    {center: [0, -9], radius: 3}
  field_w: {center: [-9, 0], radius: 3}
  field_e: {center: [9, 0], radius: 3}
  meet:    {center: [0, 5], radius: 3}
agents:
  a1:
    start: {base: [0, -9], joints: [-1.5707963267948966]}
    sensing_radius: 8.0
    task: "GF field_w & GF dock"
  a2:
    start: {base: [9, 0], joints: [0.0]}
    sensing_radius: 8.0
    task: "GF field_e & GF dock"
team_task: "G !(a1.dock & a2.dock) & F (a1.meet & a2.meet)"

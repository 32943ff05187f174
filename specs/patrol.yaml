# yaml-language-server: $schema=spec.schema.json
# Two guards patrol a site and must stay within radio range of each other.
# a1 circles the four outer posts; a2 alternates between the control room and a charger (two
# regions carry the label "charger"). Range 15 m: with the existence test (issue 2 §4) the posts
# on opposite sides (north/south, east/west: 20 − 2·2 = 16 m > 14.9 m) cannot be occupied by the
# two guards at the same time, so the patrols have to be interleaved.
name: patrol
workspace: {radius: 16.0, dim: 2}
regions:
  control: {center: [0, 0], radius: 3}
  north:   {center: [0, 10], radius: 3}
  east:    {center: [10, 0], radius: 3, labels: [east, charger]}
  south:   {center: [0, -10], radius: 3}
  west:    {center: [-10, 0], radius: 3, labels: [west, charger]}
agents:
  a1:
    start: {base: [-1, 0], joints: [3.141592653589793]}   # link pointing away from a2
    sensing_radius: 15.0
    connected_to: [a2]
    task: "GF north & GF east & GF south & GF west"
  a2:
    start: {base: [1, 0], joints: [0.0]}
    sensing_radius: 15.0
    task: "GF control & GF charger"
simulation: {friction: 0.5}

# yaml-language-server: $schema=spec.schema.json
# Fetch a tool, have it inspected, drop it, return home, never entering the wet area.
# Two sheds carry the label "tools"; the near one is also labelled "hazard", so the task's
# G !hazard sends a1 to the far shed (home → shed_far 9.43 m instead of → shed_near 7.81 m).
# a2 only carries parts from the inspection bench to the bin and back home; it has no
# must-stay neighbour, so it plans independently of a1.
name: sequenced-visits
workspace: {radius: 15.0, dim: 2}
regions:
  home:      {center: [0, -9], radius: 2.5}
  shed_near: {center: [6, -4], radius: 2.5, labels: [shed_near, tools, hazard]}
  shed_far:  {center: [-8, -4], radius: 2.5, labels: [shed_far, tools]}
  bench:     {center: [0, 2], radius: 2.5, labels: [bench, inspect]}
  bin:       {center: [7, 6], radius: 2.5, labels: [bin, drop]}
agents:
  a1:
    start: {base: [0, -9], joints: [3.141592653589793]}
    sensing_radius: 8.0
    task: "F (tools & F (inspect & F (drop & F G home))) & G !hazard"
  a2:
    start: {base: [1, -9], joints: [0.0]}
    sensing_radius: 8.0
    task: "F (inspect & F (drop & F G home)) & G !hazard"

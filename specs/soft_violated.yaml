# yaml-language-server: $schema=spec.schema.json
# Soft tasks (docs/spec.md, "Soft tasks"), one of them violated by design.
#
# a1 must bring samples from the lab, which lies in the hazard zone, and deliver them to the
# shelf, forever (hard: GF shelf & GF sample). It would rather never enter the hazard zone
# (soft: G !hazard), which its hard task makes impossible: the plan violates the soft task as
# little as possible, by entering the zone once per cycle. Violation (ltlabs.planning.soft): the
# fewest proposition flips that make the plan's word satisfy the soft task, prefix flips once and
# cycle flips once per lap weighted by suffix_weight, so 0 + 10 × 1 = 10.
# a2 guards the dock (hard: GF dock) and would like to visit the shelf too (soft: GF shelf),
# which it can: its soft task is satisfied, at the price of the trips to the shelf (weight
# 1000 per flip against 20 m per lap).
# Both hard tasks hold in the plan and in the executed run (Spot); `ltlabs run` reports each soft
# task's verdict apart, without counting a1's violation against the run.
name: soft-violated
workspace: {radius: 16.0, dim: 2}
regions:
  dock:  {center: [0, 0], radius: 3}
  shelf: {center: [10, 0], radius: 3}
  lab:   {center: [-10, 0], radius: 3, labels: [hazard, sample]}
agents:
  a1:
    start: {base: [-1, 0], joints: [3.141592653589793]}   # link pointing away from a2
    sensing_radius: 15.0
    task: "GF shelf & GF sample"
    soft_task: "G !hazard"
  a2:
    start: {base: [1, 0], joints: [0.0]}
    sensing_radius: 15.0
    task: "GF dock"
    soft_task: "GF shelf"
planner: {soft_weight: 1000}
simulation: {friction: 0.5}

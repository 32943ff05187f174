# yaml-language-server: $schema=spec.schema.json
# Pick and place with a planar arm (built-in `planar_arm`, three 0.5 m links): pick at the shelf,
# carry to the dock, place there, stay. An action is a round in which the agent stays in its
# region, drives its end effector (the tip of the last link) to `reach` (relative to the region's
# centre) under the same controller, holds it within `tolerance` for `duration` seconds, and the
# action's name holds in that round (docs/spec.md, "Actions"). `G (pick -> X (!pick U place))`:
# after a pick, no second pick before the place.
name: planar-pick-place
workspace: {radius: 12.0, dim: 2}
regions:
  shelf: {center: [-5, 0], radius: 3}
  dock: {center: [5, 0], radius: 3}
actions:
  pick: {regions: [shelf], reach: [-1.0, 0.6], tolerance: 0.05, duration: 1.0, cost: 1.0}
  place: {regions: [dock], reach: [1.0, -0.6], tolerance: 0.05, duration: 1.0, cost: 1.0}
agents:
  arm:
    robot: planar_arm
    start: {base: [-4.5, 0.5], joints: [1.0, 0.5, 0.5]}
    sensing_radius: 14.0
    task: "F (shelf & pick) & G (pick -> X (!pick U place)) & F G dock"
simulation:
  friction: {arm: 0.3}
  max_time_per_round: 120

# yaml-language-server: $schema=spec.schema.json
# Pick and place with TIAGo (example-robot-data, `pip install 'ltlabs[robots]'`): t picks at the
# shelf (its wrist_ft_tool_link on a point 0.8 m above the floor), drives to the dock and places
# there, while a spatial arm f fetches from the store in parallel and returns to its depot,
# staying within sensing range of t all along (connected_to). Each action is a round in which the
# agent stays in its region and holds its end effector within `tolerance` of the target for
# `duration` seconds; the monitors check it and the Spot verification reads the actions from the
# trace (docs/spec.md, "Actions"). TIAGo runs at about real time on a 2-core machine.
name: tiago-pick-place
workspace: {radius: 12.0, dim: 3}
regions:
  shelf: {center: [-5, -3.5, 0], radius: 3.0}
  dock: {center: [5, -3.5, 0], radius: 3.0}
  store: {center: [-5, 5.5, 0], radius: 2.5}
  depot: {center: [5, 5.5, 0], radius: 2.5}
actions:
  pick:
    regions: [shelf]
    agents: [t]
    reach: [-0.4, -1.2, 0.8]
    tolerance: 0.05
    duration: 2.0
    cost: 1.0
  place:
    regions: [dock]
    agents: [t]
    reach: [0.4, -1.2, 0.8]
    tolerance: 0.05
    duration: 2.0
    cost: 1.0
  fetch:
    regions: [store]
    agents: [f]
    reach: [-0.5, 0.5, 0.5]
    tolerance: 0.05
    duration: 2.0
    cost: 1.0
agents:
  t:
    robot: {example: tiago_no_hand}
    start: {base: [-5.0, -3.0, 0], joints: [0, 0, 0, 0, 0, 0, 0, 0, 0]}
    sensing_radius: 15.0
    task: "F (shelf & pick & F (dock & place)) & G (pick -> X (!pick U place)) & F G dock"
  f:
    robot: spatial_arm
    start: {base: [5.0, 5.5, 0], joints: [0.3, 0.4, 0.5]}
    sensing_radius: 15.0
    connected_to: [t]
    task: "F (store & fetch) & F G depot"
simulation:
  friction: {t: 0.3, f: 0.3}
  max_time_per_round: 120

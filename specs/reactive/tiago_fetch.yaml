# yaml-language-server: $schema=../spec.schema.json
# Fetch on request (issue 18) with two TIAGo mobile manipulators (as specs/tiago.yaml:
# `robot: {example: tiago_no_hand}` needs `pip install 'ltlabs[robots]'`) that must stay within
# radio range of each other. t1 waits at the desk; when a request comes in (input request), it
# fetches from the shelf and brings the item back to the desk (G (request -> F (shelf & F desk))).
# t2 relays at the dock and keeps the pair connected. The script sends one request in round 1 and
# none after it (after: hold), so the play is short: round 1 desk → shelf, round 2 shelf → desk,
# then t1 waits at the desk forever (TIAGo simulates at about real time: two moving rounds).
name: tiago-fetch
workspace: {radius: 15.0, dim: 3}
regions:
  desk: {center: [-6, 0, 0], radius: 3.5}
  shelf: {center: [6, 0, 0], radius: 3.5}
  dock: {center: [0, 9, 0], radius: 3.5}
agents:
  t1:
    robot: {example: tiago_no_hand}
    start: {base: [-6.5, 0.8, 0], joints: [0, 0, 0, 0, 0, 0, 0, 0, 0]}
    sensing_radius: 14.0
    connected_to: [t2]
    task: "G (request -> F (shelf & F desk))"
  t2:
    robot: {example: tiago_no_hand}
    start: {base: [0.3, 9.0, 0], joints: [0, 0, 0, 0, 0, 0, 0, 0, 0]}
    sensing_radius: 14.0
environment:
  inputs: [request]
  script: [[], [request], []]
  after: hold
simulation:
  friction: {t1: 0.3, t2: 0.3}
  max_time_per_round: 120

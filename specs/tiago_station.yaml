# yaml-language-server: $schema=spec.schema.json
# TIAGo without its hand (example-robot-data) drives from its dock into a charging station
# region and stays there. No integrator or gains are named. Needs pip install 'ltlabs[robots]'.
name: tiago-station
workspace: {radius: 12.0, dim: 3}
regions:
  dock: {center: [-5, -2, 0], radius: 3.0}
  station: {center: [5, 2, 0], radius: 2.5}
agents:
  t:
    robot: {example: tiago_no_hand}
    start: {base: [-5.5, -1.5, 0], joints: [0, 0, 0, 0, 0, 0, 0, 0, 0]}
    sensing_radius: 10.0
    task: "F G station"
simulation:
  friction: {t: 0.3}
  max_time_per_round: 120

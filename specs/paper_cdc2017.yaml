# yaml-language-server: $schema=spec.schema.json
# The simulation of Section V of the paper (Verginis & Dimarogonas, "Robust Decentralized
# Abstractions for Multiple Mobile Manipulators"): three agents, each an omnidirectional planar
# base with one revolute link, and three regions.
#
# d̄_B: the paper gives both 1 m and 1.25 m. With 1.25 m agent a2 (3.0 m from the centre of pi2)
# would be outside the 2.75 m that Definition 1 allows; with 1.0 m it sits exactly on the limit
# r_k − d̄_B = 3.0 m. This spec uses the paper's agent of ltlabs (one link of 1.0 m, base semi-axes
# 0.3 m), whose d̄_B, computed from the model, is 1.0 m.
#
# Assumption 2(ii) with d̄_B = 1: the closest regions, pi1 and pi2, are 11.045 m apart ≥ 2 + 4 + 4;
# every r0 − ‖p_k‖ ≥ 4.79 m ≥ 2 d̄_B (and ≥ r_k, so the regions are inside the workspace).
name: paper-cdc2017
workspace: {radius: 12.0, dim: 2}
regions:
  pi1: {center: [-5, -5], radius: 4}
  pi2: {center: [6, -4], radius: 4}
  pi3: {center: [-3, 6], radius: 4}

# The two transitions of the paper, (pi2, pi1, pi3) then (pi1, pi2, pi2), then stay forever.
#
# Why the tasks use X: with stay_cost 0 a plan can insert a round in which every agent stays at no
# cost, so F-style tasks ("F (pi2 & X F pi1)") have many optimal plans of equal cost (the two
# transitions delayed by any number of idle rounds, or the agents' moves spread over different
# rounds). Fixing each agent's region round by round leaves exactly one word per agent:
#   a1: pi1 pi2 pi1 pi1 …   a2: pi2 pi1 pi2 pi2 …   a3: pi1 pi3 pi2 pi2 …
# (each region carries only its own label, so every position pins one region). The word starts
# with the start region (position 0 = before the first round), hence the leading "pi1 &" etc.:
# it states the start and makes a planner that dropped position 0 fail loudly instead of shifting.
# The only team plan is therefore optimal if it is connectivity-feasible, and it is (existence
# test, d_con = 8, margin 0.1): round 1 pairs (a1,a2) in (pi2,pi1): 11.045 − 3 − 3 = 5.045 ≤ 7.9,
# (a2,a3) in (pi1,pi3): 11.180 − 6 = 5.180 ≤ 7.9; round 2 (pi1,pi2) again and (pi2,pi2): 0.
# Cost: round 1 = 11.045 + 11.045 + 11.180 = 33.271, round 2 = 11.045 + 11.045 + 13.454 = 35.544;
# prefix 68.815, suffix (everyone stays) 0, total 68.815.
# Under planner.connectivity: strict (Problem 1: ‖p_k'i − p_k'j‖ + r_k'i + r_k'j ≤ d_con) the
# paper's own first round fails (11.045 + 8 > 8), so that mode finds no plan for this spec.
agents:
  a1:
    start: {base: [-3, -4], joints: [0.7853981633974483]}     # link at +45°, away from a3
    sensing_radius: 8.0
    connected_to: [a2]
    task: "pi1 & X (pi2 & X G pi1)"
  a2:
    start: {base: [3, -4], joints: [0.0]}                     # on the Definition-1 limit of pi2
    sensing_radius: 8.0
    connected_to: [a1, a3]
    task: "pi2 & X (pi1 & X G pi2)"
  a3:
    start: {base: [-4, -5], joints: [-2.356194490192345]}     # link at −135°, away from a1
    sensing_radius: 8.0
    connected_to: [a2]
    task: "pi1 & X (pi3 & X G pi2)"

planner: {suffix_weight: 10, stay_cost: 0, connectivity: exists, connectivity_margin: 0.2}

# The paper's gains: k_i = 5, λ_i = 10, ρ_i = 1, σ_i = 0.01.
controller: {k: 5, lambda: 10, rho: 1, sigma: 0.01, c_hat0: 0.0, epsilon: 0.25}

# The true friction constants c_i of Assumption 1 (unknown to the controller, which adapts ĉ_i).
simulation:
  friction: {a1: 0.5, a2: 0.8, a3: 0.3}
  seed: 0

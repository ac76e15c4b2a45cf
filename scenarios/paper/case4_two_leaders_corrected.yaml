# Case 4, corrected: Table tab2 with leader 2's heading -1.58 replaced by +1.58, the
# anticlockwise tangent at (9.35, 0), taking the printed sign as a typo (SPEC 7). All else
# as case4_two_leaders.yaml. Agents 1 and 2 are leaders who sense each
# other and pick their radii by Proposition propo:leaders_less; static graph.
# Values the paper does not give, each with how it was chosen:
#   a = 0.36, b = 1.039 - reproduce Table 2's radii: 20.4/1.039 + 0.36*1 = 19.99 (leader
#                     1, farther than its out-neighbour leader 2), 9.35/1.039 = 9.00.
#                     The index i of a leader is its 1-based position among the
#                     scenario's leaders (= its id here).
#   direction ccw   - agents 1, 3, 4, 5 start near anticlockwise tangents. Leader 2's
#                     heading -1.58 at (9.35, 0) is a clockwise tangent: kept verbatim
#                     here, corrected in case4_two_leaders_corrected.yaml (SPEC 7).
#   sensor          - raycast, range 30 m, so that the two leaders (29.75 m apart) sense each other, as
#                     the case requires; followers still pick their nearest.
#   eta = 0.6       - inside |e2_bar| < eta < min(alpha_ij, pi/3) for this case's derived
#                     formation (|e2_bar| = 0.538, 0.524, 0.512; alpha_ij >= 0.64).
#   gains, e1_bar, oplus, dt, duration - as in case1_static.yaml.
name: case4-two-leaders-corrected
description: Paper Case 4 with leader 2 heading +1.58 (typo corrected)
seed: 0
duration: 10.0
dt: 0.001
target: [0.0, 0.0]
safety_radius: 3.0
topology: static
physics: {contact: record}
sensor: {model: raycast, range: 30.0}
leader_gains: {k_r: 2.0, alpha: 0.5, k_phi: 3.0, beta: 0.5}
follower_gains: {mu: 0.5, kappa: 2.0, eta: 0.6, oplus: 2.0, e1_bar: 0.8}
leader_radius_rule: {a: 0.36, b: 1.039}
agents:
  - {id: 1, role: leader,   position: [-20.4, 0.0],    speed: 28, heading: -1.56, direction: ccw}
  - {id: 2, role: leader,   position: [9.35, 0.0],     speed: 32, heading: 1.58,  direction: ccw}
  - {id: 3, role: follower, position: [6.12, -6.78],   speed: 36, heading: 0.78}
  - {id: 4, role: follower, position: [-1.82, -9.47],  speed: 40, heading: -0.02}
  - {id: 5, role: follower, position: [-10.09, -5.23], speed: 44, heading: -0.82}

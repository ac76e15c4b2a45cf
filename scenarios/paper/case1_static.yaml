# Case 1 of the paper (Sec:Simulaton): Table tab1 verbatim, static interaction graph.
# Values the paper does not give are set here, each with how it was chosen:
#   direction ccw   - agents 3 and 4 start near anticlockwise tangents (agent 4's heading
#                     -1.19 vs its ccw tangent -1.12); the leader's -2.44 fits neither.
#   gains           - ours (the paper gives none): leader k_r=2, alpha=0.5, k_phi=3,
#                     beta=0.5 (|w| < v from every start here); follower mu=0.5, kappa=2,
#                     oplus=2 (the smallest round value > 1).
#   e1_bar = 0.8    - the phase offset for which the derived formation of Table 1's speeds
#                     keeps every pair r* > 2 R_s (6.76, 7.64, 8.52 m).
#   eta = 0.65      - inside |e2_bar| < eta < min(alpha_ij, pi/3) for all three pairs of
#                     that formation (|e2_bar| = 0.556, 0.538, 0.524; alpha_ij >= 0.72).
#   sensor          - raycast (the paper's subtended-angle sensor), range 15 m: every agent
#                     senses the agent Table 1 implies it follows.
#   dt, duration    - 1 ms, 10 s (the paper's plots are not legible; 10 s is long past
#                     convergence of the admissible variant).
# Table 1's states are outside the BLF domain: follower 2 starts with e2 = 2.57 rad
# (SPEC 7). `circnav check` says so; the run shows what the literal law then does.
name: case1-static
description: Paper Case 1, Table 1 verbatim, static graph
seed: 0
duration: 10.0
dt: 0.001
target: [0.0, 0.0]
safety_radius: 3.0
topology: static
physics: {contact: record}
sensor: {model: raycast, range: 15.0}
leader_gains: {k_r: 2.0, alpha: 0.5, k_phi: 3.0, beta: 0.5}
follower_gains: {mu: 0.5, kappa: 2.0, eta: 0.65, oplus: 2.0, e1_bar: 0.8}
agents:
  - {id: 1, role: leader,   position: [8.0, 0.0],   speed: 28, heading: -2.44, radius: 8, direction: ccw}
  - {id: 2, role: follower, position: [5.1, -5.6],  speed: 32, heading: -1.48}
  - {id: 3, role: follower, position: [-2.0, -8.3], speed: 36, heading: 0.61}
  - {id: 4, role: follower, position: [-9.4, -4.5], speed: 40, heading: -1.19}

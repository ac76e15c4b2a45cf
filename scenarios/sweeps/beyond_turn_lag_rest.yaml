# Issue 21: beyond_turn_lag.yaml with the lag started from rest (actuation.turn_lag_start:
# rest, the behaviour before issue 21): every agent's turn rate starts at w = 0 while the
# formation is already turning at 3.5 rad/s, so each heading falls about tau u(0) behind
# its command over the first steps. Same design and seed as beyond_turn_lag.yaml, so the
# samples' perturbations are the same, index by index: all 240 (6 levels x 40).
description: Case 1 admissible, safe convergence against the turn-rate lag started from rest
base: ../paper/case1_admissible.yaml
samples: 240
seed: 15
stop_on_contact: true
set:
  actuation.turn_lag_start: rest
vary:
  actuation.turn_lag: {grid: [0.0, 0.005, 0.01, 0.02, 0.03, 0.05]}
  perturb_position: {sd: 0.1}
  perturb_heading: {sd: 0.01}
classify: {radius_tolerance: 0.5, turn_rate_tolerance: 0.05}

# Issue 21, the control for beyond_turn_lag_rest.yaml: no lag at all, every follower's
# heading shifted by -tau u(0) (u(0) = 3.5 rad/s, Case 1's formation rate) for tau = 0 and
# 5 ms (17.5 mrad): the start a lag from rest produces, without the lag. If this moves the
# rate as the lag from rest does, the start, not the lag, is what changed the outcome.
# Same perturbation sds and seed as the lag sweeps. 2 levels x 40 = 80 samples (40 a
# level, as the lag sweeps have).
description: Case 1 admissible, no lag, headings shifted by -tau u(0)
base: ../paper/case1_admissible.yaml
samples: 80
seed: 15
stop_on_contact: true
vary:
  perturb_heading: {offset: [0.0, -0.0175], sd: 0.01}
  perturb_position: {sd: 0.1}
classify: {radius_tolerance: 0.5, turn_rate_tolerance: 0.05}

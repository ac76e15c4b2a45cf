# Basin of safe convergence of Case 1's admissible variant (issue 7's "done when").
# Position perturbations (Gaussian, per follower) crossed with a signed heading offset
# common to every follower (plus 0.01 rad of Gaussian jitter), 1,000 samples.
# Sensing is ideal here: the raycast sensor costs ~3x per step
# (docs/performance.md); case1_basin_raycast.yaml gives the same perturbations to
# samples 0-99 with the raycast sensor, for a cross-check index by index.
description: Case 1 admissible, basin of safe convergence (ideal sensing)
base: ../paper/case1_admissible.yaml
samples: 1000
seed: 7
set:
  sensor.model: ideal
stop_on_contact: true
vary:
  perturb_position: {sd: [0.0, 0.1, 0.3, 1.0]}
  perturb_heading: {offset: [-0.1, -0.05, -0.02, 0.0, 0.02, 0.05, 0.1], sd: 0.01}
classify: {radius_tolerance: 0.5, turn_rate_tolerance: 0.05}

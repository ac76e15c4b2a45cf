# Cross-check of case1_basin.yaml with the scenario's own raycast sensor: the same seed
# and the same vary give sample i the same perturbation as there, so rows can be
# compared index by index (the first 28 samples are one per cell). About 3x the cost
# per step of the ideal-sensing study.
description: Case 1 admissible, basin cross-check with the raycast sensor
base: ../paper/case1_admissible.yaml
samples: 100
seed: 7
stop_on_contact: true
vary:
  perturb_position: {sd: [0.0, 0.1, 0.3, 1.0]}
  perturb_heading: {offset: [-0.1, -0.05, -0.02, 0.0, 0.02, 0.05, 0.1], sd: 0.01}
classify: {radius_tolerance: 0.5, turn_rate_tolerance: 0.05}

# The example of issue 7: Gaussian position and heading perturbations of every follower
# crossed with three BLF weights (4 x 4 x 3 = 48 cells).
base: ../paper/case1_admissible.yaml
samples: 1000
seed: 7
vary:
  perturb_position: {sd: [0.0, 0.1, 0.3, 1.0]}     # metres, Gaussian, per follower
  perturb_heading: {sd: [0.0, 0.02, 0.05, 0.2]}    # radians
  follower_gains.mu: {grid: [0.05, 0.5, 2.0]}

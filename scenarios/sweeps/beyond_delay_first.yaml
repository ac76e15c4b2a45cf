# Branch h28d: beyond_delay.yaml with the laws reading t = 0's readings until one is a delay
# old (sensor.delay_start: first_reading) instead of holding their command, 0 at t = 0,
# for the first d (hold, the default): the paper does not say what a law reads before
# its first delayed measurement. Same design and seed as beyond_delay.yaml, so the
# samples' perturbations are the same, index by index: all 240 (6 levels x 40).
description: Case 1 admissible, safe convergence against the sensing delay, laws reading t = 0's readings until one is a delay old
base: ../paper/case1_admissible.yaml
samples: 240
seed: 15
stop_on_contact: true
set:
  sensor.delay_start: first_reading
vary:
  sensor.delay: {grid: [0.0, 0.005, 0.01, 0.02, 0.05, 0.1]}
  perturb_position: {sd: 0.1}
  perturb_heading: {sd: 0.01}
classify: {radius_tolerance: 0.5, turn_rate_tolerance: 0.05}

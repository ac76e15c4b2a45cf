# Billion laughs: 9^9 (387 million) strings by aliases, in a few hundred bytes.
name: alias-bomb
seed: 0
duration: 2.0
dt: 0.01
safety_radius: 3.0
topology: [&l0 [lol, lol, lol, lol, lol, lol, lol, lol, lol], &l1 [*l0, *l0, *l0, *l0, *l0, *l0, *l0, *l0, *l0], &l2 [*l1, *l1, *l1, *l1, *l1, *l1, *l1, *l1, *l1], &l3 [*l2, *l2, *l2, *l2, *l2, *l2, *l2, *l2, *l2], &l4 [*l3, *l3, *l3, *l3, *l3, *l3, *l3, *l3, *l3], &l5 [*l4, *l4, *l4, *l4, *l4, *l4, *l4, *l4, *l4], &l6 [*l5, *l5, *l5, *l5, *l5, *l5, *l5, *l5, *l5], &l7 [*l6, *l6, *l6, *l6, *l6, *l6, *l6, *l6, *l6], &l8 [*l7, *l7, *l7, *l7, *l7, *l7, *l7, *l7, *l7]]
agents:
  - {id: 1, role: leader, position: [-10, 0], speed: 30, heading: 0.0, law: constant_turn, turn_rate: 0.0}
  - {id: 2, role: follower, position: [10, 0], speed: 30, heading: 3.14159, law: constant_turn, turn_rate: 0.0}

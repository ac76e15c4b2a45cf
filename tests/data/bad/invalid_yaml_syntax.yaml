name: unclosed-flow-list
seed: 0
duration: 2.0
dt: 0.01
safety_radius: 3.0
agents:
  - {id: 1, role: leader, position: [-10, 0, speed: 30}
  - {id: 2, role: follower, position: [10, 0], speed: 30, heading: 3.14159, law: constant_turn, turn_rate: 0.0}

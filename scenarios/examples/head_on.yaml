name: head-on
seed: 0
duration: 2.0
dt: 0.001
target: [0.0, 0.0]
safety_radius: 3.0
topology: static
physics: {contact: record}
sensor: {model: ideal}
agents:
  - {id: 1, role: leader, position: [-10, 0], speed: 30, heading: 0.0, law: constant_turn, turn_rate: 0.0}
  - {id: 2, role: follower, position: [10, 0], speed: 30, heading: 3.14159, law: constant_turn, turn_rate: 0.0}
events: []
